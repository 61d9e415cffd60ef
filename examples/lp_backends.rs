//! Micro-benchmark of the relaxation backends on real root LPs: a cold solve
//! of the root relaxation, then the root cutting loop (subtour cuts added
//! round by round, each round one warm re-solve), then warm re-solves after
//! fixing a fractional column to 0 and back. Every backend sees the same
//! sequence of models (the cuts come from the dual simplex's points):
//! microlp, the dual simplex over every column, and the dual simplex from
//! the search's candidate edges with pricing.
//!
//! ```sh
//! cargo run --release --example lp_backends -- instances/reference/rhtp/partition-levels-scene-6.json instances/reference/tsplib/kroA100.tsp
//! ```

use std::time::Instant;

use covertour::cuts::separate_subtours;
use covertour::formulation::Formulation;
use covertour::io;
use covertour::relax::{
    DualSimplexBackend, LpModel, Relaxation, RelaxationOutcome, SimplexBackend,
};

/// Makes a fresh backend.
type Factory = Box<dyn Fn() -> Box<dyn Relaxation>>;

/// Cut rounds of the measured loop.
const ROUNDS: usize = 30;

fn bound_of(outcome: &RelaxationOutcome) -> f64 {
    match outcome {
        RelaxationOutcome::Optimal { bound, .. } => *bound,
        RelaxationOutcome::Infeasible => f64::INFINITY,
        RelaxationOutcome::Unreliable(_) | RelaxationOutcome::Stopped(_) => f64::NAN,
    }
}

fn main() {
    let files: Vec<String> = std::env::args().skip(1).collect();
    if files.is_empty() {
        eprintln!("usage: lp_backends FILE...");
        std::process::exit(1);
    }
    for file in files {
        let instance = io::read_instance_file(std::path::Path::new(&file)).expect("instance");
        let formulation = Formulation::new(&instance);
        // The sequence of models: root, then root plus the cuts of each round.
        let mut models: Vec<LpModel> = vec![formulation.model.clone()];
        let mut driver = DualSimplexBackend::new();
        let mut model = formulation.model.clone();
        let mut values = match driver.solve(&model) {
            RelaxationOutcome::Optimal { values, .. } => values,
            other => panic!("root relaxation: {other:?}"),
        };
        for _ in 0..ROUNDS {
            let cuts = separate_subtours(&formulation, &values, true, 50);
            if cuts.is_empty() {
                break;
            }
            model.rows.extend(cuts.into_iter().map(|(_, row, _)| row));
            models.push(model.clone());
            values = match driver.solve(&model) {
                RelaxationOutcome::Optimal { values, .. } => values,
                other => panic!("cut round: {other:?}"),
            };
        }
        let fractional = (formulation.node_count..model.column_count())
            .find(|&column| values[column] > 0.1 && values[column] < 0.9)
            .unwrap_or(formulation.node_count);
        println!(
            "{}: {} columns, root {} rows, {} cut rounds, final {} rows",
            instance.name(),
            model.column_count(),
            formulation.model.rows.len(),
            models.len() - 1,
            model.rows.len()
        );
        // The default candidate set of the search (10 cheapest neighbours).
        let candidates = formulation.candidate_columns(10);
        let backends: Vec<(&str, Factory)> = vec![
            ("microlp", Box::new(|| Box::new(SimplexBackend::new()))),
            (
                "dual simplex",
                Box::new(|| Box::new(DualSimplexBackend::new())),
            ),
            (
                "dual+pricing",
                Box::new(move || match candidates.clone() {
                    Some(flags) => Box::new(DualSimplexBackend::with_candidates(flags)),
                    None => Box::new(DualSimplexBackend::new()),
                }),
            ),
        ];
        for (name, make) in backends {
            let mut backend = make();
            let clock = Instant::now();
            let root = backend.solve(&models[0]);
            let cold = clock.elapsed().as_secs_f64();
            let clock = Instant::now();
            let mut last = root.clone();
            for next in &models[1..] {
                last = backend.solve(next);
            }
            let rounds = clock.elapsed().as_secs_f64();
            let per_round = rounds / (models.len() - 1).max(1) as f64;
            let mut fixed = model.clone();
            fixed.lower[fractional] = 0.0;
            fixed.upper[fractional] = 0.0;
            let clock = Instant::now();
            let after_fix = backend.solve(&fixed);
            let fix_time = clock.elapsed().as_secs_f64();
            let clock = Instant::now();
            let back = backend.solve(&model);
            let release_time = clock.elapsed().as_secs_f64();
            println!(
                "  {name:>12}: cold root {:8.2} ms (bound {:.6})  cut rounds {:8.2} ms total, {:7.2} ms each (bound {:.6})  fix {:7.2} ms (bound {:.6})  release {:7.2} ms (bound {:.6})",
                cold * 1e3,
                bound_of(&root),
                rounds * 1e3,
                per_round * 1e3,
                bound_of(&last),
                fix_time * 1e3,
                bound_of(&after_fix),
                release_time * 1e3,
                bound_of(&back),
            );
        }
    }
}
