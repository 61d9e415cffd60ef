//! The branch-and-cut search that schedules the relaxation, the separators,
//! the heuristics, branching and node selection.
//!
//! Exactness: tours through one or two nodes are not integer points of the
//! [`Formulation`](crate::formulation::Formulation) and are enumerated here first; every other route is an
//! integer point of it, and a node is discarded only when its relaxation is
//! infeasible or its bound, rounded up when every objective coefficient is an
//! integer, reaches the incumbent minus [`PRUNE_TOLERANCE`]. Integer points
//! are accepted only after the exact route and coverage checks of
//! [`Instance::check_route`]; the reported objective is recomputed from the
//! route.
//!
//! The search is split along its concepts: `enumeration` (the small tours
//! and the enumeration before the tree), `tree` (the formulation, the
//! backend and the tree loop), `node` (one node's LP and cut loop),
//! `plugins` (calling the separators and heuristics), `fixing`
//! (reduced-cost fixing), `children` (branching) and `units` (the
//! backend in the instance's objective units); the cut pool is
//! [`crate::cuts::pool::CutPool`].

mod children;
mod enumeration;
mod fixing;
mod log;
mod node;
mod plugins;
mod tree;
mod units;

use std::time::{Duration, Instant};

use crate::branch::BranchingRule;
use crate::cuts::pool::CutPool;
use crate::limits::StopCheck;
use crate::model::{Instance, RouteKind};
use crate::nodesel::NodeSelector;
use crate::plugin::{Event, HeuristicTiming, Observer};
use crate::relax::Relaxation;
use crate::settings::{Backend, Settings, SettingsError};
use crate::solution::{relative_gap, Solution, Stats, Status};
use crate::solver::PluginSet;
use enumeration::{EnumerationEnd, EnumerationRetry};

/// Seconds between two [`Event::Progress`] reports of the tree search.
pub const PROGRESS_INTERVAL_SECONDS: f64 = 1.0;

/// Relative tolerance of pruning by bound: a node whose bound reaches
/// `incumbent - PRUNE_TOLERANCE * |incumbent|` is discarded. It covers the
/// feasibility tolerance of the relaxation backends (about `1e-7` on rows,
/// whose objective is scaled to the unit [`Instance::objective_scale`]); an
/// "optimal" route is optimal within this relative tolerance, whatever the
/// units of the input (objectives of `1e-9` as well as `1e9`).
pub const PRUNE_TOLERANCE: f64 = 1e-6;

/// Work units of the short enumeration between the first route and the
/// other heuristics before the search (see `Search::run`; at most
/// [`crate::Settings::enumeration_budget`]): about a hundredth of the
/// default budget, a few milliseconds.
pub const PROBE_ENUMERATION_BUDGET: u64 = 150_000;

/// Longest time that short enumeration may take (the walk bounds' set-up
/// on a long route's instance would take more than its budget says).
pub const PROBE_ENUMERATION_TIME: Duration = Duration::from_millis(20);

/// A bound within this relative distance below an integer is rounded up to
/// it when every objective coefficient is an integer.
pub const BOUND_ROUNDING_TOLERANCE: f64 = 1e-6;

/// Root cut rounds stop when the bound rose by less than this (relative)
/// over [`TAILING_OFF_ROUNDS`] rounds.
pub const TAILING_OFF_IMPROVEMENT: f64 = 1e-5;

/// See [`TAILING_OFF_IMPROVEMENT`].
pub const TAILING_OFF_ROUNDS: u32 = 8;

/// A cut row whose slack exceeds this (absolute) counts as slack for the
/// cut pool (defined with the pool, [`crate::cuts::pool`]).
pub use crate::cuts::pool::POOL_SLACK;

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
    /// What the progress lines and events show.
    progress: log::ProgressState,
    /// Cut rows removed from the LP (re-added when violated), and the ages
    /// of the rows in it.
    cut_pool: CutPool,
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
    /// When and with what budget the enumeration runs again, if it spent
    /// its budget.
    enumeration_retry: Option<EnumerationRetry>,
    /// Whether a retried enumeration proved the incumbent optimal (the
    /// tree search then ends).
    enumeration_proved: bool,
    /// The best lower bound the enumeration's completed levels and level
    /// bounds prove ([`crate::enumerate::Enumeration::bound`]), for the
    /// tree's global bound.
    enumeration_bound: f64,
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
            progress: log::ProgressState::default(),
            cut_pool: CutPool::default(),
            global_lower: Vec::new(),
            global_upper: Vec::new(),
            root_reduced: None,
            next_id: 0,
            limit_hit: None,
            stop,
            enumeration_retry: None,
            enumeration_proved: false,
            enumeration_bound: f64::NEG_INFINITY,
        }
    }

    fn elapsed(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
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
        self.incumbent = Some(Incumbent { route, objective });
        self.notify(|| Event::NewIncumbent {
            time_seconds: time,
            objective,
            source: source.to_string(),
        });
        self.progress('*', true);
    }

    /// Sends an event to the observer, if there is one.
    fn notify(&mut self, event: impl FnOnce() -> Event) {
        if let Some(observer) = self.extras.observer.as_mut() {
            observer.notify(&event());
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

    /// Runs the search: the small tours, the starting route and the
    /// heuristics before the search, the enumeration, then branch-and-cut.
    ///
    /// The heuristics before the search run in registration order, but
    /// once the first route is known (a starting route, or the first
    /// heuristic that found one, `greedy-cover` by default) the enumeration
    /// gets a short try ([`PROBE_ENUMERATION_BUDGET`], at most
    /// [`PROBE_ENUMERATION_TIME`]) before the others: on instances it proves
    /// at once (the 1 m x 1 m RHTP scenes: a few dozen subsets) the
    /// improvement heuristics would cost a hundred times the proof. When it
    /// proves nothing, the rest run and the enumeration starts again with
    /// its full budget.
    pub(crate) fn run(mut self) -> Solution {
        let instance = self.instance;
        self.log_header();
        self.enumerate_small_tours();
        if let Some(start) = self.extras.start.take() {
            self.offer(start, "starting route");
        }
        let is_tour = !matches!(instance.route(), RouteKind::Path { .. });
        let small_tour = is_tour && instance.node_count() < 3;
        let heuristics = self.plugins.heuristics.len();
        let mut next = 0;
        while next < heuristics && self.incumbent.is_none() && self.settings.heuristics {
            self.run_heuristics_in(HeuristicTiming::BeforeSearch, None, 0, next..next + 1);
            next += 1;
        }
        let probe = PROBE_ENUMERATION_BUDGET.min(self.settings.enumeration_budget);
        if next < heuristics && self.settings.heuristics && probe > 0 && !small_tour {
            let deadline =
                (!self.settings.deterministic).then(|| Instant::now() + PROBE_ENUMERATION_TIME);
            match self.enumerate_until(probe, deadline) {
                EnumerationEnd::Proven => {
                    let bound = self.upper();
                    return self.finish(Status::Optimal, bound);
                }
                EnumerationEnd::Stopped(status, bound) => return self.finish(status, bound),
                EnumerationEnd::BudgetSpent | EnumerationEnd::NotApplicable => {}
            }
        }
        self.run_heuristics_in(HeuristicTiming::BeforeSearch, None, 0, next..heuristics);
        let (status, bound) = if small_tour {
            (self.exhausted_status(), self.upper())
        } else {
            match self.enumerate(self.settings.enumeration_budget) {
                EnumerationEnd::Proven => (Status::Optimal, self.upper()),
                EnumerationEnd::Stopped(status, bound) => (status, bound),
                EnumerationEnd::BudgetSpent | EnumerationEnd::NotApplicable => {
                    self.branch_and_cut()
                }
            }
        };
        self.finish(status, bound)
    }

    /// The solution of a search that ended with `status` and the lower
    /// bound `bound`, with the final statistics (logged).
    fn finish(&mut self, status: Status, bound: f64) -> Solution {
        let instance = self.instance;
        self.stats.time_seconds = self.elapsed();
        self.stats.primal_integral = self.primal_integral();
        self.stats.timings.separation = self
            .plugins
            .separators
            .iter()
            .map(|entry| entry.stats.time_seconds)
            .sum();
        self.stats.timings.heuristics = self
            .plugins
            .heuristics
            .iter()
            .map(|entry| entry.stats.time_seconds)
            .sum();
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
        let bound = match status {
            Status::Optimal => self.upper(),
            Status::Infeasible => bound,
            // A search stopped before its relaxations still has the bound
            // every route pays: the costs of the nodes it must visit.
            _ => bound.max(required_cost(instance)).min(self.upper()),
        };
        let solution = Solution::from_route(instance, status, route, bound, self.stats.clone());
        self.log_summary(&solution);
        solution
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

    fn fresh_id(&mut self) -> u64 {
        self.next_id += 1;
        self.next_id - 1
    }
}

/// The sum of the costs of the nodes every route visits: a lower bound on
/// every route's objective (costs and distances are non-negative).
fn required_cost(instance: &Instance) -> f64 {
    (0..instance.node_count())
        .filter(|&node| instance.is_required(node))
        .map(|node| instance.nodes()[node].cost)
        .sum()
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
