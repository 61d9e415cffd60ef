//! Lazy distances ([`Distances::Lazy`]) change what is computed, never an
//! answer: the same instance with its full matrix and behind an oracle gives
//! the same status, objective, bound, route and search counts, bit for bit,
//! whatever the oracle's lower bounds (as long as they are lower bounds). An
//! oracle that breaks its contract is reported, not trusted.

use std::path::Path;
use std::sync::Arc;

use covertour::generate::{random_instance, Rng};
use covertour::io::read_instance_file;
use covertour::model::{DistanceOracle, Distances};
use covertour::settings::Settings;
use covertour::{Instance, SolveError, Solver};
use proptest::prelude::*;

/// A matrix behind an oracle, with lower bounds that are each entry times a
/// factor in `[0, 1]` (per pair, fixed), or one that lies on purpose.
#[derive(Debug)]
struct MatrixOracle {
    matrix: Vec<Vec<f64>>,
    /// Per pair `(from, to)`, `from < to`: the lower bound's share of the
    /// distance.
    shares: Vec<Vec<f64>>,
    /// Added to every distance the oracle gives (0 for an honest one).
    lie: f64,
}

impl DistanceOracle for MatrixOracle {
    fn distance(&self, from: usize, to: usize) -> f64 {
        self.matrix[from][to] + self.lie
    }

    fn largest_distance(&self) -> f64 {
        self.matrix.iter().flatten().copied().fold(0.0, f64::max)
    }

    fn lower_bound(&self, from: usize, to: usize) -> f64 {
        self.matrix[from][to] * self.shares[from][to]
    }
}

/// `instance` with its distances behind a [`MatrixOracle`]: lower bounds
/// drawn from `seed` (`exact` makes every bound the distance itself).
fn lazy_copy(instance: &Instance, seed: u64, exact: bool, lie: f64) -> Instance {
    let matrix = instance.distance_matrix();
    let mut rng = Rng::new(seed);
    let count = matrix.len();
    let shares = (0..count)
        .map(|_| {
            (0..count)
                .map(|_| {
                    if exact {
                        1.0
                    } else {
                        rng.below(11) as f64 / 10.0
                    }
                })
                .collect()
        })
        .collect();
    let oracle = MatrixOracle {
        matrix,
        shares,
        lie,
    };
    Instance::new(
        instance.name(),
        instance.route(),
        instance.nodes().to_vec(),
        Distances::Lazy(Arc::new(oracle)),
        instance.travel_weight(),
        instance.targets().to_vec(),
    )
    .expect("the copy of a valid instance is valid")
}

/// Solves both and compares everything a search decides.
fn same_answers(
    dense: &Instance,
    lazy: &Instance,
    settings: &Settings,
) -> Result<(), TestCaseError> {
    let first = Solver::new(dense, settings.clone())
        .solve()
        .expect("solves");
    let second = Solver::new(lazy, settings.clone()).solve().expect("solves");
    prop_assert_eq!(first.status, second.status);
    prop_assert_eq!(
        first.objective.map(f64::to_bits),
        second.objective.map(f64::to_bits)
    );
    prop_assert_eq!(first.bound.to_bits(), second.bound.to_bits());
    prop_assert_eq!(&first.route, &second.route);
    prop_assert_eq!(first.stats.nodes, second.stats.nodes);
    prop_assert_eq!(first.stats.lp_solves, second.stats.lp_solves);
    prop_assert_eq!(
        first.stats.enumerated_subsets,
        second.stats.enumerated_subsets
    );
    let (computed, pairs) = lazy.computed_distances().expect("a lazy instance");
    let count = lazy.node_count();
    prop_assert_eq!(pairs, count * (count - 1) / 2);
    prop_assert!(computed <= pairs);
    Ok(())
}

/// Deterministic settings: the enumeration's probe ends by its work budget
/// alone, so that a loaded machine cannot give the two runs different paths
/// (with its 20 ms limit one run's probe may prove and the other's not).
fn settings_under_test() -> Vec<Settings> {
    let settings = Settings::default().with_deterministic(true);
    vec![settings.clone(), settings.with_enumeration_budget(0)]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(covertour::generate::cases_from_env(64)))]

    #[test]
    fn lazy_instances_give_the_answers_of_their_matrix(
        count in 3usize..11,
        kind in 0u8..3,
        seed in any::<u64>(),
        exact_bounds in any::<bool>(),
    ) {
        let dense = random_instance(count, kind, seed);
        let lazy = lazy_copy(&dense, seed ^ 0x5eed, exact_bounds, 0.0);
        for settings in settings_under_test() {
            same_answers(&dense, &lazy, &settings)?;
        }
        prop_assert!(lazy.distance_violation().is_none());
    }
}

/// The RHTP-shaped reference instances (paths through hundreds of regions,
/// where the enumeration's bounds and the heuristics do the work) give the
/// same answers lazily, and with exact bounds they skip pairs.
#[test]
fn rhtp_reference_instances_give_the_same_answers_lazily() {
    let directory = Path::new(env!("CARGO_MANIFEST_DIR")).join("../instances/reference/rhtp");
    let mut checked = 0;
    for entry in std::fs::read_dir(&directory).expect("the reference instances") {
        let path = entry.expect("an entry").path();
        if path.extension().and_then(|extension| extension.to_str()) != Some("json") {
            continue;
        }
        let dense = read_instance_file(&path).expect("a valid instance");
        let lazy = lazy_copy(&dense, 7, true, 0.0);
        let settings = Settings::default().with_deterministic(true);
        same_answers(&dense, &lazy, &settings).expect("the same answers");
        let (computed, pairs) = lazy.computed_distances().expect("lazy");
        assert!(
            computed < pairs || pairs < 400,
            "{}: every pair computed ({computed} of {pairs})",
            path.display()
        );
        checked += 1;
    }
    assert!(checked >= 5, "only {checked} reference instances found");
}

/// An oracle whose values exceed the largest distance it promised is
/// reported as an error instead of an answer.
#[test]
fn an_oracle_breaking_its_contract_is_reported() {
    let dense = random_instance(6, 0, 11);
    let lying = lazy_copy(&dense, 3, false, 1e6);
    match Solver::new(&lying, Settings::default()).solve() {
        Err(SolveError::InvalidDistance(error)) => {
            assert!(error.to_string().contains("distance oracle"), "{error}");
        }
        other => panic!("expected an oracle error, got {other:?}"),
    }
}

/// Writing a lazy instance writes its full matrix, which reads back as the
/// same instance.
#[test]
fn a_lazy_instance_is_written_as_its_matrix() {
    let dense = random_instance(7, 1, 5);
    let lazy = lazy_copy(&dense, 1, false, 0.0);
    let text = covertour::io::json::to_json_string(&lazy);
    let back = covertour::io::json::read_json_str(&text, "lazy.json").expect("reads back");
    assert_eq!(back.distance_matrix(), dense.distance_matrix());
}
