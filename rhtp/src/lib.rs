//! # rhtp
//!
//! The agriculture front end of `covertour`: it will turn a field scene
//! (`.rhtp` file) into a `covertour` instance following Xie, Goldberg and
//! Song, "Energy-efficient planning for repetitive heterogeneous tasks", and
//! turn the solution back into base poses. Not implemented yet: the scene
//! format, the reachability map and the partition are the subject of the
//! planner issue. The crate exists now so that the workspace has its final
//! shape.
#![deny(missing_docs)]

/// The version of the `covertour` solver this front end is built against.
pub fn solver_version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}
