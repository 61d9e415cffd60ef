//! The `rhtp` command: plan (text, JSON, SVG), export, bench, and one-line
//! errors for bad scenes.

use std::path::{Path, PathBuf};
use std::process::Command;

fn rhtp() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rhtp"))
}

/// Runs `command` and asserts that it succeeded (showing its stderr if not).
fn succeeded(command: &mut Command) -> std::process::Output {
    let output = command.output().unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

fn scene(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("instances")
        .join(name)
        .display()
        .to_string()
}

fn scratch(name: &str) -> PathBuf {
    let folder = std::env::temp_dir().join(format!("rhtp-cli-{}", std::process::id()));
    std::fs::create_dir_all(&folder).unwrap();
    folder.join(name)
}

#[test]
fn plan_prints_a_json_plan_that_covers_every_target() {
    let output = succeeded(rhtp().args(["plan", &scene("scene-4.rhtp"), "--json"]));
    let plan: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(plan["status"], "Optimal");
    let stops = plan["stops"].as_array().unwrap();
    assert!(!stops.is_empty());
    let success = plan["success"].as_array().unwrap();
    assert_eq!(success.len(), 4);
    for entry in success {
        assert!(entry[1].as_f64().unwrap() >= 0.7 - 1e-9, "{entry}");
    }
    // Energy of eq. (2): one per move (stops + 1) plus gamma times the length.
    let energy = plan["energy"].as_f64().unwrap();
    let length = plan["path_length"].as_f64().unwrap();
    let expected = (stops.len() + 1) as f64 + 1.12 * length;
    assert!((energy - expected).abs() < 1e-9, "{energy} vs {expected}");
}

#[test]
fn plan_prints_stages_and_draws_svg_and_png() {
    let svg = scratch("scene.svg");
    let png = scratch("scene.png");
    let output = succeeded(
        rhtp()
            .args(["plan", &scene("paper-example-4.rhtp"), "--svg"])
            .arg(&svg)
            .arg("--png")
            .arg(&png),
    );
    let text = String::from_utf8(output.stdout).unwrap();
    for part in [
        "stop 1",
        "energy by eq. (2)",
        "ptrm",
        "partition",
        "solve",
        "poses",
    ] {
        assert!(text.contains(part), "{part:?} missing from:\n{text}");
    }
    let drawing = std::fs::read_to_string(&svg).unwrap();
    assert!(drawing.starts_with("<svg") && drawing.trim_end().ends_with("</svg>"));
    assert!(drawing.contains("polyline"), "the path is drawn");
    let image = std::fs::read(&png).unwrap();
    assert!(image.starts_with(b"\x89PNG\r\n\x1a\n"), "not a PNG file");
    // Width and height (big-endian, in the IHDR chunk) of the figure.
    let width = u32::from_be_bytes(image[16..20].try_into().unwrap());
    let height = u32::from_be_bytes(image[20..24].try_into().unwrap());
    assert!(width >= 600 && height >= 300, "{width} x {height}");
    // A blank canvas compresses to almost nothing; a figure does not.
    assert!(image.len() > 20_000, "{} bytes", image.len());
}

#[test]
fn export_writes_an_instance_the_solver_reads_with_the_same_optimum() {
    let instance = scratch("scene-4.json");
    let status = rhtp()
        .args(["export", &scene("scene-4.rhtp"), "-o"])
        .arg(&instance)
        .status()
        .unwrap();
    assert!(status.success());
    let solved = Command::new(env!("CARGO_BIN_EXE_covertour"))
        .arg("solve")
        .arg(&instance)
        .arg("--json")
        .output()
        .unwrap();
    assert!(solved.status.success());
    let solution: serde_json::Value = serde_json::from_slice(&solved.stdout).unwrap();
    let planned = rhtp()
        .args(["plan", &scene("scene-4.rhtp"), "--json"])
        .output()
        .unwrap();
    let plan: serde_json::Value = serde_json::from_slice(&planned.stdout).unwrap();
    let (first, second) = (
        solution["objective"].as_f64().unwrap(),
        plan["objective"].as_f64().unwrap(),
    );
    assert!((first - second).abs() < 1e-9, "{first} vs {second}");
}

#[test]
fn bench_prints_a_table_with_stage_times() {
    let output = rhtp()
        .args(["bench", &scene("scene-4.rhtp"), "--repeat", "2"])
        .output()
        .unwrap();
    assert!(output.status.success());
    let text = String::from_utf8(output.stdout).unwrap();
    assert!(text.contains("| scene-4 | 4 |"), "{text}");
    assert!(text.contains("ptrm ms"));
}

#[test]
fn a_bad_scene_is_a_one_line_error_naming_file_and_field() {
    let path = scratch("bad.rhtp");
    std::fs::write(
        &path,
        "name = \"bad\"\n[field]\nmin = [0.0, 0.0]\nmax = [1.0, 1.0]\n[[targets]]\ncenter = [0.5, 0.5]\nradius = -1.0\n",
    )
    .unwrap();
    let output = rhtp().arg("plan").arg(&path).output().unwrap();
    assert_eq!(output.status.code(), Some(1));
    let message = String::from_utf8(output.stderr).unwrap();
    assert_eq!(message.trim_end().lines().count(), 1, "{message}");
    assert!(
        message.contains("bad.rhtp")
            && message.contains("targets[0].radius")
            && message.contains("-1")
    );
}

#[test]
fn an_infeasible_scene_names_the_target() {
    let path = scratch("single.rhtp");
    std::fs::write(
        &path,
        "name = \"single\"\n[field]\nmin = [0.0, 0.0]\nmax = [1.0, 1.0]\n[planning]\nresolution = 0.02\npartition = \"paper\"\n[[targets]]\ncenter = [0.5, 0.5]\nradius = 0.2\n",
    )
    .unwrap();
    let output = rhtp().arg("plan").arg(&path).output().unwrap();
    assert_eq!(output.status.code(), Some(1));
    let message = String::from_utf8(output.stderr).unwrap();
    assert!(
        message.contains("target 0") && message.contains("infeasible"),
        "{message}"
    );
}

#[test]
fn the_readme_scene_example_is_a_valid_scene() {
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let start = readme
        .find("```toml\n")
        .expect("a toml block in the README")
        + 8;
    let end = start + readme[start..].find("```").unwrap();
    let scene = rhtp::Scene::from_toml(&readme[start..end], Path::new("README.md")).unwrap();
    assert_eq!(scene.name, "paper-example-4");
    assert_eq!(scene.targets.len(), 1);
}

#[test]
fn plan_has_a_documented_default_time_limit() {
    let help = rhtp().args(["plan", "--help"]).output().unwrap();
    let text = String::from_utf8(help.stdout).unwrap();
    assert!(
        text.contains("--time-limit") && text.contains("[default: 60]"),
        "{text}"
    );
    let output = rhtp()
        .args(["plan", &scene("scene-4.rhtp"), "--json"])
        .output()
        .unwrap();
    let plan: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(plan["time_limit"], 60.0);
    assert_eq!(plan["pose_search"], "Shortest");
    let (bound, objective) = (
        plan["bound"].as_f64().unwrap(),
        plan["objective"].as_f64().unwrap(),
    );
    assert!(bound <= objective + 1e-9, "{bound} vs {objective}");
}

#[test]
fn plan_at_its_time_limit_reports_status_bound_and_gap() {
    // A generated 8 m Thomas row of 37 weeds (2,122 regions at 2 cm): 10
    // stops and more, far from proven in one second (a 6 m row is not
    // proven in 60 s). The 4 m row used before is now proven within the
    // second by the enumeration's walk bounds, and 200 weeds in 1 m x 1 m
    // at 5 cm in half a second.
    let path = scratch("thomas-row-8m.rhtp");
    succeeded(
        rhtp()
            .args(["generate-field", "--length", "8", "--density", "5"])
            .args(["--seed", "1", "-o", path.to_str().unwrap()]),
    );
    let output = succeeded(rhtp().arg("plan").arg(&path).args(["--time-limit", "1"]));
    let text = String::from_utf8(output.stdout).unwrap();
    let line = text
        .lines()
        .find(|line| line.starts_with("solver: "))
        .unwrap_or_else(|| panic!("no solver line in:\n{text}"));
    assert!(
        line.starts_with("solver: time limit (time limit 1 s), objective ")
            && line.contains(", bound ")
            && line.contains(", gap "),
        "{line}"
    );
    let output = rhtp()
        .arg("plan")
        .arg(&path)
        .args(["--time-limit", "1", "--json"])
        .output()
        .unwrap();
    let plan: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(plan["status"], "TimeLimit");
    assert_eq!(plan["time_limit"], 1.0);
    for key in ["bound", "gap", "objective"] {
        assert!(plan.get(key).is_some(), "{key} missing from the plan");
    }
}

#[test]
fn plan_returns_within_its_time_limit_when_the_pipeline_is_slow() {
    // 20 anisotropic priors of different shapes: about 10 s of PTRM tables
    // without a deadline.
    let mut text = String::from(
        "name = \"slow\"\n[field]\nmin = [0.0, 0.0]\nmax = [1.0, 1.0]\n[planning]\nresolution = 0.05\n",
    );
    for index in 0..20 {
        let (x, y) = (0.05 + 0.045 * index as f64, 0.95 - 0.045 * index as f64);
        let variance = 0.1 + 0.005 * index as f64;
        text.push_str(&format!(
            "[[targets]]\ncenter = [{x}, {y}]\nradius = 0.2\ncovariance = [[{variance}, 0.01], [0.01, 0.2]]\n"
        ));
    }
    let path = scratch("slow.rhtp");
    std::fs::write(&path, text).unwrap();
    let limit = 0.5;
    let clock = std::time::Instant::now();
    let output = rhtp()
        .arg("plan")
        .arg(&path)
        .args(["--time-limit", &limit.to_string()])
        .output()
        .unwrap();
    let seconds = clock.elapsed().as_secs_f64();
    // The issue's 10 % + 50 ms, plus 250 ms for process start-up on a
    // machine shared with other jobs.
    assert!(seconds <= 1.1 * limit + 0.05 + 0.25, "{seconds} s");
    assert_eq!(output.status.code(), Some(1));
    let message = String::from_utf8(output.stderr).unwrap();
    assert_eq!(message.trim_end().lines().count(), 1, "{message}");
    assert!(
        message.contains("slow.rhtp")
            && message.contains("time limit of 0.5 s")
            && message.contains("PTRM"),
        "{message}"
    );
}

#[test]
fn an_unusable_time_limit_is_a_one_line_error() {
    for value in ["0", "-1", "1e300", "nan"] {
        let output = rhtp()
            .args([
                "plan",
                &scene("scene-4.rhtp"),
                &format!("--time-limit={value}"),
            ])
            .output()
            .unwrap();
        assert_eq!(output.status.code(), Some(1), "--time-limit {value}");
        let message = String::from_utf8(output.stderr).unwrap();
        assert!(
            message.starts_with("error: --time-limit ")
                && message.contains("expected a positive number of seconds")
                && message.trim_end().lines().count() == 1,
            "{message}"
        );
    }
}

fn generate_field(args: &[&str], output: &Path) -> std::process::Output {
    rhtp()
        .arg("generate-field")
        .args(args)
        .arg("-o")
        .arg(output)
        .output()
        .unwrap()
}

#[test]
fn generate_field_writes_the_same_valid_scene_for_a_seed() {
    let args = [
        "--length",
        "5",
        "--width",
        "1",
        "--density",
        "3",
        "--pattern",
        "uniform",
        "--seed",
        "4",
    ];
    let (first, second) = (scratch("field-a.rhtp"), scratch("field-b.rhtp"));
    for path in [&first, &second] {
        let output = generate_field(&args, path);
        assert!(
            output.status.success(),
            "{}",
            String::from_utf8_lossy(&output.stderr)
        );
    }
    let text = std::fs::read_to_string(&first).unwrap();
    assert_eq!(text, std::fs::read_to_string(&second).unwrap());
    assert!(text.contains("[camera]"), "{text}");
    let scene = rhtp::Scene::from_file(&first).unwrap();
    assert_eq!(scene.field.max, rhtp::Point::new(5.0, 1.0));
    // A bad parameter is one line naming it.
    let output = generate_field(&["--length", "-3", "--density", "5"], &scratch("bad.rhtp"));
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("--length -3"), "{stderr}");
}

#[test]
fn field_prints_json_and_writes_csv() {
    let path = scratch("field-json.rhtp");
    let output = generate_field(
        &[
            "--length",
            "3",
            "--density",
            "2",
            "--pattern",
            "thomas",
            "--seed",
            "2",
        ],
        &path,
    );
    assert!(output.status.success());
    let out = scratch("field-out");
    let views = scratch("field-views");
    let output = succeeded(
        rhtp()
            .arg("field")
            .arg(&path)
            .args([
                "--samples",
                "2",
                "--seed",
                "3",
                "--threads",
                "2",
                "--json",
                "--out",
            ])
            .arg(&out)
            .arg("--cycle-scenes")
            .arg(&views),
    );
    // Stderr is a pipe here: plain progress lines, one at the start and one
    // per tenth of the 6 cycle runs.
    let stderr = String::from_utf8_lossy(&output.stderr);
    let lines: Vec<&str> = stderr.lines().collect();
    assert!(lines.len() <= 7, "{stderr}");
    assert!(
        lines.iter().all(|line| line.starts_with("progress: ")),
        "{stderr}"
    );
    assert!(
        lines[0].starts_with("progress: 0/6 cycle runs (0%), "),
        "{stderr}"
    );
    assert!(
        lines[lines.len() - 1].starts_with("progress: 6/6 cycle runs (100%), "),
        "{stderr}"
    );
    let summary: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let scene = rhtp::Scene::from_file(&path).unwrap();
    assert_eq!(summary["targets"], scene.targets.len());
    assert_eq!(summary["cycles"], 3);
    assert_eq!(summary["samples"], 2);
    assert_eq!(summary["unflamed"], 0);
    for key in [
        "energy_per_metre",
        "energy_per_target",
        "naive_energy_per_metre",
    ] {
        assert!(summary[key].as_f64().unwrap() > 0.0, "{key}: {summary}");
    }
    let runs = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    assert!(runs.starts_with("sample,cycle,planner,status,"));
    // Two samples of three cycles, two planners each, and the header.
    assert_eq!(runs.lines().count(), 1 + 2 * 3 * 2);
    let summary_csv = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert!(summary_csv.contains("field,rhtp,energy_per_metre,"));
    assert!(summary_csv.contains("cycle-2,naive-capm,energy,"));
    // The cycles' own scenes hold every weed of the field exactly once, and
    // each one plans on its own.
    let mut centres = Vec::new();
    for cycle in 0..3 {
        let view = views.join(format!("cycle-{cycle}.rhtp"));
        let cycle_scene = rhtp::Scene::from_file(&view).unwrap();
        assert!(cycle_scene.camera.is_none());
        centres.extend(cycle_scene.targets.iter().map(|t| (t.center.x, t.center.y)));
        succeeded(rhtp().arg("plan").arg(&view).arg("--json"));
    }
    let mut field_centres: Vec<_> = scene
        .targets
        .iter()
        .map(|t| (t.center.x, t.center.y))
        .collect();
    let order = |a: &(f64, f64), b: &(f64, f64)| a.partial_cmp(b).unwrap();
    centres.sort_by(order);
    field_centres.sort_by(order);
    assert_eq!(centres, field_centres);
}

/// `generate-field --rows 3 --row-spacing 1.5` and `field` over the three
/// rows: per-row sums in the JSON and in `summary.csv`, every weed flamed,
/// bad row options and a weed between the rows one line each.
#[test]
fn field_runs_parallel_rows_one_after_the_other() {
    let path = scratch("field-rows.rhtp");
    let output = generate_field(
        &[
            "--length",
            "2",
            "--density",
            "3",
            "--rows",
            "3",
            "--row-spacing",
            "1.5",
            "--seed",
            "6",
        ],
        &path,
    );
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let scene = rhtp::Scene::from_file(&path).unwrap();
    assert_eq!((scene.field.rows, scene.field.row_spacing), (3, 1.5));
    let out = scratch("field-rows-out");
    let output = succeeded(
        rhtp()
            .arg("field")
            .arg(&path)
            .args(["--samples", "2", "--threads", "2", "--json", "--out"])
            .arg(&out),
    );
    let summary: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(summary["rows"], 3);
    assert_eq!(summary["cycles"], 6);
    assert_eq!(summary["unflamed"], 0);
    assert_eq!(summary["targets"], scene.targets.len());
    let per_row = summary["per_row"].as_array().unwrap();
    assert_eq!(per_row.len(), 3);
    let targets: u64 = per_row
        .iter()
        .map(|row| row["targets"].as_u64().unwrap())
        .sum();
    assert_eq!(targets as usize, scene.targets.len());
    let summary_csv = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert!(
        summary_csv.contains("\nrow-1,naive-capm,energy,"),
        "{summary_csv}"
    );
    // The text output has a table of the rows; the strip draws every row
    // (the rows' green rectangles, three in each panel).
    let svg = scratch("field-rows.svg");
    let output = succeeded(
        rhtp()
            .arg("field")
            .arg(&path)
            .args(["--samples", "1", "--svg"])
            .arg(&svg),
    );
    let text = String::from_utf8_lossy(&output.stdout);
    assert!(text.contains("6.000 m of row in 3 rows"), "{text}");
    assert!(text.contains("| row | cycles | targets |"), "{text}");
    let drawing = std::fs::read_to_string(&svg).unwrap();
    let rows_drawn = drawing.matches("fill=\"#E1F0D7\"").count();
    assert!(
        rows_drawn >= 3 && rows_drawn.is_multiple_of(3),
        "{rows_drawn} row rectangles"
    );
    // Bad row options.
    for (args, part) in [
        (&["--rows", "0"][..], "--rows 0"),
        (
            &["--rows", "2", "--row-spacing", "0.5"][..],
            "--row-spacing 0.5",
        ),
    ] {
        let mut all = vec!["--length", "2", "--density", "3"];
        all.extend(args);
        let output = generate_field(&all, &scratch("bad-rows.rhtp"));
        assert!(!output.status.success());
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
        assert!(stderr.contains(part), "{part:?} missing from: {stderr}");
    }
    // A weed between the rows.
    let text = std::fs::read_to_string(&path).unwrap()
        + "\n[[targets]]\ncenter = [1.0, 1.2]\nradius = 0.2\n";
    let between = scratch("field-rows-between.rhtp");
    std::fs::write(&between, text).unwrap();
    let file = between.to_string_lossy().to_string();
    one_line_error(
        &["field".as_ref(), between.as_os_str()],
        &[&file, "center = [1.0, 1.2]", "weeds outside every row"],
    );
}

#[test]
fn field_on_a_row_without_weeds_walks_to_the_goal() {
    let path = scratch("field-empty.rhtp");
    assert!(generate_field(&["--length", "2", "--density", "0"], &path)
        .status
        .success());
    let output = rhtp()
        .arg("field")
        .arg(&path)
        .arg("--json")
        .output()
        .unwrap();
    assert!(output.status.success());
    let summary: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(summary["targets"], 0);
    assert_eq!(summary["unflamed"], 0);
    assert_eq!(summary["rhtp"]["total"]["stops"]["mean"], 0.0);
    let length = summary["rhtp"]["total"]["path_length"]["mean"]
        .as_f64()
        .unwrap();
    assert!((length - 3.0).abs() < 1e-12, "{length}");
    // `plan` of the same scene is the walk too.
    let output = rhtp()
        .arg("plan")
        .arg(&path)
        .arg("--json")
        .output()
        .unwrap();
    assert!(output.status.success());
    let plan: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert!(plan["stops"].as_array().unwrap().is_empty());
}

#[test]
fn a_bad_camera_is_a_one_line_error_naming_file_and_field() {
    let path = scratch("bad-camera.rhtp");
    std::fs::write(
        &path,
        "name = \"x\"\n[field]\nmin = [0.0, 0.0]\nmax = [3.0, 1.0]\n[camera]\nview_length = 0.4\n",
    )
    .unwrap();
    let output = rhtp().arg("field").arg(&path).output().unwrap();
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("bad-camera.rhtp"), "{stderr}");
    assert!(stderr.contains("camera.view_length = 0.4"), "{stderr}");
}

/// Runs `rhtp` with `args`: it must fail with exit code 1 and one line on
/// stderr, `error: ` and every one of `parts`, without a panic.
fn one_line_error(args: &[&std::ffi::OsStr], parts: &[&str]) {
    let output = rhtp().args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{args:?}: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(stderr.starts_with("error: "), "{stderr}");
    for part in parts {
        assert!(stderr.contains(part), "{part:?} missing from: {stderr}");
    }
}

/// Issue 11's bad fields: a camera outside the field, a weed outside the
/// row, a view smaller than the reach annulus and a view over the memory
/// budget are each one line naming the file, the field and the value, for
/// `field` and `plan` alike.
#[test]
fn bad_fields_are_one_line_errors_naming_file_field_and_value() {
    let row = "name = \"x\"\n[field]\nmin = [0.0, 0.0]\nmax = [300.0, 1.0]\n";
    let weed = "[[targets]]\ncenter = [1.0, 0.6]\nradius = 0.2\n";
    let cases: [(&str, String, &[&str]); 4] = [
        (
            "camera-outside.rhtp",
            format!("{row}[camera]\noffset = [-1.0, 0.0]\n{weed}"),
            &["camera.offset = [-1.0, 0.0]", "outside the field"],
        ),
        (
            "weed-outside.rhtp",
            format!("{row}[camera]\n[[targets]]\ncenter = [1.0, 1.6]\nradius = 0.2\n"),
            &["targets[0].center = [1.0, 1.6]", "inside the field"],
        ),
        (
            "view-small.rhtp",
            format!("{row}[camera]\nview_length = 0.5\n{weed}"),
            &[
                "camera.view_length = 0.5",
                "robot.reach_max = 0.65",
                "smaller than the reach annulus",
            ],
        ),
        (
            "view-over-memory.rhtp",
            format!("{row}[planning]\nresolution = 0.0003\n[camera]\n{weed}"),
            &[
                "planning.resolution = 0.0003",
                "planning.max_raster_cells = 4000000",
            ],
        ),
    ];
    for (name, text, parts) in cases {
        let path = scratch(name);
        std::fs::write(&path, text).unwrap();
        let mut all = parts.to_vec();
        let file = path.to_string_lossy().to_string();
        all.push(&file);
        for command in ["field", "plan"] {
            one_line_error(&[command.as_ref(), path.as_os_str()], &all);
        }
    }
}

/// A sweep of `experiment view` that cannot be run is one line naming the
/// option and the value (a view shorter than the reach annulus names the
/// point of the sweep, as a scene file is named).
#[test]
fn a_bad_view_sweep_is_one_line_naming_the_option_and_the_value() {
    let cases: [(&[&str], &[&str]); 6] = [
        (
            &["view", "--views", "0.5,1"],
            &[
                "experiment view --views 0.5 --densities 1",
                "camera.view_length = 0.5",
                "robot.reach_max = 0.65",
            ],
        ),
        (&["view", "--views", "1,1"], &["--views 1,1", "different"]),
        (&["view", "--views", "1,nan"], &["--views 1,NaN", "not NaN"]),
        (&["view", "--length", "0"], &["--length 0"]),
        (&["view", "--samples", "0"], &["--samples 0"]),
        (
            &["density", "--views", "1"],
            &["--views", "`rhtp experiment view` only"],
        ),
    ];
    let out = scratch("bad-view-out");
    for (args, parts) in cases {
        let mut all: Vec<&std::ffi::OsStr> = vec!["experiment".as_ref()];
        all.extend(args.iter().map(std::ffi::OsStr::new));
        all.extend(["--out".as_ref(), out.as_os_str()]);
        one_line_error(&all, parts);
    }
    assert!(!out.exists(), "a refused sweep wrote {}", out.display());
}

/// The view sweep's progress counts the initial plans of its cycles, all
/// made first, then its (cycle, sample) pairs: 7 + 2 cycles of a 4 m row
/// under views of 0.65 m and 2 m, and 9 x 2 pairs.
#[test]
fn the_view_sweep_counts_its_initial_plans_and_runs() {
    let out = scratch("view-progress");
    let output = succeeded(
        rhtp()
            .args([
                "experiment",
                "view",
                "--views",
                "0.65,2",
                "--densities",
                "2",
            ])
            .args(["--length", "4", "--samples", "2", "--out"])
            .arg(&out),
    );
    let stderr = String::from_utf8_lossy(&output.stderr);
    let lines: Vec<&str> = stderr.lines().collect();
    assert!(
        lines[0].starts_with("progress: 0/27 initial plans and cycle runs (0%)"),
        "{stderr}"
    );
    assert!(
        lines[lines.len() - 1].starts_with("progress: 27/27 initial plans and cycle runs (100%)"),
        "{stderr}"
    );
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stdout.contains("\n36 cycle runs in "), "{stdout}");
    assert!(stdout.contains("RHTP runs failed: 0 of 18"), "{stdout}");
    let runs = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    assert_eq!(runs.lines().count(), 1 + 36);
}

/// A hard camera view does not hold up the field: each plan gets the
/// per-plan solver limit, and what the limit stopped is counted (a 10 m
/// Thomas row seen through a 4 m camera: views of 4 to 32 weeds that need
/// five stops and more, far from proven in a second; with the paper's 1 m
/// view the densest view, 18 weeds, is now proven in a quarter of a
/// second).
#[test]
fn field_plans_stopped_by_the_limit_are_counted() {
    let path = scratch("field-hard.rhtp");
    let output = generate_field(
        &[
            "--length",
            "10",
            "--density",
            "5",
            "--pattern",
            "thomas",
            "--seed",
            "1",
        ],
        &path,
    );
    assert!(output.status.success());
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("view_length = 1\n"), "{text}");
    std::fs::write(
        &path,
        text.replace("view_length = 1\n", "view_length = 4\n"),
    )
    .unwrap();
    let out = scratch("field-hard-out");
    let output = succeeded(
        rhtp()
            .arg("field")
            .arg(&path)
            .args(["--samples", "1", "--time-limit", "1", "--json", "--out"])
            .arg(&out),
    );
    let summary: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let rhtp = &summary["rhtp"];
    let limited = rhtp["limited_plans"].as_u64().unwrap();
    let failed = rhtp["failed"].as_u64().unwrap();
    // The limit is never silent: the hard view's plan is counted as limited
    // or, when a loaded machine left it no plan at all, its run as failed;
    // weeds are left unflamed only by a failed run.
    assert!(limited + failed >= 1, "{summary}");
    if failed == 0 {
        assert_eq!(summary["unflamed"], 0, "{summary}");
    }
    assert_eq!(summary["naive"]["limited_plans"], 0);
    // Every view of the row can be planned: a run without a plan was
    // stopped by the limit, and says so, never "infeasible".
    let runs = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let statuses: Vec<&str> = runs
        .lines()
        .skip(1)
        .map(|line| line.split(',').nth(3).unwrap())
        .collect();
    assert_eq!(
        statuses.len() as u64,
        2 * summary["cycles"].as_u64().unwrap()
    );
    assert!(
        statuses
            .iter()
            .all(|status| ["ok", "no-plan"].contains(status)),
        "{statuses:?}"
    );
    assert_eq!(
        statuses.iter().filter(|&&status| status != "ok").count() as u64,
        failed
    );
}

#[test]
fn generate_scenes_says_what_it_wrote() {
    let folder = scratch("generated-scenes");
    let output = rhtp()
        .args(["generate-scenes", "-o"])
        .arg(&folder)
        .output()
        .unwrap();
    assert!(output.status.success());
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert_eq!(
        stdout.trim(),
        format!(
            "wrote 50 scenes (1 to 7 weeds per square metre) to {}",
            folder.display()
        )
    );
    assert_eq!(std::fs::read_dir(&folder).unwrap().count(), 50);
}

#[test]
fn one_stop_is_singular() {
    // The 7 weeds of density-7-01 are served from a single stop.
    let output = rhtp()
        .args(["plan", &scene("experiments/density-7-01.rhtp")])
        .output()
        .unwrap();
    assert!(output.status.success());
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stdout.contains(" -> 1 stop -> goal"), "{stdout}");
}

#[test]
fn both_binaries_prefix_their_errors_alike() {
    let missing = scratch("no-such-file");
    for binary in [env!("CARGO_BIN_EXE_rhtp"), env!("CARGO_BIN_EXE_covertour")] {
        let verb = if binary.ends_with("rhtp") {
            "plan"
        } else {
            "solve"
        };
        let output = Command::new(binary)
            .arg(verb)
            .arg(&missing)
            .output()
            .unwrap();
        assert_eq!(output.status.code(), Some(1));
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(stderr.starts_with("error: "), "{binary}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{binary}: {stderr}");
    }
}

#[test]
fn generate_field_adds_crop_strips_and_random_obstacles_off_the_centre_line() {
    let path = scratch("field-obstacles.rhtp");
    let output = generate_field(
        &[
            "--length",
            "6",
            "--density",
            "3",
            "--seed",
            "2",
            "--crop-strips",
            "2",
            "--strip-width",
            "0.1",
            "--obstacles",
            "4",
        ],
        &path,
    );
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let scene = rhtp::Scene::from_file(&path).unwrap();
    let obstacles = &scene.obstacles.obstacles;
    assert_eq!(obstacles.len(), 2 + 4);
    // The strips run the row at (j + 1/2) W / K across it.
    for (strip, middle) in obstacles[..2].iter().zip([0.25, 0.75]) {
        assert_eq!(strip.low, rhtp::Point::new(0.0, middle - 0.05));
        assert_eq!(strip.high, rhtp::Point::new(6.0, middle + 0.05));
    }
    // The random squares keep off the lane round the centre line, where the
    // regenerative points lie.
    for square in &obstacles[2..] {
        assert!(
            square.high.y <= 0.5 - rhtp::field::FREE_LANE + 1e-9
                || square.low.y >= 0.5 + rhtp::field::FREE_LANE - 1e-9,
            "{square:?}"
        );
        assert!((square.high.x - square.low.x - 0.1).abs() < 1e-9);
    }
    // The weeds of the seed are those of the field without obstacles.
    let plain = scratch("field-plain.rhtp");
    let output = generate_field(&["--length", "6", "--density", "3", "--seed", "2"], &plain);
    assert!(output.status.success());
    assert_eq!(
        rhtp::Scene::from_file(&plain).unwrap().targets,
        scene.targets
    );
    // An odd number of strips would put one on the centre line.
    let output = generate_field(
        &["--length", "6", "--density", "3", "--crop-strips", "3"],
        &scratch("bad-strips.rhtp"),
    );
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("--crop-strips 3"), "{stderr}");
}

#[test]
fn the_obstacle_scene_plans_round_its_obstacles_and_draws_them() {
    let svg = scratch("obstacles.svg");
    let output = succeeded(rhtp().args([
        "plan",
        &scene("obstacles-3.rhtp"),
        "--json",
        "--svg",
        svg.to_str().unwrap(),
    ]));
    let plan: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let path = plan["path"].as_array().unwrap();
    let stops = plan["stops"].as_array().unwrap();
    // The crop-row strip makes the base walk round one of its ends.
    assert!(path.len() > stops.len() + 2, "{path:?}");
    let corner =
        |point: &serde_json::Value| (point["x"].as_f64().unwrap(), point["y"].as_f64().unwrap());
    assert!(path
        .iter()
        .map(corner)
        .any(|(x, y)| [-0.2, 1.2].contains(&x) && [0.46, 0.54].contains(&y)));
    let drawing = std::fs::read_to_string(&svg).unwrap();
    // The strip's grey fill (rgb 150, 150, 150) is drawn.
    assert!(drawing.contains("#969696"), "no obstacle fill in the SVG");
}
