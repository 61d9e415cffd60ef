//! The built-in heuristics as [`PrimalHeuristic`] plugins:
//!
//! | name | when | what |
//! |---|---|---|
//! | `greedy-cover` | before the search | [`greedy_cover`], then [`local_search`] |
//! | `relaxation-rounding` | after a node's cut loop (the root, then every [`crate::Settings::heuristic_frequency`]-th node) | [`round_relaxation`] of the node columns, then [`local_search`] |

use super::{greedy_cover, local_search, round_relaxation};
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
        match greedy_cover(context.instance) {
            Some(route) => HeuristicResult::Found(vec![local_search(context.instance, route)]),
            None => HeuristicResult::NothingFound,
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
        match round_relaxation(context.instance, values) {
            Some(route) => HeuristicResult::Found(vec![local_search(context.instance, route)]),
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
