//! Reads every reference file in `instances/reference` (shipped with the
//! repository) and checks known values: TSPLIB distances, optimal tour
//! lengths recomputed by dynamic programming on the small instances, GTSP
//! clusters, and lossless JSON round trips.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use covertour::io::{read_instance_file, read_json_str, to_json_string};
use covertour::model::{Demand, RouteKind};
use covertour::Instance;

const REFDATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../instances/reference");

fn refdata() -> Option<PathBuf> {
    let path = PathBuf::from(REFDATA);
    assert!(path.is_dir(), "reference data not found at {REFDATA}");
    Some(path)
}

fn files_with_extension(directory: &Path, extension: &str) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(directory)
        .unwrap()
        .map(|entry| entry.unwrap().path())
        .filter(|path| path.extension().and_then(|e| e.to_str()) == Some(extension))
        .collect();
    files.sort();
    files
}

/// `name -> row` of a tab-separated table with a header line.
fn table(path: &Path) -> HashMap<String, HashMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split('\t').collect();
    lines
        .filter(|line| !line.trim().is_empty())
        .map(|line| {
            let row: HashMap<String, String> = header
                .iter()
                .zip(line.split('\t'))
                .map(|(key, value)| (key.to_string(), value.to_string()))
                .collect();
            (row["name"].clone(), row)
        })
        .collect()
}

fn read(path: &Path) -> Instance {
    read_instance_file(path).unwrap_or_else(|error| panic!("{error}"))
}

fn assert_same(first: &Instance, second: &Instance) {
    assert_eq!(first.name(), second.name());
    assert_eq!(first.route(), second.route());
    assert_eq!(first.nodes(), second.nodes());
    assert_eq!(first.travel_weight(), second.travel_weight());
    assert_eq!(first.distance_spec(), second.distance_spec());
    assert_eq!(first.targets(), second.targets());
    let count = first.node_count();
    for row in 0..count {
        for column in 0..count {
            assert_eq!(first.distance(row, column), second.distance(row, column));
        }
    }
}

fn assert_json_round_trip(instance: &Instance) {
    let written = to_json_string(instance);
    let again = read_json_str(&written, "written.json").unwrap_or_else(|error| panic!("{error}"));
    assert_same(instance, &again);
}

/// Optimal closed tour length over all nodes (Held-Karp), n <= 20.
fn held_karp(instance: &Instance) -> f64 {
    let n = instance.node_count();
    let full = 1usize << (n - 1);
    let mut best = vec![f64::INFINITY; full * (n - 1)];
    for last in 1..n {
        best[(1 << (last - 1)) * (n - 1) + last - 1] = instance.distance(0, last);
    }
    for mask in 1..full {
        for last in 1..n {
            let here = best[mask * (n - 1) + last - 1];
            if mask & (1 << (last - 1)) == 0 || here.is_infinite() {
                continue;
            }
            for next in 1..n {
                if mask & (1 << (next - 1)) == 0 {
                    let slot = &mut best[(mask | 1 << (next - 1)) * (n - 1) + next - 1];
                    *slot = slot.min(here + instance.distance(last, next));
                }
            }
        }
    }
    (1..n)
        .map(|last| best[(full - 1) * (n - 1) + last - 1] + instance.distance(last, 0))
        .fold(f64::INFINITY, f64::min)
}

/// Optimal closed tour visiting exactly one node per cluster (DP over cluster
/// subsets, the tour anchored in cluster 0).
fn gtsp_dp(instance: &Instance) -> f64 {
    let clusters: Vec<Vec<usize>> = instance
        .targets()
        .iter()
        .map(|target| target.cover.iter().map(|entry| entry.0).collect())
        .collect();
    let m = clusters.len();
    let n = instance.node_count();
    let mut cluster_of = vec![0; n];
    for (index, members) in clusters.iter().enumerate() {
        for &node in members {
            cluster_of[node] = index;
        }
    }
    let full = 1usize << m;
    let mut overall = f64::INFINITY;
    for &start in &clusters[0] {
        let mut best = vec![f64::INFINITY; full * n];
        let only_cluster_zero = 1usize << cluster_of[start];
        best[only_cluster_zero * n + start] = 0.0;
        for mask in 1..full {
            for last in 0..n {
                let here = best[mask * n + last];
                if here.is_infinite() {
                    continue;
                }
                for next in 0..n {
                    let bit = 1 << cluster_of[next];
                    if mask & bit == 0 {
                        let slot = &mut best[(mask | bit) * n + next];
                        *slot = slot.min(here + instance.distance(last, next));
                    }
                }
            }
        }
        for last in 0..n {
            overall = overall.min(best[(full - 1) * n + last] + instance.distance(last, start));
        }
    }
    overall
}

#[test]
fn tsplib_files_read_with_known_values() {
    let Some(root) = refdata() else { return };
    let directory = root.join("tsplib");
    let optima = table(&directory.join("optimal.tsv"));
    let files = files_with_extension(&directory, "tsp");
    assert_eq!(files.len(), 18);
    for path in files {
        let instance = read(&path);
        let row = &optima[instance.name()];
        assert_eq!(
            instance.node_count().to_string(),
            row["n"],
            "{}",
            instance.name()
        );
        assert_eq!(instance.route(), RouteKind::DepotTour { depot: 0 });
        assert!(instance
            .nodes()
            .iter()
            .all(|node| node.mandatory && node.cost == 0.0));
        assert_eq!(instance.nodes()[0].label.as_deref(), Some("1"));
        assert!(instance.targets().is_empty());
        let identity: Vec<usize> = (0..instance.node_count()).collect();
        instance.check_route(&identity).unwrap();
        let optimum: f64 = row["optimum"].parse().unwrap();
        let identity_length = instance.route_travel(&identity);
        assert!(identity_length.is_finite() && identity_length >= optimum);
        if instance.node_count() <= 17 {
            assert_eq!(held_karp(&instance), optimum, "{}", instance.name());
        }
        assert_json_round_trip(&instance);
    }
}

#[test]
fn documented_tsplib_distances() {
    let Some(root) = refdata() else { return };
    let att48 = read(&root.join("tsplib/att48.tsp"));
    // Nodes 1 (6734, 1453), 2 (2233, 10), 3 (5530, 1424):
    // r = sqrt((4501^2 + 1443^2) / 10) = 1494.699 -> 1495, etc.
    assert_eq!(att48.distance(0, 1), 1495.0);
    assert_eq!(att48.distance(0, 2), 381.0);
    assert_eq!(att48.distance(1, 2), 1135.0);
    let gr17 = read(&root.join("tsplib/gr17.tsp"));
    assert_eq!(gr17.distance(1, 0), 633.0);
    assert_eq!(gr17.distance(0, 1), 633.0);
    assert_eq!(gr17.distance(16, 15), 336.0);
    assert_eq!(gr17.distance(16, 0), 121.0);
    let burma14 = read(&root.join("tsplib/burma14.tsp"));
    assert_eq!(burma14.name(), "burma14");
    assert_eq!(held_karp(&burma14), 3323.0);
}

#[test]
fn gtsplib_files_have_one_target_per_set() {
    let Some(root) = refdata() else { return };
    let directory = root.join("gtsplib");
    let optima = table(&directory.join("optimal.tsv"));
    let files = files_with_extension(&directory, "gtsp");
    assert_eq!(files.len(), 18);
    for path in files {
        let text = std::fs::read_to_string(&path).unwrap();
        let declared: usize = text
            .lines()
            .find_map(|line| line.trim().strip_prefix("GTSP_SETS"))
            .map(|rest| rest.trim_start_matches([' ', ':']).trim().parse().unwrap())
            .unwrap();
        let instance = read(&path);
        assert_eq!(instance.route(), RouteKind::FreeTour);
        assert_eq!(instance.targets().len(), declared, "{}", instance.name());
        let mut membership = vec![0; instance.node_count()];
        for target in instance.targets() {
            assert_eq!(target.demand, Demand::ExactlyOne);
            for &(node, probability) in &target.cover {
                assert_eq!(probability, 1.0);
                membership[node] += 1;
            }
        }
        assert!(
            membership.iter().all(|&count| count == 1),
            "{}",
            instance.name()
        );
        assert!(instance.nodes().iter().all(|node| !node.mandatory));
        if let Some(row) = optima.get(instance.name()) {
            if instance.node_count() <= 30 {
                let optimum: f64 = row["optimum"].parse().unwrap();
                assert_eq!(gtsp_dp(&instance), optimum, "{}", instance.name());
            }
        }
        assert_json_round_trip(&instance);
    }
}

#[test]
fn rhtp_json_files_round_trip() {
    let Some(root) = refdata() else { return };
    let directory = root.join("rhtp");
    let expected = table(&directory.join("optimal.tsv"));
    let files = files_with_extension(&directory, "json");
    assert_eq!(files.len(), 7);
    for path in files {
        let instance = read(&path);
        let stem = path.file_stem().unwrap().to_str().unwrap();
        let row = &expected[stem];
        assert_eq!(instance.node_count().to_string(), row["nodes"], "{stem}");
        assert_eq!(
            instance.targets().len().to_string(),
            row["targets"],
            "{stem}"
        );
        assert!(matches!(instance.route(), RouteKind::Path { .. }));
        assert_json_round_trip(&instance);
    }
}
