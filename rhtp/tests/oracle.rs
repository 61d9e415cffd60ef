//! The lazy region distances ([`rhtp::distances::RegionOracle`]): on the
//! shipped scenes, with and without obstacles, every value is bit for bit
//! the full matrix's entry, every lower bound is at most the value, the
//! largest distance is the matrix's largest entry; and plans made with the
//! oracle and with the full matrix choose the same regions with the same
//! objective and status.

mod common;
use common::scenes_in;

use std::path::Path;
use std::sync::Arc;

use covertour::model::DistanceOracle;
use rhtp::deadline::Deadline;
use rhtp::distances::RegionOracle;
use rhtp::partition::Partition;
use rhtp::plan::{build_instance_with, plan_built, DistanceMode, Request};
use rhtp::ptrm::ReachabilityMap;
use rhtp::scene::Scene;

fn scene(path: &Path) -> Scene {
    Scene::from_file(path).unwrap()
}

/// The shipped scenes of `instances/` (two with obstacles) and a few of
/// `instances/experiments/`.
fn shipped_scenes() -> Vec<std::path::PathBuf> {
    let mut scenes = scenes_in("../instances");
    let experiments = scenes_in("../instances/experiments");
    scenes.extend(experiments.into_iter().step_by(9));
    scenes
}

#[test]
fn the_oracle_gives_the_matrix_entries_bit_for_bit_above_its_lower_bounds() {
    let none = Deadline::none();
    let mut with_obstacles = 0;
    for path in shipped_scenes() {
        let scene = scene(&path);
        with_obstacles += usize::from(!scene.obstacles.is_empty());
        let map = ReachabilityMap::initial(&scene, &none).unwrap();
        let partition = Arc::new(Partition::build(&scene, &map, &none).unwrap());
        let oracle = RegionOracle::new(
            Arc::clone(&partition),
            scene.robot.start,
            scene.robot.goal,
            &none,
        )
        .unwrap()
        .unwrap();
        let matrix = oracle.dense_matrix(&none).unwrap();
        let size = partition.region_count() + 2;
        assert_eq!(matrix.len(), size * size);
        // The region block is the partition's own matrix.
        let regions = partition.region_distances(&none).unwrap();
        let resolution = partition.raster.resolution;
        let mut largest: f64 = 0.0;
        for from in 0..size {
            for to in from + 1..size {
                let exact = matrix[from * size + to];
                assert_eq!(exact.to_bits(), matrix[to * size + from].to_bits());
                if to < partition.region_count() {
                    assert_eq!(exact.to_bits(), regions[from][to].to_bits());
                }
                let bound = oracle.lower_bound(from, to);
                let value = oracle.distance(from, to);
                assert_eq!(
                    value.to_bits(),
                    exact.to_bits(),
                    "{}: pair ({from}, {to}): oracle {value}, matrix {exact}",
                    path.display()
                );
                assert!(
                    bound <= value,
                    "{}: pair ({from}, {to}): lower bound {bound} above {value}",
                    path.display()
                );
                if to < partition.region_count() {
                    // Distinct regions share no cell: at least a cell apart.
                    assert!(bound >= resolution * (1.0 - oracle.bound_margin()));
                }
                largest = largest.max(value);
            }
        }
        assert_eq!(
            oracle.largest_distance().to_bits(),
            largest.to_bits(),
            "{}: largest distance",
            path.display()
        );
    }
    assert!(with_obstacles >= 2, "the scenes hold obstacles");
}

#[test]
fn plans_with_the_oracle_and_with_the_full_matrix_are_the_same() {
    let settings = covertour::Settings::default();
    for name in [
        "scene-4.rhtp",
        "obstacles-3-small.rhtp",
        "experiments/density-3-01.rhtp",
        "experiments/density-6-02.rhtp",
    ] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../instances")
            .join(name);
        let scene = scene(&path);
        let none = Deadline::none();
        let map = ReachabilityMap::initial(&scene, &none).unwrap();
        let request = Request::initial(&scene, &map);
        let plans: Vec<rhtp::plan::Plan> = [DistanceMode::Lazy, DistanceMode::Matrix]
            .into_iter()
            .map(|mode| {
                let built = build_instance_with(&request, &none, mode).unwrap();
                assert_eq!(
                    built.instance.computed_distances().is_some(),
                    mode == DistanceMode::Lazy
                );
                plan_built(&request, &built, &settings, &none, 0.0).unwrap()
            })
            .collect();
        let (lazy, dense) = (&plans[0], &plans[1]);
        let regions = |plan: &rhtp::plan::Plan| -> Vec<usize> {
            plan.stops.iter().map(|stop| stop.region).collect()
        };
        assert_eq!(regions(lazy), regions(dense), "{name}: regions");
        assert_eq!(
            lazy.objective.to_bits(),
            dense.objective.to_bits(),
            "{name}"
        );
        assert_eq!(lazy.status, dense.status, "{name}");
        assert_eq!(lazy.energy.to_bits(), dense.energy.to_bits(), "{name}");
        let (measured, pairs) = lazy.distance_pairs.expect("a lazy instance counts");
        let nodes = lazy.regions + 2;
        assert_eq!(pairs, nodes * (nodes - 1) / 2, "{name}");
        assert!(measured > 0, "{name}");
        assert_eq!(dense.distance_pairs, None, "{name}");
    }
}

/// Two weeds in a 1 m field, planned at 5 cm from 1 m left of it to 1 m
/// right of it (farther than a base reaches a weed from), with the given
/// obstacles.
fn walled(obstacles: &[[[f64; 2]; 4]]) -> Scene {
    let mut text = String::from(
        r#"
name = "walled"
[field]
min = [0.0, 0.0]
max = [1.0, 1.0]
[robot]
start = [-1.0, 0.5]
goal = [2.0, 0.5]
[planning]
resolution = 0.05
[[targets]]
center = [0.3, 0.4]
radius = 0.2
[[targets]]
center = [0.7, 0.6]
radius = 0.2
"#,
    );
    for polygon in obstacles {
        text.push_str(&format!("[[obstacles]]\npolygon = {polygon:?}\n"));
    }
    Scene::from_toml(&text, Path::new("walled.rhtp")).unwrap()
}

/// Four overlapping walls round the point `(x, y)`, 0.2 m from it.
fn ring(x: f64, y: f64) -> Vec<[[f64; 2]; 4]> {
    let (low, high, thick) = (-0.2, 0.2, 0.05);
    let rectangle = |x0: f64, y0: f64, x1: f64, y1: f64| {
        [
            [x + x0, y + y0],
            [x + x1, y + y0],
            [x + x1, y + y1],
            [x + x0, y + y1],
        ]
    };
    vec![
        rectangle(low - thick, low - thick, low, high + thick),
        rectangle(high, low - thick, high + thick, high + thick),
        rectangle(low - thick, low - thick, high + thick, low),
        rectangle(low - thick, high, high + thick, high + thick),
    ]
}

#[test]
fn an_enclosed_start_or_goal_is_found_from_their_rows() {
    let settings = covertour::Settings::default();
    let enclosed = |scene: &Scene| match rhtp::plan::plan_scene(scene, &settings) {
        Err(rhtp::PlanError::Enclosed { what }) => what,
        other => panic!("expected an enclosure, got {other:?}"),
    };
    assert_eq!(enclosed(&walled(&ring(-1.0, 0.5))), "the start [-1.0, 0.5]");
    assert_eq!(enclosed(&walled(&ring(2.0, 0.5))), "the goal");
    // The same walls away from both: a plan.
    let open = walled(&ring(-1.0, 2.0));
    assert!(rhtp::plan::plan_scene(&open, &settings).is_ok());
}
