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
//! valid; it can only make a scene infeasible, which is then reported.
//!
//! `P_ij` is the mean of `p_i` over the cells of `Q_j` (all cells have the
//! same area). `e_d(Q_j, Q_k)` is the least distance between a cell centre of
//! `Q_j` and one of `Q_k` (exact to the raster: it is attained between
//! boundary cells, which is what is searched).

use std::collections::{HashMap, HashSet};

use bitvec::prelude::*;
use rayon::prelude::*;

use crate::geometry::Point;
use crate::nearest::{least_distance, TiledPoints, TILE_CELLS};
use crate::ptrm::ReachabilityMap;
use crate::scene::{Refinement, Scene};

/// Label of a cell that belongs to no region.
pub const NO_REGION: u32 = u32::MAX;

/// An axis-aligned grid of square cells.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Raster {
    /// Cell size, metres.
    pub resolution: f64,
    /// Grid index of the first column (cell centres at `(index + 1/2) *
    /// resolution`).
    pub first_column: i64,
    /// Grid index of the first row.
    pub first_row: i64,
    /// Number of columns.
    pub columns: usize,
    /// Number of rows.
    pub rows: usize,
}

impl Raster {
    /// The raster covering the union of the targets' supports under the
    /// prior, clipped to the base area when the scene has one. It does not
    /// allocate: [`Raster::cell_count`] is what the memory budget checks.
    pub fn covering(scene: &Scene) -> Raster {
        Raster::around_discs(
            scene
                .targets
                .iter()
                .map(|target| (target.center, scene.robot.reach_max + target.radius)),
            scene,
        )
    }

    /// The raster of the scene's resolution spanning the bounding box of
    /// discs `(centre, radius)` (clipped to the base area when the scene has
    /// one).
    pub fn around_discs(discs: impl Iterator<Item = (Point, f64)>, scene: &Scene) -> Raster {
        let mut low = Point::new(f64::INFINITY, f64::INFINITY);
        let mut high = Point::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
        for (center, radius) in discs {
            low.x = low.x.min(center.x - radius);
            low.y = low.y.min(center.y - radius);
            high.x = high.x.max(center.x + radius);
            high.y = high.y.max(center.y + radius);
        }
        Raster::spanning(low, high, scene)
    }

    /// The raster of the scene's resolution spanning a box (clipped to the
    /// base area when the scene has one).
    pub fn spanning(mut low: Point, mut high: Point, scene: &Scene) -> Raster {
        if let Some((base_min, base_max)) = scene.robot.base_area {
            low = Point::new(low.x.max(base_min.x), low.y.max(base_min.y));
            high = Point::new(high.x.min(base_max.x), high.y.min(base_max.y));
        }
        let resolution = scene.planning.resolution;
        let first_column = (low.x / resolution).floor();
        let first_row = (low.y / resolution).floor();
        let columns = ((high.x / resolution).ceil() - first_column).max(0.0);
        let rows = ((high.y / resolution).ceil() - first_row).max(0.0);
        // Saturating float-to-int casts: a huge count is refused by the
        // memory budget before anything is allocated.
        Raster {
            resolution,
            first_column: first_column as i64,
            first_row: first_row as i64,
            columns: columns as usize,
            rows: rows as usize,
        }
    }

    /// Number of cells (saturating).
    pub fn cell_count(&self) -> u64 {
        (self.columns as u64).saturating_mul(self.rows as u64)
    }

    /// Centre of a cell.
    pub fn center(&self, row: usize, column: usize) -> Point {
        Point::new(
            (self.first_column as f64 + column as f64 + 0.5) * self.resolution,
            (self.first_row as f64 + row as f64 + 0.5) * self.resolution,
        )
    }

    /// Centre of the cell with linear index `cell` (row-major).
    pub fn center_of(&self, cell: usize) -> Point {
        self.center(cell / self.columns, cell % self.columns)
    }

    /// The cell containing a point, if inside the raster.
    pub fn cell_at(&self, point: Point) -> Option<usize> {
        let column = (point.x / self.resolution).floor() as i64 - self.first_column;
        let row = (point.y / self.resolution).floor() as i64 - self.first_row;
        (column >= 0 && row >= 0 && (column as usize) < self.columns && (row as usize) < self.rows)
            .then(|| row as usize * self.columns + column as usize)
    }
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
    /// `probabilities[i][j] = P_ij`.
    pub probabilities: Vec<Vec<f64>>,
    /// The refinement used.
    pub refinement: Refinement,
    /// Regions dropped as slivers, and their total area.
    pub dropped: (usize, f64),
}

struct RowScan {
    labels: Vec<u32>,
    signatures: Vec<BitVec>,
    sums: Vec<Vec<f64>>,
}

impl Partition {
    /// Builds the partition of the scene under a reachability map.
    ///
    /// The levels of [`Refinement::Levels`] come from the scene
    /// (`planning.levels`).
    pub fn build(scene: &Scene, map: &ReachabilityMap) -> Partition {
        let raster = covering_map(scene, map);
        let target_count = map.targets().len();
        let levels: &[f64] = match scene.planning.refinement {
            Refinement::Paper => &[],
            Refinement::Levels => &scene.planning.levels,
        };
        let bits = target_count * (1 + levels.len());
        let scans: Vec<RowScan> = (0..raster.rows)
            .into_par_iter()
            .map(|row| scan_row(&raster, map, levels, bits, row))
            .collect();

        // Merge the rows' signatures into global regions, in row-major order
        // of first appearance (deterministic for any thread count).
        let mut index_of: HashMap<BitVec, u32> = HashMap::new();
        let mut signatures: Vec<BitVec> = Vec::new();
        let mut sums: Vec<Vec<f64>> = Vec::new();
        let mut cells: Vec<Vec<u32>> = Vec::new();
        let mut labels = vec![NO_REGION; raster.rows * raster.columns];
        for (row, scan) in scans.into_iter().enumerate() {
            let global: Vec<u32> = scan
                .signatures
                .into_iter()
                .zip(scan.sums)
                .map(|(signature, row_sums)| {
                    let next = signatures.len() as u32;
                    let index = *index_of.entry(signature.clone()).or_insert(next);
                    if index == next {
                        signatures.push(signature);
                        sums.push(vec![0.0; target_count]);
                        cells.push(Vec::new());
                    }
                    for (total, value) in sums[index as usize].iter_mut().zip(row_sums) {
                        *total += value;
                    }
                    index
                })
                .collect();
            for (column, &local) in scan.labels.iter().enumerate() {
                if local != NO_REGION {
                    let cell = row * raster.columns + column;
                    let region = global[local as usize];
                    labels[cell] = region;
                    cells[region as usize].push(cell as u32);
                }
            }
        }

        // Drop slivers and renumber the kept regions.
        let cell_area = raster.resolution * raster.resolution;
        let mut renumber = vec![NO_REGION; signatures.len()];
        let mut regions = Vec::new();
        let mut kept_sums = Vec::new();
        let mut dropped = (0, 0.0);
        for (index, ((signature, region_cells), region_sums)) in
            signatures.into_iter().zip(cells).zip(sums).enumerate()
        {
            let area = region_cells.len() as f64 * cell_area;
            if area < scene.planning.min_region_area {
                dropped.0 += 1;
                dropped.1 += area;
                continue;
            }
            renumber[index] = regions.len() as u32;
            let parents = (0..target_count).filter(|&i| signature[i]).collect();
            kept_sums.push(
                region_sums
                    .iter()
                    .map(|sum| sum / region_cells.len() as f64)
                    .collect::<Vec<f64>>(),
            );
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
        let probabilities = (0..target_count)
            .map(|target| kept_sums.iter().map(|row| row[target]).collect())
            .collect();
        Partition {
            raster,
            labels,
            regions,
            probabilities,
            refinement: scene.planning.refinement,
            dropped,
        }
    }

    /// Number of regions.
    pub fn region_count(&self) -> usize {
        self.regions.len()
    }

    /// `e_d(Q_j, Q_k)` for every pair, a symmetric matrix with a zero
    /// diagonal.
    pub fn region_distances(&self) -> Vec<Vec<f64>> {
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
        let count = self.regions.len();
        let adjacent = self.adjacent_pairs();
        let upper: Vec<Vec<f64>> = (0..count)
            .into_par_iter()
            .map(|first| {
                (first + 1..count)
                    .map(|second| {
                        if adjacent.contains(&(first as u32, second as u32)) {
                            // Two cells sharing an edge: the least distance
                            // between distinct cell centres.
                            self.raster.resolution
                        } else {
                            least_distance(&tiled[first], &tiled[second])
                        }
                    })
                    .collect()
            })
            .collect();
        let mut matrix = vec![vec![0.0; count]; count];
        for (first, row) in upper.into_iter().enumerate() {
            for (offset, value) in row.into_iter().enumerate() {
                let second = first + 1 + offset;
                matrix[first][second] = value;
                matrix[second][first] = value;
            }
        }
        matrix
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

/// The raster covering the supports of a map's current beliefs.
fn covering_map(scene: &Scene, map: &ReachabilityMap) -> Raster {
    Raster::around_discs(
        map.targets()
            .iter()
            .map(|target| (target.center(), target.support().1)),
        scene,
    )
}

fn scan_row(
    raster: &Raster,
    map: &ReachabilityMap,
    levels: &[f64],
    bits: usize,
    row: usize,
) -> RowScan {
    let target_count = map.targets().len();
    let mut scan = RowScan {
        labels: vec![NO_REGION; raster.columns],
        signatures: Vec::new(),
        sums: Vec::new(),
    };
    let mut local: HashMap<BitVec, u32> = HashMap::new();
    let mut signature: BitVec = bitvec![0; bits];
    let mut values = vec![0.0; target_count];
    for column in 0..raster.columns {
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
                let index = scan.signatures.len() as u32;
                local.insert(signature.clone(), index);
                scan.signatures.push(signature.clone());
                scan.sums.push(vec![0.0; target_count]);
                index
            }
        };
        for (total, value) in scan.sums[index as usize].iter_mut().zip(&values) {
            *total += value;
        }
        scan.labels[column] = index;
    }
    scan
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
