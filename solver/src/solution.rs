//! What a solve returns: a [`Status`], the best route found, bounds and
//! statistics. Outcomes are statuses, never errors.

use crate::model::Instance;

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub enum Status {
    /// The route is proven optimal (within the absolute and relative gap
    /// tolerances of the settings, which default to exact up to round-off).
    Optimal,
    /// No route satisfies the demands.
    Infeasible,
    /// The time limit was hit; the best route so far (if any) is returned.
    TimeLimit,
    /// The node limit was hit; the best route so far (if any) is returned.
    NodeLimit,
    /// The requested gap was reached.
    GapLimit,
    /// The memory limit was hit; the best route so far (if any) is returned.
    MemoryLimit,
    /// The caller asked the search to stop ([`crate::settings::Interrupt`],
    /// e.g. Ctrl-C); the best route so far (if any) is returned.
    Interrupted,
}

impl std::fmt::Display for Status {
    /// The status in words, as logs and summaries show it (`optimal`,
    /// `time limit`, ...).
    fn fmt(&self, formatter: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        formatter.write_str(match self {
            Status::Optimal => "optimal",
            Status::Infeasible => "infeasible",
            Status::TimeLimit => "time limit",
            Status::NodeLimit => "node limit",
            Status::GapLimit => "gap limit",
            Status::MemoryLimit => "memory limit",
            Status::Interrupted => "interrupted",
        })
    }
}

/// Search statistics.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Stats {
    /// Branch-and-bound nodes processed.
    pub nodes: u64,
    /// Relaxation solves (cold and warm).
    pub lp_solves: u64,
    /// Generalized subtour cuts from integer points (connected components).
    pub cuts_subtour_integer: u64,
    /// Generalized subtour cuts from fractional points (minimum cuts).
    pub cuts_subtour_fractional: u64,
    /// Coverage cover cuts (a selection that misses a demand).
    pub cuts_coverage: u64,
    /// Node-cluster cuts `x(j : C) <= phi_j` of exactly-one clusters.
    #[serde(default)]
    pub cuts_node_cluster: u64,
    /// Blossom inequalities (combs with single-edge teeth).
    #[serde(default)]
    pub cuts_blossom: u64,
    /// Lower bound at the end of the root node.
    pub root_bound: f64,
    /// Wall time in seconds.
    pub time_seconds: f64,
    /// Time at which the first incumbent was found, if any.
    pub time_to_first: Option<f64>,
    /// Time at which the final incumbent was found, if any.
    pub time_to_best: Option<f64>,
    /// Primal integral: the integral over time of the relative primal gap
    /// (1 before any incumbent), in seconds.
    pub primal_integral: f64,
    /// Columns fixed by reduced-cost fixing (summed over the nodes).
    pub reduced_cost_fixings: u64,
    /// Subsets visited by the cardinality-bounded enumeration (0 when it
    /// did not run).
    #[serde(default)]
    pub enumerated_subsets: u64,
    /// Node relaxation solves the backend answered `Unreliable` (no bound
    /// to prune with).
    #[serde(default)]
    pub unreliable_solves: u64,
    /// Strong-branching probes the backend answered `Unreliable`.
    #[serde(default)]
    pub unreliable_probes: u64,
    /// Backend switches after repeated unreliable answers
    /// ([`crate::Settings::unreliable_fallback`]), in order.
    #[serde(default)]
    pub backend_switches: Vec<BackendSwitch>,
    /// Per-plugin counters (separators, then heuristics), by name.
    #[serde(default)]
    pub plugins: Vec<crate::plugin::PluginStats>,
    /// Where the wall time went, by part of the search.
    #[serde(default)]
    pub timings: Timings,
}

/// Where a search spent its wall time, in seconds, by part. The parts do
/// not add up to [`Stats::time_seconds`]: the rest is the tree's own
/// bookkeeping, branching decisions and the log.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Timings {
    /// Building the formulation (columns, rows, candidate edges).
    pub formulation: f64,
    /// Relaxation solves: at the nodes and in strong-branching probes.
    pub relaxation: f64,
    /// The separators (the sum of their [`Stats::plugins`] times).
    pub separation: f64,
    /// The primal heuristics (the sum of their [`Stats::plugins`] times).
    pub heuristics: f64,
    /// The cardinality-bounded enumeration, every run of it.
    pub enumeration: f64,
}

impl Timings {
    /// The parts by name (in the order of the fields), for tables and logs.
    pub fn parts(&self) -> [(&'static str, f64); 5] {
        [
            ("formulation", self.formulation),
            ("relaxation", self.relaxation),
            ("separation", self.separation),
            ("heuristics", self.heuristics),
            ("enumeration", self.enumeration),
        ]
    }

    /// The part that took the most time, if any took any.
    pub fn largest(&self) -> Option<(&'static str, f64)> {
        self.parts()
            .into_iter()
            .filter(|&(_, seconds)| seconds > 0.0)
            .max_by(|a, b| a.1.total_cmp(&b.1))
    }
}

/// A switch of the relaxation backend during a search.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BackendSwitch {
    /// Nodes processed when the switch happened.
    pub node: u64,
    /// The backend given up.
    pub from: String,
    /// The backend used from then on.
    pub to: String,
}

/// The result of a solve.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Solution {
    /// How the solve ended.
    pub status: Status,
    /// Objective of the route, recomputed from the route itself (`None` when
    /// no route was found).
    pub objective: Option<f64>,
    /// A proven lower bound on the optimum (`+inf` when infeasible).
    pub bound: f64,
    /// Relative gap `(objective - bound) / |objective|` ([`relative_gap`]),
    /// if an objective exists.
    pub gap: Option<f64>,
    /// The route as a node sequence: for a path from start to end, for a tour
    /// the cyclic order starting at the depot (or at any node).
    pub route: Vec<usize>,
    /// The selected nodes, sorted.
    pub selected: Vec<usize>,
    /// Search statistics.
    pub stats: Stats,
}

impl Solution {
    /// Builds a solution from a status, an optional route and a bound,
    /// recomputing the objective and the gap from the route.
    pub fn from_route(
        instance: &Instance,
        status: Status,
        route: Option<Vec<usize>>,
        bound: f64,
        stats: Stats,
    ) -> Self {
        let objective = route.as_ref().map(|route| instance.objective_of(route));
        let mut selected: Vec<usize> = route.clone().unwrap_or_default();
        selected.sort_unstable();
        let gap = objective.map(|value| relative_gap(value, bound));
        Solution {
            status,
            objective,
            bound,
            gap,
            route: route.unwrap_or_default(),
            selected,
            stats,
        }
    }
}

/// `(upper - lower) / |upper|`, clamped at 0: a ratio, the same whatever
/// the units of the objective. An objective of 0 has gap 0 when the bound
/// reaches it and an infinite gap otherwise; an infinite objective or bound
/// gives an infinite gap.
pub fn relative_gap(upper: f64, lower: f64) -> f64 {
    if upper.is_infinite() || lower.is_infinite() && lower < 0.0 {
        return f64::INFINITY;
    }
    if lower >= upper {
        return 0.0;
    }
    if upper == 0.0 {
        return f64::INFINITY;
    }
    (upper - lower) / upper.abs()
}
