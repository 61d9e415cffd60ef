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
//! against [`MAX_REGIONS`] before their boundaries and the distances are
//! made (handed to the solver lazily, [`crate::distances::RegionOracle`],
//! or as the `(regions + 2)^2` matrix of `rhtp export`). Every row of the scan and of
//! the distances looks at the [`Deadline`].
//!
//! `P_ij` is the mean of `p_i` over the cells of `Q_j` (all cells have the
//! same area); [`Partition::minima`] holds the least `p_i` over its cell
//! centres, the coefficient of [`CoverageModel::Pose`] (every pose the pose
//! search may pick in `Q_j` is a cell centre of `Q_j`, so it achieves at
//! least that). [`Partition::coefficients`] is the matrix of the scene's
//! coverage model; slivers are kept by it. `e_d(Q_j, Q_k)` is the least
//! distance between a cell centre of `Q_j` and one of `Q_k`, exactly
//! (bit for bit the brute-force minimum over every pair of cells:
//! [`crate::nearest::least_cell_distance`]).
//!
//! The scan holds each candidate region's signature sparsely, as the list
//! of its set bits, with a sum and a least probability for its parents
//! only: a cell covered by `k` targets costs `O(k)` whatever the number of
//! targets of the scene, and a target is evaluated only in the columns of
//! a row that its support can reach.

use std::collections::{HashMap, HashSet};
use std::hash::{BuildHasherDefault, Hasher};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::OnceLock;

use bitvec::prelude::*;
use rayon::prelude::*;

use crate::coverage::CoverageModel;
use crate::deadline::{Deadline, Stage};
use crate::error::PlanError;
use crate::geometry::Point;
use crate::nearest::{
    least_cell_distance, least_cell_pair, least_free_distance, CellLines, TiledPoints,
};
use crate::obstacles::Obstacles;
use crate::ptrm::ReachabilityMap;
use crate::raster::Raster;
use crate::refinement::Refinement;
use crate::scene::Scene;

/// Label of a cell that belongs to no region.
pub const NO_REGION: u32 = u32::MAX;

/// Memory the partition may spend on candidate regions (distinct
/// signatures, before slivers are dropped: each holds its sparse signature
/// and one probability sum and one least probability per parent, see
/// `candidate_bytes`), counted over the rows' scans and the merged
/// regions together: 128 MiB, half of the 256 MiB a plan may need in all
/// (issue 11). A window of up to 28 targets (the densest view of a
/// generated field at 5 weeds per square metre) holds well under 1 MiB of
/// them; a 1 m x 1 m scene of thousands of targets reaches the budget after
/// a few hundred cells and is refused at once.
pub const MAX_SIGNATURE_BYTES: u64 = 128 << 20;

/// Most regions a partition may keep: the solver's node limit less the
/// start and the goal. The distance matrix of that many, `(MAX_REGIONS +
/// 2)^2` numbers, takes 3.2 GB; it is refused before it is allocated.
pub const MAX_REGIONS: usize = covertour::model::MAX_NODES - 2;

/// Bytes a candidate region costs beside its signature and sums (the
/// vector headers and the hash-table entry), for [`candidate_bytes`].
const SIGNATURE_OVERHEAD_BYTES: usize = 128;

/// Raster columns scanned between two looks at the deadline.
const COLUMNS_PER_CHECK: usize = 1024;

/// Region pairs measured between two looks at the deadline.
const PAIRS_PER_CHECK: usize = 64;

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
    /// The candidate regions the rows' scans and the merge held, and their
    /// bytes as counted against [`MAX_SIGNATURE_BYTES`].
    pub candidates: (usize, u64),
    /// The scene's obstacles: cells whose centre lies in one (boundary
    /// included) belong to no region, and `e_d` is the geodesic distance
    /// around them.
    pub obstacles: Obstacles,
}

/// A sparse signature: the indices of its set bits (see [`Region::signature`]),
/// increasing. A cell covered by `k` targets has at most `k (1 + levels)`
/// of them, whatever the number of targets of the scene.
type SparseSignature = Box<[u32]>;

/// Candidate regions by their signature. The maps are only looked up and
/// filled, never iterated, so their hasher changes no result; SipHash, the
/// standard one, is built to resist chosen keys, which signatures are not,
/// and took about 3 % of a profile of 1 m x 1 m plans at 1 cm.
type SignatureMap = HashMap<SparseSignature, u32, BuildHasherDefault<SignatureHasher>>;

/// A multiply-and-rotate hasher over 64-bit words (signatures are slices
/// of `u32` bit indices, hashed as their bytes and their length).
#[derive(Default)]
struct SignatureHasher(u64);

/// An odd constant of mixed bits (the golden ratio's fraction).
const SIGNATURE_HASH_FACTOR: u64 = 0x9e37_79b9_7f4a_7c15;

impl SignatureHasher {
    fn mix(&mut self, word: u64) {
        self.0 = (self.0.rotate_left(23) ^ word).wrapping_mul(SIGNATURE_HASH_FACTOR);
    }
}

impl Hasher for SignatureHasher {
    fn write(&mut self, bytes: &[u8]) {
        let mut chunks = bytes.chunks_exact(8);
        for chunk in &mut chunks {
            let mut word = [0; 8];
            word.copy_from_slice(chunk);
            self.mix(u64::from_le_bytes(word));
        }
        let rest = chunks.remainder();
        if !rest.is_empty() {
            let mut word = [0; 8];
            word[..rest.len()].copy_from_slice(rest);
            self.mix(u64::from_le_bytes(word) ^ ((rest.len() as u64) << 59));
        }
    }

    fn write_usize(&mut self, value: usize) {
        self.mix(value as u64);
    }

    fn finish(&self) -> u64 {
        // The high bits select a bucket group: fold them into the low ones.
        self.0 ^ (self.0 >> 29)
    }
}

/// The candidate regions of one raster row (or of the whole raster, once
/// merged): each with its sparse signature, and the sum and the least of
/// `p_i` over its cells for each of its parents (the signature's support
/// bits, increasing), nothing for the other targets (their `p_i` is 0).
#[derive(Default)]
struct Candidates {
    signatures: Vec<SparseSignature>,
    sums: Vec<Vec<f64>>,
    minima: Vec<Vec<f64>>,
}

impl Candidates {
    /// Adds a candidate region with no cells yet; its index.
    fn push(&mut self, signature: SparseSignature, parents: usize) -> u32 {
        let index = self.signatures.len() as u32;
        self.signatures.push(signature);
        self.sums.push(vec![0.0; parents]);
        self.minima.push(vec![f64::INFINITY; parents]);
        index
    }

    /// Adds the values of the parents of candidate `index` (a cell's, or a
    /// row's sums and minima).
    fn add(&mut self, index: u32, sums: &[f64], minima: &[f64]) {
        for (total, value) in self.sums[index as usize].iter_mut().zip(sums) {
            *total += value;
        }
        for (least, value) in self.minima[index as usize].iter_mut().zip(minima) {
            *least = least.min(*value);
        }
    }
}

struct RowScan {
    labels: Vec<u32>,
    candidates: Candidates,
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
            held: AtomicU64::new(0),
            candidates: AtomicUsize::new(0),
            limit: signature_budget,
        };
        let too_many = || PlanError::TooManySignatures {
            budget: signature_budget,
            limit: budget.candidates.load(Ordering::Relaxed),
            targets: target_count,
            bytes: (budget.held.load(Ordering::Relaxed)
                / budget.candidates.load(Ordering::Relaxed).max(1) as u64)
                as usize,
            resolution: raster.resolution,
        };
        let scans: Vec<RowScan> = (0..raster.rows)
            .into_par_iter()
            .map(|row| {
                scan_row(
                    &raster,
                    map,
                    levels,
                    &scene.obstacles,
                    row,
                    &budget,
                    deadline,
                )
            })
            .collect::<Result<_, _>>()
            .map_err(|error| match error {
                ScanStop::Deadline(error) => error,
                ScanStop::Signatures => too_many(),
            })?;

        // Merge the rows' signatures into global regions, in row-major order
        // of first appearance (deterministic for any thread count).
        let mut index_of: SignatureMap = SignatureMap::default();
        let mut merged = Candidates::default();
        let mut cells: Vec<Vec<u32>> = Vec::new();
        let mut labels = vec![NO_REGION; raster.rows * raster.columns];
        for (row, scan) in scans.into_iter().enumerate() {
            deadline.check(Stage::Partition)?;
            let mut global: Vec<u32> = Vec::with_capacity(scan.candidates.signatures.len());
            let Candidates {
                signatures,
                sums,
                minima,
            } = scan.candidates;
            for ((signature, row_sums), row_minima) in signatures.into_iter().zip(sums).zip(minima)
            {
                let index = match index_of.get(&signature) {
                    Some(&index) => index,
                    None => {
                        if !budget.take(candidate_bytes(&signature, row_sums.len())) {
                            return Err(too_many());
                        }
                        let index = merged.push(signature.clone(), row_sums.len());
                        index_of.insert(signature, index);
                        cells.push(Vec::new());
                        index
                    }
                };
                merged.add(index, &row_sums, &row_minima);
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
        let Candidates {
            signatures,
            mut sums,
            minima,
        } = merged;
        // The parents of every candidate: its signature's support bits.
        let parents_of: Vec<Vec<usize>> = signatures
            .iter()
            .map(|signature| {
                signature
                    .iter()
                    .map(|&bit| bit as usize)
                    .take_while(|&bit| bit < target_count)
                    .collect()
            })
            .collect();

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
        let kept_slivers = keep_needed_slivers(
            &mut keep,
            &parents_of,
            coefficients,
            target_count,
            scene.planning.delta,
        );
        let regions_kept = keep.iter().filter(|&&kept| kept).count();
        if regions_kept > MAX_REGIONS {
            return Err(PlanError::TooManyRegions {
                regions: regions_kept,
                limit: MAX_REGIONS,
                resolution: raster.resolution,
                min_region_area: scene.planning.min_region_area,
            });
        }

        // Renumber the kept regions; the matrices P and minima get a zero
        // for every target outside a region's parent set.
        let mut renumber = vec![NO_REGION; signatures.len()];
        let mut regions = Vec::with_capacity(regions_kept);
        let mut probabilities = vec![vec![0.0; regions_kept]; target_count];
        let mut least_probabilities = vec![vec![0.0; regions_kept]; target_count];
        let mut dropped = (0, 0.0);
        for (index, (((((signature, parents), region_cells), means), least), kept)) in signatures
            .into_iter()
            .zip(parents_of)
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
            let region = regions.len();
            renumber[index] = region as u32;
            for ((&target, mean), least) in parents.iter().zip(means).zip(least) {
                probabilities[target][region] = mean;
                least_probabilities[target][region] = least;
            }
            let mut bits_set: BitVec = bitvec![0; bits];
            for &bit in signature.iter() {
                bits_set.set(bit as usize, true);
            }
            regions.push(Region {
                signature: bits_set,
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
        Ok(Partition {
            raster,
            labels,
            regions,
            probabilities,
            minima: least_probabilities,
            refinement: scene.planning.refinement,
            coverage_model,
            dropped,
            kept_slivers,
            candidates: (
                budget.candidates.load(Ordering::Relaxed),
                budget.held.load(Ordering::Relaxed),
            ),
            obstacles: scene.obstacles.clone(),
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
        let mut matrix = vec![0.0; count * count];
        let shapes = self.region_shapes(deadline)?;
        self.fill_region_distances(&mut matrix, count, &shapes, deadline)?;
        Ok(matrix.chunks(count.max(1)).map(<[f64]>::to_vec).collect())
    }

    /// How each region reaches the obstacles' corners, for the geodesic
    /// distances; `None` without obstacles.
    ///
    /// # Errors
    /// [`PlanError::TimeLimit`] or [`PlanError::Interrupted`] when the
    /// deadline passes.
    pub fn corner_reach(&self, deadline: &Deadline) -> Result<Option<CornerReach>, PlanError> {
        if self.obstacles.is_empty() {
            return Ok(None);
        }
        let obstacles = &self.obstacles;
        let corners = obstacles.corners();
        let per_region: Vec<(Vec<f64>, (Point, Point))> = self
            .regions
            .par_iter()
            .map(|region| {
                deadline.check(Stage::Distances)?;
                let points: Vec<Point> = region
                    .cells
                    .iter()
                    .map(|&cell| self.raster.center_of(cell as usize))
                    .collect();
                let low = points
                    .iter()
                    .fold(Point::new(f64::INFINITY, f64::INFINITY), |low, point| {
                        Point::new(low.x.min(point.x), low.y.min(point.y))
                    });
                let high = points.iter().fold(
                    Point::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
                    |high, point| Point::new(high.x.max(point.x), high.y.max(point.y)),
                );
                // The nearest cell seen from each corner.
                let mut scratch = Vec::with_capacity(points.len());
                let near: Vec<f64> = corners
                    .iter()
                    .map(|&corner| {
                        least_visible(obstacles, corner, &points, (low, high), &mut scratch)
                    })
                    .collect();
                let via: Vec<f64> = (0..corners.len())
                    .map(|target| {
                        near.iter()
                            .enumerate()
                            .map(|(source, &length)| {
                                length + obstacles.corner_distance(source, target)
                            })
                            .fold(f64::INFINITY, f64::min)
                    })
                    .collect();
                Ok((via, (low, high)))
            })
            .collect::<Result<_, PlanError>>()?;
        let mut reach = CornerReach {
            via: Vec::with_capacity(per_region.len()),
            tiles: (0..per_region.len()).map(|_| OnceLock::new()).collect(),
            boxes: Vec::with_capacity(per_region.len()),
        };
        for (via, bounds) in per_region {
            reach.via.push(via);
            reach.boxes.push(bounds);
        }
        Ok(Some(reach))
    }

    /// What the region distances need of each region, built once: its
    /// outline ([`CellLines`]), how it reaches the obstacles' corners
    /// ([`Partition::corner_reach`], with obstacles) and which regions it
    /// touches ([`Partition::adjacent_pairs`]).
    ///
    /// # Errors
    /// [`PlanError::TimeLimit`] or [`PlanError::Interrupted`] when the
    /// deadline passes.
    pub fn region_shapes(&self, deadline: &Deadline) -> Result<RegionShapes, PlanError> {
        let reach = self.corner_reach(deadline)?;
        let outlines: Vec<CellLines> = self
            .regions
            .par_iter()
            .map(|region| {
                CellLines::new(
                    region.cells.iter().map(|&cell| cell as usize),
                    self.raster.columns,
                )
            })
            .collect();
        deadline.check(Stage::Distances)?;
        // With obstacles a thin wall may stand between two neighbours: a
        // pair of regions counts as adjacent only through two cells whose
        // segment is free.
        let neighbours = if reach.is_none() {
            self.region_neighbours(|_, _| true)
        } else {
            self.region_neighbours(|from, to| {
                self.obstacles
                    .segment_free(self.raster.center_of(from), self.raster.center_of(to))
            })
        };
        deadline.check(Stage::Distances)?;
        Ok(RegionShapes {
            outlines,
            reach,
            neighbours,
        })
    }

    /// `e_d(Q_first, Q_second)`, `first != second`, from the regions'
    /// [`RegionShapes`]: the one measure of a region pair, which both the
    /// full matrix ([`crate::distances::RegionOracle::dense_matrix`]) and the lazy
    /// oracle ([`crate::distances::RegionOracle`]) use.
    ///
    /// Two regions with cells sharing an edge are at the least distance
    /// between distinct cell centres, `raster.resolution`. With obstacles
    /// the value is the least geodesic distance over the regions' cell
    /// pairs: the least straight distance over the pairs whose segment is
    /// free, or the least `d_j(v) + d_k(v)` over the corners `v`, whichever
    /// is less (a shortest path that is not straight turns at a corner). A
    /// pair of regions whose bounding box meets no obstacle's has every
    /// segment free and is measured as without obstacles.
    pub fn region_pair_distance(&self, shapes: &RegionShapes, first: usize, second: usize) -> f64 {
        if shapes.touching(first, second) == Some(true) {
            return self.raster.resolution;
        }
        let outlines = &shapes.outlines;
        let Some(reach) = shapes.reach.as_ref() else {
            return least_cell_distance(&self.raster, &outlines[first], &outlines[second]);
        };
        let (low_a, high_a) = reach.boxes[first];
        let (low_b, high_b) = reach.boxes[second];
        let low = Point::new(low_a.x.min(low_b.x), low_a.y.min(low_b.y));
        let high = Point::new(high_a.x.max(high_b.x), high_a.y.max(high_b.y));
        if !self.obstacles.meets_box(low, high) {
            return least_cell_distance(&self.raster, &outlines[first], &outlines[second]);
        }
        let (straight, near_a, near_b) =
            least_cell_pair(&self.raster, &outlines[first], &outlines[second]);
        // A free nearest pair is the answer: no geodesic is shorter than
        // the straight least.
        if self.obstacles.segment_free(near_a, near_b) {
            return straight;
        }
        let through_corner = reach.via[first]
            .iter()
            .zip(&reach.via[second])
            .map(|(a, b)| a + b)
            .fold(f64::INFINITY, f64::min);
        // One convex obstacle blocking every segment between the regions'
        // boxes leaves no free straight pair (the search below would return
        // its upper bound, `through_corner`).
        if through_corner <= straight
            || self
                .obstacles
                .blocks_boxes(reach.boxes[first], reach.boxes[second])
        {
            through_corner
        } else {
            least_free_distance(
                self.region_tiles(reach, first),
                self.region_tiles(reach, second),
                (straight, through_corner),
                &self.obstacles,
            )
        }
    }

    /// Writes `e_d` ([`Partition::region_pair_distance`]) into the first
    /// `count x count` block of a row-major matrix whose rows have
    /// `stride >= count` entries (`count` regions; the planner's matrix has
    /// two more rows and columns, for the start and the goal): the upper
    /// triangle row by row in parallel, then its mirror; the diagonal is
    /// set to 0.
    pub(crate) fn fill_region_distances(
        &self,
        matrix: &mut [f64],
        stride: usize,
        shapes: &RegionShapes,
        deadline: &Deadline,
    ) -> Result<(), PlanError> {
        let count = self.regions.len();
        debug_assert!(stride >= count && matrix.len() >= count * stride);
        matrix
            .par_chunks_mut(stride.max(1))
            .take(count)
            .enumerate()
            .try_for_each(|(first, row)| {
                row[first] = 0.0;
                for (second, entry) in row.iter_mut().enumerate().take(count).skip(first + 1) {
                    if (second - first) % PAIRS_PER_CHECK == 1 {
                        deadline.check(Stage::Distances)?;
                    }
                    *entry = self.region_pair_distance(shapes, first, second);
                }
                Ok::<(), PlanError>(())
            })?;
        for row in 1..count {
            for column in 0..row {
                matrix[row * stride + column] = matrix[column * stride + row];
            }
        }
        Ok(())
    }

    /// A region's cell centres in tiles of [`REGION_TILE_CELLS`] cells,
    /// for the search of a free pair ([`least_free_distance`]); built once,
    /// by the first region pair that needs it.
    fn region_tiles<'a>(&self, reach: &'a CornerReach, region: usize) -> &'a TiledPoints {
        reach.tiles[region].get_or_init(|| {
            let points: Vec<Point> = self.regions[region]
                .cells
                .iter()
                .map(|&cell| self.raster.center_of(cell as usize))
                .collect();
            TiledPoints::unweighted(&points, REGION_TILE_CELLS * self.raster.resolution)
        })
    }

    /// Pairs `(j, k)`, `j < k`, of regions with cells sharing an edge.
    pub fn adjacent_pairs(&self) -> HashSet<(u32, u32)> {
        self.adjacent_pairs_where(|_, _| true)
    }

    /// [`Partition::adjacent_pairs`] through the pairs of cells (linear
    /// indices) that `admit` admits.
    fn adjacent_pairs_where(&self, admit: impl Fn(usize, usize) -> bool) -> HashSet<(u32, u32)> {
        let mut pairs = HashSet::new();
        self.touching_cells(|cell, neighbour, low, high| {
            if admit(cell, neighbour) {
                pairs.insert((low, high));
            }
        });
        pairs
    }

    /// Calls `visit(cell, neighbour, low, high)` for every two cells sharing
    /// an edge (a cell and the one to its right or above it) in regions
    /// `low < high`.
    fn touching_cells(&self, mut visit: impl FnMut(usize, usize, u32, u32)) {
        let columns = self.raster.columns;
        for (cell, &label) in self.labels.iter().enumerate() {
            if label == NO_REGION {
                continue;
            }
            let right = (cell % columns + 1 < columns).then(|| (cell + 1, self.labels[cell + 1]));
            let up = self
                .labels
                .get(cell + columns)
                .map(|&other| (cell + columns, other));
            for (neighbour, other) in [right, up].into_iter().flatten() {
                if other != NO_REGION && other != label {
                    visit(cell, neighbour, label.min(other), label.max(other));
                }
            }
        }
    }

    /// Each region's neighbours (the regions with a cell sharing an edge
    /// with one of its cells), increasing, each with whether `admit`
    /// admits one of those pairs of cells (linear indices).
    fn region_neighbours(&self, admit: impl Fn(usize, usize) -> bool) -> Vec<Vec<(u32, bool)>> {
        let mut pairs: Vec<(u32, u32, bool)> = Vec::new();
        self.touching_cells(|cell, neighbour, low, high| {
            // Cells along a shared edge repeat the pair of the cell before.
            if let Some(last) = pairs.last_mut() {
                if (last.0, last.1) == (low, high) && last.2 {
                    return;
                }
                if (last.0, last.1) == (low, high) {
                    last.2 = admit(cell, neighbour);
                    return;
                }
            }
            pairs.push((low, high, admit(cell, neighbour)));
        });
        pairs.sort_unstable();
        let mut neighbours = vec![Vec::new(); self.regions.len()];
        // Sorted, a pair's admitted entry (`true`) comes last.
        for (index, &(low, high, admitted)) in pairs.iter().enumerate() {
            if pairs
                .get(index + 1)
                .is_some_and(|next| (next.0, next.1) == (low, high))
            {
                continue;
            }
            neighbours[low as usize].push((high, admitted));
            neighbours[high as usize].push((low, admitted));
        }
        for list in &mut neighbours {
            list.sort_unstable();
        }
        neighbours
    }

    /// The least travel distance from a point to each region's cell
    /// centres: straight without obstacles, geodesic with them (`reach`
    /// from [`Partition::corner_reach`]).
    pub fn point_distances(&self, point: Point, reach: Option<&CornerReach>) -> Vec<f64> {
        let Some(reach) = reach else {
            return self
                .regions
                .par_iter()
                .map(|region| {
                    region
                        .cells
                        .iter()
                        .map(|&cell| self.raster.center_of(cell as usize).distance(point))
                        .fold(f64::INFINITY, f64::min)
                })
                .collect();
        };
        let seen = self.obstacles.visible_corners(point);
        self.regions
            .par_iter()
            .enumerate()
            .map(|(index, region)| {
                let points: Vec<Point> = region
                    .cells
                    .iter()
                    .map(|&cell| self.raster.center_of(cell as usize))
                    .collect();
                let straight = least_visible(
                    &self.obstacles,
                    point,
                    &points,
                    reach.boxes[index],
                    &mut Vec::with_capacity(points.len()),
                );
                seen.iter()
                    .map(|&(corner, length)| length + reach.via[index][corner])
                    .fold(straight, f64::min)
            })
            .collect()
    }
}

/// Edge of a tile of a region's cells in the geodesic `e_d`, in cells.
const REGION_TILE_CELLS: f64 = 8.0;

/// How the regions reach the obstacles' corners ([`Partition::corner_reach`]).
#[derive(Debug, Clone)]
pub struct CornerReach {
    /// `via[region][corner]`: the least travel distance from a cell of the
    /// region to the corner.
    pub via: Vec<Vec<f64>>,
    /// Each region's cell centres, in tiles, built when a region pair
    /// first needs them ([`Partition::region_tiles`]).
    tiles: Vec<OnceLock<TiledPoints>>,
    /// Each region's bounding box of cell centres.
    boxes: Vec<(Point, Point)>,
}

/// What the region distances need of each region, built once
/// ([`Partition::region_shapes`]) and read by every pair
/// ([`Partition::region_pair_distance`]).
#[derive(Debug)]
pub struct RegionShapes {
    /// Each region's cells as runs along rows and columns.
    outlines: Vec<CellLines>,
    /// How the regions reach the obstacles' corners (`None` without
    /// obstacles).
    reach: Option<CornerReach>,
    /// Each region's neighbours, increasing: the regions with a cell
    /// sharing an edge with one of its cells, each with whether the pair
    /// is adjacent (without obstacles always; with obstacles when the
    /// segment between two such cells is free).
    neighbours: Vec<Vec<(u32, bool)>>,
}

impl RegionShapes {
    /// Whether two distinct regions have cells sharing an edge: `None`
    /// when they have not, else whether they are adjacent (with obstacles
    /// only through a free segment between two such cells), at distance
    /// `raster.resolution`.
    pub fn touching(&self, first: usize, second: usize) -> Option<bool> {
        let list = &self.neighbours[first];
        list.binary_search_by_key(&(second as u32), |&(other, _)| other)
            .ok()
            .map(|position| list[position].1)
    }

    /// How the regions reach the obstacles' corners (`None` without
    /// obstacles).
    pub fn corner_reach(&self) -> Option<&CornerReach> {
        self.reach.as_ref()
    }
}

/// The least straight distance from `from` to a point of `points` whose
/// segment to it is free (infinite if none); `bounds` is the points'
/// bounding box. The points are tested nearest first, so the first free
/// one is the answer: the nearest untested one is looked for
/// [`VISIBLE_SCAN_TESTS`] times, and after that many blocked points the
/// rest are sorted. When the nearest point is blocked, the box is asked
/// first whether one convex obstacle blocks all of it
/// ([`Obstacles::blocks_boxes`]). `squared` is scratch space.
pub(crate) fn least_visible(
    obstacles: &Obstacles,
    from: Point,
    points: &[Point],
    bounds: (Point, Point),
    squared: &mut Vec<f64>,
) -> f64 {
    // Squared distances, one square root at the end: the root is monotone,
    // so the answer is the least `Point::distance` bit for bit.
    squared.clear();
    let mut nearest = (f64::INFINITY, usize::MAX);
    for (index, point) in points.iter().enumerate() {
        let (dx, dy) = (point.x - from.x, point.y - from.y);
        let value = dx * dx + dy * dy;
        if value < nearest.0 {
            nearest = (value, index);
        }
        squared.push(value);
    }
    for test in 0..VISIBLE_SCAN_TESTS {
        let (value, index) = nearest;
        if value == f64::INFINITY {
            return f64::INFINITY;
        }
        if obstacles.segment_free(points[index], from) {
            return value.sqrt();
        }
        if test == 0 && obstacles.blocks_boxes((from, from), bounds) {
            return f64::INFINITY;
        }
        squared[index] = f64::INFINITY;
        nearest = (f64::INFINITY, usize::MAX);
        for (index, &value) in squared.iter().enumerate() {
            if value < nearest.0 {
                nearest = (value, index);
            }
        }
    }
    let mut order: Vec<(f64, usize)> = squared
        .iter()
        .enumerate()
        .filter(|&(_, &value)| value < f64::INFINITY)
        .map(|(index, &value)| (value, index))
        .collect();
    order.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
    order
        .into_iter()
        .find(|&(_, index)| obstacles.segment_free(points[index], from))
        .map_or(f64::INFINITY, |(value, _)| value.sqrt())
}

/// Blocked points after which [`least_visible`] sorts the rest by
/// distance rather than looking for the nearest one at a time.
const VISIBLE_SCAN_TESTS: usize = 8;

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

/// The memory the candidate regions of the scan and the merge may hold
/// (see [`MAX_SIGNATURE_BYTES`]), counted across threads.
struct SignatureBudget {
    /// Bytes held.
    held: AtomicU64,
    /// Candidate regions held.
    candidates: AtomicUsize,
    /// The most bytes allowed.
    limit: u64,
}

impl SignatureBudget {
    /// Counts one more candidate region of `bytes`; `false` once the
    /// limit is passed.
    fn take(&self, bytes: usize) -> bool {
        self.candidates.fetch_add(1, Ordering::Relaxed);
        self.held.fetch_add(bytes as u64, Ordering::Relaxed) + bytes as u64 <= self.limit
    }
}

/// Bytes one candidate region costs: its sparse signature, a sum and a
/// least probability per parent, and [`SIGNATURE_OVERHEAD_BYTES`].
fn candidate_bytes(signature: &[u32], parents: usize) -> usize {
    std::mem::size_of_val(signature)
        + 2 * parents * std::mem::size_of::<f64>()
        + SIGNATURE_OVERHEAD_BYTES
}

/// Why a row scan stopped.
enum ScanStop {
    /// The deadline passed.
    Deadline(PlanError),
    /// The candidate regions outgrew their budget.
    Signatures,
}

/// The columns `[first, end)` of a raster row whose cell centres may lie
/// inside the disc of radius `outer` around `center`, with a margin of a
/// cell all round, so that rounding cannot leave out a cell with `p_i > 0`
/// (every cell outside is farther than `outer`, the support's outer radius,
/// where `p_i` is 0).
fn columns_near(raster: &Raster, row_y: f64, center: Point, outer: f64) -> (usize, usize) {
    let outer = outer + raster.resolution;
    let across = row_y - center.y;
    let room = outer * outer - across * across;
    if room <= 0.0 {
        return (0, 0);
    }
    let half = room.sqrt();
    let to_column = |x: f64| x / raster.resolution - raster.first_column as f64 - 0.5;
    let first = (to_column(center.x - half).floor() - 1.0).max(0.0);
    let end = (to_column(center.x + half).ceil() + 2.0).min(raster.columns as f64);
    if end <= first {
        (0, 0)
    } else {
        (first as usize, end as usize)
    }
}

fn scan_row(
    raster: &Raster,
    map: &ReachabilityMap,
    levels: &[f64],
    obstacles: &Obstacles,
    row: usize,
    budget: &SignatureBudget,
    deadline: &Deadline,
) -> Result<RowScan, ScanStop> {
    let target_count = map.targets().len();
    let mut scan = RowScan {
        labels: vec![NO_REGION; raster.columns],
        candidates: Candidates::default(),
    };
    // The targets whose support may reach this row, with the columns it
    // may reach: elsewhere in the row their p_i is 0.
    let row_y = raster.center(row, 0).y;
    let near: Vec<(usize, usize, usize)> = map
        .targets()
        .iter()
        .enumerate()
        .filter_map(|(target, target_map)| {
            let (first, end) =
                columns_near(raster, row_y, target_map.center(), target_map.support().1);
            (first < end).then_some((target, first, end))
        })
        .collect();
    let mut local: SignatureMap = SignatureMap::default();
    let mut signature: Vec<u32> = Vec::new();
    let mut values: Vec<(u32, f64)> = Vec::new();
    let mut parent_values: Vec<f64> = Vec::new();
    let mut previous: Option<u32> = None;
    for column in 0..raster.columns {
        if column % COLUMNS_PER_CHECK == 0 {
            deadline
                .check(Stage::Partition)
                .map_err(ScanStop::Deadline)?;
        }
        let center = raster.center(row, column);
        if !obstacles.is_empty() && !obstacles.is_free(center) {
            // Not a free base position: no region holds it.
            previous = None;
            continue;
        }
        values.clear();
        for &(target, first, end) in &near {
            if column < first || column >= end {
                continue;
            }
            let value = map.probability(target, center);
            if value > 0.0 {
                values.push((target as u32, value));
            }
        }
        if values.is_empty() {
            previous = None;
            continue;
        }
        // The set bits in increasing order: the support bits, then each
        // level's bits (level-major), as in Region::signature.
        signature.clear();
        signature.extend(values.iter().map(|&(target, _)| target));
        for (level_index, &level) in levels.iter().enumerate() {
            let offset = (target_count * (1 + level_index)) as u32;
            signature.extend(
                values
                    .iter()
                    .filter(|&&(_, value)| value >= level)
                    .map(|&(target, _)| offset + target),
            );
        }
        let same_as_previous =
            previous.is_some_and(|index| *scan.candidates.signatures[index as usize] == *signature);
        let index = match previous {
            Some(index) if same_as_previous => index,
            _ => match local.get(signature.as_slice()) {
                Some(&index) => index,
                None => {
                    if !budget.take(candidate_bytes(&signature, values.len())) {
                        return Err(ScanStop::Signatures);
                    }
                    let boxed: SparseSignature = signature.as_slice().into();
                    let index = scan.candidates.push(boxed.clone(), values.len());
                    local.insert(boxed, index);
                    index
                }
            },
        };
        parent_values.clear();
        parent_values.extend(values.iter().map(|&(_, value)| value));
        scan.candidates.add(index, &parent_values, &parent_values);
        scan.labels[column] = index;
        previous = Some(index);
    }
    Ok(scan)
}

/// Marks as kept, for every target that the kept regions cannot bring to
/// `delta`, the dropped regions (slivers) it needs: in decreasing order of
/// its coefficient `c_ij` (the coverage model's; ties to the lower index)
/// until `-sum ln(1 - c_ij) >= -ln(1 - delta)`, the demand in covertour's log form without its
/// tolerance (so that covertour accepts the target). A target that all its
/// slivers cannot bring to delta gets none: it is infeasible either way.
/// Region `j` has the parents `parents[j]` (increasing) and the
/// coefficients `coefficients[j][k]` of its parent `parents[j][k]`; every
/// other target's `c_ij` is 0. Returns how many slivers were kept so.
fn keep_needed_slivers(
    keep: &mut [bool],
    parents: &[Vec<usize>],
    coefficients: &[Vec<f64>],
    targets: usize,
    delta: f64,
) -> usize {
    let requirement = -(-delta).ln_1p();
    let log_of = |probability: f64| (-(-probability).ln_1p()).min(requirement);
    // Each target's regions and coefficients, in region order.
    let mut by_target: Vec<Vec<(usize, f64)>> = vec![Vec::new(); targets];
    for (region, (region_parents, values)) in parents.iter().zip(coefficients).enumerate() {
        for (&target, &value) in region_parents.iter().zip(values) {
            by_target[target].push((region, value));
        }
    }
    let mut restored = 0;
    for covering in &by_target {
        let mut total: f64 = covering
            .iter()
            .filter(|&&(region, _)| keep[region])
            .map(|&(_, value)| log_of(value))
            .sum();
        if total >= requirement {
            continue;
        }
        let mut slivers: Vec<(f64, usize)> = covering
            .iter()
            .filter(|&&(region, value)| !keep[region] && value > 0.0)
            .map(|&(region, value)| (value, region))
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

    /// The neighbour lists of [`RegionShapes`] are the pairs of regions
    /// with two cells sharing an edge, found cell by cell, each admitted
    /// when one such pair of cells is (here: those of an even lower region,
    /// and a few others).
    #[test]
    fn region_neighbours_are_the_regions_sharing_an_edge() {
        let scene = scene(TWO_WEEDS);
        let map = ReachabilityMap::initial(&scene, &Deadline::none()).unwrap();
        let partition = Partition::build(&scene, &map, &Deadline::none()).unwrap();
        let labels = &partition.labels;
        let admit = |from: usize, to: usize| {
            labels[from].min(labels[to]).is_multiple_of(2) || from.is_multiple_of(7)
        };
        let neighbours = partition.region_neighbours(admit);
        let columns = partition.raster.columns;
        let mut expected: HashMap<(u32, u32), bool> = HashMap::new();
        for (cell, &label) in partition.labels.iter().enumerate() {
            for other in [cell + 1, cell + columns] {
                if (other == cell + 1 && other % columns == 0) || other >= partition.labels.len() {
                    continue;
                }
                let other_label = partition.labels[other];
                if label == NO_REGION || other_label == NO_REGION || other_label == label {
                    continue;
                }
                let admitted = expected
                    .entry((label.min(other_label), label.max(other_label)))
                    .or_insert(false);
                *admitted |= admit(cell, other);
            }
        }
        assert!(expected.len() > 3 && expected.values().any(|&admitted| !admitted));
        let shapes = RegionShapes {
            outlines: Vec::new(),
            reach: None,
            neighbours,
        };
        for first in 0..partition.region_count() {
            for second in 0..partition.region_count() {
                let key = (first.min(second) as u32, first.max(second) as u32);
                let want = if first == second {
                    None
                } else {
                    expected.get(&key).copied()
                };
                assert_eq!(shapes.touching(first, second), want, "{first} {second}");
            }
        }
        assert_eq!(
            partition.adjacent_pairs(),
            expected.keys().copied().collect::<HashSet<_>>()
        );
    }

    #[test]
    fn candidate_regions_beyond_their_memory_budget_are_refused() {
        let scene = scene(TWO_WEEDS);
        let map = ReachabilityMap::initial(&scene, &Deadline::none()).unwrap();
        let full = Partition::build(&scene, &map, &Deadline::none()).unwrap();
        assert!(full.region_count() > 3);
        // Three candidates of the smallest kind (one target, no level
        // reached) fit; the scene has more, and larger ones.
        let bytes = 3 * candidate_bytes(&[0], 1) as u64;
        let error = Partition::build_within(&scene, &map, &Deadline::none(), bytes)
            .unwrap_err()
            .to_string();
        assert!(
            error.contains(&format!("need more than {bytes} bytes"))
                && error.contains("planning.resolution = 0.02"),
            "{error}"
        );
    }

    /// A scene of `count` TROIs of radius 0.2 m at `resolution`, the i-th
    /// centred at `place(i)`, in a field that holds them all.
    fn many_weeds(count: usize, resolution: f64, place: impl Fn(usize) -> (f64, f64)) -> Scene {
        let mut text = String::new();
        let centers: Vec<(f64, f64)> = (0..count).map(place).collect();
        let high_x = centers.iter().map(|c| c.0).fold(1.0, f64::max) + 0.5;
        text.push_str(&format!(
            "name = \"many\"\n[field]\nmin = [0.0, 0.0]\nmax = [{high_x}, 1.0]\n\
             [robot]\nstart = [-0.5, 0.5]\ngoal = [{}, 0.5]\n\
             [planning]\nresolution = {resolution}\nmax_raster_cells = 100000000\n",
            high_x + 0.5
        ));
        for (x, y) in centers {
            text.push_str(&format!("[[targets]]\ncenter = [{x}, {y}]\nradius = 0.2\n"));
        }
        scene(&text)
    }

    #[test]
    fn a_dense_scene_of_thousands_of_targets_is_refused_by_the_signature_budget() {
        // 2,000 weeds in 1 m x 1 m: every cell is covered by hundreds of
        // supports and almost every cell is a region of its own.
        let scene = many_weeds(2000, 0.02, |index| {
            let (row, column) = (index / 45, index % 45);
            (0.01 + column as f64 * 0.022, 0.01 + row as f64 * 0.022)
        });
        let map = ReachabilityMap::initial(&scene, &Deadline::none()).unwrap();
        let error = Partition::build(&scene, &map, &Deadline::none()).unwrap_err();
        assert!(
            matches!(error, PlanError::TooManySignatures { budget, .. } if budget == MAX_SIGNATURE_BYTES),
            "{error:?}"
        );
        let message = error.to_string();
        assert!(
            message.contains("of 2000 targets")
                && message.contains("planning.resolution = 0.02")
                && !message.contains('\n'),
            "{message}"
        );
    }

    #[test]
    fn a_candidate_region_holds_only_the_targets_that_cover_it() {
        // 300 weeds 0.2 m apart along a 60 m row: a cell is covered by at
        // most 9 supports (outer radius 0.85 m), so a candidate region
        // costs what 9 targets cost, not what 300 would (a dense sum and
        // least probability per target were 4,800 bytes).
        let scene = many_weeds(300, 0.05, |index| (0.1 + index as f64 * 0.2, 0.5));
        let map = ReachabilityMap::initial(&scene, &Deadline::none()).unwrap();
        let partition = Partition::build(&scene, &map, &Deadline::none()).unwrap();
        let (candidates, bytes) = partition.candidates;
        assert!(candidates > partition.region_count());
        let levels = scene.planning.levels.len();
        let most = 9 * (4 * (1 + levels) + 16) + SIGNATURE_OVERHEAD_BYTES;
        assert!(
            bytes <= (candidates * most) as u64,
            "{bytes} bytes for {candidates} candidates"
        );
        let dense = 2 * 300 * std::mem::size_of::<f64>();
        assert!(bytes < (candidates * dense) as u64 / 4);
        for region in &partition.regions {
            assert!(region.parents.len() <= 9, "{:?}", region.parents);
        }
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
        let parents = vec![vec![0, 1]; 4];
        let kept = keep_needed_slivers(&mut keep, &parents, &means, 2, 0.7 - 1e-12);
        assert_eq!(kept, 1);
        assert_eq!(keep, vec![true, false, true, false]);
        // A target already covered by the kept regions keeps nothing more.
        let mut keep = vec![true, false, false, false];
        let first: Vec<Vec<f64>> = means.iter().map(|row| vec![row[0]]).collect();
        assert_eq!(
            keep_needed_slivers(&mut keep, &vec![vec![0]; 4], &first, 1, 0.5),
            0
        );
        assert_eq!(keep, vec![true, false, false, false]);
    }

    #[test]
    fn a_certain_sliver_is_kept_for_delta_one() {
        let means = vec![vec![0.9], vec![1.0], vec![0.95]];
        let mut keep = vec![true, false, false];
        assert_eq!(
            keep_needed_slivers(&mut keep, &vec![vec![0]; 3], &means, 1, 1.0),
            1
        );
        assert_eq!(keep, vec![true, true, false]);
    }
}
