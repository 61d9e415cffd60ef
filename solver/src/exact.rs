//! The reference solver: Held-Karp dynamic programming over every subset of
//! nodes, used as the test oracle of the branch-and-cut.
//!
//! The table `dp[S][j]` (cheapest path from an anchor through exactly the
//! nodes of `S`, ending at `j`) is computed once over all subsets; every subset
//! that contains the required nodes and meets every demand
//! ([`Instance::selection_feasible`]) is then closed into a route and costed.
//!
//! - Path `start..end`: the anchor is `start`, subsets range over the other
//!   nodes except `end`, which is appended last (an empty subset travels the
//!   edge `start`–`end`).
//! - Depot tour: the anchor is the depot and the path returns to it (an empty
//!   subset travels 0, one node travels its edge to the depot twice).
//! - Free tour: subsets range over all nodes and the anchor of a subset is its
//!   smallest node (one node travels 0, two nodes travel their edge twice).
//!
//! Time is `O(2^m m^2)` and memory `2^m m` entries of 9 bytes, where `m` is
//! the number of free nodes (`n - 2`, `n - 1` or `n`).

use std::time::Instant;

use thiserror::Error;

use crate::model::{Instance, RouteKind};
use crate::solution::{Solution, Stats, Status};

/// Absolute cap on the number of nodes the exact solver accepts, whatever
/// [`ExactLimits::max_nodes`] says: 20 nodes already need about 190 MB.
pub const MAX_EXACT_NODES: usize = 20;

/// Size limits of [`solve_exact`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExactLimits {
    /// Largest number of nodes accepted (default 16, which needs about 10 MB
    /// and well under a second). Values above [`MAX_EXACT_NODES`] are capped.
    pub max_nodes: usize,
}

impl Default for ExactLimits {
    /// `max_nodes = 16`.
    fn default() -> Self {
        ExactLimits { max_nodes: 16 }
    }
}

/// Why [`solve_exact`] refused an instance.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum ExactError {
    /// The instance has more nodes than the limit.
    #[error("the instance has {nodes} nodes, more than the {limit} the exact solver accepts")]
    TooLarge {
        /// Number of nodes of the instance.
        nodes: usize,
        /// The effective limit.
        limit: usize,
    },
}

/// Solves an instance exactly by dynamic programming over all subsets.
///
/// Returns [`Status::Optimal`] with an optimal route and `bound` equal to its
/// objective (recomputed from the route by [`Solution::from_route`]), or
/// [`Status::Infeasible`] with no route and `bound = +inf`.
///
/// # Errors
/// [`ExactError::TooLarge`] when the instance has more nodes than
/// `limits.max_nodes` (capped at [`MAX_EXACT_NODES`]).
pub fn solve_exact(instance: &Instance, limits: &ExactLimits) -> Result<Solution, ExactError> {
    let clock = Instant::now();
    let nodes = instance.node_count();
    let limit = limits.max_nodes.min(MAX_EXACT_NODES);
    if nodes > limit {
        return Err(ExactError::TooLarge { nodes, limit });
    }
    let route = match instance.route() {
        RouteKind::Path { start, end } => solve_anchored(instance, start, Some(end)),
        RouteKind::DepotTour { depot } => solve_anchored(instance, depot, None),
        RouteKind::FreeTour => solve_free(instance),
    };
    let mut stats = Stats {
        time_seconds: clock.elapsed().as_secs_f64(),
        ..Stats::default()
    };
    Ok(match route {
        Some(route) => {
            let objective = instance.objective_of(&route);
            stats.root_bound = objective;
            stats.time_to_first = Some(stats.time_seconds);
            stats.time_to_best = Some(stats.time_seconds);
            Solution::from_route(instance, Status::Optimal, Some(route), objective, stats)
        }
        None => {
            stats.root_bound = f64::INFINITY;
            Solution::from_route(instance, Status::Infeasible, None, f64::INFINITY, stats)
        }
    })
}

/// Marks a table entry whose predecessor is the anchor itself.
const FROM_ANCHOR: u8 = u8::MAX;

/// Iterates over the set bits of a mask, lowest first.
fn bits(mut mask: usize) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        if mask == 0 {
            return None;
        }
        let bit = mask.trailing_zeros() as usize;
        mask &= mask - 1;
        Some(bit)
    })
}

/// Node costs of a selection plus the travel weight times `travel`.
fn route_cost(instance: &Instance, selected: &[bool], travel: f64) -> f64 {
    let stops: f64 = instance
        .nodes()
        .iter()
        .zip(selected)
        .filter(|entry| *entry.1)
        .map(|entry| entry.0.cost)
        .sum();
    stops + instance.travel_weight() * travel
}

/// Path from `anchor` through a subset of the other nodes, closed at `end`
/// (a path) or back at `anchor` (a depot tour).
fn solve_anchored(instance: &Instance, anchor: usize, end: Option<usize>) -> Option<Vec<usize>> {
    let count = instance.node_count();
    let free: Vec<usize> = (0..count)
        .filter(|&node| node != anchor && Some(node) != end)
        .collect();
    let width = free.len();
    let subsets = 1usize << width;
    let distance = |a: usize, b: usize| instance.distance(free[a], free[b]);

    let mut cost = vec![f64::INFINITY; subsets * width];
    let mut parent = vec![FROM_ANCHOR; subsets * width];
    for (index, &node) in free.iter().enumerate() {
        cost[(1 << index) * width + index] = instance.distance(anchor, node);
    }
    for mask in 1..subsets {
        for last in bits(mask) {
            let previous = mask ^ (1 << last);
            if previous == 0 {
                continue;
            }
            let mut best = f64::INFINITY;
            let mut arg = FROM_ANCHOR;
            for before in bits(previous) {
                let value = cost[previous * width + before] + distance(before, last);
                if value < best {
                    best = value;
                    arg = before as u8;
                }
            }
            cost[mask * width + last] = best;
            parent[mask * width + last] = arg;
        }
    }

    let closing = end.unwrap_or(anchor);
    let mut selected = vec![false; count];
    let mut best: Option<(f64, usize, Option<usize>)> = None;
    for mask in 0..subsets {
        selected.iter_mut().for_each(|flag| *flag = false);
        selected[anchor] = true;
        selected[closing] = true;
        for index in bits(mask) {
            selected[free[index]] = true;
        }
        if !instance.selection_feasible(&selected) {
            continue;
        }
        let (travel, last) = if mask == 0 {
            (instance.distance(anchor, closing), None)
        } else {
            let mut travel = f64::INFINITY;
            let mut last = 0;
            for index in bits(mask) {
                let value = cost[mask * width + index] + instance.distance(free[index], closing);
                if value < travel {
                    travel = value;
                    last = index;
                }
            }
            (travel, Some(last))
        };
        let value = route_cost(instance, &selected, travel);
        if best.is_none_or(|entry| value < entry.0) {
            best = Some((value, mask, last));
        }
    }

    let (_, mut mask, last) = best?;
    let mut reversed = Vec::new();
    if let Some(mut index) = last {
        loop {
            reversed.push(free[index]);
            let before = parent[mask * width + index];
            if before == FROM_ANCHOR {
                break;
            }
            mask ^= 1 << index;
            index = before as usize;
        }
    }
    let mut route = vec![anchor];
    route.extend(reversed.iter().rev());
    if let Some(end) = end {
        route.push(end);
    }
    Some(route)
}

/// Free tour: for each subset, a path from its smallest node through the rest
/// and back.
fn solve_free(instance: &Instance) -> Option<Vec<usize>> {
    let width = instance.node_count();
    let subsets = 1usize << width;
    let mut cost = vec![f64::INFINITY; subsets * width];
    let mut parent = vec![FROM_ANCHOR; subsets * width];
    for node in 0..width {
        cost[(1 << node) * width + node] = 0.0;
    }
    for mask in 1..subsets {
        let anchor = mask.trailing_zeros() as usize;
        for last in bits(mask).filter(|&node| node != anchor) {
            let previous = mask ^ (1 << last);
            let mut best = f64::INFINITY;
            let mut arg = FROM_ANCHOR;
            for before in bits(previous) {
                // Entries ending at the anchor are infinite unless `previous`
                // is the anchor alone.
                let value = cost[previous * width + before] + instance.distance(before, last);
                if value < best {
                    best = value;
                    arg = before as u8;
                }
            }
            cost[mask * width + last] = best;
            parent[mask * width + last] = arg;
        }
    }

    let mut selected = vec![false; width];
    let mut best: Option<(f64, usize, usize)> = None;
    for mask in 1..subsets {
        for (node, flag) in selected.iter_mut().enumerate() {
            *flag = mask & (1 << node) != 0;
        }
        if !instance.selection_feasible(&selected) {
            continue;
        }
        let anchor = mask.trailing_zeros() as usize;
        let (travel, last) = if mask == 1 << anchor {
            (0.0, anchor)
        } else {
            let mut travel = f64::INFINITY;
            let mut last = anchor;
            for node in bits(mask).filter(|&node| node != anchor) {
                let value = cost[mask * width + node] + instance.distance(node, anchor);
                if value < travel {
                    travel = value;
                    last = node;
                }
            }
            (travel, last)
        };
        let value = route_cost(instance, &selected, travel);
        if best.is_none_or(|entry| value < entry.0) {
            best = Some((value, mask, last));
        }
    }

    let (_, mut mask, mut node) = best?;
    let mut route = Vec::new();
    loop {
        route.push(node);
        if mask == 1 << node {
            break;
        }
        let before = parent[mask * width + node];
        mask ^= 1 << node;
        node = before as usize;
    }
    route.reverse();
    Some(route)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Demand, Distances, Node, Target};
    use crate::test_support::instance_strategy;
    use proptest::prelude::*;

    /// Independent oracle: every subset, every order, costed by the model.
    fn brute_force(instance: &Instance) -> Option<f64> {
        let count = instance.node_count();
        assert!(count <= 7);
        let mut best: Option<f64> = None;
        let mut selected = vec![false; count];
        for mask in 0..(1usize << count) {
            for (node, flag) in selected.iter_mut().enumerate() {
                *flag = mask & (1 << node) != 0;
            }
            if mask == 0 || !instance.selection_feasible(&selected) {
                continue;
            }
            let mut nodes: Vec<usize> = (0..count).filter(|&node| selected[node]).collect();
            permute(&mut nodes, 0, &mut |sequence| {
                if instance.check_route(sequence).is_ok() {
                    let value = instance.objective_of(sequence);
                    if best.is_none_or(|current| value < current) {
                        best = Some(value);
                    }
                }
            });
        }
        best
    }

    fn permute(items: &mut Vec<usize>, from: usize, visit: &mut impl FnMut(&[usize])) {
        if from == items.len() {
            visit(items);
            return;
        }
        for index in from..items.len() {
            items.swap(from, index);
            permute(items, from + 1, visit);
            items.swap(from, index);
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]
        #[test]
        fn held_karp_matches_brute_force(instance in instance_strategy(1, 7)) {
            let solution = solve_exact(&instance, &ExactLimits::default()).unwrap();
            match brute_force(&instance) {
                None => {
                    prop_assert_eq!(solution.status, Status::Infeasible);
                    prop_assert!(solution.route.is_empty());
                    prop_assert_eq!(solution.bound, f64::INFINITY);
                }
                Some(best) => {
                    prop_assert_eq!(solution.status, Status::Optimal);
                    prop_assert_eq!(instance.check_route(&solution.route), Ok(()));
                    let objective = solution.objective.unwrap();
                    prop_assert!((objective - best).abs() <= 1e-9 * best.max(1.0),
                        "held-karp {} brute force {}", objective, best);
                    prop_assert_eq!(solution.bound, objective);
                }
            }
        }
    }

    fn matrix_instance(route: RouteKind, rows: Vec<Vec<f64>>, targets: Vec<Target>) -> Instance {
        let nodes = (0..rows.len()).map(|_| Node::with_cost(0.0)).collect();
        Instance::new("t", route, nodes, Distances::Matrix(rows), 1.0, targets).unwrap()
    }

    #[test]
    fn small_routes_follow_the_conventions() {
        let rows = vec![
            vec![0.0, 3.0, 5.0],
            vec![3.0, 0.0, 4.0],
            vec![5.0, 4.0, 0.0],
        ];
        let want = |node: usize| Target {
            demand: Demand::Probability(0.5),
            cover: vec![(node, 0.9)],
        };
        // Depot alone travels nothing.
        let alone = matrix_instance(RouteKind::DepotTour { depot: 0 }, rows.clone(), vec![]);
        let solution = solve_exact(&alone, &ExactLimits::default()).unwrap();
        assert_eq!(solution.route, vec![0]);
        assert_eq!(solution.objective, Some(0.0));
        // Depot and one node: the edge twice.
        let pair = matrix_instance(
            RouteKind::DepotTour { depot: 0 },
            rows.clone(),
            vec![want(2)],
        );
        let solution = solve_exact(&pair, &ExactLimits::default()).unwrap();
        assert_eq!(solution.route, vec![0, 2]);
        assert_eq!(solution.objective, Some(10.0));
        // A path with no stop travels start-end once; a non-metric detour is
        // still taken when demanded.
        let path = matrix_instance(RouteKind::Path { start: 0, end: 2 }, rows.clone(), vec![]);
        let solution = solve_exact(&path, &ExactLimits::default()).unwrap();
        assert_eq!(solution.route, vec![0, 2]);
        assert_eq!(solution.objective, Some(5.0));
        // Free tour with one node travels nothing.
        let free = matrix_instance(RouteKind::FreeTour, rows, vec![want(1)]);
        let solution = solve_exact(&free, &ExactLimits::default()).unwrap();
        assert_eq!(solution.route, vec![1]);
        assert_eq!(solution.objective, Some(0.0));
    }

    #[test]
    fn two_mandatory_members_of_a_cluster_are_infeasible() {
        let rows = vec![vec![0.0, 1.0], vec![1.0, 0.0]];
        let target = Target {
            demand: Demand::ExactlyOne,
            cover: vec![(0, 0.0), (1, 0.0)],
        };
        let instance = matrix_instance(RouteKind::Path { start: 0, end: 1 }, rows, vec![target]);
        let solution = solve_exact(&instance, &ExactLimits::default()).unwrap();
        assert_eq!(solution.status, Status::Infeasible);
        assert_eq!(solution.objective, None);
        assert_eq!(solution.bound, f64::INFINITY);
    }

    #[test]
    fn refuses_large_instances() {
        let count = 17;
        let rows = vec![vec![1.0; count]; count];
        let instance = matrix_instance(RouteKind::FreeTour, rows, vec![]);
        assert_eq!(
            solve_exact(&instance, &ExactLimits::default()),
            Err(ExactError::TooLarge {
                nodes: 17,
                limit: 16
            })
        );
        let capped = ExactLimits { max_nodes: 1000 };
        assert!(solve_exact(&instance, &capped).is_ok());
    }
}
