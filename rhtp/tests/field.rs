//! Fields: generated rows, the `[camera]` table and its errors, the cycles
//! and the rule for a TROI cut by the edge of the view, whole-field runs.

mod common;
use common::{assert_names, error_of};
use std::path::Path;

use rhtp::field::{cycles, generate_field, run, summarise, FieldPattern, FieldRun, FieldSpec};
use rhtp::scene::Scene;
use rhtp::simulate::SimulationSettings;

use common::field_spec as spec;

/// The generated scene, written and read back.
fn field(spec: &FieldSpec) -> Scene {
    common::round_trip(generate_field(spec).unwrap())
}

use common::run_in_pool;

#[test]
fn generated_fields_are_seeded_and_valid() {
    for pattern in [FieldPattern::Uniform, FieldPattern::Thomas] {
        let first = field(&spec(6.0, 4.0, pattern, 3));
        let second = field(&spec(6.0, 4.0, pattern, 3));
        assert_eq!(first.to_toml(), second.to_toml());
        let other = field(&spec(6.0, 4.0, pattern, 4));
        assert_ne!(first.targets, other.targets);
        assert_eq!(first.robot.start, rhtp::Point::new(-0.5, 0.5));
        assert_eq!(first.robot.goal, rhtp::Point::new(6.5, 0.5));
        assert_eq!(first.camera, Some(rhtp::scene::Camera::default()));
        for pair in first.targets.windows(2) {
            assert!(pair[0].center.x <= pair[1].center.x, "sorted along the row");
        }
        for target in &first.targets {
            assert!((0.0..=6.0).contains(&target.center.x));
            assert!((0.0..=1.0).contains(&target.center.y));
            assert_eq!(target.radius, rhtp::experiment::DENSITY_SWEEP_RADIUS);
        }
    }
}

/// The count is Poisson with mean `D L W`: over 400 seeds the mean count
/// lies within four standard errors of it (sd of the mean: sqrt(30 / 400)),
/// and so does the variance's (the variance of a Poisson count is its mean).
#[test]
fn the_weed_count_has_the_poisson_mean() {
    for pattern in [FieldPattern::Uniform, FieldPattern::Thomas] {
        let seeds = 400;
        let counts: Vec<f64> = (0..seeds)
            .map(|seed| {
                generate_field(&FieldSpec {
                    length: 10.0,
                    width: 0.75,
                    density: 4.0,
                    pattern,
                    seed,
                })
                .unwrap()
                .targets
                .len() as f64
            })
            .collect();
        let mean = counts.iter().sum::<f64>() / seeds as f64;
        let variance = counts
            .iter()
            .map(|count| (count - mean).powi(2))
            .sum::<f64>()
            / (seeds - 1) as f64;
        let error = (30.0 / seeds as f64).sqrt();
        assert!(
            (mean - 30.0).abs() < 4.0 * error,
            "{pattern:?}: mean {mean}"
        );
        assert!(
            (variance / 30.0 - 1.0).abs() < 0.3,
            "{pattern:?}: variance {variance}"
        );
    }
    // Uniform placement: the mean position is the field's centre.
    let scene = generate_field(&spec(20.0, 5.0, FieldPattern::Uniform, 9)).unwrap();
    let count = scene.targets.len() as f64;
    let mean_x = scene.targets.iter().map(|t| t.center.x).sum::<f64>() / count;
    assert!(
        (mean_x - 10.0).abs() < 4.0 * 20.0 / (12.0 * count).sqrt(),
        "{mean_x}"
    );
}

#[test]
fn bad_field_parameters_are_refused() {
    for (length, width, density, part) in [
        (0.0, 1.0, 5.0, "--length 0"),
        (f64::NAN, 1.0, 5.0, "--length NaN"),
        (10.0, -1.0, 5.0, "--width -1"),
        (10.0, 1.0, -2.0, "--density -2"),
        (10.0, 1.0, f64::INFINITY, "--density inf"),
        (100_000.0, 100.0, 7.0, "more than the 200000"),
    ] {
        let error = generate_field(&FieldSpec {
            length,
            width,
            density,
            pattern: FieldPattern::Uniform,
            seed: 1,
        })
        .unwrap_err()
        .to_string();
        assert!(error.contains(part), "{part:?} missing from: {error}");
        assert!(!error.contains('\n'));
    }
}

const FIELD: &str = r#"
name = "row"
[field]
min = [0.0, 0.0]
max = [4.0, 1.0]
[planning]
resolution = 0.02
[camera]
view_length = 1.0
view_width = 1.0
offset = [1.0, 0.0]
[[targets]]
center = [1.0, 0.5]
radius = 0.2
"#;

#[test]
fn the_camera_table_has_documented_defaults() {
    let scene = Scene::from_toml(FIELD, Path::new("row.rhtp")).unwrap();
    assert_eq!(scene.camera, Some(rhtp::scene::Camera::default()));
    let defaults = FIELD
        .replace("view_length = 1.0\n", "")
        .replace("view_width = 1.0\n", "")
        .replace("offset = [1.0, 0.0]\n", "");
    let scene = Scene::from_toml(&defaults, Path::new("row.rhtp")).unwrap();
    let camera = scene.camera.unwrap();
    assert_eq!((camera.view_length, camera.view_width), (1.0, 1.0));
    assert_eq!(camera.offset, [1.0, 0.0]);
    // A field may have no weeds, and so may a scene without a camera (one
    // camera view of a row, say): its plan is a walk to the goal.
    let empty = FIELD.replace("[[targets]]\ncenter = [1.0, 0.5]\nradius = 0.2\n", "");
    assert!(Scene::from_toml(&empty, Path::new("row.rhtp"))
        .unwrap()
        .targets
        .is_empty());
    let no_camera = empty.replace(
        "[camera]\nview_length = 1.0\nview_width = 1.0\noffset = [1.0, 0.0]\n",
        "",
    );
    let scene = Scene::from_toml(&no_camera, Path::new("row.rhtp")).unwrap();
    assert!(scene.camera.is_none() && scene.targets.is_empty());
    let plan = rhtp::plan::plan_scene(&scene, &covertour::Settings::default()).unwrap();
    assert!(plan.stops.is_empty());
    let walk = scene.robot.start.distance(scene.robot.goal);
    assert!(
        (plan.path_length - walk).abs() < 1e-9,
        "{} vs {walk}",
        plan.path_length
    );
}

#[test]
fn camera_errors_name_the_file_the_field_and_the_value() {
    let cases: [(&str, &str, &[&str]); 9] = [
        (
            "view_length = 1.0",
            "view_length = 0.5",
            &[
                "camera.view_length = 0.5",
                "robot.reach_max = 0.65",
                "smaller than the reach annulus",
            ],
        ),
        (
            "view_width = 1.0",
            "view_width = 0.6",
            &["camera.view_width = 0.6", "robot.reach_max = 0.65"],
        ),
        (
            "view_length = 1.0",
            "view_length = nan",
            &["camera.view_length = NaN"],
        ),
        (
            "max = [4.0, 1.0]",
            "max = [4.0, 1.5]",
            &["camera.view_width = 1", "the field's width 1.5"],
        ),
        (
            "offset = [1.0, 0.0]",
            "offset = [1.0, 0.2]",
            &[
                "camera.offset = [1.0, 0.2]",
                "sideways offset of at most 0 m",
            ],
        ),
        (
            "offset = [1.0, 0.0]",
            "offset = [1.5, 0.0]",
            &[
                "camera.offset = [1.5, 0.0]",
                "spans x = 0.5..1.5",
                "never be photographed",
            ],
        ),
        (
            "offset = [1.0, 0.0]",
            "offset = [-1.0, 0.0]",
            &[
                "camera.offset = [-1.0, 0.0]",
                "spans x = -2..-1",
                "outside the field",
            ],
        ),
        (
            "offset = [1.0, 0.0]",
            "offset = [1.0, inf]",
            &["camera.offset = [1.0, inf]", "finite"],
        ),
        (
            "view_width = 1.0",
            "view_width = 1.0\nzoom = 2",
            &["unknown field `zoom`"],
        ),
    ];
    for (from, to, parts) in cases {
        assert_names(&error_of(&FIELD.replace(from, to)), parts);
    }
    // Too many cycles for the field: a 1,000 km row of 0.65 m views.
    let long = FIELD
        .replace("max = [4.0, 1.0]", "max = [999999.0, 1.0]")
        .replace("view_length = 1.0", "view_length = 0.65")
        .replace("offset = [1.0, 0.0]", "offset = [0.825, 0.0]");
    assert_names(
        &error_of(&long),
        &["camera.view_length = 0.65", "at most 1000000 cycles"],
    );
}

/// The edge of the view: a TROI belongs to the view that holds its centre
/// (views half-open along the row, the last closed) and its cycle's scene
/// holds the whole TROI, however far it reaches into the next view.
#[test]
fn a_troi_cut_by_the_edge_of_the_view_belongs_to_the_view_of_its_centre() {
    let mut text = FIELD.to_string();
    for x in ["0.0", "0.999", "1.001", "2.0", "3.99", "4.0"] {
        text.push_str(&format!("[[targets]]\ncenter = [{x}, 0.9]\nradius = 0.2\n"));
    }
    let scene = Scene::from_toml(&text, Path::new("row.rhtp")).unwrap();
    let cycles = cycles(&scene);
    assert_eq!(cycles.len(), 4);
    // Targets: 0 at x = 1.0 (on the edge of views 0 and 1), then 0.0,
    // 0.999, 1.001, 2.0, 3.99, 4.0.
    let members: Vec<Vec<usize>> = cycles.iter().map(|cycle| cycle.targets.clone()).collect();
    assert_eq!(members, vec![vec![1, 2], vec![0, 3], vec![4], vec![5, 6]]);
    // Regenerative points one view apart on the centre line; the last goal
    // is the scene's.
    assert_eq!(cycles[0].start, scene.robot.start);
    assert_eq!(cycles[1].start, rhtp::Point::new(0.5, 0.5));
    assert_eq!(cycles[0].goal, cycles[1].start);
    assert_eq!(cycles[3].goal, scene.robot.goal);
    assert_eq!(
        cycles.iter().map(|cycle| cycle.row_length).sum::<f64>(),
        4.0
    );
    // The cycle's scene holds its TROIs whole: the raster spans the whole
    // support of the TROI at 0.999, past the view's edge at x = 1.
    let first = cycles[0].scene(&scene);
    assert_eq!(first.targets.len(), 2);
    assert_eq!(first.targets[1], scene.targets[2]);
    let raster = first.covering_raster();
    let reach = 0.999 + scene.robot.reach_max + 0.2;
    let right_edge = (raster.first_column + raster.columns as i64) as f64 * raster.resolution;
    assert!(right_edge >= reach - 1e-9, "{right_edge} < {reach}");
}

/// Each weed of a generated field is planned in exactly one cycle and
/// flamed there: no weed skipped, none flamed twice.
#[test]
fn every_weed_of_a_field_is_flamed_exactly_once() {
    for (pattern, seed) in [(FieldPattern::Uniform, 1), (FieldPattern::Thomas, 5)] {
        let scene = field(&spec(4.0, 2.0, pattern, seed));
        let field_run = run_in_pool(&scene, 2, 7, 2);
        common::assert_each_weed_in_one_cycle_and_flamed(&scene, &field_run);
        assert_eq!(field_run.samples, vec![0, 1]);
        assert_eq!(field_run.runs.len(), 2 * 2 * field_run.cycles.len());
        let summary = summarise(&scene, &field_run);
        assert_eq!(summary.unflamed, 0);
        assert_eq!(summary.targets, scene.targets.len());
        assert!(summary.energy_per_metre > 0.0);
        assert!(summary.naive_energy_per_metre > 0.0);
    }
}

#[test]
fn a_row_without_weeds_is_a_walk_to_the_goal() {
    let scene = field(&spec(3.0, 0.0, FieldPattern::Uniform, 1));
    assert!(scene.targets.is_empty());
    let plan = rhtp::plan::plan_scene(&scene, &covertour::Settings::default()).unwrap();
    assert!(plan.stops.is_empty());
    assert!((plan.path_length - 4.0).abs() < 1e-12);
    let field_run = run_in_pool(&scene, 1, 1, 1);
    assert_eq!(field_run.cycles.len(), 3);
    for cycle_run in &field_run.runs {
        let cycle = &field_run.cycles[cycle_run.cycle];
        assert_eq!(cycle_run.outcome.stops, 0);
        let walk = cycle.start.distance(cycle.goal);
        assert!((cycle_run.outcome.path_length - walk).abs() < 1e-12);
        assert!((cycle_run.outcome.energy - (1.0 + 1.12 * walk)).abs() < 1e-12);
    }
    let summary = summarise(&scene, &field_run);
    assert!((summary.rhtp.total.path_length.mean - 4.0).abs() < 1e-12);
    assert!(summary.energy_per_target.is_nan());
    assert_eq!(summary.unflamed, 0);
}

#[test]
fn field_runs_are_identical_for_one_and_two_threads() {
    let scene = field(&spec(3.0, 3.0, FieldPattern::Thomas, 2));
    let strip = |field_run: &FieldRun| -> Vec<String> {
        field_run
            .runs
            .iter()
            .map(|cycle_run| {
                let mut outcome = cycle_run.outcome.clone();
                outcome.planning_seconds = 0.0;
                format!(
                    "{} {} {} {:?}",
                    cycle_run.sample, cycle_run.cycle, cycle_run.planner, outcome
                )
            })
            .collect()
    };
    let one = run_in_pool(&scene, 3, 11, 1);
    let two = run_in_pool(&scene, 3, 11, 2);
    assert_eq!(strip(&one), strip(&two));
    assert_eq!(one.cycles, two.cycles);
}

/// The renewal-reward ratio estimator on known numbers.
#[test]
fn the_ratio_estimator_has_its_interval() {
    let estimate = rhtp::field::ratio_estimate(&[(2.0, 1.0), (4.0, 1.0), (9.0, 2.0)]);
    assert!((estimate.mean - 15.0 / 4.0).abs() < 1e-12);
    // Residuals R - r L: -1.75, 0.25, 1.5; sum of squares 5.375.
    let expected = 1.96 * (5.375f64 / 6.0).sqrt() / (4.0 / 3.0);
    assert!((estimate.half_width - expected).abs() < 1e-12);
    assert!(rhtp::field::ratio_estimate(&[(1.0, 1.0)])
        .half_width
        .is_nan());
    assert!(rhtp::field::ratio_estimate(&[(1.0, 0.0), (2.0, 0.0)])
        .mean
        .is_nan());
}

/// An interrupt keeps complete samples only: raised before the run, none.
#[test]
fn an_interrupted_field_run_keeps_complete_samples_only() {
    let scene = field(&spec(2.0, 2.0, FieldPattern::Uniform, 1));
    let interrupt = covertour::settings::Interrupt::new();
    interrupt.raise();
    let settings = SimulationSettings {
        solver: covertour::Settings::default().with_interrupt(interrupt),
        ..Default::default()
    };
    let field_run = run(&scene, 3, 1, &settings, &|| {});
    assert!(field_run.samples.is_empty());
    assert!(field_run.runs.is_empty());
    let summary = summarise(&scene, &field_run);
    assert_eq!(summary.samples, 0);
    assert_eq!(summary.samples_requested, 3);
}
