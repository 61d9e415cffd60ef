//! Solver settings: a validated builder with the default written beside each
//! field.

use std::time::Duration;

use thiserror::Error;

/// Which open node the search processes next.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum NodeSelection {
    /// The open node with the smallest lower bound.
    BestBound,
    /// The most recently created node (a stack), better child first.
    DepthFirst,
    /// Dive into a child of the last node while its bound stays within the
    /// plunge window, otherwise the node with the best estimate (bound plus
    /// the pseudocost cost of making its relaxation integral).
    BestEstimate,
}

/// How the branching variable is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Branching {
    /// The variable whose value is closest to 1/2 (node variables first).
    MostFractional,
    /// The best product score of pseudocost estimates (learned from the
    /// observed bound changes of earlier branchings).
    Pseudocost,
    /// Reliability branching: strong branching on candidates whose
    /// pseudocosts are not yet reliable, pseudocosts otherwise.
    Reliability,
}

/// Which relaxation backend solves the linear programs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Backend {
    /// Warm-started dual simplex (the `microlp` crate), re-solved in place.
    Simplex,
    /// Interior point (the `clarabel` crate), rebuilt for every solve.
    InteriorPoint,
    /// This crate's bounded dual simplex ([`crate::relax::DualSimplex`]),
    /// re-solved in place, with duals; bounds are Lagrangian bounds at its
    /// duals.
    DualSimplex,
}

/// Where fractional subtour cuts are separated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum CutPolicy {
    /// At the root only (integer points are always separated everywhere, as
    /// correctness requires).
    RootOnly,
    /// At every node.
    EveryNode,
}

/// How much the solver prints to standard error.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Verbosity {
    /// Nothing.
    Quiet,
    /// A header, one line per improvement, a summary.
    Normal,
}

/// A setting out of range.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SettingsError {
    /// A numeric setting is out of its range.
    #[error("setting {name} = {value} is invalid: expected {expected}")]
    OutOfRange {
        /// The setting.
        name: &'static str,
        /// The value.
        value: f64,
        /// The accepted range.
        expected: &'static str,
    },
    /// A schedule names no registered plugin.
    #[error(
        "setting schedules names the plugin {name:?}, which is not registered (known: {known})"
    )]
    UnknownPlugin {
        /// The name given.
        name: String,
        /// The registered names, comma-separated.
        known: String,
    },
}

/// A flag another thread (a Ctrl-C handler, a GUI) raises to stop a
/// running search; the search then returns its best route with
/// [`crate::Status::Interrupted`]. Clones share the flag.
#[derive(Debug, Clone, Default)]
pub struct Interrupt(std::sync::Arc<std::sync::atomic::AtomicBool>);

impl Interrupt {
    /// A new, lowered flag.
    pub fn new() -> Self {
        Interrupt::default()
    }

    /// Raises the flag.
    pub fn raise(&self) {
        self.0.store(true, std::sync::atomic::Ordering::SeqCst);
    }

    /// Whether the flag was raised.
    pub fn is_raised(&self) -> bool {
        self.0.load(std::sync::atomic::Ordering::SeqCst)
    }
}

impl PartialEq for Interrupt {
    /// Two interrupts are equal when they share the flag.
    fn eq(&self, other: &Self) -> bool {
        std::sync::Arc::ptr_eq(&self.0, &other.0)
    }
}

/// Solver settings. Build with [`Settings::default`] and the `with_*`
/// methods, then [`Settings::validate`] (done by [`crate::solve`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Settings {
    /// Wall-clock limit. Default: none.
    pub time_limit: Option<Duration>,
    /// Limit on branch-and-bound nodes. Default: none.
    pub node_limit: Option<u64>,
    /// Stop when the relative gap is at most this. Default: 0 (prove
    /// optimality, up to [`crate::search::PRUNE_TOLERANCE`]).
    pub gap_limit: f64,
    /// Node selection. Default: [`NodeSelection::BestEstimate`].
    pub node_selection: NodeSelection,
    /// Branching rule. Default: [`Branching::Reliability`].
    pub branching: Branching,
    /// Relaxation backend. Default: [`Backend::DualSimplex`] (measured
    /// faster than microlp on the shared instances; see the README).
    pub backend: Backend,
    /// With [`Backend::DualSimplex`]: the LP starts from the edges to each
    /// node's this many cheapest neighbours and prices in the others; 0
    /// loads every edge. Default: 10.
    pub candidate_neighbours: usize,
    /// Below the root, a cut row slack in this many consecutive relaxation
    /// solves leaves the LP for the cut pool (with a backend that removes
    /// rows in place: [`Backend::DualSimplex`]); pool rows are re-checked
    /// for violation before new cuts are separated. 0 keeps every row.
    /// Default: 5.
    pub pool_age: u32,
    /// The same as [`Settings::pool_age`] in the root's cut loop, where
    /// cut rows pile up fastest. Default: 5. On the GTSP roots of 200-300
    /// nodes 3 keeps 0.5-0.8x the rows and reaches higher bounds in the
    /// same time, but it made `rat195`'s tree 5x larger
    /// (docs/tsp-scale.md, section tsp5).
    pub root_pool_age: u32,
    /// Fractional cut separation. Default: [`CutPolicy::EveryNode`].
    pub cut_policy: CutPolicy,
    /// Whether fractional points are separated by minimum cuts at all
    /// (integer points always are). Default: true.
    pub fractional_separation: bool,
    /// Whether primal heuristics run. Default: true.
    pub heuristics: bool,
    /// Maximum cut rounds at the root. Default: 200.
    pub max_root_rounds: u32,
    /// Maximum cut rounds at other nodes. Default: 10.
    pub max_node_rounds: u32,
    /// Maximum cuts of each family (subtour, node-cluster, blossom,
    /// two-node) added per round. Default: 300.
    pub max_cuts_per_round: usize,
    /// Number of strong-branching observations after which a variable's
    /// pseudocost counts as reliable (reliability branching). Default: 4.
    pub reliability_threshold: u32,
    /// Maximum candidates strong-branched per node. Default: 8.
    pub strong_candidates: usize,
    /// Run the LP-rounding heuristic every this many nodes. Default: 10.
    pub heuristic_frequency: u64,
    /// Log to standard error. Default: [`Verbosity::Quiet`].
    pub verbosity: Verbosity,
    /// Work units allowed for the cardinality-bounded enumeration tried
    /// after the first heuristics ([`crate::enumerate`]): one per step of
    /// its subset search and per route costed; 0 disables it. It runs only
    /// when the bound on the number of optional nodes a better route can
    /// have makes the count fit. When it spends the budget it is retried
    /// during branch-and-cut with four times the budget each time (see
    /// `docs/design.md`). Default: 15,000,000 (about a second).
    #[serde(default = "default_enumeration_budget")]
    pub enumeration_budget: u64,
    /// The enumeration visits subsets only of routes with at most this many
    /// nodes (required and optional), 1 to
    /// [`crate::enumerate::ROUTE_NODES_CEILING`]; a generalized TSP of more
    /// clusters than this is left to the branch-and-cut. Paths and depot
    /// tours with probability targets and no required inner node go on past
    /// it with the Lagrangian walk bounds ([`crate::walk_bound`]), which
    /// exclude the longer levels or visit their better routes as walks, so
    /// the exported RHTP rows need no change here. Default:
    /// [`crate::enumerate::MAX_ENUMERATED_ROUTE_NODES`] (10).
    #[serde(default = "default_enumeration_route_nodes")]
    pub enumeration_route_nodes: usize,
    /// Whether the search's path depends on the clock only through the
    /// time limit, so that two runs without one take the same path (the
    /// same nodes, LP solves and answer). The one other use of the clock is
    /// the enumeration's probe before the improvement heuristics, which
    /// stops at its work budget or after
    /// [`crate::search::PROBE_ENUMERATION_TIME`], whichever comes first; a
    /// deterministic search gives it only the budget
    /// ([`crate::search::PROBE_ENUMERATION_BUDGET`]), which on large
    /// instances can take longer (a unit of the walk bounds is a row of
    /// their programme). For benchmarks and tests that compare paths.
    /// Default: false.
    #[serde(default)]
    pub deterministic: bool,
    /// A flag that stops the search when raised. Default: none.
    #[serde(skip)]
    pub interrupt: Option<Interrupt>,
    /// Stop with [`crate::Status::MemoryLimit`] once the process's resident
    /// memory exceeds this many bytes (read from `/proc/self/statm`; on
    /// systems without it only the estimate below is enforced). It is
    /// checked
    /// - before the branch-and-cut builds its formulation: the resident
    ///   memory plus an estimate of the formulation and LP
    ///   ([`crate::search::formulation_bytes`]) must fit, otherwise the
    ///   search stops at once with the heuristic incumbent;
    /// - with the time limit, between nodes, between cut rounds, inside the
    ///   enumeration and the dual simplex (at most every
    ///   [`crate::limits::MEMORY_CHECK_PERIOD`]), which bounds the open-node
    ///   list and the cut pool, the structures that grow during the search.
    ///
    /// Default: none. A library cannot know what else its process holds, so
    /// it sets no resident limit of its own; but with no limit set, the
    /// formulation estimate is still checked against the memory the system
    /// reports available (`MemAvailable` of `/proc/meminfo`), because
    /// allocating more than that aborts the process instead of returning a
    /// status.
    #[serde(default)]
    pub memory_limit: Option<u64>,
    /// After this many unreliable relaxation answers in a row (solves and
    /// strong-branching probes together), the search switches to the next
    /// backend of the cycle dual simplex -> simplex (microlp) -> interior
    /// point (clarabel) -> dual simplex, for the rest of the search (a
    /// backend handed to [`crate::solve_with_relaxation`] falls back to
    /// [`Settings::backend`] first). Each backend is used at most once; when
    /// all have failed the last one stays and unreliable nodes are branched
    /// on without pruning, as always. The node whose solve triggered the
    /// switch is solved again by the new backend. Switches are recorded in
    /// [`crate::Stats::backend_switches`] and logged. 0 never switches.
    /// Default: 3.
    #[serde(default = "default_unreliable_fallback")]
    pub unreliable_fallback: u32,
    /// Per-plugin schedules by plugin name (separators and heuristics, the
    /// built-in ones included: `coverage`, `subtour`, `node-cluster`,
    /// `blossom`, `edge-node`, `coverage-connectivity` (off unless
    /// scheduled), `greedy-cover`, `cover-search`, `relaxation-rounding`,
    /// `iterated-tour`),
    /// replacing the plugin's own [`crate::plugin::Schedule`]. A name that
    /// no plugin has is an error when the solve starts. Default: none.
    #[serde(default)]
    pub schedules: Vec<(String, crate::plugin::Schedule)>,
}

fn default_unreliable_fallback() -> u32 {
    3
}

fn default_enumeration_budget() -> u64 {
    15_000_000
}

fn default_enumeration_route_nodes() -> usize {
    crate::enumerate::MAX_ENUMERATED_ROUTE_NODES
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            time_limit: None,
            node_limit: None,
            gap_limit: 0.0,
            node_selection: NodeSelection::BestEstimate,
            branching: Branching::Reliability,
            backend: Backend::DualSimplex,
            candidate_neighbours: 10,
            pool_age: 5,
            root_pool_age: 5,
            cut_policy: CutPolicy::EveryNode,
            fractional_separation: true,
            heuristics: true,
            max_root_rounds: 200,
            max_node_rounds: 10,
            max_cuts_per_round: 300,
            reliability_threshold: 4,
            strong_candidates: 8,
            heuristic_frequency: 10,
            verbosity: Verbosity::Quiet,
            enumeration_budget: default_enumeration_budget(),
            enumeration_route_nodes: default_enumeration_route_nodes(),
            deterministic: false,
            interrupt: None,
            memory_limit: None,
            unreliable_fallback: default_unreliable_fallback(),
            schedules: Vec::new(),
        }
    }
}

impl Settings {
    /// Sets the time limit.
    pub fn with_time_limit(mut self, limit: Duration) -> Self {
        self.time_limit = Some(limit);
        self
    }
    /// Sets the node limit.
    pub fn with_node_limit(mut self, limit: u64) -> Self {
        self.node_limit = Some(limit);
        self
    }
    /// Sets the relative gap limit.
    pub fn with_gap_limit(mut self, gap: f64) -> Self {
        self.gap_limit = gap;
        self
    }
    /// Sets the node selection.
    pub fn with_node_selection(mut self, selection: NodeSelection) -> Self {
        self.node_selection = selection;
        self
    }
    /// Sets the branching rule.
    pub fn with_branching(mut self, branching: Branching) -> Self {
        self.branching = branching;
        self
    }
    /// Sets the relaxation backend.
    pub fn with_backend(mut self, backend: Backend) -> Self {
        self.backend = backend;
        self
    }
    /// Sets the number of candidate neighbours (0: every edge).
    pub fn with_candidate_neighbours(mut self, neighbours: usize) -> Self {
        self.candidate_neighbours = neighbours;
        self
    }
    /// Sets the cut pool age, at the root and below (0: never remove rows).
    pub fn with_pool_age(mut self, age: u32) -> Self {
        self.pool_age = age;
        self.root_pool_age = age;
        self
    }
    /// Sets the cut pool age of the root's cut loop alone (0: never remove
    /// rows there).
    pub fn with_root_pool_age(mut self, age: u32) -> Self {
        self.root_pool_age = age;
        self
    }
    /// Sets the cut policy.
    pub fn with_cut_policy(mut self, policy: CutPolicy) -> Self {
        self.cut_policy = policy;
        self
    }
    /// Turns fractional separation on or off.
    pub fn with_fractional_separation(mut self, enabled: bool) -> Self {
        self.fractional_separation = enabled;
        self
    }
    /// Turns the primal heuristics on or off.
    pub fn with_heuristics(mut self, enabled: bool) -> Self {
        self.heuristics = enabled;
        self
    }
    /// Sets [`Settings::memory_limit`] (bytes of resident memory).
    pub fn with_memory_limit(mut self, bytes: u64) -> Self {
        self.memory_limit = Some(bytes);
        self
    }

    /// The settings that differ from [`Settings::default`], as
    /// `(name, value)` pairs in alphabetical order (for the solve log's
    /// header); the verbosity and the interrupt flag are left out.
    pub fn non_default(&self) -> Vec<(String, String)> {
        let (Ok(serde_json::Value::Object(ours)), Ok(serde_json::Value::Object(defaults))) = (
            serde_json::to_value(self),
            serde_json::to_value(Settings::default()),
        ) else {
            return Vec::new();
        };
        ours.into_iter()
            .filter(|(name, value)| name != "verbosity" && defaults.get(name) != Some(value))
            .map(|(name, value)| {
                let shown = match &value {
                    serde_json::Value::String(text) => text.clone(),
                    serde_json::Value::Object(map) if map.contains_key("secs") => {
                        let seconds = map["secs"].as_f64().unwrap_or(0.0)
                            + map["nanos"].as_f64().unwrap_or(0.0) * 1e-9;
                        format!("{seconds} s")
                    }
                    other => other.to_string(),
                };
                (name, shown)
            })
            .collect()
    }

    /// Sets the schedule of the plugin named `name` ([`Settings::schedules`];
    /// a later call for the same name wins).
    pub fn with_schedule(
        mut self,
        name: impl Into<String>,
        schedule: crate::plugin::Schedule,
    ) -> Self {
        let name = name.into();
        self.schedules.retain(|entry| entry.0 != name);
        self.schedules.push((name, schedule));
        self
    }

    /// Sets [`Settings::unreliable_fallback`] (0: never switch backends).
    pub fn with_unreliable_fallback(mut self, answers: u32) -> Self {
        self.unreliable_fallback = answers;
        self
    }

    /// Sets [`Settings::interrupt`].
    pub fn with_interrupt(mut self, interrupt: Interrupt) -> Self {
        self.interrupt = Some(interrupt);
        self
    }

    /// Sets [`Settings::deterministic`].
    pub fn with_deterministic(mut self, deterministic: bool) -> Self {
        self.deterministic = deterministic;
        self
    }

    /// Sets [`Settings::enumeration_budget`] (0 disables the enumeration).
    pub fn with_enumeration_budget(mut self, budget: u64) -> Self {
        self.enumeration_budget = budget;
        self
    }

    /// Sets [`Settings::enumeration_route_nodes`].
    pub fn with_enumeration_route_nodes(mut self, nodes: usize) -> Self {
        self.enumeration_route_nodes = nodes;
        self
    }

    /// Sets [`Settings::verbosity`].
    pub fn with_verbosity(mut self, verbosity: Verbosity) -> Self {
        self.verbosity = verbosity;
        self
    }

    /// Checks every numeric setting.
    ///
    /// # Errors
    /// [`SettingsError::OutOfRange`] naming the setting.
    pub fn validate(&self) -> Result<(), SettingsError> {
        if !(self.gap_limit >= 0.0 && self.gap_limit.is_finite()) {
            return Err(SettingsError::OutOfRange {
                name: "gap_limit",
                value: self.gap_limit,
                expected: "a finite number >= 0",
            });
        }
        if self.max_cuts_per_round == 0 {
            return Err(SettingsError::OutOfRange {
                name: "max_cuts_per_round",
                value: 0.0,
                expected: "at least 1",
            });
        }
        if !(1..=crate::enumerate::ROUTE_NODES_CEILING).contains(&self.enumeration_route_nodes) {
            return Err(SettingsError::OutOfRange {
                name: "enumeration_route_nodes",
                value: self.enumeration_route_nodes as f64,
                expected: "1 to 20",
            });
        }
        if self.heuristic_frequency == 0 {
            return Err(SettingsError::OutOfRange {
                name: "heuristic_frequency",
                value: 0.0,
                expected: "at least 1",
            });
        }
        Ok(())
    }
}
