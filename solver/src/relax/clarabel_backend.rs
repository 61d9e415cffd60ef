//! The interior-point backend on `clarabel`.
//!
//! Clarabel has no warm start and adding a row means building a new solver,
//! so every call builds the problem from the model: equality rows in a zero
//! cone, inequality rows and column bounds in a nonnegative cone
//! (`A x + s = b`, `s >= 0`, so a `>=` row is negated).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

use std::time::Instant;

use super::{LpModel, Relaxation, RelaxationOutcome, RowSense};
use crate::limits::StopCheck;
use crate::solution::Status;

/// Interior point on `clarabel`, rebuilt for every solve. Under a time
/// limit each solve gets clarabel's own `time_limit` set to the time left,
/// and answers [`RelaxationOutcome::Stopped`] when that runs out.
#[derive(Debug, Default)]
pub struct InteriorPointBackend {
    /// The search's limits.
    stop: StopCheck,
}

impl InteriorPointBackend {
    /// A new backend.
    pub fn new() -> Self {
        InteriorPointBackend::default()
    }
}

/// Triplets of a sparse matrix under construction, one row at a time.
#[derive(Default)]
struct Triplets {
    rows: Vec<usize>,
    columns: Vec<usize>,
    values: Vec<f64>,
    rhs: Vec<f64>,
}

impl Triplets {
    fn push_row(&mut self, terms: impl Iterator<Item = (usize, f64)>, rhs: f64) {
        let row = self.rhs.len();
        for (column, value) in terms {
            self.rows.push(row);
            self.columns.push(column);
            self.values.push(value);
        }
        self.rhs.push(rhs);
    }
}

impl Relaxation for InteriorPointBackend {
    fn solve(&mut self, model: &LpModel) -> RelaxationOutcome {
        if let Some(status) = self.stop.check() {
            return RelaxationOutcome::Stopped(status);
        }
        let time_left = self.stop.deadline().map_or(f64::INFINITY, |deadline| {
            deadline
                .saturating_duration_since(Instant::now())
                .as_secs_f64()
        });
        let columns = model.column_count();
        let mut equalities = Triplets::default();
        let mut inequalities = Triplets::default();
        for row in &model.rows {
            let terms = row.terms.iter().copied();
            match row.sense {
                RowSense::Equal => equalities.push_row(terms, row.rhs),
                RowSense::LessEqual => inequalities.push_row(terms, row.rhs),
                RowSense::GreaterEqual => {
                    inequalities.push_row(terms.map(|(column, value)| (column, -value)), -row.rhs)
                }
            }
        }
        for column in 0..columns {
            let (lower, upper) = (model.lower[column], model.upper[column]);
            if lower == upper {
                equalities.push_row(std::iter::once((column, 1.0)), lower);
                continue;
            }
            if upper.is_finite() {
                inequalities.push_row(std::iter::once((column, 1.0)), upper);
            }
            if lower.is_finite() {
                inequalities.push_row(std::iter::once((column, -1.0)), -lower);
            }
        }
        let equality_count = equalities.rhs.len();
        let inequality_count = inequalities.rhs.len();
        let mut rows = equalities.rows;
        let mut cols = equalities.columns;
        let mut values = equalities.values;
        let mut rhs = equalities.rhs;
        rows.extend(inequalities.rows.iter().map(|row| row + equality_count));
        cols.extend(inequalities.columns);
        values.extend(inequalities.values);
        rhs.extend(inequalities.rhs);
        let constraint_matrix = CscMatrix::new_from_triplets(
            equality_count + inequality_count,
            columns,
            rows,
            cols,
            values,
        );
        let quadratic = CscMatrix::zeros((columns, columns));
        let cones = [
            SupportedConeT::ZeroConeT(equality_count),
            SupportedConeT::NonnegativeConeT(inequality_count),
        ];
        let settings = match DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .time_limit(time_left)
            .build()
        {
            Ok(settings) => settings,
            Err(error) => return RelaxationOutcome::Unreliable(format!("clarabel: {error:?}")),
        };
        let mut solver = match DefaultSolver::new(
            &quadratic,
            &model.costs,
            &constraint_matrix,
            &rhs,
            &cones,
            settings,
        ) {
            Ok(solver) => solver,
            Err(error) => return RelaxationOutcome::Unreliable(format!("clarabel: {error}")),
        };
        solver.solve();
        let solution = &solver.solution;
        match solution.status {
            SolverStatus::Solved => RelaxationOutcome::Optimal {
                bound: solution.obj_val.min(solution.obj_val_dual),
                values: solution.x.clone(),
                duals: None,
            },
            SolverStatus::PrimalInfeasible => RelaxationOutcome::Infeasible,
            SolverStatus::MaxTime => RelaxationOutcome::Stopped(Status::TimeLimit),
            other => RelaxationOutcome::Unreliable(format!("clarabel status {other:?}")),
        }
    }

    fn set_stop(&mut self, stop: StopCheck) {
        self.stop = stop;
    }

    fn name(&self) -> &'static str {
        "interior point (clarabel)"
    }
}
