//! Criterion benchmarks of whole `rhtp` plans of the paper's 1 m x 1 m
//! scenes: the seven 7-weed scenes at 1 cm (`instances/row-7.rhtp` and
//! `instances/experiments/density-7-0x.rhtp` with the resolution set to
//! 0.01 m, the scenes of issue 11's 10 ms target) and the obstacle scenes
//! at 2 cm (issue 18's 20 ms target), planned as `rhtp plan` plans them.
//! Each iteration builds the reachability map, the partition, the
//! distances, solves and finds the poses. A change that makes the solver
//! spend its time elsewhere on these instances (as 500 heuristic rounds
//! before a proof that takes no time once did, silently, for a merge)
//! shows here.

use std::path::Path;

use covertour::Settings;
use criterion::{criterion_group, criterion_main, Criterion};
use rhtp::plan::plan_scene;
use rhtp::scene::Scene;

/// The scenes: file, and the resolution to plan them at (`None`: their own).
const SCENES: &[(&str, Option<f64>)] = &[
    ("instances/row-7.rhtp", Some(0.01)),
    ("instances/experiments/density-7-01.rhtp", Some(0.01)),
    ("instances/experiments/density-7-02.rhtp", Some(0.01)),
    ("instances/experiments/density-7-03.rhtp", Some(0.01)),
    ("instances/experiments/density-7-04.rhtp", Some(0.01)),
    ("instances/experiments/density-7-05.rhtp", Some(0.01)),
    ("instances/experiments/density-7-06.rhtp", Some(0.01)),
    ("instances/obstacles-3.rhtp", None),
    ("instances/obstacles-3-small.rhtp", None),
];

fn plans(criterion: &mut Criterion) {
    let mut group = criterion.benchmark_group("plan");
    // What `rhtp plan` hands the solver: the enumeration without a budget.
    let settings = Settings::default().with_enumeration_budget(u64::MAX);
    for &(file, resolution) in SCENES {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
        let mut scene = Scene::from_file(&path).unwrap_or_else(|error| panic!("{file}: {error}"));
        if let Some(resolution) = resolution {
            scene.planning.resolution = resolution;
        }
        let name = path
            .file_stem()
            .and_then(|stem| stem.to_str())
            .unwrap_or(file);
        let label = format!("rhtp plan: {name} at {} m", scene.planning.resolution);
        group.bench_function(label, |bench| {
            bench.iter(|| plan_scene(&scene, &settings).expect("the scene plans"))
        });
    }
    group.finish();
}

criterion_group!(benches, plans);
criterion_main!(benches);
