//! Criterion benchmarks on small, medium and RHTP-sized instances (the size
//! is in each bench name): one cold relaxation solve of the root model per
//! backend, one round of subtour separation at the root relaxation's
//! solution, and one full solve with the default settings. Generated
//! instances and the reference files of `instances/reference` run.

mod common;

use covertour::cuts::separate_subtours;
use covertour::formulation::Formulation;
use covertour::relax::{
    DualSimplexBackend, InteriorPointBackend, Relaxation, RelaxationOutcome, SimplexBackend,
};
use covertour::{solve, Settings};
use criterion::{criterion_group, criterion_main, Criterion};

fn relaxation_and_separation(criterion: &mut Criterion) {
    let mut group = criterion.benchmark_group("root");
    for named in common::sized_instances() {
        let formulation = Formulation::new(&named.instance);
        let columns = formulation.model.column_count();
        let label = format!("{}, {columns} columns", named.label);
        group.bench_function(format!("relaxation simplex: {label}"), |bench| {
            bench.iter(|| SimplexBackend::new().solve(&formulation.model))
        });
        group.bench_function(format!("relaxation dual simplex: {label}"), |bench| {
            bench.iter(|| DualSimplexBackend::new().solve(&formulation.model))
        });
        if named.label.starts_with("rhtp") {
            group.bench_function(format!("relaxation interior point: {label}"), |bench| {
                bench.iter(|| InteriorPointBackend::new().solve(&formulation.model))
            });
        }
        let RelaxationOutcome::Optimal { values, .. } =
            SimplexBackend::new().solve(&formulation.model)
        else {
            eprintln!(
                "SKIPPED: separation on {}: the root relaxation did not solve",
                named.label
            );
            continue;
        };
        group.bench_function(format!("subtour separation: {}", named.label), |bench| {
            bench.iter(|| separate_subtours(&formulation, &values, true, 50))
        });
    }
    group.finish();
}

fn full_solves(criterion: &mut Criterion) {
    let mut group = criterion.benchmark_group("solve");
    group.sample_size(10);
    for named in common::sized_instances() {
        group.bench_function(format!("full solve: {}", named.label), |bench| {
            bench.iter(|| solve(&named.instance, &Settings::default()))
        });
    }
    group.finish();
}

criterion_group!(benches, relaxation_and_separation, full_solves);
criterion_main!(benches);
