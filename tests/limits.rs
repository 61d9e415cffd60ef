//! Limits are statuses, not wrong answers: a run stopped by a node, time or
//! gap limit returns its best route (if any) with a bound that is still a
//! valid lower bound on the optimum and the matching status, never
//! `Optimal`.

use std::time::Duration;

use covertour::generate::{generate, GeneratedRoute, GeneratorConfig};
use covertour::{solve, Instance, Settings, Status};

/// Absolute slack on comparisons of objectives and bounds.
const TOLERANCE: f64 = 1e-6;

fn instance(seed: u64, route: GeneratedRoute) -> Instance {
    generate(&GeneratorConfig {
        nodes: 28,
        targets: 4,
        density: 0.3,
        route,
        seed,
    })
    .expect("valid configuration")
}

fn routes() -> [GeneratedRoute; 3] {
    [
        GeneratedRoute::Path,
        GeneratedRoute::Tour,
        GeneratedRoute::Free,
    ]
}

/// Checks one limited run against the unlimited optimum; returns whether
/// the limit was hit.
fn check_limited(instance: &Instance, settings: &Settings, expected: Status) -> bool {
    let reference = solve(instance, &Settings::default()).unwrap();
    assert_eq!(reference.status, Status::Optimal, "{}", instance.name());
    let optimum = reference.objective.unwrap();
    let limited = solve(instance, settings).unwrap();
    assert!(
        limited.bound <= optimum + TOLERANCE,
        "{}: bound {} above the optimum {optimum} under {:?}",
        instance.name(),
        limited.bound,
        limited.status
    );
    if let Some(objective) = limited.objective {
        assert!(objective >= optimum - TOLERANCE);
        assert!(instance.check_route(&limited.route).is_ok());
        assert!((instance.objective_of(&limited.route) - objective).abs() <= TOLERANCE);
    }
    match limited.status {
        Status::Optimal => {
            assert!((limited.objective.unwrap() - optimum).abs() <= TOLERANCE);
            false
        }
        status => {
            assert_eq!(status, expected, "{}", instance.name());
            true
        }
    }
}

#[test]
fn a_node_limit_returns_the_incumbent_and_a_valid_bound() {
    let mut hit = 0;
    for seed in 0..12 {
        for route in routes() {
            let settings = Settings::default()
                .with_enumeration_budget(0)
                .with_node_limit(2);
            if check_limited(&instance(seed, route), &settings, Status::NodeLimit) {
                hit += 1;
            }
        }
    }
    assert!(hit >= 3, "the node limit was hit only {hit} times");
}

#[test]
fn a_time_limit_returns_the_incumbent_and_a_valid_bound() {
    let mut hit = 0;
    for seed in 0..6 {
        for route in routes() {
            let settings = Settings::default()
                .with_enumeration_budget(0)
                .with_time_limit(Duration::from_micros(200));
            if check_limited(&instance(seed, route), &settings, Status::TimeLimit) {
                hit += 1;
            }
        }
    }
    assert!(hit >= 3, "the time limit was hit only {hit} times");
}

#[test]
fn a_gap_limit_stops_within_the_gap() {
    let gap = 0.2;
    let mut hit = 0;
    for seed in 0..12 {
        for route in routes() {
            let instance = instance(seed, route);
            let settings = Settings::default()
                .with_enumeration_budget(0)
                .with_gap_limit(gap);
            if check_limited(&instance, &settings, Status::GapLimit) {
                hit += 1;
                let limited = solve(&instance, &settings).unwrap();
                let objective = limited.objective.unwrap();
                assert!(covertour::solution::relative_gap(objective, limited.bound) <= gap + 1e-12);
            }
        }
    }
    assert!(hit >= 1, "the gap limit was never the reason to stop");
}

#[cfg(target_os = "linux")]
#[test]
fn a_memory_limit_returns_the_incumbent_and_a_valid_bound() {
    // One byte: any process is above it, so the search stops at its first
    // check, after the heuristics, with a valid bound.
    let mut hit = 0;
    for seed in 0..4 {
        for route in routes() {
            let settings = Settings::default()
                .with_enumeration_budget(0)
                .with_memory_limit(1);
            if check_limited(&instance(seed, route), &settings, Status::MemoryLimit) {
                hit += 1;
            }
        }
    }
    assert!(hit >= 6, "the memory limit was hit only {hit} times");
}
