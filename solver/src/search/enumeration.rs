//! The searches before the tree: the tours through one or two nodes (which
//! are not integer points of the formulation) and the cardinality-bounded
//! enumeration, whose verdict decides whether branch-and-cut follows.

use super::{Search, PRUNE_TOLERANCE};
use crate::model::RouteKind;
use crate::solution::Status;

/// How the cardinality-bounded enumeration ended.
pub(super) enum EnumerationEnd {
    /// It finished: the incumbent is optimal.
    Proven,
    /// A limit stopped it, with this valid lower bound; the search stops.
    Stopped(Status, f64),
    /// It did not apply or spent its budget: branch-and-cut follows.
    Inconclusive,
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

    /// Tries the cardinality-bounded enumeration.
    pub(super) fn enumerate(&mut self) -> EnumerationEnd {
        let Some(upper) = self.incumbent.as_ref().map(|incumbent| incumbent.objective) else {
            return EnumerationEnd::Inconclusive;
        };
        let tolerance = PRUNE_TOLERANCE * upper.abs();
        let Some(found) = crate::enumerate::enumerate_routes_until(
            self.instance,
            upper,
            tolerance,
            self.settings.enumeration_budget,
            self.stop.clone(),
        ) else {
            return EnumerationEnd::Inconclusive;
        };
        self.stats.enumerated_subsets = found.subsets;
        if let Some((route, _)) = found.improved {
            self.offer(route, "enumeration");
        }
        self.log_info(|| {
            format!(
                "enumeration: {} subsets, {} routes: {}",
                found.subsets,
                found.routes,
                match (found.proven, found.stopped) {
                    (true, _) => "the incumbent is optimal".to_string(),
                    (false, Some(status)) => format!("stopped by the {status}, no proof"),
                    (false, None) => "budget spent, no proof".to_string(),
                }
            )
        });
        if found.proven {
            self.stats.root_bound = self.upper();
            return EnumerationEnd::Proven;
        }
        match found.stopped {
            Some(status) => {
                self.limit_hit = Some(status);
                EnumerationEnd::Stopped(status, found.bound.min(self.upper()))
            }
            None => EnumerationEnd::Inconclusive,
        }
    }
}
