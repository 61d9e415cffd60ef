//! Building a covering selection: greedy by coverage ratio, or by rounding a
//! relaxation; both finish with a drop step.

use super::objective_epsilon;
use super::route::{cheapest_insertion, improve_route, removal_saving, route_through};
use crate::generate::Rng;
use crate::model::{Demand, Instance, COVERAGE_TOLERANCE};

/// How far a running coverage sum must lie from the threshold
/// `1 - COVERAGE_TOLERANCE` for [`CoverState::met`] to trust it; closer
/// sums are summed again in the instance's order. Far above the round-off
/// of the additions and removals a sum sees (about 1e-16 each).
pub const COVERAGE_SUM_MARGIN: f64 = 1e-9;

/// Largest relative random change of a greedy ratio in a randomised
/// completion (the greedy of [`greedy_cover`] with noise, used by
/// [`iterated_cover_search`](super::iterated_cover_search)).
pub const RECREATE_NOISE: f64 = 0.3;

/// Denominator floor of the greedy ratio, so that free nodes with free
/// insertion are ranked by their gain instead of dividing by zero.
const RATIO_FLOOR: f64 = 1e-12;

/// A selection with the per-node indexes the heuristics need to check and
/// score moves without scanning every target.
pub(crate) struct CoverState<'a> {
    instance: &'a Instance,
    /// Whether each node is selected.
    pub(crate) selected: Vec<bool>,
    /// Per node: `(probability target, normalised coefficient)` with positive
    /// coefficients (see [`crate::model::CoverageRow`]).
    coefficients: Vec<Vec<(usize, f64)>>,
    /// Per node: every target whose cover lists it.
    targets_of: Vec<Vec<usize>>,
    /// Per node: the exactly-one targets it belongs to.
    pub(crate) clusters: Vec<Vec<usize>>,
    /// Per target: number of selected cover members (used for clusters).
    members_selected: Vec<usize>,
    /// Per probability target: the sum of the selected nodes' normalised
    /// coefficients, kept up to date by [`CoverState::add`] and
    /// [`CoverState::remove`] (recomputed from scratch by
    /// [`CoverState::reset_to`], so round-off does not pile up).
    coverage: Vec<f64>,
}

impl<'a> CoverState<'a> {
    /// An empty selection.
    pub(crate) fn new(instance: &'a Instance) -> Self {
        let count = instance.node_count();
        let mut coefficients = vec![Vec::new(); count];
        for row in instance.coverage_rows() {
            for (node, coefficient) in row.terms {
                coefficients[node].push((row.target, coefficient));
            }
        }
        let mut targets_of = vec![Vec::new(); count];
        let mut clusters = vec![Vec::new(); count];
        for (target, entry) in instance.targets().iter().enumerate() {
            for &(node, _) in &entry.cover {
                targets_of[node].push(target);
                if entry.demand == Demand::ExactlyOne {
                    clusters[node].push(target);
                }
            }
        }
        CoverState {
            instance,
            selected: vec![false; count],
            coefficients,
            targets_of,
            clusters,
            members_selected: vec![0; instance.targets().len()],
            coverage: vec![0.0; instance.targets().len()],
        }
    }

    /// Makes this the selection of the nodes of `route` (reusing the
    /// indexes, which depend on the instance only).
    pub(crate) fn reset_to(&mut self, route: &[usize]) {
        self.selected.iter_mut().for_each(|flag| *flag = false);
        self.members_selected
            .iter_mut()
            .for_each(|count| *count = 0);
        self.coverage.iter_mut().for_each(|sum| *sum = 0.0);
        for &node in route {
            self.add(node);
        }
    }

    /// The selection of the required nodes, or `None` when two of them share
    /// an exactly-one cluster.
    fn from_required(instance: &'a Instance) -> Option<Self> {
        let mut state = CoverState::new(instance);
        for node in (0..instance.node_count()).filter(|&node| instance.is_required(node)) {
            state.add(node);
        }
        let conflict = (0..instance.targets().len()).any(|target| {
            instance.targets()[target].demand == Demand::ExactlyOne
                && state.members_selected[target] > 1
        });
        (!conflict).then_some(state)
    }

    /// Selects a node.
    pub(crate) fn add(&mut self, node: usize) {
        debug_assert!(!self.selected[node]);
        self.selected[node] = true;
        for &target in &self.targets_of[node] {
            self.members_selected[target] += 1;
        }
        for &(target, coefficient) in &self.coefficients[node] {
            self.coverage[target] += coefficient;
        }
    }

    /// Deselects a node.
    pub(crate) fn remove(&mut self, node: usize) {
        debug_assert!(self.selected[node]);
        self.selected[node] = false;
        for &target in &self.targets_of[node] {
            self.members_selected[target] -= 1;
        }
        for &(target, coefficient) in &self.coefficients[node] {
            self.coverage[target] -= coefficient;
        }
    }

    /// Whether adding the node would put a second member into a cluster.
    pub(crate) fn blocked(&self, node: usize) -> bool {
        self.clusters[node]
            .iter()
            .any(|&target| self.members_selected[target] > 0)
    }

    /// Whether the selection meets target `target`'s demand, exactly as
    /// [`Instance::coverage_satisfied`] decides: from the running sums when
    /// they are clear of the threshold by [`COVERAGE_SUM_MARGIN`], by the
    /// instance's own sum otherwise.
    pub(crate) fn met(&self, target: usize) -> bool {
        match self.instance.targets()[target].demand {
            Demand::ExactlyOne => self.members_selected[target] == 1,
            Demand::Probability(_) => {
                let sum = self.coverage[target];
                let threshold = 1.0 - COVERAGE_TOLERANCE;
                if sum >= threshold + COVERAGE_SUM_MARGIN {
                    true
                } else if sum < threshold - COVERAGE_SUM_MARGIN {
                    false
                } else {
                    self.instance.coverage_satisfied(target, &self.selected)
                }
            }
        }
    }

    /// Whether every target listing `node` is satisfied by the selection.
    pub(crate) fn satisfied_around(&self, node: usize) -> bool {
        self.targets_of[node].iter().all(|&target| self.met(target))
    }

    /// Whether the node may be deselected: not required and every demand it
    /// helps stays met.
    pub(crate) fn removable(&mut self, node: usize) -> bool {
        if self.instance.is_required(node) {
            return false;
        }
        self.remove(node);
        let feasible = self.satisfied_around(node);
        self.add(node);
        feasible
    }

    /// Whether deselecting `out` and selecting `into` keeps every demand met.
    pub(crate) fn swap_feasible(&mut self, out: usize, into: usize) -> bool {
        self.remove(out);
        self.add(into);
        let feasible = self.satisfied_around(out) && self.satisfied_around(into);
        self.remove(into);
        self.add(out);
        feasible
    }

    /// Whether deselecting every node of `outs` and selecting every node of
    /// `intos` (unselected, distinct) keeps every demand met. The selection
    /// is left as it was.
    pub(crate) fn replace_feasible(&mut self, outs: &[usize], intos: &[usize]) -> bool {
        outs.iter().for_each(|&node| self.remove(node));
        intos.iter().for_each(|&node| self.add(node));
        let feasible = outs
            .iter()
            .chain(intos)
            .all(|&node| self.satisfied_around(node));
        intos.iter().for_each(|&node| self.remove(node));
        outs.iter().for_each(|&node| self.add(node));
        feasible
    }

    /// The demands that deselecting every node of `outs` would leave unmet,
    /// into `unmet` (cleared first; each target once). The selection is left
    /// as it was.
    pub(crate) fn unmet_without(&mut self, outs: &[usize], unmet: &mut Vec<usize>) {
        unmet.clear();
        outs.iter().for_each(|&node| self.remove(node));
        for &node in outs {
            for &target in &self.targets_of[node] {
                if !unmet.contains(&target) && !self.met(target) {
                    unmet.push(target);
                }
            }
        }
        outs.iter().for_each(|&node| self.add(node));
    }

    /// Whether the node has a positive share in target `target`'s demand
    /// (a positive normalised coefficient, or membership of a cluster).
    fn contributes(&self, node: usize, target: usize) -> bool {
        // Both lists are in increasing target order (built target by target).
        self.clusters[node].binary_search(&target).is_ok()
            || self.coefficients[node]
                .binary_search_by_key(&target, |&(entry, _)| entry)
                .is_ok()
    }

    /// Keeps the entries of `nodes` that contribute to every target of
    /// `targets`.
    pub(crate) fn keep_contributing(&self, targets: &[usize], nodes: &mut Vec<usize>) {
        if !targets.is_empty() {
            nodes.retain(|&node| targets.iter().all(|&target| self.contributes(node, target)));
        }
    }

    /// The unselected nodes that contribute to every target of `unmet`
    /// (non-empty), into `candidates` (cleared first), in node order: only
    /// they can restore all of those demands alone, so a move that removes
    /// the nodes that left `unmet` unmet and adds one node need only try
    /// them.
    pub(crate) fn replacement_candidates(&self, unmet: &[usize], candidates: &mut Vec<usize>) {
        candidates.clear();
        let Some(&narrowest) = unmet
            .iter()
            .min_by_key(|&&target| self.instance.coverage_terms(target).len())
        else {
            return;
        };
        candidates.extend(
            self.instance
                .coverage_terms(narrowest)
                .iter()
                .map(|&(node, _)| node)
                .filter(|&node| {
                    !self.selected[node]
                        && unmet
                            .iter()
                            .all(|&target| target == narrowest || self.contributes(node, target))
                }),
        );
        candidates.sort_unstable();
    }

    /// Whether selecting the node would help an unmet demand: an unmet
    /// probability target it covers, or an empty cluster it belongs to (and
    /// no full one).
    fn helps(&self, node: usize) -> bool {
        !self.blocked(node)
            && (!self.clusters[node].is_empty()
                || self.coefficients[node]
                    .iter()
                    .any(|&(target, _)| !self.met(target)))
    }

    /// Fills `missing[target]` with the normalised coverage still missing for
    /// each unmet probability target (0 when met; exactly-one targets get 0).
    /// Returns whether any probability target is unmet.
    fn fill_missing(&self, missing: &mut [f64]) -> bool {
        let mut any = false;
        for (target, value) in missing.iter_mut().enumerate() {
            let unmet =
                self.instance.targets()[target].demand != Demand::ExactlyOne && !self.met(target);
            any |= unmet;
            *value = if unmet {
                (1.0 - self.coverage[target]).max(f64::EPSILON)
            } else {
                0.0
            };
        }
        any
    }

    /// Coverage gain of a node over the unmet demands, each term capped at
    /// what the target still misses (normalised log space).
    fn gain(&self, node: usize, missing: &[f64]) -> f64 {
        self.coefficients[node]
            .iter()
            .map(|&(target, coefficient)| coefficient.min(missing[target]))
            .sum()
    }

    /// The exactly-one targets with no selected member.
    fn empty_clusters(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.instance.targets().len()).filter(|&target| {
            self.instance.targets()[target].demand == Demand::ExactlyOne
                && self.members_selected[target] == 0
        })
    }
}

/// Greedy construction of a covering route.
///
/// Starts from the required nodes and repeatedly adds the node with the best
/// ratio of coverage gain (over the unmet probability demands, normalised and
/// capped at what each still misses) to its price (cost plus travel weight
/// times its cheapest insertion into the current route). Then every empty
/// exactly-one cluster gets one member, the cheapest to add, and a node is
/// never added to a cluster that already has one. Finally non-required nodes
/// are dropped while the selection stays feasible and the objective improves,
/// and the route is improved by [`improve_route`].
///
/// Returns `None` when this fails to reach a feasible selection (two required
/// nodes in one cluster, or the greedy choices block a demand).
pub fn greedy_cover(instance: &Instance) -> Option<Vec<usize>> {
    let mut state = CoverState::from_required(instance)?;
    let required: Vec<usize> = (0..instance.node_count())
        .filter(|&node| state.selected[node])
        .collect();
    let mut route = route_through(instance, &required);
    complete(instance, &mut state, &mut route, &[], None)?;
    finish(instance, &mut state, &mut route);
    Some(route)
}

/// Extends a partial selection and its route to a feasible one, greedily as
/// [`greedy_cover`] describes: by coverage ratio while a probability demand
/// is unmet, then the cheapest member of every empty cluster. Only nodes
/// that cover an unmet demand are scored. Nodes of `avoid` are taken only
/// when no other node helps; with `noise`, each ratio (or price) is scaled
/// by a random factor in `[1, 1 + RECREATE_NOISE]` (divided, for prices),
/// which diversifies repeated completions.
///
/// Returns `None` when some demand cannot be met this way.
pub(crate) fn complete(
    instance: &Instance,
    state: &mut CoverState<'_>,
    route: &mut Vec<usize>,
    avoid: &[usize],
    mut noise: Option<&mut Rng>,
) -> Option<()> {
    let weight = instance.travel_weight();
    let mut missing = vec![0.0; instance.targets().len()];
    let mut seen = vec![false; instance.node_count()];
    let mut candidates: Vec<usize> = Vec::new();
    let mut insertions = Insertions::new(instance.node_count());
    while state.fill_missing(&mut missing) {
        // The nodes that cover an unmet probability target.
        candidates.clear();
        for (target, &value) in missing.iter().enumerate() {
            if value <= 0.0 {
                continue;
            }
            for &(node, _) in instance.coverage_terms(target) {
                if !seen[node] && !state.selected[node] && !state.blocked(node) {
                    seen[node] = true;
                    candidates.push(node);
                }
            }
        }
        candidates.iter().for_each(|&node| seen[node] = false);
        // Node order, as a scan of every node would see them (same ties).
        candidates.sort_unstable();
        let mut best: Option<(f64, usize)> = None;
        for allow_avoided in [false, true] {
            for &node in &candidates {
                if !allow_avoided && avoid.contains(&node) {
                    continue;
                }
                let gain = state.gain(node, &missing);
                if gain <= 0.0 {
                    continue;
                }
                let insertion = insertions.price(instance, route, node);
                let price = instance.nodes()[node].cost + weight * insertion;
                let mut ratio = gain / price.max(RATIO_FLOOR);
                if let Some(random) = noise.as_deref_mut() {
                    ratio *= 1.0 + RECREATE_NOISE * unit(random);
                }
                if best.is_none_or(|entry| ratio > entry.0) {
                    best = Some((ratio, node));
                }
            }
            if best.is_some() || avoid.is_empty() {
                break;
            }
        }
        let (_, node) = best?;
        insertions.insert(instance, route, node);
        state.add(node);
    }
    loop {
        let empty: Vec<usize> = state.empty_clusters().collect();
        if empty.is_empty() {
            break;
        }
        let mut best: Option<(f64, usize)> = None;
        for allow_avoided in [false, true] {
            for &target in &empty {
                for &(node, _) in instance.coverage_terms(target) {
                    if state.blocked(node) || (!allow_avoided && avoid.contains(&node)) {
                        continue;
                    }
                    let insertion = insertions.price(instance, route, node);
                    let mut price = instance.nodes()[node].cost + weight * insertion;
                    if let Some(random) = noise.as_deref_mut() {
                        price /= 1.0 + RECREATE_NOISE * unit(random);
                    }
                    if best.is_none_or(|entry| price < entry.0) {
                        best = Some((price, node));
                    }
                }
            }
            if best.is_some() || avoid.is_empty() {
                break;
            }
        }
        let (_, node) = best?;
        insertions.insert(instance, route, node);
        state.add(node);
    }
    Some(())
}

/// The cheapest insertion of nodes into a growing route, kept up to date as
/// nodes are inserted: an insertion splits one edge, so a node's best place
/// stays best unless it was that edge or one of the two new edges is
/// cheaper. Each price is the one [`cheapest_insertion`] gives (up to ties
/// between equally cheap places).
struct Insertions {
    /// Per node: its cheapest insertion's travel increase and the route
    /// entry it goes after (`None`: not priced for this route yet).
    best: Vec<Option<(f64, usize)>>,
    /// The nodes with a price.
    priced: Vec<usize>,
}

impl Insertions {
    fn new(count: usize) -> Self {
        Insertions {
            best: vec![None; count],
            priced: Vec::new(),
        }
    }

    /// The travel increase of inserting `node` at its cheapest place.
    fn price(&mut self, instance: &Instance, route: &[usize], node: usize) -> f64 {
        if route.len() < 2 {
            return cheapest_insertion(instance, route, None, node).0;
        }
        if let Some((delta, _)) = self.best[node] {
            return delta;
        }
        let (delta, position) = cheapest_insertion(instance, route, None, node);
        self.best[node] = Some((delta, route[position - 1]));
        self.priced.push(node);
        delta
    }

    /// Inserts `node` at its cheapest place and updates the other prices.
    fn insert(&mut self, instance: &Instance, route: &mut Vec<usize>, node: usize) {
        let position = match self.best[node] {
            Some((_, after)) if route.len() >= 2 => {
                1 + route
                    .iter()
                    .position(|&entry| entry == after)
                    .expect("a priced place is on the route")
            }
            _ => cheapest_insertion(instance, route, None, node).1,
        };
        route.insert(position, node);
        if route.len() < 3 {
            // Prices into a route of fewer than two entries were not kept.
            return;
        }
        let before = route[position - 1];
        let after = route[(position + 1) % route.len()];
        let distance = |from: usize, to: usize| instance.distance(from, to);
        let lazy = instance.has_lazy_distances();
        let lower = |from: usize, to: usize| instance.distance_lower_bound(from, to);
        for &other in &self.priced {
            let Some((delta, place)) = self.best[other] else {
                continue;
            };
            if other == node || place == before {
                self.best[other] = None;
                continue;
            }
            let mut best = (delta, place);
            for (from, to) in [(before, node), (node, after)] {
                // A split whose lower bound is no cheaper is not computed.
                if lazy && lower(from, other) + lower(other, to) - distance(from, to) >= best.0 {
                    continue;
                }
                let split = distance(from, other) + distance(other, to) - distance(from, to);
                if split < best.0 {
                    best = (split, from);
                }
            }
            self.best[other] = Some(best);
        }
        let best = &self.best;
        self.priced.retain(|&other| best[other].is_some());
    }
}

/// A uniform random number in `[0, 1)`.
pub(crate) fn unit(random: &mut Rng) -> f64 {
    // The top 53 bits, as many as an f64 mantissa holds.
    (random.next() >> 11) as f64 / (1u64 << 53) as f64
}

/// Rounding of a relaxation.
///
/// Ranks the nodes by `phi` (largest first, ties by lower cost), then takes
/// the required nodes plus nodes in that order until the selection is
/// feasible. A node is skipped when it helps no unmet demand or when its
/// exactly-one cluster already has a member, so each cluster gets its member
/// of highest `phi`. The selection is routed by [`route_through`] and then
/// goes through the same drop step as [`greedy_cover`].
///
/// Returns `None` when no feasible selection is reached this way.
///
/// # Panics
/// If `phi.len()` differs from the number of nodes.
pub fn round_relaxation(instance: &Instance, phi: &[f64]) -> Option<Vec<usize>> {
    let count = instance.node_count();
    assert_eq!(phi.len(), count, "one relaxation value per node");
    let mut state = CoverState::from_required(instance)?;
    let cost = |node: usize| instance.nodes()[node].cost;
    let mut order: Vec<usize> = (0..count).collect();
    order.sort_by(|&a, &b| {
        phi[b]
            .total_cmp(&phi[a])
            .then(cost(a).total_cmp(&cost(b)))
            .then(a.cmp(&b))
    });
    for node in order {
        if instance.selection_feasible(&state.selected) {
            break;
        }
        if !state.selected[node] && state.helps(node) {
            state.add(node);
        }
    }
    if !instance.selection_feasible(&state.selected) {
        return None;
    }
    let selected: Vec<usize> = (0..count).filter(|&node| state.selected[node]).collect();
    let mut route = route_through(instance, &selected);
    finish(instance, &mut state, &mut route);
    Some(route)
}

/// Improves the route, drops what pays to drop, improves again. An empty
/// free tour (nothing demanded) gets the cheapest node, as a tour may not be
/// empty.
pub(crate) fn finish(instance: &Instance, state: &mut CoverState<'_>, route: &mut Vec<usize>) {
    if route.is_empty() {
        let cost = |node: usize| instance.nodes()[node].cost;
        let cheapest = (0..instance.node_count())
            .min_by(|&a, &b| cost(a).total_cmp(&cost(b)))
            .expect("an instance has nodes");
        state.add(cheapest);
        route.push(cheapest);
    }
    improve_route(instance, route);
    if drop_nodes(instance, state, route) {
        improve_route(instance, route);
    }
    debug_assert_eq!(instance.check_route(route), Ok(()));
}

/// Repeatedly removes the non-required node whose removal saves the most
/// (cost plus weighted travel, by more than [`IMPROVEMENT_EPSILON`](super::IMPROVEMENT_EPSILON)) while the
/// selection stays feasible. A tour is never emptied. Returns whether any node
/// was dropped.
pub(crate) fn drop_nodes(
    instance: &Instance,
    state: &mut CoverState<'_>,
    route: &mut Vec<usize>,
) -> bool {
    let weight = instance.travel_weight();
    let mut dropped = false;
    while route.len() > 1 {
        let mut best: Option<(f64, usize)> = None;
        for position in 0..route.len() {
            let node = route[position];
            let saving =
                instance.nodes()[node].cost + weight * removal_saving(instance, route, position);
            if saving > objective_epsilon(instance)
                && best.is_none_or(|entry| saving > entry.0)
                && state.removable(node)
            {
                best = Some((saving, position));
            }
        }
        let Some((_, position)) = best else { break };
        state.remove(route.remove(position));
        dropped = true;
    }
    dropped
}
