//! The renewal-process simulation and the Naive-CAPM baseline.

use std::path::Path;

use rhtp::plan::plan_scene;
use rhtp::ptrm::reach_of;
use rhtp::simulate::{
    nearest_in_annulus, sample_mpois, simulate_naive, simulate_rhtp, NaiveCapm, SimulationSettings,
};
use rhtp::{Point, Scene};

fn scene(targets: &[(f64, f64, f64)], delta: f64, levels: &str) -> Scene {
    let mut text = format!(
        "name = \"sim\"\n[field]\nmin = [0.0, 0.0]\nmax = [1.0, 1.0]\n[planning]\nresolution = 0.02\ndelta = {delta}\n{levels}\n"
    );
    for &(x, y, radius) in targets {
        text.push_str(&format!(
            "[[targets]]\ncenter = [{x}, {y}]\nradius = {radius}\n"
        ));
    }
    Scene::from_toml(&text, Path::new("sim.rhtp")).unwrap()
}

#[test]
fn one_stop_that_reaches_every_target_finishes_in_one_stop_and_no_replan() {
    // Two small TROIs side by side and delta = 1: the plan's one stop lies
    // where both are certain, so every draw is flamed from it.
    let scene = scene(&[(0.5, 0.5, 0.05), (0.55, 0.5, 0.05)], 1.0, "");
    let settings = SimulationSettings::default();
    let initial = plan_scene(&scene, &settings.solver).unwrap();
    assert_eq!(initial.stops.len(), 1);
    for seed in 0..20 {
        let truth = sample_mpois(&scene, seed);
        let outcome = simulate_rhtp(&scene, &truth, Some(&initial), &settings).unwrap();
        assert_eq!(outcome.stops, 1, "seed {seed}");
        assert_eq!(outcome.replans, 0, "seed {seed}");
        assert_eq!(outcome.unflamed, 0);
        let expected = 2.0 + 1.12 * outcome.path_length;
        assert!((outcome.energy - expected).abs() < 1e-12);
    }
}

#[test]
fn naive_capm_hand_computed_cases() {
    // A tiny TROI at (0.5, 0.5), start (-0.5, 0.5), goal (1.5, 0.5): the
    // best single pose is on the segment towards the start as far out as
    // reach is still certain (radius 0.65 - 0.01), so one stop, a straight
    // path of length 2 and energy 2 + 1.12 * 2.
    let scene = scene(&[(0.5, 0.5, 0.01)], 0.7, "");
    let naive = NaiveCapm::new(&scene);
    let (pose, _) = naive.pose(0, scene.robot.start, 1.12);
    assert!((pose.y - 0.5).abs() < 1e-12);
    assert!(pose.x >= -0.14 - 1e-9 && pose.x < -0.14 + 0.002, "{pose:?}");
    let outcome = simulate_naive(&scene, &[Point::new(0.5, 0.5)], &naive);
    assert_eq!(outcome.stops, 1);
    assert_eq!(outcome.replans, 0);
    assert!((outcome.path_length - 2.0).abs() < 1e-9);
    assert!((outcome.energy - (2.0 + 1.12 * 2.0)).abs() < 1e-9);

    // A miss: the MPOI sits at the far side of a 0.2 m TROI. The first pose
    // does not reach it, so a second stop goes straight outwards or inwards
    // to the nearest pose of its annulus.
    let scene = scene_with_radius(0.2);
    let naive = NaiveCapm::new(&scene);
    let (pose, _) = naive.pose(0, scene.robot.start, 1.12);
    let truth = Point::new(0.5 + 0.2, 0.5);
    let distance = pose.distance(truth);
    let reach = reach_of(&scene);
    assert!(
        distance > reach.outer,
        "the pose {pose:?} must miss {truth:?}"
    );
    let second = nearest_in_annulus(pose, truth, reach);
    assert!((second.distance(pose) - (distance - reach.outer)).abs() < 1e-12);
    let outcome = simulate_naive(&scene, &[truth], &naive);
    assert_eq!(outcome.stops, 2);
    let expected_length = scene.robot.start.distance(pose)
        + (distance - reach.outer)
        + second.distance(scene.robot.goal);
    assert!((outcome.path_length - expected_length).abs() < 1e-9);
    assert!((outcome.energy - (3.0 + 1.12 * expected_length)).abs() < 1e-9);
}

fn scene_with_radius(radius: f64) -> Scene {
    scene(&[(0.5, 0.5, radius)], 0.7, "")
}

#[test]
fn every_target_is_flamed_and_ofml_holds() {
    // OFML is asserted inside the simulator: a violation panics this test.
    let scene = scene(
        &[(0.2, 0.3, 0.2), (0.45, 0.6, 0.2), (0.8, 0.45, 0.2)],
        0.7,
        "",
    );
    let settings = SimulationSettings::default();
    let initial = plan_scene(&scene, &settings.solver).unwrap();
    let naive = NaiveCapm::new(&scene);
    let mut replans = 0;
    for seed in 0..25 {
        let truth = sample_mpois(&scene, seed);
        let rhtp = simulate_rhtp(&scene, &truth, Some(&initial), &settings).unwrap();
        assert_eq!(rhtp.unflamed, 0, "seed {seed}");
        assert!(!rhtp.capped);
        replans += rhtp.replans;
        let baseline = simulate_naive(&scene, &truth, &naive);
        assert_eq!(baseline.unflamed, 0);
        assert_eq!(baseline.replans, 2, "one planning iteration per target");
        assert!(baseline.stops >= 3);
    }
    println!("replans over 25 draws: {replans}");
}

#[test]
fn draws_are_reproducible() {
    let scene = scene(&[(0.2, 0.3, 0.2), (0.45, 0.6, 0.2)], 0.7, "");
    assert_eq!(sample_mpois(&scene, 42), sample_mpois(&scene, 42));
    assert_ne!(sample_mpois(&scene, 42), sample_mpois(&scene, 43));
    for (point, target) in sample_mpois(&scene, 42).iter().zip(&scene.targets) {
        assert!(point.distance(target.center) <= target.radius);
    }
}
