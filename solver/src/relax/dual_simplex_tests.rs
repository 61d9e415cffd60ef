//! Tests of the dual simplex: unit cases and property tests against
//! microlp.

use super::*;
use crate::relax::{LpModel, LpRow, RowSense};
use proptest::prelude::*;

/// Absolute agreement required between objectives (the random data are
/// small integers).
const AGREEMENT: f64 = 1e-6;

/// Tolerance of the optimality-condition checks on returned duals.
const CONDITION_TOLERANCE: f64 = 1e-7;

fn reference(model: &LpModel) -> Option<f64> {
    use microlp::{ComparisonOp, OptimizationDirection, Problem};
    let mut problem = Problem::new(OptimizationDirection::Minimize);
    let variables: Vec<_> = (0..model.column_count())
        .map(|column| {
            problem.add_var(
                model.costs[column],
                (model.lower[column], model.upper[column]),
            )
        })
        .collect();
    for row in &model.rows {
        let terms: Vec<_> = row
            .terms
            .iter()
            .map(|&(column, coefficient)| (variables[column], coefficient))
            .collect();
        let op = match row.sense {
            RowSense::GreaterEqual => ComparisonOp::Ge,
            RowSense::LessEqual => ComparisonOp::Le,
            RowSense::Equal => ComparisonOp::Eq,
        };
        problem.add_constraint(terms.as_slice(), op, row.rhs);
    }
    match problem.solve() {
        Ok(outcome) => Some(outcome.into_solution().expect("no limit").objective()),
        Err(microlp::Error::Infeasible) => None,
        Err(error) => panic!("microlp: {error}"),
    }
}

fn row(terms: &[(usize, f64)], sense: RowSense, rhs: f64) -> LpRow {
    LpRow {
        terms: terms.to_vec(),
        sense,
        rhs,
    }
}

/// Adds the row with the non-zero `coefficients` (of the model's columns),
/// the sense picked by `sense` (0 to 2) and right-hand side `rhs` to the
/// simplex, and returns the model with that row.
fn with_added_row(
    model: &LpModel,
    simplex: &mut DualSimplex,
    coefficients: &[i32],
    sense: u8,
    rhs: i32,
) -> LpModel {
    let terms: Vec<(usize, f64)> = coefficients[..model.column_count()]
        .iter()
        .enumerate()
        .filter(|&(_, &value)| value != 0)
        .map(|(column, &value)| (column, value as f64))
        .collect();
    let sense = [RowSense::GreaterEqual, RowSense::LessEqual, RowSense::Equal][sense as usize];
    let mut changed = model.clone();
    changed.rows.push(row(&terms, sense, rhs as f64));
    simplex.add_row(&terms, sense, rhs as f64);
    changed
}

/// Checks primal feasibility, dual feasibility, complementary slackness and
/// the safe bound of an optimal solve.
fn check_optimality(model: &LpModel, simplex: &DualSimplex) -> Result<(), TestCaseError> {
    let values = simplex.values();
    for column in 0..model.column_count() {
        prop_assert!(values[column] >= model.lower[column] - CONDITION_TOLERANCE);
        prop_assert!(values[column] <= model.upper[column] + CONDITION_TOLERANCE);
    }
    let duals = simplex.row_duals();
    for (index, row) in model.rows.iter().enumerate() {
        prop_assert!(
            row.violation(values) <= CONDITION_TOLERANCE,
            "row {index} violated"
        );
        let dual = duals[index];
        match row.sense {
            RowSense::GreaterEqual => prop_assert!(dual >= -CONDITION_TOLERANCE),
            RowSense::LessEqual => prop_assert!(dual <= CONDITION_TOLERANCE),
            RowSense::Equal => {}
        }
        let activity: f64 = row.terms.iter().map(|&(c, a)| a * values[c]).sum();
        if (activity - row.rhs).abs() > CONDITION_TOLERANCE {
            prop_assert!(
                dual.abs() <= CONDITION_TOLERANCE,
                "slack row {index} has dual {dual}"
            );
        }
    }
    let reduced = simplex.reduced_costs();
    for column in 0..model.column_count() {
        let mut expected = model.costs[column];
        for (index, row) in model.rows.iter().enumerate() {
            for &(c, a) in &row.terms {
                if c == column {
                    expected -= a * duals[index];
                }
            }
        }
        prop_assert!((expected - reduced[column]).abs() <= CONDITION_TOLERANCE);
        let (lower, upper) = (model.lower[column], model.upper[column]);
        let value = values[column];
        if value > lower + CONDITION_TOLERANCE {
            prop_assert!(
                reduced[column] <= CONDITION_TOLERANCE,
                "column {column} above lower"
            );
        }
        if value < upper - CONDITION_TOLERANCE {
            prop_assert!(
                reduced[column] >= -CONDITION_TOLERANCE,
                "column {column} below upper"
            );
        }
    }
    let bound = safe_bound(model, duals);
    prop_assert!((bound - simplex.objective()).abs() <= AGREEMENT * (1.0 + bound.abs()));
    Ok(())
}

/// A random small LP: bounded columns, mixed senses.
fn random_model() -> impl Strategy<Value = LpModel> {
    random_model_of(1..7, 0..7)
}

/// A random LP with column and row counts in the given ranges.
fn random_model_of(
    columns: std::ops::Range<usize>,
    rows: std::ops::Range<usize>,
) -> impl Strategy<Value = LpModel> {
    (columns, rows).prop_flat_map(|(columns, rows)| {
        (
            proptest::collection::vec((-5i32..=5, -2i32..=1, 0i32..=3), columns),
            proptest::collection::vec(
                (
                    proptest::collection::vec(-3i32..=3, columns),
                    0u8..3,
                    -4i32..=4,
                ),
                rows,
            ),
        )
            .prop_map(|(column_data, row_data)| {
                let mut model = LpModel::default();
                for (cost, lower, width) in column_data {
                    model.add_column(cost as f64, lower as f64, (lower + width) as f64);
                }
                for (coefficients, sense, rhs) in row_data {
                    let terms = coefficients
                        .iter()
                        .enumerate()
                        .filter(|&(_, &value)| value != 0)
                        .map(|(column, &value)| (column, value as f64))
                        .collect();
                    let sense = match sense {
                        0 => RowSense::GreaterEqual,
                        1 => RowSense::LessEqual,
                        _ => RowSense::Equal,
                    };
                    model.rows.push(LpRow {
                        terms,
                        sense,
                        rhs: rhs as f64,
                    });
                }
                model
            })
    })
}

fn compare(model: &LpModel, simplex: &mut DualSimplex) -> Result<(), TestCaseError> {
    let status = simplex.solve();
    match reference(model) {
        Some(objective) => {
            prop_assert_eq!(
                status,
                SimplexStatus::Optimal,
                "reference optimum {}",
                objective
            );
            prop_assert!(
                (simplex.objective() - objective).abs() <= AGREEMENT,
                "objective {} vs reference {}",
                simplex.objective(),
                objective
            );
            check_optimality(model, simplex)?;
        }
        None => prop_assert_eq!(status, SimplexStatus::Infeasible),
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn cold_solve_agrees_with_microlp(model in random_model()) {
        let mut simplex = DualSimplex::from_model(&model);
        compare(&model, &mut simplex)?;
    }

    #[test]
    fn safe_bound_is_below_the_optimum_for_any_duals(
        model in random_model(),
        noise in proptest::collection::vec(-3.0f64..3.0, 7),
    ) {
        let mut simplex = DualSimplex::from_model(&model);
        if simplex.solve() == SimplexStatus::Optimal {
            let optimum = simplex.objective();
            let duals: Vec<f64> = simplex
                .row_duals()
                .iter()
                .zip(&noise)
                .map(|(dual, shift)| dual + shift)
                .collect();
            prop_assert!(safe_bound(&model, &duals) <= optimum + AGREEMENT);
            prop_assert!(safe_bound(&model, &noise[..model.rows.len()]) <= optimum + AGREEMENT);
        }
    }

    #[test]
    fn warm_resolve_after_a_row_equals_a_cold_solve(
        model in random_model(),
        coefficients in proptest::collection::vec(-3i32..=3, 7),
        sense in 0u8..3,
        rhs in -4i32..=4,
    ) {
        let mut simplex = DualSimplex::from_model(&model);
        simplex.solve();
        let changed = with_added_row(&model, &mut simplex, &coefficients, sense, rhs);
        compare(&changed, &mut simplex)?;
    }

    #[test]
    fn warm_resolve_after_bound_changes_equals_a_cold_solve(
        model in random_model(),
        changes in proptest::collection::vec((0usize..7, -2i32..=1, 0i32..=2), 1..4),
    ) {
        let mut simplex = DualSimplex::from_model(&model);
        simplex.solve();
        let mut changed = model.clone();
        for (column, lower, width) in changes {
            let column = column % model.column_count();
            let (lower, upper) = (lower as f64, (lower + width) as f64);
            changed.lower[column] = lower;
            changed.upper[column] = upper;
            simplex.set_bounds(column, lower, upper);
        }
        compare(&changed, &mut simplex)?;
        // And back again.
        for column in 0..model.column_count() {
            simplex.set_bounds(column, model.lower[column], model.upper[column]);
        }
        compare(&model, &mut simplex)?;
    }

    #[test]
    fn warm_resolve_after_removing_rows_equals_a_cold_solve(
        model in random_model(),
        removed in proptest::collection::vec(0usize..7, 1..3),
    ) {
        let mut simplex = DualSimplex::from_model(&model);
        simplex.solve();
        if model.rows.is_empty() {
            return Ok(());
        }
        let mut removed: Vec<usize> = removed.iter().map(|row| row % model.rows.len()).collect();
        removed.sort_unstable();
        removed.dedup();
        let mut changed = model.clone();
        for &row in removed.iter().rev() {
            changed.rows.remove(row);
        }
        simplex.remove_rows(&removed);
        compare(&changed, &mut simplex)?;
    }

    #[test]
    fn warm_resolve_after_adding_columns_equals_a_cold_solve(
        model in random_model(),
        columns in proptest::collection::vec(
            (-5i32..=5, -2i32..=1, 0i32..=3, proptest::collection::vec(-3i32..=3, 7)),
            1..4,
        ),
    ) {
        let mut simplex = DualSimplex::from_model(&model);
        simplex.solve();
        let mut changed = model.clone();
        for (cost, lower, width, coefficients) in columns {
            let column = changed.add_column(cost as f64, lower as f64, (lower + width) as f64);
            let mut terms = Vec::new();
            for (index, row) in changed.rows.iter_mut().enumerate() {
                let value = coefficients[index];
                if value != 0 {
                    row.terms.push((column, value as f64));
                    terms.push((index, value as f64));
                }
            }
            simplex.add_column(cost as f64, lower as f64, (lower + width) as f64, &terms);
        }
        compare(&changed, &mut simplex)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    /// With the costs perturbed at the start of every solve (the
    /// anti-degeneracy step taken at once), cold solves and warm re-solves
    /// after an added row still reach the true optimum.
    #[test]
    fn perturbed_solves_agree_with_microlp(
        model in prop_oneof![random_model(), random_model_of(20..60, 10..40)],
        coefficients in proptest::collection::vec(-3i32..=3, 60),
        sense in 0u8..3,
        rhs in -4i32..=4,
    ) {
        let mut simplex = DualSimplex::from_model(&model).with_stall_iterations(0);
        compare(&model, &mut simplex)?;
        let changed = with_added_row(&model, &mut simplex, &coefficients, sense, rhs);
        compare(&changed, &mut simplex)?;
        // The costs are the true ones again after each solve.
        let objective: f64 = (0..changed.column_count())
            .map(|column| changed.costs[column] * simplex.values()[column])
            .sum();
        prop_assert!((simplex.objective() - objective).abs() <= AGREEMENT);
    }
}

/// `model` without the columns whose `new_index` is `None`, the others
/// renumbered.
fn without_columns(model: &LpModel, new_index: &[Option<usize>]) -> LpModel {
    let mut smaller = LpModel::default();
    for column in 0..model.column_count() {
        if new_index[column].is_some() {
            smaller.add_column(
                model.costs[column],
                model.lower[column],
                model.upper[column],
            );
        }
    }
    for data in &model.rows {
        let terms = data
            .terms
            .iter()
            .filter_map(|&(column, value)| new_index[column].map(|index| (index, value)))
            .collect();
        smaller.rows.push(LpRow {
            terms,
            sense: data.sense,
            rhs: data.rhs,
        });
    }
    smaller
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    /// Removing columns keeps only the nonbasic ones at 0 out, leaves an
    /// optimal solve optimal with the same objective, and later edits (a
    /// row over the renumbered columns, bound changes) agree with microlp.
    #[test]
    fn removing_columns_at_zero_keeps_the_optimum(
        model in random_model_of(2..12, 1..8),
        removed in proptest::collection::vec(0usize..12, 1..6),
        coefficients in proptest::collection::vec(-3i32..=3, 12),
        rhs in -4i32..=4,
    ) {
        let mut simplex = DualSimplex::from_model(&model);
        let status = simplex.solve();
        let objective = simplex.objective();
        let before: Vec<f64> = simplex.values().to_vec();
        let snapshot = simplex.snapshot();
        let removed: Vec<usize> = removed.iter().map(|column| column % model.column_count()).collect();
        let new_index = simplex.remove_columns(&removed);
        let mut smaller = without_columns(&model, &new_index);
        for column in 0..model.column_count() {
            if new_index[column].is_none() {
                prop_assert!(removed.contains(&column));
                prop_assert_eq!(before[column], 0.0);
            }
        }
        prop_assert_eq!(simplex.column_count(), smaller.column_count());
        if status == SimplexStatus::Optimal {
            prop_assert_eq!(simplex.status(), Some(SimplexStatus::Optimal));
            prop_assert!((simplex.objective() - objective).abs() <= AGREEMENT);
            compare(&smaller, &mut simplex)?;
        }
        let changed_columns = new_index.iter().any(Option::is_none);
        prop_assert_eq!(simplex.restore(snapshot), !changed_columns);
        let terms: Vec<(usize, f64)> = coefficients[..smaller.column_count()]
            .iter()
            .enumerate()
            .filter(|&(_, &value)| value != 0)
            .map(|(column, &value)| (column, value as f64))
            .collect();
        smaller.rows.push(row(&terms, RowSense::GreaterEqual, rhs as f64));
        simplex.add_row(&terms, RowSense::GreaterEqual, rhs as f64);
        compare(&smaller, &mut simplex)?;
        if smaller.column_count() > 0 {
            smaller.upper[0] = smaller.lower[0];
            simplex.set_bounds(0, smaller.lower[0], smaller.lower[0]);
            compare(&smaller, &mut simplex)?;
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 60, ..ProptestConfig::default() })]

    /// Larger LPs (refactorisation, eta files, repairs) through a sequence
    /// of edits, each re-solve compared with microlp.
    #[test]
    fn edit_sequences_on_larger_lps_agree(
        model in random_model_of(20..60, 10..40),
        edits in proptest::collection::vec((0u8..4, any::<u64>()), 1..12),
    ) {
        let mut simplex = DualSimplex::from_model(&model);
        let mut current = model.clone();
        compare(&current, &mut simplex)?;
        for (kind, seed) in edits {
            let columns = current.column_count();
            let pick = |salt: u64, modulus: usize| ((seed.wrapping_mul(6364136223846793005).wrapping_add(salt)) >> 33) as usize % modulus.max(1);
            match kind {
                0 => {
                    let terms: Vec<(usize, f64)> = (0..columns)
                        .filter(|&column| pick(column as u64, 3) == 0)
                        .map(|column| (column, pick(column as u64 + 99, 5) as f64 - 2.0))
                        .filter(|&(_, value)| value != 0.0)
                        .collect();
                    let sense = [RowSense::GreaterEqual, RowSense::LessEqual, RowSense::Equal][pick(7, 3)];
                    let rhs = pick(11, 9) as f64 - 4.0;
                    current.rows.push(row(&terms, sense, rhs));
                    simplex.add_row(&terms, sense, rhs);
                }
                1 => {
                    let column = pick(3, columns);
                    let lower = pick(5, 3) as f64 - 1.0;
                    let upper = lower + pick(13, 3) as f64;
                    current.lower[column] = lower;
                    current.upper[column] = upper;
                    simplex.set_bounds(column, lower, upper);
                }
                2 if !current.rows.is_empty() => {
                    let target = pick(17, current.rows.len());
                    current.rows.remove(target);
                    simplex.remove_rows(&[target]);
                }
                _ => {
                    let cost = pick(19, 11) as f64 - 5.0;
                    let column = current.add_column(cost, 0.0, 1.0);
                    let mut terms = Vec::new();
                    for (index, data) in current.rows.iter_mut().enumerate() {
                        let value = pick(index as u64 + 23, 5) as f64 - 2.0;
                        if value != 0.0 {
                            data.terms.push((column, value));
                            terms.push((index, value));
                        }
                    }
                    simplex.add_column(cost, 0.0, 1.0, &terms);
                }
            }
            compare(&current, &mut simplex)?;
        }
    }
}

#[test]
fn degenerate_lp_solves() {
    // Many constraints meeting at the optimum (0, 0).
    let mut model = LpModel::default();
    model.add_column(1.0, 0.0, 10.0);
    model.add_column(1.0, 0.0, 10.0);
    for (a, b) in [(1.0, 1.0), (1.0, 2.0), (2.0, 1.0), (1.0, 0.0), (0.0, 1.0)] {
        model
            .rows
            .push(row(&[(0, a), (1, b)], RowSense::GreaterEqual, 0.0));
    }
    model
        .rows
        .push(row(&[(0, 1.0), (1, 1.0)], RowSense::GreaterEqual, 2.0));
    model
        .rows
        .push(row(&[(0, 1.0), (1, -1.0)], RowSense::Equal, 0.0));
    let mut simplex = DualSimplex::from_model(&model);
    assert_eq!(simplex.solve(), SimplexStatus::Optimal);
    assert!((simplex.objective() - 2.0).abs() < 1e-9);
    assert!((safe_bound(&model, simplex.row_duals()) - 2.0).abs() < 1e-9);
}

#[test]
fn bound_change_makes_the_lp_infeasible_and_back() {
    let mut model = LpModel::default();
    model.add_column(1.0, 0.0, 1.0);
    model.add_column(2.0, 0.0, 1.0);
    model
        .rows
        .push(row(&[(0, 1.0), (1, 1.0)], RowSense::GreaterEqual, 1.5));
    let mut simplex = DualSimplex::from_model(&model);
    assert_eq!(simplex.solve(), SimplexStatus::Optimal);
    assert!((simplex.objective() - 2.0).abs() < 1e-9);
    simplex.set_bounds(1, 0.0, 0.0);
    assert_eq!(simplex.solve(), SimplexStatus::Infeasible);
    simplex.set_bounds(1, 0.0, 1.0);
    assert_eq!(simplex.solve(), SimplexStatus::Optimal);
    assert!((simplex.objective() - 2.0).abs() < 1e-9);
}

#[test]
fn fixed_column_keeps_its_value() {
    let mut model = LpModel::default();
    model.add_column(-1.0, 0.7, 0.7);
    model.add_column(1.0, 0.0, 1.0);
    model
        .rows
        .push(row(&[(0, 1.0), (1, 1.0)], RowSense::GreaterEqual, 1.0));
    let mut simplex = DualSimplex::from_model(&model);
    assert_eq!(simplex.solve(), SimplexStatus::Optimal);
    assert!((simplex.values()[0] - 0.7).abs() < 1e-12);
    assert!((simplex.values()[1] - 0.3).abs() < 1e-9);
    assert!((simplex.objective() - (-0.4)).abs() < 1e-9);
}

#[test]
fn infinite_upper_bounds_use_the_primal_cleanup() {
    // min -x - y, x + 2y <= 4, 3x + y <= 6, x, y >= 0 (no upper bounds):
    // optimum at (1.6, 1.2), -2.8.
    let mut simplex = DualSimplex::new();
    simplex.add_column(-1.0, 0.0, f64::INFINITY, &[]);
    simplex.add_column(-1.0, 0.0, f64::INFINITY, &[]);
    simplex.add_row(&[(0, 1.0), (1, 2.0)], RowSense::LessEqual, 4.0);
    simplex.add_row(&[(0, 3.0), (1, 1.0)], RowSense::LessEqual, 6.0);
    assert_eq!(simplex.solve(), SimplexStatus::Optimal);
    assert!((simplex.objective() + 2.8).abs() < 1e-9);
    assert!((simplex.values()[0] - 1.6).abs() < 1e-9);
}

#[test]
fn unbounded_lp_is_reported() {
    let mut simplex = DualSimplex::new();
    simplex.add_column(-1.0, 0.0, f64::INFINITY, &[]);
    simplex.add_column(1.0, 0.0, 1.0, &[]);
    simplex.add_row(&[(0, 1.0), (1, -1.0)], RowSense::GreaterEqual, 0.0);
    assert_eq!(simplex.solve(), SimplexStatus::Unbounded);
}

#[test]
fn iteration_limit_is_not_optimal() {
    let mut model = LpModel::default();
    for column in 0..6 {
        model.add_column(1.0 + column as f64, 0.0, 1.0);
    }
    for first in 0..5 {
        model.rows.push(row(
            &[(first, 1.0), (first + 1, 1.0)],
            RowSense::GreaterEqual,
            1.0,
        ));
    }
    let mut simplex = DualSimplex::from_model(&model).with_iteration_limit(1);
    assert_eq!(simplex.solve(), SimplexStatus::IterationLimit);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    /// The Markowitz-ordered factorisation solves with the basis it
    /// factorised: `B ftran(b) = b` and `btran(c) B = c`, for bases mixing
    /// structural columns and logicals.
    #[test]
    fn factorised_solves_invert_the_basis(
        size in 1usize..=10,
        entries in proptest::collection::vec(-3i32..=3, 100),
        logicals in proptest::collection::vec(any::<bool>(), 10),
        rhs in proptest::collection::vec(-5i32..=5, 10),
    ) {
        let mut simplex = DualSimplex::new();
        for row in 0..size {
            simplex.add_row(&[], RowSense::Equal, row as f64);
        }
        let mut basis = Vec::new();
        for column in 0..size {
            let terms: Vec<(usize, f64)> = (0..size)
                .map(|row| (row, f64::from(entries[row * 10 + column])))
                .collect();
            let index = simplex.add_column(0.0, 0.0, 1.0, &terms);
            basis.push(if logicals[column] { Var::Logical(column) } else { Var::Column(index) });
        }
        simplex.basis = basis;
        simplex.renumber_basis();
        let Factorisation::Done(factor) = simplex.factorise() else {
            // Singular: nothing to check here (the repair has its own tests).
            return Ok(());
        };
        simplex.factor = Some(*factor);
        let b: Vec<f64> = rhs[..size].iter().map(|&value| f64::from(value)).collect();
        let x = simplex.ftran(&b);
        let mut product = vec![0.0; size];
        for (position, &var) in simplex.basis.iter().enumerate() {
            let column = simplex.dense_column(var);
            for row in 0..size {
                product[row] += column[row] * x[position];
            }
        }
        for row in 0..size {
            prop_assert!((product[row] - b[row]).abs() <= 1e-8 * (1.0 + b[row].abs()), "B x != b: {product:?} vs {b:?}");
        }
        let y = simplex.btran(&b);
        for (position, &var) in simplex.basis.iter().enumerate() {
            let column = simplex.dense_column(var);
            let value: f64 = (0..size).map(|row| y[row] * column[row]).sum();
            prop_assert!((value - b[position]).abs() <= 1e-8 * (1.0 + b[position].abs()), "y B != c at {position}");
        }
        // Unit right-hand sides, as the pricing's rows of the inverse: most
        // rows whose logical is basic get a zero dual, which the row-wise
        // sweep of `btran` skips.
        for unit_position in 0..size {
            let mut unit = vec![0.0; size];
            unit[unit_position] = 1.0;
            let y = simplex.btran(&unit);
            for (position, &var) in simplex.basis.iter().enumerate() {
                let column = simplex.dense_column(var);
                let value: f64 = (0..size).map(|row| y[row] * column[row]).sum();
                prop_assert!((value - unit[position]).abs() <= 1e-8, "e_{unit_position}^T B^-1 B != e_{unit_position}^T at {position}");
            }
        }
    }
}

/// The elimination as it was before the column row lists: every column scan
/// runs over the whole height of the dense copy. The reference of
/// `elimination_with_row_lists_matches_the_full_scans`.
fn full_scan_elimination(mut matrix: Vec<f64>, height: usize, width: usize) -> Elimination {
    let mut reference = Elimination::new(matrix.clone(), height, width);
    while reference.permutation.len() < height {
        reference.collect_candidates();
        if reference.candidates.is_empty() {
            break;
        }
        // The pivot search over every active row, in ascending order.
        let mut best: Option<(usize, usize, usize)> = None;
        for &column in &reference.candidates {
            let largest = (0..height)
                .filter(|&row| reference.row_active[row])
                .map(|row| matrix[row * width + column].abs())
                .fold(0.0f64, f64::max);
            if largest < SINGULARITY_TOLERANCE {
                continue;
            }
            for row in (0..height).filter(|&row| reference.row_active[row]) {
                let value = matrix[row * width + column].abs();
                if value < SINGULARITY_TOLERANCE || value < MARKOWITZ_THRESHOLD * largest {
                    continue;
                }
                let cost = (reference.row_count[row] - 1) * (reference.column_count[column] - 1);
                if best.is_none_or(|(_, _, known)| cost < known) {
                    best = Some((row, column, cost));
                }
            }
        }
        let Some((pivot_row, pivot_column, _)) = best else {
            for &column in &reference.candidates.clone() {
                reference.column_active[column] = false;
                reference.dropped.push(column);
            }
            continue;
        };
        let step = reference.permutation.len();
        reference.permutation.push(pivot_row);
        reference.column_order.push(pivot_column);
        reference.row_step[pivot_row] = step;
        reference.column_step[pivot_column] = step;
        reference.row_active[pivot_row] = false;
        reference.column_active[pivot_column] = false;
        let pivot = matrix[pivot_row * width + pivot_column];
        reference.diagonal.push(pivot);
        let above: Vec<(usize, f64)> = (0..width)
            .filter(|&column| reference.column_active[column])
            .map(|column| (column, matrix[pivot_row * width + column]))
            .filter(|&(_, value)| value != 0.0)
            .collect();
        for &(column, value) in &above {
            reference.upper_entries.push((step, column, value));
            reference.column_count[column] -= 1;
        }
        for row in 0..height {
            if !reference.row_active[row] || matrix[row * width + pivot_column] == 0.0 {
                continue;
            }
            let factor = matrix[row * width + pivot_column] / pivot;
            matrix[row * width + pivot_column] = 0.0;
            reference.row_count[row] -= 1;
            reference.lower_entries.push((row, step, factor));
            for &(column, value) in &above {
                let entry = &mut matrix[row * width + column];
                if *entry == 0.0 {
                    reference.row_count[row] += 1;
                    reference.column_count[column] += 1;
                }
                *entry -= factor * value;
            }
        }
    }
    for column in 0..width {
        if reference.column_active[column] {
            reference.dropped.push(column);
        }
    }
    reference
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 500, ..ProptestConfig::default() })]

    /// The elimination that scans only each column's listed rows makes the
    /// same pivots, in the same order, with the same bits in `L`, `U` and
    /// the diagonal, and drops the same columns as full scans of the dense
    /// copy: on random sparse kernels with fill-in, exact cancellation
    /// (entries of +-1 and +-2) and dependent columns.
    #[test]
    fn elimination_with_row_lists_matches_the_full_scans(
        height in 1usize..=14,
        width in 1usize..=14,
        entries in proptest::collection::vec((0u8..10, -2i32..=2), 196),
        copies in proptest::collection::vec(0usize..14, 3),
    ) {
        let mut matrix: Vec<f64> = (0..height * width)
            .map(|index| {
                let (chance, value) = entries[index];
                if chance < 3 { f64::from(value) } else { 0.0 }
            })
            .collect();
        // A few columns repeated (dependent), as a repaired basis can have.
        for (target, &source) in copies.iter().enumerate() {
            if source < width && target < width && source != target {
                for row in 0..height {
                    matrix[row * width + target] = matrix[row * width + source];
                }
            }
        }
        let mut listed = Elimination::new(matrix.clone(), height, width);
        listed.run();
        let full = full_scan_elimination(matrix, height, width);
        prop_assert_eq!(&listed.permutation, &full.permutation);
        prop_assert_eq!(&listed.column_order, &full.column_order);
        prop_assert_eq!(&listed.dropped, &full.dropped);
        let bits = |values: &[f64]| values.iter().map(|value| value.to_bits()).collect::<Vec<_>>();
        prop_assert_eq!(bits(&listed.diagonal), bits(&full.diagonal));
        let entry_bits = |entries: &[(usize, usize, f64)]| {
            entries.iter().map(|&(a, b, value)| (a, b, value.to_bits())).collect::<Vec<_>>()
        };
        prop_assert_eq!(entry_bits(&listed.lower_entries), entry_bits(&full.lower_entries));
        prop_assert_eq!(entry_bits(&listed.upper_entries), entry_bits(&full.upper_entries));
        prop_assert_eq!(&listed.row_active, &full.row_active);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    /// `ftran_many` gives, bit for bit, what one `ftran` per right-hand side
    /// gives: on the bases (with their eta files) that random LPs reach
    /// after a few iterations, for right-hand sides with zeros (some
    /// entirely zero, so that the per-vector skips are exercised).
    #[test]
    fn ftran_of_several_vectors_equals_one_ftran_each(
        model in random_model_of(4..20, 4..16),
        iterations in 0u64..40,
        vectors in proptest::collection::vec((0u8..4, -4i32..=4), 48),
    ) {
        let mut simplex = DualSimplex::from_model(&model).with_iteration_limit(iterations);
        simplex.solve();
        if simplex.factor.is_none() {
            simplex.refactor();
        }
        prop_assume!(simplex.factor.is_some());
        let rows = simplex.rows.len();
        let rhs: Vec<Vec<f64>> = (0..3)
            .map(|vector| {
                (0..rows)
                    .map(|row| {
                        let (chance, value) = vectors[vector * 16 + row];
                        if chance == 0 || vector == 2 && chance < 3 { 0.0 } else { f64::from(value) }
                    })
                    .collect()
            })
            .collect();
        let together = simplex.ftran_many([&rhs[0], &rhs[1], &rhs[2]]);
        for (vector, result) in together.iter().enumerate() {
            let alone = simplex.ftran(&rhs[vector]);
            let bits = |values: &[f64]| values.iter().map(|value| value.to_bits()).collect::<Vec<_>>();
            prop_assert_eq!(bits(result), bits(&alone), "vector {}", vector);
        }
        let [pair_first, pair_second] = simplex.ftran_many([&rhs[1], &rhs[0]]);
        prop_assert_eq!(&pair_first, &together[1]);
        prop_assert_eq!(&pair_second, &together[0]);
    }
}
