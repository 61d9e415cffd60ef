//! The warm-started simplex backend on the pure-Rust `microlp` crate.
//!
//! microlp re-optimises a solved problem in place after
//! `Solution::add_constraint`, `fix_var` and `unfix_var` (dual simplex from
//! the last basis). This backend tracks what it has loaded and applies only
//! the difference to the current model: bound releases first (they cannot
//! make the problem infeasible), then new rows and new fixings. An edit that
//! proves infeasibility consumes microlp's state, so a checkpoint taken after
//! the releases is restored in that case.

use microlp::{ComparisonOp, OptimizationDirection, Problem, Variable};

use super::{LpModel, LpRow, Relaxation, RelaxationOutcome, RowSense};
use crate::limits::StopCheck;

/// The loaded state of the backend.
#[derive(Clone)]
struct Loaded {
    solution: microlp::Solution,
    variables: Vec<Variable>,
    /// Rows of the model already in `solution`.
    rows_loaded: usize,
    /// Column bounds as currently applied.
    lower: Vec<f64>,
    upper: Vec<f64>,
}

/// Warm-started dual simplex on `microlp`.
#[derive(Default)]
pub struct SimplexBackend {
    /// Column bounds of the first model seen: what `unfix_var` restores.
    base_lower: Vec<f64>,
    base_upper: Vec<f64>,
    loaded: Option<Loaded>,
    /// Number of cold builds, for statistics.
    cold_builds: u64,
    /// The search's limits, looked at before every solve (microlp cannot
    /// be stopped inside one).
    stop: StopCheck,
}

impl std::fmt::Debug for SimplexBackend {
    fn fmt(&self, formatter: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        formatter
            .debug_struct("SimplexBackend")
            .field("loaded", &self.loaded.is_some())
            .field("cold_builds", &self.cold_builds)
            .finish()
    }
}

fn comparison(sense: RowSense) -> ComparisonOp {
    match sense {
        RowSense::GreaterEqual => ComparisonOp::Ge,
        RowSense::LessEqual => ComparisonOp::Le,
        RowSense::Equal => ComparisonOp::Eq,
    }
}

fn expression(row: &LpRow, variables: &[Variable]) -> Vec<(Variable, f64)> {
    row.terms
        .iter()
        .map(|&(column, coefficient)| (variables[column], coefficient))
        .collect()
}

/// The result of one microlp edit.
enum Step {
    Solved(microlp::Solution),
    Infeasible,
    Failed(String),
}

fn step(result: Result<microlp::SolveOutcome, microlp::Error>) -> Step {
    match result {
        Ok(outcome) => match outcome.into_solution() {
            Ok(solution) => Step::Solved(solution),
            Err(_) => Step::Failed("microlp stopped at a limit".into()),
        },
        Err(microlp::Error::Infeasible) => Step::Infeasible,
        Err(error) => Step::Failed(format!("microlp: {error}")),
    }
}

impl SimplexBackend {
    /// A backend with nothing loaded.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of times the problem was built from scratch.
    pub fn cold_builds(&self) -> u64 {
        self.cold_builds
    }

    /// Builds the model from scratch with the base bounds, then applies the
    /// model's fixings.
    fn cold_build(&mut self, model: &LpModel) -> RelaxationOutcome {
        self.cold_builds += 1;
        // The base must contain the model's bounds, so that the model is the
        // base plus fixings.
        for column in 0..model.column_count() {
            self.base_lower[column] = self.base_lower[column].min(model.lower[column]);
            self.base_upper[column] = self.base_upper[column].max(model.upper[column]);
        }
        let mut problem = Problem::new(OptimizationDirection::Minimize);
        let variables: Vec<Variable> = (0..model.column_count())
            .map(|column| {
                problem.add_var(
                    model.costs[column],
                    (self.base_lower[column], self.base_upper[column]),
                )
            })
            .collect();
        for row in &model.rows {
            problem.add_constraint(
                expression(row, &variables).as_slice(),
                comparison(row.sense),
                row.rhs,
            );
        }
        let solution = match step(problem.solve()) {
            Step::Solved(solution) => solution,
            Step::Infeasible => return RelaxationOutcome::Infeasible,
            Step::Failed(message) => return RelaxationOutcome::Unreliable(message),
        };
        self.loaded = Some(Loaded {
            solution,
            variables,
            rows_loaded: model.rows.len(),
            lower: self.base_lower.clone(),
            upper: self.base_upper.clone(),
        });
        self.apply(model)
    }

    /// Applies the difference between the loaded state and `model`.
    fn apply(&mut self, model: &LpModel) -> RelaxationOutcome {
        let Some(mut loaded) = self.loaded.take() else {
            return self.cold_build(model);
        };
        // Releases first: every column whose bounds change and that is not
        // at its base goes back to the base (a column moving from one fixed
        // value to another is released too, so that every later edit only
        // tightens and an infeasible intermediate state proves the final one
        // infeasible).
        for column in 0..model.column_count() {
            let wanted = (model.lower[column], model.upper[column]);
            let current = (loaded.lower[column], loaded.upper[column]);
            let base = (self.base_lower[column], self.base_upper[column]);
            if wanted != current && current != base {
                match step(
                    loaded
                        .solution
                        .unfix_var(loaded.variables[column])
                        .map(|pair| pair.0),
                ) {
                    Step::Solved(solution) => loaded.solution = solution,
                    Step::Infeasible | Step::Failed(_) => return self.cold_build(model),
                }
                loaded.lower[column] = base.0;
                loaded.upper[column] = base.1;
            }
        }
        let tightenings: Vec<usize> = (0..model.column_count())
            .filter(|&column| {
                (model.lower[column], model.upper[column])
                    != (loaded.lower[column], loaded.upper[column])
            })
            .collect();
        if tightenings
            .iter()
            .any(|&column| model.lower[column] != model.upper[column])
        {
            // A bound change that is neither a fixing nor a release: rebuild
            // (the cold build widens the base to contain it).
            return self.cold_build(model);
        }
        if tightenings.is_empty() && loaded.rows_loaded == model.rows.len() {
            let outcome = outcome_of(&loaded);
            self.loaded = Some(loaded);
            return outcome;
        }
        let checkpoint = loaded.clone();
        for row in &model.rows[loaded.rows_loaded..] {
            let expr = expression(row, &loaded.variables);
            match step(loaded.solution.add_constraint(
                expr.as_slice(),
                comparison(row.sense),
                row.rhs,
            )) {
                Step::Solved(solution) => loaded.solution = solution,
                Step::Infeasible => {
                    self.loaded = Some(checkpoint);
                    return RelaxationOutcome::Infeasible;
                }
                Step::Failed(message) => return RelaxationOutcome::Unreliable(message),
            }
            loaded.rows_loaded += 1;
        }
        for &column in &tightenings {
            let value = model.lower[column];
            match step(loaded.solution.fix_var(loaded.variables[column], value)) {
                Step::Solved(solution) => loaded.solution = solution,
                Step::Infeasible => {
                    // The checkpoint knows how many rows it holds; the rest
                    // are added again by the next call.
                    self.loaded = Some(checkpoint);
                    return RelaxationOutcome::Infeasible;
                }
                Step::Failed(message) => return RelaxationOutcome::Unreliable(message),
            }
            loaded.lower[column] = value;
            loaded.upper[column] = value;
        }
        let outcome = outcome_of(&loaded);
        self.loaded = Some(loaded);
        outcome
    }
}

fn outcome_of(loaded: &Loaded) -> RelaxationOutcome {
    let values = loaded
        .variables
        .iter()
        .map(|&variable| loaded.solution.var_value(variable))
        .collect();
    RelaxationOutcome::Optimal {
        bound: loaded.solution.objective(),
        values,
        duals: None,
    }
}

impl Relaxation for SimplexBackend {
    fn solve(&mut self, model: &LpModel) -> RelaxationOutcome {
        if let Some(status) = self.stop.check() {
            return RelaxationOutcome::Stopped(status);
        }
        if self.base_lower.len() != model.column_count() {
            self.base_lower = model.lower.clone();
            self.base_upper = model.upper.clone();
            self.loaded = None;
        }
        let outcome = self.apply(model);
        if matches!(outcome, RelaxationOutcome::Unreliable(_)) {
            self.loaded = None;
        }
        outcome
    }

    fn probe(&mut self, model: &LpModel, column: usize, value: f64) -> RelaxationOutcome {
        // Bring the backend to the model, then fix on a copy so that the
        // loaded state stays that of the model.
        match self.solve(model) {
            RelaxationOutcome::Optimal { .. } => {}
            other => return other,
        }
        let Some(loaded) = self.loaded.as_ref() else {
            return RelaxationOutcome::Unreliable("no loaded state".into());
        };
        let copy = loaded.solution.clone();
        match step(copy.fix_var(loaded.variables[column], value)) {
            Step::Solved(solution) => {
                let values = loaded
                    .variables
                    .iter()
                    .map(|&variable| solution.var_value(variable))
                    .collect();
                RelaxationOutcome::Optimal {
                    bound: solution.objective(),
                    values,
                    duals: None,
                }
            }
            Step::Infeasible => RelaxationOutcome::Infeasible,
            Step::Failed(message) => RelaxationOutcome::Unreliable(message),
        }
    }

    fn set_stop(&mut self, stop: StopCheck) {
        self.stop = stop;
    }

    fn name(&self) -> &'static str {
        "simplex (microlp)"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_columns() -> LpModel {
        let mut model = LpModel::default();
        model.add_column(1.0, 0.0, 1.0);
        model.add_column(2.0, 0.0, 1.0);
        model.rows.push(LpRow {
            terms: vec![(0, 1.0), (1, 1.0)],
            sense: RowSense::GreaterEqual,
            rhs: 1.0,
        });
        model
    }

    fn bound(outcome: RelaxationOutcome) -> Option<f64> {
        match outcome {
            RelaxationOutcome::Optimal { bound, .. } => Some(bound),
            _ => None,
        }
    }

    #[test]
    fn swapping_two_fixings_stays_feasible() {
        // Moving from (a, b) = (0, 1) to (1, 0) passes through (0, 0), which
        // is infeasible, if the fixings are applied one by one in place.
        let mut backend = SimplexBackend::new();
        let mut model = two_columns();
        assert_eq!(bound(backend.solve(&model)), Some(1.0));
        model.lower[0] = 0.0;
        model.upper[0] = 0.0;
        model.lower[1] = 1.0;
        model.upper[1] = 1.0;
        assert_eq!(bound(backend.solve(&model)), Some(2.0));
        model.lower[0] = 1.0;
        model.upper[0] = 1.0;
        model.lower[1] = 0.0;
        model.upper[1] = 0.0;
        assert_eq!(bound(backend.solve(&model)), Some(1.0));
    }

    #[test]
    fn infeasible_fixing_then_release_recovers() {
        let mut backend = SimplexBackend::new();
        let mut model = two_columns();
        for column in 0..2 {
            model.lower[column] = 0.0;
            model.upper[column] = 0.0;
        }
        assert_eq!(backend.solve(&model), RelaxationOutcome::Infeasible);
        model.upper[0] = 1.0;
        assert_eq!(bound(backend.solve(&model)), Some(1.0));
        model.rows.push(LpRow {
            terms: vec![(0, 1.0)],
            sense: RowSense::LessEqual,
            rhs: 0.5,
        });
        model.upper[1] = 1.0;
        assert_eq!(bound(backend.solve(&model)), Some(1.5));
    }
}
