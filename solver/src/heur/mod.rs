//! Primal heuristics: routing a fixed node set, building a covering
//! selection greedily or from a relaxation, and improving a solution by
//! node-level local search.
//!
//! Every function returns routes that pass [`Instance::check_route`] when the
//! input is valid; none assumes the triangle inequality (every move is costed
//! with exact deltas over the direct edges).
//!
//! [`Instance::check_route`]: crate::model::Instance::check_route

mod cover;
mod local;
mod route;
#[cfg(test)]
mod tests;

pub use cover::{greedy_cover, round_relaxation};
pub use local::local_search;
pub use route::{improve_route, route_through};

/// A move "improves" when it lowers the travel or the objective by more than
/// this absolute amount; smaller changes are treated as round-off, which also
/// guarantees that every improvement loop terminates.
pub const IMPROVEMENT_EPSILON: f64 = 1e-9;

/// Maximum number of passes of [`local_search`]. A pass scans every drop and
/// every swap once, applying each improving move as soon as it is found; the
/// search stops earlier when a pass finds nothing.
pub const LOCAL_SEARCH_MAX_PASSES: usize = 20;
