//! One test per kind of bad scene: each error names the file, the field and
//! the value.

mod common;
use common::{assert_names, error_of};
use std::path::Path;

use rhtp::scene::Scene;

const GOOD: &str = r#"
name = "good"
[field]
min = [0.0, 0.0]
max = [1.0, 1.0]
[robot]
start = [-0.5, 0.5]
goal = [1.5, 0.5]
reach_min = 0.30
reach_max = 0.65
[planning]
gamma = 1.12
delta = 0.7
resolution = 0.02
[[targets]]
center = [0.31, 0.42]
radius = 0.20
"#;

#[test]
fn the_good_scene_is_accepted() {
    let scene = Scene::from_toml(GOOD, Path::new("good.rhtp")).unwrap();
    assert_eq!(scene.targets.len(), 1);
    assert_eq!(scene.targets[0].covariance, [[0.2, 0.0], [0.0, 0.2]]);
    let again = Scene::from_toml(&scene.to_toml(), Path::new("again.rhtp")).unwrap();
    assert_eq!(again, scene, "to_toml must round-trip");
}

#[test]
fn unparsable_toml() {
    let message = error_of("name = \"x\"\n[field\nmin = [0.0, 0.0]\n");
    assert_names(&message, &["line 2"]);
}

#[test]
fn unknown_key() {
    let message = error_of(&GOOD.replace("gamma = 1.12", "gama = 1.12"));
    assert_names(&message, &["gama"]);
}

#[test]
fn missing_field() {
    let message = error_of(&GOOD.replace("radius = 0.20", ""));
    assert_names(&message, &["radius"]);
}

#[test]
fn not_a_number() {
    let message = error_of(&GOOD.replace("gamma = 1.12", "gamma = nan"));
    assert_names(&message, &["planning.gamma", "NaN"]);
    let message = error_of(&GOOD.replace("center = [0.31, 0.42]", "center = [0.31, inf]"));
    assert_names(&message, &["targets[0].center", "inf"]);
}

#[test]
fn negative_radius() {
    let message = error_of(&GOOD.replace("radius = 0.20", "radius = -0.2"));
    assert_names(&message, &["targets[0].radius", "-0.2"]);
}

#[test]
fn reach_min_not_below_reach_max() {
    let message = error_of(&GOOD.replace("reach_min = 0.30", "reach_min = 0.70"));
    assert_names(&message, &["robot.reach_min", "0.7", "robot.reach_max"]);
}

#[test]
fn delta_outside_the_unit_interval() {
    let message = error_of(&GOOD.replace("delta = 0.7", "delta = 1.5"));
    assert_names(&message, &["planning.delta", "1.5"]);
}

#[test]
fn target_outside_the_field() {
    let message = error_of(&GOOD.replace("center = [0.31, 0.42]", "center = [1.31, 0.42]"));
    assert_names(&message, &["targets[0].center", "1.31"]);
}

#[test]
fn unreachable_target() {
    let text = GOOD.replace(
        "reach_max = 0.65",
        "reach_max = 0.65\nbase_min = [3.0, 3.0]\nbase_max = [4.0, 4.0]",
    );
    let message = error_of(&text);
    assert_names(&message, &["targets[0]", "cannot be reached", "[3.0, 3.0]"]);
}

#[test]
fn observation_annulus_violating_eq_6() {
    let text = GOOD.replace(
        "reach_max = 0.65",
        "reach_max = 0.65\nobserve_min = 0.0\nobserve_max = 0.70",
    );
    let message = error_of(&text);
    assert_names(
        &message,
        &["observe_max", "0.7", "eq. (6)", "targets[0]", "0.85"],
    );
    // The smallest annulus that satisfies eq. (6) is accepted.
    let text = GOOD.replace(
        "reach_max = 0.65",
        "reach_max = 0.65\nobserve_min = 0.10\nobserve_max = 0.85",
    );
    assert!(Scene::from_toml(&text, Path::new("ok.rhtp")).is_ok());
}

#[test]
fn raster_over_the_memory_budget() {
    let message = error_of(&GOOD.replace("resolution = 0.02", "resolution = 0.00001"));
    assert_names(
        &message,
        &["planning.resolution", "0.00001", "max_raster_cells"],
    );
}

#[test]
fn bad_covariance() {
    let text = GOOD.replace(
        "radius = 0.20",
        "radius = 0.20\ncovariance = [[0.2, 0.3], [0.3, 0.2]]",
    );
    let message = error_of(&text);
    assert_names(&message, &["targets[0].covariance", "positive definite"]);
}

#[test]
fn levels_out_of_order() {
    let text = GOOD.replace("delta = 0.7", "delta = 0.7\nlevels = [0.9, 0.7]");
    let message = error_of(&text);
    assert_names(&message, &["planning.levels[1]", "0.7"]);
}

#[test]
fn unreadable_file() {
    let error = Scene::from_file(Path::new("/nonexistent/scene.rhtp")).unwrap_err();
    assert!(error.to_string().contains("/nonexistent/scene.rhtp"));
}
