//! Linear relaxations: the model the search maintains ([`LpModel`]) and the
//! backend trait that solves it ([`Relaxation`]).
//!
//! The search owns one [`LpModel`], appends rows and changes column bounds,
//! and removes rows only from a backend that agrees to follow
//! ([`Relaxation::remove_rows`]); a backend keeps whatever state it can
//! between calls and re-solves in place where it is able to.

mod clarabel_backend;
pub mod dual_simplex;
mod dual_simplex_backend;
mod microlp_backend;

pub use clarabel_backend::InteriorPointBackend;
pub use dual_simplex::{safe_bound, DualSimplex, SimplexStatus};
pub use dual_simplex_backend::DualSimplexBackend;
pub use microlp_backend::SimplexBackend;

use crate::limits::StopCheck;
use crate::solution::Status;

/// The sense of a row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowSense {
    /// `terms >= rhs`.
    GreaterEqual,
    /// `terms <= rhs`.
    LessEqual,
    /// `terms = rhs`.
    Equal,
}

/// A linear row `sum coefficient * column (sense) rhs`.
#[derive(Debug, Clone, PartialEq)]
pub struct LpRow {
    /// `(column, coefficient)` pairs, columns distinct.
    pub terms: Vec<(usize, f64)>,
    /// The sense.
    pub sense: RowSense,
    /// The right-hand side.
    pub rhs: f64,
}

impl LpRow {
    /// The row's left-hand side at a point.
    pub fn activity(&self, values: &[f64]) -> f64 {
        self.terms
            .iter()
            .map(|&(column, coefficient)| coefficient * values[column])
            .sum()
    }

    /// How much the point violates the row (0 when satisfied).
    pub fn violation(&self, values: &[f64]) -> f64 {
        let activity = self.activity(values);
        match self.sense {
            RowSense::GreaterEqual => (self.rhs - activity).max(0.0),
            RowSense::LessEqual => (activity - self.rhs).max(0.0),
            RowSense::Equal => (activity - self.rhs).abs(),
        }
    }
}

/// A linear program in minimisation form with bounded columns.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LpModel {
    /// Objective coefficient per column.
    pub costs: Vec<f64>,
    /// Lower bound per column.
    pub lower: Vec<f64>,
    /// Upper bound per column.
    pub upper: Vec<f64>,
    /// The rows, in the order they were added.
    pub rows: Vec<LpRow>,
}

impl LpModel {
    /// Adds a column and returns its index.
    pub fn add_column(&mut self, cost: f64, lower: f64, upper: f64) -> usize {
        self.costs.push(cost);
        self.lower.push(lower);
        self.upper.push(upper);
        self.costs.len() - 1
    }

    /// Number of columns.
    pub fn column_count(&self) -> usize {
        self.costs.len()
    }
}

/// Dual values of a solved relaxation (signs of a minimisation: `>= 0` on
/// `>=` rows, `<= 0` on `<=` rows).
#[derive(Debug, Clone, PartialEq)]
pub struct Duals {
    /// One dual per row of the model.
    pub rows: Vec<f64>,
    /// `c - A^T y`, one per column.
    pub reduced_costs: Vec<f64>,
}

/// What a relaxation solve found.
#[derive(Debug, Clone, PartialEq)]
pub enum RelaxationOutcome {
    /// Solved: a lower bound on the relaxation's optimum that is safe to
    /// prune with, and the primal values.
    Optimal {
        /// A bound no larger than the relaxation optimum (up to the backend's
        /// tolerance).
        bound: f64,
        /// Primal values, one per column.
        values: Vec<f64>,
        /// Row duals and reduced costs, when the backend provides them.
        duals: Option<Duals>,
    },
    /// The relaxation is infeasible.
    Infeasible,
    /// The backend could not produce a reliable answer (numerical trouble,
    /// iteration limit). The search must not prune on it.
    Unreliable(String),
    /// A limit of the [`StopCheck`] handed to [`Relaxation::set_stop`]
    /// stopped the solve (with that limit's status): not an answer, and
    /// not the backend's trouble; the search stops.
    Stopped(Status),
}

/// A relaxation backend.
///
/// `solve` receives the whole current model; the backend decides what it
/// can reuse from the previous call (rows are only ever appended, bounds may
/// change either way).
pub trait Relaxation {
    /// Solves the model as it stands.
    fn solve(&mut self, model: &LpModel) -> RelaxationOutcome;

    /// Solves the model with one column's bounds replaced, leaving the
    /// backend ready for the unmodified model (used by strong branching).
    fn probe(&mut self, model: &LpModel, column: usize, value: f64) -> RelaxationOutcome {
        let mut changed = model.clone();
        changed.lower[column] = value;
        changed.upper[column] = value;
        self.solve(&changed)
    }

    /// Tells the backend that the rows `rows` (distinct indices into the
    /// model of the last solve) are about to be removed from the model, the
    /// others keeping their order. Returns whether the backend follows the
    /// removal; the caller removes the rows only then. Default: `false`
    /// (backends that only ever append rows).
    fn remove_rows(&mut self, rows: &[usize]) -> bool {
        let _ = rows;
        false
    }

    /// Hands the backend the search's time, interrupt and memory limits. A
    /// backend that can stop inside a solve looks at them there and then
    /// answers [`RelaxationOutcome::Stopped`]; one that cannot (the
    /// default ignores them) returns when its solve ends, and the search
    /// looks at the limits itself before and after every solve.
    fn set_stop(&mut self, stop: StopCheck) {
        let _ = stop;
    }

    /// Simplex iterations (or the backend's own unit of work) of every solve
    /// and probe so far, for the solve log; 0 when the backend does not
    /// count them (the default).
    fn iterations(&self) -> u64 {
        0
    }

    /// The backend's name, for logs.
    fn name(&self) -> &'static str {
        "relaxation"
    }
}
