//! Routing through a fixed node set: cheapest insertion, then 2-opt and
//! Or-opt.

use super::travel_epsilon;
use crate::model::{Instance, RouteKind};

/// Marks "no successor" (the end of a path) in the linked route.
const NONE: usize = usize::MAX;

/// Whether routes of this instance are closed tours.
pub(crate) fn is_closed(instance: &Instance) -> bool {
    !matches!(instance.route(), RouteKind::Path { .. })
}

/// Cheapest insertion of `node` into the sequence `route` with the entry at
/// position `skip` (if any) removed first: the travel increase and the index
/// in the reduced sequence at which to insert. Never inserts before the first
/// entry (start or depot) nor after the end of a path. Inserting into an empty
/// tour costs 0; into a one-node tour, the edge twice.
pub(crate) fn cheapest_insertion(
    instance: &Instance,
    route: &[usize],
    skip: Option<usize>,
    node: usize,
) -> (f64, usize) {
    let length = route.len() - usize::from(skip.is_some());
    let at = |index: usize| match skip {
        Some(skip) if index >= skip => route[index + 1],
        _ => route[index],
    };
    if length == 0 {
        return (0.0, 0);
    }
    let edges = if is_closed(instance) {
        length
    } else {
        length - 1
    };
    if edges == 0 {
        return (instance.distance(at(0), node), length);
    }
    let ends = |edge: usize| (at(edge), at(if edge + 1 == length { 0 } else { edge + 1 }));
    if instance.has_lazy_distances() {
        let split = |edge: usize, distance: &dyn Fn(usize, usize) -> f64| {
            let (from, to) = ends(edge);
            distance(from, node) + distance(node, to) - instance.distance(from, to)
        };
        return first_least(
            edges,
            |edge| split(edge, &|a, b| instance.distance_lower_bound(a, b)),
            |edge| split(edge, &|a, b| instance.distance(a, b)),
        )
        .map_or((f64::INFINITY, length), |(delta, edge)| (delta, edge + 1));
    }
    let mut best = (f64::INFINITY, length);
    for edge in 0..edges {
        let (from, to) = ends(edge);
        let delta = instance.distance(from, node) + instance.distance(node, to)
            - instance.distance(from, to);
        if delta < best.0 {
            best = (delta, edge + 1);
        }
    }
    best
}

/// The first strict least of `count` values below infinity, as a scan that
/// keeps `(value, index)` whenever a value is below the best so far would
/// find it, but computing `exact(index)` only where `lower(index)` (a lower
/// bound on it, cheap) does not already exceed a value found: first at the
/// index of the least bound, then wherever the bound is at most the least
/// of that value and the values found before the index. Every index whose
/// value could be the least is computed, so the answer is the scan's, ties
/// included (an index whose bound passes a value found before it cannot
/// replace that value, nor, past the reference, be the least).
pub(crate) fn first_least(
    count: usize,
    lower: impl Fn(usize) -> f64,
    mut exact: impl FnMut(usize) -> f64,
) -> Option<(f64, usize)> {
    let closest = (0..count).min_by(|&a, &b| lower(a).total_cmp(&lower(b)))?;
    let reference = exact(closest);
    let mut best: Option<(f64, usize)> = None;
    for index in 0..count {
        let threshold = best.map_or(reference, |entry| entry.0.min(reference));
        let value = if index == closest {
            reference
        } else if lower(index) > threshold {
            continue;
        } else {
            exact(index)
        };
        if value < best.map_or(f64::INFINITY, |entry| entry.0) {
            best = Some((value, index));
        }
    }
    best
}

/// Travel saved by removing the entry at `position` (an inner node of a path,
/// or any node of a tour).
pub(crate) fn removal_saving(instance: &Instance, route: &[usize], position: usize) -> f64 {
    let length = route.len();
    let node = route[position];
    let (before, after) = if is_closed(instance) {
        if length == 1 {
            return 0.0;
        }
        (
            route[(position + length - 1) % length],
            route[(position + 1) % length],
        )
    } else if position == 0 || position + 1 == length {
        let neighbour = if position == 0 { 1 } else { length - 2 };
        return route
            .get(neighbour)
            .map_or(0.0, |&other| instance.distance(node, other));
    } else {
        (route[position - 1], route[position + 1])
    };
    instance.distance(before, node) + instance.distance(node, after)
        - instance.distance(before, after)
}

/// A good route through exactly the nodes of `selected` plus the fixed ends
/// of the route kind (path start and end, depot), which are added if missing.
/// Duplicates in `selected` are ignored; a free tour through no node is the
/// empty sequence.
///
/// Builds the route by cheapest insertion (repeatedly inserting the node with
/// the globally cheapest insertion, at that place), then applies
/// [`improve_route`].
pub fn route_through(instance: &Instance, selected: &[usize]) -> Vec<usize> {
    let count = instance.node_count();
    let mut next = vec![NONE; count];
    let first = match instance.route() {
        RouteKind::Path { start, end } => {
            next[start] = end;
            start
        }
        RouteKind::DepotTour { depot } => {
            next[depot] = depot;
            depot
        }
        RouteKind::FreeTour => match selected.first() {
            Some(&node) => {
                next[node] = node;
                node
            }
            None => return Vec::new(),
        },
    };
    let mut in_route = vec![false; count];
    let mut members = vec![first];
    in_route[first] = true;
    if let RouteKind::Path { end, .. } = instance.route() {
        members.push(end);
        in_route[end] = true;
    }
    let mut pending: Vec<usize> = Vec::with_capacity(selected.len());
    for &node in selected {
        if !in_route[node] {
            in_route[node] = true;
            pending.push(node);
        }
    }

    // Best insertion of every pending node: its cost and the node after which
    // it goes (edges are `(u, next[u])`).
    let insertion = |next: &[usize], members: &[usize], node: usize| {
        let mut best = (f64::INFINITY, NONE);
        for &from in members {
            let to = next[from];
            if to == NONE {
                continue;
            }
            let delta = instance.distance(from, node) + instance.distance(node, to)
                - instance.distance(from, to);
            if delta < best.0 {
                best = (delta, from);
            }
        }
        best
    };
    let mut best: Vec<(f64, usize)> = pending
        .iter()
        .map(|&node| insertion(&next, &members, node))
        .collect();
    while !pending.is_empty() {
        let chosen = (0..pending.len())
            .min_by(|&a, &b| best[a].0.total_cmp(&best[b].0))
            .expect("pending is not empty");
        let node = pending.swap_remove(chosen);
        let (_, from) = best.swap_remove(chosen);
        let to = next[from];
        next[from] = node;
        next[node] = to;
        members.push(node);
        for (index, &other) in pending.iter().enumerate() {
            if best[index].1 == from {
                best[index] = insertion(&next, &members, other);
                continue;
            }
            for (u, v) in [(from, node), (node, to)] {
                let delta = instance.distance(u, other) + instance.distance(other, v)
                    - instance.distance(u, v);
                if delta < best[index].0 {
                    best[index] = (delta, u);
                }
            }
        }
    }

    let mut route = Vec::with_capacity(members.len());
    let mut node = first;
    loop {
        route.push(node);
        node = next[node];
        if node == NONE || node == first {
            break;
        }
    }
    improve_route(instance, &mut route);
    route
}

/// Improves a route in place by 2-opt and Or-opt (moving segments of 1 to 3
/// nodes, in both orientations) until no move shortens the travel by more
/// than [`IMPROVEMENT_EPSILON`](super::IMPROVEMENT_EPSILON).
///
/// The node set and the fixed ends (path start and end, the depot at position
/// 0) never change, and the travel never increases. Deltas are exact, so
/// non-metric distances are fine. For free tours the sequence is also rotated
/// between rounds so that segments through position 0 get moved too.
pub fn improve_route(instance: &Instance, route: &mut [usize]) {
    let length = route.len();
    // Paths need two inner nodes and tours four nodes before order matters.
    if length < 4 {
        return;
    }
    let closed = is_closed(instance);
    let rotate = instance.route() == RouteKind::FreeTour;
    let rounds_needed = if rotate { 2 } else { 1 };
    let mut idle_rounds = 0;
    while idle_rounds < rounds_needed {
        let mut improved = false;
        while two_opt_pass(instance, route, closed) | or_opt_pass(instance, route, closed) {
            improved = true;
        }
        idle_rounds = if improved { 0 } else { idle_rounds + 1 };
        if rotate {
            route.rotate_left(length / 2);
        }
    }
}

/// One first-improvement 2-opt pass: reverses `route[i+1..=j]` when replacing
/// the edges after positions `i` and `j` shortens the route. Position 0 never
/// moves. Returns whether anything improved.
fn two_opt_pass(instance: &Instance, route: &mut [usize], closed: bool) -> bool {
    let length = route.len();
    let edges = if closed { length } else { length - 1 };
    let mut improved = false;
    for i in 0..edges {
        for j in i + 2..edges {
            if closed && i == 0 && j == length - 1 {
                continue;
            }
            let (a, b) = (route[i], route[i + 1]);
            let (c, d) = (route[j], route[(j + 1) % length]);
            let delta = instance.distance(a, c) + instance.distance(b, d)
                - instance.distance(a, b)
                - instance.distance(c, d);
            if delta < -travel_epsilon(instance) {
                route[i + 1..=j].reverse();
                improved = true;
            }
        }
    }
    improved
}

/// One Or-opt pass: for every segment of 1 to 3 nodes not containing
/// position 0 (nor the end of a path), moves it to its best other place,
/// either orientation, when that shortens the route. Returns whether anything
/// improved.
fn or_opt_pass(instance: &Instance, route: &mut [usize], closed: bool) -> bool {
    let length = route.len();
    let edges = if closed { length } else { length - 1 };
    // Exclusive upper bound of the segment's end.
    let limit = if closed { length } else { length - 1 };
    let distance = |a: usize, b: usize| instance.distance(a, b);
    let mut improved = false;
    for size in 1..=3 {
        let mut start = 1;
        while start + size <= limit {
            let stop = start + size - 1;
            let (first, last) = (route[start], route[stop]);
            let before = route[start - 1];
            let after = route[(stop + 1) % length];
            let saving = distance(before, first) + distance(last, after) - distance(before, after);
            let mut best = (-travel_epsilon(instance), NONE, false);
            for edge in (0..edges).filter(|&edge| edge + 1 < start || edge > stop) {
                let (u, v) = (route[edge], route[(edge + 1) % length]);
                let base = distance(u, v) + saving;
                let forward = distance(u, first) + distance(last, v) - base;
                let backward = distance(u, last) + distance(first, v) - base;
                if forward < best.0 {
                    best = (forward, edge, false);
                }
                if backward < best.0 {
                    best = (backward, edge, true);
                }
            }
            let (_, edge, reversed) = best;
            if edge != NONE {
                let placed = if edge > stop {
                    route[start..=edge].rotate_left(size);
                    edge + 1 - size
                } else {
                    route[edge + 1..=stop].rotate_right(size);
                    edge + 1
                };
                if reversed {
                    route[placed..placed + size].reverse();
                }
                improved = true;
            }
            start += 1;
        }
    }
    improved
}
