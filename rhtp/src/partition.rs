//! The task space partition (the paper's Def. 3), the probability matrix
//! `P` (eq. (10)) and the region distances `e_d`.
//!
//! The union of the supports `S_i` is rasterised into square cells of the
//! scene's resolution (cell centres at `(k + 1/2) * resolution`, so rasters
//! of one resolution align across scenes). Each cell gets a signature, a
//! `bitvec` with one bit per target for `p_i > 0` (its parent set) and, under
//! [`Refinement::Levels`], one more bit per target and level for
//! `p_i >= level`. Cells with equal signatures form one region, so (a) the
//! regions cover the rasterised union of supports, (b) they are disjoint and
//! (c) no two share a signature. Regions are not required to be connected,
//! as in Def. 3.
//!
//! Slivers: a region whose area is below `planning.min_region_area` is
//! dropped (its cells belong to no region); [`Partition::dropped`] counts
//! them. Dropping only removes candidate stops, so every plan found stays
//! valid; but it could make a scene infeasible. It does not: a target that
//! the regions kept cannot bring to delta keeps the slivers it needs, in
//! decreasing order of its coefficient (the coverage model's), until it can ([`Partition::kept_slivers`]
//! counts them). A target that all its slivers together cannot bring to
//! delta keeps none; it is infeasible either way and is reported so.
//!
//! Memory is paid for before it is spent: the raster is checked against
//! `planning.max_raster_cells` (as the scene file was), the candidate
//! regions of the scan against [`MAX_SIGNATURE_BYTES`], and the regions kept
//! against [`MAX_REGIONS`] before their boundaries and the
//! `(regions + 2)^2` distance matrix are made. Every row of the scan and of
//! the distances looks at the [`Deadline`].
//!
//! `P_ij` is the mean of `p_i` over the cells of `Q_j` (all cells have the
//! same area); [`Partition::minima`] holds the least `p_i` over its cell
//! centres, the coefficient of [`CoverageModel::Pose`] (every pose the pose
//! search may pick in `Q_j` is a cell centre of `Q_j`, so it achieves at
//! least that). [`Partition::coefficients`] is the matrix of the scene's
//! coverage model; slivers are kept by it. `e_d(Q_j, Q_k)` is the least
//! distance between a cell centre of `Q_j` and one of `Q_k` (exact to the
//! raster: it is attained between boundary cells, which is what is
//! searched).

use std::collections::{HashMap, HashSet};
use std::sync::atomic::{AtomicUsize, Ordering};

use bitvec::prelude::*;
use rayon::prelude::*;

use crate::coverage::CoverageModel;
use crate::deadline::{Deadline, Stage};
use crate::error::PlanError;
use crate::geometry::Point;
use crate::nearest::{least_distance, TiledPoints, TILE_CELLS};
use crate::ptrm::ReachabilityMap;
use crate::raster::Raster;
use crate::refinement::Refinement;
use crate::scene::Scene;

/// Label of a cell that belongs to no region.
pub const NO_REGION: u32 = u32::MAX;

/// Memory the partition may spend on candidate regions (distinct
/// signatures, before slivers are dropped: each holds its signature, one
/// probability sum and one least probability per target and its headers,
/// see [`signature_bytes`]),
/// counted over the rows' scans and the merged regions together: 1 GiB.
pub const MAX_SIGNATURE_BYTES: u64 = 1 << 30;

/// Most regions a partition may keep: the solver's node limit less the
/// start and the goal. The distance matrix of that many, `(MAX_REGIONS +
/// 2)^2` numbers, takes 3.2 GB; it is refused before it is allocated.
pub const MAX_REGIONS: usize = covertour::model::MAX_NODES - 2;

/// Bytes a candidate region costs beside its signature bits and sums (the
/// vector headers and the hash-table entry), for [`signature_bytes`].
const SIGNATURE_OVERHEAD_BYTES: usize = 128;

/// Raster columns scanned between two looks at the deadline.
const COLUMNS_PER_CHECK: usize = 1024;

/// Region pairs measured between two looks at the deadline.
const PAIRS_PER_CHECK: usize = 16;

/// Bytes one candidate region of the scan costs with `targets` targets and
/// `bits` signature bits.
pub fn signature_bytes(targets: usize, bits: usize) -> usize {
    2 * targets * std::mem::size_of::<f64>() + bits.div_ceil(64) * 8 + SIGNATURE_OVERHEAD_BYTES
}

/// One region `Q_j` of the partition.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    /// The signature: one support bit per target, then (levels refinement)
    /// one bit per level and target, level-major.
    pub signature: BitVec,
    /// The parent set `I_j`: targets whose support contains the region.
    pub parents: Vec<usize>,
    /// Its cells (linear raster indices, increasing).
    pub cells: Vec<u32>,
    /// Indices into `cells` of its boundary cells (4-neighbourhood).
    pub boundary: Vec<u32>,
}

impl Region {
    /// Area, square metres.
    pub fn area(&self, raster: &Raster) -> f64 {
        self.cells.len() as f64 * raster.resolution * raster.resolution
    }
}

/// The partition, `P` and `e_d`.
#[derive(Debug, Clone)]
pub struct Partition {
    /// The raster.
    pub raster: Raster,
    /// Region of each cell, or [`NO_REGION`].
    pub labels: Vec<u32>,
    /// The regions, in order of their first cell (row-major).
    pub regions: Vec<Region>,
    /// `probabilities[i][j] = P_ij`, the region average.
    pub probabilities: Vec<Vec<f64>>,
    /// `minima[i][j]`: the least `p_i` over the cell centres of `Q_j` (0 for
    /// a target outside the parent set).
    pub minima: Vec<Vec<f64>>,
    /// The refinement used.
    pub refinement: Refinement,
    /// The coverage model whose coefficients [`Partition::coefficients`]
    /// gives (the scene's).
    pub coverage_model: CoverageModel,
    /// Regions dropped as slivers, and their total area.
    pub dropped: (usize, f64),
    /// Regions below `planning.min_region_area` kept because a target needs
    /// them to reach delta (see the module documentation).
    pub kept_slivers: usize,
}

struct RowScan {
    labels: Vec<u32>,
    signatures: Vec<BitVec>,
    sums: Vec<Vec<f64>>,
    minima: Vec<Vec<f64>>,
}

impl Partition {
    /// Builds the partition of the scene under a reachability map.
    ///
    /// The levels of [`Refinement::Levels`] come from the scene
    /// (`planning.levels`).
    ///
    /// # Errors
    /// [`PlanError::RasterTooLarge`], [`PlanError::TooManySignatures`] and
    /// [`PlanError::TooManyRegions`] before the memory they name is
    /// allocated; [`PlanError::TimeLimit`] or [`PlanError::Interrupted`]
    /// when the deadline passes.
    pub fn build(
        scene: &Scene,
        map: &ReachabilityMap,
        deadline: &Deadline,
    ) -> Result<Partition, PlanError> {
        Partition::build_within(scene, map, deadline, MAX_SIGNATURE_BYTES)
    }

    /// [`Partition::build`] with a budget of `signature_budget` bytes for
    /// the candidate regions.
    fn build_within(
        scene: &Scene,
        map: &ReachabilityMap,
        deadline: &Deadline,
        signature_budget: u64,
    ) -> Result<Partition, PlanError> {
        let raster = covering_map(scene, map);
        let cell_count = raster.cell_count();
        if cell_count > scene.planning.max_raster_cells {
            return Err(PlanError::RasterTooLarge {
                resolution: raster.resolution,
                cells: cell_count,
                limit: scene.planning.max_raster_cells,
            });
        }
        let target_count = map.targets().len();
        let levels: &[f64] = match scene.planning.refinement {
            Refinement::Paper => &[],
            Refinement::Levels => &scene.planning.levels,
        };
        let bits = target_count * (1 + levels.len());
        let budget = SignatureBudget {
            held: AtomicUsize::new(0),
            limit: (signature_budget / signature_bytes(target_count, bits) as u64) as usize,
        };
        let too_many = || PlanError::TooManySignatures {
            budget: signature_budget,
            limit: budget.limit,
            targets: target_count,
            bytes: signature_bytes(target_count, bits),
            resolution: raster.resolution,
        };
        let scans: Vec<RowScan> = (0..raster.rows)
            .into_par_iter()
            .map(|row| scan_row(&raster, map, levels, bits, row, &budget, deadline))
            .collect::<Result<_, _>>()
            .map_err(|error| match error {
                ScanStop::Deadline(error) => error,
                ScanStop::Signatures => too_many(),
            })?;

        // Merge the rows' signatures into global regions, in row-major order
        // of first appearance (deterministic for any thread count).
        let mut index_of: HashMap<BitVec, u32> = HashMap::new();
        let mut signatures: Vec<BitVec> = Vec::new();
        let mut sums: Vec<Vec<f64>> = Vec::new();
        let mut minima: Vec<Vec<f64>> = Vec::new();
        let mut cells: Vec<Vec<u32>> = Vec::new();
        let mut labels = vec![NO_REGION; raster.rows * raster.columns];
        for (row, scan) in scans.into_iter().enumerate() {
            deadline.check(Stage::Partition)?;
            let mut global: Vec<u32> = Vec::with_capacity(scan.signatures.len());
            for ((signature, row_sums), row_minima) in
                scan.signatures.into_iter().zip(scan.sums).zip(scan.minima)
            {
                let next = signatures.len() as u32;
                let index = *index_of.entry(signature.clone()).or_insert(next);
                if index == next {
                    if !budget.take() {
                        return Err(too_many());
                    }
                    signatures.push(signature);
                    sums.push(vec![0.0; target_count]);
                    minima.push(vec![f64::INFINITY; target_count]);
                    cells.push(Vec::new());
                }
                for (total, value) in sums[index as usize].iter_mut().zip(row_sums) {
                    *total += value;
                }
                for (least, value) in minima[index as usize].iter_mut().zip(row_minima) {
                    *least = least.min(value);
                }
                global.push(index);
            }
            for (column, &local) in scan.labels.iter().enumerate() {
                if local != NO_REGION {
                    let cell = row * raster.columns + column;
                    let region = global[local as usize];
                    labels[cell] = region;
                    cells[region as usize].push(cell as u32);
                }
            }
        }
        drop(index_of);

        // The sums become the means P_ij; slivers are dropped unless a
        // target needs them.
        for (region_sums, region_cells) in sums.iter_mut().zip(&cells) {
            for sum in region_sums.iter_mut() {
                *sum /= region_cells.len() as f64;
            }
        }
        let cell_area = raster.resolution * raster.resolution;
        let mut keep: Vec<bool> = cells
            .iter()
            .map(|region_cells| {
                region_cells.len() as f64 * cell_area >= scene.planning.min_region_area
            })
            .collect();
        let coverage_model = scene.planning.coverage_model;
        let coefficients = match coverage_model {
            CoverageModel::Pose => &minima,
            CoverageModel::RegionAverage => &sums,
        };
        let kept_slivers =
            keep_needed_slivers(&mut keep, coefficients, target_count, scene.planning.delta);
        let regions_kept = keep.iter().filter(|&&kept| kept).count();
        if regions_kept > MAX_REGIONS {
            return Err(PlanError::TooManyRegions {
                regions: regions_kept,
                limit: MAX_REGIONS,
                resolution: raster.resolution,
                min_region_area: scene.planning.min_region_area,
            });
        }

        // Renumber the kept regions.
        let mut renumber = vec![NO_REGION; signatures.len()];
        let mut regions = Vec::with_capacity(regions_kept);
        let mut kept_means = Vec::with_capacity(regions_kept);
        let mut kept_minima = Vec::with_capacity(regions_kept);
        let mut dropped = (0, 0.0);
        for (index, ((((signature, region_cells), means), least), kept)) in signatures
            .into_iter()
            .zip(cells)
            .zip(sums)
            .zip(minima)
            .zip(keep)
            .enumerate()
        {
            if !kept {
                dropped.0 += 1;
                dropped.1 += region_cells.len() as f64 * cell_area;
                continue;
            }
            renumber[index] = regions.len() as u32;
            let parents = (0..target_count).filter(|&i| signature[i]).collect();
            kept_means.push(means);
            kept_minima.push(least);
            regions.push(Region {
                signature,
                parents,
                cells: region_cells,
                boundary: Vec::new(),
            });
        }
        for label in labels.iter_mut() {
            if *label != NO_REGION {
                *label = renumber[*label as usize];
            }
        }
        for region in regions.iter_mut() {
            region.boundary = boundary_cells(&raster, &labels, &region.cells);
        }
        let by_target = |rows: &[Vec<f64>]| -> Vec<Vec<f64>> {
            (0..target_count)
                .map(|target| rows.iter().map(|row| row[target]).collect())
                .collect()
        };
        Ok(Partition {
            raster,
            labels,
            regions,
            probabilities: by_target(&kept_means),
            minima: by_target(&kept_minima),
            refinement: scene.planning.refinement,
            coverage_model,
            dropped,
            kept_slivers,
        })
    }

    /// Number of regions.
    pub fn region_count(&self) -> usize {
        self.regions.len()
    }

    /// The region coefficients the plan counts on, `[target][region]`:
    /// [`Partition::minima`] under [`CoverageModel::Pose`],
    /// [`Partition::probabilities`] under [`CoverageModel::RegionAverage`].
    pub fn coefficients(&self) -> &[Vec<f64>] {
        match self.coverage_model {
            CoverageModel::Pose => &self.minima,
            CoverageModel::RegionAverage => &self.probabilities,
        }
    }

    /// `e_d(Q_j, Q_k)` for every pair, a symmetric matrix with a zero
    /// diagonal.
    ///
    /// # Errors
    /// [`PlanError::TimeLimit`] or [`PlanError::Interrupted`] when the
    /// deadline passes.
    pub fn region_distances(&self, deadline: &Deadline) -> Result<Vec<Vec<f64>>, PlanError> {
        let count = self.regions.len();
        let mut matrix = zero_matrix(count);
        self.fill_region_distances(&mut matrix, deadline)?;
        Ok(matrix)
    }

    /// Writes `e_d` into the first `count x count` block of a zeroed matrix
    /// whose rows have at least `count` entries (`count` regions): the upper
    /// triangle row by row in parallel, then its mirror.
    pub(crate) fn fill_region_distances(
        &self,
        matrix: &mut [Vec<f64>],
        deadline: &Deadline,
    ) -> Result<(), PlanError> {
        let count = self.regions.len();
        let tile = TILE_CELLS * self.raster.resolution;
        let tiled: Vec<TiledPoints> = self
            .regions
            .par_iter()
            .map(|region| {
                let points: Vec<Point> = region
                    .boundary
                    .iter()
                    .map(|&position| {
                        self.raster
                            .center_of(region.cells[position as usize] as usize)
                    })
                    .collect();
                TiledPoints::unweighted(&points, tile)
            })
            .collect();
        deadline.check(Stage::Distances)?;
        let adjacent = self.adjacent_pairs();
        matrix[..count]
            .par_iter_mut()
            .enumerate()
            .try_for_each(|(first, row)| {
                for second in first + 1..count {
                    if (second - first) % PAIRS_PER_CHECK == 1 {
                        deadline.check(Stage::Distances)?;
                    }
                    row[second] = if adjacent.contains(&(first as u32, second as u32)) {
                        // Two cells sharing an edge: the least distance
                        // between distinct cell centres.
                        self.raster.resolution
                    } else {
                        least_distance(&tiled[first], &tiled[second])
                    };
                }
                Ok::<(), PlanError>(())
            })?;
        for row in 1..count {
            let (above, below) = matrix.split_at_mut(row);
            for (column, upper) in above.iter().enumerate() {
                below[0][column] = upper[row];
            }
        }
        Ok(())
    }

    /// Pairs `(j, k)`, `j < k`, of regions with cells sharing an edge.
    pub fn adjacent_pairs(&self) -> HashSet<(u32, u32)> {
        let columns = self.raster.columns;
        let mut pairs = HashSet::new();
        for (cell, &label) in self.labels.iter().enumerate() {
            if label == NO_REGION {
                continue;
            }
            let right = (cell % columns + 1 < columns).then(|| self.labels[cell + 1]);
            let up = self.labels.get(cell + columns).copied();
            for other in [right, up].into_iter().flatten() {
                if other != NO_REGION && other != label {
                    pairs.insert((label.min(other), label.max(other)));
                }
            }
        }
        pairs
    }

    /// The least distance from a point to each region's cell centres.
    pub fn point_distances(&self, point: Point) -> Vec<f64> {
        self.regions
            .par_iter()
            .map(|region| {
                region
                    .cells
                    .iter()
                    .map(|&cell| self.raster.center_of(cell as usize).distance(point))
                    .fold(f64::INFINITY, f64::min)
            })
            .collect()
    }
}

/// A square matrix of zeros whose rows are allocated zeroed (pages are
/// touched only when written), not copied from one another: a matrix of
/// gigabytes costs no time before its first entry is computed.
pub(crate) fn zero_matrix(size: usize) -> Vec<Vec<f64>> {
    (0..size).map(|_| vec![0.0; size]).collect()
}

/// The raster covering the supports of a map's current beliefs.
fn covering_map(scene: &Scene, map: &ReachabilityMap) -> Raster {
    Raster::around_discs(
        map.targets()
            .iter()
            .map(|target| (target.center(), target.support().1)),
        scene.planning.resolution,
        scene.robot.base_area,
    )
}

/// The candidate regions the scan and the merge may hold (see
/// [`MAX_SIGNATURE_BYTES`]), counted across threads.
struct SignatureBudget {
    held: AtomicUsize,
    limit: usize,
}

impl SignatureBudget {
    /// Counts one more candidate region; `false` once the limit is passed.
    fn take(&self) -> bool {
        self.held.fetch_add(1, Ordering::Relaxed) < self.limit
    }
}

/// Why a row scan stopped.
enum ScanStop {
    /// The deadline passed.
    Deadline(PlanError),
    /// The candidate regions outgrew their budget.
    Signatures,
}

fn scan_row(
    raster: &Raster,
    map: &ReachabilityMap,
    levels: &[f64],
    bits: usize,
    row: usize,
    budget: &SignatureBudget,
    deadline: &Deadline,
) -> Result<RowScan, ScanStop> {
    let target_count = map.targets().len();
    let mut scan = RowScan {
        labels: vec![NO_REGION; raster.columns],
        signatures: Vec::new(),
        sums: Vec::new(),
        minima: Vec::new(),
    };
    let mut local: HashMap<BitVec, u32> = HashMap::new();
    let mut signature: BitVec = bitvec![0; bits];
    let mut values = vec![0.0; target_count];
    for column in 0..raster.columns {
        if column % COLUMNS_PER_CHECK == 0 {
            deadline
                .check(Stage::Partition)
                .map_err(ScanStop::Deadline)?;
        }
        let center = raster.center(row, column);
        signature.fill(false);
        let mut any = false;
        for (target, value) in values.iter_mut().enumerate() {
            *value = map.probability(target, center);
            if *value > 0.0 {
                any = true;
                signature.set(target, true);
                for (level_index, &level) in levels.iter().enumerate() {
                    if *value >= level {
                        signature.set(target_count * (1 + level_index) + target, true);
                    }
                }
            }
        }
        if !any {
            continue;
        }
        let index = match local.get(signature.as_bitslice()) {
            Some(&index) => index,
            None => {
                if !budget.take() {
                    return Err(ScanStop::Signatures);
                }
                let index = scan.signatures.len() as u32;
                local.insert(signature.clone(), index);
                scan.signatures.push(signature.clone());
                scan.sums.push(vec![0.0; target_count]);
                scan.minima.push(vec![f64::INFINITY; target_count]);
                index
            }
        };
        for (total, value) in scan.sums[index as usize].iter_mut().zip(&values) {
            *total += value;
        }
        for (least, &value) in scan.minima[index as usize].iter_mut().zip(&values) {
            *least = least.min(value);
        }
        scan.labels[column] = index;
    }
    Ok(scan)
}

/// Marks as kept, for every target that the kept regions cannot bring to
/// `delta`, the dropped regions (slivers) it needs: in decreasing order of
/// its coefficient `c_ij` (the coverage model's; ties to the lower index)
/// until `-sum ln(1 - c_ij) >= -ln(1 - delta)`, the demand in covertour's log form without its
/// tolerance (so that covertour accepts the target). A target that all its
/// slivers cannot bring to delta gets none: it is infeasible either way.
/// `coefficients[j][i]` is `c_ij`. Returns how many slivers were kept so.
fn keep_needed_slivers(
    keep: &mut [bool],
    coefficients: &[Vec<f64>],
    targets: usize,
    delta: f64,
) -> usize {
    let requirement = -(-delta).ln_1p();
    let log_of = |probability: f64| (-(-probability).ln_1p()).min(requirement);
    let mut restored = 0;
    for target in 0..targets {
        let mut total: f64 = coefficients
            .iter()
            .zip(keep.iter())
            .filter(|&(_, &kept)| kept)
            .map(|(row, _)| log_of(row[target]))
            .sum();
        if total >= requirement {
            continue;
        }
        let mut slivers: Vec<(f64, usize)> = coefficients
            .iter()
            .enumerate()
            .filter(|&(region, row)| !keep[region] && row[target] > 0.0)
            .map(|(region, row)| (row[target], region))
            .collect();
        let reachable = total + slivers.iter().map(|&(p, _)| log_of(p)).sum::<f64>();
        if reachable < requirement {
            continue;
        }
        slivers.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        for (probability, region) in slivers {
            keep[region] = true;
            restored += 1;
            total += log_of(probability);
            if total >= requirement {
                break;
            }
        }
    }
    restored
}

/// Positions (into `cells`) of the cells with a 4-neighbour outside the
/// region.
fn boundary_cells(raster: &Raster, labels: &[u32], cells: &[u32]) -> Vec<u32> {
    let columns = raster.columns;
    cells
        .iter()
        .enumerate()
        .filter(|&(_, &cell)| {
            let cell = cell as usize;
            let label = labels[cell];
            let (row, column) = (cell / columns, cell % columns);
            row == 0
                || column == 0
                || row + 1 == raster.rows
                || column + 1 == columns
                || labels[cell - 1] != label
                || labels[cell + 1] != label
                || labels[cell - columns] != label
                || labels[cell + columns] != label
        })
        .map(|(position, _)| position as u32)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(text: &str) -> Scene {
        Scene::from_toml(text, std::path::Path::new("test.rhtp")).unwrap()
    }

    const TWO_WEEDS: &str = "name = \"two\"\n[field]\nmin = [0.0, 0.0]\nmax = [1.0, 1.0]\n\
        [planning]\nresolution = 0.02\n[[targets]]\ncenter = [0.4, 0.5]\nradius = 0.2\n\
        [[targets]]\ncenter = [0.6, 0.5]\nradius = 0.2\n";

    #[test]
    fn candidate_regions_beyond_their_memory_budget_are_refused() {
        let scene = scene(TWO_WEEDS);
        let map = ReachabilityMap::initial(&scene, &Deadline::none()).unwrap();
        let full = Partition::build(&scene, &map, &Deadline::none()).unwrap();
        assert!(full.region_count() > 3);
        let bytes = signature_bytes(2, 4) as u64;
        let error = Partition::build_within(&scene, &map, &Deadline::none(), 3 * bytes)
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("more than 3 candidate regions")
                && error.contains("planning.resolution = 0.02"),
            "{error}"
        );
    }

    #[test]
    fn a_raster_beyond_the_budget_is_refused_before_it_is_allocated() {
        let mut scene = scene(TWO_WEEDS);
        let map = ReachabilityMap::initial(&scene, &Deadline::none()).unwrap();
        scene.planning.resolution = 1e-4;
        let error = Partition::build(&scene, &map, &Deadline::none())
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("planning.max_raster_cells = 4000000"),
            "{error}"
        );
    }

    #[test]
    fn slivers_are_kept_in_decreasing_probability_until_delta_is_reached() {
        // Region 0 is kept (0.5); the slivers 1..=3 have 0.2, 0.4, 0.3 for
        // target 0. delta = 0.7: 0.5 and 0.4 give 0.7 exactly, so region 2
        // alone is kept. Target 1 (only slivers of 0.1 each) cannot reach
        // delta even with all of them and keeps none.
        let means = vec![
            vec![0.5, 0.0],
            vec![0.2, 0.1],
            vec![0.4, 0.1],
            vec![0.3, 0.1],
        ];
        let mut keep = vec![true, false, false, false];
        let kept = keep_needed_slivers(&mut keep, &means, 2, 0.7 - 1e-12);
        assert_eq!(kept, 1);
        assert_eq!(keep, vec![true, false, true, false]);
        // A target already covered by the kept regions keeps nothing more.
        let mut keep = vec![true, false, false, false];
        assert_eq!(keep_needed_slivers(&mut keep, &means, 1, 0.5), 0);
        assert_eq!(keep, vec![true, false, false, false]);
    }

    #[test]
    fn a_certain_sliver_is_kept_for_delta_one() {
        let means = vec![vec![0.9], vec![1.0], vec![0.95]];
        let mut keep = vec![true, false, false];
        assert_eq!(keep_needed_slivers(&mut keep, &means, 1, 1.0), 1);
        assert_eq!(keep, vec![true, true, false]);
    }
}
