//! # covertour
//!
//! An exact branch-and-cut engine for *probabilistic set cover with an
//! embedded symmetric TSP*.
//!
//! ## The model
//! Given candidate nodes `j` with fixed costs `c_j >= 0`, symmetric travel
//! costs `d_jk >= 0`, a travel weight `gamma > 0` and targets `i` with
//! coverage probabilities `P_ij` in `[0, 1]` and a required probability
//! `delta_i` in `(0, 1]`, choose nodes (`phi_j` in {0, 1}) and a route through
//! exactly the chosen nodes (`xi_jk` in {0, 1}) to
//!
//! ```text
//! min  sum_j c_j phi_j + gamma * sum_{j<k} d_jk xi_jk
//! s.t. 1 - prod_j (1 - phi_j P_ij) >= delta_i      for every target i
//!      a route (path start..end, depot tour, or free tour) through the chosen nodes
//! ```
//!
//! At integer points the coverage row is linear after the log transform
//! `sum_j a_ij phi_j >= b_i` with `a_ij = -ln(1 - P_ij)` and
//! `b_i = -ln(1 - delta_i)`; the solver caps `a_ij` at `b_i`, which is exact
//! at integer points and tightens the relaxation. A target may instead demand
//! exactly one node of its cover set (a generalized TSP cluster). The plain
//! TSP (every node mandatory) and the generalized TSP are special cases.
//!
//! Connectivity is enforced by generalized subtour elimination constraints
//! `x(delta(S)) >= 2 phi_k` (`k` in `S`, `S` not containing the depot),
//! separated lazily; node-cluster cuts for exactly-one clusters and blossom
//! inequalities tighten the relaxation ([`cuts`]).
//!
//! ## Example
//! ```
//! use covertour::model::{Demand, Distances, Instance, Node, RouteKind, Target};
//! use covertour::{solve, Settings, Status};
//!
//! let nodes = vec![
//!     Node { position: Some((0.0, 0.0)), ..Node::with_cost(0.0) },
//!     Node { position: Some((1.0, 1.0)), ..Node::with_cost(1.0) },
//!     Node { position: Some((2.0, 0.0)), ..Node::with_cost(0.0) },
//! ];
//! let targets = vec![Target { demand: Demand::Probability(0.7), cover: vec![(1, 0.8)] }];
//! let instance = Instance::new(
//!     "tiny", RouteKind::Path { start: 0, end: 2 }, nodes, Distances::Euclidean, 1.0, targets,
//! ).unwrap();
//! let solution = solve(&instance, &Settings::default()).unwrap();
//! assert_eq!(solution.status, Status::Optimal);
//! assert_eq!(solution.route, vec![0, 1, 2]);
//! ```
//!
//! # References
//! - M. Fischetti, J. J. Salazar-Gonzalez, P. Toth, "A branch-and-cut
//!   algorithm for the symmetric generalized traveling salesman problem",
//!   Operations Research 45(3), 1997.
//! - M. W. Padberg, S. Hong, "On the symmetric travelling salesman problem:
//!   a computational study", Mathematical Programming Study 12, 1980 (the
//!   odd-component blossom heuristic).
//! - Y. Xie, K. Goldberg, D. Song, "Energy-efficient planning for repetitive
//!   heterogeneous tasks" (the application this crate was written for).
#![deny(missing_docs)]

// The public API: the model and its readers, settings, solutions and the
// `Solver` builder; the plugin traits with their built-in implementations
// (`branch`, `nodesel`, `relax`, `cuts`, `heur`) and the formulation a
// separator sees; the instance generator and the exact reference solver.
// Internals are private: the backend fallback chain (`fallback`) and the
// test fixtures (`test_support`).
pub mod branch;
pub mod cuts;
pub mod enumerate;
pub mod error;
pub mod exact;
mod fallback;
pub mod formulation;
pub mod generate;
pub mod heur;
pub mod io;
pub mod limits;
pub mod model;
pub mod nodesel;
pub mod oracle;
pub mod plugin;
pub mod relax;
pub mod search;
pub mod settings;
pub mod solution;
pub mod solver;
#[cfg(test)]
pub(crate) mod test_support;
pub mod walk_bound;

/// The README's code blocks, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../../README.md")]
pub struct ReadmeDoctests;

pub use error::{ModelError, ReadError, RouteError, SolveError};
pub use model::Instance;
pub use search::{solve, solve_with_relaxation};
pub use settings::Settings;
pub use solution::{BackendSwitch, Solution, Stats, Status, Timings};
pub use solver::Solver;
