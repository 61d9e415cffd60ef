//! The branch-and-cut search that schedules the relaxation, the separators,
//! the heuristics, branching and node selection.
//!
//! Exactness: tours through one or two nodes are not integer points of the
//! [`Formulation`] and are enumerated here first; every other route is an
//! integer point of it, and a node is discarded only when its relaxation is
//! infeasible or its bound, rounded up when every objective coefficient is an
//! integer, reaches the incumbent minus [`PRUNE_TOLERANCE`]. Integer points
//! are accepted only after the exact route and coverage checks of
//! [`Instance::check_route`]; the reported objective is recomputed from the
//! route.

use std::time::Instant;

use crate::branch::{
    rule_for, BranchContext, BranchingResult, BranchingRule, Candidate, ProbeResult, Pseudocosts,
    INTEGRALITY_TOLERANCE,
};
use crate::cuts::CUT_VIOLATION_TOLERANCE;
use crate::fallback::{build_backend, FallbackRelaxation};
use crate::formulation::{Formulation, Root};
use crate::limits::{available_memory, resident_memory, StopCheck};
use crate::model::{Instance, RouteKind};
use crate::nodesel::{selector_for, NodeSelector, OpenNode, SelectionContext};
use crate::plugin::{
    Event, HeuristicContext, HeuristicResult, HeuristicTiming, Observer, Progress,
    SeparationContext, SeparationResult,
};
use crate::relax::{LpModel, LpRow, Relaxation, RelaxationOutcome, RowSense};
use crate::settings::{Backend, CutPolicy, Settings, SettingsError, Verbosity};
use crate::solution::{relative_gap, Solution, Stats, Status};
use crate::solver::PluginSet;

/// Seconds between two [`Event::Progress`] reports of the tree search.
pub const PROGRESS_INTERVAL_SECONDS: f64 = 1.0;

/// Relative tolerance of pruning by bound: a node whose bound reaches
/// `incumbent - PRUNE_TOLERANCE * |incumbent|` is discarded. It covers the
/// feasibility tolerance of the relaxation backends (about `1e-7` on rows,
/// whose objective is scaled to the unit [`Instance::objective_scale`]); an
/// "optimal" route is optimal within this relative tolerance, whatever the
/// units of the input (objectives of `1e-9` as well as `1e9`).
pub const PRUNE_TOLERANCE: f64 = 1e-6;

/// A bound within this relative distance below an integer is rounded up to
/// it when every objective coefficient is an integer.
pub const BOUND_ROUNDING_TOLERANCE: f64 = 1e-6;

/// Root cut rounds stop when the bound rose by less than this (relative)
/// over [`TAILING_OFF_ROUNDS`] rounds.
pub const TAILING_OFF_IMPROVEMENT: f64 = 1e-5;

/// See [`TAILING_OFF_IMPROVEMENT`].
pub const TAILING_OFF_ROUNDS: u32 = 8;

/// A cut row whose slack exceeds this (absolute) counts as slack for the
/// cut pool.
pub const POOL_SLACK: f64 = 1e-6;

/// Bytes the search holds per formulation column whatever the backend: the
/// formulation's and the working model's costs, bounds and degree-row
/// entries, the global bounds, pseudocosts, edge list, conflict flags,
/// relaxation values and reduced costs. Measured at about 170 on the
/// 2,962-node `row-50` export (4.4 million columns); rounded up.
pub const SEARCH_BYTES_PER_COLUMN: u64 = 192;

/// Bytes a backend adds per formulation column (its own copy of the
/// problem), measured on the same instance: about 60 for the dual simplex
/// (which keeps a column-wise copy for pricing), about 350 for microlp;
/// clarabel builds a sparse matrix and its factorisation, taken as
/// microlp's.
pub fn backend_bytes_per_column(backend: Backend) -> u64 {
    match backend {
        Backend::DualSimplex => 64,
        Backend::Simplex | Backend::InteriorPoint => 384,
    }
}

/// An estimate of the bytes the branch-and-cut allocates for the
/// formulation of an instance of `node_count` nodes (one column per node
/// and per edge) and its LP with `backend`, made before anything is
/// allocated: columns times [`SEARCH_BYTES_PER_COLUMN`] plus
/// [`backend_bytes_per_column`]. Cuts and open nodes come on top; they are
/// bounded by the resident-memory check during the search
/// ([`Settings::memory_limit`]).
pub fn formulation_bytes(node_count: usize, backend: Backend) -> u64 {
    let nodes = node_count as u64;
    let columns = nodes.saturating_add(nodes.saturating_mul(nodes.saturating_sub(1)) / 2);
    columns.saturating_mul(SEARCH_BYTES_PER_COLUMN + backend_bytes_per_column(backend))
}

/// Solves an instance.
///
/// # Errors
/// Only invalid settings are errors; infeasibility and limits are a
/// [`Status`] on the returned solution.
pub fn solve(instance: &Instance, settings: &Settings) -> Result<Solution, SettingsError> {
    settings.validate()?;
    let plugins = PluginSet::assemble(settings, Vec::new(), Vec::new())?;
    Ok(Search::new(instance, settings, plugins, Extras::default()).run())
}

/// Solves an instance with a relaxation backend of the caller's (for
/// backends outside this crate, and for tests that inject failures through
/// the [`Relaxation`] trait); `settings.backend` is then ignored.
///
/// # Errors
/// Only invalid settings are errors, as for [`solve`].
pub fn solve_with_relaxation(
    instance: &Instance,
    settings: &Settings,
    relaxation: Box<dyn Relaxation>,
) -> Result<Solution, SettingsError> {
    settings.validate()?;
    let plugins = PluginSet::assemble(settings, Vec::new(), Vec::new())?;
    let extras = Extras {
        relaxation: Some(relaxation),
        ..Extras::default()
    };
    Ok(Search::new(instance, settings, plugins, extras).run())
}

/// What a [`crate::Solver`] hands the search besides its plugins.
#[derive(Default)]
pub(crate) struct Extras<'a> {
    /// A branching rule instead of the one the settings name.
    pub(crate) branching: Option<Box<dyn BranchingRule>>,
    /// A node selector instead of the one the settings name.
    pub(crate) node_selector: Option<Box<dyn NodeSelector>>,
    /// A backend instead of the one the settings name.
    pub(crate) relaxation: Option<Box<dyn Relaxation>>,
    /// A starting route (checked legal by the caller).
    pub(crate) start: Option<Vec<usize>>,
    /// Who hears the events.
    pub(crate) observer: Option<Box<dyn Observer + 'a>>,
}

struct Incumbent {
    route: Vec<usize>,
    objective: f64,
}

/// Where a node came from, to learn pseudocosts once it is solved.
#[derive(Debug, Clone, Copy)]
struct BranchOrigin {
    column: usize,
    value: f64,
    up: bool,
    parent_bound: f64,
}

struct TreeNode {
    open: OpenNode,
    origin: Option<BranchOrigin>,
}

/// The open nodes, kept as the selectors see them (a slice of
/// [`OpenNode`], never copied) with their branching origins beside them.
struct OpenList {
    nodes: Vec<OpenNode>,
    origins: Vec<Option<BranchOrigin>>,
}

impl OpenList {
    fn new(root: TreeNode) -> Self {
        OpenList {
            nodes: vec![root.open],
            origins: vec![root.origin],
        }
    }

    fn push(&mut self, node: TreeNode) {
        self.nodes.push(node.open);
        self.origins.push(node.origin);
    }

    fn take(&mut self, index: usize) -> TreeNode {
        TreeNode {
            open: self.nodes.swap_remove(index),
            origin: self.origins.swap_remove(index),
        }
    }

    /// Keeps the nodes for which `keep` holds, in their order.
    fn retain(&mut self, keep: impl Fn(&OpenNode) -> bool) {
        let kept: Vec<bool> = self.nodes.iter().map(keep).collect();
        let mut flags = kept.iter();
        self.nodes.retain(|_| *flags.next().unwrap_or(&true));
        let mut flags = kept.iter();
        self.origins.retain(|_| *flags.next().unwrap_or(&true));
    }

    fn lowest_bound(&self) -> f64 {
        self.nodes
            .iter()
            .map(|node| node.bound)
            .fold(f64::INFINITY, f64::min)
    }
}

/// How the cardinality-bounded enumeration ended.
enum EnumerationEnd {
    /// It finished: the incumbent is optimal.
    Proven,
    /// A limit stopped it, with this valid lower bound; the search stops.
    Stopped(Status, f64),
    /// It did not apply or spent its budget: branch-and-cut follows.
    Inconclusive,
}

enum NodeOutcome {
    Done,
    Branch(Vec<TreeNode>),
    /// A limit stopped the node's cut loop; the best bound its relaxations
    /// reached so far (the node's own bound when none was solved).
    Stopped(f64),
}

pub(crate) struct Search<'a> {
    instance: &'a Instance,
    settings: &'a Settings,
    start: Instant,
    incumbent: Option<Incumbent>,
    history: Vec<(f64, f64)>,
    stats: Stats,
    /// The separators and heuristics, in calling order.
    plugins: PluginSet,
    /// The branching rule, node selector, starting route and observer of a
    /// [`crate::Solver`].
    extras: Extras<'a>,
    /// The global bound last reported by [`Event::BoundChanged`].
    reported_bound: f64,
    /// When the last [`Event::Progress`] was sent (seconds).
    reported_at: f64,
    /// Cut rows removed from the LP (re-added when violated).
    cut_pool: Vec<LpRow>,
    /// Per model row, the number of consecutive solves it was slack.
    row_age: Vec<u32>,
    /// Rows of the root formulation (never removed).
    base_rows: usize,
    /// Column bounds valid in the whole tree: the formulation's, tightened
    /// by reduced-cost fixing at the root.
    global_lower: Vec<f64>,
    global_upper: Vec<f64>,
    /// The root's Lagrangian bound and reduced costs, for re-fixing.
    root_reduced: Option<(f64, Vec<f64>)>,
    next_id: u64,
    limit_hit: Option<Status>,
    /// The time, interrupt and memory limits, as every long loop checks
    /// them (copies go to the enumeration, the probes and the backend).
    stop: StopCheck,
}

impl<'a> Search<'a> {
    pub(crate) fn new(
        instance: &'a Instance,
        settings: &'a Settings,
        plugins: PluginSet,
        extras: Extras<'a>,
    ) -> Self {
        let start = Instant::now();
        let stop = StopCheck::new(
            settings
                .time_limit
                .and_then(|limit| start.checked_add(limit)),
            settings.interrupt.clone(),
            settings.memory_limit,
        );
        Search {
            instance,
            settings,
            start,
            incumbent: None,
            history: Vec::new(),
            stats: Stats::default(),
            plugins,
            extras,
            reported_bound: f64::NEG_INFINITY,
            reported_at: 0.0,
            cut_pool: Vec::new(),
            row_age: Vec::new(),
            base_rows: 0,
            global_lower: Vec::new(),
            global_upper: Vec::new(),
            root_reduced: None,
            next_id: 0,
            limit_hit: None,
            stop,
        }
    }

    fn elapsed(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    fn log(&self, line: impl FnOnce() -> String) {
        if self.settings.verbosity == Verbosity::Normal {
            eprintln!("{}", line());
        }
    }

    /// Offers a route; keeps it when it is legal and better.
    fn offer(&mut self, route: Vec<usize>, source: &str) {
        if self.instance.check_route(&route).is_err() {
            return;
        }
        let objective = self.instance.objective_of(&route);
        // A route whose objective overflowed is never an incumbent (the
        // model refuses such data; this keeps "Optimal" meaningful anyway).
        if !objective.is_finite() {
            return;
        }
        if self
            .incumbent
            .as_ref()
            .is_some_and(|incumbent| objective >= incumbent.objective)
        {
            return;
        }
        let time = self.elapsed();
        if self.stats.time_to_first.is_none() {
            self.stats.time_to_first = Some(time);
        }
        self.stats.time_to_best = Some(time);
        self.history.push((time, objective));
        self.log(|| {
            format!(
                "{time:9.3}s  nodes {:>7}  incumbent {objective:.9}  ({source})",
                self.stats.nodes
            )
        });
        self.incumbent = Some(Incumbent { route, objective });
        self.notify(|| Event::NewIncumbent {
            time_seconds: time,
            objective,
            source: source.to_string(),
        });
    }

    /// Sends an event to the observer, if there is one.
    fn notify(&mut self, event: impl FnOnce() -> Event) {
        if let Some(observer) = self.extras.observer.as_mut() {
            observer.notify(&event());
        }
    }

    /// Reports a rise of the global bound and, at most every
    /// [`PROGRESS_INTERVAL_SECONDS`], the search's progress.
    fn report(&mut self, bound: f64, open_nodes: usize, rows: usize) {
        if self.extras.observer.is_none() {
            return;
        }
        let time_seconds = self.elapsed();
        if bound > self.reported_bound {
            self.reported_bound = bound;
            self.notify(|| Event::BoundChanged {
                time_seconds,
                bound,
            });
        }
        if time_seconds - self.reported_at >= PROGRESS_INTERVAL_SECONDS || self.stats.nodes == 0 {
            self.reported_at = time_seconds;
            let progress = Progress {
                time_seconds,
                nodes: self.stats.nodes,
                open_nodes,
                lp_solves: self.stats.lp_solves,
                rows,
                bound,
                incumbent: self.incumbent.as_ref().map(|incumbent| incumbent.objective),
            };
            self.notify(|| Event::Progress(progress));
        }
    }

    /// Runs the heuristics scheduled here and offers what they find; the
    /// node's relaxation point `node_values` (node columns) after a cut
    /// loop, none before the search.
    fn run_heuristics(&mut self, timing: HeuristicTiming, node_values: Option<&[f64]>, depth: u32) {
        if !self.settings.heuristics {
            return;
        }
        let instance = self.instance;
        let processed = self.stats.nodes;
        for index in 0..self.plugins.heuristics.len() {
            if !self.plugins.heuristics[index]
                .schedule
                .runs_at(depth, processed)
                || self.stop.check().is_some()
            {
                continue;
            }
            let started = Instant::now();
            let incumbent = self
                .incumbent
                .as_ref()
                .map(|incumbent| incumbent.route.clone());
            let upper = self.upper();
            let entry = &mut self.plugins.heuristics[index];
            let context = HeuristicContext {
                instance,
                timing,
                node_values,
                incumbent: incumbent.as_deref().map(|route| (route, upper)),
                depth,
            };
            let result = entry.plugin.run(&context);
            entry.stats.time_seconds += started.elapsed().as_secs_f64();
            let routes = match result {
                HeuristicResult::DidNotRun => continue,
                HeuristicResult::NothingFound => Vec::new(),
                HeuristicResult::Found(routes) => routes,
            };
            entry.stats.calls += 1;
            let name = entry.stats.name.clone();
            for route in routes {
                if instance.check_route(&route).is_ok() {
                    self.plugins.heuristics[index].stats.found += 1;
                    self.offer(route, &name);
                }
            }
        }
    }

    fn upper(&self) -> f64 {
        self.incumbent
            .as_ref()
            .map_or(f64::INFINITY, |incumbent| incumbent.objective)
    }

    fn prunes(&self, bound: f64, integral_objective: bool) -> bool {
        bound_reaches(bound, self.upper(), integral_objective)
    }

    /// Whether the time, interrupt or memory limit is reached (recorded in
    /// `limit_hit`). The node limit is not among them: it is checked
    /// between nodes only ([`Search::node_limit_reached`]), so that a node
    /// once started is processed to the end.
    fn limit_reached(&mut self) -> bool {
        match self.stop.check() {
            Some(status) => {
                self.limit_hit = Some(status);
                true
            }
            None => false,
        }
    }

    /// Whether [`Settings::node_limit`] nodes have been processed.
    fn node_limit_reached(&mut self) -> bool {
        if self
            .settings
            .node_limit
            .is_some_and(|limit| self.stats.nodes >= limit)
        {
            self.limit_hit = Some(Status::NodeLimit);
            return true;
        }
        false
    }

    /// Tours through one or two nodes (not integer points of the
    /// formulation).
    fn enumerate_small_tours(&mut self) {
        let count = self.instance.node_count();
        let mut candidates: Vec<Vec<usize>> = Vec::new();
        match self.instance.route() {
            RouteKind::Path { .. } => return,
            RouteKind::DepotTour { depot } => {
                candidates.push(vec![depot]);
                candidates.extend((0..count).filter(|&n| n != depot).map(|n| vec![depot, n]));
            }
            RouteKind::FreeTour => {
                for first in 0..count {
                    candidates.push(vec![first]);
                    candidates.extend((first + 1..count).map(|second| vec![first, second]));
                }
            }
        }
        for route in candidates {
            self.offer(route, "small tour");
        }
    }

    pub(crate) fn run(mut self) -> Solution {
        let instance = self.instance;
        self.log(|| {
            format!(
                "covertour: {} — {} nodes, {} targets, route {:?}, travel weight {}\nsettings: {:?}",
                instance.name(),
                instance.node_count(),
                instance.targets().len(),
                instance.route(),
                instance.travel_weight(),
                self.settings
            )
        });
        self.enumerate_small_tours();
        if let Some(start) = self.extras.start.take() {
            self.offer(start, "starting route");
        }
        self.run_heuristics(HeuristicTiming::BeforeSearch, None, 0);
        let is_tour = !matches!(instance.route(), RouteKind::Path { .. });
        let (status, bound) = if is_tour && instance.node_count() < 3 {
            (self.exhausted_status(), self.upper())
        } else {
            match self.enumerate() {
                EnumerationEnd::Proven => (Status::Optimal, self.upper()),
                EnumerationEnd::Stopped(status, bound) => (status, bound),
                EnumerationEnd::Inconclusive => self.branch_and_cut(),
            }
        };
        self.stats.time_seconds = self.elapsed();
        self.stats.primal_integral = self.primal_integral();
        self.stats.plugins = self
            .plugins
            .separators
            .iter()
            .map(|entry| entry.stats.clone())
            .chain(
                self.plugins
                    .heuristics
                    .iter()
                    .map(|entry| entry.stats.clone()),
            )
            .collect();
        let route = self
            .incumbent
            .as_ref()
            .map(|incumbent| incumbent.route.clone());
        let bound = if status == Status::Optimal {
            self.upper()
        } else {
            bound
        };
        let solution = Solution::from_route(instance, status, route, bound, self.stats.clone());
        self.log(|| {
            format!(
                "status {:?}  objective {:?}  bound {:.9}  nodes {}  lp solves {}  cuts {}+{}+{}+{}+{}  time {:.3}s",
                solution.status,
                solution.objective,
                solution.bound,
                solution.stats.nodes,
                solution.stats.lp_solves,
                solution.stats.cuts_subtour_integer,
                solution.stats.cuts_subtour_fractional,
                solution.stats.cuts_coverage,
                solution.stats.cuts_node_cluster,
                solution.stats.cuts_blossom,
                solution.stats.time_seconds
            )
        });
        if solution.stats.unreliable_solves + solution.stats.unreliable_probes > 0 {
            self.log(|| {
                format!(
                    "unreliable relaxations: {} solves, {} probes; {} backend switches",
                    solution.stats.unreliable_solves,
                    solution.stats.unreliable_probes,
                    solution.stats.backend_switches.len()
                )
            });
        }
        solution
    }

    /// Tries the cardinality-bounded enumeration.
    fn enumerate(&mut self) -> EnumerationEnd {
        let Some(upper) = self.incumbent.as_ref().map(|incumbent| incumbent.objective) else {
            return EnumerationEnd::Inconclusive;
        };
        let tolerance = PRUNE_TOLERANCE * upper.abs();
        let Some(found) = crate::enumerate::enumerate_routes_until(
            self.instance,
            upper,
            tolerance,
            self.settings.enumeration_budget,
            self.stop.clone(),
        ) else {
            return EnumerationEnd::Inconclusive;
        };
        self.stats.enumerated_subsets = found.subsets;
        if let Some((route, _)) = found.improved {
            self.offer(route, "enumeration");
        }
        self.log(|| {
            format!(
                "{:9.3}s  enumeration: {} subsets, {} routes: {}",
                self.elapsed(),
                found.subsets,
                found.routes,
                match (found.proven, found.stopped) {
                    (true, _) => "the incumbent is optimal".to_string(),
                    (false, Some(status)) => format!("stopped by {status:?}, no proof"),
                    (false, None) => "budget spent, no proof".to_string(),
                }
            )
        });
        if found.proven {
            self.stats.root_bound = self.upper();
            return EnumerationEnd::Proven;
        }
        match found.stopped {
            Some(status) => {
                self.limit_hit = Some(status);
                EnumerationEnd::Stopped(status, found.bound.min(self.upper()))
            }
            None => EnumerationEnd::Inconclusive,
        }
    }

    fn exhausted_status(&self) -> Status {
        if self.incumbent.is_some() {
            Status::Optimal
        } else {
            Status::Infeasible
        }
    }

    fn primal_integral(&self) -> f64 {
        let end = self.elapsed();
        let Some(best) = self.incumbent.as_ref().map(|incumbent| incumbent.objective) else {
            return end;
        };
        let mut integral = 0.0;
        let mut last_time = 0.0;
        let mut last_gap = 1.0;
        for &(time, value) in &self.history {
            integral += last_gap * (time - last_time);
            last_time = time;
            last_gap = relative_gap(value, best).min(1.0);
        }
        integral + last_gap * (end - last_time)
    }

    /// Whether the formulation and its LP would not fit: the resident
    /// memory plus [`formulation_bytes`] above [`Settings::memory_limit`],
    /// or, without a limit, the estimate above the memory the system
    /// reports available. Logs the refusal.
    fn formulation_too_big(&self) -> bool {
        let estimate = formulation_bytes(self.instance.node_count(), self.settings.backend);
        let (room, what) = match self.settings.memory_limit {
            Some(limit) => (
                limit.saturating_sub(resident_memory().unwrap_or(0)),
                "the memory limit",
            ),
            None => match available_memory() {
                Some(available) => (available, "the available memory"),
                None => return false,
            },
        };
        if estimate <= room {
            return false;
        }
        self.log(|| {
            format!(
                "memory: the formulation needs about {estimate} bytes, {what} leaves {room}; not building it"
            )
        });
        true
    }

    fn branch_and_cut(&mut self) -> (Status, f64) {
        if self.limit_reached() {
            return (
                self.limit_hit.unwrap_or(Status::TimeLimit),
                f64::NEG_INFINITY,
            );
        }
        if self.formulation_too_big() {
            self.limit_hit = Some(Status::MemoryLimit);
            return (Status::MemoryLimit, f64::NEG_INFINITY);
        }
        let formulation = Formulation::new(self.instance);
        self.log(|| {
            format!(
                "{:9.3}s  formulation: {} columns, {} rows",
                self.elapsed(),
                formulation.model.column_count(),
                formulation.model.rows.len()
            )
        });
        if self.limit_reached() {
            return (
                self.limit_hit.unwrap_or(Status::TimeLimit),
                f64::NEG_INFINITY,
            );
        }
        let (inner, kind): (Box<dyn Relaxation>, Option<Backend>) =
            match self.extras.relaxation.take() {
                Some(backend) => (backend, None),
                None => (
                    build_backend(self.settings.backend, &formulation, self.settings),
                    Some(self.settings.backend),
                ),
            };
        // Every backend, the fallbacks included, sees the scaled objective
        // behind the one unit conversion.
        let mut backend = InstanceUnits {
            inner: FallbackRelaxation::new(&formulation, self.settings, inner, kind),
            scale: formulation.objective_scale,
        };
        backend.set_stop(self.stop.clone());
        self.log(|| format!("{:9.3}s  backend: {}", self.elapsed(), backend.name()));
        let result = self.search_tree(&formulation, &mut backend);
        let fallback = &mut backend.inner;
        self.stats.unreliable_solves = fallback.unreliable_solves;
        self.stats.unreliable_probes = fallback.unreliable_probes;
        self.stats.backend_switches = std::mem::take(&mut fallback.switches);
        result
    }

    /// The tree search over a formulation with a backend.
    fn search_tree(
        &mut self,
        formulation: &Formulation,
        backend: &mut InstanceUnits<FallbackRelaxation<'_>>,
    ) -> (Status, f64) {
        let mut model = formulation.model.clone();
        self.base_rows = model.rows.len();
        self.global_lower.clone_from(&model.lower);
        self.global_upper.clone_from(&model.upper);
        let mut rule = self
            .extras
            .branching
            .take()
            .unwrap_or_else(|| rule_for(self.settings.branching));
        let mut selector = self
            .extras
            .node_selector
            .take()
            .unwrap_or_else(|| selector_for(self.settings.node_selection));
        let mut pseudocosts = Pseudocosts::new(model.column_count());
        let mut open = OpenList::new(TreeNode {
            open: OpenNode {
                id: self.fresh_id(),
                bound: f64::NEG_INFINITY,
                estimate: f64::NEG_INFINITY,
                depth: 0,
                fixings: Vec::new(),
            },
            origin: None,
        });
        let mut last_children: Vec<u64> = Vec::new();
        loop {
            open.retain(|node| !self.prunes(node.bound, formulation.integral_objective));
            let global_bound = open.lowest_bound();
            if open.nodes.is_empty() {
                return (self.exhausted_status(), self.upper());
            }
            let lower = global_bound.min(self.upper());
            self.report(lower, open.nodes.len(), model.rows.len());
            if self.settings.gap_limit > 0.0
                && self.incumbent.is_some()
                && relative_gap(self.upper(), lower) <= self.settings.gap_limit
            {
                return (Status::GapLimit, lower);
            }
            if self.node_limit_reached() || self.limit_reached() {
                return (self.limit_hit.unwrap_or(Status::TimeLimit), lower);
            }
            let context = SelectionContext {
                last_children: &last_children,
                incumbent: self.incumbent.as_ref().map(|incumbent| incumbent.objective),
                global_bound,
            };
            let index = selector.select(&open.nodes, context);
            let node = open.take(index);
            backend.inner.at_node(self.stats.nodes);
            self.stats.nodes += 1;
            let outcome = self.process(
                formulation,
                &mut model,
                backend,
                rule.as_mut(),
                &mut pseudocosts,
                &node,
            );
            last_children.clear();
            match outcome {
                NodeOutcome::Done => {}
                NodeOutcome::Branch(children) => {
                    for child in children {
                        last_children.push(child.open.id);
                        open.push(child);
                    }
                }
                NodeOutcome::Stopped(reached) => {
                    let mut node = node;
                    node.open.bound = node.open.bound.max(reached);
                    open.push(node);
                    let lower = open.lowest_bound().min(self.upper());
                    return (self.limit_hit.unwrap_or(Status::TimeLimit), lower);
                }
            }
        }
    }

    fn fresh_id(&mut self) -> u64 {
        self.next_id += 1;
        self.next_id - 1
    }

    /// Solves a node: cut rounds, integer points, heuristics, branching.
    #[allow(clippy::too_many_arguments)]
    fn process(
        &mut self,
        formulation: &Formulation,
        model: &mut LpModel,
        backend: &mut dyn Relaxation,
        rule: &mut dyn BranchingRule,
        pseudocosts: &mut Pseudocosts,
        node: &TreeNode,
    ) -> NodeOutcome {
        let integral_objective = formulation.integral_objective;
        self.apply_root_fixings(formulation.integral_objective);
        model.lower.clone_from(&self.global_lower);
        model.upper.clone_from(&self.global_upper);
        for &(column, value) in &node.open.fixings {
            model.lower[column] = value;
            model.upper[column] = value;
        }
        let is_root = node.open.depth == 0;
        let fractional_allowed = self.settings.fractional_separation
            && (is_root || self.settings.cut_policy == CutPolicy::EveryNode);
        let max_rounds = if is_root {
            self.settings.max_root_rounds
        } else {
            self.settings.max_node_rounds
        };
        let mut rounds = 0u32;
        let mut stall_bound = f64::NEG_INFINITY;
        let mut stall_rounds = 0u32;
        let mut reached = node.open.bound;
        let (bound, values, lp_bound, duals) = loop {
            if self.limit_reached() {
                return NodeOutcome::Stopped(reached);
            }
            self.stats.lp_solves += 1;
            let (lp_bound, values, duals) = match backend.solve(model) {
                RelaxationOutcome::Optimal {
                    bound,
                    values,
                    duals,
                } => (bound, values, duals),
                RelaxationOutcome::Infeasible => return NodeOutcome::Done,
                RelaxationOutcome::Unreliable(reason) => {
                    self.log(|| {
                        format!("unreliable relaxation at node {}: {reason}", node.open.id)
                    });
                    return self.branch_unreliable(formulation, model, node);
                }
                RelaxationOutcome::Stopped(status) => {
                    self.limit_hit = Some(status);
                    return NodeOutcome::Stopped(reached);
                }
            };
            let bound = lp_bound.max(node.open.bound);
            reached = reached.max(bound);
            if is_root {
                self.stats.root_bound = bound;
            }
            if rounds == 0 {
                if let Some(origin) = node.origin {
                    pseudocosts.record(
                        origin.column,
                        origin.value,
                        origin.up,
                        bound - origin.parent_bound,
                    );
                }
            }
            if self.prunes(bound, integral_objective) {
                return NodeOutcome::Done;
            }
            self.age_and_purge(model, backend, &values);
            let integral = values
                .iter()
                .all(|value| value.min(1.0 - value).abs() <= INTEGRALITY_TOLERANCE);
            let cutting = integral || (rounds < max_rounds && stall_rounds < TAILING_OFF_ROUNDS);
            let mut rows = Vec::new();
            if cutting {
                rows = self.violated_pool_rows(&values);
                if rows.is_empty() {
                    match self.separate(
                        formulation,
                        &values,
                        integral,
                        fractional_allowed,
                        node.open.depth,
                    ) {
                        Some(separated) => rows = separated,
                        None => return NodeOutcome::Done,
                    }
                }
            }
            if integral && rows.is_empty() {
                match extract_route(self.instance, formulation, &values) {
                    Some(route) => {
                        self.offer(route, "integer relaxation");
                        return NodeOutcome::Done;
                    }
                    None => return self.branch_unreliable(formulation, model, node),
                }
            }
            if rows.is_empty() {
                break (bound, values, lp_bound, duals);
            }
            if is_root {
                if bound > stall_bound + TAILING_OFF_IMPROVEMENT * bound.abs() {
                    stall_bound = bound;
                    stall_rounds = 0;
                } else {
                    stall_rounds += 1;
                }
            }
            model.rows.extend(rows);
            rounds += 1;
        };
        if is_root {
            self.log(|| {
                format!(
                    "{:9.3}s  root bound {bound:.9} after {rounds} cut rounds, {} rows",
                    self.elapsed(),
                    model.rows.len()
                )
            });
        }
        if self.settings.heuristics {
            self.run_heuristics(
                HeuristicTiming::AfterNodeRelaxation,
                Some(&values[..formulation.node_count]),
                node.open.depth,
            );
            if self.prunes(bound, integral_objective) {
                return NodeOutcome::Done;
            }
        }
        let implied = match &duals {
            Some(duals) => self.reduced_cost_fixings(model, lp_bound, duals, integral_objective),
            None => Vec::new(),
        };
        if is_root {
            if let Some(duals) = duals {
                self.root_reduced = Some((lp_bound, duals.reduced_costs));
            }
        }
        if implied.is_empty() {
            return self.branch(
                formulation,
                model,
                backend,
                rule,
                pseudocosts,
                node,
                bound,
                &values,
            );
        }
        self.stats.reduced_cost_fixings += implied.len() as u64;
        if is_root {
            self.log(|| {
                format!(
                    "{:9.3}s  {} columns fixed by reduced cost at the root",
                    self.elapsed(),
                    implied.len()
                )
            });
        }
        let mut fixed = TreeNode {
            open: node.open.clone(),
            origin: node.origin,
        };
        for &(column, value) in &implied {
            model.lower[column] = value;
            model.upper[column] = value;
            if is_root {
                // Valid in the whole tree: kept globally (and re-applied
                // when the incumbent improves), not in every node's list.
                self.global_lower[column] = value;
                self.global_upper[column] = value;
            } else {
                fixed.open.fixings.push((column, value));
            }
        }

        self.branch(
            formulation,
            model,
            backend,
            rule,
            pseudocosts,
            &fixed,
            bound,
            &values,
        )
    }

    /// Re-applies reduced-cost fixing with the root's Lagrangian bound and
    /// reduced costs to the global bounds (the incumbent may have improved
    /// since the root).
    fn apply_root_fixings(&mut self, integral_objective: bool) {
        let Some((root_bound, reduced)) = self.root_reduced.take() else {
            return;
        };
        if self.incumbent.is_some() {
            for (column, &cost) in reduced.iter().enumerate() {
                if self.global_lower[column] != 0.0 || self.global_upper[column] != 1.0 {
                    continue;
                }
                if cost > 0.0 && self.prunes(root_bound + cost, integral_objective) {
                    self.global_upper[column] = 0.0;
                    self.stats.reduced_cost_fixings += 1;
                } else if cost < 0.0 && self.prunes(root_bound - cost, integral_objective) {
                    self.global_lower[column] = 1.0;
                    self.stats.reduced_cost_fixings += 1;
                }
            }
        }
        self.root_reduced = Some((root_bound, reduced));
    }

    /// Reduced-cost fixing: with the Lagrangian bound `lp_bound` at the
    /// duals `duals` (valid for any duals), a free column with reduced cost
    /// `r > 0` at its lower bound 0 cannot be 1 in a route better than the
    /// incumbent when `lp_bound + r` prunes (the Lagrangian of the
    /// subproblem with the column at 1 is at least that), and one with
    /// `r < 0` cannot be 0 when `lp_bound - r` prunes. Returns the fixings
    /// `(column, value)` valid in the node's subtree.
    fn reduced_cost_fixings(
        &self,
        model: &LpModel,
        lp_bound: f64,
        duals: &crate::relax::Duals,
        integral_objective: bool,
    ) -> Vec<(usize, f64)> {
        if self.incumbent.is_none() || !lp_bound.is_finite() {
            return Vec::new();
        }
        let mut fixings = Vec::new();
        for column in 0..model.column_count() {
            if model.lower[column] != 0.0 || model.upper[column] != 1.0 {
                continue;
            }
            let reduced = duals.reduced_costs[column];
            if reduced > 0.0 && self.prunes(lp_bound + reduced, integral_objective) {
                fixings.push((column, 0.0));
            } else if reduced < 0.0 && self.prunes(lp_bound - reduced, integral_objective) {
                fixings.push((column, 1.0));
            }
        }
        fixings
    }

    /// Ages the cut rows at the relaxation point `values` and moves the
    /// rows slack for [`Settings::pool_age`] solves to the cut pool, when
    /// the backend follows the removal. The point stays optimal for the smaller LP.
    fn age_and_purge(&mut self, model: &mut LpModel, backend: &mut dyn Relaxation, values: &[f64]) {
        let age_limit = self.settings.pool_age;
        if age_limit == 0 {
            return;
        }
        self.row_age.resize(model.rows.len(), 0);
        let mut stale = Vec::new();
        for index in self.base_rows..model.rows.len() {
            if row_slack(&model.rows[index], values) > POOL_SLACK {
                self.row_age[index] += 1;
            } else {
                self.row_age[index] = 0;
            }
            if self.row_age[index] >= age_limit {
                stale.push(index);
            }
        }
        if stale.is_empty() || !backend.remove_rows(&stale) {
            return;
        }
        let mut removed = vec![false; model.rows.len()];
        for &index in &stale {
            removed[index] = true;
        }
        let rows = std::mem::take(&mut model.rows);
        let ages = std::mem::take(&mut self.row_age);
        for ((row, age), gone) in rows.into_iter().zip(ages).zip(removed) {
            if gone {
                self.cut_pool.push(row);
            } else {
                model.rows.push(row);
                self.row_age.push(age);
            }
        }
    }

    /// Takes the pool rows violated at `values` out of the pool (at most
    /// the per-round cut limit).
    fn violated_pool_rows(&mut self, values: &[f64]) -> Vec<LpRow> {
        let limit = self.settings.max_cuts_per_round;
        let mut back = Vec::new();
        let mut index = 0;
        while index < self.cut_pool.len() && back.len() < limit {
            if self.cut_pool[index].violation(values) > CUT_VIOLATION_TOLERANCE {
                back.push(self.cut_pool.swap_remove(index));
            } else {
                index += 1;
            }
        }
        back
    }

    /// Runs the separators scheduled at a node of depth `depth` on a point
    /// and returns their rows, or `None` when one of them cut the node off.
    fn separate(
        &mut self,
        formulation: &Formulation,
        values: &[f64],
        integral: bool,
        fractional_allowed: bool,
        depth: u32,
    ) -> Option<Vec<LpRow>> {
        let mut rows = Vec::new();
        for entry in &mut self.plugins.separators {
            if !entry.schedule.runs_at(depth, depth.into())
                || (entry.schedule.delayed && !rows.is_empty())
            {
                continue;
            }
            // A limit reached during separation leaves the other
            // separators for the next round, which the limit then stops.
            if self.stop.check().is_some() {
                break;
            }
            let context = SeparationContext {
                instance: self.instance,
                formulation,
                values,
                integral,
                fractional_allowed,
                depth,
                limit: self.settings.max_cuts_per_round,
                stop: &self.stop,
            };
            let started = Instant::now();
            let result = entry.plugin.separate(&context);
            entry.stats.time_seconds += started.elapsed().as_secs_f64();
            match result {
                SeparationResult::DidNotRun => {}
                SeparationResult::NothingFound => entry.stats.calls += 1,
                SeparationResult::Separated(found) => {
                    entry.stats.calls += 1;
                    entry.stats.found += found.len() as u64;
                    count_builtin_cuts(&mut self.stats, &entry.stats.name, integral, found.len());
                    rows.extend(found);
                }
                SeparationResult::Cutoff => {
                    entry.stats.calls += 1;
                    entry.stats.cutoffs += 1;
                    return None;
                }
            }
        }
        Some(rows)
    }

    /// Branching when the relaxation gave no usable point: split on the
    /// first free column (node columns first) without pruning.
    fn branch_unreliable(
        &mut self,
        formulation: &Formulation,
        model: &LpModel,
        node: &TreeNode,
    ) -> NodeOutcome {
        let free =
            (0..model.column_count()).find(|&column| model.lower[column] < model.upper[column]);
        let Some(column) = free else {
            // Everything is fixed: the point is the fixing itself.
            if let Some(route) = extract_route(self.instance, formulation, &model.lower) {
                self.offer(route, "fixed point");
            }
            return NodeOutcome::Done;
        };
        let children = [0.0, 1.0]
            .into_iter()
            .map(|value| self.child(node, column, value, node.open.bound, node.open.bound, None))
            .collect();
        NodeOutcome::Branch(children)
    }

    fn child(
        &mut self,
        node: &TreeNode,
        column: usize,
        value: f64,
        bound: f64,
        estimate: f64,
        origin: Option<BranchOrigin>,
    ) -> TreeNode {
        let mut fixings = node.open.fixings.clone();
        fixings.push((column, value));
        TreeNode {
            open: OpenNode {
                id: self.fresh_id(),
                bound,
                estimate,
                depth: node.open.depth + 1,
                fixings,
            },
            origin,
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn branch(
        &mut self,
        formulation: &Formulation,
        model: &LpModel,
        backend: &mut dyn Relaxation,
        rule: &mut dyn BranchingRule,
        pseudocosts: &mut Pseudocosts,
        node: &TreeNode,
        bound: f64,
        values: &[f64],
    ) -> NodeOutcome {
        let fractional = |range: std::ops::Range<usize>| -> Vec<Candidate> {
            range
                .filter(|&column| {
                    let value = values[column];
                    model.lower[column] < model.upper[column]
                        && value > INTEGRALITY_TOLERANCE
                        && value < 1.0 - INTEGRALITY_TOLERANCE
                })
                .map(|column| Candidate {
                    column,
                    value: values[column],
                })
                .collect()
        };
        let mut candidates = fractional(0..formulation.node_count);
        if candidates.is_empty() {
            candidates = fractional(formulation.node_count..model.column_count());
        }
        if candidates.is_empty() {
            return self.branch_unreliable(formulation, model, node);
        }
        let integral_objective = formulation.integral_objective;
        let upper = self.upper();
        let mut probes = 0u64;
        // A limit reached during strong branching makes the remaining
        // probes unknown (skipped by the rule); the node still branches, and
        // the search stops before the next node.
        let mut stop = self.stop.clone();
        let mut stopped_by = None;
        let mut probe = |column: usize, value: f64| -> ProbeResult {
            if stopped_by.is_some() || stop.check().is_some() {
                return ProbeResult::Unknown;
            }
            probes += 1;
            match backend.probe(model, column, value) {
                RelaxationOutcome::Optimal { bound, .. } => {
                    if bound_reaches(bound, upper, integral_objective) {
                        ProbeResult::Infeasible
                    } else {
                        ProbeResult::Bound(bound)
                    }
                }
                RelaxationOutcome::Infeasible => ProbeResult::Infeasible,
                RelaxationOutcome::Unreliable(_) => ProbeResult::Unknown,
                RelaxationOutcome::Stopped(status) => {
                    stopped_by = Some(status);
                    ProbeResult::Unknown
                }
            }
        };
        let mut context = BranchContext {
            candidates: &candidates,
            bound,
            pseudocosts,
            probe: &mut probe,
            reliability_threshold: self.settings.reliability_threshold,
            strong_candidates: self.settings.strong_candidates,
        };
        let decision = rule.choose(&mut context);
        self.stats.lp_solves += probes;
        if let Some(status) = stopped_by.or(stop.reached()) {
            self.limit_hit = Some(status);
        }
        let (column, down, up) = match decision {
            BranchingResult::Branched { column, down, up } => (column, down, up),
            BranchingResult::Cutoff => return NodeOutcome::Done,
            BranchingResult::Children(specs) => {
                let children = specs
                    .into_iter()
                    .map(|spec| {
                        let child_bound = spec.bound.map_or(bound, |known| known.max(bound));
                        let mut fixings = node.open.fixings.clone();
                        fixings.extend(spec.fixings);
                        TreeNode {
                            open: OpenNode {
                                id: self.fresh_id(),
                                bound: child_bound,
                                estimate: child_bound,
                                depth: node.open.depth + 1,
                                fixings,
                            },
                            origin: None,
                        }
                    })
                    .collect();
                return NodeOutcome::Branch(children);
            }
        };
        let integrality_cost: f64 = candidates
            .iter()
            .filter(|candidate| candidate.column != column)
            .map(|candidate| {
                let (down, up) = pseudocosts.estimate(candidate.column, candidate.value);
                down.min(up)
            })
            .sum();
        let value = values[column];
        let (down_gain, up_gain) = pseudocosts.estimate(column, value);
        let mut planned = Vec::new();
        for (direction, probe_result, gain) in [(0.0, down, down_gain), (1.0, up, up_gain)] {
            let child_bound = match probe_result {
                Some(ProbeResult::Infeasible) => continue,
                Some(ProbeResult::Bound(child)) => child.max(bound),
                _ => bound,
            };
            let estimate = child_bound.max(bound + gain) + integrality_cost;
            planned.push((direction, child_bound, estimate));
        }
        // The preferred child (smaller estimate, ties to the up child) is
        // created last: depth-first selection takes the newest node.
        if planned.len() == 2 && planned[0].2 < planned[1].2 {
            planned.swap(0, 1);
        }
        let children = planned
            .into_iter()
            .map(|(direction, child_bound, estimate)| {
                let origin = BranchOrigin {
                    column,
                    value,
                    up: direction == 1.0,
                    parent_bound: bound,
                };
                self.child(node, column, direction, child_bound, estimate, Some(origin))
            })
            .collect();
        NodeOutcome::Branch(children)
    }
}

/// The per-family counters of [`Stats`] that predate the per-plugin ones
/// ([`Stats::plugins`]), kept for the built-in separators: `count` rows from
/// the separator `name` at an integer point or not.
fn count_builtin_cuts(stats: &mut Stats, name: &str, integral: bool, count: usize) {
    let count = count as u64;
    match name {
        "coverage" => stats.cuts_coverage += count,
        "subtour" if integral => stats.cuts_subtour_integer += count,
        "subtour" | "edge-node" => stats.cuts_subtour_fractional += count,
        "node-cluster" => stats.cuts_node_cluster += count,
        "blossom" => stats.cuts_blossom += count,
        _ => {}
    }
}

/// Whether a lower bound prunes against the incumbent value `upper`: the
/// bound, rounded up first when every objective coefficient is an integer,
/// reaches `upper - PRUNE_TOLERANCE * |upper|`.
fn bound_reaches(bound: f64, upper: f64, integral_objective: bool) -> bool {
    if upper.is_infinite() {
        return false;
    }
    let effective = if integral_objective {
        (bound - BOUND_ROUNDING_TOLERANCE * bound.abs().max(1.0)).ceil()
    } else {
        bound
    };
    effective >= upper - PRUNE_TOLERANCE * upper.abs()
}

/// A backend seen in the instance's units: the formulation's objective is
/// divided by [`Formulation::objective_scale`] (a power of two, so that every
/// backend works with coefficients of about 1 and its tolerances mean the
/// same at any scale), and this multiplies the bounds and reduced costs
/// back.
struct InstanceUnits<R> {
    inner: R,
    scale: f64,
}

impl<R> InstanceUnits<R> {
    fn unscale(&self, outcome: RelaxationOutcome) -> RelaxationOutcome {
        match outcome {
            RelaxationOutcome::Optimal {
                bound,
                values,
                duals,
            } => RelaxationOutcome::Optimal {
                bound: bound * self.scale,
                values,
                duals: duals.map(|mut duals| {
                    duals.rows.iter_mut().for_each(|dual| *dual *= self.scale);
                    duals
                        .reduced_costs
                        .iter_mut()
                        .for_each(|cost| *cost *= self.scale);
                    duals
                }),
            },
            other => other,
        }
    }
}

impl<R: Relaxation> Relaxation for InstanceUnits<R> {
    fn solve(&mut self, model: &LpModel) -> RelaxationOutcome {
        let outcome = self.inner.solve(model);
        self.unscale(outcome)
    }

    fn probe(&mut self, model: &LpModel, column: usize, value: f64) -> RelaxationOutcome {
        let outcome = self.inner.probe(model, column, value);
        self.unscale(outcome)
    }

    fn remove_rows(&mut self, rows: &[usize]) -> bool {
        self.inner.remove_rows(rows)
    }

    fn set_stop(&mut self, stop: StopCheck) {
        self.inner.set_stop(stop);
    }

    fn name(&self) -> &'static str {
        self.inner.name()
    }
}

/// How far a point is inside a row (0 for an equality).
fn row_slack(row: &LpRow, values: &[f64]) -> f64 {
    let activity: f64 = row
        .terms
        .iter()
        .map(|&(column, coefficient)| coefficient * values[column])
        .sum();
    match row.sense {
        RowSense::GreaterEqual => activity - row.rhs,
        RowSense::LessEqual => row.rhs - activity,
        RowSense::Equal => 0.0,
    }
}

/// The route of an integer point, if it is one legal route.
fn extract_route(
    instance: &Instance,
    formulation: &Formulation,
    values: &[f64],
) -> Option<Vec<usize>> {
    let count = formulation.node_count;
    let selected: Vec<usize> = (0..count).filter(|&node| values[node] > 0.5).collect();
    let mut neighbours: Vec<Vec<usize>> = vec![Vec::new(); count];
    for (edge, &(first, second)) in formulation.edges.iter().enumerate() {
        if values[formulation.edge_column(edge)] > 0.5 {
            neighbours[first].push(second);
            neighbours[second].push(first);
        }
    }
    let first = match formulation.root {
        Root::Virtual { start, .. } => start,
        _ => match instance.route() {
            RouteKind::DepotTour { depot } => depot,
            _ => *selected.first()?,
        },
    };
    let mut route = vec![first];
    let mut visited = vec![false; count];
    visited[first] = true;
    let mut current = first;
    while let Some(&next) = neighbours[current].iter().find(|&&next| !visited[next]) {
        visited[next] = true;
        route.push(next);
        current = next;
    }
    if route.len() != selected.len() {
        return None;
    }
    instance.check_route(&route).ok()?;
    Some(route)
}
