//! The relaxation backend on this crate's own [`DualSimplex`]: it keeps the
//! loaded problem between calls, appends the model's new rows, applies the
//! changed bounds and re-solves from the last basis. The bound it reports
//! is the Lagrangian bound [`DualSimplex::safe_bound`] at the returned
//! duals, valid whatever the accuracy of those duals.

use super::dual_simplex::{DualSimplex, SimplexStatus};
use super::{Duals, LpModel, Relaxation, RelaxationOutcome};

/// Warm-started bounded dual simplex with duals.
#[derive(Debug, Default)]
pub struct DualSimplexBackend {
    simplex: Option<DualSimplex>,
    /// Rows of the model already loaded.
    rows_loaded: usize,
    cold_builds: u64,
}

impl DualSimplexBackend {
    /// A backend with nothing loaded.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of times the problem was built from scratch.
    pub fn cold_builds(&self) -> u64 {
        self.cold_builds
    }

    /// Total simplex iterations of the loaded problem.
    pub fn iterations(&self) -> u64 {
        self.simplex
            .as_ref()
            .map_or(0, DualSimplex::total_iterations)
    }

    /// Brings the loaded problem to `model`.
    fn load(&mut self, model: &LpModel) -> &mut DualSimplex {
        let reusable = self.simplex.as_ref().is_some_and(|simplex| {
            simplex.column_count() == model.column_count() && self.rows_loaded <= model.rows.len()
        });
        if !reusable {
            self.cold_builds += 1;
            self.simplex = Some(DualSimplex::from_model(model));
            self.rows_loaded = model.rows.len();
        }
        let simplex = self.simplex.as_mut().expect("loaded above");
        for column in 0..model.column_count() {
            simplex.set_bounds(column, model.lower[column], model.upper[column]);
        }
        for row in &model.rows[self.rows_loaded..] {
            simplex.add_row(&row.terms, row.sense, row.rhs);
        }
        self.rows_loaded = model.rows.len();
        simplex
    }
}

fn outcome(simplex: &mut DualSimplex) -> RelaxationOutcome {
    let status = match simplex.status() {
        // Nothing changed since the last optimal solve.
        Some(SimplexStatus::Optimal) => SimplexStatus::Optimal,
        _ => simplex.solve(),
    };
    match status {
        SimplexStatus::Optimal => {
            let bound = simplex.safe_bound();
            if !bound.is_finite() {
                return RelaxationOutcome::Unreliable("dual simplex: no finite bound".into());
            }
            RelaxationOutcome::Optimal {
                bound,
                values: simplex.values().to_vec(),
                duals: Some(Duals {
                    rows: simplex.row_duals().to_vec(),
                    reduced_costs: simplex.reduced_costs().to_vec(),
                }),
            }
        }
        SimplexStatus::Infeasible => RelaxationOutcome::Infeasible,
        other => RelaxationOutcome::Unreliable(format!("dual simplex stopped: {other:?}")),
    }
}

impl Relaxation for DualSimplexBackend {
    fn solve(&mut self, model: &LpModel) -> RelaxationOutcome {
        let result = outcome(self.load(model));
        if matches!(result, RelaxationOutcome::Unreliable(_)) {
            self.simplex = None;
        }
        result
    }

    fn probe(&mut self, model: &LpModel, column: usize, value: f64) -> RelaxationOutcome {
        // Solve the model itself first, so that the probe starts from its
        // optimal basis and the backend returns to it afterwards.
        match self.solve(model) {
            RelaxationOutcome::Optimal { .. } => {}
            other => return other,
        }
        let simplex = self.simplex.as_mut().expect("solved above");
        let snapshot = simplex.snapshot();
        simplex.set_bounds(column, value, value);
        let result = outcome(simplex);
        simplex.restore(snapshot);
        result
    }

    fn name(&self) -> &'static str {
        "dual simplex (own)"
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::relax::{LpRow, RowSense};

    fn bound(outcome: RelaxationOutcome) -> Option<f64> {
        match outcome {
            RelaxationOutcome::Optimal { bound, .. } => Some(bound),
            _ => None,
        }
    }

    #[test]
    fn fixings_rows_and_probes_follow_the_model() {
        let mut model = LpModel::default();
        model.add_column(1.0, 0.0, 1.0);
        model.add_column(2.0, 0.0, 1.0);
        model.rows.push(LpRow {
            terms: vec![(0, 1.0), (1, 1.0)],
            sense: RowSense::GreaterEqual,
            rhs: 1.0,
        });
        let mut backend = DualSimplexBackend::new();
        assert!((bound(backend.solve(&model)).unwrap() - 1.0).abs() < 1e-9);
        assert!((bound(backend.probe(&model, 0, 0.0)).unwrap() - 2.0).abs() < 1e-9);
        assert!((bound(backend.solve(&model)).unwrap() - 1.0).abs() < 1e-9);
        model.lower[0] = 0.0;
        model.upper[0] = 0.0;
        model.lower[1] = 0.0;
        model.upper[1] = 0.0;
        assert_eq!(backend.solve(&model), RelaxationOutcome::Infeasible);
        model.upper[0] = 1.0;
        model.upper[1] = 1.0;
        model.rows.push(LpRow {
            terms: vec![(0, 1.0)],
            sense: RowSense::LessEqual,
            rhs: 0.5,
        });
        assert!((bound(backend.solve(&model)).unwrap() - 1.5).abs() < 1e-9);
        assert_eq!(backend.cold_builds(), 1);
    }
}
