//! The `covertour` command: JSON output, exit codes, one-line errors.

use std::path::Path;
use std::process::Command;

fn covertour() -> Command {
    Command::new(env!("CARGO_BIN_EXE_covertour"))
}

/// Fails with the command's stderr unless it exited successfully.
fn assert_succeeded(output: &std::process::Output) {
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
}

fn instance(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("instances")
        .join(name)
        .display()
        .to_string()
}

#[test]
fn solve_prints_a_json_solution() {
    let output = covertour()
        .args(["solve", &instance("tiny-path.json"), "--json"])
        .output()
        .unwrap();
    assert_succeeded(&output);
    let solution: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(solution["status"], "Optimal");
    let objective = solution["objective"].as_f64().unwrap();
    // Neither stop covers both targets alone: both are needed, in either
    // order, at cost 2 + 1.12 * (2 * sqrt(1.25) + 1).
    let expected = 2.0 + 1.12 * (2.0 * 1.25f64.sqrt() + 1.0);
    assert!(
        (objective - expected).abs() < 1e-9,
        "{objective} vs {expected}"
    );
    assert_eq!(solution["route"][0], 0);
}

#[test]
fn limits_are_a_status_not_an_error() {
    let output = covertour()
        .args([
            "solve",
            &instance("tiny-path.json"),
            "--json",
            "--node-limit",
            "0",
            "--no-enumeration",
        ])
        .output()
        .unwrap();
    assert!(output.status.success());
    let solution: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(solution["status"], "NodeLimit");
    assert!(
        solution["objective"].as_f64().is_some(),
        "the greedy incumbent is reported"
    );
}

#[test]
fn bad_input_is_a_one_line_error_naming_the_file() {
    let dir = std::env::temp_dir().join(format!("covertour-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("broken.tsp");
    std::fs::write(&file, "NAME: x\nTYPE: TSP\nDIMENSION: 3\nEDGE_WEIGHT_TYPE: EUC_2D\nNODE_COORD_SECTION\n1 0 0\n2 nan 1\n3 1 1\nEOF\n").unwrap();
    let output = covertour()
        .args(["solve", &file.display().to_string()])
        .output()
        .unwrap();
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("broken.tsp"), "{stderr}");
    let missing = covertour()
        .args(["solve", "/nonexistent/file.json"])
        .output()
        .unwrap();
    assert!(!missing.status.success());
}

fn scratch_dir(label: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("covertour-cli-{label}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn generate_is_seeded_and_export_writes_both_formats() {
    let dir = scratch_dir("generate");
    let mut texts = Vec::new();
    for (name, seed) in [
        ("first.json", "5"),
        ("second.json", "5"),
        ("third.json", "6"),
    ] {
        let file = dir.join(name);
        let output = covertour()
            .args([
                "generate",
                "--nodes",
                "9",
                "--targets",
                "3",
                "--density",
                "0.5",
                "--kind",
                "tour",
                "--seed",
                seed,
                "-o",
            ])
            .arg(&file)
            .output()
            .unwrap();
        assert_succeeded(&output);
        texts.push(std::fs::read_to_string(&file).unwrap());
    }
    assert_eq!(texts[0], texts[1], "same seed, same file");
    assert_ne!(texts[0], texts[2], "another seed, another instance");
    let instance = covertour::io::read_instance_file(&dir.join("first.json")).unwrap();
    assert_eq!(instance.node_count(), 9);
    assert_eq!(instance.targets().len(), 3);

    for (format, marker) in [("lp", "Subject To"), ("mps", "ENDATA")] {
        let out = dir.join(format!("model.{format}"));
        let output = covertour()
            .args(["export", "--format", format])
            .arg(dir.join("first.json"))
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        assert_succeeded(&output);
        let text = std::fs::read_to_string(&out).unwrap();
        assert!(text.contains(marker), "{format}: {text}");
        assert!(text.contains("deg0"), "{format}: degree rows");
    }
}

#[test]
fn generate_refuses_a_bad_density_in_one_line() {
    let dir = scratch_dir("bad-generate");
    let output = covertour()
        .args(["generate", "--nodes", "5", "--density", "1.5", "-o"])
        .arg(dir.join("x.json"))
        .output()
        .unwrap();
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("density = 1.5"), "{stderr}");
    assert!(!dir.join("x.json").exists());
}

/// The CSV columns that depend on the machine's speed.
const TIME_COLUMNS: [&str; 3] = ["time_s", "time_to_best_s", "primal_integral"];

/// The CSV without its time columns.
fn without_time_columns(text: &str) -> Vec<Vec<String>> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let keep: Vec<bool> = header
        .iter()
        .map(|name| !TIME_COLUMNS.contains(name))
        .collect();
    assert_eq!(
        keep.iter().filter(|&&kept| !kept).count(),
        TIME_COLUMNS.len(),
        "{header:?}"
    );
    std::iter::once(header.join(","))
        .chain(lines.map(str::to_string))
        .map(|line| {
            line.split(',')
                .zip(&keep)
                .filter(|(_, &kept)| kept)
                .map(|(value, _)| value.to_string())
                .collect()
        })
        .collect()
}

#[test]
fn bench_matrix_csv_is_reproducible_except_for_times() {
    let dir = scratch_dir("bench");
    let mut tables = Vec::new();
    for name in ["first.csv", "second.csv"] {
        let csv = dir.join(name);
        let output = covertour()
            .args([
                "bench",
                &instance("tiny-path.json"),
                &instance("partition-levels-scene-4.json"),
                "--node-selection",
                "best-bound,depth-first",
                "--heuristics",
                "on,off",
                "--time-limit",
                "60",
                "--csv",
            ])
            .arg(&csv)
            .output()
            .unwrap();
        assert_succeeded(&output);
        let stdout = String::from_utf8_lossy(&output.stdout).into_owned();
        assert!(
            stdout.contains("| instance | nodes | strategy |"),
            "{stdout}"
        );
        assert!(stdout.contains("shifted by 1 s"), "{stdout}");
        assert!(
            stdout.contains("| best-bound/reliability/dual-simplex/every-node/frac/no-heur/enum |"),
            "{stdout}"
        );
        tables.push(without_time_columns(
            &std::fs::read_to_string(&csv).unwrap(),
        ));
    }
    // A header and 2 instances x 2 node selections x 2 heuristics settings.
    assert_eq!(tables[0].len(), 1 + 8);
    assert_eq!(tables[0], tables[1]);
    let status = tables[0][0]
        .iter()
        .position(|name| name == "status")
        .unwrap();
    assert!(tables[0][1..].iter().all(|row| row[status] == "Optimal"));
    assert!(
        !std::fs::read_dir(&dir).unwrap().any(|entry| entry
            .unwrap()
            .file_name()
            .to_string_lossy()
            .contains(".tmp-")),
        "the temporary CSV is renamed away"
    );
}

#[test]
fn bench_keeps_the_readme_command_working() {
    let output = covertour()
        .args(["bench", &instance("tiny-path.json"), "--time-limit", "10"])
        .output()
        .unwrap();
    assert!(output.status.success());
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        stdout.contains(
            "| tiny-path | 4 | best-estimate/reliability/dual-simplex/every-node/frac/heur/enum | Optimal |"
        ),
        "{stdout}"
    );
}

/// The command line: `--node-limit 1` processes the root (its LP runs and
/// its bound is reported), and a root that proves the optimum says so.
#[test]
fn the_command_line_node_limit_of_one_solves_the_root() {
    let output = covertour()
        .args(["solve", "--json", "--no-enumeration", "--node-limit", "1"])
        .arg(instance("tiny-path.json"))
        .output()
        .unwrap();
    assert_succeeded(&output);
    let solution: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(solution["stats"]["nodes"], 1);
    assert!(solution["stats"]["lp_solves"].as_u64().unwrap() >= 1);
    assert!(solution["bound"].as_f64().is_some(), "{solution}");
    assert_eq!(solution["stats"]["unreliable_solves"], 0);
    assert!(solution["stats"]["backend_switches"]
        .as_array()
        .unwrap()
        .is_empty());
}

/// The solve log reads like an OR solver's: a header with the non-default
/// settings, a progress table, a summary with the gap and the per-plugin
/// statistics, and no Rust debug text.
#[test]
fn the_solve_log_has_a_header_a_table_and_a_summary() {
    let output = covertour()
        .args(["solve", "--time-limit", "30", "--no-enumeration"])
        .arg(instance("reference/tsplib/st70.tsp"))
        .output()
        .unwrap();
    assert_succeeded(&output);
    let log = String::from_utf8_lossy(&output.stderr);
    assert!(log.starts_with("covertour st70: 70 nodes"), "{log}");
    assert!(
        log.contains("settings: enumeration_budget = 0, time_limit = 30 s"),
        "{log}"
    );
    for column in [
        "time",
        "nodes",
        "open",
        "lp iter",
        "lp rows",
        "dual bound",
        "primal bound",
        "gap",
    ] {
        assert!(log.contains(column), "no column {column:?} in {log}");
    }
    // A root round line and an incumbent line.
    assert!(log.lines().any(|line| line.starts_with('r')), "{log}");
    assert!(log.lines().any(|line| line.starts_with('*')), "{log}");
    for line in [
        "status         optimal",
        "gap            0.00%",
        "subtour",
        "greedy-cover",
    ] {
        assert!(log.contains(line), "no {line:?} in {log}");
    }
    for debug in ["Some(", "None", "Settings {", "Optimal"] {
        assert!(!log.contains(debug), "debug text {debug:?} in {log}");
    }
    let summary = String::from_utf8_lossy(&output.stdout);
    assert!(summary.contains("status     optimal"), "{summary}");
    assert!(summary.contains("gap        0.0000%"), "{summary}");
    assert!(summary.contains("(1-based node ids)"), "{summary}");
}

/// `--tour` writes a TSPLIB TOUR file whose 1-based ids give the reported
/// objective, and a covertour-route/1 file for covertour/1 input.
#[test]
fn tour_files_hold_the_route_in_the_file_ids() {
    let directory = scratch_dir("tour");
    let tour = directory.join("burma14.tour");
    let file = instance("reference/tsplib/burma14.tsp");
    let output = covertour()
        .args(["solve", "--json", "--tour"])
        .arg(&tour)
        .arg(&file)
        .output()
        .unwrap();
    assert_succeeded(&output);
    let solution: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let text = std::fs::read_to_string(&tour).unwrap();
    assert!(
        text.contains("TYPE : TOUR") && text.contains("DIMENSION : 14"),
        "{text}"
    );
    let section = text.split("TOUR_SECTION").nth(1).expect("a tour section");
    let ids: Vec<i64> = section
        .split_whitespace()
        .take_while(|word| *word != "EOF")
        .map(|word| word.parse().unwrap())
        .collect();
    assert_eq!(ids.last(), Some(&-1));
    let route: Vec<usize> = ids[..ids.len() - 1]
        .iter()
        .map(|&id| usize::try_from(id - 1).unwrap())
        .collect();
    let mut sorted = route.clone();
    sorted.sort_unstable();
    assert_eq!(sorted, (0..14).collect::<Vec<_>>());
    let read = covertour::io::read_instance_file(Path::new(&file)).unwrap();
    let objective = solution["objective"].as_f64().unwrap();
    assert!((read.objective_of(&route) - objective).abs() < 1e-9);

    let route_file = directory.join("tiny.json");
    let output = covertour()
        .args(["solve", "--quiet", "--tour"])
        .arg(&route_file)
        .arg(instance("tiny-path.json"))
        .output()
        .unwrap();
    assert_succeeded(&output);
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&route_file).unwrap()).unwrap();
    assert_eq!(written["format"], "covertour-route/1");
    assert_eq!(written["status"], "optimal");
    assert_eq!(written["route"][0], 0);
}
