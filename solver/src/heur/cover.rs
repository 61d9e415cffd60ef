//! Building a covering selection: greedy by coverage ratio, or by rounding a
//! relaxation; both finish with a drop step.

use super::objective_epsilon;
use super::route::{cheapest_insertion, improve_route, removal_saving, route_through};
use crate::model::{Demand, Instance};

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
        }
    }

    /// The selection of the nodes of a route.
    pub(crate) fn from_route(instance: &'a Instance, route: &[usize]) -> Self {
        let mut state = CoverState::new(instance);
        for &node in route {
            state.add(node);
        }
        state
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
    }

    /// Deselects a node.
    pub(crate) fn remove(&mut self, node: usize) {
        debug_assert!(self.selected[node]);
        self.selected[node] = false;
        for &target in &self.targets_of[node] {
            self.members_selected[target] -= 1;
        }
    }

    /// Whether adding the node would put a second member into a cluster.
    pub(crate) fn blocked(&self, node: usize) -> bool {
        self.clusters[node]
            .iter()
            .any(|&target| self.members_selected[target] > 0)
    }

    /// Whether every target listing `node` is satisfied by the selection.
    pub(crate) fn satisfied_around(&self, node: usize) -> bool {
        self.targets_of[node]
            .iter()
            .all(|&target| self.instance.coverage_satisfied(target, &self.selected))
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

    /// Whether selecting the node would help an unmet demand: an unmet
    /// probability target it covers, or an empty cluster it belongs to (and
    /// no full one).
    fn helps(&self, node: usize) -> bool {
        !self.blocked(node)
            && (!self.clusters[node].is_empty()
                || self.coefficients[node]
                    .iter()
                    .any(|&(target, _)| !self.instance.coverage_satisfied(target, &self.selected)))
    }

    /// Fills `missing[target]` with the normalised coverage still missing for
    /// each unmet probability target (0 when met; exactly-one targets get 0).
    /// Returns whether any probability target is unmet.
    fn fill_missing(&self, missing: &mut [f64]) -> bool {
        missing.iter_mut().for_each(|value| *value = 0.0);
        for (node, terms) in self.coefficients.iter().enumerate() {
            if self.selected[node] {
                for &(target, coefficient) in terms {
                    missing[target] += coefficient;
                }
            }
        }
        let mut any = false;
        for (target, value) in missing.iter_mut().enumerate() {
            let unmet = self.instance.targets()[target].demand != Demand::ExactlyOne
                && !self.instance.coverage_satisfied(target, &self.selected);
            any |= unmet;
            *value = if unmet {
                (1.0 - *value).max(f64::EPSILON)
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
    let weight = instance.travel_weight();
    let mut missing = vec![0.0; instance.targets().len()];
    while state.fill_missing(&mut missing) {
        let mut best: Option<(f64, usize, usize)> = None;
        for node in 0..instance.node_count() {
            if state.selected[node] || state.blocked(node) {
                continue;
            }
            let gain = state.gain(node, &missing);
            if gain <= 0.0 {
                continue;
            }
            let (insertion, position) = cheapest_insertion(instance, &route, None, node);
            let price = instance.nodes()[node].cost + weight * insertion;
            let ratio = gain / price.max(RATIO_FLOOR);
            if best.is_none_or(|entry| ratio > entry.0) {
                best = Some((ratio, node, position));
            }
        }
        let (_, node, position) = best?;
        route.insert(position, node);
        state.add(node);
    }
    loop {
        let mut best: Option<(f64, usize, usize)> = None;
        let mut any_empty = false;
        for target in state.empty_clusters() {
            any_empty = true;
            for &(node, _) in instance.coverage_terms(target) {
                if state.blocked(node) {
                    continue;
                }
                let (insertion, position) = cheapest_insertion(instance, &route, None, node);
                let price = instance.nodes()[node].cost + weight * insertion;
                if best.is_none_or(|entry| price < entry.0) {
                    best = Some((price, node, position));
                }
            }
        }
        if !any_empty {
            break;
        }
        let (_, node, position) = best?;
        route.insert(position, node);
        state.add(node);
    }
    finish(instance, &mut state, &mut route);
    Some(route)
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
fn finish(instance: &Instance, state: &mut CoverState<'_>, route: &mut Vec<usize>) {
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
