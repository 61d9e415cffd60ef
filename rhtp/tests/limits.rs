//! Limits that hold: the deadline stops every long stage of the pipeline,
//! memory is refused before it is allocated, and slivers that a target needs
//! are kept.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use covertour::generate::Rng;
use covertour::Settings;
use rhtp::deadline::{Deadline, Stage};
use rhtp::partition::{Partition, MAX_REGIONS};
use rhtp::plan::{build_instance, plan_scene, shortest_poses, PoseSearch, Request};
use rhtp::ptrm::ReachabilityMap;
use rhtp::{PlanError, Scene};

/// What a stage may take beyond its limit: the 10 % + 50 ms, plus
/// 250 ms for a test machine shared with other jobs.
fn allowed(limit: f64) -> f64 {
    1.1 * limit + 0.05 + 0.25
}

fn uniform(rng: &mut Rng) -> f64 {
    (rng.next() >> 11) as f64 / (1u64 << 53) as f64
}

/// A scene of `count` weeds uniform in the unit square, with `planning`
/// lines and a line added to every target.
fn weeds(count: usize, seed: u64, radius: f64, planning: &str, per_target: &str) -> Scene {
    let mut rng = Rng::new(seed);
    let mut text = format!(
        "name = \"weeds\"\n[field]\nmin = [0.0, 0.0]\nmax = [1.0, 1.0]\n[planning]\n{planning}\n"
    );
    for index in 0..count {
        let (x, y) = (
            0.05 + 0.9 * uniform(&mut rng),
            0.05 + 0.9 * uniform(&mut rng),
        );
        let extra = per_target.replace("{index}", &format!("{}", 0.1 + 0.005 * index as f64));
        text.push_str(&format!(
            "[[targets]]\ncenter = [{x}, {y}]\nradius = {radius}\n{extra}\n"
        ));
    }
    Scene::from_toml(&text, Path::new("weeds.rhtp")).unwrap()
}

fn with_limit(seconds: f64) -> Settings {
    Settings::default().with_time_limit(Duration::from_secs_f64(seconds))
}

#[test]
fn the_ptrm_tables_look_at_the_deadline() {
    // 20 anisotropic priors of different shapes: 20 grid tables of about a
    // second each without a deadline.
    let scene = weeds(
        20,
        3,
        0.2,
        "resolution = 0.05",
        "covariance = [[{index}, 0.01], [0.01, 0.2]]",
    );
    let limit = 0.3;
    let clock = Instant::now();
    let error = plan_scene(&scene, &with_limit(limit)).unwrap_err();
    let seconds = clock.elapsed().as_secs_f64();
    assert!(
        matches!(
            error,
            PlanError::TimeLimit {
                stage: Stage::Ptrm,
                ..
            }
        ),
        "{error}"
    );
    assert!(
        seconds <= allowed(limit),
        "{seconds} s under a {limit} s limit"
    );
    let message = error.to_string();
    assert!(
        message.contains("time limit of 0.3 s") && message.contains("PTRM"),
        "{message}"
    );
}

#[test]
fn region_distances_look_at_the_deadline() {
    // 60 weeds, no sliver area: about 12,000 regions, whose 72 million
    // region pairs take minutes.
    let scene = weeds(60, 2, 0.2, "resolution = 0.01\nmin_region_area = 0.0", "");
    let none = Deadline::none();
    let map = ReachabilityMap::initial(&scene, &none).unwrap();
    let partition = Partition::build(&scene, &map, &none).unwrap();
    assert!(
        partition.region_count() > 5_000,
        "{}",
        partition.region_count()
    );
    let limit = 0.3;
    let clock = Instant::now();
    let deadline = Deadline::new(clock, &with_limit(limit));
    let error = partition.region_distances(&deadline).unwrap_err();
    let seconds = clock.elapsed().as_secs_f64();
    assert!(
        matches!(
            error,
            PlanError::TimeLimit {
                stage: Stage::Distances,
                ..
            }
        ),
        "{error}"
    );
    assert!(
        seconds <= allowed(limit),
        "{seconds} s under a {limit} s limit"
    );
}

#[test]
fn the_raster_scan_looks_at_the_deadline() {
    let scene = weeds(60, 2, 0.2, "resolution = 0.01", "");
    let map = ReachabilityMap::initial(&scene, &Deadline::none()).unwrap();
    let expired = Deadline::new(Instant::now() - Duration::from_secs(1), &with_limit(0.5));
    let error = Partition::build(&scene, &map, &expired).unwrap_err();
    assert!(
        matches!(
            error,
            PlanError::TimeLimit {
                stage: Stage::Partition,
                ..
            }
        ),
        "{error}"
    );
}

#[test]
fn a_pose_search_out_of_time_finishes_greedily_in_the_chosen_regions() {
    let scene = weeds(6, 5, 0.2, "resolution = 0.02", "");
    let none = Deadline::none();
    let map = ReachabilityMap::initial(&scene, &none).unwrap();
    let partition = Partition::build(&scene, &map, &none).unwrap();
    let chosen: Vec<usize> = (0..partition.region_count()).step_by(7).take(6).collect();
    assert!(chosen.len() >= 3);
    let (start, goal) = (scene.robot.start, scene.robot.goal);
    let (exact, search) = shortest_poses(&partition, &chosen, start, goal, &none);
    assert_eq!(search, PoseSearch::Shortest);
    let expired = Deadline::new(Instant::now() - Duration::from_secs(1), &with_limit(0.5));
    let (greedy, search) = shortest_poses(&partition, &chosen, start, goal, &expired);
    assert_eq!(search, PoseSearch::Greedy);
    assert_eq!(greedy.len(), chosen.len());
    let length = |poses: &[rhtp::Point]| {
        let mut previous = start;
        let mut total = 0.0;
        for &pose in poses.iter().chain(std::iter::once(&goal)) {
            total += previous.distance(pose);
            previous = pose;
        }
        total
    };
    for (pose, &region) in greedy.iter().zip(&chosen) {
        let cell = partition.raster.cell_at(*pose).unwrap();
        assert_eq!(partition.labels[cell] as usize, region);
    }
    assert!(length(&greedy) >= length(&exact) - 1e-9);
}

fn small_weeds() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/small-weeds-200.rhtp")
}

#[test]
fn slivers_a_target_needs_are_kept_so_that_small_weeds_stay_feasible() {
    // Refused as infeasible (target 183 at best 0.6168) when every region
    // below planning.min_region_area was dropped.
    let scene = Scene::from_file(&small_weeds()).unwrap();
    let none = Deadline::none();
    let map = ReachabilityMap::initial(&scene, &none).unwrap();
    let built = build_instance(&Request::initial(&scene, &map), &none).unwrap();
    let partition = &built.partition;
    assert!(partition.kept_slivers >= 1);
    assert!(partition.dropped.0 > 1_000, "slivers are still dropped");
    let small = partition
        .regions
        .iter()
        .filter(|region| region.area(&partition.raster) < scene.planning.min_region_area)
        .count();
    assert_eq!(small, partition.kept_slivers);
    for (target, row) in partition.probabilities.iter().enumerate() {
        let best = 1.0 - row.iter().map(|p| 1.0 - p).product::<f64>();
        assert!(
            best >= scene.planning.delta - 1e-9,
            "target {target}: {best}"
        );
    }
}

#[test]
fn more_regions_than_the_solver_takes_is_a_quick_clear_error() {
    // 10 KB: 200 weeds and no sliver area give about 29,000 regions, whose
    // distance matrix would take 6.8 GB (more with its former copies).
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/hostile/scene-too-many-regions.rhtp");
    let scene = Scene::from_file(&path).unwrap();
    let clock = Instant::now();
    let none = Deadline::none();
    let map = ReachabilityMap::initial(&scene, &none).unwrap();
    let error = build_instance(&Request::initial(&scene, &map), &none).unwrap_err();
    let PlanError::TooManyRegions { regions, limit, .. } = &error else {
        panic!("{error}");
    };
    assert!(
        *regions > *limit && *limit == MAX_REGIONS,
        "{regions} {limit}"
    );
    assert!(clock.elapsed() < Duration::from_secs(20));
    let message = error.to_string();
    assert!(
        message.contains("planning.min_region_area = 0") && message.contains("19998"),
        "{message}"
    );
}
