//! Sharding a study across machines: `--shard K/N` of `rhtp field` and
//! `rhtp experiment`, and `rhtp merge`.
//!
//! **Shards.** A study is a list of pairs: (cycle, sample) pairs of a field
//! in cycle-major order ([`crate::field::field_pairs`]), (scene, sample)
//! pairs of an experiment in scene-major order
//! ([`crate::experiment::experiment_pairs`]). Shard `K` of `N` (`K` counts
//! from 1, as Slurm's `--array=1-N` and GNU parallel's `{#}` do) runs the
//! contiguous chunk `[(K - 1) P / N, K P / N)` of the `P` pairs
//! ([`Shard::chunk`]): every pair belongs to exactly one shard, chunk sizes
//! differ by at most one, and a field's shard plans the initial plans of
//! few cycles (the initial plan of a cycle is shared by its samples). The
//! draw of a pair depends only on the seed and its indices
//! ([`crate::experiment::run_seed`]), so a pair's run is the same in any
//! shard.
//!
//! **Shard files** ([`ShardFile`], JSON of format [`SHARD_FORMAT`]): the
//! shard, whether it was interrupted, its wall time, the parameters every
//! shard of the run must agree on ([`FieldParameters`],
//! [`ExperimentParameters`]), and the run records. Floats are written as
//! strings in Rust's shortest round-trip notation (`NaN` included), which
//! read back to the same bits.
//!
//! **Merging** ([`merge`]): the files must be of one run (same kind, same
//! `N`, same parameters, every `K` of `1..=N` exactly once, every record
//! inside its shard's chunk); the records are put together as the
//! unsharded run holds them, and the caller writes them with the functions
//! of the unsharded command. Everything but timing is then identical to
//! the unsharded run. A field sample counts only when all its cycles are
//! complete, over all shards, as in an unsharded run after an interrupt.

use std::collections::HashSet;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::coverage::CoverageModel;
use crate::error::ShardError;
use crate::experiment::{ExperimentScene, Planner, RunRecord, RunStatus, Sweep};
use crate::field::{cycles, CycleRun, FieldRun};
use crate::refinement::Refinement;
use crate::scene::Scene;
use crate::simulate::Outcome;
use crate::view::ViewStudy;

/// The `format` of the shard files this version writes and reads.
pub const SHARD_FORMAT: &str = "rhtp-shard/1";

/// Shard `K` of `N` of a study (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    index: usize,
    count: usize,
}

impl Shard {
    /// The whole study: shard 1 of 1.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// Shard `index` of `count`, if `1 <= index <= count`.
    pub fn new(index: usize, count: usize) -> Option<Shard> {
        (1..=count)
            .contains(&index)
            .then_some(Shard { index, count })
    }

    /// `K`, from 1.
    pub fn index(self) -> usize {
        self.index
    }

    /// `N`.
    pub fn count(self) -> usize {
        self.count
    }

    /// The shard's pairs of `total`: `[(K - 1) total / N, K total / N)`.
    pub fn chunk(self, total: usize) -> Range<usize> {
        let bound = |index: usize| (index as u128 * total as u128 / self.count as u128) as usize;
        bound(self.index - 1)..bound(self.index)
    }

    /// The name of its shard file: `shard-K-of-N.json`.
    pub fn file_name(self) -> String {
        format!("shard-{}-of-{}.json", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = ShardError;

    /// Reads `K/N` (whole numbers, `1 <= K <= N`).
    fn from_str(text: &str) -> Result<Shard, ShardError> {
        let whole = |part: &str| {
            (!part.is_empty() && part.bytes().all(|byte| byte.is_ascii_digit()))
                .then(|| part.parse::<usize>().ok())
                .flatten()
        };
        text.split_once('/')
            .and_then(|(index, count)| Shard::new(whole(index)?, whole(count)?))
            .ok_or_else(|| ShardError::Spec {
                value: text.to_string(),
            })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, formatter: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(formatter, "{}/{}", self.index, self.count)
    }
}

/// Serde of an `f64` as a string in Rust's shortest round-trip notation
/// (`NaN`, `inf` and `-inf` included): it reads back to the same value.
mod exact {
    use serde::{de::Error, Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(value: &f64, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(value)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(deserializer: D) -> Result<f64, D::Error> {
        let text = String::deserialize(deserializer)?;
        text.parse()
            .map_err(|_| D::Error::custom(format!("\"{text}\" is not a number")))
    }
}

/// [`exact`] of an `Option<f64>` (`null` for none).
mod exact_option {
    use serde::{de::Error, Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(value: &Option<f64>, serializer: S) -> Result<S::Ok, S::Error> {
        match value {
            Some(value) => serializer.collect_str(value),
            None => serializer.serialize_none(),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(
        deserializer: D,
    ) -> Result<Option<f64>, D::Error> {
        Option::<String>::deserialize(deserializer)?
            .map(|text| {
                text.parse()
                    .map_err(|_| D::Error::custom(format!("\"{text}\" is not a number")))
            })
            .transpose()
    }
}

/// [`Outcome`] in a shard file, floats [`exact`] (serde's remote derive:
/// the fields of the original, in its order).
#[derive(Serialize, Deserialize)]
#[serde(remote = "Outcome")]
struct OutcomeDef {
    #[serde(with = "exact")]
    path_length: f64,
    stops: usize,
    #[serde(with = "exact")]
    energy: f64,
    replans: usize,
    unflamed: usize,
    #[serde(with = "exact")]
    planning_seconds: f64,
    capped: bool,
    limited_plans: usize,
}

/// [`CycleRun`] in a shard file.
#[derive(Serialize, Deserialize)]
#[serde(remote = "CycleRun")]
struct CycleRunDef {
    sample: usize,
    cycle: usize,
    planner: Planner,
    status: RunStatus,
    #[serde(with = "OutcomeDef")]
    outcome: Outcome,
    #[serde(with = "exact")]
    plan_seconds: f64,
}

/// [`RunRecord`] in a shard file.
#[derive(Serialize, Deserialize)]
#[serde(remote = "RunRecord")]
struct RunRecordDef {
    scene: String,
    density: usize,
    #[serde(with = "exact")]
    radius: f64,
    partition: Refinement,
    sample: usize,
    planner: Planner,
    status: RunStatus,
    #[serde(with = "OutcomeDef")]
    outcome: Outcome,
}

/// A field run's [`CycleRun`] in a shard file, floats exact.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FieldRecord(#[serde(with = "CycleRunDef")] pub CycleRun);

/// An experiment's [`RunRecord`] in a shard file, floats exact.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ExperimentRecord(#[serde(with = "RunRecordDef")] pub RunRecord);

/// What every shard of one `rhtp field` run must agree on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FieldParameters {
    /// The field scene as run (coverage model of the command line
    /// applied), [`Scene::to_toml`].
    pub scene: String,
    /// `--samples`.
    pub samples: usize,
    /// `--seed`.
    pub seed: u64,
    /// `--time-limit`, seconds.
    #[serde(with = "exact")]
    pub time_limit: f64,
}

impl FieldParameters {
    /// The fields as (name, value) to compare and to name in errors (the
    /// scene by its [`fingerprint`]).
    fn fields(&self) -> Vec<(&'static str, String)> {
        vec![
            ("scene", format!("fingerprint {}", fingerprint(&self.scene))),
            ("samples", self.samples.to_string()),
            ("seed", self.seed.to_string()),
            ("time_limit", self.time_limit.to_string()),
        ]
    }
}

/// What every shard of one `rhtp experiment` run must agree on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExperimentParameters {
    /// The sweep.
    pub sweep: Sweep,
    /// `--samples` (draws per scene).
    pub samples: usize,
    /// `--seed`.
    pub seed: u64,
    /// `--time-limit`, seconds (none by default).
    #[serde(with = "exact_option")]
    pub time_limit: Option<f64>,
    /// The partition rule of the scenes as run.
    pub partition: Refinement,
    /// The coverage model of the scenes as run.
    pub coverage_model: CoverageModel,
    /// Scenes of the sweep.
    pub scenes: usize,
    /// [`fingerprint`] of the scenes as run, their [`Scene::to_toml`] one
    /// after another ([`scenes_fingerprint`]).
    pub scenes_fingerprint: String,
    /// The view study's sweep (`None` for the density and radius sweeps;
    /// absent from their files).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub view: Option<ViewStudy>,
}

impl ExperimentParameters {
    /// The fields as (name, value) to compare and to name in errors.
    fn fields(&self) -> Vec<(&'static str, String)> {
        vec![
            ("sweep", self.sweep.to_string()),
            ("samples", self.samples.to_string()),
            ("seed", self.seed.to_string()),
            (
                "time_limit",
                self.time_limit
                    .map_or_else(|| "none".into(), |limit| limit.to_string()),
            ),
            ("partition", self.partition.to_string()),
            ("coverage_model", self.coverage_model.to_string()),
            (
                "view",
                self.view
                    .as_ref()
                    .map_or_else(|| "none".into(), ToString::to_string),
            ),
            ("scenes", self.scenes.to_string()),
            ("scenes_fingerprint", self.scenes_fingerprint.clone()),
        ]
    }
}

/// The FNV-1a 64-bit hash of `text` as 16 hex digits: a fingerprint that
/// is the same on every machine and version.
pub fn fingerprint(text: &str) -> String {
    let hash = text.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |hash, byte| {
        (hash ^ u64::from(byte)).wrapping_mul(0x0000_0100_0000_01b3)
    });
    format!("{hash:016x}")
}

/// The [`fingerprint`] of an experiment's scenes as run: their
/// [`Scene::to_toml`], one after another.
pub fn scenes_fingerprint(scenes: &[ExperimentScene]) -> String {
    fingerprint(
        &scenes
            .iter()
            .map(|entry| entry.scene.to_toml())
            .collect::<String>(),
    )
}

/// The study a shard file holds a part of.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Study {
    /// A part of an `rhtp field` run.
    Field {
        /// The parameters.
        parameters: FieldParameters,
        /// The shard's runs.
        runs: Vec<FieldRecord>,
    },
    /// A part of an `rhtp experiment` run.
    Experiment {
        /// The parameters.
        parameters: ExperimentParameters,
        /// The shard's records, in the order of its pairs.
        records: Vec<ExperimentRecord>,
    },
}

impl Study {
    /// `field` or `experiment`.
    pub fn kind(&self) -> &'static str {
        match self {
            Study::Field { .. } => "field",
            Study::Experiment { .. } => "experiment",
        }
    }
}

/// What a sharded run writes (`--out DIR` gets [`Shard::file_name`]).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ShardFile {
    /// [`SHARD_FORMAT`].
    pub format: String,
    /// Which shard.
    pub shard: Shard,
    /// Whether Ctrl-C stopped it (it then holds complete pairs only; a
    /// field shard complete samples of its pairs only).
    pub interrupted: bool,
    /// Its wall time, seconds.
    #[serde(with = "exact")]
    pub seconds: f64,
    /// The run's parameters and the shard's records.
    #[serde(flatten)]
    pub study: Study,
}

impl ShardFile {
    /// The file of `shard` of `study`, in the current [`SHARD_FORMAT`].
    pub fn new(shard: Shard, study: Study, interrupted: bool, seconds: f64) -> ShardFile {
        ShardFile {
            format: SHARD_FORMAT.to_string(),
            shard,
            interrupted,
            seconds,
            study,
        }
    }
}

impl Study {
    /// A field run's part.
    pub fn field(parameters: FieldParameters, field_run: &FieldRun) -> Study {
        let runs = field_run.runs.iter().cloned().map(FieldRecord).collect();
        Study::Field { parameters, runs }
    }

    /// An experiment run's part.
    pub fn experiment(parameters: ExperimentParameters, records: &[RunRecord]) -> Study {
        let records = records.iter().cloned().map(ExperimentRecord).collect();
        Study::Experiment {
            parameters,
            records,
        }
    }
}

/// Merged shards of a field run.
#[derive(Debug, Clone)]
pub struct MergedField {
    /// The field scene as run.
    pub scene: Scene,
    /// The parameters.
    pub parameters: FieldParameters,
    /// The run of the whole field.
    pub run: FieldRun,
    /// Whether a shard was interrupted.
    pub interrupted: bool,
    /// The sum of the shards' wall times, seconds.
    pub seconds: f64,
}

/// Merged shards of an experiment run.
#[derive(Debug, Clone)]
pub struct MergedExperiment {
    /// The parameters.
    pub parameters: ExperimentParameters,
    /// The records of the whole run, in its order.
    pub records: Vec<RunRecord>,
    /// Whether a shard was interrupted.
    pub interrupted: bool,
    /// The sum of the shards' wall times, seconds.
    pub seconds: f64,
}

/// What [`merge`] answers.
#[derive(Debug, Clone)]
pub enum Merged {
    /// A field run (boxed: it holds the scene).
    Field(Box<MergedField>),
    /// An experiment run.
    Experiment(MergedExperiment),
}

/// Why a record is wrong: the field, its value and what it must be.
type Misplaced = (&'static str, String, String);

/// A record error of `file`: record `record` of its `list`, and why.
fn record_error(file: &Path, list: &'static str, record: usize, why: Misplaced) -> ShardError {
    let (field, value, expected) = why;
    ShardError::Record {
        file: file.to_path_buf(),
        list,
        record,
        field,
        value,
        expected,
    }
}

/// Why a field shard's run does not belong where it is, if it does not:
/// `place` is the field's cycles and samples, the shard's chunk of the
/// cycle-major pairs and the shard; `seen` the shard's (pair, planner)s so
/// far.
fn misplaced_run(
    record: &CycleRun,
    place: (usize, usize, &Range<usize>, Shard),
    seen: &mut HashSet<(usize, Planner)>,
) -> Option<Misplaced> {
    let (cycles, samples, chunk, shard) = place;
    if record.cycle >= cycles {
        let expected = format!("a cycle below {cycles}");
        return Some(("cycle", record.cycle.to_string(), expected));
    }
    if record.sample >= samples {
        let expected = format!("a sample below {samples}");
        return Some(("sample", record.sample.to_string(), expected));
    }
    let pair = record.cycle * samples + record.sample;
    if !chunk.contains(&pair) {
        let expected = format!(
            "a cycle of the pairs {}..{} of shard {shard} (cycle-major)",
            chunk.start, chunk.end
        );
        return Some(("cycle", record.cycle.to_string(), expected));
    }
    if !seen.insert((pair, record.planner)) {
        let expected = format!(
            "one run of cycle {} sample {} by {}",
            record.cycle, record.sample, record.planner
        );
        return Some(("planner", record.planner.to_string(), expected));
    }
    None
}

/// Merges the shard files of one run (see the module documentation), in
/// any order, each with the path it was read from.
///
/// # Errors
/// [`ShardError::NoShards`] without files; [`ShardError::Format`],
/// [`ShardError::BadShard`] for a file of another format or an impossible
/// shard; [`ShardError::Mismatch`] for a file of another run (the first
/// field that differs from the first file); [`ShardError::Duplicate`] and
/// [`ShardError::Missing`] unless every `K` of `1..=N` comes exactly once;
/// [`ShardError::Record`] for a record outside its shard's pairs or a pair
/// and planner twice; [`ShardError::Scene`] if a field's scene does not
/// read.
pub fn merge(mut files: Vec<(PathBuf, ShardFile)>) -> Result<Merged, ShardError> {
    let Some((first, head)) = files.first() else {
        return Err(ShardError::NoShards);
    };
    let (first, head) = (first.clone(), head.clone());
    let first_fields = |study: &Study| -> Vec<(&'static str, String)> {
        match study {
            Study::Field { parameters, .. } => parameters.fields(),
            Study::Experiment { parameters, .. } => parameters.fields(),
        }
    };
    let expected_fields = first_fields(&head.study);
    for (file, shard_file) in &files {
        if shard_file.format != SHARD_FORMAT {
            return Err(ShardError::Format {
                file: file.clone(),
                found: shard_file.format.clone(),
                expected: SHARD_FORMAT,
            });
        }
        let shard = shard_file.shard;
        if Shard::new(shard.index, shard.count).is_none() {
            return Err(ShardError::BadShard {
                file: file.clone(),
                index: shard.index,
                count: shard.count,
            });
        }
        let mismatch = |field: &'static str, value: String, expected: String| {
            Err(ShardError::Mismatch {
                file: file.clone(),
                field,
                value,
                first: first.clone(),
                expected,
            })
        };
        if shard_file.study.kind() != head.study.kind() {
            return mismatch(
                "kind",
                shard_file.study.kind().into(),
                head.study.kind().into(),
            );
        }
        if shard.count != head.shard.count {
            return mismatch(
                "shard count N",
                shard.count.to_string(),
                head.shard.count.to_string(),
            );
        }
        for ((field, value), (_, expected)) in first_fields(&shard_file.study)
            .into_iter()
            .zip(&expected_fields)
        {
            if &value != expected {
                return mismatch(field, value, expected.clone());
            }
        }
    }
    files.sort_by_key(|(_, shard_file)| shard_file.shard.index);
    for pair in files.windows(2) {
        if pair[0].1.shard.index == pair[1].1.shard.index {
            return Err(ShardError::Duplicate {
                file: pair[1].0.clone(),
                index: pair[1].1.shard.index,
                count: pair[1].1.shard.count,
                other: pair[0].0.clone(),
            });
        }
    }
    let count = head.shard.count;
    if files.len() != count {
        let present: HashSet<usize> = files.iter().map(|(_, file)| file.shard.index).collect();
        let missing: Vec<String> = (1..=count)
            .filter(|index| !present.contains(index))
            .map(|index| index.to_string())
            .collect();
        return Err(ShardError::Missing {
            first,
            missing: missing.join(", "),
            count,
        });
    }
    let interrupted = files.iter().any(|(_, file)| file.interrupted);
    let seconds = files.iter().map(|(_, file)| file.seconds).sum();
    match head.study {
        Study::Field { parameters, .. } => {
            let scene = Scene::from_toml(&parameters.scene, &first)?;
            let cycles = cycles(&scene);
            let samples = parameters.samples;
            let total = cycles.len() * samples;
            let mut all: Vec<CycleRun> = Vec::new();
            for (file, shard_file) in files {
                let Study::Field { runs, .. } = shard_file.study else {
                    continue;
                };
                let chunk = shard_file.shard.chunk(total);
                let mut seen = HashSet::new();
                for (index, FieldRecord(record)) in runs.into_iter().enumerate() {
                    let place = (cycles.len(), samples, &chunk, shard_file.shard);
                    if let Some(why) = misplaced_run(&record, place, &mut seen) {
                        return Err(record_error(&file, "runs", index, why));
                    }
                    all.push(record);
                }
            }
            Ok(Merged::Field(Box::new(MergedField {
                run: FieldRun::from_runs(cycles, samples, all),
                scene,
                parameters,
                interrupted,
                seconds,
            })))
        }
        Study::Experiment { parameters, .. } => {
            let mut all: Vec<RunRecord> = Vec::new();
            for (file, shard_file) in files {
                let Study::Experiment { records, .. } = shard_file.study else {
                    continue;
                };
                for (index, ExperimentRecord(record)) in records.into_iter().enumerate() {
                    if record.sample >= parameters.samples {
                        let why = (
                            "sample",
                            record.sample.to_string(),
                            format!("a sample below {}", parameters.samples),
                        );
                        return Err(record_error(&file, "records", index, why));
                    }
                    all.push(record);
                }
            }
            Ok(Merged::Experiment(MergedExperiment {
                parameters,
                records: all,
                interrupted,
                seconds,
            }))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_read_k_of_n_from_one() {
        let shard: Shard = "2/3".parse().unwrap();
        assert_eq!((shard.index(), shard.count()), (2, 3));
        assert_eq!(shard.to_string(), "2/3");
        assert_eq!(shard.file_name(), "shard-2-of-3.json");
        for bad in [
            "0/4", "3/2", "a/b", "1/0", "1", "/", "1/", "+1/2", "1/2/3", " 1/2", "",
        ] {
            let error = bad.parse::<Shard>().unwrap_err();
            assert!(
                error
                    .to_string()
                    .starts_with(&format!("--shard {bad}: expected K/N")),
                "{bad}: {error}"
            );
        }
    }

    #[test]
    fn the_chunks_cover_every_pair_once_and_are_balanced() {
        for total in [0, 1, 2, 5, 7, 12, 100] {
            for count in 1..=9 {
                let mut next = 0;
                for index in 1..=count {
                    let chunk = Shard::new(index, count).unwrap().chunk(total);
                    assert_eq!(chunk.start, next, "{total} pairs, shard {index}/{count}");
                    let size = chunk.len();
                    assert!(
                        size == total / count || size == total.div_ceil(count),
                        "{total} pairs, shard {index}/{count}: {size}"
                    );
                    next = chunk.end;
                }
                assert_eq!(next, total);
            }
        }
        assert_eq!(Shard::WHOLE.chunk(17), 0..17);
    }

    #[test]
    fn the_fingerprint_is_fnv_1a() {
        // The published FNV-1a 64 test vectors.
        assert_eq!(fingerprint(""), "cbf29ce484222325");
        assert_eq!(fingerprint("a"), "af63dc4c8601ec8c");
        assert_eq!(fingerprint("foobar"), "85944171f73967e8");
    }
}
