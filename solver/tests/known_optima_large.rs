//! Known optima of the TSPLIB and GTSPLIB instances of 150 to 442 nodes
//! (`instances/tsplib`, issue 14): every row of `optimal.tsv` names a
//! readable file of its size, and the engine reproduces the optimum of the
//! instances it proves within a second or two (the others are measured by
//! `covertour bench`, docs/measurements.md, not in tests).

use std::path::{Path, PathBuf};

use covertour::{io, solve, Settings, Status};

/// The rows checked by solving: the quick ones, TSPs and GTSPs (every node
/// of a TSP is mandatory, so its subtour separation tries the phase cuts
/// of the shrunk global minimum cut before the maximum flows).
const SOLVED_HERE: [&str; 7] = [
    "ch150",
    "u159",
    "pr226",
    "pr264",
    "a280",
    "lin318",
    "30kroA150",
];

fn folder() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../instances/tsplib")
}

struct Row {
    name: String,
    file: String,
    nodes: usize,
    clusters: Option<usize>,
    optimum: f64,
}

fn rows() -> Vec<Row> {
    let text = std::fs::read_to_string(folder().join("optimal.tsv")).expect("optimal.tsv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split('\t').collect();
    let column = |name: &str| {
        header
            .iter()
            .position(|&cell| cell == name)
            .unwrap_or_else(|| panic!("column {name}"))
    };
    let (name, file, nodes, clusters, optimum) = (
        column("name"),
        column("file"),
        column("nodes"),
        column("clusters"),
        column("optimum"),
    );
    lines
        .filter(|line| !line.trim().is_empty())
        .map(|line| {
            let cells: Vec<&str> = line.split('\t').collect();
            Row {
                name: cells[name].to_string(),
                file: cells[file].to_string(),
                nodes: cells[nodes].parse().expect("nodes"),
                clusters: cells[clusters].parse().ok(),
                optimum: cells[optimum].parse().expect("optimum"),
            }
        })
        .collect()
}

#[test]
fn every_row_names_a_readable_file_of_its_size() {
    let rows = rows();
    assert_eq!(rows.len(), 38);
    for row in &rows {
        let instance = io::read_instance_file(&folder().join(&row.file)).expect("readable");
        assert_eq!(instance.node_count(), row.nodes, "{}", row.name);
        let clusters = instance.targets().len();
        match row.clusters {
            Some(count) => assert_eq!(clusters, count, "{}", row.name),
            None => assert_eq!(clusters, 0, "{}", row.name),
        }
    }
}

#[test]
fn quick_instances_reproduce_their_optima() {
    let rows = rows();
    let mut failures = Vec::new();
    for name in SOLVED_HERE {
        let row = rows.iter().find(|row| row.name == name).expect("row");
        let instance = io::read_instance_file(&folder().join(&row.file)).expect("readable");
        let solution = solve(&instance, &Settings::default()).expect("valid settings");
        let objective = solution.objective.unwrap_or(f64::NAN);
        eprintln!(
            "{:<12} expected {:>8}  got {:>10.1}  {:?}  {} B&B nodes  {:.2} s",
            row.name,
            row.optimum,
            objective,
            solution.status,
            solution.stats.nodes,
            solution.stats.time_seconds
        );
        instance.check_route(&solution.route).expect("legal route");
        if solution.status != Status::Optimal || (objective - row.optimum).abs() > 1e-6 {
            failures.push(format!("{}: {:?} {objective}", row.name, solution.status));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
