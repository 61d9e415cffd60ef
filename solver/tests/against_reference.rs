//! Property tests: on random small instances of every route kind, the
//! branch-and-cut optimum equals the reference solver's for every strategy
//! combination, and every returned route is legal (visits exactly the
//! selected nodes, meets every demand).

use covertour::exact::{solve_exact, ExactLimits};
use covertour::generate::random_instance;
use covertour::settings::{Backend, Branching, CutPolicy, NodeSelection, Settings};
use covertour::{solve, Instance, Status};
use proptest::prelude::*;

/// Absolute tolerance on objective agreement (the random data are integers
/// times a weight in {0.5, 1, 2}).
const OBJECTIVE_TOLERANCE: f64 = 1e-6;

fn check(instance: &Instance, settings: &Settings) -> Result<(), TestCaseError> {
    let reference = solve_exact(instance, &ExactLimits::default()).expect("small instance");
    let solution = solve(instance, settings).expect("valid settings");
    prop_assert!(
        solution.status == reference.status,
        "status {:?} vs reference {:?} with {:?}",
        solution.status,
        reference.status,
        settings
    );
    if reference.status == Status::Optimal {
        let expected = reference.objective.unwrap();
        let found = solution.objective.unwrap();
        prop_assert!(
            (found - expected).abs() <= OBJECTIVE_TOLERANCE,
            "objective {found} vs reference {expected} with {settings:?}, route {:?} vs {:?}",
            solution.route,
            reference.route
        );
        prop_assert!(instance.check_route(&solution.route).is_ok());
        let mut visited = solution.route.clone();
        visited.sort_unstable();
        prop_assert_eq!(visited, solution.selected.clone());
        prop_assert!(solution.bound <= found + OBJECTIVE_TOLERANCE);
    }
    Ok(())
}

fn strategies() -> Vec<Settings> {
    let mut all = Vec::new();
    for selection in [
        NodeSelection::BestBound,
        NodeSelection::DepthFirst,
        NodeSelection::BestEstimate,
    ] {
        for branching in [
            Branching::MostFractional,
            Branching::Pseudocost,
            Branching::Reliability,
        ] {
            // The enumeration is off so that the branch-and-cut itself is
            // what is compared (it would prove most small instances alone).
            all.push(
                Settings::default()
                    .with_node_selection(selection)
                    .with_branching(branching)
                    .with_enumeration_budget(0),
            );
        }
    }
    all
}

proptest! {
    #![proptest_config(ProptestConfig { cases: covertour::generate::cases_from_env(48), ..ProptestConfig::default() })]

    #[test]
    fn every_node_selection_and_branching_rule_agrees(
        count in 1usize..=9, kind in 0u8..3, seed in any::<u64>()
    ) {
        let instance = random_instance(count, kind, seed);
        for settings in strategies() {
            check(&instance, &settings)?;
        }
    }

    #[test]
    fn cut_policies_and_heuristics_off_agree(
        count in 1usize..=10, kind in 0u8..3, seed in any::<u64>()
    ) {
        let instance = random_instance(count, kind, seed);
        for settings in [
            Settings::default(),
            Settings::default().with_cut_policy(CutPolicy::RootOnly).with_enumeration_budget(0),
            Settings::default().with_fractional_separation(false).with_enumeration_budget(0),
            Settings::default().with_heuristics(false),
            Settings::default().with_heuristics(false).with_branching(Branching::MostFractional)
                .with_node_selection(NodeSelection::DepthFirst),
        ] {
            check(&instance, &settings)?;
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: covertour::generate::cases_from_env(24), ..ProptestConfig::default() })]

    #[test]
    fn microlp_backend_agrees(
        count in 1usize..=9, kind in 0u8..3, seed in any::<u64>()
    ) {
        let instance = random_instance(count, kind, seed);
        for settings in strategies() {
            check(&instance, &settings.with_backend(Backend::Simplex))?;
        }
    }

    #[test]
    fn interior_point_backend_agrees(
        count in 1usize..=8, kind in 0u8..3, seed in any::<u64>()
    ) {
        let instance = random_instance(count, kind, seed);
        for settings in [
            Settings::default().with_backend(Backend::InteriorPoint).with_enumeration_budget(0),
            Settings::default().with_backend(Backend::InteriorPoint).with_heuristics(false)
                .with_branching(Branching::MostFractional),
        ] {
            check(&instance, &settings)?;
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: covertour::generate::cases_from_env(64), ..ProptestConfig::default() })]

    /// The cardinality-bounded enumeration, started from any incumbent
    /// value at or above the optimum, proves the reference optimum (or
    /// finds a route as good) whenever it completes; a tiny budget never
    /// yields a false proof.
    #[test]
    fn enumeration_agrees_from_any_incumbent(
        count in 1usize..=10, kind in 0u8..3, seed in any::<u64>(), slack in 0.0f64..30.0,
        budget in prop_oneof![Just(20u64), Just(5_000_000u64)],
    ) {
        let instance = random_instance(count, kind, seed);
        let reference = solve_exact(&instance, &ExactLimits::default()).expect("small instance");
        let Some(optimum) = reference.objective else { return Ok(()); };
        let incumbent = optimum + slack;
        let tolerance = 1e-9;
        if let Some(found) = covertour::enumerate::enumerate_routes(&instance, incumbent, tolerance, budget) {
            if let Some((route, objective)) = &found.improved {
                prop_assert!(instance.check_route(route).is_ok(), "illegal route {route:?}");
                prop_assert!((instance.objective_of(route) - objective).abs() < 1e-12);
                prop_assert!(*objective >= optimum - OBJECTIVE_TOLERANCE);
            }
            if found.proven {
                let best = found.improved.as_ref().map_or(incumbent, |entry| entry.1);
                prop_assert!(
                    (best - optimum).abs() <= OBJECTIVE_TOLERANCE || (slack <= tolerance && found.improved.is_none()),
                    "proved {best} but the optimum is {optimum} (incumbent {incumbent})"
                );
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: covertour::generate::cases_from_env(48), ..ProptestConfig::default() })]

    #[test]
    fn dual_simplex_backend_agrees_for_every_strategy(
        count in 1usize..=10, kind in 0u8..3, seed in any::<u64>()
    ) {
        let instance = random_instance(count, kind, seed);
        // Two candidate neighbours: most edges are priced in, not loaded.
        let mut all: Vec<Settings> = strategies()
            .into_iter()
            .map(|settings| settings.with_backend(Backend::DualSimplex).with_candidate_neighbours(2))
            .collect();
        all.push(Settings::default().with_enumeration_budget(0).with_backend(Backend::DualSimplex));
        // Rows leave the LP after one slack solve: the pool path everywhere.
        all.push(Settings::default().with_enumeration_budget(0).with_pool_age(1).with_candidate_neighbours(2));
        all.push(Settings::default().with_enumeration_budget(0).with_pool_age(1).with_branching(Branching::MostFractional));
        all.push(Settings::default().with_enumeration_budget(0).with_pool_age(0));
        // Rows leave the root's LP after one slack solve, the tree's after five.
        all.push(Settings::default().with_enumeration_budget(0).with_pool_age(5).with_root_pool_age(1));
        all.push(Settings::default().with_enumeration_budget(0).with_backend(Backend::DualSimplex).with_candidate_neighbours(1));
        all.extend([
            Settings::default().with_enumeration_budget(0).with_cut_policy(CutPolicy::RootOnly),
            Settings::default().with_enumeration_budget(0).with_fractional_separation(false),
            Settings::default().with_enumeration_budget(0).with_heuristics(false),
            Settings::default().with_enumeration_budget(0).with_heuristics(false).with_branching(Branching::MostFractional)
                .with_node_selection(NodeSelection::DepthFirst),
        ].map(|settings| settings.with_backend(Backend::DualSimplex).with_candidate_neighbours(2)));
        for settings in all {
            check(&instance, &settings)?;
        }
    }
}

/// A random generalized TSP: `count` nodes at random integer points split
/// into `clusters` exactly-one clusters (some nodes, for `spare`, in no
/// cluster), a free tour, no mandatory node. These exercise what only the
/// generalized TSP reaches: the closed cluster edges, minimum cuts from
/// every cluster, node-cluster cuts.
fn random_gtsp(count: usize, clusters: usize, spare: bool, seed: u64) -> Instance {
    use covertour::generate::Rng;
    use covertour::model::{Demand, Distances, Node, RouteKind, Target};
    let mut rng = Rng::new(seed);
    let points: Vec<(f64, f64)> = (0..count)
        .map(|_| (rng.below(50) as f64, rng.below(50) as f64))
        .collect();
    let matrix: Vec<Vec<f64>> = points
        .iter()
        .map(|a| {
            points
                .iter()
                .map(|b| ((a.0 - b.0).hypot(a.1 - b.1)).round())
                .collect()
        })
        .collect();
    let mut members: Vec<Vec<(usize, f64)>> = vec![Vec::new(); clusters];
    for node in 0..count {
        // The first `clusters` nodes seed one cluster each.
        let cluster = if node < clusters {
            Some(node)
        } else if spare && rng.below(4) == 0 {
            None
        } else {
            Some(rng.below(clusters))
        };
        if let Some(cluster) = cluster {
            members[cluster].push((node, 0.0));
        }
    }
    let targets = members
        .into_iter()
        .map(|cover| Target {
            demand: Demand::ExactlyOne,
            cover,
        })
        .collect();
    Instance::new(
        "random-gtsp",
        RouteKind::FreeTour,
        (0..count)
            .map(|_| Node::with_cost(rng.below(3) as f64))
            .collect(),
        Distances::Matrix(matrix),
        1.0,
        targets,
    )
    .expect("valid generalized TSP")
}

proptest! {
    #![proptest_config(ProptestConfig { cases: covertour::generate::cases_from_env(64), ..ProptestConfig::default() })]

    #[test]
    fn generalized_tsp_instances_agree(
        count in 4usize..=11, clusters in 3usize..=5, spare in any::<bool>(), seed in any::<u64>()
    ) {
        let instance = random_gtsp(count, clusters.min(count), spare, seed);
        for settings in [
            Settings::default().with_enumeration_budget(0),
            Settings::default().with_enumeration_budget(0).with_candidate_neighbours(2),
            Settings::default().with_enumeration_budget(0).with_cut_policy(CutPolicy::RootOnly),
            Settings::default().with_enumeration_budget(0).with_backend(Backend::Simplex),
        ] {
            check(&instance, &settings)?;
        }
    }
}

/// The root's pool age is the one its cut loop uses: on a shipped
/// generalized TSP whose root runs many cut rounds, rows that leave the
/// root's LP after one slack solve instead of five change the LP path (a
/// different number of LP solves), and the optimum stays the same.
#[test]
fn the_root_pool_age_is_the_root_cut_loop_age() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../instances/reference/gtsplib/21lin105.gtsp");
    let instance = covertour::io::read_instance_file(&path).expect("a shipped instance");
    let settings = Settings::default()
        .with_enumeration_budget(0)
        .with_heuristics(false)
        .with_deterministic(true);
    let five = solve(&instance, &settings).expect("solves");
    let one = solve(&instance, &settings.clone().with_root_pool_age(1)).expect("solves");
    assert_eq!(five.status, Status::Optimal);
    assert_eq!(one.status, Status::Optimal);
    let (five_objective, one_objective) = (five.objective.unwrap(), one.objective.unwrap());
    assert!((five_objective - one_objective).abs() <= 1e-9 * five_objective.abs());
    assert_ne!(
        five.stats.lp_solves, one.stats.lp_solves,
        "the root pool age changed nothing"
    );
}
