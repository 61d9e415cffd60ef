//! The experiment runner: reproducible for any thread count, typed
//! records, and the generated instance set as the issue describes it.

use rhtp::experiment::{
    density_scenes, plot_svg, records_csv, run, summarise, ExperimentScene, RunRecord, RunStatus,
};
use rhtp::simulate::SimulationSettings;

fn without_times(records: &[RunRecord]) -> Vec<RunRecord> {
    records
        .iter()
        .cloned()
        .map(|mut record| {
            record.outcome.planning_seconds = 0.0;
            record
        })
        .collect()
}

fn small_set() -> Vec<ExperimentScene> {
    density_scenes()
        .into_iter()
        .filter(|(name, _, _)| name.ends_with("-01"))
        .take(4)
        .map(|(_, density, scene)| ExperimentScene { scene, density })
        .collect()
}

#[test]
fn results_are_identical_for_one_and_two_threads() {
    let scenes = small_set();
    let settings = SimulationSettings::default();
    let mut outputs = Vec::new();
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let records = pool.install(|| run(&scenes, 6, 11, &settings, &|| {}));
        outputs.push(records_csv(&without_times(&records)));
    }
    assert_eq!(outputs[0], outputs[1]);
    let records_of_other_seed = run(&scenes, 6, 12, &settings, &|| {});
    assert_ne!(
        outputs[0],
        records_csv(&without_times(&records_of_other_seed)),
        "another seed draws other MPOIs"
    );
}

#[test]
fn every_run_flames_every_target_and_summaries_count_runs() {
    let scenes = small_set();
    let records = run(&scenes, 5, 3, &SimulationSettings::default(), &|| {});
    assert_eq!(records.len(), scenes.len() * 5 * 2);
    for record in &records {
        assert_eq!(record.status, RunStatus::Ok, "{record:?}");
        assert_eq!(record.outcome.unflamed, 0, "{record:?}");
    }
    let summary = summarise(&records, |record| record.density as f64);
    assert_eq!(summary.len(), scenes.len() * 2);
    for row in &summary {
        assert_eq!(row.runs, 5);
        assert!(row.energy.mean >= row.stops.mean + 1.0);
    }
}

#[test]
fn the_instance_set_has_fifty_scenes_with_fifteen_at_density_five() {
    let scenes = density_scenes();
    assert_eq!(scenes.len(), 50);
    assert_eq!(scenes.iter().filter(|entry| entry.1 == 5).count(), 15);
    for (name, density, scene) in &scenes {
        assert_eq!(scene.targets.len(), *density, "{name}");
        for target in &scene.targets {
            assert!(
                (0.0..=1.0).contains(&target.center.x) && (0.0..=1.0).contains(&target.center.y)
            );
            assert_eq!(target.radius, rhtp::experiment::DENSITY_SWEEP_RADIUS);
        }
    }
    // The shipped files are exactly the generated scenes.
    let folder = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../instances/experiments");
    for (name, _, scene) in &scenes {
        let shipped = rhtp::Scene::from_file(&folder.join(format!("{name}.rhtp"))).unwrap();
        assert_eq!(
            &shipped, scene,
            "{name}: regenerate with `rhtp generate-scenes`"
        );
    }
}

/// An experiment interrupted before its first complete run has nothing to
/// summarise: the figure is drawn with empty panels (this once never
/// returned: the axis range of no values was infinite).
#[test]
fn an_empty_summary_still_plots() {
    let svg = plot_svg(
        &summarise(&[], |record| record.density as f64),
        "x",
        "empty",
    )
    .expect("an empty figure");
    assert!(svg.contains("<svg"));
}
