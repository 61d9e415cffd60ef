//! Every separated cut is violated by the point it was separated from, and
//! no separated cut removes a feasible route (checked against every route of
//! small random instances); no edge the formulation's presolve closes is
//! travelled by a feasible route.

use covertour::cuts::blossom::{blossom_row, separate_blossoms};
use covertour::cuts::{
    separate_edge_node, separate_node_cluster, separate_subtours, CUT_VIOLATION_TOLERANCE,
};
use covertour::formulation::Formulation;
use covertour::generate::{random_instance, Rng};
use covertour::model::{Instance, RouteKind};
use covertour::relax::LpRow;
use proptest::prelude::*;

mod common;
use common::{all_routes, point_of, random_degree_point};

fn check_rows(rows: &[LpRow], point: &[f64], feasible: &[Vec<f64>]) -> Result<(), TestCaseError> {
    for row in rows {
        prop_assert!(
            row.violation(point) > CUT_VIOLATION_TOLERANCE * 0.5,
            "cut not violated: {row:?}"
        );
        for route_point in feasible {
            prop_assert!(
                row.violation(route_point) <= 1e-9,
                "cut removes a feasible route: {row:?}"
            );
        }
    }
    Ok(())
}

/// The points of every feasible route (tours of at least three nodes).
fn feasible_points(instance: &Instance, formulation: &Formulation) -> Vec<Vec<f64>> {
    all_routes(instance)
        .into_iter()
        .filter(|route| route.len() >= 3 || matches!(instance.route(), RouteKind::Path { .. }))
        .map(|route| match instance.route() {
            RouteKind::Path { .. } => point_of(formulation, &[], Some(&route)),
            _ => point_of(formulation, &[route], None),
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: covertour::generate::cases_from_env(96), ..ProptestConfig::default() })]

    #[test]
    fn separated_cuts_are_violated_and_valid(count in 3usize..=6, kind in 0u8..3, seed in any::<u64>()) {
        let instance = random_instance(count, kind, seed);
        let formulation = Formulation::new(&instance);
        let feasible = feasible_points(&instance, &formulation);
        let mut rng = Rng::new(seed ^ 0x5eed);
        for _ in 0..6 {
            let first = random_degree_point(&instance, &formulation, &mut rng);
            let second = random_degree_point(&instance, &formulation, &mut rng);
            let mixed: Vec<f64> = first.iter().zip(&second).map(|(a, b)| 0.5 * (a + b)).collect();
            for point in [&first, &mixed] {
                let subtours: Vec<LpRow> = separate_subtours(&formulation, point, true, 50)
                    .into_iter()
                    .map(|entry| entry.1)
                    .collect();
                check_rows(&subtours, point, &feasible)?;
                check_rows(&separate_edge_node(&formulation, point, 50), point, &feasible)?;
                check_rows(&separate_node_cluster(&formulation, point, 50), point, &feasible)?;
                check_rows(&separate_blossoms(&formulation, point, 50), point, &feasible)?;
            }
        }
    }

    /// At points whose visits are all whole (where the subtour separation
    /// shrinks the unit edges and tries the global minimum cut's phase cuts
    /// first): half the sum of two random 2-factors of the visited nodes,
    /// with subtours, every separated subtour cut is violated and valid.
    #[test]
    fn subtour_cuts_at_whole_visits_are_violated_and_valid(count in 3usize..=6, kind in 0u8..3, seed in any::<u64>()) {
        let instance = random_instance(count, kind, seed);
        let formulation = Formulation::new(&instance);
        let feasible = feasible_points(&instance, &formulation);
        let mut rng = Rng::new(seed ^ 0x3a7e);
        for _ in 0..8 {
            let mut point = vec![0.0; formulation.model.column_count()];
            let visited: Vec<usize> = (0..count)
                .filter(|&node| formulation.model.lower[node] >= 1.0 || rng.below(4) != 0)
                .collect();
            if visited.len() < 3 {
                continue;
            }
            for &node in &visited {
                point[node] = 1.0;
            }
            for _ in 0..2 {
                let mut order = visited.clone();
                for index in (1..order.len()).rev() {
                    order.swap(index, rng.below(index + 1));
                }
                let split = if order.len() == 6 && rng.below(2) == 0 { 3 } else { order.len() };
                for cycle in [&order[..split], &order[split..]] {
                    for index in 0..cycle.len() {
                        let (first, second) = (cycle[index], cycle[(index + 1) % cycle.len()]);
                        point[formulation.edge_column(formulation.edge_between(first, second))] += 0.5;
                    }
                }
            }
            let subtours: Vec<LpRow> = separate_subtours(&formulation, &point, true, 50)
                .into_iter()
                .map(|entry| entry.1)
                .collect();
            check_rows(&subtours, &point, &feasible)?;
        }
    }

    /// Any handle whose virtual degree is even, with any odd number (at
    /// least three) of edges leaving it as teeth, gives a row that every
    /// route satisfies, whether or not the separator would pick it.
    #[test]
    fn every_blossom_row_is_valid(count in 4usize..=6, kind in 0u8..3, seed in any::<u64>()) {
        let instance = random_instance(count, kind, seed);
        let formulation = Formulation::new(&instance);
        let feasible = feasible_points(&instance, &formulation);
        let mut rng = Rng::new(seed ^ 0xb105);
        for _ in 0..8 {
            let handle: Vec<bool> = (0..count).map(|_| rng.below(2) == 0).collect();
            let virtual_degree: f64 = (0..count)
                .filter(|&node| handle[node])
                .map(|node| formulation.virtual_degree(node))
                .sum();
            if virtual_degree % 2.0 != 0.0 {
                continue;
            }
            let leaving: Vec<usize> = (0..formulation.edges.len())
                .filter(|&edge| {
                    let (a, b) = formulation.edges[edge];
                    handle[a] != handle[b]
                })
                .collect();
            let mut teeth: Vec<usize> = leaving.into_iter().filter(|_| rng.below(2) == 0).collect();
            if teeth.len().is_multiple_of(2) {
                teeth.pop();
            }
            if teeth.len() < 3 {
                continue;
            }
            let row = blossom_row(&formulation, &handle, &teeth);
            for route_point in &feasible {
                prop_assert!(row.violation(route_point) <= 1e-9, "blossom removes a route: {row:?}");
            }
        }
    }

    #[test]
    fn presolve_closes_only_edges_no_route_travels(count in 3usize..=6, kind in 0u8..3, seed in any::<u64>()) {
        let instance = random_instance(count, kind, seed);
        let formulation = Formulation::new(&instance);
        for route in all_routes(&instance) {
            let closed = !matches!(instance.route(), RouteKind::Path { .. });
            let mut pairs: Vec<(usize, usize)> = route.windows(2).map(|w| (w[0], w[1])).collect();
            if closed && route.len() >= 2 {
                pairs.push((route[route.len() - 1], route[0]));
            }
            for (a, b) in pairs {
                let column = formulation.edge_column(formulation.edge_between(a, b));
                prop_assert!(
                    formulation.model.upper[column] >= 1.0,
                    "route {route:?} travels the closed edge {a}-{b}"
                );
            }
        }
    }
}

/// A point where node 0 sends both its edges into the exactly-one cluster
/// {1, 2} gets the node-cluster cut, which every route satisfies.
#[test]
fn a_node_with_both_edges_into_one_cluster_is_cut() {
    use covertour::model::{Demand, Distances, Node, Target};
    let count = 5;
    let instance = Instance::new(
        "node-cluster",
        RouteKind::FreeTour,
        (0..count).map(|_| Node::with_cost(0.0)).collect(),
        Distances::Matrix(
            vec![vec![1.0; count]; count]
                .into_iter()
                .enumerate()
                .map(|(i, mut row)| {
                    row[i] = 0.0;
                    row
                })
                .collect(),
        ),
        1.0,
        vec![
            Target {
                demand: Demand::ExactlyOne,
                cover: vec![(1, 0.0), (2, 0.0)],
            },
            Target {
                demand: Demand::ExactlyOne,
                cover: vec![(0, 0.0), (3, 0.0)],
            },
            Target {
                demand: Demand::ExactlyOne,
                cover: vec![(4, 0.0)],
            },
        ],
    )
    .expect("valid instance");
    let formulation = Formulation::new(&instance);
    let mut point = vec![0.0; formulation.model.column_count()];
    for node in [0, 1, 2, 3] {
        point[node] = 0.5;
    }
    point[0] = 1.0;
    for (a, b) in [(0, 1), (0, 2)] {
        point[formulation.edge_column(formulation.edge_between(a, b))] = 1.0;
    }
    let rows = separate_node_cluster(&formulation, &point, 10);
    assert_eq!(rows.len(), 1, "one cut: {rows:?}");
    assert!(rows[0].violation(&point) > 0.5);
    for route in all_routes(&instance)
        .into_iter()
        .filter(|route| route.len() >= 3)
    {
        let route_point = point_of(&formulation, std::slice::from_ref(&route), None);
        assert!(rows[0].violation(&route_point) <= 1e-9, "{route:?}");
    }
}

/// The classic fractional 2-matching: two triangles at 1/2 joined by three
/// edges at 1. It meets every subtour cut and is cut by the blossom on one
/// triangle with the three joining edges as teeth, which no tour violates
/// (checked for the TSP and for a free tour of optional nodes).
#[test]
fn two_half_triangles_joined_by_three_edges_get_a_blossom() {
    use covertour::model::{Distances, Node};
    let count = 6;
    let matrix: Vec<Vec<f64>> = (0..count)
        .map(|row| {
            (0..count)
                .map(|col| if row == col { 0.0 } else { 1.0 })
                .collect()
        })
        .collect();
    for mandatory in [true, false] {
        let nodes = (0..count)
            .map(|_| Node {
                mandatory,
                ..Node::with_cost(1.0)
            })
            .collect();
        let instance = Instance::new(
            "blossom",
            RouteKind::FreeTour,
            nodes,
            Distances::Matrix(matrix.clone()),
            1.0,
            Vec::new(),
        )
        .expect("valid instance");
        let formulation = Formulation::new(&instance);
        let mut point = vec![0.0; formulation.model.column_count()];
        point[..count].iter_mut().for_each(|value| *value = 1.0);
        for (a, b, value) in [
            (0, 1, 0.5),
            (1, 2, 0.5),
            (0, 2, 0.5),
            (3, 4, 0.5),
            (4, 5, 0.5),
            (3, 5, 0.5),
            (0, 3, 1.0),
            (1, 4, 1.0),
            (2, 5, 1.0),
        ] {
            point[formulation.edge_column(formulation.edge_between(a, b))] = value;
        }
        assert!(separate_subtours(&formulation, &point, true, 50).is_empty());
        let rows = separate_blossoms(&formulation, &point, 50);
        assert!(!rows.is_empty(), "no blossom found");
        for row in &rows {
            // 1 in the crossing form, 1/2 in the form over the handle's edges.
            assert!(row.violation(&point) >= 0.5 - 1e-9, "{row:?}");
        }
        let routes: Vec<Vec<usize>> = all_routes(&instance)
            .into_iter()
            .filter(|route| route.len() >= 3)
            .collect();
        assert!(!routes.is_empty());
        for route in routes {
            let route_point = point_of(&formulation, std::slice::from_ref(&route), None);
            for row in &rows {
                assert!(row.violation(&route_point) <= 1e-9, "{route:?} {row:?}");
            }
        }
    }
}
