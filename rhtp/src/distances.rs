//! The travel costs of a planning instance handed to `covertour` on demand:
//! [`RegionOracle`], a [`DistanceOracle`] over a partition's regions plus
//! the start and the goal.
//!
//! Nodes `0..r` are the regions, `r` the start and `r + 1` the goal (as in
//! [`crate::plan::build_instance`]). What is built per region once (the
//! outlines, the corner reach, the adjacent pairs: [`RegionShapes`]) and
//! the start's and the goal's rows ([`Partition::point_distances`]) are
//! made when the oracle is; a pair of regions is measured when the solver
//! first asks for it, by [`Partition::region_pair_distance`], the same code
//! that fills the full matrix ([`RegionOracle::dense_matrix`]), so a value
//! is bit for bit the matrix entry.
//!
//! The lower bound ([`RegionOracle`]'s [`DistanceOracle::lower_bound`]) of
//! two regions is O(1): the gap between their bounding boxes of cell
//! indices, along rows and along columns, in whole cells times the
//! resolution, at least one resolution (two regions share no cell) and at
//! least `sqrt 2` resolutions when no cell of one shares an edge with a
//! cell of the other ([`RegionShapes::touching`], a short sorted list per
//! region), less a relative margin for rounding
//! ([`RegionOracle::bound_margin`]). Every cell centre pair of the two
//! regions is at least that far apart, and with obstacles a geodesic is
//! never shorter than the straight segment, so the bound holds with and
//! without obstacles. Two adjacent regions (cells sharing an edge, with
//! obstacles through a free segment) are at exactly one resolution, and
//! that is their bound: so the least edge at a region (the enumeration's
//! [`covertour::Instance::least_distance_from`]) measures one pair, not
//! every region whose box meets its own. The start's and the goal's
//! distances are computed with the oracle, so their bound is the value.
//!
//! The largest distance ([`DistanceOracle::largest_distance`]) is exact:
//! the largest of the start's and the goal's rows, the start-goal distance
//! and the region pairs, the latter found without measuring every pair.
//! Each pair has a cheap upper bound (the distance between a cell of each
//! region, or with obstacles, when that segment is blocked, the path
//! through the corners); the pairs are measured in decreasing order of
//! that bound until it falls below the largest value found. The solver
//! uses this value as the unit of its relative tolerances and of its
//! objective's scaling, so the lazy instance and the full matrix are
//! solved with the same units.

use std::fmt;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use covertour::model::DistanceOracle;
use rayon::prelude::*;

use crate::deadline::{Deadline, Stage};
use crate::error::PlanError;
use crate::geometry::Point;
use crate::partition::{Partition, RegionShapes};

/// Units of rounding (`f64::EPSILON`) per cell of the largest cell index
/// by which [`RegionOracle`]'s lower bound is reduced
/// ([`RegionOracle::bound_margin`]): a cell centre's coordinate,
/// `(index + 1/2) * resolution`, is off by at most half a unit of its
/// magnitude, so a difference of two centres is off by at most `(largest
/// index + 1) * EPSILON` resolutions; the squares, the sum, the root and
/// (with obstacles) the sums of a path's legs add a few units more. 16
/// covers all of them several times over.
pub const LOWER_BOUND_ROUNDING_UNITS: f64 = 16.0;

/// Relative margin by which the cheap upper bounds that order the search
/// for the largest distance are raised before a pair is skipped, so that
/// rounding can never skip the pair that holds it.
const UPPER_BOUND_MARGIN: f64 = 1e-9;

/// Region pairs measured between two looks at the deadline in the search
/// for the largest distance.
const PAIRS_PER_CHECK: usize = 64;

/// A region's cells' extent in whole cells: `(low row, high row, low
/// column, high column)`, inclusive.
#[derive(Debug, Clone, Copy)]
struct CellBox {
    rows: (u32, u32),
    columns: (u32, u32),
}

impl CellBox {
    /// The gap between two boxes in whole cells along rows and columns.
    fn gap(&self, other: &CellBox) -> (u32, u32) {
        let apart = |first: (u32, u32), second: (u32, u32)| {
            second
                .0
                .saturating_sub(first.1)
                .max(first.0.saturating_sub(second.1))
        };
        (
            apart(self.rows, other.rows),
            apart(self.columns, other.columns),
        )
    }
}

/// The distances of a planning instance, computed when the solver asks
/// (see the module documentation).
pub struct RegionOracle {
    partition: Arc<Partition>,
    shapes: RegionShapes,
    /// Each region's distance from the start, then from the goal.
    from_start: Vec<f64>,
    from_goal: Vec<f64>,
    /// The start-goal distance.
    direct: f64,
    cell_boxes: Vec<CellBox>,
    /// One cell centre of each region (its first cell), for the upper
    /// bounds of the search for the largest distance.
    representatives: Vec<Point>,
    /// The lower bound's factor, `1 - bound_margin`.
    bound_factor: f64,
    largest: f64,
    /// Region pairs measured so far (each call, so a pair measured twice
    /// counts twice).
    measured: AtomicUsize,
    /// Of those, the pairs measured while looking for the largest distance.
    measured_for_largest: usize,
}

impl fmt::Debug for RegionOracle {
    fn fmt(&self, formatter: &mut fmt::Formatter<'_>) -> fmt::Result {
        formatter
            .debug_struct("RegionOracle")
            .field("regions", &self.partition.region_count())
            .field("obstacles", &!self.partition.obstacles.is_empty())
            .field("largest", &self.largest)
            .field("measured", &self.measured.load(Ordering::Relaxed))
            .finish()
    }
}

/// A node that obstacles cut off from the others ([`RegionOracle::new`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Enclosure {
    /// The start.
    Start,
    /// The goal.
    Goal,
    /// A region (its index).
    Region(usize),
}

impl RegionOracle {
    /// The oracle of a partition, from `start` to `goal`: the regions'
    /// shapes, the start's and the goal's rows and the largest distance.
    ///
    /// `Ok(Err(enclosure))` when obstacles cut a node off: with geodesic
    /// distances (a metric, with infinity for no path) a region that cannot
    /// reach another cannot reach the start as well as the other (else the
    /// path through the start would join them), so an infinite region pair
    /// always shows in the start's row; and the start's row, the goal's row
    /// and the start-goal distance decide every enclosure without
    /// measuring the region pairs.
    ///
    /// # Errors
    /// [`PlanError::TimeLimit`] or [`PlanError::Interrupted`] when the
    /// deadline passes.
    pub fn new(
        partition: Arc<Partition>,
        start: Point,
        goal: Point,
        deadline: &Deadline,
    ) -> Result<Result<RegionOracle, Enclosure>, PlanError> {
        let shapes = partition.region_shapes(deadline)?;
        let reach = shapes.corner_reach();
        let from_start = partition.point_distances(start, reach);
        let from_goal = partition.point_distances(goal, reach);
        let direct = partition.obstacles.travel_distance(start, goal);
        deadline.check(Stage::Distances)?;
        if let Some(enclosure) = enclosure(&from_start, &from_goal, direct) {
            return Ok(Err(enclosure));
        }
        let raster = &partition.raster;
        let columns = raster.columns;
        let cell_boxes: Vec<CellBox> = partition
            .regions
            .iter()
            .map(|region| {
                let row = |cell: u32| cell / columns as u32;
                let (low_column, high_column) =
                    region
                        .cells
                        .iter()
                        .fold((u32::MAX, 0), |(low, high), &cell| {
                            let column = cell % columns as u32;
                            (low.min(column), high.max(column))
                        });
                CellBox {
                    // The cells are increasing, so row-major.
                    rows: (
                        row(region.cells[0]),
                        row(region.cells[region.cells.len() - 1]),
                    ),
                    columns: (low_column, high_column),
                }
            })
            .collect();
        let representatives = partition
            .regions
            .iter()
            .map(|region| raster.center_of(region.cells[0] as usize))
            .collect();
        let largest_index = (raster.first_column.unsigned_abs() + columns as u64)
            .max(raster.first_row.unsigned_abs() + raster.rows as u64)
            as f64;
        let margin = LOWER_BOUND_ROUNDING_UNITS
            * f64::EPSILON
            * (largest_index + partition.obstacles.corners().len() as f64 + 1.0);
        let mut oracle = RegionOracle {
            partition,
            shapes,
            from_start,
            from_goal,
            direct,
            cell_boxes,
            representatives,
            bound_factor: 1.0 - margin,
            largest: 0.0,
            measured: AtomicUsize::new(0),
            measured_for_largest: 0,
        };
        oracle.largest = oracle.find_largest(deadline)?;
        oracle.measured_for_largest = oracle.measured.load(Ordering::Relaxed);
        Ok(Ok(oracle))
    }

    /// The partition.
    pub fn partition(&self) -> &Arc<Partition> {
        &self.partition
    }

    /// The relative margin by which the lower bound of two regions is
    /// reduced: [`LOWER_BOUND_ROUNDING_UNITS`] times `f64::EPSILON` times
    /// the largest cell index of the raster (plus the obstacles' corners,
    /// whose paths sum that many legs, plus one).
    pub fn bound_margin(&self) -> f64 {
        1.0 - self.bound_factor
    }

    /// Region pairs measured so far (a pair measured twice counts twice),
    /// and of those the ones measured to find the largest distance.
    pub fn measured_pairs(&self) -> (usize, usize) {
        (
            self.measured.load(Ordering::Relaxed),
            self.measured_for_largest,
        )
    }

    /// The full row-major `(r + 2)^2` matrix of the same values (every
    /// region pair measured, in parallel), for the dense instance.
    ///
    /// # Errors
    /// [`PlanError::TimeLimit`] or [`PlanError::Interrupted`] when the
    /// deadline passes.
    pub fn dense_matrix(&self, deadline: &Deadline) -> Result<Vec<f64>, PlanError> {
        let regions = self.partition.region_count();
        let size = regions + 2;
        let mut matrix = vec![0.0; size * size];
        self.partition
            .fill_region_distances(&mut matrix, size, &self.shapes, deadline)?;
        let (start, goal) = (regions, regions + 1);
        for row in 0..regions {
            matrix[row * size + start] = self.from_start[row];
            matrix[start * size + row] = self.from_start[row];
            matrix[row * size + goal] = self.from_goal[row];
            matrix[goal * size + row] = self.from_goal[row];
        }
        matrix[start * size + goal] = self.direct;
        matrix[goal * size + start] = self.direct;
        Ok(matrix)
    }

    /// The lower bound of two regions `low < high` (see the module
    /// documentation).
    fn region_pair_bound(&self, low: usize, high: usize) -> f64 {
        // Cells of two regions are distinct, so at least one cell apart,
        // and at least two (squared) unless two of them share an edge.
        let least_squared: u64 = match self.shapes.touching(low, high) {
            Some(true) => return self.partition.raster.resolution,
            Some(false) => 1,
            None => 2,
        };
        let (rows, columns) = self.cell_boxes[low].gap(&self.cell_boxes[high]);
        let boxes = u64::from(rows).pow(2) + u64::from(columns).pow(2);
        let squared = least_squared.max(boxes) as f64;
        self.partition.raster.resolution * squared.sqrt() * self.bound_factor
    }

    /// A region pair's distance, counted.
    fn region_pair(&self, first: usize, second: usize) -> f64 {
        self.measured.fetch_add(1, Ordering::Relaxed);
        self.partition
            .region_pair_distance(&self.shapes, first, second)
    }

    /// A cheap upper bound on a region pair's distance, raised by
    /// [`UPPER_BOUND_MARGIN`], when it reaches `threshold` (`None` when the
    /// distance is certainly below it): the distance between the regions'
    /// representative cells when their segment is free, and with obstacles
    /// at most the shortest path through the corners; no pair is farther
    /// than its path through the start or the goal, the first test. With obstacles the
    /// corner path, a sum over the corners, is looked at before the
    /// segment test, which it often makes unnecessary.
    fn pair_upper_bound(&self, first: usize, second: usize, threshold: f64) -> Option<f64> {
        let raise = |bound: f64| bound * (1.0 + UPPER_BOUND_MARGIN);
        // A region's nearest cell to the start, the start, the other's
        // nearest cell: a path between the two regions (so for the goal).
        let via_ends = (self.from_start[first] + self.from_start[second])
            .min(self.from_goal[first] + self.from_goal[second]);
        if raise(via_ends) < threshold {
            return None;
        }
        let (a, b) = (self.representatives[first], self.representatives[second]);
        let straight = raise(a.distance(b));
        let Some(reach) = self.shapes.corner_reach() else {
            return (straight >= threshold).then_some(straight);
        };
        let through_corner = raise(
            reach.via[first]
                .iter()
                .zip(&reach.via[second])
                .map(|(a, b)| a + b)
                .fold(f64::INFINITY, f64::min),
        );
        if through_corner < threshold {
            return None;
        }
        let bound = if self.partition.obstacles.segment_free(a, b) {
            straight.min(through_corner)
        } else {
            through_corner
        };
        (bound >= threshold).then_some(bound)
    }

    /// The largest distance of the instance, exactly (see the module
    /// documentation).
    fn find_largest(&self, deadline: &Deadline) -> Result<f64, PlanError> {
        let rows = self
            .from_start
            .iter()
            .chain(&self.from_goal)
            .fold(self.direct, |largest, &value| largest.max(value));
        let regions = self.partition.region_count();
        // A first value: the pair of the largest bound, measured.
        let widest = (0..regions)
            .into_par_iter()
            .flat_map_iter(|first| {
                (first + 1..regions).filter_map(move |second| {
                    self.pair_upper_bound(first, second, rows)
                        .map(|bound| (bound, first, second))
                })
            })
            .max_by(|a, b| a.0.total_cmp(&b.0));
        let mut largest = match widest {
            Some((_, first, second)) => rows.max(self.region_pair(first, second)),
            None => rows,
        };
        deadline.check(Stage::Distances)?;
        // The pairs whose bound reaches it, by decreasing bound.
        let mut candidates: Vec<(f64, u32, u32)> = (0..regions)
            .into_par_iter()
            .flat_map_iter(|first| {
                (first + 1..regions).filter_map(move |second| {
                    self.pair_upper_bound(first, second, largest)
                        .map(|bound| (bound, first as u32, second as u32))
                })
            })
            .collect();
        candidates.par_sort_unstable_by(|a, b| b.0.total_cmp(&a.0));
        for (index, &(bound, first, second)) in candidates.iter().enumerate() {
            if bound < largest {
                break;
            }
            if index % PAIRS_PER_CHECK == 0 {
                deadline.check(Stage::Distances)?;
            }
            largest = largest.max(self.region_pair(first as usize, second as usize));
        }
        Ok(largest)
    }
}

impl DistanceOracle for RegionOracle {
    fn distance(&self, from: usize, to: usize) -> f64 {
        let regions = self.partition.region_count();
        let (low, high) = (from.min(to), from.max(to));
        match (low, high) {
            _ if low == high => 0.0,
            (low, high) if high < regions => self.region_pair(low, high),
            (low, high) if high == regions => self.from_start[low],
            (low, _) if low == regions => self.direct,
            (low, _) => self.from_goal[low],
        }
    }

    fn largest_distance(&self) -> f64 {
        self.largest
    }

    fn lower_bound(&self, from: usize, to: usize) -> f64 {
        let regions = self.partition.region_count();
        let (low, high) = (from.min(to), from.max(to));
        if low == high {
            return 0.0;
        }
        if high >= regions {
            return self.distance(low, high);
        }
        self.region_pair_bound(low, high)
    }
}

/// The node obstacles cut off, if any, from the start's and the goal's
/// rows and the start-goal distance (see [`RegionOracle::new`]): the start
/// when it reaches no region and the goal, the goal when it reaches no
/// region, else the first region that either cannot reach, else the start
/// when it cannot reach the goal.
fn enclosure(from_start: &[f64], from_goal: &[f64], direct: f64) -> Option<Enclosure> {
    let unreachable = |row: &[f64]| !row.is_empty() && row.iter().all(|value| !value.is_finite());
    if unreachable(from_start) && !direct.is_finite() {
        return Some(Enclosure::Start);
    }
    if unreachable(from_goal) {
        return Some(Enclosure::Goal);
    }
    if let Some(region) = from_start
        .iter()
        .zip(from_goal)
        .position(|(a, b)| !a.is_finite() || !b.is_finite())
    {
        return Some(Enclosure::Region(region));
    }
    (!direct.is_finite()).then_some(Enclosure::Start)
}
