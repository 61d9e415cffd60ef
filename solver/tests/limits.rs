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

/// Seconds a limited run may take beyond its limit in these tests: far more
/// than the 10 % + 50 ms the search aims at, so that a loaded machine does
/// not fail them, and far less than the unlimited runs take.
const GENEROUS_OVERSHOOT: f64 = 2.0;

/// A time limit of `seconds` on `instance`: the run must return within
/// [`GENEROUS_OVERSHOOT`] of it with a limit status (or a proof), and a
/// bound no larger than its objective. Returns the solution and the
/// measured wall time.
fn time_limited(
    instance: &Instance,
    settings: Settings,
    seconds: f64,
) -> (covertour::Solution, f64) {
    let clock = std::time::Instant::now();
    let solution = solve(
        instance,
        &settings.with_time_limit(Duration::from_secs_f64(seconds)),
    )
    .unwrap();
    let wall = clock.elapsed().as_secs_f64();
    println!(
        "{}: {:?} after {wall:.3} s under a {seconds} s limit (bound {}, objective {:?})",
        instance.name(),
        solution.status,
        solution.bound,
        solution.objective
    );
    assert!(
        wall <= seconds + GENEROUS_OVERSHOOT,
        "{}: {wall:.3} s under a {seconds} s limit",
        instance.name()
    );
    if let Some(objective) = solution.objective {
        assert!(solution.bound <= objective + TOLERANCE);
        assert!(instance.check_route(&solution.route).is_ok());
    }
    (solution, wall)
}

/// An RHTP-shaped instance: a path along a 10 x 1 strip through 300 stops
/// of cost 1 (travel weight 0.01), and two targets that each need four of
/// the stops within 2 of them (p = 0.5, delta = 0.9). A good route has
/// eight stops, so the cardinality-bounded enumeration applies; with an
/// unbounded work budget it runs far longer than the limits tested (it
/// visits some 200,000 subsets in 0.1 s and has billions to visit).
fn many_optional_nodes() -> Instance {
    use covertour::generate::Rng;
    use covertour::model::{Demand, Distances, Node, RouteKind, Target};
    /// Random bits to a number in [0, 1).
    fn unit(rng: &mut Rng) -> f64 {
        (rng.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    let stops = 300;
    let mut rng = Rng::new(7);
    let mut nodes = vec![Node {
        position: Some((0.0, 0.0)),
        ..Node::with_cost(0.0)
    }];
    for _ in 0..stops {
        let position = (10.0 * unit(&mut rng), unit(&mut rng));
        nodes.push(Node {
            position: Some(position),
            ..Node::with_cost(1.0)
        });
    }
    nodes.push(Node {
        position: Some((10.0, 0.0)),
        ..Node::with_cost(0.0)
    });
    let targets = [2.5, 7.5]
        .into_iter()
        .map(|centre| {
            let cover = (1..=stops)
                .filter(|&stop| (nodes[stop].position.unwrap().0 - centre).abs() < 2.0)
                .map(|stop| (stop, 0.5))
                .collect();
            Target {
                demand: Demand::Probability(0.9),
                cover,
            }
        })
        .collect();
    Instance::new(
        "many-optional-nodes",
        RouteKind::Path {
            start: 0,
            end: stops + 1,
        },
        nodes,
        Distances::Euclidean,
        0.01,
        targets,
    )
    .unwrap()
}

#[test]
fn a_time_limit_stops_the_enumeration() {
    let instance = many_optional_nodes();
    let settings = Settings::default().with_enumeration_budget(u64::MAX);
    let (solution, _) = time_limited(&instance, settings, 0.2);
    // The enumeration would run for far longer than the limit; a proof
    // within it would be a surprise, but not a wrong answer.
    if solution.status != Status::Optimal {
        assert_eq!(solution.status, Status::TimeLimit);
        assert_eq!(solution.stats.nodes, 0, "no branch-and-cut after a stop");
        assert!(
            solution.bound.is_finite(),
            "the levels completed give a bound"
        );
        assert!(
            solution.objective.is_some(),
            "the heuristic incumbent is kept"
        );
    }
}

#[test]
fn a_time_limit_stops_the_root_of_a_large_instance() {
    // 600 nodes: about 180,000 edge columns; the root alone takes far
    // longer than the limit.
    let instance = generate(&GeneratorConfig {
        nodes: 600,
        targets: 10,
        density: 0.3,
        route: GeneratedRoute::Free,
        seed: 5,
    })
    .unwrap();
    for settings in [
        Settings::default().with_enumeration_budget(0),
        Settings::default()
            .with_enumeration_budget(0)
            .with_heuristics(false),
    ] {
        let (solution, _) = time_limited(&instance, settings, 0.2);
        assert_eq!(solution.status, Status::TimeLimit);
        assert!(solution.stats.nodes <= 1);
    }
}

#[test]
fn a_node_limit_of_one_processes_the_root() {
    // The default settings prove these small instances at the root or
    // soon after; with one node allowed the root's LP and cuts run, and the
    // bound is the root's.
    let mut proved_at_the_root = 0;
    for seed in 0..12 {
        for route in routes() {
            let instance = instance(seed, route);
            let settings = Settings::default()
                .with_enumeration_budget(0)
                .with_node_limit(1);
            let limited = solve(&instance, &settings).unwrap();
            assert_eq!(limited.stats.nodes, 1, "{}", instance.name());
            assert!(limited.stats.lp_solves >= 1, "{}", instance.name());
            assert!(limited.bound.is_finite(), "{}", instance.name());
            check_limited(&instance, &settings, Status::NodeLimit);
            if limited.status == Status::Optimal {
                proved_at_the_root += 1;
            }
        }
    }
    assert!(proved_at_the_root >= 1, "no root proof among the instances");
}

#[test]
fn a_node_limit_of_n_processes_n_nodes() {
    for seed in 0..6 {
        for route in routes() {
            let instance = instance(seed, route);
            let unlimited =
                solve(&instance, &Settings::default().with_enumeration_budget(0)).unwrap();
            for limit in [2, 5] {
                let settings = Settings::default()
                    .with_enumeration_budget(0)
                    .with_node_limit(limit);
                let limited = solve(&instance, &settings).unwrap();
                assert_eq!(
                    limited.stats.nodes,
                    unlimited.stats.nodes.min(limit),
                    "{} with a limit of {limit}",
                    instance.name()
                );
            }
        }
    }
}

#[cfg(target_os = "linux")]
#[test]
fn a_formulation_larger_than_the_memory_limit_is_not_built() {
    // 1,500 nodes: about 1.1 million columns, estimated at hundreds of MB.
    let instance = generate(&GeneratorConfig {
        nodes: 1500,
        targets: 5,
        density: 0.2,
        route: GeneratedRoute::Path,
        seed: 2,
    })
    .unwrap();
    let estimate =
        covertour::search::formulation_bytes(1500, covertour::settings::Backend::DualSimplex);
    assert!(estimate > 200 << 20, "estimate {estimate}");
    let resident = covertour::limits::resident_memory().unwrap();
    // Room for the heuristics, not for the formulation.
    let settings = Settings::default()
        .with_enumeration_budget(0)
        .with_memory_limit(resident + (64 << 20));
    let clock = std::time::Instant::now();
    let solution = solve(&instance, &settings).unwrap();
    assert_eq!(solution.status, Status::MemoryLimit);
    assert_eq!(solution.stats.nodes, 0);
    assert_eq!(solution.stats.lp_solves, 0);
    assert!(
        solution.objective.is_some(),
        "the heuristic incumbent is kept"
    );
    assert!(clock.elapsed().as_secs_f64() < 5.0);
}

/// An interrupt raised while the enumeration runs stops it with status
/// `Interrupted` (the enumeration looks at the flag as it looks at the
/// clock), keeping the incumbent.
#[test]
fn an_interrupt_stops_the_enumeration() {
    let instance = many_optional_nodes();
    let interrupt = covertour::settings::Interrupt::new();
    let settings = Settings::default()
        .with_enumeration_budget(u64::MAX)
        .with_interrupt(interrupt.clone());
    let raiser = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(100));
        interrupt.raise();
    });
    let clock = std::time::Instant::now();
    let solution = solve(&instance, &settings).unwrap();
    raiser.join().unwrap();
    assert!(clock.elapsed().as_secs_f64() < 0.1 + GENEROUS_OVERSHOOT);
    assert_eq!(solution.status, Status::Interrupted);
    assert_eq!(solution.stats.nodes, 0);
    assert!(solution.objective.is_some());
    assert!(solution.bound <= solution.objective.unwrap() + TOLERANCE);
}
