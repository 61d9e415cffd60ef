//! Node-level local search: drop a node, swap a selected node for an
//! unselected one, or merge two selected nodes into one unselected node.

use super::cover::CoverState;
use super::route::{first_least, improve_route, is_closed, removal_saving};
use super::{objective_epsilon, LOCAL_SEARCH_MAX_PASSES};
use crate::limits::StopCheck;
use crate::model::Instance;

/// Improves a valid route by node-level moves that keep it feasible.
///
/// Moves: drop a non-required node; swap a selected non-required node for an
/// unselected one; merge two selected non-required nodes into one unselected
/// node. A swap or merge only tries the nodes that contribute to every
/// demand the removed nodes leave unmet (so a member of an exactly-one
/// cluster is only swapped for another member of its cluster, which is
/// what lets the generalized TSP change its cluster representatives). A move
/// is screened by its exact local delta (removal, then cheapest insertion);
/// a move that passes is built, routed by [`improve_route`], and accepted
/// when [`Instance::objective_of`] decreases by more than
/// [`IMPROVEMENT_EPSILON`](super::IMPROVEMENT_EPSILON). First improvement,
/// at most [`LOCAL_SEARCH_MAX_PASSES`] passes.
///
/// The input must pass [`Instance::check_route`]; so does the output, whose
/// objective is never higher than the input's.
pub fn local_search(instance: &Instance, route: Vec<usize>) -> Vec<usize> {
    local_search_until(instance, route, &mut StopCheck::never())
}

/// [`local_search`] that stops early, with the best route so far, when
/// `stop` reports a limit (polled between moves).
pub fn local_search_until(
    instance: &Instance,
    route: Vec<usize>,
    stop: &mut StopCheck,
) -> Vec<usize> {
    let mut state = CoverState::new(instance);
    improve_selection(instance, route, &mut state, stop)
}

/// [`local_search_until`] with a reusable selection state (reset to the
/// route first; left as the selection of the result).
pub(crate) fn improve_selection<'a>(
    instance: &'a Instance,
    mut route: Vec<usize>,
    state: &mut CoverState<'a>,
    stop: &mut StopCheck,
) -> Vec<usize> {
    improve_route(instance, &mut route);
    state.reset_to(&route);
    let mut search = Search {
        instance,
        state,
        objective: instance.objective_of(&route),
        candidate: Vec::with_capacity(route.len() + 1),
        distances: RouteDistances::new(instance, &route),
        route,
        unmet: Vec::new(),
        replacements: Vec::new(),
        reduced: Vec::new(),
    };
    for _ in 0..LOCAL_SEARCH_MAX_PASSES {
        if stop.check().is_some() {
            break;
        }
        let dropped = search.drop_pass();
        let swapped = search.swap_pass(stop);
        let merged = !swapped && search.merge_pass(stop);
        if !(dropped || swapped || merged) {
            break;
        }
    }
    debug_assert_eq!(instance.check_route(&search.route), Ok(()));
    search.route
}

/// Distances between nodes and the entries of the current route, computed
/// once per node and route: the swap and merge moves price hundreds of
/// insertions into the same route, and the distance look-ups (scattered over
/// a large matrix) are what they cost.
struct RouteDistances {
    /// Per node: its distance to each route entry, in route order (empty
    /// until asked for, for this route).
    rows: Vec<Vec<f64>>,
    /// The nodes whose row is filled.
    filled: Vec<usize>,
    /// Per route position: the distance to the next entry (cyclically).
    edges: Vec<f64>,
    /// Scratch of the lazy insertions ([`RouteDistances::list_places`]).
    places: Vec<(usize, usize, usize)>,
}

impl RouteDistances {
    fn new(instance: &Instance, route: &[usize]) -> Self {
        let mut distances = RouteDistances {
            rows: vec![Vec::new(); instance.node_count()],
            filled: Vec::new(),
            edges: Vec::new(),
            places: Vec::new(),
        };
        distances.reset(instance, route);
        distances
    }

    /// Forgets the rows: the route changed.
    fn reset(&mut self, instance: &Instance, route: &[usize]) {
        for node in self.filled.drain(..) {
            self.rows[node].clear();
        }
        let length = route.len();
        self.edges.clear();
        self.edges.extend(
            (0..length).map(|index| instance.distance(route[index], route[(index + 1) % length])),
        );
    }

    /// Cheapest insertion of `node` into `route` with the entries at the
    /// increasing positions `skip` removed first, exactly as
    /// [`cheapest_insertion`](super::route::cheapest_insertion) prices it: the travel increase and the index
    /// in the reduced sequence at which to insert.
    fn insertion(
        &mut self,
        instance: &Instance,
        route: &[usize],
        skip: &[usize],
        node: usize,
    ) -> (f64, usize) {
        if instance.has_lazy_distances() {
            return self.lazy_insertion(instance, route, skip, node);
        }
        if self.rows[node].is_empty() && !route.is_empty() {
            let row = &mut self.rows[node];
            row.extend(route.iter().map(|&entry| instance.distance(entry, node)));
            self.filled.push(node);
        }
        let row = &self.rows[node];
        let length = route.len();
        let closed = is_closed(instance);
        let between = |from: usize, to: usize| {
            if to == (from + 1) % length {
                self.edges[from]
            } else {
                instance.distance(route[from], route[to])
            }
        };
        // Edges of the reduced sequence: from each kept entry to the next
        // kept one (inserting there puts the node at the latter's reduced
        // index), and for a tour from the last back to the first.
        let mut best = (f64::INFINITY, 0);
        let mut first = None;
        let mut previous = None;
        let mut kept = 0;
        for position in (0..length).filter(|position| !skip.contains(position)) {
            if let Some(from) = previous {
                let delta = row[from] + row[position] - between(from, position);
                if delta < best.0 {
                    best = (delta, kept);
                }
            } else {
                first = Some(position);
            }
            previous = Some(position);
            kept += 1;
        }
        let (Some(first), Some(last)) = (first, previous) else {
            return (0.0, 0);
        };
        if closed {
            let delta = row[last] + row[first] - between(last, first);
            if delta < best.0 {
                best = (delta, kept);
            }
        } else if kept == 1 {
            return (row[first], 1);
        }
        best
    }

    /// Lists the places of an insertion into `route` with the positions
    /// `skip` removed in `self.places`: `(from, to, reduced index)` for
    /// each pair of consecutive kept positions, then a tour's closing pair
    /// (the order and indices of [`RouteDistances::insertion`]). Returns
    /// the number of kept positions and the first of them.
    fn list_places(&mut self, closed: bool, length: usize, skip: &[usize]) -> (usize, usize) {
        self.places.clear();
        let (mut first, mut previous, mut kept) = (0, None, 0);
        for position in (0..length).filter(|position| !skip.contains(position)) {
            match previous {
                Some(from) => self.places.push((from, position, kept)),
                None => first = position,
            }
            previous = Some(position);
            kept += 1;
        }
        if let (true, Some(last)) = (closed, previous) {
            self.places.push((last, first, kept));
        }
        (kept, first)
    }

    /// A lower bound on [`RouteDistances::insertion`]'s travel increase
    /// that computes no distance to `node` on a lazy instance (the least
    /// over the places of the distances' lower bounds); on a full matrix,
    /// minus infinity (the exact price is as cheap).
    fn insertion_lower_bound(
        &mut self,
        instance: &Instance,
        route: &[usize],
        skip: &[usize],
        node: usize,
    ) -> f64 {
        if !instance.has_lazy_distances() {
            return f64::NEG_INFINITY;
        }
        let closed = is_closed(instance);
        let (kept, first) = self.list_places(closed, route.len(), skip);
        let lower = |position: usize| instance.distance_lower_bound(route[position], node);
        match kept {
            0 => 0.0,
            1 if !closed => lower(first),
            _ => self
                .places
                .iter()
                .map(|&(from, to, _)| {
                    lower(from) + lower(to) - instance.distance(route[from], route[to])
                })
                .fold(f64::INFINITY, f64::min),
        }
    }

    /// [`RouteDistances::insertion`] on a lazy instance: no rows (the
    /// instance keeps what it computed), and a place's distances are
    /// computed only where their lower bounds leave it a chance
    /// ([`first_least`]), with the same answer.
    fn lazy_insertion(
        &mut self,
        instance: &Instance,
        route: &[usize],
        skip: &[usize],
        node: usize,
    ) -> (f64, usize) {
        let length = route.len();
        let closed = is_closed(instance);
        let (kept, first) = self.list_places(closed, length, skip);
        match kept {
            0 => return (0.0, 0),
            1 if !closed => return (instance.distance(route[first], node), 1),
            _ => {}
        }
        let between = |from: usize, to: usize| {
            if to == (from + 1) % length {
                self.edges[from]
            } else {
                instance.distance(route[from], route[to])
            }
        };
        let places = &self.places;
        let split = |place: usize, distance: &dyn Fn(usize, usize) -> f64| {
            let (from, to, _) = places[place];
            distance(route[from], node) + distance(route[to], node) - between(from, to)
        };
        first_least(
            places.len(),
            |place| split(place, &|a, b| instance.distance_lower_bound(a, b)),
            |place| split(place, &|a, b| instance.distance(a, b)),
        )
        .map_or((f64::INFINITY, 0), |(delta, place)| {
            (delta, places[place].2)
        })
    }
}

/// The state of a local search.
struct Search<'a, 's> {
    instance: &'a Instance,
    state: &'s mut CoverState<'a>,
    /// Distances to the entries of `route`.
    distances: RouteDistances,
    route: Vec<usize>,
    objective: f64,
    /// Scratch route for move evaluation.
    candidate: Vec<usize>,
    /// Scratch: the demands a removal leaves unmet.
    unmet: Vec<usize>,
    /// Scratch: the nodes that could restore them.
    replacements: Vec<usize>,
    /// Scratch: the route without the nodes a merge removes.
    reduced: Vec<usize>,
}

impl Search<'_, '_> {
    /// Travel weight times the travel saved by removing position `position`,
    /// plus the node's cost.
    fn removal_value(&self, position: usize) -> f64 {
        let node = self.route[position];
        self.instance.nodes()[node].cost
            + self.instance.travel_weight() * removal_saving(self.instance, &self.route, position)
    }

    /// Routes the candidate and adopts it if it beats the current objective.
    fn try_candidate(&mut self) -> bool {
        improve_route(self.instance, &mut self.candidate);
        let value = self.instance.objective_of(&self.candidate);
        if value < self.objective - objective_epsilon(self.instance) {
            std::mem::swap(&mut self.route, &mut self.candidate);
            self.objective = value;
            self.distances.reset(self.instance, &self.route);
            true
        } else {
            false
        }
    }

    /// Tries to drop each non-required node once.
    fn drop_pass(&mut self) -> bool {
        let mut improved = false;
        let mut position = 0;
        while position < self.route.len() && self.route.len() > 1 {
            let node = self.route[position];
            if self.removal_value(position) > objective_epsilon(self.instance)
                && self.state.removable(node)
            {
                self.candidate.clear();
                self.candidate.extend_from_slice(&self.route[..position]);
                self.candidate
                    .extend_from_slice(&self.route[position + 1..]);
                if self.try_candidate() {
                    self.state.remove(node);
                    improved = true;
                    continue;
                }
            }
            position += 1;
        }
        improved
    }

    /// Tries to swap each non-required node once.
    fn swap_pass(&mut self, stop: &mut StopCheck) -> bool {
        let count = self.instance.node_count();
        let weight = self.instance.travel_weight();
        let mut improved = false;
        let mut position = 0;
        while position < self.route.len() {
            if stop.check().is_some() {
                break;
            }
            let out = self.route[position];
            position += 1;
            if self.instance.is_required(out) {
                continue;
            }
            let saving = self.removal_value(position - 1);
            self.state.unmet_without(&[out], &mut self.unmet);
            let mut replacements = std::mem::take(&mut self.replacements);
            if self.unmet.is_empty() {
                // Removable alone: any node may pay as a replacement.
                replacements.clear();
                replacements.extend((0..count).filter(|&node| !self.state.selected[node]));
            } else {
                self.state
                    .replacement_candidates(&self.unmet, &mut replacements);
            }
            for &into in &replacements {
                // A move that cannot pay even at its distances' lower
                // bounds is passed over before they are computed.
                let least = self.distances.insertion_lower_bound(
                    self.instance,
                    &self.route,
                    &[position - 1],
                    into,
                );
                if self.instance.nodes()[into].cost + weight * least - saving
                    >= -objective_epsilon(self.instance)
                {
                    continue;
                }
                let (insertion, at) =
                    self.distances
                        .insertion(self.instance, &self.route, &[position - 1], into);
                let added = self.instance.nodes()[into].cost + weight * insertion;
                if added - saving >= -objective_epsilon(self.instance)
                    || !self.state.swap_feasible(out, into)
                {
                    continue;
                }
                self.candidate.clear();
                self.candidate
                    .extend_from_slice(&self.route[..position - 1]);
                self.candidate.extend_from_slice(&self.route[position..]);
                self.candidate.insert(at, into);
                if self.try_candidate() {
                    self.state.remove(out);
                    self.state.add(into);
                    improved = true;
                    break;
                }
            }
            self.replacements = replacements;
        }
        improved
    }

    /// Tries to replace each pair of non-required nodes by one node that
    /// meets every demand the pair leaves unmet; returns at the first
    /// improvement.
    fn merge_pass(&mut self, stop: &mut StopCheck) -> bool {
        let instance = self.instance;
        let weight = instance.travel_weight();
        let epsilon = objective_epsilon(instance);
        let length = self.route.len();
        let travel = instance.route_travel(&self.route);
        // What each stop alone leaves unmet, and who could restore it: a
        // pair leaves at least the union unmet, so its replacements are
        // among both lists (sorted by node).
        let mut singles: Vec<Option<(Vec<usize>, Vec<usize>)>> = Vec::with_capacity(length);
        for position in 0..length {
            let node = self.route[position];
            if instance.is_required(node) {
                singles.push(None);
                continue;
            }
            let mut unmet = Vec::new();
            self.state.unmet_without(&[node], &mut unmet);
            if unmet.is_empty() {
                singles.push(None);
                continue;
            }
            let mut candidates = Vec::new();
            self.state.replacement_candidates(&unmet, &mut candidates);
            singles.push(Some((unmet, candidates)));
        }
        let mut extras: Vec<usize> = Vec::new();
        for first in 0..length {
            if stop.check().is_some() {
                return false;
            }
            let out_first = self.route[first];
            if instance.is_required(out_first) {
                continue;
            }
            for second in first + 1..length {
                let out_second = self.route[second];
                if instance.is_required(out_second) {
                    continue;
                }
                let outs = [out_first, out_second];
                self.state.unmet_without(&outs, &mut self.unmet);
                if self.unmet.is_empty() {
                    // Both removable: the drop pass's business.
                    continue;
                }
                let mut replacements = std::mem::take(&mut self.replacements);
                replacements.clear();
                match (&singles[first], &singles[second]) {
                    (None, None) => self
                        .state
                        .replacement_candidates(&self.unmet, &mut replacements),
                    (Some((unmet_a, list_a)), Some((unmet_b, list_b))) => {
                        intersect_sorted(list_a, list_b, &mut replacements);
                        extras.clear();
                        extras.extend(self.unmet.iter().filter(|target| {
                            !unmet_a.contains(target) && !unmet_b.contains(target)
                        }));
                        self.state.keep_contributing(&extras, &mut replacements);
                    }
                    (Some((unmet_one, list)), None) | (None, Some((unmet_one, list))) => {
                        replacements.extend_from_slice(list);
                        extras.clear();
                        extras.extend(
                            self.unmet
                                .iter()
                                .filter(|target| !unmet_one.contains(target)),
                        );
                        self.state.keep_contributing(&extras, &mut replacements);
                    }
                }
                if replacements.is_empty() {
                    self.replacements = replacements;
                    continue;
                }
                self.reduced.clear();
                self.reduced.extend(
                    self.route
                        .iter()
                        .enumerate()
                        .filter(|&(index, _)| index != first && index != second)
                        .map(|(_, &node)| node),
                );
                let saving = instance.nodes()[out_first].cost
                    + instance.nodes()[out_second].cost
                    + weight * (travel - instance.route_travel(&self.reduced));
                let mut found = false;
                for &into in &replacements {
                    let least = self.distances.insertion_lower_bound(
                        instance,
                        &self.route,
                        &[first, second],
                        into,
                    );
                    if instance.nodes()[into].cost + weight * least - saving >= -epsilon {
                        continue;
                    }
                    let (insertion, at) =
                        self.distances
                            .insertion(instance, &self.route, &[first, second], into);
                    let added = instance.nodes()[into].cost + weight * insertion;
                    if added - saving >= -epsilon || !self.state.replace_feasible(&outs, &[into]) {
                        continue;
                    }
                    self.candidate.clone_from(&self.reduced);
                    self.candidate.insert(at, into);
                    if self.try_candidate() {
                        self.state.remove(out_first);
                        self.state.remove(out_second);
                        self.state.add(into);
                        found = true;
                        break;
                    }
                }
                self.replacements = replacements;
                if found {
                    return true;
                }
            }
        }
        false
    }
}

/// The common entries of two increasing lists, in increasing order, into
/// `common` (appended).
fn intersect_sorted(first: &[usize], second: &[usize], common: &mut Vec<usize>) {
    let (mut left, mut right) = (0, 0);
    while left < first.len() && right < second.len() {
        match first[left].cmp(&second[right]) {
            std::cmp::Ordering::Less => left += 1,
            std::cmp::Ordering::Greater => right += 1,
            std::cmp::Ordering::Equal => {
                common.push(first[left]);
                left += 1;
                right += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::heur::route::cheapest_insertion;
    use crate::test_support::Rng;

    /// The cached insertion prices every skip of zero, one or two entries
    /// as `cheapest_insertion` prices the reduced route.
    #[test]
    fn cached_insertion_matches_cheapest_insertion() {
        for seed in 0..60u64 {
            let instance =
                crate::generate::random_instance(3 + (seed % 9) as usize, (seed % 3) as u8, seed);
            let count = instance.node_count();
            let mut random = Rng::new(seed);
            let route: Vec<usize> = (0..count).filter(|_| random.below(3) > 0).collect();
            let mut distances = RouteDistances::new(&instance, &route);
            for node in 0..count {
                let mut skips: Vec<Vec<usize>> = vec![Vec::new()];
                for first in 0..route.len() {
                    skips.push(vec![first]);
                    for second in first + 1..route.len() {
                        skips.push(vec![first, second]);
                    }
                }
                for skip in skips {
                    let reduced: Vec<usize> = (0..route.len())
                        .filter(|position| !skip.contains(position))
                        .map(|position| route[position])
                        .collect();
                    let expected = cheapest_insertion(&instance, &reduced, None, node);
                    let found = distances.insertion(&instance, &route, &skip, node);
                    assert_eq!(found.1, expected.1, "seed {seed} skip {skip:?}");
                    assert!((found.0 - expected.0).abs() <= 1e-12 * (1.0 + expected.0.abs()));
                }
            }
        }
    }
}
