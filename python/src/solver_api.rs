//! `covertour.Instance`, `covertour.solve`, `covertour.solve_file` and
//! `covertour.Solution`.

use std::cell::RefCell;
use std::path::PathBuf;
use std::time::Duration;

use covertour::error::display_number;
use covertour::plugin::{Event, Observer};
use covertour::settings::{Backend, Branching, CutPolicy, Interrupt, NodeSelection, Verbosity};
use covertour::Settings;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{to_py, Tree};
use crate::{interruptible, raise, ReadError, SettingsError, SolveError};

/// The file name that errors of an instance built in memory show.
const IN_MEMORY: &str = "<memory>";

/// An instance of probabilistic set cover with an embedded TSP.
///
/// Build it from a file (`Instance.from_file`: covertour/1 JSON, TSPLIB
/// `.tsp`, GTSPLIB `.gtsp`), from covertour/1 JSON text
/// (`Instance.from_json`), or from Python lists and numpy arrays:
///
/// ```python
/// Instance(costs=[0, 1, 1, 0], coordinates=[(0, 0), (1, .5), (1, -.5), (2, 0)],
///          targets=[{"delta": 0.7, "cover": [(1, 0.8), (2, 0.5)]}],
///          route="path", start=0, end=3, travel_weight=1.12)
/// ```
///
/// The arguments are checked as a covertour/1 file is (the same messages,
/// naming the field, with `<memory>` for the file): `costs` one per node;
/// `coordinates` one `(x, y)` per node (Euclidean distances, or the TSPLIB
/// rule `distance`: `"EUC_2D"`, `"CEIL_2D"`, `"ATT"`, `"GEO"`) or
/// `distances`, a full symmetric matrix; `targets` a list of
/// `{"delta": d, "cover": [(node, probability), ...]}` or
/// `{"exactly_one": True, "cover": [(node, 1.0), ...]}`, or instead
/// `probabilities`, a targets x nodes matrix, with `delta` (one number or
/// one per target); `route` `"path"` (with `start`, `end`) or `"tour"`
/// (with `start` a depot tour, without a free tour); `mandatory` and
/// `labels` optional, one per node.
#[pyclass(module = "covertour", frozen)]
pub struct Instance {
    pub(crate) inner: covertour::Instance,
}

impl Instance {
    /// Reads covertour/1 JSON text, `file` naming it in errors.
    fn read_json(text: &str, file: &str) -> PyResult<Instance> {
        covertour::io::json::read_json_str(text, file)
            .map(|inner| Instance { inner })
            .map_err(|error| raise::<ReadError>(None, &error))
    }
}

/// The covertour/1 targets of a probability matrix (targets x nodes) and
/// delta (a number or one per target): each row's positive entries.
fn matrix_targets(probabilities: &Tree, delta: &Tree) -> PyResult<serde_json::Value> {
    let type_error = |message: String| pyo3::exceptions::PyTypeError::new_err(message);
    let Tree::List(rows) = probabilities else {
        return Err(type_error(
            "probabilities: expected a targets x nodes matrix".into(),
        ));
    };
    let mut targets = Vec::with_capacity(rows.len());
    for (target, row) in rows.iter().enumerate() {
        let Tree::List(row) = row else {
            return Err(type_error(format!(
                "probabilities[{target}]: expected a row of probabilities"
            )));
        };
        let mut cover = Vec::new();
        for (node, value) in row.iter().enumerate() {
            let path = format!("probabilities[{target}][{node}]");
            match value {
                Tree::Int(0) => {}
                Tree::Float(zero) if *zero == 0.0 => {}
                Tree::Int(_) | Tree::Float(_) => {
                    cover.push(serde_json::json!([node, value.to_json(&path)?]))
                }
                _ => return Err(type_error(format!("{path}: expected a number"))),
            }
        }
        let target_delta = match delta {
            Tree::List(deltas) => deltas.get(target).ok_or_else(|| {
                type_error(format!(
                    "delta: {} values for {} targets",
                    deltas.len(),
                    rows.len()
                ))
            })?,
            single => single,
        };
        targets.push(serde_json::json!({
            "delta": target_delta.to_json(&format!("delta[{target}]"))?,
            "cover": cover,
        }));
    }
    Ok(serde_json::Value::Array(targets))
}

/// The value of an optional keyword argument as a tree.
fn tree_of(value: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Option<Tree>> {
    value
        .filter(|value| !value.is_none())
        .map(|value| Tree::from_py(value, name))
        .transpose()
}

#[pymethods]
impl Instance {
    #[new]
    #[pyo3(signature = (
        costs, targets=None, *, coordinates=None, distances=None, distance=None,
        probabilities=None, delta=None, route="path", start=None, end=None,
        travel_weight=1.0, mandatory=None, labels=None, name="instance"
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        costs: &Bound<'_, PyAny>,
        targets: Option<&Bound<'_, PyAny>>,
        coordinates: Option<&Bound<'_, PyAny>>,
        distances: Option<&Bound<'_, PyAny>>,
        distance: Option<&str>,
        probabilities: Option<&Bound<'_, PyAny>>,
        delta: Option<&Bound<'_, PyAny>>,
        route: &str,
        start: Option<&Bound<'_, PyAny>>,
        end: Option<&Bound<'_, PyAny>>,
        travel_weight: f64,
        mandatory: Option<&Bound<'_, PyAny>>,
        labels: Option<&Bound<'_, PyAny>>,
        name: &str,
    ) -> PyResult<Instance> {
        let type_error =
            |message: &str| pyo3::exceptions::PyTypeError::new_err(message.to_string());
        let Tree::List(costs) = Tree::from_py(costs, "costs")? else {
            return Err(type_error("costs: expected one cost per node"));
        };
        let per_node = |tree: Option<Tree>, field: &str| -> PyResult<Option<Vec<Tree>>> {
            match tree {
                None => Ok(None),
                Some(Tree::List(items)) if items.len() == costs.len() => Ok(Some(items)),
                Some(Tree::List(items)) => Err(type_error(&format!(
                    "{field}: {} entries for {} nodes (one per cost)",
                    items.len(),
                    costs.len()
                ))),
                Some(_) => Err(type_error(&format!("{field}: expected one entry per node"))),
            }
        };
        let coordinates = per_node(tree_of(coordinates, "coordinates")?, "coordinates")?;
        let mandatory = per_node(tree_of(mandatory, "mandatory")?, "mandatory")?;
        let labels = per_node(tree_of(labels, "labels")?, "labels")?;
        let mut nodes = Vec::with_capacity(costs.len());
        for (index, cost) in costs.iter().enumerate() {
            let mut node = serde_json::Map::new();
            node.insert("cost".into(), cost.to_json(&format!("costs[{index}]"))?);
            if let Some(coordinates) = &coordinates {
                let path = format!("coordinates[{index}]");
                match &coordinates[index] {
                    Tree::List(pair) if pair.len() == 2 => {
                        node.insert("x".into(), pair[0].to_json(&path)?);
                        node.insert("y".into(), pair[1].to_json(&path)?);
                    }
                    _ => return Err(type_error(&format!("{path}: expected an (x, y) pair"))),
                }
            }
            if let Some(mandatory) = &mandatory {
                node.insert(
                    "mandatory".into(),
                    mandatory[index].to_json(&format!("mandatory[{index}]"))?,
                );
            }
            if let Some(labels) = &labels {
                node.insert(
                    "label".into(),
                    labels[index].to_json(&format!("labels[{index}]"))?,
                );
            }
            nodes.push(serde_json::Value::Object(node));
        }
        let distance = match (tree_of(distances, "distances")?, distance, &coordinates) {
            (Some(matrix), None, None) => {
                serde_json::json!({ "matrix": matrix.to_json("distances")? })
            }
            (None, rule, Some(_)) => serde_json::Value::String(rule.unwrap_or("euclidean").into()),
            (Some(_), _, Some(_)) | (Some(_), Some(_), None) => return Err(type_error(
                "give either coordinates (with an optional distance rule) or distances, not both",
            )),
            (None, _, None) => {
                return Err(type_error(
                    "give coordinates (one (x, y) per node) or distances (a matrix)",
                ))
            }
        };
        let targets = match (
            tree_of(targets, "targets")?,
            tree_of(probabilities, "probabilities")?,
        ) {
            (Some(targets), None) => targets.to_json("targets")?,
            (None, Some(matrix)) => {
                let delta = tree_of(delta, "delta")?.ok_or_else(|| {
                    type_error("probabilities needs delta (one or one per target)")
                })?;
                matrix_targets(&matrix, &delta)?
            }
            (None, None) => serde_json::json!([]),
            (Some(_), Some(_)) => {
                return Err(type_error("give either targets or probabilities, not both"))
            }
        };
        let mut document = serde_json::json!({
            "format": covertour::io::json::FORMAT_TAG,
            "name": name,
            "route": route,
            "travel_weight": Tree::Float(travel_weight).to_json("travel_weight")?,
            "nodes": nodes,
            "distance": distance,
            "targets": targets,
        });
        for (key, value) in [("start", start), ("end", end)] {
            if let Some(value) = tree_of(value, key)? {
                document[key] = value.to_json(key)?;
            }
        }
        Instance::read_json(&document.to_string(), IN_MEMORY)
    }

    /// Reads an instance file: covertour/1 JSON, TSPLIB `.tsp` or GTSPLIB
    /// `.gtsp`, recognised by content, then by extension. Raises
    /// `ReadError` with the message `covertour solve` prints.
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Instance> {
        covertour::io::read_instance_file(&path)
            .map(|inner| Instance { inner })
            .map_err(|error| raise::<ReadError>(None, &error))
    }

    /// Reads covertour/1 JSON text; `file` names it in error messages and
    /// gives the default instance name.
    #[staticmethod]
    #[pyo3(signature = (text, file=IN_MEMORY))]
    fn from_json(text: &str, file: &str) -> PyResult<Instance> {
        Instance::read_json(text, file)
    }

    /// The instance as covertour/1 JSON text (reading it back gives an
    /// equal instance).
    fn to_json(&self) -> String {
        covertour::io::json::to_json_string(&self.inner)
    }

    /// The instance's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name().to_string()
    }

    /// Number of nodes.
    #[getter]
    fn node_count(&self) -> usize {
        self.inner.node_count()
    }

    /// Number of targets.
    #[getter]
    fn target_count(&self) -> usize {
        self.inner.targets().len()
    }

    /// The travel weight gamma.
    #[getter]
    fn travel_weight(&self) -> f64 {
        self.inner.travel_weight()
    }

    /// The node costs.
    #[getter]
    fn costs(&self) -> Vec<f64> {
        self.inner.nodes().iter().map(|node| node.cost).collect()
    }

    /// The full distance matrix (a list of rows).
    fn distance_matrix(&self) -> Vec<Vec<f64>> {
        self.inner.distance_matrix()
    }

    /// The objective of a route (a node sequence), recomputed as the solver
    /// does.
    fn objective_of(&self, route: Vec<usize>) -> PyResult<f64> {
        self.inner
            .check_route(&route)
            .map_err(|error| raise::<SolveError>(Some("the route is not legal"), &error))?;
        Ok(self.inner.objective_of(&route))
    }

    fn __repr__(&self) -> String {
        format!(
            "Instance(name={:?}, nodes={}, targets={})",
            self.inner.name(),
            self.inner.node_count(),
            self.inner.targets().len()
        )
    }
}

/// What a solve returns.
///
/// `status` is the solver's status in words, as `covertour solve` prints
/// it: `"optimal"`, `"infeasible"`, `"time limit"`, `"node limit"`,
/// `"gap limit"`, `"memory limit"`, `"interrupted"`. `objective` is
/// recomputed from the route (`None` without one), `bound` a proven lower
/// bound (`inf` when infeasible), `gap` the relative gap (`None` without a
/// route), `route` the node sequence (0-based), `selected` its nodes
/// sorted, `stats` the search statistics as a dict (the `stats` object of
/// `covertour solve --json`).
#[pyclass(module = "covertour", frozen)]
pub struct Solution {
    inner: covertour::Solution,
}

#[pymethods]
impl Solution {
    /// How the solve ended, in words (`"optimal"`, `"time limit"`, ...).
    #[getter]
    fn status(&self) -> String {
        self.inner.status.to_string()
    }

    /// The route's objective, `None` without a route.
    #[getter]
    fn objective(&self) -> Option<f64> {
        self.inner.objective
    }

    /// A proven lower bound on the optimum (`inf` when infeasible).
    #[getter]
    fn bound(&self) -> f64 {
        self.inner.bound
    }

    /// The relative gap `(objective - bound) / |objective|`, `None` without
    /// a route.
    #[getter]
    fn gap(&self) -> Option<f64> {
        self.inner.gap
    }

    /// The route: a path from start to end, or a tour from its depot.
    #[getter]
    fn route(&self) -> Vec<usize> {
        self.inner.route.clone()
    }

    /// The selected nodes, sorted.
    #[getter]
    fn selected(&self) -> Vec<usize> {
        self.inner.selected.clone()
    }

    /// Search statistics (nodes, LP solves, cuts, times, per-plugin
    /// counters) as a dict.
    #[getter]
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.inner.stats)
    }

    /// The solution as the JSON text `covertour solve --json` prints.
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(&self.inner)
            .map_err(|error| pyo3::exceptions::PyRuntimeError::new_err(error.to_string()))
    }

    fn __repr__(&self) -> String {
        format!(
            "Solution(status={:?}, objective={}, bound={}, route={:?})",
            self.inner.status.to_string(),
            self.inner
                .objective
                .map_or_else(|| "None".to_string(), |value| value.to_string()),
            self.inner.bound,
            self.inner.route
        )
    }
}

/// The setting names `solve` takes, as `covertour solve` spells its flags.
const SETTING_NAMES: &str = "time_limit, node_limit, gap, memory_limit, node_selection, branching, backend, cut_policy, fractional_cuts, heuristics, enumeration, enumeration_budget, unreliable_fallback, verbose, start";

/// A `SettingsError` for a value of the wrong kind.
fn wrong_value(name: &str, value: &Bound<'_, PyAny>, expected: &str) -> PyErr {
    let shown = value
        .repr()
        .map(|text| text.to_string())
        .unwrap_or_else(|_| "?".into());
    SettingsError::new_err(format!("setting {name} = {shown}: expected {expected}"))
}

/// One of the names of a choice.
fn choice<T: Copy>(name: &str, value: &Bound<'_, PyAny>, choices: &[(&str, T)]) -> PyResult<T> {
    let names: Vec<&str> = choices.iter().map(|(text, _)| *text).collect();
    let expected = format!("one of {}", names.join(", "));
    let text: String = value
        .extract()
        .map_err(|_| wrong_value(name, value, &expected))?;
    choices
        .iter()
        .find(|(text_choice, _)| *text_choice == text)
        .map(|(_, setting)| *setting)
        .ok_or_else(|| wrong_value(name, value, &expected))
}

/// Settings from keyword arguments, named after the flags of `covertour
/// solve` (the defaults are the same), and the starting route if given.
pub(crate) fn parse_settings(
    keywords: Option<&Bound<'_, PyDict>>,
) -> PyResult<(Settings, Option<Vec<usize>>)> {
    let mut settings = Settings::default();
    let mut start = None;
    let mut enumeration = true;
    let mut budget = None;
    let Some(keywords) = keywords else {
        return Ok((settings, start));
    };
    for (key, value) in keywords.iter() {
        let name: String = key.extract()?;
        let number = |expected: &str| -> PyResult<f64> {
            value
                .extract::<f64>()
                .ok()
                .filter(|_| !value.is_instance_of::<pyo3::types::PyBool>())
                .ok_or_else(|| wrong_value(&name, &value, expected))
        };
        let count = |expected: &str| -> PyResult<u64> {
            value
                .extract::<u64>()
                .ok()
                .filter(|_| !value.is_instance_of::<pyo3::types::PyBool>())
                .ok_or_else(|| wrong_value(&name, &value, expected))
        };
        let flag = || -> PyResult<bool> {
            value
                .extract::<bool>()
                .map_err(|_| wrong_value(&name, &value, "True or False"))
        };
        match name.as_str() {
            "time_limit" => {
                let seconds = number("a number of seconds")?;
                let limit = Duration::try_from_secs_f64(seconds).map_err(|_| {
                    SettingsError::new_err(format!(
                        "time_limit = {}: expected a non-negative number of seconds",
                        display_number(seconds)
                    ))
                })?;
                settings = settings.with_time_limit(limit);
            }
            "node_limit" => settings = settings.with_node_limit(count("a count of nodes")?),
            "gap" => settings = settings.with_gap_limit(number("a relative gap")?),
            "memory_limit" => {
                let mebibytes = count("a number of MiB")?;
                settings = settings.with_memory_limit(mebibytes.saturating_mul(1 << 20));
            }
            "node_selection" => {
                settings = settings.with_node_selection(choice(
                    &name,
                    &value,
                    &[
                        ("best-bound", NodeSelection::BestBound),
                        ("depth-first", NodeSelection::DepthFirst),
                        ("best-estimate", NodeSelection::BestEstimate),
                    ],
                )?)
            }
            "branching" => {
                settings = settings.with_branching(choice(
                    &name,
                    &value,
                    &[
                        ("most-fractional", Branching::MostFractional),
                        ("pseudocost", Branching::Pseudocost),
                        ("reliability", Branching::Reliability),
                    ],
                )?)
            }
            "backend" => {
                settings = settings.with_backend(choice(
                    &name,
                    &value,
                    &[
                        ("simplex", Backend::Simplex),
                        ("interior-point", Backend::InteriorPoint),
                        ("dual-simplex", Backend::DualSimplex),
                    ],
                )?)
            }
            "cut_policy" => {
                settings = settings.with_cut_policy(choice(
                    &name,
                    &value,
                    &[
                        ("root-only", CutPolicy::RootOnly),
                        ("every-node", CutPolicy::EveryNode),
                    ],
                )?)
            }
            "fractional_cuts" => settings = settings.with_fractional_separation(flag()?),
            "heuristics" => settings = settings.with_heuristics(flag()?),
            "enumeration" => enumeration = flag()?,
            "enumeration_budget" => budget = Some(count("a number of work units")?),
            "unreliable_fallback" => {
                let answers = count("a number of answers")?;
                let answers = u32::try_from(answers)
                    .map_err(|_| wrong_value(&name, &value, "at most 4294967295"))?;
                settings = settings.with_unreliable_fallback(answers);
            }
            "verbose" => {
                if flag()? {
                    settings = settings.with_verbosity(Verbosity::Normal);
                }
            }
            "start" => {
                start = Some(
                    value
                        .extract::<Vec<usize>>()
                        .map_err(|_| wrong_value(&name, &value, "a list of node indices"))?,
                )
            }
            _ => {
                return Err(SettingsError::new_err(format!(
                    "unknown setting {name}: expected one of {SETTING_NAMES}"
                )))
            }
        }
    }
    if !enumeration {
        settings = settings.with_enumeration_budget(0);
    } else if let Some(budget) = budget {
        settings = settings.with_enumeration_budget(budget);
    }
    settings
        .validate()
        .map_err(|error| raise::<SettingsError>(None, &error))?;
    Ok((settings, start))
}

/// An event of the solver as a dict for the progress callback.
fn event_dict<'py>(py: Python<'py>, event: &Event) -> PyResult<Option<Bound<'py, PyDict>>> {
    let dict = PyDict::new(py);
    match event {
        Event::Progress(progress) => {
            dict.set_item("kind", "progress")?;
            dict.set_item("time_seconds", progress.time_seconds)?;
            dict.set_item("nodes", progress.nodes)?;
            dict.set_item("open_nodes", progress.open_nodes)?;
            dict.set_item("lp_solves", progress.lp_solves)?;
            dict.set_item("lp_iterations", progress.lp_iterations)?;
            dict.set_item("rows", progress.rows)?;
            dict.set_item("bound", progress.bound)?;
            dict.set_item("incumbent", progress.incumbent)?;
        }
        Event::NewIncumbent {
            time_seconds,
            objective,
            source,
        } => {
            dict.set_item("kind", "incumbent")?;
            dict.set_item("time_seconds", time_seconds)?;
            dict.set_item("objective", objective)?;
            dict.set_item("source", source)?;
        }
        Event::BoundChanged {
            time_seconds,
            bound,
        } => {
            dict.set_item("kind", "bound")?;
            dict.set_item("time_seconds", time_seconds)?;
            dict.set_item("bound", bound)?;
        }
        _ => return Ok(None),
    }
    Ok(Some(dict))
}

/// The solver's observer calling a Python function with each event; an
/// exception of the function stops the solve (through the interrupt) and
/// is raised once it has returned.
struct CallbackObserver<'a> {
    callback: Py<PyAny>,
    interrupt: Interrupt,
    error: &'a RefCell<Option<PyErr>>,
}

impl Observer for CallbackObserver<'_> {
    fn notify(&mut self, event: &Event) {
        if self.error.borrow().is_some() {
            return;
        }
        Python::attach(|py| {
            let called = event_dict(py, event).and_then(|dict| match dict {
                Some(dict) => self.callback.call1(py, (dict,)).map(drop),
                None => Ok(()),
            });
            if let Err(error) = called {
                self.interrupt.raise();
                *self.error.borrow_mut() = Some(error);
            }
        });
    }
}

/// Solves `instance` with `settings` on a worker thread (see
/// [`interruptible`]), sending events to `callback`.
fn solve_instance(
    py: Python<'_>,
    instance: &covertour::Instance,
    settings: Settings,
    start: Option<Vec<usize>>,
    callback: Option<Py<PyAny>>,
) -> PyResult<Solution> {
    let interrupt = Interrupt::new();
    let settings = settings.with_interrupt(interrupt.clone());
    let (solved, callback_error) = interruptible(py, &interrupt, || {
        let error = RefCell::new(None);
        let mut solver = covertour::Solver::new(instance, settings);
        if let Some(start) = start {
            solver = solver.with_start(start);
        }
        if let Some(callback) = callback {
            solver = solver.with_observer(CallbackObserver {
                callback,
                interrupt: interrupt.clone(),
                error: &error,
            });
        }
        let solved = solver.solve();
        (solved, error.into_inner())
    })?;
    if let Some(error) = callback_error {
        return Err(error);
    }
    match solved {
        Ok(inner) => Ok(Solution { inner }),
        Err(covertour::SolveError::Settings(error)) => Err(raise::<SettingsError>(None, &error)),
        Err(error) => Err(raise::<SolveError>(None, &error)),
    }
}

/// Solves an instance.
///
/// Settings are keyword arguments named after the flags of `covertour
/// solve`, with the same defaults: `time_limit` (seconds), `node_limit`,
/// `gap` (relative, default 0: prove optimality), `memory_limit` (MiB),
/// `node_selection` (`"best-bound"`, `"depth-first"`, `"best-estimate"`),
/// `branching` (`"most-fractional"`, `"pseudocost"`, `"reliability"`),
/// `backend` (`"simplex"`, `"interior-point"`, `"dual-simplex"`),
/// `cut_policy` (`"root-only"`, `"every-node"`), `fractional_cuts`,
/// `heuristics`, `enumeration` (bools), `enumeration_budget`,
/// `unreliable_fallback`, `verbose` (the solve log on stderr) and `start`
/// (a starting route). `callback`, if given, is called on the solving
/// thread with a dict per event: `kind` `"progress"` (time, nodes, open
/// nodes, LP solves and iterations, rows, bound, incumbent),
/// `"incumbent"` (time, objective, source) or `"bound"` (time, bound); an
/// exception it raises stops the solve and is raised from `solve`.
/// Ctrl-C stops the solve and raises `KeyboardInterrupt`.
///
/// Raises `SettingsError` for an unknown setting or a value out of range,
/// `SolveError` for an illegal starting route. Infeasibility and limits
/// are statuses of the `Solution`, not exceptions.
#[pyfunction]
#[pyo3(signature = (instance, *, callback=None, **settings))]
fn solve(
    py: Python<'_>,
    instance: &Instance,
    callback: Option<Py<PyAny>>,
    settings: Option<&Bound<'_, PyDict>>,
) -> PyResult<Solution> {
    let (settings, start) = parse_settings(settings)?;
    solve_instance(py, &instance.inner, settings, start, callback)
}

/// Reads an instance file (as `Instance.from_file`) and solves it (as
/// `solve`, with the same keyword arguments): what `covertour solve FILE`
/// does.
#[pyfunction]
#[pyo3(signature = (path, *, callback=None, **settings))]
fn solve_file(
    py: Python<'_>,
    path: PathBuf,
    callback: Option<Py<PyAny>>,
    settings: Option<&Bound<'_, PyDict>>,
) -> PyResult<Solution> {
    let (settings, start) = parse_settings(settings)?;
    let instance = Instance::from_file(path)?;
    solve_instance(py, &instance.inner, settings, start, callback)
}

/// Adds the solver's classes and functions to the module.
pub(crate) fn register(module: &Bound<'_, PyModule>) -> PyResult<()> {
    module.add_class::<Instance>()?;
    module.add_class::<Solution>()?;
    module.add_function(wrap_pyfunction!(solve, module)?)?;
    module.add_function(wrap_pyfunction!(solve_file, module)?)?;
    Ok(())
}
