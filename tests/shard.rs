//! `--shard K/N` and `rhtp merge`: the merged outputs of a sharded `field`
//! or `experiment` run are the unsharded run's, timing aside; bad shard
//! specs and shard files of different runs get one-line errors.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn rhtp() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rhtp"))
}

/// A fresh folder of this test process.
fn scratch(name: &str) -> PathBuf {
    let folder = std::env::temp_dir()
        .join(format!("rhtp-shard-{}", std::process::id()))
        .join(name);
    let _ = std::fs::remove_dir_all(&folder);
    std::fs::create_dir_all(&folder).unwrap();
    folder
}

/// Runs `rhtp` with `args`; it must succeed.
fn ok(args: &[&str]) -> Output {
    let output = rhtp().args(args).output().unwrap();
    assert!(
        output.status.success(),
        "rhtp {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

/// Runs `rhtp` with `args`; it must fail with one line on stderr that
/// holds every one of `needles`, and not panic.
fn fails(args: &[&str], needles: &[&str]) {
    let output = rhtp().args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        !output.status.success(),
        "rhtp {} succeeded",
        args.join(" ")
    );
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(
        stderr.trim_end().lines().count(),
        1,
        "not one line: {stderr}"
    );
    for needle in needles {
        assert!(stderr.contains(needle), "{needle:?} not in: {stderr}");
    }
}

fn text(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|error| panic!("{}: {error}", path.display()))
}

fn path(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// CSV text without its last column, which must be `timing`.
fn without_last_column(csv: &str, timing: &str) -> String {
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert!(header.ends_with(&format!(",{timing}")), "{header}");
    // The timing column is numeric: no quoted comma can follow it.
    std::iter::once(header)
        .chain(lines)
        .map(|line| &line[..line.rfind(',').unwrap()])
        .collect::<Vec<_>>()
        .join("\n")
}

/// A JSON value without its `plan_seconds` members, anywhere.
fn without_timing(value: &mut serde_json::Value) {
    match value {
        serde_json::Value::Object(members) => {
            members.remove("plan_seconds");
            members.values_mut().for_each(without_timing);
        }
        serde_json::Value::Array(items) => items.iter_mut().for_each(without_timing),
        _ => {}
    }
}

/// A small generated field: 3 m of row, 3 cycles.
fn small_field(folder: &Path) -> PathBuf {
    let scene = folder.join("field.rhtp");
    ok(&[
        "generate-field",
        "--length",
        "3",
        "--density",
        "2",
        "--seed",
        "2",
        "-o",
        path(&scene),
    ]);
    scene
}

/// Runs the `count` shards of `args` (in reverse order, one thread each)
/// into `folder` and answers their files, shuffled.
fn run_shards(args: &[&str], count: usize, folder: &Path) -> Vec<PathBuf> {
    for index in (1..=count).rev() {
        let shard = format!("{index}/{count}");
        let mut all = args.to_vec();
        all.extend(["--threads", "1", "--shard", &shard, "--out", path(folder)]);
        let output = ok(&all);
        let stdout = String::from_utf8_lossy(&output.stdout);
        assert!(
            stdout.contains(&format!("shard-{index}-of-{count}.json")),
            "{stdout}"
        );
    }
    let mut files: Vec<PathBuf> = (1..=count)
        .map(|index| folder.join(format!("shard-{index}-of-{count}.json")))
        .collect();
    files.rotate_left(count / 2);
    files
}

fn merge(files: &[PathBuf], extra: &[&str]) -> Output {
    let mut args = vec!["merge"];
    args.extend(files.iter().map(|file| path(file)));
    args.extend(extra);
    ok(&args)
}

#[test]
fn merged_field_shards_are_the_unsharded_run() {
    let folder = scratch("field");
    let scene = small_field(&folder);
    let run = ["field", path(&scene), "--samples", "2", "--seed", "5"];
    let whole = folder.join("whole");
    let mut args = run.to_vec();
    args.extend(["--threads", "2", "--json", "--out", path(&whole)]);
    let whole_json: serde_json::Value = serde_json::from_slice(&ok(&args).stdout).unwrap();
    let whole_runs = text(&whole.join("runs.csv"));
    // 3 cycles, 2 samples, 2 planners: 12 runs, and the field has weeds.
    assert_eq!(whole_runs.lines().count(), 1 + 12, "{whole_runs}");
    assert_eq!(whole_json["cycles"], 3);
    assert!(whole_json["targets"].as_u64().unwrap() > 0);
    // 3 shards of the 6 pairs; 8 shards, two of them empty.
    for count in [3, 8] {
        let shards = folder.join(format!("shards-{count}"));
        let files = run_shards(&run, count, &shards);
        let merged = shards.join("merged");
        let output = merge(&files, &["--json", "--out", path(&merged)]);
        let mut merged_json: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
        let mut expected_json = whole_json.clone();
        without_timing(&mut merged_json);
        without_timing(&mut expected_json);
        assert_eq!(merged_json, expected_json, "{count} shards");
        assert_eq!(
            without_last_column(&text(&merged.join("runs.csv")), "plan_seconds"),
            without_last_column(&whole_runs, "plan_seconds"),
            "{count} shards"
        );
        let no_timing = |csv: String| -> String {
            csv.lines()
                .filter(|line| !line.contains(",plan_seconds,"))
                .collect::<Vec<_>>()
                .join("\n")
        };
        assert_eq!(
            no_timing(text(&merged.join("summary.csv"))),
            no_timing(text(&whole.join("summary.csv"))),
            "{count} shards"
        );
        // The text output of a merge is the field's.
        let output = merge(&files, &[]);
        let stdout = String::from_utf8_lossy(&output.stdout);
        assert!(
            stdout.starts_with("field field-thomas-3x1-d2-seed2: 3.000 m of row,"),
            "{stdout}"
        );
        assert!(stdout.contains("2 of 2 samples complete"), "{stdout}");
    }
}

/// A field of two parallel rows splits and merges as one of a single row:
/// its per-row sums (`per_row`, the `row-R` lines of `summary.csv`) too.
#[test]
fn merged_shards_of_parallel_rows_are_the_unsharded_run() {
    let folder = scratch("field-rows");
    let scene = folder.join("rows.rhtp");
    ok(&[
        "generate-field",
        "--length",
        "2",
        "--density",
        "2",
        "--rows",
        "2",
        "--seed",
        "3",
        "-o",
        path(&scene),
    ]);
    let run = ["field", path(&scene), "--samples", "2", "--seed", "4"];
    let whole = folder.join("whole");
    let mut args = run.to_vec();
    args.extend(["--threads", "2", "--json", "--out", path(&whole)]);
    let mut whole_json: serde_json::Value = serde_json::from_slice(&ok(&args).stdout).unwrap();
    assert_eq!(whole_json["rows"], 2);
    assert_eq!(whole_json["cycles"], 4);
    let shards = folder.join("shards");
    let files = run_shards(&run, 3, &shards);
    let merged = shards.join("merged");
    let output = merge(&files, &["--json", "--out", path(&merged)]);
    let mut merged_json: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    without_timing(&mut merged_json);
    without_timing(&mut whole_json);
    assert_eq!(merged_json, whole_json);
    let no_timing = |csv: String| -> String {
        csv.lines()
            .filter(|line| !line.contains(",plan_seconds,"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    let summary = no_timing(text(&merged.join("summary.csv")));
    assert!(summary.contains("\nrow-1,rhtp,energy,"), "{summary}");
    assert_eq!(summary, no_timing(text(&whole.join("summary.csv"))));
}

/// Copies the named shipped experiment scenes into `folder`/scenes.
fn some_scenes(folder: &Path, names: &[&str]) -> PathBuf {
    let scenes = folder.join("scenes");
    std::fs::create_dir_all(&scenes).unwrap();
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("instances/experiments");
    for name in names {
        let file = format!("{name}.rhtp");
        std::fs::copy(shipped.join(&file), scenes.join(&file)).unwrap();
    }
    scenes
}

/// The unsharded experiment `run` against its `count` shards, merged:
/// every output file identical but the timing column of runs.csv, and the
/// same table on stdout.
fn experiment_matches(folder: &Path, run: &[&str], sweep: &str, count: usize, runs: usize) {
    let whole = folder.join("whole");
    let mut args = run.to_vec();
    args.extend(["--threads", "2", "--out", path(&whole)]);
    let whole_stdout = String::from_utf8(ok(&args).stdout).unwrap();
    let whole_runs = text(&whole.join("runs.csv"));
    assert_eq!(whole_runs.lines().count(), 1 + runs, "{whole_runs}");
    let shards = folder.join("shards");
    let files = run_shards(run, count, &shards);
    let merged = shards.join("merged");
    let merged_stdout = String::from_utf8(merge(&files, &["--out", path(&merged)]).stdout).unwrap();
    for name in ["summary.csv", "summary.md", &format!("{sweep}.svg")] {
        assert_eq!(
            text(&merged.join(name)),
            text(&whole.join(name)),
            "{name} differs"
        );
    }
    assert_eq!(
        without_last_column(&text(&merged.join("runs.csv")), "planning_seconds"),
        without_last_column(&whole_runs, "planning_seconds")
    );
    // The table, then a line of counts and timing.
    let table = |stdout: &str| stdout.split("\n\n").next().unwrap().to_string();
    assert!(whole_stdout.contains(" runs in "), "{whole_stdout}");
    assert_eq!(table(&merged_stdout), table(&whole_stdout));
    assert!(
        merged_stdout.contains(&format!("\n{runs} runs in ")),
        "{merged_stdout}"
    );
}

#[test]
fn merged_density_shards_are_the_unsharded_run() {
    let folder = scratch("density");
    let scenes = some_scenes(&folder, &["density-2-01", "density-3-01", "density-3-02"]);
    let run = [
        "experiment",
        "density",
        "--samples",
        "2",
        "--seed",
        "3",
        "--scenes",
        path(&scenes),
    ];
    // 3 scenes x 2 samples = 6 pairs in 4 shards, 12 runs.
    experiment_matches(&folder, &run, "density", 4, 12);
}

#[test]
fn merged_radius_shards_are_the_unsharded_run() {
    let folder = scratch("radius");
    let scenes = some_scenes(&folder, &["density-5-01"]);
    let run = [
        "experiment",
        "radius",
        "--samples",
        "1",
        "--scenes",
        path(&scenes),
        "--coverage-model",
        "region-average",
    ];
    // 4 radii x 1 scene x 1 sample = 4 pairs in 3 shards, 8 runs.
    experiment_matches(&folder, &run, "radius", 3, 8);
}

/// CSV text without its columns named in `timing` (which must be there).
fn without_columns(csv: &str, timing: &[&str]) -> String {
    let mut reader = csv::Reader::from_reader(csv.as_bytes());
    let header = reader.headers().unwrap().clone();
    let keep: Vec<usize> = (0..header.len())
        .filter(|&index| !timing.contains(&&header[index]))
        .collect();
    assert_eq!(keep.len() + timing.len(), header.len(), "{header:?}");
    std::iter::once(header)
        .chain(reader.records().map(Result::unwrap))
        .map(|record| {
            keep.iter()
                .map(|&index| record[index].to_string())
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// A markdown table without its last `count` columns.
fn without_last_cells(table: &str, count: usize) -> String {
    table
        .lines()
        .map(|line| {
            // `| a | b |`: an empty cell before the first bar and after the
            // last.
            let cells: Vec<&str> = line.split('|').collect();
            assert!(cells.len() > count + 2, "{line}");
            cells[..cells.len() - 1 - count].join("|")
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The view study: its merged shards give the unsharded outputs but for
/// the planning times (the last column of runs.csv, the `plan_seconds_*`
/// columns of summary.csv, the last two of summary.md; the figure plots
/// them too).
#[test]
fn merged_view_shards_are_the_unsharded_run() {
    let folder = scratch("view");
    let run = [
        "experiment",
        "view",
        "--views",
        "0.65,1.5",
        "--densities",
        "1,3",
        "--length",
        "3",
        "--samples",
        "2",
        "--seed",
        "4",
    ];
    let whole = folder.join("whole");
    let mut args = run.to_vec();
    args.extend(["--threads", "2", "--out", path(&whole)]);
    let whole_stdout = String::from_utf8(ok(&args).stdout).unwrap();
    // Per density 5 cycles of 0.65 m and 2 of 1.5 m; 2 densities, 2
    // samples, 2 planners.
    let whole_runs = text(&whole.join("runs.csv"));
    assert_eq!(
        whole_runs.lines().count(),
        1 + 2 * 7 * 2 * 2,
        "{whole_runs}"
    );
    let timing = [
        "plan_seconds_per_metre",
        "plan_seconds_per_metre_ci",
        "plan_seconds_per_cycle",
        "plan_seconds_per_cycle_ci",
    ];
    for count in [3, 5] {
        let shards = folder.join(format!("shards-{count}"));
        let files = run_shards(&run, count, &shards);
        let merged = shards.join("merged");
        let merged_stdout =
            String::from_utf8(merge(&files, &["--out", path(&merged)]).stdout).unwrap();
        assert_eq!(
            without_last_column(&text(&merged.join("runs.csv")), "planning_seconds"),
            without_last_column(&whole_runs, "planning_seconds"),
            "{count} shards"
        );
        assert_eq!(
            without_columns(&text(&merged.join("summary.csv")), &timing),
            without_columns(&text(&whole.join("summary.csv")), &timing),
            "{count} shards"
        );
        assert_eq!(
            without_last_cells(&text(&merged.join("summary.md")), 2),
            without_last_cells(&text(&whole.join("summary.md")), 2),
        );
        let table = |stdout: &str| without_last_cells(stdout.split("\n\n").next().unwrap(), 2);
        assert_eq!(table(&merged_stdout), table(&whole_stdout));
        assert!(merged.join("view.svg").exists());
        assert!(
            merged_stdout.contains(&format!("\n{} cycle runs in ", 2 * 7 * 2 * 2)),
            "{merged_stdout}"
        );
    }
    // A view shard does not merge with a shard of another sweep of the
    // view study.
    let other = folder.join("other");
    let mut args = run.to_vec();
    args[3] = "0.65,2";
    let other_files = run_shards(&args, 3, &other);
    let shards = folder.join("shards-3");
    let mut mixed = run_shards(&run, 3, &shards);
    mixed[0] = other_files[0].clone();
    let mut merge_args = vec!["merge"];
    merge_args.extend(mixed.iter().map(|file| path(file)));
    fails(&merge_args, &["view", "0.65,2"]);
}

#[test]
fn bad_shard_specs_are_one_line_errors() {
    let folder = scratch("specs");
    let scene = small_field(&folder);
    let out = folder.join("out");
    for spec in ["0/4", "3/2", "a/b", "1/0", "2", "+1/2", "1/2/3"] {
        let expected = format!("--shard {spec}: expected K/N");
        fails(
            &["field", path(&scene), "--shard", spec, "--out", path(&out)],
            &[&expected, "1 <= K <= N"],
        );
        fails(
            &[
                "experiment",
                "density",
                "--samples",
                "1",
                "--shard",
                spec,
                "--out",
                path(&out),
            ],
            &[&expected],
        );
    }
    // A field shard needs a folder for its file, and prints no summary.
    fails(
        &["field", path(&scene), "--shard", "1/2"],
        &["--shard 1/2: needs --out DIR"],
    );
    fails(
        &[
            "field",
            path(&scene),
            "--shard",
            "1/2",
            "--json",
            "--out",
            path(&out),
        ],
        &["--shard 1/2: --json", "rhtp merge"],
    );
    fails(
        &[
            "field",
            path(&scene),
            "--shard",
            "1/2",
            "--svg",
            path(&folder.join("strip.svg")),
            "--out",
            path(&out),
        ],
        &["--shard 1/2: --svg"],
    );
    assert!(!out.exists(), "a refused shard wrote {}", out.display());
}

#[test]
fn shard_files_of_different_runs_do_not_merge() {
    let folder = scratch("mismatch");
    let scene = small_field(&folder);
    let field_shard = |name: &str, spec: &str, extra: &[&str]| -> PathBuf {
        let out = folder.join(name);
        let mut args = vec![
            "field",
            path(&scene),
            "--samples",
            "1",
            "--threads",
            "1",
            "--shard",
            spec,
            "--out",
            path(&out),
        ];
        args.extend(extra);
        ok(&args);
        let (index, count) = spec.split_once('/').unwrap();
        out.join(format!("shard-{index}-of-{count}.json"))
    };
    let first = field_shard("a", "1/2", &[]);
    let second = field_shard("a", "2/2", &[]);
    let other_seed = field_shard("seed", "2/2", &["--seed", "9"]);
    let other_limit = field_shard("limit", "2/2", &["--time-limit", "3"]);
    let other_model = field_shard("model", "2/2", &["--coverage-model", "region-average"]);
    let of_three = field_shard("three", "2/3", &[]);
    // The two halves merge.
    merge(&[first.clone(), second.clone()], &[]);
    let merge_args = |files: &[&PathBuf]| -> Vec<String> {
        std::iter::once("merge".to_string())
            .chain(files.iter().map(|file| path(file).to_string()))
            .collect()
    };
    let check = |files: &[&PathBuf], needles: &[&str]| {
        let args = merge_args(files);
        fails(
            &args.iter().map(String::as_str).collect::<Vec<_>>(),
            needles,
        );
    };
    check(
        &[&first, &other_seed],
        &[path(&other_seed), "seed = 9", "seed = 1", path(&first)],
    );
    check(
        &[&first, &other_limit],
        &[path(&other_limit), "time_limit = 3"],
    );
    // The coverage model is part of the scene as run.
    check(
        &[&first, &other_model],
        &[path(&other_model), "scene = fingerprint"],
    );
    check(
        &[&first, &of_three],
        &[path(&of_three), "shard count N = 3"],
    );
    check(&[&first], &[path(&first), "shard 2 of 2 missing"]);
    check(
        &[&first, &second, &first],
        &[path(&first), "shard = 1/2 again"],
    );

    // An experiment shard is not a field shard.
    let scenes = some_scenes(&folder, &["density-1-01"]);
    let experiment = folder.join("experiment");
    ok(&[
        "experiment",
        "density",
        "--samples",
        "1",
        "--scenes",
        path(&scenes),
        "--shard",
        "2/2",
        "--out",
        path(&experiment),
    ]);
    let experiment_shard = experiment.join("shard-2-of-2.json");
    check(
        &[&first, &experiment_shard],
        &[path(&experiment_shard), "kind = experiment", "kind = field"],
    );

    // Files that are not shard files, or hold a run outside their shard.
    let garbage = folder.join("garbage.json");
    std::fs::write(&garbage, "{\"format\": \"rhtp-shard/1\"").unwrap();
    check(&[&garbage], &[path(&garbage), "not a shard file"]);
    let missing = folder.join("absent.json");
    check(&[&missing], &[path(&missing), "cannot read"]);
    let mut value: serde_json::Value = serde_json::from_str(&text(&first)).unwrap();
    value["format"] = "rhtp-shard/0".into();
    let old = folder.join("old.json");
    std::fs::write(&old, value.to_string()).unwrap();
    check(&[&old], &[path(&old), "format = \"rhtp-shard/0\""]);
    let mut value: serde_json::Value = serde_json::from_str(&text(&second)).unwrap();
    value["runs"][0]["cycle"] = 0.into();
    let moved = folder.join("moved.json");
    std::fs::write(&moved, value.to_string()).unwrap();
    check(&[&first, &moved], &[path(&moved), "runs[0].cycle = 0"]);
}

/// Ctrl-C in a shard: the shard file says so and holds complete runs only,
/// and a merge with it warns as an interrupted unsharded run does.
#[cfg(unix)]
#[test]
fn an_interrupted_shard_keeps_complete_runs_and_merges_with_a_warning() {
    use std::io::{BufRead, Read};
    use std::process::Stdio;
    let folder = scratch("interrupt");
    let shards = folder.join("shards");
    // Shard 2 of 2 of the whole density sweep at 1000 draws: 25,000 pairs,
    // some seconds of work on any machine.
    let mut child = rhtp()
        .args([
            "experiment",
            "density",
            "--samples",
            "1000",
            "--shard",
            "2/2",
        ])
        .arg("--out")
        .arg(&shards)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Its first progress line says the scenes are read and the runs begin.
    let mut stderr = std::io::BufReader::new(child.stderr.take().unwrap());
    let mut first = String::new();
    stderr.read_line(&mut first).unwrap();
    assert!(first.starts_with("progress: 0/25000 runs"), "{first}");
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let signal = format!("kill -INT {}", child.id());
    assert!(Command::new("sh")
        .args(["-c", &signal])
        .status()
        .unwrap()
        .success());
    let mut rest = String::new();
    stderr.read_to_string(&mut rest).unwrap();
    let exit = child.wait().unwrap();
    let stderr = first + &rest;
    assert!(exit.success(), "{stderr}");
    let file = shards.join("shard-2-of-2.json");
    let mut value: serde_json::Value = serde_json::from_str(&text(&file)).unwrap();
    let records = value["records"].as_array().unwrap().len();
    assert_eq!(records % 2, 0, "both planners of every kept pair");
    if !stderr.contains("interrupted:") {
        // The machine finished the shard within the delay: nothing to check.
        assert_eq!(value["interrupted"], false);
        return;
    }
    assert_eq!(value["interrupted"], true);
    assert!(records < 50_000, "{records} records after an interrupt");
    // A first shard without pairs of its own: the merge holds the second
    // one's complete runs, and says the run was interrupted.
    value["shard"]["index"] = 1.into();
    value["records"] = serde_json::Value::Array(Vec::new());
    value["interrupted"] = false.into();
    let first = shards.join("shard-1-of-2.json");
    std::fs::write(&first, value.to_string()).unwrap();
    let merged = folder.join("merged");
    let output = merge(&[first, file], &["--out", path(&merged)]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains(&format!(
            "interrupted: {} of 50000 runs complete",
            records / 2
        )),
        "{stderr}"
    );
    assert_eq!(text(&merged.join("runs.csv")).lines().count(), 1 + records);
}
