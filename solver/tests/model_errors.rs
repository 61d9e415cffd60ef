//! One test per model error kind: each message names the culprit.

use covertour::model::{Demand, Distances, Instance, Node, RouteKind, Target};
use covertour::ModelError;

fn nodes(count: usize) -> Vec<Node> {
    (0..count)
        .map(|index| Node {
            position: Some((index as f64, 0.0)),
            ..Node::with_cost(1.0)
        })
        .collect()
}

fn build(nodes: Vec<Node>, distances: Distances, weight: f64, targets: Vec<Target>) -> ModelError {
    Instance::new(
        "bad",
        RouteKind::Path { start: 0, end: 1 },
        nodes,
        distances,
        weight,
        targets,
    )
    .expect_err("the instance is invalid")
}

fn probability(delta: f64, cover: Vec<(usize, f64)>) -> Target {
    Target {
        demand: Demand::Probability(delta),
        cover,
    }
}

fn assert_names(error: ModelError, parts: &[&str]) {
    let message = error.to_string();
    for part in parts {
        assert!(message.contains(part), "{message:?} does not name {part:?}");
    }
}

#[test]
fn nan_cost() {
    let mut list = nodes(3);
    list[2].cost = f64::NAN;
    assert_names(
        build(list, Distances::Euclidean, 1.0, vec![]),
        &["nodes[2].cost", "NaN"],
    );
}

#[test]
fn negative_cost() {
    let mut list = nodes(3);
    list[1].cost = -1.0;
    assert_names(
        build(list, Distances::Euclidean, 1.0, vec![]),
        &["nodes[1].cost", "-1"],
    );
}

#[test]
fn zero_travel_weight() {
    assert_names(
        build(nodes(3), Distances::Euclidean, 0.0, vec![]),
        &["travel_weight", "0"],
    );
}

#[test]
fn probability_out_of_range() {
    let targets = vec![probability(0.5, vec![(0, 1.5)])];
    assert_names(
        build(nodes(3), Distances::Euclidean, 1.0, targets),
        &["targets[0].cover[0]", "1.5"],
    );
}

#[test]
fn delta_out_of_range() {
    let targets = vec![probability(0.0, vec![(0, 0.5)])];
    assert_names(
        build(nodes(3), Distances::Euclidean, 1.0, targets),
        &["targets[0].delta", "0"],
    );
}

#[test]
fn asymmetric_matrix() {
    let matrix = vec![vec![0.0, 1.0], vec![2.0, 0.0]];
    assert_names(
        build(nodes(2), Distances::Matrix(matrix), 1.0, vec![]),
        &["[0][1] = 1", "[1][0] = 2"],
    );
}

#[test]
fn wrongly_sized_matrix() {
    let matrix = vec![vec![0.0, 1.0], vec![1.0]];
    assert_names(
        build(nodes(2), Distances::Matrix(matrix), 1.0, vec![]),
        &["row 1", "1 entries", "expected 2"],
    );
}

#[test]
fn node_index_out_of_range() {
    let targets = vec![probability(0.5, vec![(7, 0.9)])];
    assert_names(
        build(nodes(3), Distances::Euclidean, 1.0, targets),
        &["targets[0].cover[0]", "node 7"],
    );
}

#[test]
fn route_end_out_of_range() {
    let error = Instance::new(
        "bad",
        RouteKind::Path { start: 0, end: 9 },
        nodes(3),
        Distances::Euclidean,
        1.0,
        vec![],
    )
    .expect_err("end out of range");
    assert_names(error, &["end", "node 9"]);
}

#[test]
fn duplicate_cover_entry() {
    let targets = vec![probability(0.5, vec![(1, 0.9), (1, 0.2)])];
    assert_names(
        build(nodes(3), Distances::Euclidean, 1.0, targets),
        &["targets[0]", "node 1 twice"],
    );
}

#[test]
fn uncoverable_target() {
    let targets = vec![probability(0.9, vec![(1, 0.5), (2, 0.5)])];
    assert_names(
        build(nodes(3), Distances::Euclidean, 1.0, targets),
        &["targets[0]", "0.9", "0.75"],
    );
}

#[test]
fn certain_demand_without_certain_cover() {
    let targets = vec![probability(1.0, vec![(1, 0.999), (2, 0.999)])];
    assert_names(
        build(nodes(3), Distances::Euclidean, 1.0, targets),
        &["targets[0]", "probability 1"],
    );
}

#[test]
fn missing_position() {
    let mut list = nodes(3);
    list[2].position = None;
    assert_names(
        build(list, Distances::Euclidean, 1.0, vec![]),
        &["nodes[2]", "position"],
    );
}

#[test]
fn empty_exactly_one() {
    let targets = vec![Target {
        demand: Demand::ExactlyOne,
        cover: vec![],
    }];
    assert_names(
        build(nodes(3), Distances::Euclidean, 1.0, targets),
        &["targets[0]", "exactly-one"],
    );
}

#[test]
fn no_nodes() {
    let error = Instance::new(
        "bad",
        RouteKind::FreeTour,
        vec![],
        Distances::Euclidean,
        1.0,
        vec![],
    )
    .expect_err("no nodes");
    assert_names(error, &["no nodes"]);
}

#[test]
fn row_major_matrix_errors_and_agreement() {
    // Wrong size, an asymmetric pair and a negative entry are named as for
    // the nested rows.
    let error = build(nodes(2), Distances::RowMajor(vec![0.0; 3]), 1.0, vec![]);
    assert_names(error, &["3 entries", "expected 4"]);
    let error = build(
        nodes(2),
        Distances::RowMajor(vec![0.0, 1.0, 2.0, 0.0]),
        1.0,
        vec![],
    );
    assert_names(error, &["not symmetric", "[0][1] = 1"]);
    let error = build(
        nodes(2),
        Distances::RowMajor(vec![0.0, -1.0, -1.0, 0.0]),
        1.0,
        vec![],
    );
    assert_names(error, &["distance.matrix[0][1]"]);
    // The same numbers in either form give the same instance.
    let rows = vec![
        vec![0.0, 1.0, 2.5],
        vec![1.0, 0.0, 1.5 + 1e-12],
        vec![2.5, 1.5, 9.0],
    ];
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    let make = |distances| {
        Instance::new(
            "both",
            RouteKind::Path { start: 0, end: 1 },
            nodes(3),
            distances,
            1.0,
            vec![probability(0.5, vec![(2, 0.9)])],
        )
        .expect("valid")
    };
    let nested = make(Distances::Matrix(rows));
    let row_major = make(Distances::RowMajor(flat));
    assert_eq!(nested.distance_matrix(), row_major.distance_matrix());
    assert_eq!(nested.distance(2, 2), 0.0);
    assert_eq!(row_major.distance(1, 2), 0.5 * (1.5 + 1e-12 + 1.5));
}
