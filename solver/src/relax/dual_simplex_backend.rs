//! The relaxation backend on this crate's own [`DualSimplex`], with column
//! pricing.
//!
//! The backend keeps the loaded problem between calls, appends the model's
//! new rows, applies the changed bounds and re-solves from the last basis.
//! It may start from a subset of the columns (the *active* columns, e.g.
//! the node columns and the edges to each node's nearest neighbours): the
//! others stay at 0 (their lower bound) outside the simplex. After each
//! solve the reduced costs of **all** model columns are computed from the
//! model's rows and the row duals, and inactive columns with a negative
//! reduced cost are priced in until there are none, so the restricted
//! optimum is the full one. A column whose lower bound becomes positive is
//! activated before solving.
//!
//! Soundness does not depend on the pricing: the reported bound is the
//! Lagrangian bound [`lagrangian`] over the full model at the returned duals
//! (inactive columns with negative reduced cost count at their upper
//! bound), and infeasibility is reported only with a Farkas certificate
//! checked over the full model. Strong-branching probes price too; the
//! columns they bring in stay, nonbasic, when the model's state is
//! restored.

use super::dual_simplex::{lagrangian, DualSimplex, SimplexStatus, FARKAS_TOLERANCE};
use super::{Duals, LpModel, Relaxation, RelaxationOutcome};
use crate::limits::StopCheck;
use crate::solution::Status;

/// An inactive column is priced in when its reduced cost is below minus
/// this.
pub const PRICING_TOLERANCE: f64 = 1e-9;

/// At most this many columns are priced in per round (the most negative
/// reduced costs first).
pub const MAX_PRICED_PER_ROUND: usize = 500;

/// A column priced in leaves the simplex again (back to 0 outside it) once
/// it was nonbasic at 0 with a reduced cost above
/// [`PURGE_REDUCED_COST`] after this many optimal solves in a row; the
/// initially active columns stay.
pub const COLUMN_PURGE_AGE: u32 = 5;

/// The reduced cost above which a priced-in column at 0 ages
/// ([`COLUMN_PURGE_AGE`]).
pub const PURGE_REDUCED_COST: f64 = 1e-6;

/// Warm-started bounded dual simplex with duals and column pricing.
#[derive(Debug, Default)]
pub struct DualSimplexBackend {
    simplex: Option<DualSimplex>,
    /// Rows of the model already loaded.
    rows_loaded: usize,
    cold_builds: u64,
    /// The initially active columns (`None`: all).
    candidates: Option<Vec<bool>>,
    /// Model column -> simplex column, for active columns.
    active: Vec<Option<usize>>,
    /// Simplex column -> model column.
    model_column: Vec<usize>,
    /// Column-wise copy of the loaded model rows: per model column,
    /// `(row, coefficient)` (kept only when pricing).
    model_columns: Vec<Vec<(usize, f64)>>,
    priced: u64,
    /// Per simplex column, the optimal solves in a row it could have left
    /// ([`COLUMN_PURGE_AGE`]).
    ages: Vec<u32>,
    /// Number of columns purged so far.
    purged: u64,
    /// The search's limits, handed to every simplex built.
    stop: StopCheck,
    /// Iterations of the simplexes dropped so far (cold rebuilds).
    total_iterations: u64,
}

/// A column bound replaced for one solve (a probe).
type Override = Option<(usize, f64)>;

fn bounds_with(model: &LpModel, replaced: Override, column: usize) -> (f64, f64) {
    match replaced {
        Some((fixed, value)) if fixed == column => (value, value),
        _ => (model.lower[column], model.upper[column]),
    }
}

impl DualSimplexBackend {
    /// Drops the loaded simplex, keeping the count of its iterations.
    fn retire_simplex(&mut self) {
        if let Some(simplex) = self.simplex.take() {
            self.total_iterations += simplex.total_iterations();
        }
    }

    /// A backend with every column active (no pricing).
    pub fn new() -> Self {
        Self::default()
    }

    /// A backend that starts from the columns marked in `candidates` (one
    /// flag per model column) and prices in the others.
    pub fn with_candidates(candidates: Vec<bool>) -> Self {
        DualSimplexBackend {
            candidates: Some(candidates),
            ..Self::default()
        }
    }

    /// Number of times the problem was built from scratch.
    pub fn cold_builds(&self) -> u64 {
        self.cold_builds
    }

    /// Number of columns priced in so far.
    pub fn priced_columns(&self) -> u64 {
        self.priced
    }

    /// Number of priced-in columns purged again so far.
    pub fn purged_columns(&self) -> u64 {
        self.purged
    }

    /// Number of columns in the simplex.
    pub fn active_columns(&self) -> usize {
        self.model_column.len()
    }

    /// Total simplex iterations of the loaded problem.
    pub fn iterations(&self) -> u64 {
        self.simplex
            .as_ref()
            .map_or(0, DualSimplex::total_iterations)
    }

    fn pricing(&self) -> bool {
        self.candidates.is_some()
    }

    fn activate(&mut self, model: &LpModel, column: usize, bounds: (f64, f64)) {
        let simplex = self.simplex.as_mut().expect("loaded");
        let index = simplex.add_column(
            model.costs[column],
            bounds.0,
            bounds.1,
            &self.model_columns[column],
        );
        self.active[column] = Some(index);
        self.model_column.push(column);
    }

    /// Ages the priced-in columns after an optimal solve and removes those
    /// nonbasic at 0 with a reduced cost above [`PURGE_REDUCED_COST`] for
    /// [`COLUMN_PURGE_AGE`] solves in a row (and at a lower bound of 0 in
    /// `model`); they are priced in again when their reduced cost turns
    /// negative. The simplex stays optimal.
    fn purge_columns(&mut self, model: &LpModel) {
        let Some(candidates) = self.candidates.as_ref() else {
            return;
        };
        let simplex = self.simplex.as_mut().expect("loaded");
        let values = simplex.values();
        let reduced = simplex.reduced_costs();
        self.ages.resize(self.model_column.len(), 0);
        let mut stale = Vec::new();
        for (index, &column) in self.model_column.iter().enumerate() {
            let ages_out = !candidates[column]
                && model.lower[column] == 0.0
                && values[index] == 0.0
                && reduced[index] > PURGE_REDUCED_COST;
            self.ages[index] = if ages_out { self.ages[index] + 1 } else { 0 };
            if self.ages[index] >= COLUMN_PURGE_AGE {
                stale.push(index);
            }
        }
        if stale.is_empty() {
            return;
        }
        let new_index = simplex.remove_columns(&stale);
        let mut model_column = Vec::with_capacity(self.model_column.len());
        let mut ages = Vec::with_capacity(self.ages.len());
        for (index, slot) in new_index.iter().enumerate() {
            let column = self.model_column[index];
            match slot {
                Some(new) => {
                    self.active[column] = Some(*new);
                    model_column.push(column);
                    ages.push(self.ages[index]);
                }
                None => {
                    self.active[column] = None;
                    self.purged += 1;
                }
            }
        }
        self.model_column = model_column;
        self.ages = ages;
    }

    /// Builds the simplex from the model; false when a limit stopped the
    /// row loading (see [`DualSimplexBackend::load_rows`]).
    fn cold_load(&mut self, model: &LpModel, replaced: Override) -> bool {
        self.cold_builds += 1;
        let count = model.column_count();
        let pricing = self
            .candidates
            .as_ref()
            .is_some_and(|candidates| candidates.len() == count);
        if !pricing {
            self.candidates = None;
        }
        self.model_columns = vec![Vec::new(); if pricing { count } else { 0 }];
        let mut simplex = DualSimplex::new();
        simplex.set_stop(self.stop.clone());
        self.active = vec![None; count];
        self.model_column.clear();
        self.ages.clear();
        for column in 0..count {
            let bounds = bounds_with(model, replaced, column);
            let wanted = !pricing
                || bounds.0 > 0.0
                || self.candidates.as_ref().is_some_and(|flags| flags[column]);
            if wanted {
                self.active[column] =
                    Some(simplex.add_column(model.costs[column], bounds.0, bounds.1, &[]));
                self.model_column.push(column);
            }
        }
        self.retire_simplex();
        self.simplex = Some(simplex);
        self.rows_loaded = 0;
        self.load_rows(model)
    }

    /// Loads the model rows not loaded yet; looks at the limits before each
    /// row (the rows of a large model hold millions of entries) and, when
    /// one is reached, stops after the rows loaded so far (a consistent
    /// state the next load continues from) and returns false.
    fn load_rows(&mut self, model: &LpModel) -> bool {
        let simplex = self.simplex.as_mut().expect("loaded");
        for (index, row) in model.rows.iter().enumerate().skip(self.rows_loaded) {
            if self.stop.poll().is_some() {
                self.rows_loaded = index;
                return false;
            }
            let terms: Vec<(usize, f64)> = row
                .terms
                .iter()
                .filter_map(|&(column, coefficient)| {
                    self.active[column].map(|active| (active, coefficient))
                })
                .collect();
            simplex.add_row(&terms, row.sense, row.rhs);
            if !self.model_columns.is_empty() {
                for &(column, coefficient) in &row.terms {
                    self.model_columns[column].push((index, coefficient));
                }
            }
        }
        self.rows_loaded = model.rows.len();
        true
    }

    /// Brings the loaded problem to `model` (with one bound replaced);
    /// false when a limit stopped it.
    fn load(&mut self, model: &LpModel, replaced: Override) -> bool {
        let reusable = self.simplex.is_some()
            && self.active.len() == model.column_count()
            && self.rows_loaded <= model.rows.len();
        if !reusable {
            return self.cold_load(model, replaced);
        }
        if !self.load_rows(model) {
            return false;
        }
        for column in 0..model.column_count() {
            let bounds = bounds_with(model, replaced, column);
            match self.active[column] {
                Some(index) => self
                    .simplex
                    .as_mut()
                    .expect("loaded")
                    .set_bounds(index, bounds.0, bounds.1),
                None if bounds.0 > 0.0 => self.activate(model, column, bounds),
                None => {}
            }
        }
        true
    }

    /// Solves the loaded problem, pricing when allowed, and reports over
    /// the full model.
    fn evaluate(&mut self, model: &LpModel, replaced: Override, price: bool) -> RelaxationOutcome {
        let bounds = |column: usize| bounds_with(model, replaced, column);
        loop {
            let simplex = self.simplex.as_mut().expect("loaded");
            let status = match simplex.status() {
                // Nothing changed since the last optimal solve.
                Some(SimplexStatus::Optimal) => SimplexStatus::Optimal,
                _ => simplex.solve(),
            };
            match status {
                SimplexStatus::Optimal => {
                    let duals = simplex.row_duals().to_vec();
                    let (bound, reduced) = lagrangian(model, &duals, bounds, true);
                    let mut values = vec![0.0; model.column_count()];
                    for (index, &value) in simplex.values().iter().enumerate() {
                        values[self.model_column[index]] = value;
                    }
                    if price && self.pricing() {
                        let mut entering: Vec<(f64, usize)> = (0..model.column_count())
                            .filter(|&column| {
                                self.active[column].is_none()
                                    && reduced[column] < -PRICING_TOLERANCE
                                    && bounds(column).1 > bounds(column).0
                            })
                            .map(|column| (reduced[column], column))
                            .collect();
                        if !entering.is_empty() {
                            entering.sort_by(|a, b| a.0.total_cmp(&b.0));
                            entering.truncate(MAX_PRICED_PER_ROUND);
                            self.priced += entering.len() as u64;
                            for (_, column) in entering {
                                self.activate(model, column, bounds(column));
                            }
                            continue;
                        }
                    }
                    if !bound.is_finite() {
                        return RelaxationOutcome::Unreliable(
                            "dual simplex: no finite bound".into(),
                        );
                    }
                    return RelaxationOutcome::Optimal {
                        bound,
                        values,
                        duals: Some(Duals {
                            rows: duals,
                            reduced_costs: reduced,
                        }),
                    };
                }
                SimplexStatus::Infeasible => {
                    let ray = simplex.infeasibility_ray().unwrap_or(&[]).to_vec();
                    if ray.len() != model.rows.len() {
                        return RelaxationOutcome::Unreliable("dual simplex: no ray".into());
                    }
                    let (slope, coefficients) = lagrangian(model, &ray, bounds, false);
                    if slope > FARKAS_TOLERANCE {
                        return RelaxationOutcome::Infeasible;
                    }
                    // Inactive columns that break the certificate enter.
                    let breaking: Vec<usize> = (0..model.column_count())
                        .filter(|&column| {
                            let (lower, upper) = bounds(column);
                            self.active[column].is_none()
                                && coefficients[column] < 0.0
                                && upper > lower
                        })
                        .collect();
                    if breaking.is_empty() {
                        return RelaxationOutcome::Unreliable(
                            "dual simplex: unverified infeasibility".into(),
                        );
                    }
                    self.priced += breaking.len() as u64;
                    for column in breaking {
                        self.activate(model, column, bounds(column));
                    }
                }
                SimplexStatus::Stopped => {
                    return RelaxationOutcome::Stopped(
                        simplex.stopped_by().unwrap_or(Status::TimeLimit),
                    )
                }
                other => {
                    return RelaxationOutcome::Unreliable(format!(
                        "dual simplex stopped: {other:?}"
                    ))
                }
            }
        }
    }
}

impl Relaxation for DualSimplexBackend {
    fn solve(&mut self, model: &LpModel) -> RelaxationOutcome {
        // Loading a large model takes a while of its own: not after a limit.
        if let Some(status) = self.stop.check() {
            return RelaxationOutcome::Stopped(status);
        }
        if !self.load(model, None) {
            return RelaxationOutcome::Stopped(self.stop.reached().unwrap_or(Status::TimeLimit));
        }
        let result = self.evaluate(model, None, true);
        match result {
            RelaxationOutcome::Unreliable(_) => self.retire_simplex(),
            RelaxationOutcome::Optimal { .. } => self.purge_columns(model),
            _ => {}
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
        if self.active[column].is_none() {
            if value <= model.lower[column] {
                // Already at that value outside the simplex: the model's
                // own solution answers.
                return self.evaluate(model, Some((column, value)), false);
            }
            self.activate(model, column, (model.lower[column], model.upper[column]));
            match self.evaluate(model, None, false) {
                RelaxationOutcome::Optimal { .. } => {}
                other => return other,
            }
        }
        let index = self.active[column].expect("active");
        let simplex = self.simplex.as_mut().expect("solved above");
        let snapshot = simplex.snapshot();
        simplex.set_bounds(index, value, value);
        let result = self.evaluate(model, Some((column, value)), true);
        let restored = self
            .simplex
            .as_mut()
            .is_some_and(|simplex| simplex.restore(snapshot));
        if !restored {
            self.retire_simplex();
        }
        result
    }

    fn remove_rows(&mut self, rows: &[usize]) -> bool {
        let Some(simplex) = self.simplex.as_mut() else {
            // Nothing loaded: the next solve builds from the model.
            return true;
        };
        if rows.iter().any(|&row| row >= self.rows_loaded) {
            self.retire_simplex();
            return true;
        }
        simplex.remove_rows(rows);
        let mut new_index: Vec<Option<usize>> = vec![None; self.rows_loaded];
        let mut removed = vec![false; self.rows_loaded];
        for &row in rows {
            removed[row] = true;
        }
        let mut next = 0;
        for row in 0..self.rows_loaded {
            if !removed[row] {
                new_index[row] = Some(next);
                next += 1;
            }
        }
        for entries in &mut self.model_columns {
            entries.retain_mut(|entry| match new_index[entry.0] {
                Some(index) => {
                    entry.0 = index;
                    true
                }
                None => false,
            });
        }
        self.rows_loaded = next;
        true
    }

    fn set_stop(&mut self, stop: StopCheck) {
        if let Some(simplex) = self.simplex.as_mut() {
            simplex.set_stop(stop.clone());
        }
        self.stop = stop;
    }

    fn iterations(&self) -> u64 {
        self.total_iterations + DualSimplexBackend::iterations(self)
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

    fn exercise(mut backend: DualSimplexBackend) {
        let mut model = two_columns();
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

    #[test]
    fn fixings_rows_and_probes_follow_the_model() {
        exercise(DualSimplexBackend::new());
    }

    #[test]
    fn a_priced_column_left_at_zero_is_purged_and_priced_in_again() {
        let mut model = two_columns();
        let mut backend = DualSimplexBackend::with_candidates(vec![true, false]);
        assert!((bound(backend.solve(&model)).unwrap() - 1.0).abs() < 1e-9);
        assert_eq!(backend.active_columns(), 1);
        // Column 0 fixed at 0: column 1 enters.
        model.upper[0] = 0.0;
        assert!((bound(backend.solve(&model)).unwrap() - 2.0).abs() < 1e-9);
        assert_eq!(backend.active_columns(), 2);
        // Column 0 back (with room above 1, so that it enters the basis
        // rather than sit at its bound): column 1 leaves the basis for 0
        // with reduced cost 1, and the simplex after the purge age.
        model.upper[0] = 2.0;
        for solve in 1..=COLUMN_PURGE_AGE {
            assert_eq!(backend.active_columns(), 2, "before solve {solve}");
            assert!((bound(backend.solve(&model)).unwrap() - 1.0).abs() < 1e-9);
        }
        assert_eq!(backend.active_columns(), 1);
        assert_eq!(backend.purged_columns(), 1);
        model.upper[0] = 0.0;
        assert!((bound(backend.solve(&model)).unwrap() - 2.0).abs() < 1e-9);
        assert_eq!(backend.active_columns(), 2);
        assert_eq!(backend.cold_builds(), 1);
    }

    #[test]
    fn pricing_from_an_empty_candidate_set_reaches_the_same_optima() {
        exercise(DualSimplexBackend::with_candidates(vec![false, false]));
        exercise(DualSimplexBackend::with_candidates(vec![false, true]));
    }
}
