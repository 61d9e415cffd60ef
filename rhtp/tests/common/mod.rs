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
