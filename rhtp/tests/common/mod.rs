//! Helpers shared by the rhtp integration tests.

use std::path::{Path, PathBuf};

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
