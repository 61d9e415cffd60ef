//! [`InstanceUnits`]: the adapter that shows the search a relaxation
//! backend in the instance's objective units while the backend itself
//! works on the formulation's scaled objective.

use crate::limits::StopCheck;
use crate::relax::{LpModel, Relaxation, RelaxationOutcome};

/// A backend seen in the instance's units: the formulation's objective is
/// divided by
/// [`Formulation::objective_scale`](crate::formulation::Formulation::objective_scale) (a power of two, so that every
/// backend works with coefficients of about 1 and its tolerances mean the
/// same at any scale), and this multiplies the bounds and reduced costs
/// back.
pub(super) struct InstanceUnits<R> {
    /// The backend, which sees the scaled objective.
    pub(super) inner: R,
    /// The formulation's objective scale.
    pub(super) scale: f64,
}

impl<R> InstanceUnits<R> {
    fn unscale(&self, outcome: RelaxationOutcome) -> RelaxationOutcome {
        match outcome {
            RelaxationOutcome::Optimal {
                bound,
                values,
                duals,
            } => RelaxationOutcome::Optimal {
                bound: bound * self.scale,
                values,
                duals: duals.map(|mut duals| {
                    duals.rows.iter_mut().for_each(|dual| *dual *= self.scale);
                    duals
                        .reduced_costs
                        .iter_mut()
                        .for_each(|cost| *cost *= self.scale);
                    duals
                }),
            },
            other => other,
        }
    }
}

impl<R: Relaxation> Relaxation for InstanceUnits<R> {
    fn solve(&mut self, model: &LpModel) -> RelaxationOutcome {
        let outcome = self.inner.solve(model);
        self.unscale(outcome)
    }

    fn probe(&mut self, model: &LpModel, column: usize, value: f64) -> RelaxationOutcome {
        let outcome = self.inner.probe(model, column, value);
        self.unscale(outcome)
    }

    fn remove_rows(&mut self, rows: &[usize]) -> bool {
        self.inner.remove_rows(rows)
    }

    fn set_stop(&mut self, stop: StopCheck) {
        self.inner.set_stop(stop);
    }

    fn iterations(&self) -> u64 {
        self.inner.iterations()
    }

    fn name(&self) -> &'static str {
        self.inner.name()
    }
}
