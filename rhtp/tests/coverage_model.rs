//! The coverage model (issue 11, item 6, "poses that keep the promise"):
//! under the default `pose` model every target's joint success probability
//! at the chosen poses, recomputed here from the reachability map, is at
//! least delta, on every shipped scene and on generated rows; the paper's
//! `region-average` model still gives the plans it gave before; bad options
//! and scenes the pose model cannot plan are one-line errors.

mod common;

use std::path::Path;
use std::time::Duration;

use covertour::model::Demand;
use covertour::Settings;
use rhtp::coverage::{joint_success, CoverageModel};
use rhtp::deadline::Deadline;
use rhtp::field::{cycles, generate_field, FieldPattern, FieldSpec};
use rhtp::partition::Partition;
use rhtp::plan::{build_instance, plan_scene, Plan, Request};
use rhtp::ptrm::ReachabilityMap;
use rhtp::refinement::Refinement;
use rhtp::scene::Scene;
use rhtp::PlanError;

use common::scenes_in;

/// How far below delta a recomputed joint success may lie: covertour covers
/// a target when `-sum ln(1 - p)` reaches `-ln(1 - delta)` within the
/// relative `COVERAGE_TOLERANCE` of 1e-9, which moves the success
/// probability by less than 1e-8 for every delta of the shipped scenes.
const SUCCESS_TOLERANCE: f64 = 1e-8;

/// Solver time limit per plan: a plan stopped by it is its incumbent, which
/// keeps the promise as much as an optimal one (that is what is checked).
const PLAN_TIME_LIMIT: Duration = Duration::from_secs(5);

fn settings() -> Settings {
    Settings::default().with_time_limit(PLAN_TIME_LIMIT)
}

/// Every target's success probability at the plan's poses, recomputed from
/// the map (every target at every pose, not only those the plan lists).
fn success_at_poses(scene: &Scene, plan: &Plan) -> Vec<f64> {
    let map = ReachabilityMap::initial(scene, &Deadline::none()).unwrap();
    (0..scene.targets.len())
        .map(|target| {
            let failure: f64 = plan
                .stops
                .iter()
                .map(|stop| 1.0 - map.probability(target, stop.pose))
                .product();
            1.0 - failure
        })
        .collect()
}

/// Plans `scene` under the default model and checks the promise at the
/// poses; returns the plan.
fn assert_promise_kept(name: &str, scene: &Scene) -> Plan {
    assert_eq!(scene.planning.coverage_model, CoverageModel::Pose, "{name}");
    let plan = plan_scene(scene, &settings()).unwrap_or_else(|error| panic!("{name}: {error}"));
    let delta = scene.planning.delta;
    for (target, success) in success_at_poses(scene, &plan).into_iter().enumerate() {
        assert!(
            success >= delta - SUCCESS_TOLERANCE,
            "{name}: target {target} has {success} at the poses, below delta {delta}"
        );
        // Averages are at least the minima, so the region averages keep the
        // promise too.
        assert!(
            plan.success[target].1 >= delta - SUCCESS_TOLERANCE,
            "{name}"
        );
        assert!(plan.pose_meets_delta[target].1, "{name}: target {target}");
        assert!(
            (plan.pose_success[target].1 - success).abs() < 1e-12,
            "{name}"
        );
    }
    plan
}

#[test]
fn every_shipped_scene_keeps_the_promise_at_its_poses() {
    let mut scenes = scenes_in("../instances/experiments");
    scenes.extend(scenes_in("../instances"));
    assert!(scenes.len() >= 54, "{} scenes", scenes.len());
    for path in scenes {
        let scene = Scene::from_file(&path).unwrap();
        assert_promise_kept(&path.display().to_string(), &scene);
    }
}

#[test]
fn generated_rows_keep_the_promise_at_their_poses() {
    let mut planned = 0;
    for (seed, density, pattern) in [
        (1, 5.0, FieldPattern::Thomas),
        (2, 7.0, FieldPattern::Thomas),
        (3, 4.0, FieldPattern::Uniform),
        (4, 6.0, FieldPattern::Uniform),
    ] {
        let field = generate_field(&FieldSpec {
            length: 3.0,
            width: 1.0,
            density,
            pattern,
            seed,
        })
        .unwrap();
        for cycle in cycles(&field) {
            let scene = cycle.scene(&field);
            let plan = assert_promise_kept(&scene.name, &scene);
            planned += usize::from(!plan.stops.is_empty());
        }
    }
    assert!(planned >= 8, "only {planned} views with weeds");
}

/// A cut-down copy of the old code's instance: one coverage entry per
/// positive region average (eq. (10)), as every plan was made before the
/// coverage model existed.
fn average_coverage(partition: &Partition) -> Vec<Vec<(usize, f64)>> {
    partition
        .probabilities
        .iter()
        .map(|row| {
            row.iter()
                .enumerate()
                .filter(|&(_, &probability)| probability > 0.0)
                .map(|(region, &probability)| (region, probability))
                .collect()
        })
        .collect()
}

#[test]
fn the_region_average_model_builds_the_papers_instance() {
    for path in scenes_in("../instances") {
        let scene = Scene::from_file(&path)
            .unwrap()
            .with_coverage_model(CoverageModel::RegionAverage);
        let map = ReachabilityMap::initial(&scene, &Deadline::none()).unwrap();
        let built = build_instance(&Request::initial(&scene, &map), &Deadline::none()).unwrap();
        let expected = average_coverage(&built.partition);
        for (target, cover) in built.instance.targets().iter().zip(expected) {
            assert_eq!(target.demand, Demand::Probability(scene.planning.delta));
            assert_eq!(target.cover, cover, "{}", path.display());
        }
        // The default model counts the minima, which are at most the
        // averages and are what the pose search can promise.
        let pose = Scene::from_file(&path).unwrap();
        let built = build_instance(&Request::initial(&pose, &map), &Deadline::none()).unwrap();
        let partition = &built.partition;
        for (row, least) in partition.probabilities.iter().zip(&partition.minima) {
            for (&average, &least) in row.iter().zip(least) {
                assert!(least <= average && (least > 0.0) == (average > 0.0));
            }
        }
    }
}

/// The plans of the old code (commit d731f17, `rhtp plan --json
/// [--partition paper]`, when the region averages were the only model),
/// where a pose lies below delta (the paper partition) or the two models
/// plan differently (the last two): scene, partition, stops, energy, and
/// each target's success at the poses. The region-average model must give
/// them again. (All 54 shipped scenes under both partitions were compared
/// with the old binary field by field when the model was introduced: equal.)
const OLD_PLANS: &[(&str, Refinement, usize, f64, &[f64])] = &[
    (
        "../instances/paper-example-4.rhtp",
        Refinement::Paper,
        3,
        6.2400409174271925,
        &[
            0.7567361075227503,
            0.8064771109584983,
            0.5493299380394334,
            0.5901443400294647,
        ],
    ),
    (
        "../instances/scene-4.rhtp",
        Refinement::Paper,
        3,
        6.240264057506311,
        &[
            0.9904554854360975,
            0.9963968703140632,
            0.946356775861679,
            0.6662736970056852,
        ],
    ),
    (
        "../instances/scene-6.rhtp",
        Refinement::Paper,
        3,
        6.240142421595525,
        &[
            0.5236643782548647,
            0.7145529468511387,
            0.713268497772588,
            0.9598396503069113,
            0.810968358041596,
            0.7864749590756579,
        ],
    ),
    (
        "../instances/experiments/density-4-02.rhtp",
        Refinement::Paper,
        3,
        6.240305027276392,
        &[
            0.8810767562406039,
            0.9081313224946769,
            0.8835788271262641,
            0.6525318539614666,
        ],
    ),
    (
        "../instances/experiments/density-6-01.rhtp",
        Refinement::Paper,
        3,
        6.2401612401228315,
        &[
            0.37477760039569785,
            0.4506172838886945,
            0.5609736351425693,
            0.3893628624333543,
            0.3629192187722796,
            0.4234959594187345,
        ],
    ),
    (
        "../instances/experiments/density-5-11.rhtp",
        Refinement::Levels,
        2,
        5.240310609470985,
        &[
            0.8018936565781745,
            0.7614591784696462,
            0.7216167465864985,
            0.968930025202613,
            0.9091362933401612,
        ],
    ),
    (
        "../instances/experiments/density-6-02.rhtp",
        Refinement::Levels,
        2,
        5.240165415656232,
        &[
            0.703357243965592,
            0.8680143208014325,
            0.7388274082448846,
            0.914360732065324,
            0.8235467833769045,
            0.7132684189581732,
        ],
    ),
];

/// Exact to rounding: the old and the new code compute the same numbers in
/// the same order.
const REPRODUCTION_TOLERANCE: f64 = 1e-12;

#[test]
fn the_region_average_model_reproduces_the_old_plans() {
    let mut below = 0;
    for &(file, refinement, stops, energy, at_poses) in OLD_PLANS {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
        let scene = Scene::from_file(&path)
            .unwrap()
            .with_refinement(refinement)
            .with_coverage_model(CoverageModel::RegionAverage);
        let plan = plan_scene(&scene, &Settings::default()).unwrap();
        assert_eq!(plan.coverage_model, CoverageModel::RegionAverage);
        assert_eq!(plan.stops.len(), stops, "{file}");
        assert!(
            (plan.energy - energy).abs() < REPRODUCTION_TOLERANCE,
            "{file}: {}",
            plan.energy
        );
        assert_eq!(plan.pose_success.len(), at_poses.len());
        for (&(target, success), &old) in plan.pose_success.iter().zip(at_poses) {
            assert!(
                (success - old).abs() < REPRODUCTION_TOLERANCE,
                "{file}: target {target}"
            );
            let meets = success >= scene.planning.delta;
            assert_eq!(plan.pose_meets_delta[target].1, meets, "{file}");
            below += usize::from(!meets);
        }
        // The region averages keep their promise, as before.
        for &(_, success) in &plan.success {
            assert!(
                success >= scene.planning.delta - SUCCESS_TOLERANCE,
                "{file}"
            );
        }
    }
    assert!(
        below >= 5,
        "the old plans had targets below delta at the poses"
    );
}

#[test]
fn where_the_models_differ_the_pose_model_counts_the_minima() {
    // density-6-02 at the levels partition: the old plan's poses met delta
    // by where they fell, not by what it counted on (its region minima give
    // target 4 only 0.624); the pose model's plan is another one, which the
    // region minima alone bring to delta.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(OLD_PLANS[6].0);
    let scene = Scene::from_file(&path).unwrap();
    let average = scene
        .clone()
        .with_coverage_model(CoverageModel::RegionAverage);
    let old = plan_scene(&average, &Settings::default()).unwrap();
    let by_minima = |plan: &Plan, target: usize| {
        joint_success(plan.stops.iter().flat_map(|stop| {
            stop.region_minima
                .iter()
                .filter(move |entry| entry.0 == target)
                .map(|entry| entry.1)
        }))
    };
    assert!(by_minima(&old, 4) < 0.63, "{}", by_minima(&old, 4));
    let plan = assert_promise_kept("density-6-02", &scene);
    assert_eq!(plan.coverage_model, CoverageModel::Pose);
    assert!(
        (plan.energy - OLD_PLANS[6].3).abs() > 1e-6,
        "{}",
        plan.energy
    );
    for target in 0..scene.targets.len() {
        assert!(by_minima(&plan, target) >= scene.planning.delta - SUCCESS_TOLERANCE);
    }
    for stop in &plan.stops {
        for (&(target, average), (&(_, least), &(_, pose))) in stop
            .targets
            .iter()
            .zip(stop.region_minima.iter().zip(&stop.pose_probabilities))
        {
            assert!(least <= pose && least <= average, "target {target}");
        }
    }
}

#[test]
fn a_scene_the_pose_model_cannot_plan_is_a_one_line_error_naming_the_model() {
    // The paper partition averages whole supports: the averages of
    // paper-example-4 can be planned (above), their minima cannot.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../instances/paper-example-4.rhtp");
    let scene = Scene::from_file(&path)
        .unwrap()
        .with_refinement(Refinement::Paper);
    let error = plan_scene(&scene, &Settings::default()).unwrap_err();
    assert!(
        matches!(
            error,
            PlanError::Infeasible {
                target: 0,
                model: CoverageModel::Pose,
                ..
            }
        ),
        "{error:?}"
    );
    let message = error.to_string();
    for part in [
        "infeasible scene: target 0 reaches at best probability 0.1537",
        "planning.coverage_model = \"pose\"",
        "below delta = 0.7 (partition: paper)",
        "planning.coverage_model = \"region-average\"",
    ] {
        assert!(message.contains(part), "{part:?} missing from: {message}");
    }
    assert!(!message.contains('\n'));
}

fn scene_error(planning: &str) -> String {
    let text = format!(
        "name = \"x\"\n[field]\nmin = [0.0, 0.0]\nmax = [1.0, 1.0]\n[planning]\n{planning}\n\
         [[targets]]\ncenter = [0.5, 0.5]\nradius = 0.2\n"
    );
    Scene::from_toml(&text, Path::new("bad.rhtp"))
        .unwrap_err()
        .to_string()
}

#[test]
fn bad_coverage_models_name_the_file_the_field_and_the_value() {
    let message = scene_error("coverage_model = \"average\"");
    assert_eq!(
        message,
        "bad.rhtp: planning.coverage_model = \"average\": expected \"pose\" (every stop's \
         pose meets delta) or \"region-average\" (the paper's)"
    );
    let message = scene_error("coverage_model = \"Pose\"");
    assert!(
        message.contains("planning.coverage_model = \"Pose\""),
        "{message}"
    );
    // A value of the wrong type is the TOML reader's error, with its line
    // and column, as for every key.
    let message = scene_error("coverage_model = 3");
    assert!(
        message.starts_with("bad.rhtp: line 6, column 18") && message.contains("expected a string"),
        "{message}"
    );
}

#[test]
fn the_coverage_model_is_read_and_written_back() {
    let text = "name = \"x\"\n[field]\nmin = [0.0, 0.0]\nmax = [1.0, 1.0]\n[planning]\n\
                coverage_model = \"region-average\"\n[[targets]]\ncenter = [0.5, 0.5]\nradius = 0.2\n";
    let scene = Scene::from_toml(text, Path::new("x.rhtp")).unwrap();
    assert_eq!(scene.planning.coverage_model, CoverageModel::RegionAverage);
    let again = Scene::from_toml(&scene.to_toml(), Path::new("again.rhtp")).unwrap();
    assert_eq!(again, scene);
    // The default is not written, so generated scenes keep their files.
    let default = scene.with_coverage_model(CoverageModel::Pose);
    assert!(!default.to_toml().contains("coverage_model"));
    assert_eq!(
        Scene::from_toml(&default.to_toml(), Path::new("default.rhtp")).unwrap(),
        default
    );
}
