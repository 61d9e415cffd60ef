//! The one definition of "covered" ([`covertour::model::COVERAGE_TOLERANCE`])
//! checked against an independent computation in log space, at the edges of
//! floating point: deltas down to `1e-300` and equal to 1, probabilities
//! within `1e-15` of 0 and 1, and the negligible coefficients that the model
//! drops ([`covertour::model::NEGLIGIBLE_COVERAGE`]).

use covertour::model::{
    Demand, Distances, Instance, Node, RouteKind, Target, COVERAGE_TOLERANCE, NEGLIGIBLE_COVERAGE,
};
use proptest::prelude::*;

/// Probabilities at the edges and in between.
const PROBABILITIES: [f64; 12] = [
    0.0,
    1e-300,
    1e-15,
    1e-9,
    1e-3,
    0.3,
    0.5,
    0.7,
    0.999,
    1.0 - 1e-15,
    1.0 - f64::EPSILON / 2.0,
    1.0,
];

/// Deltas at the edges and in between.
const DELTAS: [f64; 10] = [
    1e-300,
    1e-12,
    1e-9,
    0.001000001,
    0.5,
    0.7,
    0.999,
    1.0 - 1e-12,
    1.0 - f64::EPSILON / 2.0,
    1.0,
];

/// `n` nodes on a line, every one optional but the path ends 0 and 1.
fn instance(count: usize, targets: Vec<Target>) -> Result<Instance, covertour::ModelError> {
    let nodes = (0..count)
        .map(|index| Node {
            position: Some((index as f64, 0.0)),
            ..Node::with_cost(1.0)
        })
        .collect();
    Instance::new(
        "edges",
        RouteKind::Path { start: 0, end: 1 },
        nodes,
        Distances::Euclidean,
        1.0,
        targets,
    )
}

/// The normalised coverage the selected nodes of a cover list give against
/// `delta`, computed here independently of the model: `sum_j min(a_j, b) /
/// b` with `a = -ln(1 - p)` and `b = -ln(1 - delta)` (for `delta = 1`, 1 when
/// a selected node has `p = 1`, else 0).
fn independent_coverage(cover: &[(usize, f64)], delta: f64, selected: &[bool]) -> f64 {
    let requirement = -(-delta).ln_1p();
    let mut total = 0.0;
    for &(node, probability) in cover {
        if !selected[node] || probability == 0.0 {
            continue;
        }
        let log = -(-probability).ln_1p();
        total += if log >= requirement {
            1.0
        } else {
            log / requirement
        };
    }
    total
}

#[test]
fn a_tiny_delta_is_never_met_by_nothing() {
    for delta in [1e-300, 1e-12, 1e-9] {
        let target = Target {
            demand: Demand::Probability(delta),
            cover: vec![(2, 0.5)],
        };
        let instance = instance(3, vec![target]).expect("coverable");
        assert!(
            !instance.coverage_satisfied(0, &[true, true, false]),
            "delta {delta}"
        );
        assert!(
            instance.coverage_satisfied(0, &[true, true, true]),
            "delta {delta}"
        );
        let mut route = vec![0, 1];
        assert!(instance.check_route(&route).is_err(), "delta {delta}");
        route.insert(1, 2);
        assert!(instance.check_route(&route).is_ok(), "delta {delta}");
    }
}

#[test]
fn a_delta_just_above_a_probability_is_not_met_by_it() {
    // The case: 0.001 alone misses 0.001000001 by 1e-6 relative,
    // and so does 0.001 with 1e-9 (1 - 0.999 * (1 - 1e-9) = 0.001000000999);
    // 0.001 with 2e-9 meets it.
    let target = Target {
        demand: Demand::Probability(0.001000001),
        cover: vec![(2, 0.001), (3, 1e-9), (4, 0.001000001), (5, 2e-9)],
    };
    let instance = instance(6, vec![target]).expect("coverable");
    let select = |nodes: &[usize]| {
        (0..6)
            .map(|node| node < 2 || nodes.contains(&node))
            .collect::<Vec<_>>()
    };
    assert!(!instance.coverage_satisfied(0, &select(&[2])));
    assert!(!instance.coverage_satisfied(0, &select(&[2, 3])));
    assert!(instance.coverage_satisfied(0, &select(&[2, 5])));
    assert!(instance.coverage_satisfied(0, &select(&[4])));
}

#[test]
fn products_equal_in_exact_arithmetic_are_met() {
    // 1 - 0.5 * 0.6 = 0.7 exactly; the log sums differ in the last bits.
    let target = Target {
        demand: Demand::Probability(0.7),
        cover: vec![(2, 0.5), (3, 0.4)],
    };
    let instance = instance(4, vec![target]).expect("coverable");
    assert!(instance.coverage_satisfied(0, &[true, true, true, true]));
    assert!(!instance.coverage_satisfied(0, &[true, true, true, false]));
}

#[test]
fn a_delta_of_one_needs_a_certain_node() {
    let target = Target {
        demand: Demand::Probability(1.0),
        cover: vec![(2, 1.0 - 1e-15), (3, 1.0), (4, 0.999)],
    };
    let instance = instance(5, vec![target]).expect("coverable");
    assert!(!instance.coverage_satisfied(0, &[true, true, true, false, true]));
    assert!(instance.coverage_satisfied(0, &[true, true, false, true, false]));
    assert_eq!(instance.coverage_terms(0), &[(3, 1.0)]);
}

#[test]
fn coefficients_of_1e15_leave_the_rows() {
    let target = Target {
        demand: Demand::Probability(0.5),
        cover: vec![(2, 1e-15), (3, 0.5), (4, 1e-15)],
    };
    let instance = instance(5, vec![target]).expect("coverable");
    assert_eq!(instance.coverage_terms(0), &[(3, 1.0)]);
    let rows = instance.coverage_rows();
    assert_eq!(rows[0].terms, vec![(3, 1.0)]);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// Every selection that meets a target exactly (independent sum >= 1)
    /// is covered, and every covered selection meets it within the
    /// tolerance; the dropped coefficients total at most
    /// `NEGLIGIBLE_COVERAGE`.
    #[test]
    fn covered_agrees_with_the_log_space_definition(
        delta_index in 0..DELTAS.len(),
        probability_indices in proptest::collection::vec(0..PROBABILITIES.len(), 1..7),
        selection_bits in 0u32..128,
    ) {
        let delta = DELTAS[delta_index];
        let cover: Vec<(usize, f64)> = probability_indices
            .iter()
            .enumerate()
            .map(|(position, &index)| (position + 2, PROBABILITIES[index]))
            .collect();
        let count = cover.len() + 2;
        let all = vec![true; count];
        let target = Target { demand: Demand::Probability(delta), cover: cover.clone() };
        let full = independent_coverage(&cover, delta, &all);
        let built = instance(count, vec![target]);
        // The sandwich the definition promises: what the full row meets
        // exactly is coverable, what it misses by more than the tolerance is
        // not; in between (within the dropped coefficients of the
        // threshold) either answer is allowed.
        if full < 1.0 - COVERAGE_TOLERANCE {
            prop_assert!(built.is_err(), "delta {delta}, cover {cover:?}: full coverage {full}");
            return Ok(());
        }
        if full >= 1.0 {
            prop_assert!(built.is_ok(), "delta {delta}, cover {cover:?}: full coverage {full}");
        }
        let Ok(built) = built else {
            return Ok(());
        };
        let kept: f64 = built.coverage_terms(0).iter().map(|entry| entry.1).sum();
        prop_assert!(full - kept <= NEGLIGIBLE_COVERAGE * (1.0 + 1e-6) + 1e-15,
            "dropped {} of {full}", full - kept);
        let mut selected = vec![false; count];
        selected[0] = true;
        selected[1] = true;
        for position in 0..cover.len() {
            selected[position + 2] = selection_bits & (1 << position) != 0;
        }
        let exact = independent_coverage(&cover, delta, &selected);
        let covered = built.coverage_satisfied(0, &selected);
        if exact >= 1.0 {
            prop_assert!(covered, "delta {delta}, cover {cover:?}, {selected:?}: {exact}");
        }
        if covered {
            prop_assert!(exact >= 1.0 - COVERAGE_TOLERANCE,
                "delta {delta}, cover {cover:?}, {selected:?}: {exact}");
        } else {
            prop_assert!(exact < 1.0, "delta {delta}, cover {cover:?}, {selected:?}: {exact}");
        }
        let nothing = (0..count).map(|node| node < 2).collect::<Vec<bool>>();
        prop_assert!(!built.coverage_satisfied(0, &nothing));
    }
}
