//! The searches before the tree: the tours through one or two nodes (which
//! are not integer points of the formulation) and the cardinality-bounded
//! enumeration, whose verdict decides whether branch-and-cut follows.

use super::{Search, PRUNE_TOLERANCE};
use crate::enumerate::LevelOutcome;
use crate::model::RouteKind;
use crate::solution::Status;

/// How the cardinality-bounded enumeration ended.
pub(super) enum EnumerationEnd {
    /// It finished: the incumbent is optimal.
    Proven,
    /// A limit stopped it, with this valid lower bound; the search stops.
    Stopped(Status, f64),
    /// It spent its budget: branch-and-cut follows, and the enumeration is
    /// tried again with a larger one (see [`EnumerationRetry`]).
    BudgetSpent,
    /// It does not apply (no incumbent, or no bound on the number of
    /// optional nodes): branch-and-cut follows.
    NotApplicable,
}

/// A level of the enumeration taking at least this many seconds gets a line
/// in the log (at verbosity normal).
pub const LEVEL_LOG_SECONDS: f64 = 0.1;

/// Each retry of an enumeration that spent its budget gets this many times
/// the previous budget.
pub const RETRY_BUDGET_FACTOR: u64 = 4;

/// When the enumeration is tried again during branch-and-cut: it spent its
/// budget, so the tree search runs for as long as the search has taken so
/// far, then the enumeration restarts from the current incumbent with
/// [`RETRY_BUDGET_FACTOR`] times the budget. The time between the two
/// methods stays balanced whichever of them proves the instance: neither
/// takes more than a few times the time of the one that would finish alone.
#[derive(Debug, Clone, Copy)]
pub(super) struct EnumerationRetry {
    /// Seconds since the start of the search at which to retry.
    pub(super) at_seconds: f64,
    /// The budget of the retry.
    pub(super) budget: u64,
}

impl Search<'_> {
    /// Tours through one or two nodes (not integer points of the
    /// formulation).
    pub(super) fn enumerate_small_tours(&mut self) {
        let count = self.instance.node_count();
        let mut candidates: Vec<Vec<usize>> = Vec::new();
        match self.instance.route() {
            RouteKind::Path { .. } => return,
            RouteKind::DepotTour { depot } => {
                candidates.push(vec![depot]);
                candidates.extend((0..count).filter(|&n| n != depot).map(|n| vec![depot, n]));
            }
            RouteKind::FreeTour => {
                for first in 0..count {
                    candidates.push(vec![first]);
                    candidates.extend((first + 1..count).map(|second| vec![first, second]));
                }
            }
        }
        for route in candidates {
            self.offer(route, "small tour");
        }
    }

    /// Runs the enumeration again if its retry is due
    /// ([`EnumerationRetry`]), with how it ended; a proof is also recorded
    /// in [`Search::enumeration_proved`], for the tree to end on.
    pub(super) fn enumeration_due(&mut self) -> Option<EnumerationEnd> {
        let retry = self.enumeration_retry?;
        if self.elapsed() < retry.at_seconds {
            return None;
        }
        let end = self.enumerate(retry.budget);
        if matches!(end, EnumerationEnd::Proven) {
            self.enumeration_proved = true;
        }
        Some(end)
    }

    /// Tries the cardinality-bounded enumeration within `budget` units of
    /// work; when it spends them, schedules its retry
    /// ([`Search::enumeration_retry`]).
    pub(super) fn enumerate(&mut self, budget: u64) -> EnumerationEnd {
        self.enumerate_until(budget, None)
    }

    /// [`Search::enumerate`] stopped also at `probe_deadline`, if given: a
    /// probe that ends there has spent its budget (no limit of the search
    /// is hit, and no retry is planned).
    pub(super) fn enumerate_until(
        &mut self,
        budget: u64,
        probe_deadline: Option<std::time::Instant>,
    ) -> EnumerationEnd {
        self.enumeration_retry = None;
        let Some(upper) = self.incumbent.as_ref().map(|incumbent| incumbent.objective) else {
            return EnumerationEnd::NotApplicable;
        };
        let tolerance = PRUNE_TOLERANCE * upper.abs();
        let started = std::time::Instant::now();
        let stop = match probe_deadline {
            Some(deadline) => self.stop.clone().with_deadline_by(deadline),
            None => self.stop.clone(),
        };
        let found = crate::enumerate::enumerate_routes_reporting(
            self.instance,
            upper,
            tolerance,
            budget,
            self.settings.enumeration_route_nodes,
            stop,
            &mut |level| {
                // Levels that take a visible time: a long enumeration shows
                // where it is and how its bound rises.
                if level.seconds >= LEVEL_LOG_SECONDS {
                    self.log_info(|| {
                        let phases = &level.phases;
                        format!(
                            "enumeration level {}: {} in {:.2} s (subsets {:.2} s, ascent {:.2} s \
                             in {} iterations, later levels {:.2} s, walks {:.2} s); \
                             bound {:.9}, best {:.9}",
                            level.optional_nodes,
                            match level.outcome {
                                LevelOutcome::Excluded => "excluded by its bound",
                                LevelOutcome::Completed => "visited",
                                LevelOutcome::Stopped => "stopped",
                            },
                            level.seconds,
                            phases.subsets,
                            phases.ascent,
                            phases.ascent_iterations,
                            phases.later_levels,
                            phases.walks,
                            level.bound,
                            level.best
                        )
                    });
                }
            },
        );
        let Some(found) = found else {
            return EnumerationEnd::NotApplicable;
        };
        self.stats.timings.enumeration += started.elapsed().as_secs_f64();
        self.stats.enumerated_subsets += found.subsets;
        self.enumeration_bound = self.enumeration_bound.max(found.bound);
        if let Some((route, _)) = found.improved {
            self.offer(route, "enumeration");
        }
        // A probe that ended short of a proof while the search's own limits
        // hold spent its budget or its time: no limit of the search.
        let probe_spent =
            probe_deadline.is_some() && !found.proven && self.stop.clone().check().is_none();
        self.log_info(|| {
            format!(
                "enumeration (budget {budget}): {} subsets, {} routes: {}",
                found.subsets,
                found.routes,
                match (found.proven, found.stopped) {
                    (true, _) => "the incumbent is optimal".to_string(),
                    (false, Some(_)) if probe_spent => {
                        format!("the probe's time spent, no proof; bound {:.9}", found.bound)
                    }
                    (false, Some(status)) => format!("stopped by the {status}, no proof"),
                    (false, None) if found.too_deep => format!(
                        "routes longer than {} nodes not excluded, no proof; bound {:.9}",
                        self.settings.enumeration_route_nodes, found.bound
                    ),
                    (false, None) => format!("budget spent, no proof; bound {:.9}", found.bound),
                }
            )
        });
        if found.proven {
            self.stats.root_bound = self.upper();
            return EnumerationEnd::Proven;
        }
        if probe_spent {
            return EnumerationEnd::BudgetSpent;
        }
        match found.stopped {
            Some(status) => {
                self.limit_hit = Some(status);
                EnumerationEnd::Stopped(status, found.bound.min(self.upper()))
            }
            None if found.too_deep => EnumerationEnd::NotApplicable,
            None => {
                self.enumeration_retry = Some(EnumerationRetry {
                    at_seconds: 2.0 * self.elapsed(),
                    budget: budget.saturating_mul(RETRY_BUDGET_FACTOR),
                });
                EnumerationEnd::BudgetSpent
            }
        }
    }
}
