//! The cardinality-bounded enumeration on instances shaped like RHTP plans
//! (many candidate stops, a few targets each needing two or three of them,
//! set-like distances that break the triangle inequality): whatever it
//! proves agrees with branch-and-cut without it, and on the smallest ones
//! with the reference solver, also when its first budget is far too small
//! and the search retries it. The test also checks that the enumeration
//! actually proves these instances (it is not vacuous).

use covertour::enumerate::enumerate_routes;
use covertour::exact::{solve_exact, ExactLimits};
use covertour::generate::Rng;
use covertour::model::{Demand, Distances, Node, RouteKind, Target};
use covertour::{solve, Instance, Settings, Status};

/// Relative tolerance on objective agreement.
const AGREEMENT: f64 = 1e-7;

/// An RHTP-shaped instance: `count` stops of cost 1 scattered over a 2 x 1
/// strip, a path from the left end to the right end, `targets` targets in
/// the strip, each covered by the stops within 0.8 with a probability
/// falling with distance (every fifth instance is a tour from the left
/// end instead). Stops stand for regions of radius up to 0.15, and
/// their distances are those of the regions (`max(0, |p - q| - r_p - r_q)`),
/// which break the triangle inequality.
fn rhtp_like(count: usize, targets: usize, seed: u64) -> Instance {
    let mut rng = Rng::new(seed);
    let mut uniform = |scale: f64| (rng.next() >> 11) as f64 / (1u64 << 53) as f64 * scale;
    let mut points = vec![(0.0, 0.5, 0.0)];
    for _ in 0..count {
        points.push((uniform(2.0), uniform(1.0), uniform(0.15)));
    }
    points.push((2.0, 0.5, 0.0));
    let total = points.len();
    let distance = |a: usize, b: usize| {
        let (ax, ay, ar) = points[a];
        let (bx, by, br) = points[b];
        (((ax - bx).powi(2) + (ay - by).powi(2)).sqrt() - ar - br).max(0.0)
    };
    let rows: Vec<Vec<f64>> = (0..total)
        .map(|a| (0..total).map(|b| distance(a, b)).collect())
        .collect();
    let nodes: Vec<Node> = (0..total)
        .map(|index| Node {
            cost: if index == 0 || index == total - 1 {
                0.0
            } else {
                1.0
            },
            position: None,
            label: None,
            mandatory: false,
        })
        .collect();
    let mut list = Vec::new();
    for _ in 0..targets {
        let (x, y) = (0.2 + uniform(1.6), uniform(1.0));
        let mut cover = Vec::new();
        for (index, &(px, py, _)) in points.iter().enumerate().take(total - 1).skip(1) {
            let reach = ((px - x).powi(2) + (py - y).powi(2)).sqrt();
            if reach < 0.8 {
                cover.push((index, 0.9 * (1.0 - reach / 0.8) + 0.05 * uniform(1.0)));
            }
        }
        let best_two: f64 = {
            let mut sorted: Vec<f64> = cover.iter().map(|entry| entry.1).collect();
            sorted.sort_by(|a, b| b.total_cmp(a));
            1.0 - sorted.iter().take(3).map(|p| 1.0 - p).product::<f64>()
        };
        if cover.is_empty() || best_two < 0.3 {
            continue;
        }
        list.push(Target {
            demand: Demand::Probability(best_two.min(0.7 + uniform(0.25)) * 0.999),
            cover,
        });
    }
    Instance::new(
        "rhtp-like",
        // Every fifth instance is a tour through the depot (node 0).
        if seed % 5 == 4 {
            RouteKind::DepotTour { depot: 0 }
        } else {
            RouteKind::Path {
                start: 0,
                end: total - 1,
            }
        },
        nodes,
        Distances::Matrix(rows),
        0.5 + uniform(1.0),
        list,
    )
    .expect("a valid instance")
}

#[test]
fn enumeration_proofs_agree_with_branch_and_cut_and_the_reference() {
    let mut enumeration_proofs = 0;
    let mut reference_checks = 0;
    let mut restarted_proofs = 0;
    let mut retries = 0;
    for seed in 0..60u64 {
        let count = if seed % 3 == 0 {
            8
        } else {
            20 + (seed % 4) as usize * 5
        };
        let instance = rhtp_like(count, 3 + (seed % 6) as usize, seed);
        let with = solve(&instance, &Settings::default()).unwrap();
        let without = solve(&instance, &Settings::default().with_enumeration_budget(0)).unwrap();
        // A budget far too small: the enumeration is retried during the
        // tree search with growing budgets, and the search ends optimal.
        let retried = solve(&instance, &Settings::default().with_enumeration_budget(40)).unwrap();
        assert_eq!(retried.status, Status::Optimal, "seed {seed}");
        let objective = retried.objective.unwrap();
        assert!(
            (objective - without.objective.unwrap()).abs() <= AGREEMENT * objective.abs().max(1.0)
        );
        if retried.stats.enumerated_subsets > with.stats.enumerated_subsets
            && retried.stats.nodes > 0
        {
            retries += 1;
        }
        assert_eq!(with.status, Status::Optimal, "seed {seed}");
        assert_eq!(without.status, Status::Optimal, "seed {seed}");
        let (a, b) = (with.objective.unwrap(), without.objective.unwrap());
        assert!(
            (a - b).abs() <= AGREEMENT * a.abs().max(1.0),
            "seed {seed}: {a} with the enumeration, {b} without"
        );
        assert!(instance.check_route(&with.route).is_ok());
        assert!((instance.objective_of(&with.route) - a).abs() <= 1e-12 * a.abs().max(1.0));
        if with.stats.nodes == 0 && with.stats.enumerated_subsets > 0 {
            enumeration_proofs += 1;
        }
        // From an incumbent above the optimum, a finished enumeration finds
        // the optimum itself.
        if let Some(found) = enumerate_routes(&instance, a + 0.5, 1e-9, 100_000_000) {
            if found.proven {
                let (_, best) = found.improved.expect("a better route exists");
                assert!(
                    (best - a).abs() <= AGREEMENT * a.abs().max(1.0),
                    "seed {seed}: {best} vs {a}"
                );
                restarted_proofs += 1;
            }
        }
        if count <= 8 {
            let reference = solve_exact(&instance, &ExactLimits::default()).unwrap();
            let expected = reference.objective.unwrap();
            assert!(
                (a - expected).abs() <= AGREEMENT * expected.abs().max(1.0),
                "seed {seed}"
            );
            reference_checks += 1;
        }
    }
    assert!(
        enumeration_proofs >= 20,
        "only {enumeration_proofs} proofs by enumeration"
    );
    assert!(reference_checks >= 15);
    assert!(
        restarted_proofs >= 20,
        "only {restarted_proofs} restarted proofs"
    );
    eprintln!("{enumeration_proofs} proofs by enumeration, {restarted_proofs} restarted, {retries} retried, {reference_checks} reference checks");
}
