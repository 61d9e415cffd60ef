//! Criterion benchmarks: one relaxation solve per backend, subtour
//! separation, and full solves on small, medium and RHTP-sized instances
//! (the instance size is in each bench name). Instances come from
//! `../shared/refdata` when it is present; benches that need it say so and
//! are left out otherwise.

use std::path::Path;

use covertour::cuts::separate_subtours;
use covertour::formulation::Formulation;
use covertour::generate::random_instance;
use covertour::relax::{
    DualSimplexBackend, InteriorPointBackend, Relaxation, RelaxationOutcome, SimplexBackend,
};
use covertour::{io, solve, Instance, Settings};
use criterion::{criterion_group, criterion_main, Criterion};

fn shared(relative: &str) -> Option<Instance> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/refdata")
        .join(relative);
    if !path.exists() {
        eprintln!("skipping benches on {relative}: ../shared/refdata is absent");
        return None;
    }
    Some(io::read_instance_file(&path).expect("readable shared instance"))
}

fn relaxation(criterion: &mut Criterion) {
    let Some(instance) = shared("rhtp/rhtp-like-60-302.json") else {
        return;
    };
    let formulation = Formulation::new(&instance);
    let columns = formulation.model.column_count();
    criterion.bench_function(
        &format!("root relaxation simplex ({columns} columns)"),
        |bench| bench.iter(|| SimplexBackend::new().solve(&formulation.model)),
    );
    criterion.bench_function(
        &format!("root relaxation dual simplex ({columns} columns)"),
        |bench| bench.iter(|| DualSimplexBackend::new().solve(&formulation.model)),
    );
    criterion.bench_function(
        &format!("root relaxation interior point ({columns} columns)"),
        |bench| bench.iter(|| InteriorPointBackend::new().solve(&formulation.model)),
    );
    let mut backend = SimplexBackend::new();
    let RelaxationOutcome::Optimal { values, .. } = backend.solve(&formulation.model) else {
        panic!("the root relaxation of a valid instance solves");
    };
    criterion.bench_function(
        &format!("subtour separation ({} nodes)", instance.node_count()),
        |bench| bench.iter(|| separate_subtours(&formulation, &values, true, 50)),
    );
}

fn full_solves(criterion: &mut Criterion) {
    let mut group = criterion.benchmark_group("solve");
    group.sample_size(10);
    let small = random_instance(10, 1, 7);
    group.bench_function("random depot tour (10 nodes)", |bench| {
        bench.iter(|| solve(&small, &Settings::default()))
    });
    for (file, label) in [
        ("tsplib/att48.tsp", "TSP att48 (48 nodes)"),
        ("gtsplib/11eil51.gtsp", "GTSP 11eil51 (51 nodes)"),
        (
            "rhtp/rhtp-like-30-300.json",
            "RHTP rhtp-like-30-300 (32 nodes)",
        ),
        (
            "rhtp/partition-levels-scene-4.json",
            "RHTP partition-levels-scene-4 (37 nodes)",
        ),
    ] {
        if let Some(instance) = shared(file) {
            group.bench_function(label, |bench| {
                bench.iter(|| solve(&instance, &Settings::default()))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, relaxation, full_solves);
criterion_main!(benches);
