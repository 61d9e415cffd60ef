//! Calling the registered plugins: the heuristics at their timings and the
//! separators on a node's relaxation point, by schedule, with their
//! per-plugin statistics and the per-family cut counters of [`Stats`].

use std::time::Instant;

use super::Search;
use crate::formulation::Formulation;
use crate::plugin::{
    HeuristicContext, HeuristicResult, HeuristicTiming, SeparationContext, SeparationResult,
};
use crate::relax::LpRow;
use crate::solution::Stats;

impl Search<'_> {
    /// Runs the heuristics scheduled here and offers what they find; the
    /// node's relaxation point `node_values` (node columns) after a cut
    /// loop, none before the search.
    pub(super) fn run_heuristics(
        &mut self,
        timing: HeuristicTiming,
        node_values: Option<&[f64]>,
        depth: u32,
    ) {
        self.run_heuristics_in(timing, node_values, depth, 0..self.plugins.heuristics.len());
    }

    /// [`Search::run_heuristics`] for the heuristics at the registration
    /// indices `indices` only.
    pub(super) fn run_heuristics_in(
        &mut self,
        timing: HeuristicTiming,
        node_values: Option<&[f64]>,
        depth: u32,
        indices: std::ops::Range<usize>,
    ) {
        if !self.settings.heuristics {
            return;
        }
        let instance = self.instance;
        let processed = self.stats.nodes;
        for index in indices {
            if !self.plugins.heuristics[index]
                .schedule
                .runs_at(depth, processed)
                || self.stop.check().is_some()
            {
                continue;
            }
            let started = Instant::now();
            // Disjoint borrows of the incumbent and the plugin: no copy.
            let incumbent = self
                .incumbent
                .as_ref()
                .map(|incumbent| (incumbent.route.as_slice(), incumbent.objective));
            let entry = &mut self.plugins.heuristics[index];
            let context = HeuristicContext {
                instance,
                timing,
                node_values,
                incumbent,
                depth,
                stop: &self.stop,
            };
            let result = entry.plugin.run(&context);
            entry.stats.time_seconds += started.elapsed().as_secs_f64();
            let routes = match result {
                HeuristicResult::DidNotRun => continue,
                HeuristicResult::NothingFound => Vec::new(),
                HeuristicResult::Found(routes) => routes,
            };
            entry.stats.calls += 1;
            let name = entry.stats.name.clone();
            for route in routes {
                if instance.check_route(&route).is_ok() {
                    self.plugins.heuristics[index].stats.found += 1;
                    self.offer(route, &name);
                }
            }
        }
    }

    /// Runs the separators scheduled at a node of depth `depth` on a point
    /// and returns their rows, or `None` when one of them cut the node off.
    pub(super) fn separate(
        &mut self,
        formulation: &Formulation,
        values: &[f64],
        integral: bool,
        fractional_allowed: bool,
        depth: u32,
    ) -> Option<Vec<LpRow>> {
        let mut rows = Vec::new();
        for entry in &mut self.plugins.separators {
            if !entry.schedule.runs_at(depth, depth.into())
                || (entry.schedule.delayed && !rows.is_empty())
            {
                continue;
            }
            // A limit reached during separation leaves the other
            // separators for the next round, which the limit then stops.
            if self.stop.check().is_some() {
                break;
            }
            let context = SeparationContext {
                instance: self.instance,
                formulation,
                values,
                integral,
                fractional_allowed,
                depth,
                limit: self.settings.max_cuts_per_round,
                stop: &self.stop,
            };
            let started = Instant::now();
            let result = entry.plugin.separate(&context);
            entry.stats.time_seconds += started.elapsed().as_secs_f64();
            match result {
                SeparationResult::DidNotRun => {}
                SeparationResult::NothingFound => entry.stats.calls += 1,
                SeparationResult::Separated(found) => {
                    entry.stats.calls += 1;
                    entry.stats.found += found.len() as u64;
                    count_builtin_cuts(&mut self.stats, &entry.stats.name, integral, found.len());
                    rows.extend(found);
                }
                SeparationResult::Cutoff => {
                    entry.stats.calls += 1;
                    entry.stats.cutoffs += 1;
                    return None;
                }
            }
        }
        Some(rows)
    }
}

/// The per-family counters of [`Stats`] that predate the per-plugin ones
/// ([`Stats::plugins`]), kept for the built-in separators: `count` rows from
/// the separator `name` at an integer point or not.
fn count_builtin_cuts(stats: &mut Stats, name: &str, integral: bool, count: usize) {
    let count = count as u64;
    match name {
        "coverage" => stats.cuts_coverage += count,
        "subtour" if integral => stats.cuts_subtour_integer += count,
        "subtour" | "edge-node" => stats.cuts_subtour_fractional += count,
        "node-cluster" => stats.cuts_node_cluster += count,
        "blossom" => stats.cuts_blossom += count,
        _ => {}
    }
}
