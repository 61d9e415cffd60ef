//! Node-level local search: drop a node, or swap a selected node for an
//! unselected one.

use super::cover::CoverState;
use super::route::{cheapest_insertion, improve_route, removal_saving};
use super::{objective_epsilon, LOCAL_SEARCH_MAX_PASSES};
use crate::model::Instance;

/// Improves a valid route by node-level moves that keep it feasible.
///
/// Moves: drop a non-required node; swap a selected non-required node for an
/// unselected one (a member of an exactly-one cluster is only swapped for
/// another member of its cluster, which is what lets the generalized TSP
/// change its cluster representatives). A move is screened by its exact
/// local delta (removal, then cheapest insertion); a move that passes is
/// built, routed by [`improve_route`], and accepted when
/// [`Instance::objective_of`] decreases by more than [`IMPROVEMENT_EPSILON`](super::IMPROVEMENT_EPSILON).
/// First improvement, at most [`LOCAL_SEARCH_MAX_PASSES`] passes.
///
/// The input must pass [`Instance::check_route`]; so does the output, whose
/// objective is never higher than the input's.
pub fn local_search(instance: &Instance, mut route: Vec<usize>) -> Vec<usize> {
    improve_route(instance, &mut route);
    let mut search = Search {
        instance,
        state: CoverState::from_route(instance, &route),
        objective: instance.objective_of(&route),
        candidate: Vec::with_capacity(route.len() + 1),
        route,
    };
    for _ in 0..LOCAL_SEARCH_MAX_PASSES {
        let dropped = search.drop_pass();
        let swapped = search.swap_pass();
        if !(dropped || swapped) {
            break;
        }
    }
    debug_assert_eq!(instance.check_route(&search.route), Ok(()));
    search.route
}

/// The state of a local search.
struct Search<'a> {
    instance: &'a Instance,
    state: CoverState<'a>,
    route: Vec<usize>,
    objective: f64,
    /// Scratch route for move evaluation.
    candidate: Vec<usize>,
}

impl Search<'_> {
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
    fn swap_pass(&mut self) -> bool {
        let count = self.instance.node_count();
        let weight = self.instance.travel_weight();
        let mut improved = false;
        let mut position = 0;
        while position < self.route.len() {
            let out = self.route[position];
            position += 1;
            if self.instance.is_required(out) {
                continue;
            }
            let saving = self.removal_value(position - 1);
            let cluster = self.state.clusters[out].first().copied();
            let candidates = match cluster {
                Some(target) => self.instance.coverage_terms(target).len(),
                None => count,
            };
            for index in 0..candidates {
                let into = match cluster {
                    Some(target) => self.instance.coverage_terms(target)[index].0,
                    None => index,
                };
                if self.state.selected[into] {
                    continue;
                }
                let (insertion, at) =
                    cheapest_insertion(self.instance, &self.route, Some(position - 1), into);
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
        }
        improved
    }
}
