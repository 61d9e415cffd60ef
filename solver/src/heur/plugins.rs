//! The built-in heuristics as [`PrimalHeuristic`] plugins:
//!
//! | name | when | what |
//! |---|---|---|
//! | `greedy-cover` | before the search | [`greedy_cover`], then [`local_search`](super::local_search) |
//! | `cover-search` | whenever the incumbent changed (first right after `greedy-cover`) | [`iterated_cover_search`] of its selection |
//! | `relaxation-rounding` | after a node's cut loop (the root, then every [`crate::Settings::heuristic_frequency`]-th node) | [`round_relaxation`] of the node columns, then [`local_search`](super::local_search) |
//! | `iterated-tour` | whenever the incumbent of a closed tour changed | [`iterated_tour_search`](super::iterated_tour_search) of its order, then [`local_search`](super::local_search) |
//!
//! Each polls the search's limits ([`HeuristicContext::stop`]) in its loops
//! and returns what it has when one is reached; `greedy-cover` always
//! returns its first route (the construction is one pass).

use super::iterated::ITERATED_MIN_NODES;
use super::route::is_closed;
use super::{
    greedy_cover, iterated_cover_search, iterated_tour_search_until, local_search_until,
    round_relaxation,
};
use crate::plugin::{
    HeuristicContext, HeuristicResult, HeuristicTiming, PrimalHeuristic, Schedule,
};

/// Greedy cover by coverage ratio with cheapest insertion, improved by local
/// search; runs once before the search.
#[derive(Debug, Default)]
pub struct GreedyCoverHeuristic;

impl PrimalHeuristic for GreedyCoverHeuristic {
    fn name(&self) -> &str {
        "greedy-cover"
    }

    fn run(&mut self, context: &HeuristicContext<'_>) -> HeuristicResult {
        if context.timing != HeuristicTiming::BeforeSearch {
            return HeuristicResult::DidNotRun;
        }
        let mut stop = context.stop.clone();
        match greedy_cover(context.instance) {
            Some(route) => {
                HeuristicResult::Found(vec![local_search_until(context.instance, route, &mut stop)])
            }
            None => HeuristicResult::NothingFound,
        }
    }
}

/// Rounds of [`CoverSearchHeuristic`] per call (its default effort): on the
/// RHTP row exports (500 to 3,000 nodes) about 0.1 to 1 s.
pub const DEFAULT_COVER_SEARCH_ROUNDS: usize = 500;

/// The incumbent objectives a heuristic has already worked on (it runs
/// once per incumbent).
#[derive(Debug, Default)]
struct WorkedOn(Vec<f64>);

impl WorkedOn {
    /// Records `objective` and returns how many incumbents have been
    /// worked on with it, or `None` when it was worked on before.
    fn first_time(&mut self, objective: f64) -> Option<usize> {
        if self.0.contains(&objective) {
            return None;
        }
        self.0.push(objective);
        Some(self.0.len())
    }
}

/// Iterated ruin-and-recreate search on the selection of the incumbent
/// ([`iterated_cover_search`]); runs at every scheduled call at which the
/// incumbent is not one it has already worked on, so first right after
/// `greedy-cover`, before the enumeration and the tree.
#[derive(Debug)]
pub struct CoverSearchHeuristic {
    /// Rounds per call ([`DEFAULT_COVER_SEARCH_ROUNDS`]).
    pub rounds: usize,
    /// The incumbent objectives already worked on.
    tried: WorkedOn,
}

impl Default for CoverSearchHeuristic {
    fn default() -> Self {
        CoverSearchHeuristic {
            rounds: DEFAULT_COVER_SEARCH_ROUNDS,
            tried: WorkedOn::default(),
        }
    }
}

impl PrimalHeuristic for CoverSearchHeuristic {
    fn name(&self) -> &str {
        "cover-search"
    }

    fn run(&mut self, context: &HeuristicContext<'_>) -> HeuristicResult {
        let instance = context.instance;
        let Some((route, objective)) = context.incumbent else {
            return HeuristicResult::DidNotRun;
        };
        if self.rounds == 0 {
            return HeuristicResult::DidNotRun;
        }
        let Some(worked) = self.tried.first_time(objective) else {
            return HeuristicResult::DidNotRun;
        };
        let seed = 0x2545_f491_4f6c_dd1d ^ worked as u64;
        let mut stop = context.stop.clone();
        let improved =
            iterated_cover_search(instance, route.to_vec(), self.rounds, seed, &mut stop);
        if instance.objective_of(&improved) < objective {
            HeuristicResult::Found(vec![improved])
        } else {
            HeuristicResult::NothingFound
        }
    }
}

/// Rounding of a node's relaxation point, improved by local search; runs
/// at the root and at every `frequency`-th processed node.
#[derive(Debug)]
pub struct RelaxationRoundingHeuristic {
    /// Processed nodes between two runs ([`crate::Settings::heuristic_frequency`]).
    pub frequency: u64,
}

impl PrimalHeuristic for RelaxationRoundingHeuristic {
    fn name(&self) -> &str {
        "relaxation-rounding"
    }

    fn run(&mut self, context: &HeuristicContext<'_>) -> HeuristicResult {
        let Some(values) = context.node_values else {
            return HeuristicResult::DidNotRun;
        };
        let mut stop = context.stop.clone();
        match round_relaxation(context.instance, values) {
            Some(route) => {
                HeuristicResult::Found(vec![local_search_until(context.instance, route, &mut stop)])
            }
            None => HeuristicResult::NothingFound,
        }
    }

    fn default_schedule(&self) -> Schedule {
        Schedule {
            frequency: Some(u32::try_from(self.frequency).unwrap_or(u32::MAX)),
            ..Schedule::EVERY_NODE
        }
    }
}

/// Kicks per tour node of [`IteratedTourHeuristic`] (its default effort):
/// about 0.1 s on a 442-node tour.
pub const DEFAULT_KICKS_PER_NODE: usize = 20;

/// Iterated local search on the order of the incumbent of a closed tour
/// ([`iterated_tour_search`](super::iterated_tour_search), 2-opt and Or-opt with double-bridge kicks),
/// then [`local_search`](super::local_search) (which re-chooses the members of exactly-one
/// clusters); runs at every scheduled call at which the incumbent is not
/// one it has already worked on, on tours of at least
/// [`ITERATED_MIN_NODES`] nodes.
#[derive(Debug)]
pub struct IteratedTourHeuristic {
    /// Kicks per node of the tour ([`DEFAULT_KICKS_PER_NODE`]).
    pub kicks_per_node: usize,
    /// The incumbent objectives already worked on.
    tried: WorkedOn,
}

impl Default for IteratedTourHeuristic {
    fn default() -> Self {
        IteratedTourHeuristic {
            kicks_per_node: DEFAULT_KICKS_PER_NODE,
            tried: WorkedOn::default(),
        }
    }
}

impl PrimalHeuristic for IteratedTourHeuristic {
    fn name(&self) -> &str {
        "iterated-tour"
    }

    fn run(&mut self, context: &HeuristicContext<'_>) -> HeuristicResult {
        let instance = context.instance;
        let Some((route, objective)) = context.incumbent else {
            return HeuristicResult::DidNotRun;
        };
        if !is_closed(instance) || route.len() < ITERATED_MIN_NODES {
            return HeuristicResult::DidNotRun;
        }
        let Some(worked) = self.tried.first_time(objective) else {
            return HeuristicResult::DidNotRun;
        };
        let seed = 0x9e37_79b9_7f4a_7c15 ^ worked as u64;
        let kicks = self.kicks_per_node.saturating_mul(route.len());
        let mut stop = context.stop.clone();
        let ordered = iterated_tour_search_until(instance, route, kicks, seed, &mut stop);
        let improved = local_search_until(instance, ordered, &mut stop);
        if instance.objective_of(&improved) < objective {
            HeuristicResult::Found(vec![improved])
        } else {
            HeuristicResult::NothingFound
        }
    }
}
