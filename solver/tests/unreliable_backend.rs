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
use covertour::settings::Backend;
use covertour::{solve_with_relaxation, Settings, Status};
use proptest::prelude::*;
use std::cell::Cell;
use std::rc::Rc;

/// Absolute tolerance on objective agreement.
const OBJECTIVE_TOLERANCE: f64 = 1e-6;

/// Delegates to a real backend but answers every `period`-th call (solves
/// and probes counted together) with `Unreliable`; `injected` counts the
/// answers it spoiled (shared, so that a test can read it after the search
/// consumed the backend).
struct Flaky {
    inner: Box<dyn Relaxation>,
    period: u64,
    calls: u64,
    injected: Rc<Cell<u64>>,
}

impl Flaky {
    fn new(inner: Box<dyn Relaxation>, period: u64) -> Self {
        Flaky {
            inner,
            period,
            calls: 0,
            injected: Rc::new(Cell::new(0)),
        }
    }

    fn fails_now(&mut self) -> bool {
        self.calls += 1;
        let fails = self.calls.is_multiple_of(self.period);
        if fails {
            self.injected.set(self.injected.get() + 1);
        }
        fails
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
        fallback in prop_oneof![Just(0u32), Just(1), Just(3)],
    ) {
        let instance = random_instance(count, kind, seed);
        let reference = solve_exact(&instance, &ExactLimits::default()).expect("small instance");
        // The enumeration would prove these instances without any LP.
        let settings = Settings::default()
            .with_enumeration_budget(0)
            .with_node_limit(20_000)
            .with_unreliable_fallback(fallback);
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
    for seed in 0..80u64 {
        let instance = random_instance(7, (seed % 3) as u8, seed);
        let reference = solve_exact(&instance, &ExactLimits::default()).unwrap();
        if reference.status != Status::Optimal {
            continue;
        }
        // Without fallback: every answer unreliable means no pruning at all.
        let settings = Settings::default()
            .with_enumeration_budget(0)
            .with_node_limit(2_000)
            .with_unreliable_fallback(0);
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

/// Every unreliable answer is counted in the stats, solves and probes
/// apart, and without fallback the counts are exactly the injected ones.
#[test]
fn unreliable_answers_are_counted() {
    let mut solves_spoiled = 0;
    let mut probes_spoiled = 0;
    for seed in 0..20u64 {
        let instance = random_instance(7, (seed % 3) as u8, seed);
        let settings = Settings::default()
            .with_enumeration_budget(0)
            .with_node_limit(2_000)
            .with_unreliable_fallback(0);
        let flaky = Flaky::new(Box::new(DualSimplexBackend::new()), 3);
        let injected = Rc::clone(&flaky.injected);
        let solution = solve_with_relaxation(&instance, &settings, Box::new(flaky)).unwrap();
        let stats = &solution.stats;
        assert_eq!(
            stats.unreliable_solves + stats.unreliable_probes,
            injected.get(),
            "seed {seed}"
        );
        assert!(stats.backend_switches.is_empty());
        solves_spoiled += stats.unreliable_solves.min(1);
        probes_spoiled += stats.unreliable_probes.min(1);
    }
    assert!(
        solves_spoiled >= 3,
        "solves spoiled in {solves_spoiled} runs"
    );
    assert!(
        probes_spoiled >= 3,
        "probes spoiled in {probes_spoiled} runs"
    );
}

/// A backend whose every answer is unreliable is replaced after
/// `unreliable_fallback` answers in a row; the search then proves the
/// reference optimum with the settings' backend and records the switch.
#[test]
fn a_backend_that_keeps_failing_is_replaced() {
    let mut switched = 0;
    for seed in 0..30u64 {
        let instance = random_instance(7, (seed % 3) as u8, seed);
        let reference = solve_exact(&instance, &ExactLimits::default()).unwrap();
        for fallback_backend in [Backend::DualSimplex, Backend::Simplex] {
            let settings = Settings::default()
                .with_enumeration_budget(0)
                .with_node_limit(2_000)
                .with_backend(fallback_backend);
            let flaky = Flaky::new(Box::new(DualSimplexBackend::new()), 1);
            let injected = Rc::clone(&flaky.injected);
            let solution = solve_with_relaxation(&instance, &settings, Box::new(flaky)).unwrap();
            assert_eq!(solution.status, reference.status, "seed {seed}");
            if let Some(expected) = reference.objective {
                let found = solution.objective.unwrap();
                assert!(
                    (found - expected).abs() <= OBJECTIVE_TOLERANCE,
                    "seed {seed}"
                );
            }
            let stats = &solution.stats;
            if stats.lp_solves == 0 {
                continue; // settled before any relaxation
            }
            assert_eq!(stats.backend_switches.len(), 1, "seed {seed}");
            let switch = &stats.backend_switches[0];
            assert_eq!(switch.from, "flaky");
            let expected_name = match fallback_backend {
                Backend::DualSimplex => "dual simplex (own)",
                _ => "simplex (microlp)",
            };
            assert_eq!(switch.to, expected_name);
            // The switch came after exactly the default three failures.
            assert_eq!(injected.get(), 3, "seed {seed}");
            assert_eq!(stats.unreliable_solves + stats.unreliable_probes, 3);
            switched += 1;
        }
    }
    assert!(switched >= 20, "only {switched} switches");
}

/// A backend that answers nothing but `Unreliable`: with the fallback it is
/// replaced once and the proof follows; without, it stays, the search
/// branches without pruning and only the node limit stops it, with a valid
/// bound and no claim of a proof.
#[test]
fn a_broken_backend_is_replaced_or_held_by_the_node_limit() {
    struct Broken;
    impl Relaxation for Broken {
        fn solve(&mut self, _: &LpModel) -> RelaxationOutcome {
            RelaxationOutcome::Unreliable("broken".into())
        }
        fn name(&self) -> &'static str {
            "broken"
        }
    }
    // The fallback builds real backends; only the injected one is broken,
    // so a proof is expected after the first switch. With the fallback
    // off, the broken backend stays and only the node limit stops it.
    let instance = random_instance(7, 0, 4);
    let reference = solve_exact(&instance, &ExactLimits::default()).unwrap();
    let settings = Settings::default()
        .with_enumeration_budget(0)
        .with_node_limit(500);
    let solution = solve_with_relaxation(&instance, &settings, Box::new(Broken)).unwrap();
    assert_eq!(solution.status, reference.status);
    assert_eq!(solution.stats.backend_switches.len(), 1);
    let stuck = solve_with_relaxation(
        &instance,
        &settings.clone().with_unreliable_fallback(0),
        Box::new(Broken),
    )
    .unwrap();
    assert_eq!(stuck.status, Status::NodeLimit);
    assert!(stuck.stats.unreliable_solves >= 1);
    assert!(stuck.bound <= reference.objective.unwrap() + OBJECTIVE_TOLERANCE);
}

/// A backend that reports a limit stops the search with that limit's
/// status: not counted as unreliable, not branched on.
#[test]
fn a_stopped_backend_stops_the_search() {
    struct Stopping;
    impl Relaxation for Stopping {
        fn solve(&mut self, _: &LpModel) -> RelaxationOutcome {
            RelaxationOutcome::Stopped(Status::TimeLimit)
        }
    }
    let instance = random_instance(7, 1, 9);
    let settings = Settings::default().with_enumeration_budget(0);
    let solution = solve_with_relaxation(&instance, &settings, Box::new(Stopping)).unwrap();
    if solution.stats.lp_solves == 0 {
        return; // settled before any relaxation
    }
    assert_eq!(solution.status, Status::TimeLimit);
    assert_eq!(solution.stats.nodes, 1);
    assert_eq!(solution.stats.lp_solves, 1);
    assert_eq!(solution.stats.unreliable_solves, 0);
    assert!(solution.stats.backend_switches.is_empty());
}

/// Statistics written before the unreliability counters existed still
/// read, with the counters at zero and no switches.
#[test]
fn old_statistics_still_read() {
    let mut json = serde_json::to_value(covertour::Stats::default()).unwrap();
    let object = json.as_object_mut().unwrap();
    for field in ["unreliable_solves", "unreliable_probes", "backend_switches"] {
        assert!(object.remove(field).is_some(), "{field} is serialised");
    }
    let stats: covertour::Stats = serde_json::from_value(json).unwrap();
    assert_eq!(stats, covertour::Stats::default());
}
