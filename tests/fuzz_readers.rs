//! Fuzzing every reader with proptest: the covertour/1 JSON, TSPLIB and
//! GTSPLIB readers of `covertour::io` and `rhtp::Scene`, over
//!
//! * arbitrary byte strings (through the file readers, so that non-UTF-8
//!   input is covered too, and through the text readers), and
//! * structured mutations of the shipped files (`instances/*.json`, the
//!   small `instances/rhtp-exports/*.json`, `instances/*.rhtp`,
//!   `instances/experiments/*.rhtp`) and of the reference files
//!   `instances/reference/tsplib/*.tsp` and `gtsplib/*.gtsp`: lines deleted, duplicated and swapped, bytes flipped, numbers
//!   replaced by NaN, inf, -1, 1e308, huge integers and the like, the text
//!   truncated.
//!
//! Each case runs on its own thread under a time guard ([`CASE_LIMIT`]): a
//! panic or a hang fails the case. An error must be one non-empty line that
//! names the file. Scenes that survive a mutation are also planned up to
//! their partition, at a coarse resolution.
//!
//! The default number of cases per property is [`DEFAULT_CASES`]; set
//! `PROPTEST_CASES` for more, e.g.
//! `PROPTEST_CASES=100000 cargo test --release --test fuzz_readers`.

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::sync::OnceLock;
use std::time::Duration;

use covertour::io::{self, FileFormat};
use proptest::prelude::*;
use proptest::test_runner::Config;

/// Cases per property when `PROPTEST_CASES` is not set.
const DEFAULT_CASES: u32 = 1000;

/// The longest one case may take before it counts as a hang (generous:
/// the machine is shared and tests run in parallel).
const CASE_LIMIT: Duration = Duration::from_secs(20);

/// Largest shipped JSON file used as a seed (bytes), to keep cases fast.
const MAX_SEED_BYTES: u64 = 64 * 1024;

/// The name every fuzzed text is read under; errors must contain it.
const FUZZ_FILE: &str = "fuzz-case";

/// The replacements a number of a seed file can get.
const HOSTILE_NUMBERS: &[&str] = &[
    "NaN",
    "nan",
    "inf",
    "-inf",
    "+inf",
    "-1",
    "-0",
    "0",
    "1e308",
    "-1e308",
    "1e999",
    "1e-320",
    "0.0000001",
    "1000000000",
    "4294967296",
    "18446744073709551616",
    "99999999999999999999999999999",
    "-9223372036854775809",
    "1.5",
    "",
];

/// Lines that may be inserted into a seed file.
const HOSTILE_LINES: &[&str] = &[
    "DIMENSION: 1000000000",
    "GTSP_SETS: 1000000000",
    "NODE_COORD_SECTION",
    "EDGE_WEIGHT_SECTION",
    "GTSP_SET_SECTION:",
    "EOF",
    "-1",
    "[[targets]]",
    "[planning]",
    "resolution = 1e-300",
    "max_raster_cells = 18446744073709551615",
    "delta = 1.0",
    "partition = \"paper\"",
    "\u{feff}",
    "\"nodes\": [],",
    "{",
    "}",
];

fn config() -> Config {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|value| value.parse().ok())
        .unwrap_or(DEFAULT_CASES);
    Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    }
}

/// The kinds of file read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Instance(FileFormat),
    Scene,
}

/// A shipped file to mutate.
#[derive(Debug, Clone)]
struct Seed {
    name: String,
    kind: Kind,
    bytes: Vec<u8>,
}

fn files_in(folder: &Path, extension: &str) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(folder) else {
        return Vec::new();
    };
    let mut files: Vec<PathBuf> = entries
        .filter_map(|entry| entry.ok().map(|entry| entry.path()))
        .filter(|path| path.extension().is_some_and(|found| found == extension))
        .filter(|path| {
            std::fs::metadata(path).is_ok_and(|metadata| metadata.len() <= MAX_SEED_BYTES)
        })
        .collect();
    files.sort();
    files
}

/// Every seed file, read once.
fn seeds() -> &'static [Seed] {
    static SEEDS: OnceLock<Vec<Seed>> = OnceLock::new();
    SEEDS.get_or_init(|| {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let instances = root.join("instances");
        let mut found: Vec<(PathBuf, Kind)> = Vec::new();
        for folder in [instances.clone(), instances.join("rhtp-exports")] {
            found.extend(
                files_in(&folder, "json")
                    .into_iter()
                    .map(|path| (path, Kind::Instance(FileFormat::Json))),
            );
        }
        for folder in [instances.clone(), instances.join("experiments")] {
            found.extend(
                files_in(&folder, "rhtp")
                    .into_iter()
                    .map(|path| (path, Kind::Scene)),
            );
        }
        let reference = instances.join("reference");
        found.extend(
            files_in(&reference.join("tsplib"), "tsp")
                .into_iter()
                .map(|path| (path, Kind::Instance(FileFormat::Tsplib))),
        );
        found.extend(
            files_in(&reference.join("gtsplib"), "gtsp")
                .into_iter()
                .map(|path| (path, Kind::Instance(FileFormat::Gtsplib))),
        );
        found
            .into_iter()
            .map(|(path, kind)| Seed {
                name: path.file_name().unwrap().to_string_lossy().into_owned(),
                kind,
                bytes: std::fs::read(&path).unwrap(),
            })
            .collect()
    })
}

/// Checks an error message: one non-empty line that names the file.
fn check_message(message: &str, file: &str) -> Result<(), String> {
    if message.trim().is_empty() {
        return Err("empty error message".into());
    }
    if message.contains('\n') {
        return Err(format!("multi-line error message {message:?}"));
    }
    if !message.contains(file) {
        return Err(format!("error message {message:?} does not name {file:?}"));
    }
    Ok(())
}

/// Runs a reader on its own thread: a panic or a run longer than
/// [`CASE_LIMIT`] is a failure; so is a bad error message.
fn guarded(job: impl FnOnce() -> Result<(), String> + Send + 'static) -> Result<(), String> {
    let (sender, receiver) = mpsc::channel();
    let worker = std::thread::spawn(move || {
        let outcome = job();
        let _ = sender.send(());
        outcome
    });
    match receiver.recv_timeout(CASE_LIMIT) {
        Ok(()) | Err(mpsc::RecvTimeoutError::Disconnected) => match worker.join() {
            Ok(outcome) => outcome,
            Err(_) => Err("the reader panicked".into()),
        },
        Err(mpsc::RecvTimeoutError::Timeout) => {
            Err(format!("the reader ran longer than {CASE_LIMIT:?}"))
        }
    }
}

/// Reads text with every covertour reader.
fn read_instance_text(text: &str) -> Result<(), String> {
    for format in [FileFormat::Json, FileFormat::Tsplib, FileFormat::Gtsplib] {
        if let Err(error) = io::read_instance_str(text, FUZZ_FILE, format) {
            check_message(&error.to_string(), FUZZ_FILE)
                .map_err(|problem| format!("{format:?}: {problem}"))?;
        }
    }
    let _ = io::detect_format(Path::new("fuzz.tsp"), text);
    Ok(())
}

/// How far a scene text got.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stage {
    /// Refused with a good error message.
    Refused,
    /// Read, but too large to partition in a fuzz case.
    Read,
    /// Read and partitioned.
    Partitioned,
}

/// Largest raster a fuzz case partitions (cells).
const FUZZ_RASTER_CELLS: u64 = 20_000;

/// Reads text as a scene; a scene that validates is planned up to its
/// partition at a coarse resolution (at least 5 cm, at most
/// [`FUZZ_RASTER_CELLS`] cells, at most 12 targets).
fn read_scene_text(text: &str) -> Result<Stage, String> {
    match rhtp::Scene::from_toml(text, Path::new(FUZZ_FILE)) {
        Err(error) => check_message(&error.to_string(), FUZZ_FILE).map(|()| Stage::Refused),
        Ok(mut scene) => {
            scene.planning.resolution = scene.planning.resolution.max(0.05);
            let cells = scene.covering_raster().cell_count();
            if cells > FUZZ_RASTER_CELLS || scene.targets.len() > 12 {
                return Ok(Stage::Read);
            }
            let deadline = rhtp::deadline::Deadline::none();
            let map = rhtp::ptrm::ReachabilityMap::initial(&scene, &deadline)
                .map_err(|error| error.to_string())?;
            let partition = rhtp::partition::Partition::build(&scene, &map, &deadline)
                .map_err(|error| error.to_string())?;
            let distances = partition
                .region_distances(&deadline)
                .map_err(|error| error.to_string())?;
            if distances.len() != partition.region_count() {
                return Err(format!(
                    "{} regions but {} rows of region distances",
                    partition.region_count(),
                    distances.len()
                ));
            }
            Ok(Stage::Partitioned)
        }
    }
}

/// Writes bytes to a scratch file and reads it with the file readers
/// (which also check UTF-8 and detect the format).
fn read_files(bytes: Vec<u8>) -> Result<(), String> {
    let thread = format!("{:?}", std::thread::current().id());
    let stem: String = thread.chars().filter(char::is_ascii_alphanumeric).collect();
    let folder = std::env::temp_dir().join(format!("fuzz-readers-{}-{stem}", std::process::id()));
    std::fs::create_dir_all(&folder).map_err(|error| error.to_string())?;
    for extension in ["json", "tsp", "gtsp", "txt", "rhtp"] {
        let path = folder.join(format!("{FUZZ_FILE}-{stem}.{extension}"));
        std::fs::write(&path, &bytes).map_err(|error| error.to_string())?;
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let message = if extension == "rhtp" {
            rhtp::Scene::from_file(&path)
                .err()
                .map(|error| error.to_string())
        } else {
            io::read_instance_file(&path)
                .err()
                .map(|error| error.to_string())
        };
        let _ = std::fs::remove_file(&path);
        if let Some(message) = message {
            check_message(&message, &name).map_err(|problem| format!(".{extension}: {problem}"))?;
        }
    }
    // The folder is this thread's own, and empty again.
    let _ = std::fs::remove_dir(&folder);
    Ok(())
}

/// One structured change of a file.
#[derive(Debug, Clone)]
enum Mutation {
    DeleteLine(usize),
    DuplicateLine(usize),
    SwapLines(usize, usize),
    InsertLine(usize, &'static str),
    FlipByte(usize, u8),
    ReplaceNumber(usize, &'static str),
    Truncate(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        any::<usize>().prop_map(Mutation::DeleteLine),
        any::<usize>().prop_map(Mutation::DuplicateLine),
        (any::<usize>(), any::<usize>())
            .prop_map(|(first, second)| Mutation::SwapLines(first, second)),
        (any::<usize>(), prop::sample::select(HOSTILE_LINES))
            .prop_map(|(at, line)| Mutation::InsertLine(at, line)),
        (any::<usize>(), 1u8..=255).prop_map(|(at, mask)| Mutation::FlipByte(at, mask)),
        (any::<usize>(), prop::sample::select(HOSTILE_NUMBERS))
            .prop_map(|(at, number)| Mutation::ReplaceNumber(at, number)),
        (any::<usize>(), prop::sample::select(HOSTILE_NUMBERS))
            .prop_map(|(at, number)| Mutation::ReplaceNumber(at, number)),
        any::<usize>().prop_map(Mutation::Truncate),
    ]
}

/// Byte ranges of the number-like tokens of a text (a digit, or a sign or
/// point before a digit, followed by digits, points, signs and exponents).
fn number_spans(bytes: &[u8]) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut index = 0;
    while index < bytes.len() {
        let starts = bytes[index].is_ascii_digit()
            || (matches!(bytes[index], b'-' | b'+' | b'.')
                && bytes.get(index + 1).is_some_and(u8::is_ascii_digit));
        let after_word =
            index > 0 && (bytes[index - 1].is_ascii_alphanumeric() || bytes[index - 1] == b'_');
        if starts && !after_word {
            let begin = index;
            index += 1;
            while index < bytes.len()
                && (bytes[index].is_ascii_digit()
                    || matches!(bytes[index], b'.' | b'e' | b'E')
                    || (matches!(bytes[index], b'-' | b'+')
                        && matches!(bytes[index - 1], b'e' | b'E')))
            {
                index += 1;
            }
            spans.push((begin, index));
        } else {
            index += 1;
        }
    }
    spans
}

fn split_lines(bytes: &[u8]) -> Vec<Vec<u8>> {
    bytes
        .split_inclusive(|&byte| byte == b'\n')
        .map(<[u8]>::to_vec)
        .collect()
}

/// Applies a mutation to a file's bytes.
fn apply(bytes: &mut Vec<u8>, mutation: &Mutation) {
    match *mutation {
        Mutation::DeleteLine(at) => {
            let mut lines = split_lines(bytes);
            if !lines.is_empty() {
                let at = at % lines.len();
                lines.remove(at);
            }
            *bytes = lines.concat();
        }
        Mutation::DuplicateLine(at) => {
            let mut lines = split_lines(bytes);
            if !lines.is_empty() {
                let at = at % lines.len();
                let copy = lines[at].clone();
                lines.insert(at, copy);
            }
            *bytes = lines.concat();
        }
        Mutation::SwapLines(first, second) => {
            let mut lines = split_lines(bytes);
            if !lines.is_empty() {
                let count = lines.len();
                lines.swap(first % count, second % count);
            }
            *bytes = lines.concat();
        }
        Mutation::InsertLine(at, line) => {
            let mut lines = split_lines(bytes);
            let at = at % (lines.len() + 1);
            lines.insert(at, format!("{line}\n").into_bytes());
            *bytes = lines.concat();
        }
        Mutation::FlipByte(at, mask) => {
            if !bytes.is_empty() {
                let at = at % bytes.len();
                bytes[at] ^= mask;
            }
        }
        Mutation::ReplaceNumber(at, number) => {
            let spans = number_spans(bytes);
            if !spans.is_empty() {
                let (begin, end) = spans[at % spans.len()];
                bytes.splice(begin..end, number.bytes());
            }
        }
        Mutation::Truncate(at) => {
            let at = at % (bytes.len() + 1);
            bytes.truncate(at);
        }
    }
}

/// A seed and the mutations applied to it.
fn mutated_seed(kinds: &'static [Kind]) -> impl Strategy<Value = (String, Kind, Vec<u8>)> {
    let chosen: Vec<Seed> = seeds()
        .iter()
        .filter(|seed| kinds.contains(&seed.kind))
        .cloned()
        .collect();
    assert!(!chosen.is_empty(), "no seed files of kinds {kinds:?}");
    (
        prop::sample::select(chosen),
        prop::collection::vec(mutation(), 1..5),
    )
        .prop_map(|(seed, mutations)| {
            let mut bytes = seed.bytes.clone();
            for mutation in &mutations {
                apply(&mut bytes, mutation);
            }
            (seed.name, seed.kind, bytes)
        })
}

/// Reads mutated bytes with the reader of their kind (and, for instance
/// files, the other two covertour readers too).
fn read_mutated(kind: Kind, bytes: Vec<u8>) -> Result<(), String> {
    guarded(move || {
        let text = String::from_utf8_lossy(&bytes).into_owned();
        match kind {
            Kind::Instance(_) => read_instance_text(&text),
            Kind::Scene => read_scene_text(&text).map(|_| ()),
        }
    })
}

const INSTANCE_KINDS: &[Kind] = &[
    Kind::Instance(FileFormat::Json),
    Kind::Instance(FileFormat::Tsplib),
    Kind::Instance(FileFormat::Gtsplib),
];
const SCENE_KINDS: &[Kind] = &[Kind::Scene];

proptest! {
    #![proptest_config(config())]

    #[test]
    fn arbitrary_bytes_through_the_file_readers(
        bytes in prop::collection::vec(any::<u8>(), 0..400)
    ) {
        let outcome = guarded(move || read_files(bytes));
        prop_assert!(outcome.is_ok(), "{}", outcome.unwrap_err());
    }

    #[test]
    fn arbitrary_text_through_the_text_readers(text in "\\PC{0,300}") {
        let outcome = guarded(move || {
            read_instance_text(&text)?;
            read_scene_text(&text).map(|_| ())
        });
        prop_assert!(outcome.is_ok(), "{}", outcome.unwrap_err());
    }

    #[test]
    fn mutated_instance_files((name, kind, bytes) in mutated_seed(INSTANCE_KINDS)) {
        let outcome = read_mutated(kind, bytes);
        prop_assert!(outcome.is_ok(), "seed {}: {}", name, outcome.unwrap_err());
    }

    #[test]
    fn mutated_scene_files((name, kind, bytes) in mutated_seed(SCENE_KINDS)) {
        let outcome = read_mutated(kind, bytes);
        prop_assert!(outcome.is_ok(), "seed {}: {}", name, outcome.unwrap_err());
    }
}

#[test]
fn mutations_change_the_seeds_as_described() {
    let text = b"DIMENSION: 3\n1 0.5 -2e3\n2 7 8\n".to_vec();
    assert_eq!(
        number_spans(&text),
        vec![
            (11, 12),
            (13, 14),
            (15, 18),
            (19, 23),
            (24, 25),
            (26, 27),
            (28, 29)
        ]
    );
    let mut bytes = text.clone();
    apply(&mut bytes, &Mutation::ReplaceNumber(3, "NaN"));
    assert_eq!(bytes, b"DIMENSION: 3\n1 0.5 NaN\n2 7 8\n");
    let mut bytes = text.clone();
    apply(&mut bytes, &Mutation::DeleteLine(4));
    assert_eq!(bytes, b"DIMENSION: 3\n2 7 8\n");
    let mut bytes = text.clone();
    apply(&mut bytes, &Mutation::SwapLines(0, 2));
    assert_eq!(bytes, b"2 7 8\n1 0.5 -2e3\nDIMENSION: 3\n");
    let mut bytes = text.clone();
    apply(&mut bytes, &Mutation::DuplicateLine(0));
    assert_eq!(bytes, b"DIMENSION: 3\nDIMENSION: 3\n1 0.5 -2e3\n2 7 8\n");
    let mut bytes = text.clone();
    apply(&mut bytes, &Mutation::Truncate(16));
    assert_eq!(bytes, b"DIMENSION: 3\n1 0");
    let mut bytes = text;
    apply(&mut bytes, &Mutation::FlipByte(0, 0x20));
    assert_eq!(bytes[0], b'd');
    assert!(seeds().iter().any(|seed| seed.kind == Kind::Scene));
    assert!(seeds()
        .iter()
        .any(|seed| seed.kind == Kind::Instance(FileFormat::Json)));
}

#[test]
fn unmutated_seeds_are_read_and_small_scenes_partitioned() {
    let mut partitioned = 0;
    for seed in seeds() {
        let text = String::from_utf8(seed.bytes.clone()).unwrap();
        match seed.kind {
            Kind::Instance(format) => {
                if let Err(error) = io::read_instance_str(&text, &seed.name, format) {
                    panic!("{}: {error}", seed.name);
                }
            }
            Kind::Scene => {
                let stage = read_scene_text(&text).unwrap();
                assert_ne!(stage, Stage::Refused, "{}", seed.name);
                partitioned += usize::from(stage == Stage::Partitioned);
            }
        }
    }
    assert!(
        partitioned >= 10,
        "only {partitioned} seed scenes partitioned"
    );
}

#[test]
fn the_guard_catches_panics_and_bad_messages() {
    assert!(guarded(|| panic!("boom")).is_err());
    assert!(guarded(|| check_message("", FUZZ_FILE)).is_err());
    assert!(guarded(|| check_message("a\nb fuzz-case", FUZZ_FILE)).is_err());
    assert!(guarded(|| check_message("elsewhere: bad", FUZZ_FILE)).is_err());
    assert!(guarded(|| check_message("fuzz-case:3: bad", FUZZ_FILE)).is_ok());
}
