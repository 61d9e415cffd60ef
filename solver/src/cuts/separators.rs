//! The built-in cut families as [`Separator`] plugins, in the order the
//! search registers them (decreasing priority):
//!
//! | name | rows | runs |
//! |---|---|---|
//! | `coverage` | `sum_{j in cover, not selected} phi_j >= 1` at an integer point that misses a demand | integer points |
//! | `subtour` | generalized subtour elimination cuts: components always, minimum cuts where fractional separation is allowed | every point |
//! | `node-cluster` | `x(j : C) <= phi_j` | fractional separation |
//! | `blossom` | Padberg-Hong blossoms | fractional separation |
//! | `edge-node` | `xi_jk <= phi_k` | delayed: only when nothing else separated |
//!
//! None of them is needed for correctness: an integer point is accepted
//! only as one legal route ([`crate::Instance::check_route`]), and the
//! search branches on any other. They make the relaxation strong.

use std::collections::HashSet;

use super::blossom::separate_blossoms;
use super::{separate_edge_node, separate_node_cluster, separate_subtours_until, SubtourCut};
use crate::model::Demand;
use crate::plugin::{Schedule, SeparationContext, SeparationResult, Separator};
use crate::relax::{LpRow, RowSense};

/// Wraps a list of rows as a result.
fn result_of(rows: Vec<LpRow>) -> SeparationResult {
    if rows.is_empty() {
        SeparationResult::NothingFound
    } else {
        SeparationResult::Separated(rows)
    }
}

/// At an integer point whose selection misses a probability demand (the
/// relaxation's tolerance can allow that), the cut "select one more
/// covering node": `sum_{j in cover, not selected} phi_j >= 1`.
#[derive(Debug, Default)]
pub struct CoverageSeparator;

impl Separator for CoverageSeparator {
    fn name(&self) -> &str {
        "coverage"
    }

    fn separate(&mut self, context: &SeparationContext<'_>) -> SeparationResult {
        if !context.integral {
            return SeparationResult::DidNotRun;
        }
        let instance = context.instance;
        let selected: Vec<bool> = context.values[..context.formulation.node_count]
            .iter()
            .map(|&value| value > 0.5)
            .collect();
        let mut rows = Vec::new();
        for (target, entry) in instance.targets().iter().enumerate() {
            if entry.demand == Demand::ExactlyOne || instance.coverage_satisfied(target, &selected)
            {
                continue;
            }
            let terms: Vec<(usize, f64)> = instance
                .coverage_terms(target)
                .iter()
                .filter(|&&(node, _)| !selected[node])
                .map(|&(node, _)| (node, 1.0))
                .collect();
            rows.push(LpRow {
                terms,
                sense: RowSense::GreaterEqual,
                rhs: 1.0,
            });
        }
        result_of(rows)
    }

    fn default_schedule(&self) -> Schedule {
        Schedule::EVERY_NODE.with_priority(50)
    }
}

/// Generalized subtour elimination cuts ([`separate_subtours_until`]): the
/// connected components of the support graph at every point, minimum cuts
/// where fractional separation is allowed. A cut is returned once per
/// search (the search keeps it in its pool afterwards).
#[derive(Debug, Default)]
pub struct SubtourSeparator {
    seen: HashSet<SubtourCut>,
}

impl Separator for SubtourSeparator {
    fn name(&self) -> &str {
        "subtour"
    }

    fn separate(&mut self, context: &SeparationContext<'_>) -> SeparationResult {
        let mut rows = Vec::new();
        let mut stop = context.stop.clone();
        for (cut, row, _) in separate_subtours_until(
            context.formulation,
            context.values,
            context.fractional_allowed,
            context.limit,
            &mut stop,
        ) {
            if self.seen.insert(cut) {
                rows.push(row);
            }
        }
        result_of(rows)
    }

    fn default_schedule(&self) -> Schedule {
        Schedule::EVERY_NODE.with_priority(40)
    }
}

/// Node-cluster cuts `x(j : C) <= phi_j` of exactly-one clusters
/// ([`separate_node_cluster`]).
#[derive(Debug, Default)]
pub struct NodeClusterSeparator;

impl Separator for NodeClusterSeparator {
    fn name(&self) -> &str {
        "node-cluster"
    }

    fn separate(&mut self, context: &SeparationContext<'_>) -> SeparationResult {
        if !context.fractional_allowed || context.formulation.clusters.is_empty() {
            return SeparationResult::DidNotRun;
        }
        result_of(separate_node_cluster(
            context.formulation,
            context.values,
            context.limit,
        ))
    }

    fn default_schedule(&self) -> Schedule {
        Schedule::EVERY_NODE.with_priority(30)
    }
}

/// Blossom inequalities by the Padberg-Hong odd-component heuristic
/// ([`separate_blossoms`]).
#[derive(Debug, Default)]
pub struct BlossomSeparator;

impl Separator for BlossomSeparator {
    fn name(&self) -> &str {
        "blossom"
    }

    fn separate(&mut self, context: &SeparationContext<'_>) -> SeparationResult {
        if !context.fractional_allowed {
            return SeparationResult::DidNotRun;
        }
        result_of(separate_blossoms(
            context.formulation,
            context.values,
            context.limit,
        ))
    }

    fn default_schedule(&self) -> Schedule {
        Schedule::EVERY_NODE.with_priority(20)
    }
}

/// The two-node cuts `xi_jk <= phi_k` ([`separate_edge_node`]), delayed:
/// tried only when nothing else was separated in the round.
#[derive(Debug, Default)]
pub struct EdgeNodeSeparator;

impl Separator for EdgeNodeSeparator {
    fn name(&self) -> &str {
        "edge-node"
    }

    fn separate(&mut self, context: &SeparationContext<'_>) -> SeparationResult {
        if !context.fractional_allowed && !context.integral {
            return SeparationResult::DidNotRun;
        }
        result_of(separate_edge_node(
            context.formulation,
            context.values,
            context.limit,
        ))
    }

    fn default_schedule(&self) -> Schedule {
        Schedule::EVERY_NODE.with_priority(10).delayed()
    }
}
