//! The coverage-connectivity cuts `x(delta(S)) >= 2`
//! (`covertour::cuts::coverage_connectivity`): every separated row is
//! violated by the point it was separated from and kept by every route of
//! small random instances (brute force over subsets and orders), and the
//! three written forms of the row are right for every set that every route
//! enters.

use covertour::cuts::coverage_connectivity::{
    coverage_connectivity_row, separate_coverage_connectivity,
};
use covertour::cuts::CUT_VIOLATION_TOLERANCE;
use covertour::formulation::Formulation;
use covertour::generate::{random_instance, Rng};
use covertour::limits::StopCheck;
use covertour::model::{Instance, RouteKind};
use proptest::prelude::*;

mod common;
use common::{all_routes, point_of, random_degree_point};

/// The integer points of every route the formulation has as integer points
/// (paths, and tours through at least three nodes), with their node lists.
fn route_points(instance: &Instance, formulation: &Formulation) -> Vec<(Vec<usize>, Vec<f64>)> {
    let is_path = matches!(instance.route(), RouteKind::Path { .. });
    all_routes(instance)
        .into_iter()
        .filter(|route| route.len() >= 3 || is_path)
        .map(|route| {
            let point = if is_path {
                point_of(formulation, &[], Some(&route))
            } else {
                point_of(formulation, std::slice::from_ref(&route), None)
            };
            (route, point)
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: covertour::generate::cases_from_env(128), ..ProptestConfig::default() })]

    #[test]
    fn separated_rows_are_violated_and_keep_every_route(count in 3usize..=6, kind in 0u8..3, seed in any::<u64>()) {
        let instance = random_instance(count, kind, seed);
        let formulation = Formulation::new(&instance);
        let routes = route_points(&instance, &formulation);
        let mut rng = Rng::new(seed ^ 0xc0de);
        for _ in 0..8 {
            let first = random_degree_point(&instance, &formulation, &mut rng);
            let second = random_degree_point(&instance, &formulation, &mut rng);
            let weight = [0.5, 0.25, 0.9][rng.below(3)];
            let mixed: Vec<f64> = first
                .iter()
                .zip(&second)
                .map(|(a, b)| weight * a + (1.0 - weight) * b)
                .collect();
            for point in [&first, &mixed] {
                let mut stop = StopCheck::new(None, None, None);
                for (set, row) in separate_coverage_connectivity(&instance, &formulation, point, 50, &mut stop) {
                    prop_assert!(
                        row.violation(point) > CUT_VIOLATION_TOLERANCE * 0.5,
                        "cut not violated: {set:?} {row:?}"
                    );
                    for (route, route_point) in &routes {
                        prop_assert!(
                            row.violation(route_point) <= 1e-9,
                            "cut of {set:?} removes route {route:?}: {row:?}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn every_form_of_the_row_holds_where_every_route_crosses(count in 3usize..=7, kind in 0u8..3, seed in any::<u64>()) {
        let instance = random_instance(count, kind, seed);
        let formulation = Formulation::new(&instance);
        let routes = route_points(&instance, &formulation);
        let is_path = matches!(instance.route(), RouteKind::Path { .. });
        // Every set whose boundary every route crosses: each route visits
        // it and, for a tour, leaves it (a path always leaves it through
        // the virtual root).
        for mask in 1u32..(1 << count) {
            let set: Vec<usize> = (0..count).filter(|&n| mask & (1 << n) != 0).collect();
            let crossed = routes.iter().all(|(route, _)| {
                route.iter().any(|node| set.contains(node))
                    && (is_path || route.iter().any(|node| !set.contains(node)))
            });
            if !crossed {
                continue;
            }
            let row = coverage_connectivity_row(&formulation, &set);
            for (route, route_point) in &routes {
                prop_assert!(
                    row.violation(route_point) <= 1e-9,
                    "row of {set:?} removes route {route:?}: {row:?}"
                );
            }
        }
    }
}

/// The property above is not vacuous: on random degree points of random
/// instances the separator finds cuts.
#[test]
fn random_points_of_random_instances_get_cuts() {
    let mut found = 0;
    for seed in 0..200u64 {
        let instance = random_instance(6, (seed % 3) as u8, seed);
        let formulation = Formulation::new(&instance);
        let mut rng = Rng::new(seed);
        let point = random_degree_point(&instance, &formulation, &mut rng);
        let mut stop = StopCheck::new(None, None, None);
        found +=
            separate_coverage_connectivity(&instance, &formulation, &point, 50, &mut stop).len();
    }
    assert!(found > 20, "only {found} cuts");
}
