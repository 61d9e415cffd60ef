//! Plugins: the strategies a user can add to the search, each a small trait
//! with one or two required methods and a result vocabulary in the manner
//! of SCIP's plugins.
//!
//! - [`Separator`]: cutting planes at a relaxation point
//!   ([`SeparationResult`]: did not run, found nothing, separated, cutoff).
//! - [`PrimalHeuristic`]: routes found without search
//!   ([`HeuristicResult`]: did not run, found nothing, found solutions).
//! - [`Observer`]: progress events, new incumbents and bound changes
//!   ([`Event`]).
//! - Branching rules and node selectors are the traits
//!   [`crate::branch::BranchingRule`] and [`crate::nodesel::NodeSelector`].
//!
//! Every plugin is registered with a [`crate::Solver`]; the built-in cut
//! families and heuristics are implementations of these traits too
//! ([`crate::cuts::separators`], [`crate::heur::plugins`]). When a plugin
//! runs is its [`Schedule`]: the plugin proposes one, and
//! [`crate::Settings::with_schedule`] overrides it by name. The search keeps
//! per-plugin statistics by name ([`PluginStats`]).
//!
//! Validity is the plugin's responsibility: a separator must return rows
//! that every route of the instance satisfies (a wrong cut can make the
//! solver prove a wrong optimum), and a heuristic's routes are checked by
//! [`crate::Instance::check_route`] before they count.

use crate::formulation::Formulation;
use crate::limits::StopCheck;
use crate::model::Instance;
use crate::relax::LpRow;

/// When a plugin runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Schedule {
    /// Plugins run in decreasing priority (ties in registration order).
    pub priority: i32,
    /// `None`: never. `Some(0)`: at the root only. `Some(k)`: at the root
    /// and at every node whose depth is a multiple of `k` (heuristics: at
    /// every `k`-th processed node).
    pub frequency: Option<u32>,
    /// Deepest node at which the plugin runs (`None`: no limit).
    pub max_depth: Option<u32>,
    /// A delayed separator runs only when no plugin before it separated
    /// anything in the same round.
    pub delayed: bool,
}

impl Schedule {
    /// At every node, priority 0, not delayed.
    pub const EVERY_NODE: Schedule = Schedule {
        priority: 0,
        frequency: Some(1),
        max_depth: None,
        delayed: false,
    };

    /// Whether the plugin runs at a node of depth `depth`; `counter` is what
    /// the frequency counts (the depth for separators, the number of
    /// processed nodes for heuristics). The root (depth 0) passes whenever
    /// the frequency is `Some`.
    pub fn runs_at(&self, depth: u32, counter: u64) -> bool {
        if self.max_depth.is_some_and(|limit| depth > limit) {
            return false;
        }
        match self.frequency {
            None => false,
            Some(0) => depth == 0,
            Some(every) => depth == 0 || counter.is_multiple_of(every.into()),
        }
    }

    /// The same schedule with another priority.
    pub fn with_priority(mut self, priority: i32) -> Self {
        self.priority = priority;
        self
    }

    /// The same schedule, delayed.
    pub fn delayed(mut self) -> Self {
        self.delayed = true;
        self
    }
}

/// What a separator sees.
#[derive(Debug, Clone, Copy)]
pub struct SeparationContext<'a> {
    /// The instance.
    pub instance: &'a Instance,
    /// The columns and root rows: node `j` is column `j`, edge `e` column
    /// `formulation.edge_column(e)`.
    pub formulation: &'a Formulation,
    /// The relaxation point, one value per column.
    pub values: &'a [f64],
    /// Whether every column of the point is integral.
    pub integral: bool,
    /// Whether the settings allow separating fractional points here
    /// ([`crate::Settings::fractional_separation`] and the cut policy).
    /// Separators that only strengthen the relaxation return
    /// [`SeparationResult::DidNotRun`] when this is false.
    pub fractional_allowed: bool,
    /// Depth of the node (the root is 0).
    pub depth: u32,
    /// Most rows a separator should return in one call.
    pub limit: usize,
    /// The search's limits; a long separator polls a copy of it
    /// ([`StopCheck::check`]) and returns what it has when one is reached.
    pub stop: &'a StopCheck,
}

/// What a separator did.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum SeparationResult {
    /// It did not look at the point (not applicable here).
    DidNotRun,
    /// It looked and found no violated row.
    NothingFound,
    /// Rows violated by the point, valid for every route of the instance.
    Separated(Vec<LpRow>),
    /// The node holds no route better than the incumbent.
    Cutoff,
}

/// A cutting-plane plugin.
pub trait Separator {
    /// The name statistics and schedules use (unique among separators).
    fn name(&self) -> &str;

    /// Separates the point of `context`.
    fn separate(&mut self, context: &SeparationContext<'_>) -> SeparationResult;

    /// When the separator runs unless the settings say otherwise.
    fn default_schedule(&self) -> Schedule {
        Schedule::EVERY_NODE
    }
}

/// When a heuristic is called.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum HeuristicTiming {
    /// Once, before any relaxation is solved.
    BeforeSearch,
    /// After a node's cut loop, with its relaxation point.
    AfterNodeRelaxation,
}

/// What a heuristic sees.
#[derive(Debug, Clone, Copy)]
pub struct HeuristicContext<'a> {
    /// The instance.
    pub instance: &'a Instance,
    /// When it is called.
    pub timing: HeuristicTiming,
    /// The node columns `phi_j` of the node's relaxation point (after a
    /// node's cut loop only).
    pub node_values: Option<&'a [f64]>,
    /// The best route so far and its objective.
    pub incumbent: Option<(&'a [usize], f64)>,
    /// Depth of the node (0 before the search).
    pub depth: u32,
    /// The search's limits (time, interrupt, memory); a heuristic that
    /// loops polls a copy of it ([`StopCheck::check`]) and returns the best
    /// it has when one is reached, so that a short time limit is kept.
    pub stop: &'a StopCheck,
}

/// What a heuristic did.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum HeuristicResult {
    /// It did not run here.
    DidNotRun,
    /// It ran and found nothing.
    NothingFound,
    /// Routes (node sequences as [`crate::Instance::check_route`] takes
    /// them); illegal ones are ignored.
    Found(Vec<Vec<usize>>),
}

/// A primal heuristic plugin.
pub trait PrimalHeuristic {
    /// The name statistics and schedules use (unique among heuristics).
    fn name(&self) -> &str;

    /// Looks for routes.
    fn run(&mut self, context: &HeuristicContext<'_>) -> HeuristicResult;

    /// When and how often it runs unless the settings say otherwise: the
    /// frequency counts processed nodes.
    fn default_schedule(&self) -> Schedule {
        Schedule::EVERY_NODE
    }
}

/// Something that happened during a solve.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Event {
    /// A periodic progress report.
    Progress(Progress),
    /// A better route.
    NewIncumbent {
        /// Seconds since the start.
        time_seconds: f64,
        /// Its objective.
        objective: f64,
        /// Who found it (a heuristic's name, `"integer relaxation"`, ...).
        source: String,
    },
    /// The global lower bound rose.
    BoundChanged {
        /// Seconds since the start.
        time_seconds: f64,
        /// The new bound.
        bound: f64,
    },
}

/// The state of a search, as a progress line shows it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Seconds since the start.
    pub time_seconds: f64,
    /// Branch-and-bound nodes processed.
    pub nodes: u64,
    /// Open nodes.
    pub open_nodes: usize,
    /// Relaxation solves so far.
    pub lp_solves: u64,
    /// Simplex iterations so far (0 with a backend that does not count
    /// them).
    pub lp_iterations: u64,
    /// Rows of the current relaxation.
    pub rows: usize,
    /// The global lower bound.
    pub bound: f64,
    /// The incumbent's objective.
    pub incumbent: Option<f64>,
}

/// A receiver of [`Event`]s.
pub trait Observer {
    /// Called for every event, on the solving thread.
    fn notify(&mut self, event: &Event);
}

/// Counters of one plugin.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PluginStats {
    /// The plugin's name.
    pub name: String,
    /// Times it was called.
    pub calls: u64,
    /// Rows (separators) or legal routes (heuristics) it returned.
    pub found: u64,
    /// Times it cut a node off (separators).
    pub cutoffs: u64,
    /// Seconds spent in it.
    pub time_seconds: f64,
}
