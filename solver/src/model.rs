//! The problem model: nodes, travel costs, targets and the route kind, built
//! only through a validating constructor ([`Instance::new`]).
//!
//! Everything the solver, the reference solver and the heuristics need to
//! agree on lives here: how a route is costed ([`Instance::route_travel`],
//! [`Instance::objective_of`]), when a target counts as covered
//! ([`Instance::coverage_satisfied`]) and the log-transformed, capped
//! coverage rows ([`Instance::coverage_rows`]).

use std::sync::Arc;

use crate::error::{ModelError, RouteError};
pub use crate::oracle::DistanceOracle;
use crate::oracle::LazyDistances;

/// The one tolerance of "covered", relative to each target's demand.
///
/// With `a_ij = -ln(1 - P_ij)` and `b_i = -ln(1 - delta_i)` (both computed
/// with `ln_1p`, so that deltas down to the smallest positive double and
/// probabilities within one ulp of 1 keep their full precision), node `j`
/// gives target `i` the normalised coefficient `min(a_ij / b_i, 1)` (1 when
/// `a_ij >= b_i`, which includes `P_ij = 1`; for `delta_i = 1` only nodes
/// with `P_ij = 1` count). A selection covers target `i` when its
/// coefficients sum to at least `1 - COVERAGE_TOLERANCE`: in probability
/// terms the miss probability `prod_j (1 - P_ij)` may exceed `1 - delta_i`
/// by at most the factor `(1 - delta_i)^(-COVERAGE_TOLERANCE)`. Rounding in
/// the sums is below `1e-12` relative for the largest instances accepted, so
/// this tolerance only absorbs products that equal `1 - delta_i` in exact
/// arithmetic (`0.5` and `0.4` against `delta = 0.7`).
///
/// Heuristics, enumeration, branch-and-cut (whose coverage rows are exactly
/// these coefficients, solved to a primal feasibility of the same size), the
/// reference solver, the MILP export and the route check all use this
/// definition through [`Instance::coverage_terms`] and
/// [`Instance::coverage_satisfied`]. A target with `delta > 0` is never met
/// by the empty selection.
pub const COVERAGE_TOLERANCE: f64 = 1e-9;

/// Coefficients this small are dropped from a coverage row, smallest first,
/// as long as their total stays at most this (relative to the row's
/// right-hand side of 1). Dropping only removes coverage, so every selection
/// the solver accepts is covered by the full row too; and since the total
/// dropped is below [`COVERAGE_TOLERANCE`], every selection that meets the
/// full row exactly still meets the kept one within the tolerance. The
/// optimum therefore lies between the exact optimum with zero tolerance and
/// the one with [`COVERAGE_TOLERANCE`]. It keeps coefficients such as
/// `1e-15` out of the relaxations, whose pivots they would spoil.
pub const NEGLIGIBLE_COVERAGE: f64 = COVERAGE_TOLERANCE / 10.0;

/// Largest number of nodes an instance may have. Refused before any matrix of
/// that size is allocated.
pub const MAX_NODES: usize = 20_000;

/// A distance matrix larger than this is checked against the memory the
/// system has available before it is allocated
/// ([`ModelError::MatrixTooLarge`]); smaller ones are allocated directly.
pub const MATRIX_CHECK_BYTES: u64 = 64 * 1024 * 1024;

/// How the route starts and ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum RouteKind {
    /// An open path from `start` to `end` (distinct nodes). Both ends are
    /// always visited; their costs and covers count. A path with no stop in
    /// between is legal and travels the edge `start`–`end` once.
    Path {
        /// First node of the path.
        start: usize,
        /// Last node of the path.
        end: usize,
    },
    /// A closed tour that starts and ends at `depot`. A tour through the depot
    /// alone travels nothing; a tour through one other node goes there and
    /// back, travelling that edge twice.
    DepotTour {
        /// The node where the tour starts and ends.
        depot: usize,
    },
    /// A closed tour with no fixed node (the generalized TSP case). A tour
    /// through one node travels nothing; through two, it goes there and back.
    FreeTour,
}

/// A candidate node: a place the route may visit.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// Fixed cost paid when the node is visited (`>= 0`).
    pub cost: f64,
    /// Optional coordinates, used by the Euclidean and TSPLIB distance rules.
    pub position: Option<(f64, f64)>,
    /// Optional human-readable label.
    pub label: Option<String>,
    /// Whether every route must visit this node.
    pub mandatory: bool,
}

impl Node {
    /// A non-mandatory node with this cost, no position and no label.
    pub fn with_cost(cost: f64) -> Self {
        Node {
            cost,
            position: None,
            label: None,
            mandatory: false,
        }
    }
}

/// What a target demands of the selected nodes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Demand {
    /// `1 - prod_j (1 - P_ij phi_j) >= delta`, with `delta` in `(0, 1]`.
    Probability(f64),
    /// Exactly one node of the cover set is selected (a GTSP cluster); the
    /// probabilities of the cover are ignored.
    ExactlyOne,
}

/// A target: a demand over a set of covering nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    /// The demand.
    pub demand: Demand,
    /// `(node, probability)` pairs, node indices distinct, probabilities in
    /// `[0, 1]`.
    pub cover: Vec<(usize, f64)>,
}

/// One target's coverage demand after the log transform and capping,
/// normalised so that the right-hand side is 1:
/// `sum_j coefficient_j phi_j >= 1`, each coefficient in `(0, 1]`.
///
/// With `a_ij = -ln(1 - P_ij)` and `b_i = -ln(1 - delta_i)`, the coefficient
/// is `min(a_ij / b_i, 1)` (a node that alone satisfies the target gets 1).
/// For `delta_i = 1` only nodes with `P_ij = 1` count, each with
/// coefficient one. Negligible coefficients are dropped
/// ([`NEGLIGIBLE_COVERAGE`]); a selection meets the row when its
/// coefficients sum to at least `1 - COVERAGE_TOLERANCE`
/// ([`COVERAGE_TOLERANCE`]).
#[derive(Debug, Clone, PartialEq)]
pub struct CoverageRow {
    /// Index of the target.
    pub target: usize,
    /// `(node, coefficient)` pairs with positive coefficients.
    pub terms: Vec<(usize, f64)>,
}

/// A validated instance.
///
/// Built only by [`Instance::new`], which checks every number and index, so
/// that every other part of the crate may assume a well-formed problem.
#[derive(Debug, Clone)]
pub struct Instance {
    name: String,
    route: RouteKind,
    nodes: Vec<Node>,
    travel_weight: f64,
    /// The symmetric travel costs.
    distances: DistanceTable,
    targets: Vec<Target>,
    /// Per target: the log-space requirement `b_i` (infinite for delta 1).
    requirements: Vec<f64>,
    /// Per target: `(node, min(a_ij / b_i, 1))` with negligible entries
    /// dropped ([`NEGLIGIBLE_COVERAGE`]); 1 for every member of an
    /// exactly-one target.
    coverage_terms: Vec<Vec<(usize, f64)>>,
    /// The largest node cost or weighted distance (1 when every one is 0):
    /// the unit in which objective tolerances are relative.
    objective_scale: f64,
    /// The largest distance (1 when every one is 0): the unit in which
    /// travel tolerances are relative.
    travel_scale: f64,
    /// The distance rule the instance was written with, kept so that a file
    /// round-trips losslessly.
    distance_spec: DistanceSpec,
}

/// Where an instance keeps its travel costs.
#[derive(Debug, Clone)]
enum DistanceTable {
    /// Row-major `n x n`.
    Dense(Vec<f64>),
    /// Computed on demand, shared by the instance's clones.
    Lazy(Arc<LazyDistances>),
}

/// How the travel costs of an instance were specified.
#[derive(Debug, Clone, PartialEq)]
pub enum DistanceSpec {
    /// An explicit matrix, as given.
    Matrix,
    /// A [`DistanceOracle`], asked on demand (written to files as a matrix).
    Oracle,
    /// Plain Euclidean distance between node positions (no rounding).
    Euclidean,
    /// A TSPLIB rule over node positions.
    Tsplib(TsplibRule),
}

/// The TSPLIB distance functions supported for coordinate instances.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TsplibRule {
    /// `nint(sqrt(dx^2 + dy^2))`.
    Euc2d,
    /// `ceil(sqrt(dx^2 + dy^2))`.
    Ceil2d,
    /// Pseudo-Euclidean distance of the `att` instances.
    Att,
    /// Geographical distance, coordinates given as `DDD.MM`.
    Geo,
}

impl TsplibRule {
    /// The TSPLIB keyword of the rule (`EUC_2D`, `CEIL_2D`, `ATT`, `GEO`).
    pub fn keyword(self) -> &'static str {
        match self {
            TsplibRule::Euc2d => "EUC_2D",
            TsplibRule::Ceil2d => "CEIL_2D",
            TsplibRule::Att => "ATT",
            TsplibRule::Geo => "GEO",
        }
    }

    /// The rule named by a TSPLIB keyword, if supported.
    pub fn from_keyword(keyword: &str) -> Option<Self> {
        match keyword {
            "EUC_2D" => Some(TsplibRule::Euc2d),
            "CEIL_2D" => Some(TsplibRule::Ceil2d),
            "ATT" => Some(TsplibRule::Att),
            "GEO" => Some(TsplibRule::Geo),
            _ => None,
        }
    }

    /// The distance between two coordinate pairs under this rule, with the
    /// exact TSPLIB95 conventions (`nint(x) = (int)(x + 0.5)`, GEO with degree
    /// truncation and `PI = 3.141592`).
    pub fn distance(self, first: (f64, f64), second: (f64, f64)) -> f64 {
        let dx = first.0 - second.0;
        let dy = first.1 - second.1;
        match self {
            TsplibRule::Euc2d => ((dx * dx + dy * dy).sqrt() + 0.5).floor(),
            TsplibRule::Ceil2d => (dx * dx + dy * dy).sqrt().ceil(),
            TsplibRule::Att => {
                let pseudo = ((dx * dx + dy * dy) / 10.0).sqrt();
                let rounded = (pseudo + 0.5).floor();
                if rounded < pseudo {
                    rounded + 1.0
                } else {
                    rounded
                }
            }
            TsplibRule::Geo => {
                // TSPLIB95 prescribes this truncated value, not `std::f64::consts::PI`.
                #[allow(clippy::approx_constant)]
                const PI: f64 = 3.141592;
                const EARTH_RADIUS: f64 = 6378.388;
                let radians = |value: f64| {
                    let degrees = value.trunc();
                    let minutes = value - degrees;
                    PI * (degrees + 5.0 * minutes / 3.0) / 180.0
                };
                let (lat_a, lon_a) = (radians(first.0), radians(first.1));
                let (lat_b, lon_b) = (radians(second.0), radians(second.1));
                let q1 = (lon_a - lon_b).cos();
                let q2 = (lat_a - lat_b).cos();
                let q3 = (lat_a + lat_b).cos();
                let inner = 0.5 * ((1.0 + q1) * q2 - (1.0 - q1) * q3);
                (EARTH_RADIUS * inner.clamp(-1.0, 1.0).acos() + 1.0).trunc()
            }
        }
    }
}

/// The travel costs handed to [`Instance::new`].
#[derive(Debug, Clone)]
pub enum Distances {
    /// An explicit full `n x n` matrix (must be symmetric, zero diagonal not
    /// required but ignored).
    Matrix(Vec<Vec<f64>>),
    /// The same matrix in one row-major vector of `n * n` entries: the
    /// instance keeps it without a second copy (what large callers such as
    /// the RHTP planner hand over).
    RowMajor(Vec<f64>),
    /// Euclidean distance between node positions (every node needs one).
    Euclidean,
    /// A TSPLIB rule over node positions (every node needs one).
    Tsplib(TsplibRule),
    /// An oracle asked for each pair when the solver first needs it, with
    /// cheap lower bounds that let it skip pairs that cannot matter (see
    /// [`crate::oracle`]). Nothing of size `n x n` is computed up front,
    /// and the values are kept in half the memory of a full matrix.
    Lazy(Arc<dyn DistanceOracle>),
}

impl PartialEq for Distances {
    /// Matrices and rules compare by value, oracles by identity.
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (Distances::Matrix(first), Distances::Matrix(second)) => first == second,
            (Distances::RowMajor(first), Distances::RowMajor(second)) => first == second,
            (Distances::Euclidean, Distances::Euclidean) => true,
            (Distances::Tsplib(first), Distances::Tsplib(second)) => first == second,
            (Distances::Lazy(first), Distances::Lazy(second)) => Arc::ptr_eq(first, second),
            _ => false,
        }
    }
}

/// Relative tolerance used to decide whether an explicit matrix is symmetric
/// (relative to the larger of the two entries, whatever the units).
pub const SYMMETRY_TOLERANCE: f64 = 1e-9;

fn check_finite_nonnegative(value: f64, field: impl Fn() -> String) -> Result<(), ModelError> {
    if !value.is_finite() || value < 0.0 {
        return Err(ModelError::InvalidNumber {
            field: field(),
            value,
            expected: "a finite number >= 0",
        });
    }
    Ok(())
}

/// The node count, the travel weight, and every node's cost and position.
/// Refuses a dense distance matrix of `count` nodes that needs more than
/// the memory `available` reports, before it is allocated (more than the
/// system can give would abort the process instead of failing). Matrices up
/// to [`MATRIX_CHECK_BYTES`] are not checked.
fn check_matrix_memory(
    count: usize,
    available: impl FnOnce() -> Option<u64>,
) -> Result<(), ModelError> {
    let bytes = (count as u64).pow(2) * std::mem::size_of::<f64>() as u64;
    if bytes <= MATRIX_CHECK_BYTES {
        return Ok(());
    }
    match available() {
        Some(available) if bytes > available => Err(ModelError::MatrixTooLarge {
            count,
            bytes,
            available,
        }),
        _ => Ok(()),
    }
}

fn check_nodes(nodes: &[Node], travel_weight: f64) -> Result<(), ModelError> {
    let count = nodes.len();
    if count == 0 {
        return Err(ModelError::NoNodes);
    }
    if count > MAX_NODES {
        return Err(ModelError::TooManyNodes {
            count,
            limit: MAX_NODES,
        });
    }
    check_matrix_memory(count, crate::limits::available_memory)?;
    if !travel_weight.is_finite() || travel_weight <= 0.0 {
        return Err(ModelError::InvalidNumber {
            field: "travel_weight".into(),
            value: travel_weight,
            expected: "a finite number > 0",
        });
    }
    for (index, node) in nodes.iter().enumerate() {
        check_finite_nonnegative(node.cost, || format!("nodes[{index}].cost"))?;
        if let Some((x, y)) = node.position {
            for (axis, value) in [("x", x), ("y", y)] {
                if !value.is_finite() {
                    return Err(ModelError::InvalidNumber {
                        field: format!("nodes[{index}].{axis}"),
                        value,
                        expected: "a finite coordinate",
                    });
                }
            }
        }
    }
    Ok(())
}

/// `node` must index one of `count` nodes; `field` names it in the error.
fn check_node(node: usize, count: usize, field: &str) -> Result<(), ModelError> {
    if node >= count {
        Err(ModelError::NodeOutOfRange {
            field: field.to_string(),
            node,
            count,
        })
    } else {
        Ok(())
    }
}

/// The route's ends must be nodes; a path whose start equals its end becomes
/// a depot tour.
fn checked_route(route: RouteKind, count: usize) -> Result<RouteKind, ModelError> {
    Ok(match route {
        RouteKind::Path { start, end } => {
            check_node(start, count, "start")?;
            check_node(end, count, "end")?;
            if start == end {
                RouteKind::DepotTour { depot: start }
            } else {
                route
            }
        }
        RouteKind::DepotTour { depot } => {
            check_node(depot, count, "start")?;
            route
        }
        RouteKind::FreeTour => route,
    })
}

/// The row-major `count x count` matrix of explicit rows: finite,
/// non-negative, symmetric up to [`SYMMETRY_TOLERANCE`] (stored as the mean
/// of the two entries), zero diagonal.
fn matrix_from_rows(rows: &[Vec<f64>], count: usize) -> Result<Vec<f64>, ModelError> {
    if rows.len() != count {
        return Err(ModelError::MatrixShape {
            row: None,
            found: rows.len(),
            expected: count,
        });
    }
    let mut matrix = vec![0.0; count * count];
    for (row_index, row) in rows.iter().enumerate() {
        if row.len() != count {
            return Err(ModelError::MatrixShape {
                row: Some(row_index),
                found: row.len(),
                expected: count,
            });
        }
        matrix[row_index * count..(row_index + 1) * count].copy_from_slice(row);
    }
    symmetric_matrix(matrix, count)
}

/// [`matrix_from_rows`] of a row-major vector, in place.
fn matrix_from_row_major(matrix: Vec<f64>, count: usize) -> Result<Vec<f64>, ModelError> {
    if matrix.len() != count * count {
        return Err(ModelError::MatrixShape {
            row: None,
            found: matrix.len(),
            expected: count * count,
        });
    }
    symmetric_matrix(matrix, count)
}

/// Checks a row-major `count x count` matrix (finite, non-negative,
/// symmetric up to [`SYMMETRY_TOLERANCE`]) and makes it exactly symmetric
/// (the mean of the two entries) with a zero diagonal.
fn symmetric_matrix(mut matrix: Vec<f64>, count: usize) -> Result<Vec<f64>, ModelError> {
    for (index, &value) in matrix.iter().enumerate() {
        let (row, column) = (index / count, index % count);
        check_finite_nonnegative(value, || format!("distance.matrix[{row}][{column}]"))?;
    }
    for row in 0..count {
        matrix[row * count + row] = 0.0;
        for column in row + 1..count {
            let forward = matrix[row * count + column];
            let backward = matrix[column * count + row];
            let scale = forward.abs().max(backward.abs());
            if (forward - backward).abs() > SYMMETRY_TOLERANCE * scale {
                return Err(ModelError::Asymmetric {
                    row,
                    column,
                    forward,
                    backward,
                });
            }
            let mean = 0.5 * (forward + backward);
            matrix[row * count + column] = mean;
            matrix[column * count + row] = mean;
        }
    }
    Ok(matrix)
}

/// The row-major matrix of distances between node positions under a TSPLIB
/// `rule`, or Euclidean when `rule` is `None`; every node needs a position.
fn matrix_from_positions(nodes: &[Node], rule: Option<TsplibRule>) -> Result<Vec<f64>, ModelError> {
    let count = nodes.len();
    let mut positions = Vec::with_capacity(count);
    for (index, node) in nodes.iter().enumerate() {
        match node.position {
            Some(position) => positions.push(position),
            None => return Err(ModelError::MissingPosition { node: index }),
        }
    }
    let mut matrix = vec![0.0; count * count];
    for row in 0..count {
        for column in row + 1..count {
            let value = match rule {
                Some(rule) => rule.distance(positions[row], positions[column]),
                None => {
                    let dx = positions[row].0 - positions[column].0;
                    let dy = positions[row].1 - positions[column].1;
                    (dx * dx + dy * dy).sqrt()
                }
            };
            check_finite_nonnegative(value, || {
                format!("distance between nodes {row} and {column}")
            })?;
            matrix[row * count + column] = value;
            matrix[column * count + row] = value;
        }
    }
    Ok(matrix)
}

/// Every route's objective is at most the sum of all costs plus `count + 1`
/// edges of the largest distance; it must stay finite.
fn check_objective_bound(
    nodes: &[Node],
    travel_weight: f64,
    largest_distance: f64,
) -> Result<(), ModelError> {
    let count = nodes.len();
    let total_cost: f64 = nodes.iter().map(|node| node.cost).sum();
    let worst_objective = total_cost + travel_weight * largest_distance * (count as f64 + 1.0);
    if !worst_objective.is_finite() {
        return Err(ModelError::ObjectiveOverflow {
            total_cost,
            travel_weight,
            largest_distance,
            edges: count + 1,
        });
    }
    Ok(())
}

/// Per target, the log-space requirement `b_i` and the coverage terms of its
/// row (capped and normalised for a probability demand, all 1 for an
/// exactly-one demand), after checking its cover set and demand.
#[allow(clippy::type_complexity)]
fn coverage_rows(
    targets: &[Target],
    count: usize,
) -> Result<(Vec<f64>, Vec<Vec<(usize, f64)>>), ModelError> {
    let mut requirements = Vec::with_capacity(targets.len());
    let mut coverage_terms = Vec::with_capacity(targets.len());
    for (index, target) in targets.iter().enumerate() {
        check_cover(target, index, count)?;
        match target.demand {
            Demand::Probability(delta) => {
                if !(delta > 0.0 && delta <= 1.0) {
                    return Err(ModelError::InvalidNumber {
                        field: format!("targets[{index}].delta"),
                        value: delta,
                        expected: "a probability in (0, 1]",
                    });
                }
                let requirement = -(-delta).ln_1p();
                let terms = normalised_coverage(&target.cover, requirement);
                let total: f64 = terms.iter().map(|entry| entry.1).sum();
                if total < 1.0 - COVERAGE_TOLERANCE {
                    let best = 1.0
                        - target
                            .cover
                            .iter()
                            .map(|&(_, probability)| 1.0 - probability)
                            .product::<f64>();
                    return Err(ModelError::UncoverableTarget {
                        target: index,
                        delta,
                        best,
                    });
                }
                requirements.push(requirement);
                coverage_terms.push(terms);
            }
            Demand::ExactlyOne => {
                if target.cover.is_empty() {
                    return Err(ModelError::EmptyExactlyOne { target: index });
                }
                requirements.push(1.0);
                coverage_terms.push(target.cover.iter().map(|&(node, _)| (node, 1.0)).collect());
            }
        }
    }
    Ok((requirements, coverage_terms))
}

/// Target `index`'s cover set: nodes in range, none twice, probabilities in
/// `[0, 1]`.
fn check_cover(target: &Target, index: usize, count: usize) -> Result<(), ModelError> {
    let mut seen = vec![false; count];
    for (position, &(node, probability)) in target.cover.iter().enumerate() {
        check_node(node, count, &format!("targets[{index}].cover[{position}]"))?;
        if seen[node] {
            return Err(ModelError::DuplicateCover {
                target: index,
                node,
            });
        }
        seen[node] = true;
        if !(0.0..=1.0).contains(&probability) {
            return Err(ModelError::InvalidNumber {
                field: format!("targets[{index}].cover[{position}] probability"),
                value: probability,
                expected: "a probability in [0, 1]",
            });
        }
    }
    Ok(())
}

impl Instance {
    /// Builds and validates an instance.
    ///
    /// # Errors
    /// A [`ModelError`] naming the offending item for: no nodes, too many
    /// nodes, NaN/infinite/negative costs or distances, a non-positive or
    /// non-finite travel weight, probabilities outside `[0, 1]`, a delta
    /// outside `(0, 1]`, an asymmetric or wrongly sized matrix, a missing
    /// position under a coordinate rule, out-of-range or repeated node
    /// indices, route ends out of range, a coverage demand that is not met
    /// even with every node selected, and numbers so large that a route's
    /// objective would overflow ([`ModelError::ObjectiveOverflow`]).
    pub fn new(
        name: impl Into<String>,
        route: RouteKind,
        nodes: Vec<Node>,
        distances: Distances,
        travel_weight: f64,
        targets: Vec<Target>,
    ) -> Result<Self, ModelError> {
        let name = name.into();
        check_nodes(&nodes, travel_weight)?;
        let count = nodes.len();
        let route = checked_route(route, count)?;
        let (matrix, distance_spec) = match distances {
            Distances::Matrix(rows) => (matrix_from_rows(&rows, count)?, DistanceSpec::Matrix),
            Distances::RowMajor(matrix) => {
                (matrix_from_row_major(matrix, count)?, DistanceSpec::Matrix)
            }
            Distances::Euclidean => (
                matrix_from_positions(&nodes, None)?,
                DistanceSpec::Euclidean,
            ),
            Distances::Tsplib(rule) => (
                matrix_from_positions(&nodes, Some(rule))?,
                DistanceSpec::Tsplib(rule),
            ),
            Distances::Lazy(oracle) => {
                let table = LazyDistances::new(oracle, count)?;
                let largest = table.largest();
                let matrix = DistanceTable::Lazy(Arc::new(table));
                check_objective_bound(&nodes, travel_weight, largest)?;
                return Self::assemble(
                    name,
                    route,
                    nodes,
                    travel_weight,
                    (matrix, DistanceSpec::Oracle, largest),
                    targets,
                );
            }
        };
        let largest_distance = matrix.iter().copied().fold(0.0, f64::max);
        check_objective_bound(&nodes, travel_weight, largest_distance)?;
        Self::assemble(
            name,
            route,
            nodes,
            travel_weight,
            (
                DistanceTable::Dense(matrix),
                distance_spec,
                largest_distance,
            ),
            targets,
        )
    }

    /// The instance from its checked parts (the distances with how they were
    /// given and their largest value).
    fn assemble(
        name: String,
        route: RouteKind,
        nodes: Vec<Node>,
        travel_weight: f64,
        (matrix, distance_spec, largest_distance): (DistanceTable, DistanceSpec, f64),
        targets: Vec<Target>,
    ) -> Result<Self, ModelError> {
        let count = nodes.len();
        let (requirements, coverage_terms) = coverage_rows(&targets, count)?;
        let largest_cost = nodes.iter().map(|node| node.cost).fold(0.0, f64::max);
        let objective_scale = match largest_cost.max(travel_weight * largest_distance) {
            scale if scale > 0.0 => scale,
            _ => 1.0,
        };

        Ok(Instance {
            name,
            route,
            nodes,
            travel_weight,
            distances: matrix,
            targets,
            requirements,
            coverage_terms,
            objective_scale,
            travel_scale: if largest_distance > 0.0 {
                largest_distance
            } else {
                1.0
            },
            distance_spec,
        })
    }

    /// The instance name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The route kind (a path whose start equals its end is stored as a depot
    /// tour).
    pub fn route(&self) -> RouteKind {
        self.route
    }

    /// Number of candidate nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// The nodes.
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// The targets.
    pub fn targets(&self) -> &[Target] {
        &self.targets
    }

    /// The travel weight `gamma`.
    pub fn travel_weight(&self) -> f64 {
        self.travel_weight
    }

    /// How the distances were specified.
    pub fn distance_spec(&self) -> &DistanceSpec {
        &self.distance_spec
    }

    /// Travel cost between two nodes (unweighted).
    #[inline]
    pub fn distance(&self, from: usize, to: usize) -> f64 {
        match &self.distances {
            DistanceTable::Dense(matrix) => matrix[from * self.nodes.len() + to],
            DistanceTable::Lazy(table) => table.distance(from, to),
        }
    }

    /// A lower bound on [`Instance::distance`] that costs no more than
    /// reading a matrix: the distance itself, except for a pair of a lazy
    /// instance ([`Distances::Lazy`]) not computed yet, whose oracle's
    /// bound it is.
    #[inline]
    pub fn distance_lower_bound(&self, from: usize, to: usize) -> f64 {
        match &self.distances {
            DistanceTable::Dense(matrix) => matrix[from * self.nodes.len() + to],
            DistanceTable::Lazy(table) => table.lower_bound(from, to),
        }
    }

    /// The travel cost if it costs no more than reading a matrix: always on
    /// a full matrix, on a lazy instance ([`Distances::Lazy`]) once the
    /// pair was computed. A search that can settle a pair from its lower
    /// bound asks this first, so that a known pair is read once.
    #[inline]
    pub fn known_distance(&self, from: usize, to: usize) -> Option<f64> {
        match &self.distances {
            DistanceTable::Dense(matrix) => Some(matrix[from * self.nodes.len() + to]),
            DistanceTable::Lazy(table) => table.known(from, to),
        }
    }

    /// The row-major `n x n` matrix, when the instance has one (hot loops
    /// read it directly).
    #[inline]
    pub(crate) fn dense_matrix(&self) -> Option<&[f64]> {
        match &self.distances {
            DistanceTable::Dense(matrix) => Some(matrix),
            DistanceTable::Lazy(_) => None,
        }
    }

    /// The least travel cost from `node` to any other node (0 for a single
    /// node). On a lazy instance only the pairs whose lower bound is below
    /// the least value found are computed.
    pub fn least_distance_from(&self, node: usize) -> f64 {
        let others = (0..self.nodes.len()).filter(|&other| other != node);
        let least = match &self.distances {
            DistanceTable::Dense(_) => others
                .map(|other| self.distance(node, other))
                .fold(f64::INFINITY, f64::min),
            DistanceTable::Lazy(table) => {
                let Some((_, closest)) = others
                    .clone()
                    .map(|other| (table.lower_bound(node, other), other))
                    .min_by(|a, b| a.0.total_cmp(&b.0))
                else {
                    return 0.0;
                };
                let mut least = table.distance(node, closest);
                for other in others {
                    if table.lower_bound(node, other) < least {
                        least = least.min(table.distance(node, other));
                    }
                }
                least
            }
        };
        if least.is_finite() {
            least
        } else {
            0.0
        }
    }

    /// Whether the travel costs come from an oracle ([`Distances::Lazy`]):
    /// then reading a pair not computed yet is expensive, and
    /// [`Instance::distance_lower_bound`] is worth asking first.
    #[inline]
    pub fn has_lazy_distances(&self) -> bool {
        matches!(self.distances, DistanceTable::Lazy(_))
    }

    /// Computes every pair of a lazy instance not computed yet, in parallel
    /// (nothing on a full matrix): for a part of the search that reads
    /// nearly every pair (the walk bounds' ascent).
    pub fn complete_distances(&self) {
        if let DistanceTable::Lazy(table) = &self.distances {
            table.complete();
        }
    }

    /// How many pairs a lazy instance has computed, of how many: `None`
    /// for an instance with a full matrix.
    pub fn computed_distances(&self) -> Option<(usize, usize)> {
        match &self.distances {
            DistanceTable::Dense(_) => None,
            DistanceTable::Lazy(table) => Some((table.computed(), table.pairs())),
        }
    }

    /// The first distance a lazy instance's oracle gave against its
    /// contract ([`DistanceOracle`]), if any: an answer found with such an
    /// oracle is not to be trusted. [`crate::Solver::solve`] checks it.
    pub fn distance_violation(&self) -> Option<ModelError> {
        match &self.distances {
            DistanceTable::Dense(_) => None,
            DistanceTable::Lazy(table) => table.violation(),
        }
    }

    /// Every travel cost as a full matrix (row `from`, column `to`); on a
    /// lazy instance this computes every pair.
    pub fn distance_matrix(&self) -> Vec<Vec<f64>> {
        let count = self.nodes.len();
        match &self.distances {
            DistanceTable::Dense(matrix) => {
                matrix.chunks(count.max(1)).map(<[f64]>::to_vec).collect()
            }
            DistanceTable::Lazy(_) => (0..count)
                .map(|from| (0..count).map(|to| self.distance(from, to)).collect())
                .collect(),
        }
    }

    /// Whether a node must be on every route: mandatory, or an end of a path,
    /// or the depot.
    pub fn is_required(&self, node: usize) -> bool {
        self.nodes[node].mandatory
            || match self.route {
                RouteKind::Path { start, end } => node == start || node == end,
                RouteKind::DepotTour { depot } => node == depot,
                RouteKind::FreeTour => false,
            }
    }

    /// The log-space requirement `b_i = -ln(1 - delta_i)` of a probability
    /// target (infinite for delta 1), or 1 for an exactly-one target.
    pub fn requirement(&self, target: usize) -> f64 {
        self.requirements[target]
    }

    /// The normalised coverage coefficients `min(a_ij / b_i, 1)` of a target
    /// (see [`COVERAGE_TOLERANCE`]), positive and not negligible entries only
    /// ([`NEGLIGIBLE_COVERAGE`]); 1 for every member of an exactly-one
    /// target.
    pub fn coverage_terms(&self, target: usize) -> &[(usize, f64)] {
        &self.coverage_terms[target]
    }

    /// The largest node cost or weighted distance of the instance (1 when all
    /// are 0). Objective tolerances (pruning, improvement tests) are relative
    /// to it or to the objective itself, so that the solver's answers do not
    /// depend on the units of the input.
    pub fn objective_scale(&self) -> f64 {
        self.objective_scale
    }

    /// The largest distance of the instance (1 when all are 0), the unit of
    /// the travel tolerances of the heuristics.
    pub fn travel_scale(&self) -> f64 {
        self.travel_scale
    }

    /// Whether the nodes marked in `selected` meet target `target`'s demand:
    /// for a probability target, whether the coverage coefficients of the
    /// selected nodes sum to at least `1 - COVERAGE_TOLERANCE` (the one
    /// definition of "covered", see [`COVERAGE_TOLERANCE`]); for an
    /// exactly-one target, whether exactly one member is selected.
    pub fn coverage_satisfied(&self, target: usize, selected: &[bool]) -> bool {
        let chosen = self.coverage_terms[target]
            .iter()
            .filter(|&&(node, _)| selected[node]);
        match self.targets[target].demand {
            Demand::ExactlyOne => chosen.count() == 1,
            Demand::Probability(_) => {
                chosen.map(|entry| entry.1).sum::<f64>() >= 1.0 - COVERAGE_TOLERANCE
            }
        }
    }

    /// Whether a selected set meets every demand and contains every required
    /// node.
    pub fn selection_feasible(&self, selected: &[bool]) -> bool {
        (0..self.nodes.len()).all(|node| !self.is_required(node) || selected[node])
            && (0..self.targets.len()).all(|target| self.coverage_satisfied(target, selected))
    }

    /// The probability `1 - prod_j (1 - P_ij)` that the selected nodes give
    /// target `target` (for an exactly-one target: the number of selected
    /// members, as a float).
    pub fn coverage_probability(&self, target: usize, selected: &[bool]) -> f64 {
        let cover = &self.targets[target].cover;
        match self.targets[target].demand {
            Demand::ExactlyOne => cover.iter().filter(|entry| selected[entry.0]).count() as f64,
            Demand::Probability(_) => {
                1.0 - cover
                    .iter()
                    .filter(|entry| selected[entry.0])
                    .map(|entry| 1.0 - entry.1)
                    .product::<f64>()
            }
        }
    }

    /// The normalised coverage rows of the probability targets (see
    /// [`CoverageRow`]). Exactly-one targets are not included.
    pub fn coverage_rows(&self) -> Vec<CoverageRow> {
        (0..self.targets.len())
            .filter(|&target| self.targets[target].demand != Demand::ExactlyOne)
            .map(|target| CoverageRow {
                target,
                terms: self.coverage_terms[target].clone(),
            })
            .collect()
    }

    /// Travel length (unweighted) of a route given as a node sequence.
    ///
    /// For a path the sequence runs from start to end; for a tour it is the
    /// cyclic order, the closing edge implied. A tour through one node travels
    /// nothing, through two nodes it travels their edge twice.
    pub fn route_travel(&self, sequence: &[usize]) -> f64 {
        let open: f64 = sequence
            .windows(2)
            .map(|pair| self.distance(pair[0], pair[1]))
            .sum();
        match self.route {
            RouteKind::Path { .. } => open,
            RouteKind::DepotTour { .. } | RouteKind::FreeTour => {
                if sequence.len() >= 2 {
                    open + self.distance(sequence[sequence.len() - 1], sequence[0])
                } else {
                    0.0
                }
            }
        }
    }

    /// The objective of a route: the cost of its distinct nodes plus the
    /// travel weight times its travel length.
    pub fn objective_of(&self, sequence: &[usize]) -> f64 {
        let stops: f64 = sequence.iter().map(|&node| self.nodes[node].cost).sum();
        stops + self.travel_weight * self.route_travel(sequence)
    }

    /// Checks that a node sequence is a legal route for this instance: every
    /// node in range and visited once, the right ends, every required node on
    /// it, every demand met.
    ///
    /// # Errors
    /// The first problem found, as a [`RouteError`].
    pub fn check_route(&self, sequence: &[usize]) -> Result<(), RouteError> {
        let count = self.nodes.len();
        let mut selected = vec![false; count];
        for &node in sequence {
            if node >= count {
                return Err(RouteError::NodeOutOfRange { node });
            }
            if selected[node] {
                return Err(RouteError::VisitedTwice { node });
            }
            selected[node] = true;
        }
        match self.route {
            RouteKind::Path { start, end } => {
                if sequence.first() != Some(&start) || sequence.last() != Some(&end) {
                    return Err(RouteError::WrongEnds { start, end });
                }
            }
            RouteKind::DepotTour { depot } => {
                if sequence.first() != Some(&depot) {
                    return Err(RouteError::DepotNotFirst { depot });
                }
            }
            RouteKind::FreeTour => {
                if sequence.is_empty() {
                    return Err(RouteError::Empty);
                }
            }
        }
        if let Some(node) = (0..count).find(|&node| self.is_required(node) && !selected[node]) {
            return Err(RouteError::RequiredMissing { node });
        }
        if let Some(target) =
            (0..self.targets.len()).find(|&target| !self.coverage_satisfied(target, &selected))
        {
            return Err(RouteError::NotCovered { target });
        }
        Ok(())
    }
}

/// The normalised coverage coefficients of a cover list against the
/// log-space requirement `requirement` (see [`COVERAGE_TOLERANCE`]), zero
/// entries and the negligible ones ([`NEGLIGIBLE_COVERAGE`]) dropped, in
/// the order of the cover list.
fn normalised_coverage(cover: &[(usize, f64)], requirement: f64) -> Vec<(usize, f64)> {
    let mut terms: Vec<(usize, f64)> = cover
        .iter()
        .filter(|&&(_, probability)| probability > 0.0)
        .map(|&(node, probability)| {
            let log = -(-probability).ln_1p();
            // `log >= requirement` also covers `P = 1` (infinite log) and a
            // delta of 1 met by `P = 1`; a finite log against an infinite
            // requirement gives 0.
            let coefficient = if log >= requirement {
                1.0
            } else {
                log / requirement
            };
            (node, coefficient)
        })
        .filter(|entry| entry.1 > 0.0)
        .collect();
    let mut by_size: Vec<usize> = (0..terms.len()).collect();
    by_size.sort_by(|&first, &second| terms[first].1.total_cmp(&terms[second].1));
    let mut dropped = 0.0;
    let mut keep = vec![true; terms.len()];
    for index in by_size {
        if dropped + terms[index].1 > NEGLIGIBLE_COVERAGE {
            break;
        }
        dropped += terms[index].1;
        keep[index] = false;
    }
    let mut flags = keep.iter();
    terms.retain(|_| *flags.next().unwrap_or(&true));
    terms
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_matrix_larger_than_the_memory_available_is_refused_before_it_is_made() {
        // 10,000 nodes: an 800 MB matrix.
        let error = check_matrix_memory(10_000, || Some(500_000_000)).expect_err("too large");
        assert_eq!(
            error,
            ModelError::MatrixTooLarge {
                count: 10_000,
                bytes: 800_000_000,
                available: 500_000_000
            }
        );
        assert!(error.to_string().contains("10000 nodes"), "{error}");
        assert!(check_matrix_memory(10_000, || Some(900_000_000)).is_ok());
        assert!(check_matrix_memory(10_000, || None).is_ok());
        // Small matrices are not checked at all.
        assert!(check_matrix_memory(100, || Some(0)).is_ok());
    }
}
