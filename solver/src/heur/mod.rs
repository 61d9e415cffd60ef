//! Primal heuristics: routing a fixed node set, building a covering
//! selection greedily or from a relaxation, and improving a solution by
//! node-level local search and by an iterated ruin-and-recreate search over
//! the selection.
//!
//! Every function returns routes that pass [`Instance::check_route`] when the
//! input is valid; none assumes the triangle inequality (every move is costed
//! with exact deltas over the direct edges).
//!
//! [`Instance::check_route`]: crate::model::Instance::check_route

mod cover;
mod cover_search;
mod iterated;
mod local;
pub mod plugins;
mod route;
#[cfg(test)]
mod tests;

pub use cover::{greedy_cover, round_relaxation, RECREATE_NOISE};
pub use cover_search::{iterated_cover_search, ACCEPTANCE_THRESHOLD, RUIN_MAX_STOPS};
pub use iterated::{
    iterated_tour_search, iterated_tour_search_until, ITERATED_MIN_NODES, ITERATED_NEIGHBOURS,
    KICKS_PER_STOP_CHECK, KICK_SEGMENT_LENGTH,
};
pub use local::{local_search, local_search_until};
pub use route::{improve_route, route_through};

use crate::model::Instance;

/// A move "improves" when it lowers the travel by more than this times the
/// instance's largest distance ([`Instance::travel_scale`]), or the objective
/// by more than this times its objective scale
/// ([`Instance::objective_scale`]); smaller
/// changes are treated as round-off, which also guarantees that every
/// improvement loop terminates. Relative, so that the heuristics behave the
/// same whatever the units of the input.
pub const IMPROVEMENT_EPSILON: f64 = 1e-9;

/// The smallest travel change that counts as an improvement (see
/// [`IMPROVEMENT_EPSILON`]).
pub(crate) fn travel_epsilon(instance: &Instance) -> f64 {
    IMPROVEMENT_EPSILON * instance.travel_scale()
}

/// The smallest objective change that counts as an improvement (see
/// [`IMPROVEMENT_EPSILON`]).
pub(crate) fn objective_epsilon(instance: &Instance) -> f64 {
    IMPROVEMENT_EPSILON * instance.objective_scale()
}

/// Maximum number of passes of [`local_search`]. A pass scans every drop and
/// every swap once, applying each improving move as soon as it is found; the
/// search stops earlier when a pass finds nothing.
pub const LOCAL_SEARCH_MAX_PASSES: usize = 20;
