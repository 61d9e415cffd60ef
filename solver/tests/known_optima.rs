//! Known optima: every instance of `instances/reference/{tsplib,gtsplib,rhtp}`
//! (shipped with the repository) is solved to proven optimality with exactly
//! the value of its `optimal.tsv` (for a `best_known` value: no worse than
//! it).

use std::path::{Path, PathBuf};

use covertour::{io, solve, Settings, Status};

/// Relative tolerance when comparing a real-valued optimum with the table
/// (the RHTP values are printed with 9 decimals).
const VALUE_TOLERANCE: f64 = 1e-6;

fn refdata() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../instances/reference")
}

struct Row {
    name: String,
    value: f64,
    proven: bool,
}

fn table(folder: &Path, value_column: &str) -> Vec<Row> {
    let text = std::fs::read_to_string(folder.join("optimal.tsv")).expect("optimal.tsv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split('\t').collect();
    let value_index = header
        .iter()
        .position(|&c| c == value_column)
        .expect("value column");
    let status_index = header.iter().position(|&c| c == "status");
    lines
        .filter(|line| !line.trim().is_empty())
        .map(|line| {
            let cells: Vec<&str> = line.split('\t').collect();
            Row {
                name: cells[0].to_string(),
                value: cells[value_index].parse().expect("value"),
                proven: status_index.is_none_or(|index| cells[index] != "best_known"),
            }
        })
        .collect()
}

fn check_folder(folder: &str, value_column: &str, extension: &str) {
    let folder_path = refdata().join(folder);
    let rows = table(&folder_path, value_column);
    assert!(!rows.is_empty());
    let mut failures = Vec::new();
    for row in rows {
        let file = folder_path.join(format!("{}.{extension}", row.name));
        let instance = io::read_instance_file(&file).expect("readable instance");
        let solution = solve(&instance, &Settings::default()).expect("valid settings");
        let objective = solution.objective.unwrap_or(f64::NAN);
        eprintln!(
            "{:<28} {:>8} nodes  expected {:>14.6}  got {:>14.6}  {:?}  {} B&B nodes  {:.3} s",
            row.name,
            instance.node_count(),
            row.value,
            objective,
            solution.status,
            solution.stats.nodes,
            solution.stats.time_seconds
        );
        instance.check_route(&solution.route).expect("legal route");
        let tolerance = VALUE_TOLERANCE * row.value.abs().max(1.0);
        let agrees = if row.proven {
            (objective - row.value).abs() <= tolerance
        } else {
            objective <= row.value + tolerance
        };
        if solution.status != Status::Optimal || !agrees {
            failures.push(format!(
                "{}: {:?} {objective} vs {}",
                row.name, solution.status, row.value
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn tsplib_optima() {
    check_folder("tsplib", "optimum", "tsp");
}

#[test]
fn gtsplib_optima() {
    check_folder("gtsplib", "optimum", "gtsp");
}

#[test]
fn rhtp_optima() {
    check_folder("rhtp", "value", "json");
}
