//! Helpers shared by the rhtp integration tests (each test file uses some
//! of them, so the others would count as dead code there).
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use rhtp::scene::Scene;

/// The `.rhtp` scenes of a folder given relative to the rhtp crate, sorted.
pub fn scenes_in(folder: &str) -> Vec<PathBuf> {
    let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join(folder);
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(&folder)
        .unwrap()
        .map(|entry| entry.unwrap().path())
        .filter(|path| path.extension().is_some_and(|ext| ext == "rhtp"))
        .collect();
    scenes.sort();
    scenes
}

/// The one-line error of a scene text read as `bad.rhtp`; panics if the
/// scene is accepted.
pub fn error_of(text: &str) -> String {
    match Scene::from_toml(text, Path::new("bad.rhtp")) {
        Ok(_) => panic!("the scene was accepted:\n{text}"),
        Err(error) => error.to_string(),
    }
}

/// Asserts that an error message starts with the file name, is one line and
/// contains every part (the field and the value).
pub fn assert_names(message: &str, parts: &[&str]) {
    assert!(
        message.starts_with("bad.rhtp: "),
        "no file name in: {message}"
    );
    assert!(!message.contains('\n'), "more than one line: {message}");
    for part in parts {
        assert!(message.contains(part), "{part:?} missing from: {message}");
    }
}

/// A field spec of a row 1 m wide.
pub fn field_spec(
    length: f64,
    density: f64,
    pattern: rhtp::field::FieldPattern,
    seed: u64,
) -> rhtp::field::FieldSpec {
    rhtp::field::FieldSpec {
        length,
        width: 1.0,
        density,
        pattern,
        seed,
    }
}

/// A generated scene written and read back as `rhtp generate-field` does
/// (so that a test runs on a valid scene file); it must read back equal.
pub fn round_trip(scene: Scene) -> Scene {
    let again = Scene::from_toml(&scene.to_toml(), Path::new("field.rhtp")).unwrap();
    assert_eq!(again, scene, "a generated field must round-trip");
    again
}

/// A whole field run on a pool of `threads` threads, default settings.
pub fn run_in_pool(
    scene: &Scene,
    samples: usize,
    seed: u64,
    threads: usize,
) -> rhtp::field::FieldRun {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| {
            rhtp::field::run(
                scene,
                samples,
                seed,
                &rhtp::simulate::SimulationSettings::default(),
                &|| {},
            )
        })
}

/// Asserts that every weed of `scene` is planned in exactly one cycle of
/// the run and that every run ended `ok` with no weed left unflamed.
pub fn assert_each_weed_in_one_cycle_and_flamed(scene: &Scene, field_run: &rhtp::field::FieldRun) {
    let mut planned: Vec<usize> = field_run
        .cycles
        .iter()
        .flat_map(|cycle| cycle.targets.iter().copied())
        .collect();
    planned.sort_unstable();
    assert_eq!(planned, (0..scene.targets.len()).collect::<Vec<_>>());
    for cycle_run in &field_run.runs {
        assert_eq!(cycle_run.status, rhtp::experiment::RunStatus::Ok);
        assert_eq!(cycle_run.outcome.unflamed, 0, "{cycle_run:?}");
    }
}
