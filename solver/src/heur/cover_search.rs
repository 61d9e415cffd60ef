//! Iterated cover search: ruin and recreate over the selection. Each round
//! deselects a few stops that lie next to each other on the route, completes
//! the selection again by a randomised greedy ([`complete`] with noise,
//! avoiding the nodes just removed while others help), drops what pays to
//! drop and improves the result by
//! [`local_search_until`](super::local_search_until); a round's route
//! replaces the current one when it is not worse by more than a threshold
//! that falls to 0 over the rounds ([`ACCEPTANCE_THRESHOLD`]), and the best
//! route seen is returned.
//!
//! Removing neighbours on the route keeps the ruin local without any notion
//! of position: the route order is what says which stops are near each
//! other. Every route it builds is checked against the instance's demands by
//! the same [`CoverState`] tests as the other heuristics, and only a route
//! that passes [`Instance::check_route`] replaces the input.
//!
//! # References
//! - G. Dueck, T. Scheuer. Threshold accepting: a general purpose
//!   optimization algorithm appearing superior to simulated annealing.
//!   Journal of Computational Physics 90(1):161-175, 1990.
//! - G. Schrimpf, J. Schneider, H. Stamm-Wilbrandt, G. Dueck. Record
//!   breaking optimization results using the ruin and recreate principle.
//!   Journal of Computational Physics 159(2):139-171, 2000.

use super::cover::{complete, finish, CoverState};
use super::local::improve_selection;
use super::objective_epsilon;
use crate::generate::Rng;
use crate::limits::StopCheck;
use crate::model::Instance;

/// Most stops one round deselects (fewer when the route has fewer
/// non-required stops).
pub const RUIN_MAX_STOPS: usize = 5;

/// A round's route replaces the current one when it is worse by at most
/// this fraction of the best objective, falling linearly to 0 over the
/// rounds (threshold accepting, after Dueck and Scheuer), which lets the
/// search cross the plateaus between covers with the same number of stops.
pub const ACCEPTANCE_THRESHOLD: f64 = 0.03;

/// Improves a valid route by `rounds` rounds of ruin and recreate drawn from
/// `seed` (see the module documentation), stopping early when `stop`
/// reports a limit (polled every round and inside the local search).
///
/// Returns a route that passes [`Instance::check_route`] whose objective is
/// never higher than the input's (the input itself when nothing better was
/// found).
pub fn iterated_cover_search(
    instance: &Instance,
    route: Vec<usize>,
    rounds: usize,
    seed: u64,
    stop: &mut StopCheck,
) -> Vec<usize> {
    let epsilon = objective_epsilon(instance);
    let input_objective = instance.objective_of(&route);
    let mut state = CoverState::new(instance);
    let mut best = improve_selection(instance, route.clone(), &mut state, stop);
    if instance.objective_of(&best) > input_objective {
        best = route.clone();
    }
    let mut best_objective = instance.objective_of(&best);
    let mut current = best.clone();
    let mut current_objective = best_objective;
    let mut random = Rng::new(seed);
    let mut removable: Vec<usize> = Vec::new();
    let mut removed: Vec<usize> = Vec::new();
    for round in 0..rounds {
        if stop.check().is_some() {
            break;
        }
        // Positions of the stops that may go, in route order.
        removable.clear();
        removable.extend((0..current.len()).filter(|&index| !instance.is_required(current[index])));
        if removable.is_empty() {
            break;
        }
        let size = 1 + random.below(RUIN_MAX_STOPS.min(removable.len()));
        let first = random.below(removable.len() - size + 1);
        removed.clear();
        removed.extend(
            removable[first..first + size]
                .iter()
                .map(|&index| current[index]),
        );
        let mut candidate: Vec<usize> = current
            .iter()
            .copied()
            .filter(|node| !removed.contains(node))
            .collect();
        state.reset_to(&candidate);
        if complete(
            instance,
            &mut state,
            &mut candidate,
            &removed,
            Some(&mut random),
        )
        .is_none()
        {
            continue;
        }
        finish(instance, &mut state, &mut candidate);
        let candidate = improve_selection(instance, candidate, &mut state, stop);
        if instance.check_route(&candidate).is_err() {
            continue;
        }
        let objective = instance.objective_of(&candidate);
        // Threshold acceptance: a little worse is fine early, nothing late.
        let progress = round as f64 / rounds as f64;
        let threshold = ACCEPTANCE_THRESHOLD * (1.0 - progress) * best_objective.abs();
        if objective <= current_objective + epsilon + threshold {
            current = candidate;
            current_objective = objective;
            if objective < best_objective - epsilon {
                best_objective = current_objective;
                best.clone_from(&current);
            }
        }
    }
    if instance.check_route(&best).is_ok() && best_objective <= input_objective {
        best
    } else {
        route
    }
}
