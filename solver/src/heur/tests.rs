use proptest::prelude::*;

use super::*;
use crate::exact::{solve_exact, ExactLimits};
use crate::limits::StopCheck;
use crate::model::{Demand, Distances, Instance, Node, RouteKind, Target};
use crate::test_support::{instance_strategy, Rng};
use crate::Status;

/// A random sequence through all nodes that respects the route's fixed ends.
fn shuffled_route(instance: &Instance, seed: u64) -> Vec<usize> {
    let mut rng = Rng::new(seed);
    let count = instance.node_count();
    let mut route: Vec<usize> = (0..count).collect();
    for index in (1..count).rev() {
        route.swap(index, rng.below(index + 1));
    }
    let place = |route: &mut Vec<usize>, node: usize, at: usize| {
        let from = route.iter().position(|&entry| entry == node).unwrap();
        route.swap(from, at);
    };
    match instance.route() {
        RouteKind::Path { start, end } => {
            place(&mut route, start, 0);
            place(&mut route, end, count - 1);
        }
        RouteKind::DepotTour { depot } => place(&mut route, depot, 0),
        RouteKind::FreeTour => {}
    }
    route
}

fn sorted(route: &[usize]) -> Vec<usize> {
    let mut nodes = route.to_vec();
    nodes.sort_unstable();
    nodes
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn improve_route_keeps_nodes_and_never_lengthens(
        instance in instance_strategy(1, 14),
        seed in any::<u64>(),
    ) {
        let mut route = shuffled_route(&instance, seed);
        let before = instance.route_travel(&route);
        let nodes = sorted(&route);
        improve_route(&instance, &mut route);
        prop_assert_eq!(sorted(&route), nodes);
        prop_assert!(instance.route_travel(&route) <= before + 1e-9);
        match instance.route() {
            RouteKind::Path { start, end } => {
                prop_assert_eq!(route[0], start);
                prop_assert_eq!(*route.last().unwrap(), end);
            }
            RouteKind::DepotTour { depot } => prop_assert_eq!(route[0], depot),
            RouteKind::FreeTour => {}
        }
    }

    #[test]
    fn heuristics_return_valid_routes(
        instance in instance_strategy(1, 14),
        seed in any::<u64>(),
    ) {
        let everything: Vec<usize> = (0..instance.node_count()).collect();
        let through = route_through(&instance, &everything);
        prop_assert_eq!(sorted(&through), everything.clone());
        if let Some(route) = greedy_cover(&instance) {
            prop_assert_eq!(instance.check_route(&route), Ok(()));
            let value = instance.objective_of(&route);
            let improved = local_search(&instance, route);
            prop_assert_eq!(instance.check_route(&improved), Ok(()));
            prop_assert!(instance.objective_of(&improved) <= value + 1e-9);
        }
        let mut rng = Rng::new(seed);
        let phi: Vec<f64> = (0..instance.node_count()).map(|_| rng.below(5) as f64 / 4.0).collect();
        if let Some(route) = round_relaxation(&instance, &phi) {
            prop_assert_eq!(instance.check_route(&route), Ok(()));
            let improved = local_search(&instance, route);
            prop_assert_eq!(instance.check_route(&improved), Ok(()));
        }
    }

    #[test]
    fn heuristics_never_beat_the_optimum(instance in instance_strategy(1, 9)) {
        let exact = solve_exact(&instance, &ExactLimits::default()).unwrap();
        let greedy = greedy_cover(&instance);
        let Some(optimum) = exact.objective else {
            prop_assert_eq!(exact.status, Status::Infeasible);
            prop_assert!(greedy.is_none());
            return Ok(());
        };
        // Routing the optimal selection is valid and no better than optimal.
        let through = route_through(&instance, &exact.selected);
        prop_assert_eq!(instance.check_route(&through), Ok(()));
        prop_assert!(instance.objective_of(&through) >= optimum - 1e-9);
        // Rounding the optimum itself gives a valid route.
        let mut phi = vec![0.0; instance.node_count()];
        for &node in &exact.selected {
            phi[node] = 1.0;
        }
        if let Some(route) = round_relaxation(&instance, &phi) {
            prop_assert_eq!(instance.check_route(&route), Ok(()));
            prop_assert!(instance.objective_of(&route) >= optimum - 1e-9);
        }
        if let Some(route) = greedy {
            let value = instance.objective_of(&route);
            prop_assert!(value >= optimum - 1e-9, "greedy {} below optimum {}", value, optimum);
            let improved = local_search(&instance, route);
            prop_assert!(instance.objective_of(&improved) >= optimum - 1e-9);
        }
    }
}

fn euclidean(route: RouteKind, points: &[(f64, f64)], targets: Vec<Target>) -> Instance {
    let nodes = points
        .iter()
        .map(|&position| Node {
            position: Some(position),
            ..Node::with_cost(0.0)
        })
        .collect();
    Instance::new("hand", route, nodes, Distances::Euclidean, 1.0, targets).unwrap()
}

fn cluster(members: &[usize]) -> Target {
    Target {
        demand: Demand::ExactlyOne,
        cover: members.iter().map(|&node| (node, 0.0)).collect(),
    }
}

#[test]
fn two_opt_uncrosses_a_square() {
    let square = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0), (0.5, -1.0)];
    let targets = (0..5).map(|node| cluster(&[node])).collect();
    let instance = euclidean(RouteKind::DepotTour { depot: 0 }, &square, targets);
    // 0 -> 4 -> 1 -> 3 -> 2 -> 0 crosses itself twice.
    let mut route = vec![0, 4, 1, 3, 2];
    let before = instance.route_travel(&route);
    improve_route(&instance, &mut route);
    let expected = 3.0 + 2.0 * (1.25f64).sqrt();
    assert!(before > expected + 0.5);
    assert!(
        (instance.route_travel(&route) - expected).abs() < 1e-9,
        "{route:?}"
    );
    assert_eq!(route[0], 0);
}

#[test]
fn two_opt_alone_fixes_a_crossing_path() {
    let points = [
        (0.0, 0.0),
        (1.0, 1.0),
        (1.0, 0.0),
        (2.0, 1.0),
        (2.0, 0.0),
        (3.0, 0.0),
    ];
    let targets = (0..6).map(|node| cluster(&[node])).collect();
    let instance = euclidean(RouteKind::Path { start: 0, end: 5 }, &points, targets);
    let mut route = vec![0, 1, 4, 3, 2, 5];
    improve_route(&instance, &mut route);
    assert_eq!(instance.check_route(&route), Ok(()));
    assert!(instance.route_travel(&route) < 5.5, "{route:?}");
}

#[test]
fn swap_finds_the_better_cluster_member() {
    // Clusters {0}, {1}, {2, 3}: member 3 lies almost on the way.
    let points = [(0.0, 0.0), (10.0, 0.0), (5.0, 8.0), (5.0, 1.0)];
    let targets = vec![cluster(&[0]), cluster(&[1]), cluster(&[2, 3])];
    let instance = euclidean(RouteKind::FreeTour, &points, targets);
    let start = vec![0, 2, 1];
    assert_eq!(instance.check_route(&start), Ok(()));
    let better = local_search(&instance, start.clone());
    assert_eq!(instance.check_route(&better), Ok(()));
    assert!(better.contains(&3) && !better.contains(&2), "{better:?}");
    assert!(instance.objective_of(&better) < instance.objective_of(&start));
    let optimum = solve_exact(&instance, &ExactLimits::default()).unwrap();
    assert!((instance.objective_of(&better) - optimum.objective.unwrap()).abs() < 1e-9);
}

#[test]
fn greedy_picks_one_member_per_cluster_and_covers() {
    let points = [(0.0, 0.0), (4.0, 0.0), (4.0, 3.0), (0.0, 3.0), (2.0, 1.0)];
    let targets = vec![
        cluster(&[1, 2]),
        Target {
            demand: Demand::Probability(0.9),
            cover: vec![(3, 0.7), (4, 0.7), (2, 0.5)],
        },
    ];
    let instance = euclidean(RouteKind::DepotTour { depot: 0 }, &points, targets);
    let route = greedy_cover(&instance).unwrap();
    assert_eq!(instance.check_route(&route), Ok(()));
    assert_eq!(route[0], 0);
}

#[test]
fn free_tour_with_nothing_to_do_is_the_cheapest_node() {
    let nodes = vec![Node::with_cost(3.0), Node::with_cost(1.0)];
    let rows = Distances::Matrix(vec![vec![0.0, 1.0], vec![1.0, 0.0]]);
    let instance = Instance::new("idle", RouteKind::FreeTour, nodes, rows, 1.0, vec![]).unwrap();
    assert_eq!(greedy_cover(&instance), Some(vec![1]));
    assert_eq!(round_relaxation(&instance, &[1.0, 0.0]), Some(vec![1]));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// The iterated tour search returns the same nodes of a closed tour,
    /// starting where the input started, and never a longer tour.
    #[test]
    fn iterated_tour_search_keeps_nodes_and_never_lengthens(
        instance in instance_strategy(1, 40),
        seed in any::<u64>(),
        kicks in 0usize..300,
    ) {
        let closed = !matches!(instance.route(), RouteKind::Path { .. });
        prop_assume!(closed);
        let route = shuffled_route(&instance, seed);
        let before = instance.route_travel(&route);
        let improved = iterated_tour_search(&instance, &route, kicks, seed);
        prop_assert_eq!(sorted(&improved), sorted(&route));
        prop_assert_eq!(improved[0], route[0]);
        let after = instance.route_travel(&improved);
        prop_assert!(after <= before + 1e-9, "{after} > {before}");
    }
}

/// On a 200-node random Euclidean tour the kicks find a shorter tour than
/// 2-opt and Or-opt alone, from the same start.
#[test]
fn kicks_beat_plain_local_search_on_a_random_tour() {
    let mut rng = Rng::new(7);
    let nodes: Vec<Node> = (0..200)
        .map(|_| Node {
            cost: 0.0,
            position: Some((rng.below(1000) as f64, rng.below(1000) as f64)),
            label: None,
            mandatory: true,
        })
        .collect();
    let instance = Instance::new(
        "random-200",
        RouteKind::DepotTour { depot: 0 },
        nodes,
        Distances::Euclidean,
        1.0,
        Vec::new(),
    )
    .expect("valid instance");
    let mut plain: Vec<usize> = (0..200).collect();
    improve_route(&instance, &mut plain);
    let kicked = iterated_tour_search(&instance, &plain, 4000, 1);
    let (plain_travel, kicked_travel) = (
        instance.route_travel(&plain),
        instance.route_travel(&kicked),
    );
    assert!(
        kicked_travel < plain_travel * 0.99,
        "{kicked_travel} vs {plain_travel}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// The iterated cover search returns a legal route never worse than
    /// its input, from the greedy route and from the route through every
    /// node alike.
    #[test]
    fn iterated_cover_search_is_legal_and_never_worse(
        instance in instance_strategy(1, 14),
        seed in any::<u64>(),
        rounds in 0usize..60,
    ) {
        let everything: Vec<usize> = (0..instance.node_count()).collect();
        let mut starts = vec![route_through(&instance, &everything)];
        starts.extend(greedy_cover(&instance));
        for start in starts {
            if instance.check_route(&start).is_err() {
                continue;
            }
            let before = instance.objective_of(&start);
            let mut stop = StopCheck::never();
            let found = iterated_cover_search(&instance, start, rounds, seed, &mut stop);
            prop_assert_eq!(instance.check_route(&found), Ok(()));
            prop_assert!(instance.objective_of(&found) <= before + 1e-9);
        }
    }
}

/// Over random small (non-metric) instances of every kind, the iterated
/// cover search from the greedy route is never worse than local search
/// alone and never below the reference optimum, and ends at the optimum
/// more often (163 against 152 of 211 cases when this was written).
#[test]
fn iterated_cover_search_finds_reference_optima() {
    let (mut cases, mut local_optimal, mut searched_optimal) = (0, 0, 0);
    for seed in 0..300u64 {
        let instance =
            crate::generate::random_instance(4 + (seed % 8) as usize, (seed % 3) as u8, seed);
        let exact = solve_exact(&instance, &ExactLimits::default()).unwrap();
        let (Some(optimum), Some(greedy)) = (exact.objective, greedy_cover(&instance)) else {
            continue;
        };
        cases += 1;
        let tolerance = 1e-9 * optimum.abs().max(1.0);
        let local = local_search(&instance, greedy.clone());
        let mut stop = StopCheck::never();
        let searched = iterated_cover_search(&instance, greedy, 200, seed, &mut stop);
        let value = instance.objective_of(&searched);
        assert!(
            value >= optimum - tolerance,
            "seed {seed}: {value} below {optimum}"
        );
        assert!(
            value <= instance.objective_of(&local) + tolerance,
            "seed {seed}"
        );
        local_optimal += usize::from(instance.objective_of(&local) <= optimum + tolerance);
        searched_optimal += usize::from(value <= optimum + tolerance);
    }
    assert!(cases >= 200, "only {cases} feasible cases");
    assert!(
        searched_optimal > local_optimal,
        "optimal in {searched_optimal} of {cases} cases, local search alone {local_optimal}"
    );
}

/// A merge: two stops that each cover one target give way to one stop
/// that covers both, which the reference solver confirms is optimal.
#[test]
fn local_search_merges_two_stops_into_one() {
    let nodes = vec![
        Node::with_cost(1.0),
        Node::with_cost(1.0),
        Node::with_cost(1.0),
        Node::with_cost(1.0),
        Node::with_cost(1.2),
    ];
    // On a line 0 - 1 - 2 - 3; node 4 sits just beside the middle.
    let points = [(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (3.0, 0.0), (1.5, 0.2)];
    let nodes = nodes
        .into_iter()
        .zip(points)
        .map(|(node, position)| Node {
            position: Some(position),
            ..node
        })
        .collect();
    let targets = vec![
        Target {
            demand: Demand::Probability(0.9),
            cover: vec![(1, 0.95), (4, 0.95)],
        },
        Target {
            demand: Demand::Probability(0.9),
            cover: vec![(2, 0.95), (4, 0.95)],
        },
    ];
    let instance = Instance::new(
        "merge",
        RouteKind::Path { start: 0, end: 3 },
        nodes,
        Distances::Euclidean,
        1.0,
        targets,
    )
    .unwrap();
    let start = vec![0, 1, 2, 3];
    assert_eq!(instance.check_route(&start), Ok(()));
    let merged = local_search(&instance, start.clone());
    assert_eq!(merged, vec![0, 4, 3]);
    let optimum = solve_exact(&instance, &ExactLimits::default()).unwrap();
    assert!((instance.objective_of(&merged) - optimum.objective.unwrap()).abs() < 1e-9);
}

/// A limit already reached stops the searches at once, with a legal route
/// no worse than the input.
#[test]
fn searches_stop_at_a_reached_limit() {
    let (instance, greedy) = (0..100u64)
        .find_map(|seed| {
            let instance = crate::generate::random_instance(12, (seed % 3) as u8, seed);
            greedy_cover(&instance).map(|route| (instance, route))
        })
        .expect("a feasible random instance");
    let before = instance.objective_of(&greedy);
    let mut stop = StopCheck::new(Some(std::time::Instant::now()), None, None);
    let searched = iterated_cover_search(&instance, greedy.clone(), 1_000_000, 1, &mut stop);
    assert_eq!(instance.check_route(&searched), Ok(()));
    assert!(instance.objective_of(&searched) <= before + 1e-9);
    let mut stop = StopCheck::new(Some(std::time::Instant::now()), None, None);
    let local = local_search_until(&instance, greedy, &mut stop);
    assert_eq!(instance.check_route(&local), Ok(()));
    assert!(stop.reached().is_some());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    /// `first_least` finds what a plain scan for the first strict least
    /// finds (ties included), computing no value whose bound exceeds the
    /// value it started from.
    #[test]
    fn first_least_is_the_plain_scan(
        values in proptest::collection::vec(0u8..6, 0..12),
        shares in proptest::collection::vec(0u8..=4, 12),
    ) {
        let exact: Vec<f64> = values.iter().map(|&value| f64::from(value)).collect();
        let lower: Vec<f64> = exact
            .iter()
            .zip(&shares)
            .map(|(&value, &share)| value * f64::from(share) / 4.0)
            .collect();
        let mut scan: Option<(f64, usize)> = None;
        for (index, &value) in exact.iter().enumerate() {
            if value < scan.map_or(f64::INFINITY, |entry| entry.0) {
                scan = Some((value, index));
            }
        }
        let mut computed = Vec::new();
        let found = route::first_least(exact.len(), |index| lower[index], |index| {
            computed.push(index);
            exact[index]
        });
        prop_assert_eq!(found, scan);
        if let Some(&first) = computed.first() {
            for &index in &computed[1..] {
                prop_assert!(lower[index] <= exact[first]);
            }
        }
    }
}
