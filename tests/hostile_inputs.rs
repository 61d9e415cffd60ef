//! The hostile-file corpus of `tests/hostile/`: every file is read by the
//! library reader of its format and by the command line (`covertour solve`,
//! `rhtp plan`), and must give the error listed in [`CORPUS`], as one line
//! that names the file and the line or field and the value, with exit code
//! 1 (never a panic, exit code 101). The few files a format allows (a UTF-8
//! byte order mark, CRLF line endings) must be accepted.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// What a corpus file must give.
#[derive(Debug, Clone, Copy)]
enum Expect {
    /// The reader (and so the command line) refuses it; the error contains
    /// every fragment.
    Rejected(&'static [&'static str]),
    /// The scene reads, but planning refuses it; the command line's error
    /// contains every fragment.
    PlanRejected(&'static [&'static str]),
    /// The file is read and solved or planned.
    Accepted,
}

use Expect::{Accepted, PlanRejected, Rejected};

/// File name -> expected outcome and message fragments.
const CORPUS: &[(&str, Expect)] = &[
    // covertour/1 JSON.
    ("binary-garbage.json", Rejected(&[":1:", "not UTF-8"])),
    ("json-bom.json", Accepted),
    ("json-crlf.json", Accepted),
    (
        "json-cost-overflow.json",
        Rejected(&["objective can overflow", "costs sum to inf"]),
    ),
    (
        "json-delta-one-no-certain-cover.json",
        Rejected(&["targets[0]", "demands probability 1", "0.99"]),
    ),
    (
        "json-duplicate-key.json",
        Rejected(&[":3:", "duplicate field `nodes`"]),
    ),
    ("json-empty.json", Rejected(&[":1:", "EOF"])),
    (
        "json-huge-coordinates.json",
        Rejected(&["distance between nodes 0 and 1", "inf"]),
    ),
    (
        "json-infinite-number.json",
        Rejected(&[":2:", "out of range"]),
    ),
    (
        "json-missing-nodes.json",
        Rejected(&["missing field `nodes`"]),
    ),
    ("json-nan-token.json", Rejected(&[":2:", "expected value"])),
    (
        "json-negative-cost.json",
        Rejected(&["nodes[1].cost", "-1.5"]),
    ),
    (
        "json-negative-index.json",
        Rejected(&[":1:", "start", "-1"]),
    ),
    (
        "json-node-out-of-range.json",
        Rejected(&["targets[0].cover[0]", "node 7"]),
    ),
    (
        "json-objective-overflow.json",
        Rejected(&[
            "objective can overflow",
            "travel_weight = 1e308",
            "largest distance 2",
        ]),
    ),
    (
        "json-probability-above-one.json",
        Rejected(&["targets[0].cover[0] probability", "1.5"]),
    ),
    ("json-truncated.json", Rejected(&[":11:", "EOF"])),
    (
        "json-unknown-field.json",
        Rejected(&[":2:", "unknown field `colour`"]),
    ),
    // TSPLIB.
    ("tsp-binary.tsp", Rejected(&[":2:", "not UTF-8"])),
    ("tsp-bom.tsp", Accepted),
    ("tsp-crlf.tsp", Accepted),
    (
        "tsp-duplicate-dimension.tsp",
        Rejected(&[":4:", "DIMENSION", "twice"]),
    ),
    (
        "tsp-duplicate-node.tsp",
        Rejected(&[":8:", "NODE_COORD_SECTION", "node 2 is given twice"]),
    ),
    (
        "tsp-duplicate-section.tsp",
        Rejected(&[":8:", "NODE_COORD_SECTION", "twice"]),
    ),
    ("tsp-empty.tsp", Rejected(&[":1:", "the file is empty"])),
    (
        "tsp-ends-mid-section.tsp",
        Rejected(&[
            ":7:",
            "NODE_COORD_SECTION ends after 2 nodes",
            "DIMENSION is 4",
        ]),
    ),
    (
        "tsp-giant-dimension.tsp",
        Rejected(&[":3:", "DIMENSION: 1000000000", "20000"]),
    ),
    (
        "tsp-huge-coordinates.tsp",
        Rejected(&["distance between nodes 0 and 1", "inf"]),
    ),
    (
        "tsp-inf-coordinate.tsp",
        Rejected(&[":8:", "coordinate `inf` of node 3"]),
    ),
    (
        "tsp-missing-coordinates.tsp",
        Rejected(&["NODE_COORD_SECTION is missing", "EUC_2D"]),
    ),
    (
        "tsp-nan-coordinate.tsp",
        Rejected(&[":7:", "coordinate `NaN` of node 2"]),
    ),
    ("tsp-negative-weight.tsp", Rejected(&[":7:", "weight `-1`"])),
    (
        "tsp-node-out-of-range.tsp",
        Rejected(&[":8:", "node id `9`", "1..=3"]),
    ),
    (
        "tsp-overflow-dimension.tsp",
        Rejected(&[":3:", "DIMENSION: 99999999999999999999999999"]),
    ),
    (
        "tsp-truncated-coords.tsp",
        Rejected(&[":8:", "`3 6`", "not `id x y`"]),
    ),
    // GTSPLIB.
    (
        "gtsp-duplicate-sets-keyword.gtsp",
        Rejected(&[":5:", "GTSP_SETS", "twice"]),
    ),
    (
        "gtsp-giant-sets.gtsp",
        Rejected(&[":4:", "GTSP_SETS: 1000000000", "1..=4"]),
    ),
    (
        "gtsp-node-in-no-set.gtsp",
        Rejected(&["GTSP_SET_SECTION: node 4 is in no set"]),
    ),
    (
        "gtsp-node-in-two-sets.gtsp",
        Rejected(&[":13:", "node 2 is in set 1 and in set 2"]),
    ),
    (
        "gtsp-node-out-of-range.gtsp",
        Rejected(&[":13:", "set 2 lists node 12", "1..=4"]),
    ),
    (
        "gtsp-set-id-out-of-range.gtsp",
        Rejected(&[":13:", "set id 5", "1..=2"]),
    ),
    (
        "gtsp-sets-mismatch.gtsp",
        Rejected(&["GTSP_SET_SECTION has 1 sets", "GTSP_SETS is 2"]),
    ),
    (
        "gtsp-truncated-set.gtsp",
        Rejected(&[":13:", "set 2 is not terminated by -1"]),
    ),
    // rhtp scenes.
    ("scene-binary.rhtp", Rejected(&["line 2", "UTF-8"])),
    ("scene-bom.rhtp", Accepted),
    ("scene-crlf.rhtp", Accepted),
    (
        "scene-delta-above-one.rhtp",
        Rejected(&["planning.delta = 1.5", "(0, 1]"]),
    ),
    (
        "scene-delta-one-paper.rhtp",
        PlanRejected(&[
            "infeasible scene",
            "below delta = 1 (partition: paper); try the `levels` partition",
        ]),
    ),
    (
        "scene-delta-one-levels.rhtp",
        PlanRejected(&[
            "infeasible scene",
            "below delta = 1 (partition: levels); try a lower delta",
        ]),
    ),
    (
        "scene-duplicate-table.rhtp",
        Rejected(&["line 10", "duplicate key", "field"]),
    ),
    ("scene-empty.rhtp", Rejected(&["missing field `name`"])),
    (
        "scene-giant-raster.rhtp",
        Rejected(&[
            "planning.resolution = 0.000000001",
            "planning.max_raster_cells",
        ]),
    ),
    (
        "scene-far-start.rhtp",
        Rejected(&["robot.start = [-1e308, 0.5]", "within +-1000000 m"]),
    ),
    (
        "scene-huge-coordinates.rhtp",
        Rejected(&["field.max = [1e308, 1e308]", "within +-1000000 m"]),
    ),
    (
        "scene-huge-gamma.rhtp",
        Rejected(&["planning.gamma = 1e308", "(0, 1000000]"]),
    ),
    (
        "scene-huge-resolution.rhtp",
        Rejected(&["planning.resolution = 1e300", "width of the reach annulus"]),
    ),
    (
        "scene-inf-resolution.rhtp",
        Rejected(&["planning.resolution = inf", "a finite number > 0"]),
    ),
    (
        "scene-missing-field.rhtp",
        Rejected(&["missing field `field`"]),
    ),
    (
        "scene-nan-radius.rhtp",
        Rejected(&["targets[0].radius = NaN", "a finite number > 0"]),
    ),
    (
        "scene-negative-radius.rhtp",
        Rejected(&["targets[0].radius = -0.2", "a finite number > 0"]),
    ),
    // No weeds: a valid scene whose plan is a walk to the goal.
    ("scene-no-targets.rhtp", Accepted),
    (
        "scene-raster-budget-overflow.rhtp",
        Rejected(&[
            "planning.max_raster_cells = 9223372036854775807",
            "1..=1073741824",
        ]),
    ),
    (
        "scene-raster-index-overflow.rhtp",
        Rejected(&[
            "planning.resolution = 0.0000000000001",
            "cell indices must stay below 2^52",
        ]),
    ),
    (
        "scene-raster-work.rhtp",
        Rejected(&[
            "targets = 3 entries",
            "at most 2 targets",
            "coarser planning.resolution",
        ]),
    ),
    (
        "scene-tiny-resolution.rhtp",
        Rejected(&["planning.resolution = 1e-300", "planning.max_raster_cells"]),
    ),
    (
        "scene-too-many-regions.rhtp",
        PlanRejected(&[
            "the partition has 29058 regions",
            "planning.min_region_area = 0",
            "more than the solver's 19998",
        ]),
    ),
    (
        "scene-truncated.rhtp",
        Rejected(&["line 11, column 18", "unclosed array"]),
    ),
    (
        "scene-unknown-key.rhtp",
        Rejected(&["line 9", "unknown field `speed`"]),
    ),
    (
        "scene-unreachable.rhtp",
        Rejected(&["targets[0]", "cannot be reached", "[50.0, 50.0]"]),
    ),
];

fn corpus_folder() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("hostile")
}

fn is_scene(name: &str) -> bool {
    name.ends_with(".rhtp")
}

/// The library reader's verdict: `Ok(())` or the error's Display.
fn read_with_library(path: &Path) -> Result<(), String> {
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    if is_scene(&name) {
        rhtp::Scene::from_file(path)
            .map(|_| ())
            .map_err(|error| error.to_string())
    } else {
        covertour::io::read_instance_file(path)
            .map(|_| ())
            .map_err(|error| error.to_string())
    }
}

/// Runs the matching command line on a file.
fn run_cli(path: &Path) -> Output {
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    let mut command = if is_scene(&name) {
        let mut command = Command::new(env!("CARGO_BIN_EXE_rhtp"));
        command.arg("plan");
        command
    } else {
        let mut command = Command::new(env!("CARGO_BIN_EXE_covertour"));
        command.args(["solve", "--quiet", "--time-limit", "20"]);
        command
    };
    command.arg(path).output().expect("the binary runs")
}

/// What is wrong with an error message: it must be one line naming the
/// file and holding every fragment.
fn message_problems(name: &str, what: &str, message: &str, fragments: &[&str]) -> Vec<String> {
    let mut problems = Vec::new();
    if message.is_empty() || message.contains('\n') {
        problems.push(format!("{name}: the {what} is not one line: {message:?}"));
    }
    if message.matches(name).count() != 1 {
        problems.push(format!(
            "{name}: the {what} does not name the file exactly once: {message:?}"
        ));
    }
    if message.contains(":0:") {
        problems.push(format!(
            "{name}: the {what} gives line 0 (unknown) as a line: {message:?}"
        ));
    }
    let parts: Vec<&str> = message.split(": ").collect();
    if let Some(repeated) = parts
        .iter()
        .enumerate()
        .find(|(index, part)| part.len() > 8 && parts[index + 1..].contains(part))
    {
        problems.push(format!(
            "{name}: the {what} says {:?} twice: {message:?}",
            repeated.1
        ));
    }
    for fragment in fragments {
        if !message.contains(fragment) {
            problems.push(format!(
                "{name}: the {what} lacks {fragment:?}: {message:?}"
            ));
        }
    }
    problems
}

/// What is wrong with the command line's refusal: it must exit with code 1
/// (not 101, a panic) and print one line with the file name and every
/// fragment on stderr.
fn refusal_problems(name: &str, output: &Output, fragments: &[&str]) -> Vec<String> {
    let stderr = String::from_utf8_lossy(&output.stderr);
    let mut problems = Vec::new();
    if output.status.code() != Some(1) {
        problems.push(format!(
            "{name}: exit status {:?} instead of 1, stderr: {stderr}",
            output.status.code()
        ));
    }
    problems.extend(message_problems(
        name,
        "command-line error",
        stderr.trim_end(),
        fragments,
    ));
    problems
}

/// Fails with every problem found, one per line.
fn assert_no_problems(problems: &[String]) {
    assert!(problems.is_empty(), "\n{}", problems.join("\n"));
}

#[test]
fn the_table_lists_every_corpus_file_once() {
    let mut on_disk: Vec<String> = std::fs::read_dir(corpus_folder())
        .unwrap()
        .map(|entry| entry.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    on_disk.sort();
    let mut listed: Vec<String> = CORPUS.iter().map(|(name, _)| name.to_string()).collect();
    listed.sort();
    assert_eq!(on_disk, listed);
}

#[test]
fn library_readers_give_the_listed_errors() {
    let mut problems = Vec::new();
    for &(name, expect) in CORPUS {
        let path = corpus_folder().join(name);
        let verdict = read_with_library(&path);
        match (expect, verdict) {
            (Rejected(fragments), Err(message)) => {
                problems.extend(message_problems(name, "library error", &message, fragments))
            }
            (Rejected(_), Ok(())) => problems.push(format!("{name}: read without error")),
            (PlanRejected(_) | Accepted, Err(message)) => {
                problems.push(format!("{name}: expected to read, got {message}"))
            }
            (PlanRejected(_) | Accepted, Ok(())) => {}
        }
    }
    assert_no_problems(&problems);
}

#[test]
fn command_lines_give_the_listed_errors_without_panicking() {
    let mut problems = Vec::new();
    for &(name, expect) in CORPUS {
        let path = corpus_folder().join(name);
        let output = run_cli(&path);
        match expect {
            Rejected(fragments) | PlanRejected(fragments) => {
                problems.extend(refusal_problems(name, &output, fragments))
            }
            Accepted if !output.status.success() => problems.push(format!(
                "{name}: expected success, stderr: {}",
                String::from_utf8_lossy(&output.stderr)
            )),
            Accepted => {}
        }
    }
    assert_no_problems(&problems);
}

#[test]
fn byte_order_mark_and_crlf_files_read_like_the_plain_file() {
    let plain = covertour::io::read_instance_file(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("instances/tiny-path.json"),
    )
    .unwrap();
    for name in ["json-bom.json", "json-crlf.json"] {
        let read = covertour::io::read_instance_file(&corpus_folder().join(name)).unwrap();
        assert_eq!(read.nodes(), plain.nodes(), "{name}");
        assert_eq!(read.targets(), plain.targets(), "{name}");
    }
    let bom = covertour::io::read_instance_file(&corpus_folder().join("tsp-bom.tsp")).unwrap();
    let crlf = covertour::io::read_instance_file(&corpus_folder().join("tsp-crlf.tsp")).unwrap();
    assert_eq!(bom.name(), "bom");
    assert_eq!(crlf.name(), "crlf");
    assert_eq!(bom.nodes().len(), 3);
    assert_eq!(bom.distance(0, 2), crlf.distance(0, 2));
    assert_eq!(bom.distance(0, 2), 10.0);
    let bom = rhtp::Scene::from_file(&corpus_folder().join("scene-bom.rhtp")).unwrap();
    let crlf = rhtp::Scene::from_file(&corpus_folder().join("scene-crlf.rhtp")).unwrap();
    assert_eq!(bom, crlf);
    assert_eq!(bom.name, "hostile");
    assert_eq!(bom.targets.len(), 1);
}
