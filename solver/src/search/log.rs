//! The solve log ([`crate::settings::Verbosity::Normal`], on standard
//! error) in the manner of SCIP's and HiGHS's: a header with the instance
//! and the settings that differ from the defaults, a table with one line at
//! least every [`super::PROGRESS_INTERVAL_SECONDS`] and at each new
//! incumbent and root cut round, and a summary with the status, the
//! objective, the bound, the gap and per-plugin statistics. The same
//! moments feed the observer's [`Event::Progress`].
//!
//! A table line starts with a marker: `*` a new incumbent, `r` a root cut
//! round, blank a periodic line.

use super::Search;
use crate::model::RouteKind;
use crate::plugin::{Event, Progress};
use crate::settings::Verbosity;
use crate::solution::{relative_gap, Solution, Stats};

/// Table lines between two repetitions of the column titles.
const HEADER_EVERY: u64 = 25;

/// The column titles of the progress table.
const COLUMNS: &str =
    "      time      nodes     open    lp iter  lp rows      dual bound    primal bound      gap";

/// What the progress table and events show that the search does not keep
/// elsewhere.
#[derive(Debug, Clone, Copy)]
pub(super) struct ProgressState {
    /// Open nodes at the last look at the tree.
    pub(super) open_nodes: usize,
    /// Rows of the working LP after its last solve.
    pub(super) rows: usize,
    /// Simplex iterations of the backend so far.
    pub(super) lp_iterations: u64,
    /// The global lower bound as last known.
    pub(super) bound: f64,
    /// The bound last reported by [`Event::BoundChanged`].
    reported_bound: f64,
    /// When the last progress line or event was made (seconds).
    reported_at: f64,
    /// Table lines printed.
    lines: u64,
}

impl Default for ProgressState {
    fn default() -> Self {
        ProgressState {
            open_nodes: 0,
            rows: 0,
            lp_iterations: 0,
            bound: f64::NEG_INFINITY,
            reported_bound: f64::NEG_INFINITY,
            reported_at: f64::NEG_INFINITY,
            lines: 0,
        }
    }
}

/// A number for the table: scientific notation with 7 significant digits,
/// `-` when there is none.
fn shown(value: Option<f64>) -> String {
    match value {
        Some(value) if value.is_finite() => format!("{value:.6e}"),
        Some(value) if value > 0.0 => "+inf".into(),
        Some(_) => "-inf".into(),
        None => "-".into(),
    }
}

/// A gap in percent for the table and the summary.
pub(crate) fn shown_gap(upper: Option<f64>, lower: f64) -> String {
    match upper {
        None => "-".into(),
        Some(upper) => {
            let gap = relative_gap(upper, lower);
            if gap.is_finite() {
                format!("{:.2}%", 100.0 * gap)
            } else {
                "inf".into()
            }
        }
    }
}

/// A route kind as the header names it.
fn route_kind(route: RouteKind) -> String {
    match route {
        RouteKind::Path { start, end } => format!("path from node {start} to node {end}"),
        RouteKind::DepotTour { depot } => format!("tour through depot {depot}"),
        RouteKind::FreeTour => "free tour".into(),
    }
}

impl Search<'_> {
    fn logging(&self) -> bool {
        self.settings.verbosity == Verbosity::Normal
    }

    /// The header: the instance and the non-default settings.
    pub(super) fn log_header(&self) {
        if !self.logging() {
            return;
        }
        let instance = self.instance;
        let probability_targets = instance
            .targets()
            .iter()
            .filter(|target| target.demand != crate::model::Demand::ExactlyOne)
            .count();
        eprintln!(
            "covertour {}: {} nodes, {} probability targets, {} exactly-one targets, {}, travel weight {}",
            instance.name(),
            instance.node_count(),
            probability_targets,
            instance.targets().len() - probability_targets,
            route_kind(instance.route()),
            instance.travel_weight()
        );
        let changed = self.settings.non_default();
        if changed.is_empty() {
            eprintln!("settings: the defaults");
        } else {
            let listed: Vec<String> = changed
                .iter()
                .map(|(name, value)| format!("{name} = {value}"))
                .collect();
            eprintln!("settings: {}", listed.join(", "));
        }
    }

    /// An information line outside the table (the formulation, the
    /// enumeration's result, reduced-cost fixing at the root).
    pub(super) fn log_info(&self, line: impl FnOnce() -> String) {
        if self.logging() {
            eprintln!("{:9.3}s  {}", self.elapsed(), line());
        }
    }

    /// Reports progress: a table line (with `marker`) and an
    /// [`Event::Progress`] when `forced` or when the last one is at least
    /// [`super::PROGRESS_INTERVAL_SECONDS`] old; an [`Event::BoundChanged`]
    /// whenever the global bound rose.
    pub(super) fn progress(&mut self, marker: char, forced: bool) {
        let logging = self.logging();
        if !logging && self.extras.observer.is_none() {
            return;
        }
        let time_seconds = self.elapsed();
        let bound = self.progress.bound.min(self.upper());
        if bound > self.progress.reported_bound && bound.is_finite() {
            self.progress.reported_bound = bound;
            self.notify(|| Event::BoundChanged {
                time_seconds,
                bound,
            });
        }
        if !forced && time_seconds - self.progress.reported_at < super::PROGRESS_INTERVAL_SECONDS {
            return;
        }
        self.progress.reported_at = time_seconds;
        let incumbent = self.incumbent.as_ref().map(|incumbent| incumbent.objective);
        let report = Progress {
            time_seconds,
            nodes: self.stats.nodes,
            open_nodes: self.progress.open_nodes,
            lp_solves: self.stats.lp_solves,
            lp_iterations: self.progress.lp_iterations,
            rows: self.progress.rows,
            bound,
            incumbent,
        };
        self.notify(|| Event::Progress(report));
        if logging {
            if self.progress.lines.is_multiple_of(HEADER_EVERY) {
                eprintln!("{COLUMNS}");
            }
            self.progress.lines += 1;
            eprintln!(
                "{marker}{:8.2}s {:>10} {:>8} {:>10} {:>8} {:>15} {:>15} {:>8}",
                time_seconds,
                report.nodes,
                report.open_nodes,
                report.lp_iterations,
                report.rows,
                shown(Some(bound)),
                shown(incumbent),
                shown_gap(incumbent, bound)
            );
        }
    }

    /// The summary after the solve.
    pub(super) fn log_summary(&self, solution: &Solution) {
        if !self.logging() {
            return;
        }
        let stats = &solution.stats;
        eprintln!();
        eprintln!("status         {}", solution.status);
        eprintln!("objective      {}", shown(solution.objective));
        eprintln!("bound          {}", shown(Some(solution.bound)));
        eprintln!(
            "gap            {}",
            shown_gap(solution.objective, solution.bound)
        );
        eprintln!(
            "time           {:.3} s (first route {}, best {})",
            stats.time_seconds,
            stats
                .time_to_first
                .map_or("-".into(), |time| format!("{time:.3} s")),
            stats
                .time_to_best
                .map_or("-".into(), |time| format!("{time:.3} s"))
        );
        eprintln!(
            "search         {} nodes, {} LP solves, {} LP iterations, root bound {}, {} columns fixed by reduced cost",
            stats.nodes,
            stats.lp_solves,
            self.progress.lp_iterations,
            shown(Some(stats.root_bound)),
            stats.reduced_cost_fixings
        );
        if stats.enumerated_subsets > 0 {
            eprintln!("enumeration    {} subsets", stats.enumerated_subsets);
        }
        if stats.unreliable_solves + stats.unreliable_probes > 0 {
            eprintln!(
                "unreliable     {} solves, {} probes, {} backend switches",
                stats.unreliable_solves,
                stats.unreliable_probes,
                stats.backend_switches.len()
            );
        }
        log_timings(stats);
        eprintln!(
            "{:<22} {:>8} {:>10} {:>8} {:>10}",
            "plugin", "calls", "found", "cutoffs", "time (s)"
        );
        for plugin in &stats.plugins {
            eprintln!(
                "{:<22} {:>8} {:>10} {:>8} {:>10.3}",
                plugin.name, plugin.calls, plugin.found, plugin.cutoffs, plugin.time_seconds
            );
        }
    }
}

/// The summary's line of where the time went: every part that took any, in
/// seconds and as a share of the wall time, the largest named first.
fn log_timings(stats: &Stats) {
    let mut parts: Vec<(&str, f64)> = stats
        .timings
        .parts()
        .into_iter()
        .filter(|&(_, seconds)| seconds > 0.0)
        .collect();
    if parts.is_empty() {
        return;
    }
    parts.sort_by(|a, b| b.1.total_cmp(&a.1));
    let total = stats.time_seconds.max(f64::MIN_POSITIVE);
    let shown: Vec<String> = parts
        .iter()
        .map(|&(name, seconds)| format!("{name} {seconds:.3} s ({:.0} %)", 100.0 * seconds / total))
        .collect();
    eprintln!("time by part   {}", shown.join(", "));
}
