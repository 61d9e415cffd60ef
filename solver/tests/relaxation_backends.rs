//! The dual simplex backend (all columns, and candidate edges with pricing)
//! against microlp on the relaxations the search builds: the root LP of
//! random instances, a few rounds of subtour cuts, then fixings and probes.
//! The bounds must agree (the dual simplex's bound is a Lagrangian bound
//! over the full model, microlp's its objective).

use covertour::cuts::separate_subtours;
use covertour::formulation::Formulation;
use covertour::generate::random_instance;
use covertour::relax::{
    DualSimplexBackend, LpModel, Relaxation, RelaxationOutcome, SimplexBackend,
};
use proptest::prelude::*;

/// Relative agreement of bounds.
const AGREEMENT: f64 = 1e-6;

fn bound(outcome: &RelaxationOutcome) -> Option<f64> {
    match outcome {
        RelaxationOutcome::Optimal { bound, .. } => Some(*bound),
        RelaxationOutcome::Infeasible => Some(f64::INFINITY),
        RelaxationOutcome::Unreliable(_) | RelaxationOutcome::Stopped(_) => None,
    }
}

fn agree(
    reference: &RelaxationOutcome,
    tested: &RelaxationOutcome,
    what: &str,
) -> Result<(), TestCaseError> {
    let (Some(expected), Some(found)) = (bound(reference), bound(tested)) else {
        return Ok(());
    };
    if expected.is_infinite() || found.is_infinite() {
        prop_assert_eq!(expected, found, "{}: feasibility differs", what);
        return Ok(());
    }
    prop_assert!(
        (expected - found).abs() <= AGREEMENT * expected.abs().max(1.0),
        "{what}: microlp {expected} vs dual simplex {found}"
    );
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: covertour::generate::cases_from_env(40), ..ProptestConfig::default() })]

    #[test]
    fn dual_simplex_bounds_equal_microlp_through_cuts_fixings_and_probes(
        count in 6usize..=24, kind in 0u8..3, seed in any::<u64>(), neighbours in 1usize..4,
    ) {
        let instance = random_instance(count, kind, seed);
        let formulation = Formulation::new(&instance);
        let mut model: LpModel = formulation.model.clone();
        let mut reference = SimplexBackend::new();
        let mut tested: Vec<DualSimplexBackend> = vec![DualSimplexBackend::new()];
        if let Some(candidates) = formulation.candidate_columns(neighbours) {
            tested.push(DualSimplexBackend::with_candidates(candidates));
        }
        for round in 0..6 {
            let expected = reference.solve(&model);
            for backend in &mut tested {
                agree(&expected, &backend.solve(&model), &format!("round {round}"))?;
            }
            let RelaxationOutcome::Optimal { values, .. } = expected else {
                break;
            };
            let cuts = separate_subtours(&formulation, &values, true, 20);
            if cuts.is_empty() {
                // Fix the most fractional column to each side, probe, release.
                let Some(column) = (0..model.column_count())
                    .filter(|&column| model.lower[column] < model.upper[column])
                    .max_by(|&a, &b| {
                        let distance = |value: f64| (value - 0.5).abs();
                        distance(values[b]).total_cmp(&distance(values[a]))
                    })
                else {
                    break;
                };
                for value in [0.0, 1.0] {
                    let expected = reference.probe(&model, column, value);
                    for backend in &mut tested {
                        agree(&expected, &backend.probe(&model, column, value), "probe")?;
                    }
                }
                model.lower[column] = 1.0;
                model.upper[column] = 1.0;
                continue;
            }
            model.rows.extend(cuts.into_iter().map(|(_, row, _)| row));
        }
    }
}
