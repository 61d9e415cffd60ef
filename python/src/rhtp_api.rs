//! `covertour.rhtp`: scenes, plans with their rasters, field runs, the
//! paper's experiments and the merge of sharded runs, each the same
//! computation as the `rhtp` command with the same defaults.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use covertour::error::display_number;
use covertour::settings::Interrupt;
use covertour::Settings;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use rhtp::coverage::CoverageModel;
use rhtp::deadline::{Deadline, DEFAULT_TIME_LIMIT_SECONDS};
use rhtp::experiment::{ExperimentScene, RunRecord, Sweep};
use rhtp::field::{FieldRun, FieldSummary};
use rhtp::partition::{Partition, NO_REGION};
use rhtp::plan::{build_instance, plan_built, Request};
use rhtp::ptrm::ReachabilityMap;
use rhtp::refinement::Refinement;
use rhtp::shard::{ExperimentParameters, Merged, Shard, ShardFile, Study};

use crate::convert::{to_py, Tree};
use crate::{
    interruptible, one_line, raise, FieldError, PlanError, SceneError, SettingsError, ShardError,
};

/// The default solver time limit of each plan of a field run, seconds: the
/// `rhtp field --time-limit` default.
const DEFAULT_FIELD_PLAN_SECONDS: f64 = 10.0;

/// The enumeration budget of the plans of a field run: unlimited, as
/// `rhtp field` runs them (a camera view needs two to four stops, which the
/// cardinality-bounded enumeration proves in little memory).
const FIELD_ENUMERATION_BUDGET: u64 = u64::MAX;

/// The shipped scenes of the experiments, the default of `experiment`.
const EXPERIMENT_SCENES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../instances/experiments");

/// A `RuntimeError` of an error that the command line would also only
/// report (serialising, a thread pool).
fn runtime(error: impl std::fmt::Display) -> PyErr {
    PyRuntimeError::new_err(error.to_string())
}

/// A scene: the field, the robot, the planning parameters and the targets
/// (the `.rhtp` schema of the README).
///
/// `Scene(document)` builds one from a dict of the schema
/// (`{"name": ..., "field": {"min": [0, 0], "max": [1, 1]}, "targets":
/// [{"center": [x, y], "radius": r}, ...], ...}`), checked as a file is,
/// with `<memory>` for the file; `Scene.from_file(path)` reads a `.rhtp`
/// file, `Scene.from_toml(text)` its text.
#[pyclass(module = "covertour.rhtp", frozen)]
pub struct Scene {
    inner: rhtp::Scene,
    /// Where it came from, for messages (`<memory>` for a dict).
    source: PathBuf,
}

#[pymethods]
impl Scene {
    #[new]
    fn new(document: &Bound<'_, PyAny>) -> PyResult<Scene> {
        let tree = Tree::from_py(document, "scene")?;
        if !matches!(tree, Tree::Table(_)) {
            return Err(PyTypeError::new_err(
                "scene: expected a dict of the .rhtp schema",
            ));
        }
        let text = toml::to_string(&tree.to_toml("scene")?).map_err(runtime)?;
        Scene::from_toml(&text, rhtp::scene::in_memory())
    }

    /// Reads a `.rhtp` scene file; raises `SceneError` with the message
    /// `rhtp plan` prints.
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Scene> {
        let inner =
            rhtp::Scene::from_file(&path).map_err(|error| raise::<SceneError>(None, &error))?;
        Ok(Scene {
            inner,
            source: path,
        })
    }

    /// Reads scene text (TOML); `file` names it in messages.
    #[staticmethod]
    #[pyo3(signature = (text, file=rhtp::scene::in_memory()))]
    fn from_toml(text: &str, file: PathBuf) -> PyResult<Scene> {
        let inner = rhtp::Scene::from_toml(text, &file)
            .map_err(|error| raise::<SceneError>(None, &error))?;
        Ok(Scene {
            inner,
            source: file,
        })
    }

    /// The scene as `.rhtp` text (reading it back gives the same scene).
    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    /// The scene's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// The file it was read from (`<memory>` for text and dicts).
    #[getter]
    fn source(&self) -> String {
        self.source.display().to_string()
    }

    /// The targets: dicts of `center` (x, y), `radius`, `covariance` and
    /// `label`.
    #[getter]
    fn targets<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, pyo3::types::PyDict>>> {
        self.inner
            .targets
            .iter()
            .map(|target| {
                let dict = pyo3::types::PyDict::new(py);
                dict.set_item("center", (target.center.x, target.center.y))?;
                dict.set_item("radius", target.radius)?;
                dict.set_item("covariance", target.covariance)?;
                dict.set_item("label", target.label.clone())?;
                Ok(dict)
            })
            .collect()
    }

    /// The field rectangle: `((x_min, y_min), (x_max, y_max))`.
    #[getter]
    fn field(&self) -> ((f64, f64), (f64, f64)) {
        let field = &self.inner.field;
        ((field.min.x, field.min.y), (field.max.x, field.max.y))
    }

    /// The robot's start and goal: `((x, y), (x, y))`.
    #[getter]
    fn start_goal(&self) -> ((f64, f64), (f64, f64)) {
        let robot = &self.inner.robot;
        ((robot.start.x, robot.start.y), (robot.goal.x, robot.goal.y))
    }

    fn __repr__(&self) -> String {
        format!(
            "Scene(name={:?}, targets={}, source={:?})",
            self.inner.name,
            self.inner.targets.len(),
            self.source.display().to_string()
        )
    }
}

/// One of the names of a choice, or a `SettingsError` naming the setting.
fn named<T: Copy>(setting: &str, value: &str, choices: &[(&str, T)]) -> PyResult<T> {
    choices
        .iter()
        .find(|(name, _)| *name == value)
        .map(|(_, choice)| *choice)
        .ok_or_else(|| {
            let names: Vec<&str> = choices.iter().map(|(name, _)| *name).collect();
            SettingsError::new_err(format!(
                "{setting} = {value:?}: expected one of {}",
                names.join(", ")
            ))
        })
}

/// The scene with the partition rule and the coverage model given (as
/// `rhtp plan --partition --coverage-model` apply them).
fn scene_with(
    scene: &rhtp::Scene,
    partition: Option<&str>,
    coverage_model: Option<&str>,
) -> PyResult<rhtp::Scene> {
    let mut scene = scene.clone();
    if let Some(partition) = partition {
        let refinement = named(
            "partition",
            partition,
            &[("paper", Refinement::Paper), ("levels", Refinement::Levels)],
        )?;
        scene = scene.with_refinement(refinement);
    }
    if let Some(model) = coverage_model {
        let choices: Vec<(&str, CoverageModel)> = CoverageModel::ALL
            .iter()
            .map(|model| (model.name(), *model))
            .collect();
        scene = scene.with_coverage_model(named("coverage_model", model, &choices)?);
    }
    Ok(scene)
}

/// A scene given as a `Scene` or as the path of a `.rhtp` file.
fn scene_of(scene: &Bound<'_, PyAny>) -> PyResult<(rhtp::Scene, PathBuf)> {
    if let Ok(scene) = scene.cast::<Scene>() {
        let scene = scene.get();
        return Ok((scene.inner.clone(), scene.source.clone()));
    }
    let path: PathBuf = scene
        .extract()
        .map_err(|_| PyTypeError::new_err("scene: expected a Scene or the path of a .rhtp file"))?;
    let loaded = Scene::from_file(path)?;
    Ok((loaded.inner, loaded.source))
}

/// The settings of `rhtp`'s `--time-limit` (positive seconds), with an
/// interrupt.
fn time_limited(time_limit: Option<f64>, interrupt: &Interrupt) -> PyResult<Settings> {
    let mut settings = Settings::default().with_interrupt(interrupt.clone());
    if let Some(seconds) = time_limit {
        let limit = Duration::try_from_secs_f64(seconds)
            .ok()
            .filter(|limit| !limit.is_zero())
            .ok_or_else(|| {
                SettingsError::new_err(format!(
                    "time_limit = {}: expected a positive number of seconds",
                    display_number(seconds)
                ))
            })?;
        settings = settings.with_time_limit(limit);
    }
    Ok(settings)
}

/// A rayon pool of `threads` workers (default: all cores).
fn thread_pool(threads: Option<usize>) -> PyResult<rayon::ThreadPool> {
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(threads) = threads {
        if threads == 0 {
            return Err(SettingsError::new_err("threads = 0: expected at least 1"));
        }
        pool = pool.num_threads(threads);
    }
    pool.build().map_err(runtime)
}

/// Runs a study (a field or an experiment) on a pool of `threads`
/// workers, interruptibly: its result, wall time and whether Ctrl-C
/// stopped it.
fn run_study<T: Send>(
    py: Python<'_>,
    threads: Option<usize>,
    interrupt: &Interrupt,
    work: impl FnOnce() -> T + Send,
) -> PyResult<(T, f64, bool)> {
    let pool = thread_pool(threads)?;
    let clock = Instant::now();
    let result = interruptible(py, interrupt, || pool.install(work))?;
    Ok((result, clock.elapsed().as_secs_f64(), interrupt.is_raised()))
}

/// The text of a shard's file, as `--shard K/N --out DIR` writes it.
fn shard_text<'py>(
    py: Python<'py>,
    shard: Shard,
    study: Study,
    interrupted: bool,
    seconds: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let file = ShardFile::new(shard, study, interrupted, seconds);
    let text = serde_json::to_string(&file).map_err(runtime)? + "\n";
    Ok(text.into_pyobject(py)?.into_any())
}

/// A shard given as `"K/N"` or `(K, N)`.
fn shard_of(shard: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Shard>> {
    let Some(shard) = shard.filter(|shard| !shard.is_none()) else {
        return Ok(None);
    };
    let text = match shard.extract::<(usize, usize)>() {
        Ok((index, count)) => format!("{index}/{count}"),
        Err(_) => shard
            .extract::<String>()
            .map_err(|_| PyTypeError::new_err("shard: expected \"K/N\" or (K, N)"))?,
    };
    text.parse::<Shard>()
        .map(Some)
        .map_err(|error| raise::<ShardError>(None, &error))
}

/// A numpy array of `values` (native-endian bytes of `dtype`) in `shape`.
fn numpy_array<'py>(
    py: Python<'py>,
    bytes: &[u8],
    dtype: &str,
    shape: (usize, usize),
) -> PyResult<Bound<'py, PyAny>> {
    let numpy = py.import("numpy")?;
    numpy
        .getattr("frombuffer")?
        .call1((PyBytes::new(py, bytes), dtype))?
        .call_method1("reshape", (shape,))?
        .call_method0("copy")
}

/// A plan: the stops with their poses, the energy of eq. (2), the solver's
/// status, and the rasters it was made on.
///
/// `stops` are dicts (`region`, `pose` as `{"x", "y"}`, `targets`,
/// `region_minima` and `pose_probabilities` as `[target, probability]`
/// pairs), `poses` an `(n, 2)` array of the stops' poses in order,
/// `status` the solver's status in words. The rasters (`ptrm`, `partition`)
/// are arrays indexed `[row, column]` over the partition's raster, row 0 at
/// the lowest y: draw them with `imshow(..., origin="lower",
/// extent=plan.extent)`.
#[pyclass(module = "covertour.rhtp", frozen)]
pub struct Plan {
    plan: rhtp::plan::Plan,
    map: ReachabilityMap,
    partition: Arc<Partition>,
}

#[pymethods]
impl Plan {
    /// The stops, in the order the robot makes them.
    #[getter]
    fn stops<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.plan.stops)
    }

    /// The stops' poses as an `(n, 2)` numpy array.
    #[getter]
    fn poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let bytes: Vec<u8> = self
            .plan
            .stops
            .iter()
            .flat_map(|stop| [stop.pose.x, stop.pose.y])
            .flat_map(f64::to_ne_bytes)
            .collect();
        numpy_array(py, &bytes, "float64", (self.plan.stops.len(), 2))
    }

    /// The polyline travelled as an `(n, 2)` numpy array: the start, each
    /// pose, the goal, and the obstacle corners every detour turns at.
    #[getter]
    fn path<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let bytes: Vec<u8> = self
            .plan
            .path
            .iter()
            .flat_map(|point| [point.x, point.y])
            .flat_map(f64::to_ne_bytes)
            .collect();
        numpy_array(py, &bytes, "float64", (self.plan.path.len(), 2))
    }

    /// The energy of eq. (2): moves plus gamma times the path length.
    #[getter]
    fn energy(&self) -> f64 {
        self.plan.energy
    }

    /// The length of the path travelled (start -> poses -> goal, round
    /// the obstacles), metres.
    #[getter]
    fn path_length(&self) -> f64 {
        self.plan.path_length
    }

    /// The solver's objective.
    #[getter]
    fn objective(&self) -> f64 {
        self.plan.objective
    }

    /// The solver's status in words (`"optimal"`, `"time limit"`, ...).
    #[getter]
    fn status(&self) -> String {
        self.plan.status.to_string()
    }

    /// The solver's proven bound, if finite.
    #[getter]
    fn bound(&self) -> Option<f64> {
        self.plan.bound
    }

    /// The solver's relative gap, if known.
    #[getter]
    fn gap(&self) -> Option<f64> {
        self.plan.gap
    }

    /// Each target's success probability by the region values the plan
    /// counts: `[target, probability]` pairs.
    #[getter]
    fn success(&self) -> Vec<(usize, f64)> {
        self.plan.success.clone()
    }

    /// Each target's success probability at the poses.
    #[getter]
    fn pose_success(&self) -> Vec<(usize, f64)> {
        self.plan.pose_success.clone()
    }

    /// Number of regions of the partition.
    #[getter]
    fn regions(&self) -> usize {
        self.plan.regions
    }

    /// Seconds per stage: `ptrm`, `partition`, `distances`, `solve`,
    /// `poses`.
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.plan.times)
    }

    /// The raster's cell size, metres.
    #[getter]
    fn resolution(&self) -> f64 {
        self.partition.raster.resolution
    }

    /// `(x_min, x_max, y_min, y_max)` of the raster, metres (matplotlib's
    /// `extent`).
    #[getter]
    fn extent(&self) -> (f64, f64, f64, f64) {
        let raster = &self.partition.raster;
        let step = raster.resolution;
        let x_min = raster.first_column as f64 * step;
        let y_min = raster.first_row as f64 * step;
        (
            x_min,
            x_min + raster.columns as f64 * step,
            y_min,
            y_min + raster.rows as f64 * step,
        )
    }

    /// The PTRM: at each cell centre the highest `p_i` over the targets
    /// whose support holds it (the map `rhtp plan --svg` draws), float64.
    #[getter]
    fn ptrm<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let raster = self.partition.raster;
        let supports: Vec<(rhtp::Point, f64)> = self
            .map
            .targets()
            .iter()
            .map(|target| (target.center(), target.support().1))
            .collect();
        let mut bytes = Vec::with_capacity(raster.rows * raster.columns * 8);
        for row in 0..raster.rows {
            for column in 0..raster.columns {
                let point = raster.center(row, column);
                let value = supports
                    .iter()
                    .enumerate()
                    .filter(|(_, &(center, outer))| center.distance(point) <= outer)
                    .map(|(target, _)| self.map.probability(target, point))
                    .fold(0.0, f64::max);
                bytes.extend(value.to_ne_bytes());
            }
        }
        numpy_array(py, &bytes, "float64", (raster.rows, raster.columns))
    }

    /// The task space partition: each cell's region index, -1 where no
    /// region is, int64.
    #[getter]
    fn partition<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let raster = self.partition.raster;
        let bytes: Vec<u8> = self
            .partition
            .labels
            .iter()
            .map(|&label| {
                if label == NO_REGION {
                    -1i64
                } else {
                    i64::from(label)
                }
            })
            .flat_map(i64::to_ne_bytes)
            .collect();
        numpy_array(py, &bytes, "int64", (raster.rows, raster.columns))
    }

    /// The plan as the JSON text `rhtp plan --json` prints.
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(&self.plan).map_err(runtime)
    }

    fn __repr__(&self) -> String {
        format!(
            "Plan(scene={:?}, stops={}, energy={:.4}, status={:?})",
            self.plan.scene,
            self.plan.stops.len(),
            self.plan.energy,
            self.plan.status.to_string()
        )
    }
}

/// Plans `scene` as `rhtp plan` does (the same stages, deadline and
/// messages, `source` naming the scene in them).
fn plan_scene(
    py: Python<'_>,
    scene: rhtp::Scene,
    source: &Path,
    time_limit: f64,
) -> PyResult<Plan> {
    let started = Instant::now();
    let interrupt = Interrupt::new();
    let settings = time_limited(Some(time_limit), &interrupt)?;
    let context = format!("{}: cannot plan", source.display());
    let planned = interruptible(py, &interrupt, || {
        let deadline = Deadline::new(started, &settings);
        let clock = Instant::now();
        let map = ReachabilityMap::initial(&scene, &deadline)?;
        let ptrm_seconds = clock.elapsed().as_secs_f64();
        let request = Request::initial(&scene, &map);
        let built = build_instance(&request, &deadline)?;
        let plan = plan_built(&request, &built, &settings, &deadline, ptrm_seconds)?;
        Ok::<_, rhtp::PlanError>(Plan {
            plan,
            map,
            partition: built.partition,
        })
    })?;
    planned.map_err(|error| raise::<PlanError>(Some(&context), &error))
}

/// Plans a scene as `rhtp plan SCENE` does: the PTRM, the partition, the
/// region distances, the exact solve and the poses, within `time_limit`
/// seconds (default 60, over the whole pipeline). `partition` (`"paper"`,
/// `"levels"`) and `coverage_model` (`"pose"`, `"region-average"`)
/// override the scene's. Raises `PlanError` (infeasible scene, a limit hit
/// before any plan) with the message `rhtp plan` prints, `SettingsError`
/// for a bad option.
#[pyfunction]
#[pyo3(signature = (scene, *, time_limit=DEFAULT_TIME_LIMIT_SECONDS, partition=None, coverage_model=None))]
fn plan(
    py: Python<'_>,
    scene: &Scene,
    time_limit: f64,
    partition: Option<&str>,
    coverage_model: Option<&str>,
) -> PyResult<Plan> {
    time_limited(Some(time_limit), &Interrupt::new())?;
    let planned = scene_with(&scene.inner, partition, coverage_model)?;
    plan_scene(py, planned, &scene.source, time_limit)
}

/// Reads a `.rhtp` file and plans it (as `plan`): `rhtp plan PATH`.
#[pyfunction]
#[pyo3(signature = (path, *, time_limit=DEFAULT_TIME_LIMIT_SECONDS, partition=None, coverage_model=None))]
fn plan_file(
    py: Python<'_>,
    path: PathBuf,
    time_limit: f64,
    partition: Option<&str>,
    coverage_model: Option<&str>,
) -> PyResult<Plan> {
    time_limited(Some(time_limit), &Interrupt::new())?;
    let scene = Scene::from_file(path)?;
    let planned = scene_with(&scene.inner, partition, coverage_model)?;
    plan_scene(py, planned, &scene.source, time_limit)
}

/// A generated field, as `rhtp generate-field` writes it: one row of
/// `length` by `width` metres with a Poisson number of weeds (mean
/// `density * length * width`) placed by `pattern` (`"thomas"`, the
/// default, or `"uniform"`), and the default camera. The same arguments
/// give the same scene on every machine. Raises `FieldError` for a
/// parameter out of its domain.
#[pyfunction]
#[pyo3(signature = (length, density, *, width=1.0, pattern="thomas", seed=1))]
fn generate_field(
    length: f64,
    density: f64,
    width: f64,
    pattern: &str,
    seed: u64,
) -> PyResult<Scene> {
    let pattern = named(
        "pattern",
        pattern,
        &[
            ("uniform", rhtp::field::FieldPattern::Uniform),
            ("thomas", rhtp::field::FieldPattern::Thomas),
        ],
    )?;
    let spec = rhtp::field::FieldSpec {
        length,
        width,
        density,
        pattern,
        seed,
    };
    let inner =
        rhtp::field::generate_field(&spec).map_err(|error| raise::<FieldError>(None, &error))?;
    Ok(Scene {
        inner,
        source: rhtp::scene::in_memory(),
    })
}

/// A field run: RHTP against Naive-CAPM cycle by cycle on the same draws.
///
/// `per_cycle` is the per-cycle table (one dict per cycle: `cycle`,
/// `targets`, `row_length`, and `rhtp` and `naive` with `energy`, `stops`,
/// `path_length`, `replans`, `plan_seconds` as `{"mean", "half_width"}`),
/// `summary` the whole summary (the object `rhtp field --json` prints),
/// `runs_csv()` and `summary_csv()` the files `rhtp field --out DIR`
/// writes.
#[pyclass(module = "covertour.rhtp", frozen)]
pub struct FieldResult {
    run: FieldRun,
    summary: FieldSummary,
    seconds: f64,
    interrupted: bool,
}

impl FieldResult {
    fn new(scene: &rhtp::Scene, run: FieldRun, seconds: f64, interrupted: bool) -> FieldResult {
        let summary = rhtp::field::summarise(scene, &run);
        FieldResult {
            run,
            summary,
            seconds,
            interrupted,
        }
    }
}

#[pymethods]
impl FieldResult {
    /// The per-cycle table: one dict per cycle.
    #[getter]
    fn per_cycle<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.summary.per_cycle)
    }

    /// The whole summary as a dict (NaN values as `None`).
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.summary)
    }

    /// Complete samples.
    #[getter]
    fn samples(&self) -> usize {
        self.run.samples.len()
    }

    /// Wall time of the run, seconds (of a merge: the shards' sum).
    #[getter]
    fn seconds(&self) -> f64 {
        self.seconds
    }

    /// Whether Ctrl-C stopped it (it then holds complete samples only).
    #[getter]
    fn interrupted(&self) -> bool {
        self.interrupted
    }

    /// Every run as CSV: `runs.csv` of `rhtp field --out` (timing in the
    /// last column).
    fn runs_csv(&self) -> String {
        rhtp::field::runs_csv(&self.run)
    }

    /// The summary as CSV: `summary.csv` of `rhtp field --out`.
    fn summary_csv(&self) -> String {
        rhtp::field::summary_csv(&self.summary)
    }

    /// The summary as the JSON text `rhtp field --json` prints.
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(&self.summary).map_err(runtime)
    }

    fn __repr__(&self) -> String {
        format!(
            "FieldResult(scene={:?}, cycles={}, samples={})",
            self.summary.scene,
            self.summary.cycles,
            self.run.samples.len()
        )
    }
}

/// Runs a field as `rhtp field SCENE` does, with the same defaults:
/// `samples` MPOI draws (default 1), `seed`, `threads` (default: all
/// cores), `time_limit` per plan (default 10 s), `coverage_model`.
/// `scene` is a `Scene` or the path of a `.rhtp` file.
///
/// Without `shard` it returns a `FieldResult`. With `shard` (`"K/N"` or
/// `(K, N)`) it runs that shard only and returns the text of its shard file
/// (what `rhtp field --shard K/N --out DIR` writes): run the `N` shards
/// anywhere, on a Dask cluster say, and `merge` their texts.
#[pyfunction]
#[pyo3(signature = (scene, *, samples=1, seed=1, threads=None, time_limit=DEFAULT_FIELD_PLAN_SECONDS, coverage_model=None, shard=None))]
#[allow(clippy::too_many_arguments)]
fn field<'py>(
    py: Python<'py>,
    scene: &Bound<'py, PyAny>,
    samples: usize,
    seed: u64,
    threads: Option<usize>,
    time_limit: f64,
    coverage_model: Option<&str>,
    shard: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let shard = shard_of(shard)?;
    if samples == 0 {
        return Err(SettingsError::new_err("samples = 0: expected at least 1"));
    }
    let (scene, _) = scene_of(scene)?;
    let scene = scene_with(&scene, None, coverage_model)?;
    let interrupt = Interrupt::new();
    let simulation = rhtp::simulate::SimulationSettings {
        solver: time_limited(Some(time_limit), &interrupt)?
            .with_enumeration_budget(FIELD_ENUMERATION_BUDGET),
        ..Default::default()
    };
    let (run, seconds, interrupted) = run_study(py, threads, &interrupt, || {
        rhtp::field::run_shard(
            &scene,
            samples,
            seed,
            shard.unwrap_or(Shard::WHOLE),
            &simulation,
            &|| {},
            None,
        )
    })?;
    match shard {
        Some(shard) => {
            let parameters = rhtp::shard::FieldParameters {
                scene: scene.to_toml(),
                samples,
                seed,
                time_limit,
            };
            let study = Study::field(parameters, &run);
            shard_text(py, shard, study, interrupted, seconds)
        }
        None => Ok(Bound::new(py, FieldResult::new(&scene, run, seconds, interrupted))?.into_any()),
    }
}

/// A run of the paper's experiments (Fig. 5 density sweep, Fig. 6 radius
/// sweep): `runs_csv()`, `summary_csv()`, `summary_markdown()` and
/// `plot_svg()` are the files `rhtp experiment` writes, `write(folder)`
/// writes them all as it does.
#[pyclass(module = "covertour.rhtp", frozen)]
pub struct ExperimentResult {
    parameters: ExperimentParameters,
    records: Vec<RunRecord>,
    seconds: f64,
    interrupted: bool,
}

impl ExperimentResult {
    fn summary_rows(&self) -> Vec<rhtp::experiment::SummaryRow> {
        // The bindings run the density and radius sweeps, which have a
        // value per run (the view sweep, which has none, is the CLI's).
        match self.parameters.sweep.value() {
            Some(value) => rhtp::experiment::summarise(&self.records, value),
            None => Vec::new(),
        }
    }
}

#[pymethods]
impl ExperimentResult {
    /// The sweep's name (`density`, `radius`).
    #[getter]
    fn sweep(&self) -> &'static str {
        self.parameters.sweep.name()
    }

    /// Number of run records (two planners per scene and draw).
    #[getter]
    fn runs(&self) -> usize {
        self.records.len()
    }

    /// Wall time of the run, seconds (of a merge: the shards' sum).
    #[getter]
    fn seconds(&self) -> f64 {
        self.seconds
    }

    /// Whether Ctrl-C stopped it (it then holds complete runs only).
    #[getter]
    fn interrupted(&self) -> bool {
        self.interrupted
    }

    /// The summary rows (one per sweep value and planner) as dicts.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.summary_rows())
    }

    /// `runs.csv`.
    fn runs_csv(&self) -> String {
        rhtp::experiment::records_csv(&self.records)
    }

    /// `summary.csv`.
    fn summary_csv(&self) -> String {
        rhtp::experiment::summary_csv(&self.summary_rows(), self.parameters.sweep.name())
    }

    /// `summary.md`.
    fn summary_markdown(&self) -> String {
        rhtp::experiment::summary_markdown(&self.summary_rows(), self.parameters.sweep.name())
    }

    /// The figure, as SVG text.
    fn plot_svg(&self) -> PyResult<String> {
        let parameters = &self.parameters;
        let title = format!(
            "RHTP vs Naive-CAPM against {} ({} scenes x {} draws, partition {}, coverage model {})",
            parameters.sweep.name(),
            parameters.scenes,
            parameters.samples,
            parameters.partition,
            parameters.coverage_model
        );
        rhtp::experiment::plot_svg(&self.summary_rows(), parameters.sweep.label(), &title)
            .map_err(runtime)
    }

    /// Writes runs.csv, summary.csv, summary.md and SWEEP.svg into
    /// `folder` (created if needed), as `rhtp experiment --out` does.
    fn write(&self, folder: PathBuf) -> PyResult<()> {
        std::fs::create_dir_all(&folder).map_err(|error| {
            PyOSError::new_err(format!("cannot create {}: {error}", folder.display()))
        })?;
        let files = [
            ("runs.csv".to_string(), self.runs_csv()),
            ("summary.csv".to_string(), self.summary_csv()),
            ("summary.md".to_string(), self.summary_markdown()),
            (
                format!("{}.svg", self.parameters.sweep.name()),
                self.plot_svg()?,
            ),
        ];
        for (name, text) in files {
            covertour::io::write_atomically(&folder.join(name), &text).map_err(|error| {
                PyOSError::new_err(one_line(
                    Some("cannot write the experiment's output"),
                    &error,
                ))
            })?;
        }
        Ok(())
    }

    fn __repr__(&self) -> String {
        format!(
            "ExperimentResult(sweep={:?}, runs={})",
            self.parameters.sweep.name(),
            self.records.len()
        )
    }
}

/// The scenes of an experiment, as `rhtp experiment` reads them: every
/// `.rhtp` file of `folder` in name order with the options applied, its
/// density the targets per square metre; the radius sweep takes the
/// density-5 scenes at each radius of [`rhtp::experiment::RADIUS_SWEEP`].
fn experiment_scenes(
    folder: &Path,
    sweep: Sweep,
    partition: Option<&str>,
    coverage_model: Option<&str>,
) -> PyResult<Vec<ExperimentScene>> {
    let entries = std::fs::read_dir(folder).map_err(|error| {
        PyOSError::new_err(format!(
            "cannot read the scene folder {}: {error}",
            folder.display()
        ))
    })?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|entry| entry.ok().map(|entry| entry.path()))
        .filter(|path| {
            path.extension()
                .is_some_and(|extension| extension == "rhtp")
        })
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(SceneError::new_err(format!(
            "{}: no .rhtp scenes",
            folder.display()
        )));
    }
    let mut scenes = Vec::with_capacity(files.len());
    for path in files {
        let scene = scene_with(&Scene::from_file(path)?.inner, partition, coverage_model)?;
        let density = rhtp::experiment::scene_density(&scene);
        scenes.push(ExperimentScene { scene, density });
    }
    if sweep == Sweep::Radius {
        let base: Vec<ExperimentScene> = scenes
            .into_iter()
            .filter(|entry| entry.density == 5)
            .collect();
        if base.is_empty() {
            return Err(SceneError::new_err(format!(
                "{}: no density-5 scenes for the radius sweep",
                folder.display()
            )));
        }
        scenes = rhtp::experiment::radius_sweep(&base);
    }
    Ok(scenes)
}

/// Runs the paper's experiment `sweep` (`"density"`: Fig. 5, `"radius"`:
/// Fig. 6) as `rhtp experiment SWEEP` does, with the same defaults:
/// `samples` draws per scene (1000), `seed`, `threads` (all cores), the
/// scene folder `scenes` (the shipped `instances/experiments`),
/// `partition`, `coverage_model`, `time_limit` per plan (none).
///
/// Without `shard` it returns an `ExperimentResult`; with `shard` (`"K/N"`
/// or `(K, N)`) the text of that shard's file, for `merge`.
#[pyfunction]
#[pyo3(signature = (sweep="density", *, samples=1000, seed=1, threads=None, scenes=None, partition=None, coverage_model=None, time_limit=None, shard=None))]
#[allow(clippy::too_many_arguments)]
fn experiment<'py>(
    py: Python<'py>,
    sweep: &str,
    samples: usize,
    seed: u64,
    threads: Option<usize>,
    scenes: Option<PathBuf>,
    partition: Option<&str>,
    coverage_model: Option<&str>,
    time_limit: Option<f64>,
    shard: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let sweep = named(
        "sweep",
        sweep,
        &[("density", Sweep::Density), ("radius", Sweep::Radius)],
    )?;
    let shard = shard_of(shard)?;
    let folder = scenes.unwrap_or_else(|| PathBuf::from(EXPERIMENT_SCENES));
    let scenes = experiment_scenes(&folder, sweep, partition, coverage_model)?;
    let interrupt = Interrupt::new();
    let simulation = rhtp::simulate::SimulationSettings {
        solver: time_limited(time_limit, &interrupt)?,
        ..Default::default()
    };
    let parameters = ExperimentParameters {
        sweep,
        samples,
        seed,
        time_limit,
        partition: scenes[0].scene.planning.refinement,
        coverage_model: scenes[0].scene.planning.coverage_model,
        scenes: scenes.len(),
        scenes_fingerprint: rhtp::shard::scenes_fingerprint(&scenes),
        view: None,
    };
    let (records, seconds, interrupted) = run_study(py, threads, &interrupt, || {
        rhtp::experiment::run_shard(
            &scenes,
            samples,
            seed,
            shard.unwrap_or(Shard::WHOLE),
            &simulation,
            &|| {},
        )
    })?;
    match shard {
        Some(shard) => {
            let study = Study::experiment(parameters, &records);
            shard_text(py, shard, study, interrupted, seconds)
        }
        None => Ok(Bound::new(
            py,
            ExperimentResult {
                parameters,
                records,
                seconds,
                interrupted,
            },
        )?
        .into_any()),
    }
}

/// Merges the shards of one sharded `field` or `experiment` run, as `rhtp
/// merge` does: each item is a shard file's text (what `field(...,
/// shard=...)` returns) or the path (`pathlib.Path`) of a shard file.
/// Returns the `FieldResult` or `ExperimentResult` of the whole run, the
/// same as the unsharded run's but for timing. Raises `ShardError` when the
/// shards do not make up one run, with the message `rhtp merge` prints.
#[pyfunction]
fn merge<'py>(py: Python<'py>, shards: Vec<Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyAny>> {
    let mut files = Vec::with_capacity(shards.len());
    for (index, shard) in shards.iter().enumerate() {
        let (path, text) = match shard.extract::<String>() {
            Ok(text) => (PathBuf::from(format!("<shard text {}>", index + 1)), text),
            Err(_) => {
                let path: PathBuf = shard.extract().map_err(|_| {
                    PyTypeError::new_err(format!(
                        "shards[{index}]: expected a shard file's text or a pathlib.Path"
                    ))
                })?;
                let text = std::fs::read_to_string(&path).map_err(|error| {
                    raise::<ShardError>(
                        Some(&format!("{}: cannot read the shard file", path.display())),
                        &error,
                    )
                })?;
                (path, text)
            }
        };
        let file: ShardFile = serde_json::from_str(&text).map_err(|error| {
            raise::<ShardError>(
                Some(&format!(
                    "{}: not a shard file of {}",
                    path.display(),
                    rhtp::shard::SHARD_FORMAT
                )),
                &error,
            )
        })?;
        files.push((path, file));
    }
    let merged = rhtp::shard::merge(files).map_err(|error| raise::<ShardError>(None, &error))?;
    Ok(match merged {
        Merged::Field(merged) => Bound::new(
            py,
            FieldResult::new(
                &merged.scene,
                merged.run,
                merged.seconds,
                merged.interrupted,
            ),
        )?
        .into_any(),
        Merged::Experiment(merged) => Bound::new(
            py,
            ExperimentResult {
                parameters: merged.parameters,
                records: merged.records,
                seconds: merged.seconds,
                interrupted: merged.interrupted,
            },
        )?
        .into_any(),
    })
}

/// Adds the planner's classes and functions to the module.
pub(crate) fn register(module: &Bound<'_, PyModule>) -> PyResult<()> {
    module.add_class::<Scene>()?;
    module.add_class::<Plan>()?;
    module.add_class::<FieldResult>()?;
    module.add_class::<ExperimentResult>()?;
    module.add_function(wrap_pyfunction!(plan, module)?)?;
    module.add_function(wrap_pyfunction!(plan_file, module)?)?;
    module.add_function(wrap_pyfunction!(generate_field, module)?)?;
    module.add_function(wrap_pyfunction!(field, module)?)?;
    module.add_function(wrap_pyfunction!(experiment, module)?)?;
    module.add_function(wrap_pyfunction!(merge, module)?)?;
    Ok(())
}
