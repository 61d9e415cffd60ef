//! Numerical safety: relaxation answers the search cannot trust
//! (`Unreliable`: numerical trouble, iteration limits) are injected through
//! the `Relaxation` trait. The search must never prune on them: whatever it
//! reports as `Optimal` or `Infeasible` agrees with the reference solver, and
//! a bound it reports stays below the optimum.

use covertour::exact::{solve_exact, ExactLimits};
use covertour::generate::{cases_from_env, random_instance};
use covertour::relax::{
    DualSimplexBackend, LpModel, Relaxation, RelaxationOutcome, SimplexBackend,
};
use covertour::{solve_with_relaxation, Settings, Status};
use proptest::prelude::*;

/// Absolute tolerance on objective agreement.
const OBJECTIVE_TOLERANCE: f64 = 1e-6;

/// Delegates to a real backend but answers every `period`-th call (solves
/// and probes counted together) with `Unreliable`.
struct Flaky {
    inner: Box<dyn Relaxation>,
    period: u64,
    calls: u64,
}

impl Flaky {
    fn new(inner: Box<dyn Relaxation>, period: u64) -> Self {
        Flaky {
            inner,
            period,
            calls: 0,
        }
    }

    fn fails_now(&mut self) -> bool {
        self.calls += 1;
        self.calls.is_multiple_of(self.period)
    }
}

impl Relaxation for Flaky {
    fn solve(&mut self, model: &LpModel) -> RelaxationOutcome {
        if self.fails_now() {
            return RelaxationOutcome::Unreliable("injected numerical trouble".into());
        }
        self.inner.solve(model)
    }

    fn probe(&mut self, model: &LpModel, column: usize, value: f64) -> RelaxationOutcome {
        if self.fails_now() {
            return RelaxationOutcome::Unreliable("injected iteration limit".into());
        }
        self.inner.probe(model, column, value)
    }

    fn remove_rows(&mut self, rows: &[usize]) -> bool {
        self.inner.remove_rows(rows)
    }

    fn name(&self) -> &'static str {
        "flaky"
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases_from_env(48), ..ProptestConfig::default() })]

    #[test]
    fn unreliable_answers_never_give_a_wrong_proof(
        count in 1usize..=8, kind in 0u8..3, seed in any::<u64>(),
        period in prop_oneof![Just(1u64), Just(2), Just(3), Just(7)],
        simplex in any::<bool>(),
    ) {
        let instance = random_instance(count, kind, seed);
        let reference = solve_exact(&instance, &ExactLimits::default()).expect("small instance");
        // The enumeration would prove these instances without any LP.
        let settings = Settings::default().with_enumeration_budget(0).with_node_limit(20_000);
        let inner: Box<dyn Relaxation> = if simplex {
            Box::new(SimplexBackend::new())
        } else {
            Box::new(DualSimplexBackend::new())
        };
        let solution = solve_with_relaxation(&instance, &settings, Box::new(Flaky::new(inner, period)))
            .expect("valid settings");
        match solution.status {
            Status::Optimal => {
                prop_assert_eq!(reference.status, Status::Optimal);
                let found = solution.objective.unwrap();
                let expected = reference.objective.unwrap();
                prop_assert!((found - expected).abs() <= OBJECTIVE_TOLERANCE,
                    "period {period}: optimal {found}, reference {expected}");
            }
            Status::Infeasible => prop_assert_eq!(reference.status, Status::Infeasible),
            Status::NodeLimit => {
                if let Some(expected) = reference.objective {
                    prop_assert!(solution.bound <= expected + OBJECTIVE_TOLERANCE);
                    if let Some(found) = solution.objective {
                        prop_assert!(found >= expected - OBJECTIVE_TOLERANCE);
                    }
                }
            }
            other => prop_assert!(false, "unexpected status {other:?}"),
        }
    }
}

/// The injection is not vacuous: over fixed instances, failures are
/// injected, some runs still prove the optimum through them and runs whose
/// every answer is unreliable end at the node limit, not with a proof.
#[test]
fn injected_failures_are_exercised() {
    let mut proved_through_failures = 0;
    let mut stopped_by_limit = 0;
    for seed in 0..40u64 {
        let instance = random_instance(7, (seed % 3) as u8, seed);
        let reference = solve_exact(&instance, &ExactLimits::default()).unwrap();
        if reference.status != Status::Optimal {
            continue;
        }
        let settings = Settings::default()
            .with_enumeration_budget(0)
            .with_node_limit(2_000);
        for period in [1u64, 3] {
            let flaky = Flaky::new(Box::new(DualSimplexBackend::new()), period);
            let solution = solve_with_relaxation(&instance, &settings, Box::new(flaky)).unwrap();
            match solution.status {
                Status::Optimal => {
                    let found = solution.objective.unwrap();
                    assert!((found - reference.objective.unwrap()).abs() <= OBJECTIVE_TOLERANCE);
                    if period == 3 && solution.stats.lp_solves >= 3 {
                        proved_through_failures += 1;
                    }
                }
                Status::NodeLimit => stopped_by_limit += 1,
                other => panic!("seed {seed}, period {period}: status {other:?}"),
            }
        }
    }
    println!("proved through failures: {proved_through_failures}, stopped by the node limit: {stopped_by_limit}");
    assert!(proved_through_failures >= 5, "{proved_through_failures}");
    assert!(stopped_by_limit >= 5, "{stopped_by_limit}");
}
