//! The global minimum cut of an undirected graph with non-negative
//! weights, by the maximum-adjacency phases of Stoer and Wagner.
//!
//! Each phase orders the current (merged) vertices by maximum adjacency;
//! the weight joining the last vertex to all the others is a cut (the
//! "cut of the phase"), and the smallest cut of the phases is a global
//! minimum cut. The last two vertices are then merged. With a binary heap
//! a phase costs `O(E log E)`, the whole run `O(V E log E)`.
//!
//! The separation of subtour cuts uses its value as a lower bound on every
//! minimum cut: when it reaches every threshold no subtour cut is violated
//! and the maximum flows are skipped. The light cuts of the phases
//! ([`minimum_cut_phases`]) are candidate subtour cuts themselves: when one
//! of them is violated the maximum flows are skipped too.
//!
//! # References
//! - M. Stoer, F. Wagner. A simple min-cut algorithm. Journal of the ACM
//!   44(4):585-591, 1997.

use std::cmp::Ordering;
use std::collections::{BTreeMap, BinaryHeap};

/// A heap entry: a key and its vertex, ordered by key (then vertex, for a
/// deterministic order).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Keyed(f64, usize);

impl Eq for Keyed {}

impl PartialOrd for Keyed {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Keyed {
    fn cmp(&self, other: &Self) -> Ordering {
        self.0.total_cmp(&other.0).then(other.1.cmp(&self.1))
    }
}

/// The weight of a global minimum cut of the graph on `vertices` vertices
/// with the weighted undirected `edges` (parallel edges add up, loops are
/// ignored); `f64::INFINITY` for fewer than two vertices.
///
/// # Complexity
/// `O(V E log E)` time, `O(V + E)` memory.
pub fn global_minimum_cut(vertices: usize, edges: &[(usize, usize, f64)]) -> f64 {
    minimum_cut_phases(vertices, edges, f64::NEG_INFINITY).minimum
}

/// What [`minimum_cut_phases`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct PhaseCuts {
    /// The weight of a global minimum cut (`f64::INFINITY` for fewer than
    /// two vertices).
    pub minimum: f64,
    /// The cuts of the phases lighter than the bound asked for, each as the
    /// sorted vertices on the side of its phase's last vertex (the vertices
    /// merged into it so far), in the order of the phases.
    pub light: Vec<Vec<usize>>,
}

/// The Stoer-Wagner phases of the graph of [`global_minimum_cut`]: the
/// global minimum cut's weight and every cut of a phase whose weight is
/// below `below` (each is a cut of the graph with that weight, so all of
/// them are at least the minimum and the minimum is among them when it is
/// below `below`). Deterministic: ties go to the lower vertex.
///
/// # Complexity
/// `O(V E log E)` time, `O(V^2 + E)` memory at most (the light sets).
pub fn minimum_cut_phases(vertices: usize, edges: &[(usize, usize, f64)], below: f64) -> PhaseCuts {
    let mut adjacent: Vec<BTreeMap<usize, f64>> = vec![BTreeMap::new(); vertices];
    for &(a, b, weight) in edges {
        if a != b {
            *adjacent[a].entry(b).or_insert(0.0) += weight;
            *adjacent[b].entry(a).or_insert(0.0) += weight;
        }
    }
    let mut members: Vec<Vec<usize>> = (0..vertices).map(|vertex| vec![vertex]).collect();
    let mut light = Vec::new();
    let mut alive: Vec<usize> = (0..vertices).collect();
    let mut best = f64::INFINITY;
    let mut key = vec![0.0f64; vertices];
    let mut added = vec![false; vertices];
    let mut heap = BinaryHeap::new();
    while alive.len() > 1 {
        for &vertex in &alive {
            key[vertex] = 0.0;
            added[vertex] = false;
            heap.push(Keyed(0.0, vertex));
        }
        let mut previous = None;
        let mut last = None;
        let mut last_key = 0.0;
        while let Some(Keyed(value, vertex)) = heap.pop() {
            if added[vertex] || value != key[vertex] {
                continue;
            }
            added[vertex] = true;
            previous = last;
            last = Some(vertex);
            last_key = value;
            for (&next, &weight) in &adjacent[vertex] {
                if !added[next] {
                    key[next] += weight;
                    heap.push(Keyed(key[next], next));
                }
            }
        }
        let (Some(previous), Some(last)) = (previous, last) else {
            break;
        };
        best = best.min(last_key);
        if last_key < below {
            let mut side = members[last].clone();
            side.sort_unstable();
            light.push(side);
        }
        // Merge `last` into `previous`.
        let moved = std::mem::take(&mut adjacent[last]);
        for (next, weight) in moved {
            adjacent[next].remove(&last);
            if next == previous {
                continue;
            }
            *adjacent[previous].entry(next).or_insert(0.0) += weight;
            *adjacent[next].entry(previous).or_insert(0.0) += weight;
        }
        let merged = std::mem::take(&mut members[last]);
        members[previous].extend(merged);
        alive.retain(|&vertex| vertex != last);
    }
    PhaseCuts {
        minimum: best,
        light,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_triangles_joined_by_a_light_edge() {
        let edges = [
            (0, 1, 1.0),
            (1, 2, 1.0),
            (0, 2, 1.0),
            (3, 4, 1.0),
            (4, 5, 1.0),
            (3, 5, 1.0),
            (2, 3, 0.5),
        ];
        assert!((global_minimum_cut(6, &edges) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn disconnected_graph_has_a_zero_cut() {
        assert_eq!(global_minimum_cut(3, &[(0, 1, 2.0)]), 0.0);
        assert_eq!(global_minimum_cut(1, &[]), f64::INFINITY);
    }

    proptest::proptest! {
        /// The value equals the brute-force minimum over every proper
        /// vertex subset.
        #[test]
        fn value_equals_the_brute_force_minimum_cut(
            vertices in 2usize..=7,
            edges in proptest::collection::vec((0usize..7, 0usize..7, 0u32..=8), 0..18),
        ) {
            let list: Vec<(usize, usize, f64)> = edges
                .iter()
                .map(|&(a, b, quarters)| (a % vertices, b % vertices, f64::from(quarters) * 0.25))
                .collect();
            let weight_of = |inside: &dyn Fn(usize) -> bool| -> f64 {
                list.iter()
                    .filter(|&&(a, b, _)| inside(a) != inside(b))
                    .map(|&(_, _, weight)| weight)
                    .sum()
            };
            let mut best = f64::INFINITY;
            for mask in 1u32..(1 << vertices) - 1 {
                best = best.min(weight_of(&|vertex| (mask >> vertex) & 1 == 1));
            }
            let value = global_minimum_cut(vertices, &list);
            proptest::prop_assert!((value - best).abs() < 1e-9, "{value} vs {best}");
        }

        /// Every light phase cut is a proper vertex subset whose cut weighs
        /// less than the bound, and a minimum cut below the bound is among
        /// them.
        #[test]
        fn light_phase_cuts_are_cuts_below_the_bound(
            vertices in 2usize..=7,
            edges in proptest::collection::vec((0usize..7, 0usize..7, 0u32..=8), 0..18),
            bound_quarters in 0u32..=12,
        ) {
            let list: Vec<(usize, usize, f64)> = edges
                .iter()
                .map(|&(a, b, quarters)| (a % vertices, b % vertices, f64::from(quarters) * 0.25))
                .collect();
            let below = f64::from(bound_quarters) * 0.25 + 0.125;
            let phases = minimum_cut_phases(vertices, &list, below);
            let mut lightest = f64::INFINITY;
            for side in &phases.light {
                proptest::prop_assert!(!side.is_empty() && side.len() < vertices);
                proptest::prop_assert!(side.windows(2).all(|pair| pair[0] < pair[1]));
                let weight: f64 = list
                    .iter()
                    .filter(|&&(a, b, _)| side.contains(&a) != side.contains(&b))
                    .map(|&(_, _, weight)| weight)
                    .sum();
                proptest::prop_assert!(weight < below, "{weight} not below {below}");
                lightest = lightest.min(weight);
            }
            if phases.minimum < below {
                proptest::prop_assert!((lightest - phases.minimum).abs() < 1e-9);
            } else {
                proptest::prop_assert!(phases.light.is_empty());
            }
        }
    }
}
