//! The global minimum cut of an undirected graph with non-negative
//! weights, by the maximum-adjacency phases of Stoer and Wagner, with the
//! light cuts met on the way.
//!
//! Each phase orders the current (merged) vertices by maximum adjacency;
//! the weight joining the last vertex to all the others is a cut (the
//! "cut of the phase"), and the smallest cut of the phases is a global
//! minimum cut. The last two vertices are then merged. With a binary heap
//! a phase costs `O(E log E)`, the whole run `O(V E log E)`.
//!
//! The separation of subtour cuts uses it twice: its value bounds every
//! minimum cut from below (when it reaches every threshold no subtour cut
//! is violated and the maximum flows can be skipped), and the cuts of the
//! phases lighter than a threshold are candidate violated cuts.
//!
//! # References
//! - M. Stoer, F. Wagner. A simple min-cut algorithm. Journal of the ACM
//!   44(4):585-591, 1997.

use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};

/// The result of [`global_minimum_cut`].
#[derive(Debug, Clone, PartialEq)]
pub struct GlobalCut {
    /// The weight of a global minimum cut (`f64::INFINITY` for fewer than
    /// two vertices).
    pub value: f64,
    /// The cuts of the phases lighter than the caller's bound: one side
    /// (vertex indices of the input, sorted) and the cut's weight.
    pub light: Vec<(Vec<usize>, f64)>,
}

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

/// The global minimum cut of the graph on `vertices` vertices with the
/// weighted undirected `edges` (parallel edges add up, loops are ignored),
/// and every cut of a phase whose weight is below `light_below`.
///
/// # Complexity
/// `O(V E log E)` time, `O(V + E)` memory besides the light cuts.
pub fn global_minimum_cut(
    vertices: usize,
    edges: &[(usize, usize, f64)],
    light_below: f64,
) -> GlobalCut {
    let mut adjacent: Vec<HashMap<usize, f64>> = vec![HashMap::new(); vertices];
    for &(a, b, weight) in edges {
        if a != b {
            *adjacent[a].entry(b).or_insert(0.0) += weight;
            *adjacent[b].entry(a).or_insert(0.0) += weight;
        }
    }
    let mut members: Vec<Vec<usize>> = (0..vertices).map(|vertex| vec![vertex]).collect();
    let mut alive: Vec<usize> = (0..vertices).collect();
    let mut best = f64::INFINITY;
    let mut light = Vec::new();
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
        if last_key < light_below {
            let mut side = members[last].clone();
            side.sort_unstable();
            light.push((side, last_key));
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
        let gone = std::mem::take(&mut members[last]);
        members[previous].extend(gone);
        alive.retain(|&vertex| vertex != last);
    }
    GlobalCut { value: best, light }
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
        let cut = global_minimum_cut(6, &edges, 0.75);
        assert!((cut.value - 0.5).abs() < 1e-12);
        assert!(cut
            .light
            .iter()
            .any(|(side, _)| side == &vec![0, 1, 2] || side == &vec![3, 4, 5]));
    }

    #[test]
    fn disconnected_graph_has_a_zero_cut() {
        let cut = global_minimum_cut(3, &[(0, 1, 2.0)], 1.0);
        assert_eq!(cut.value, 0.0);
    }

    proptest::proptest! {
        /// The value equals the brute-force minimum over every proper
        /// vertex subset, and every light cut is a proper subset whose
        /// weight is the reported one.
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
            let cut = global_minimum_cut(vertices, &list, f64::INFINITY);
            proptest::prop_assert!((cut.value - best).abs() < 1e-9, "{} vs {best}", cut.value);
            proptest::prop_assert_eq!(cut.light.len(), vertices - 1);
            for (side, weight) in &cut.light {
                proptest::prop_assert!(!side.is_empty() && side.len() < vertices);
                let actual = weight_of(&|vertex| side.contains(&vertex));
                proptest::prop_assert!((actual - weight).abs() < 1e-9);
            }
        }
    }
}
