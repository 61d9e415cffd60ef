//! Cardinality-bounded enumeration: an exact method for instances whose
//! good routes visit few optional nodes (RHTP plans stop two to four times).
//!
//! Given an incumbent of objective `U`, a route with `k` optional nodes costs
//! at least the fixed cost of the required nodes plus the `k` cheapest
//! optional costs, so when those costs are positive only routes with at most
//! `K(U)` optional nodes can beat `U`. The enumeration deepens level by
//! level, `k = 0, 1, 2, ...`, recomputing `K` from the best route found so
//! far; at each level a depth-first search visits the subsets of exactly
//! `k` optional nodes. While some target is unmet it branches like a
//! set-cover search, on the unmet target with the fewest candidates (by
//! pigeonhole, a completion of `r` nodes that covers a target short of
//! `deficit` holds a node whose coefficient is at least `deficit / r`), the
//! `i`-th branch taking the `i`-th candidate and forbidding the earlier ones,
//! so that every subset is visited once. The route's fixed ends are
//! pseudo-targets of the same branching: a route below the threshold
//! travels at most what the threshold leaves after the costs (over the
//! travel weight), so it holds a node within that distance of a path's
//! start and one of its end (of a tour's depot), when no required node
//! lies between them. Once every target and end is met it takes
//! the remaining nodes in index order (distances need not be metric, so a
//! superset of a cover may still travel less). It is pruned by
//!
//! - cost: `fixed + chosen costs + remaining cheapest costs + gamma * sum of
//!   each route node's cheapest incident edge` (each node after the first is
//!   entered by a distinct edge of any route with two or more nodes);
//! - travel through a node: a route `first, u_1, ..., u_k, last` that
//!   visits `v = u_i` travels at least the shortest walk from `first` to `v`
//!   through at most `i - 1` optional nodes plus the shortest from `v` to
//!   `last` through at most `k - i` (`HopBounds`; no triangle inequality
//!   is assumed, so a region that "teleports" is accounted for). At the
//!   start of each level `k` every optional node whose bound, minimised
//!   over `i`, leaves no route below the threshold is dropped, and the level
//!   is skipped altogether when some unmet target has no node left; within
//!   the level the largest bound of the chosen nodes is part of the cost
//!   test (a path or a depot tour with no required node inside);
//! - walk bounds (paths and depot tours with no required inner node): a
//!   level that its first 200,000 units of work do not finish gets a
//!   Lagrangian bound over walks ([`crate::walk_bound`]); a level it lifts
//!   past the threshold is skipped (even one longer than the enumeration
//!   takes), nodes it shows on no better route leave the level, its walks
//!   are repaired into incumbents, and the level's routes below the
//!   threshold are then visited depth first along the walks, below rising
//!   windows (each empty one raises the level's bound, the first route
//!   below one is the level's best); one run of the programme at the
//!   level's multipliers bounds the later levels, after a level it visits
//!   and after one it excludes;
//! - packing: every feasible completion holds a candidate of each unmet
//!   target (and end), so unmet targets whose available candidates are
//!   pairwise disjoint need a node each; more of them than nodes still to
//!   choose (packed greedily, fewest candidates first) prune the subtree;
//! - coverage: a probability target whose accumulated (normalised, capped,
//!   log-space) coverage plus the best `r` coefficients of the nodes neither
//!   chosen nor forbidden stays below 1 (the normalised demand), with `r`
//!   the nodes still to choose; an exactly-one target with two chosen
//!   members.
//!
//! A complete subset is closed into its best route by enumerating the
//! orders (pruned by the partial cost), and confirmed by
//! [`Instance::selection_feasible`] before any of its routes becomes the
//! best; every route is costed by [`Instance::objective_of`], so the
//! small-route conventions hold exactly. The pruning tests are conservative
//! (a slack of [`PRUNING_SLACK`] on coverage), so no feasible subset is
//! skipped. A work budget bounds the effort, and the time, interrupt and
//! memory limits of a [`StopCheck`] are looked at every
//! [`STOP_CHECK_WORK`] units of it; when either stops the enumeration the
//! best route found is still returned, without a proof, with the lower
//! bound the completed levels prove ([`Enumeration::bound`]).
//!
//! The search runs it itself (within
//! [`Settings::enumeration_budget`](crate::Settings::enumeration_budget));
//! the module is public, exposed for testing, so that the integration tests
//! can check it against the reference solver and its stop checks directly.

use crate::limits::StopCheck;
use crate::model::{Demand, Instance, RouteKind, COVERAGE_TOLERANCE};
use crate::solution::Status;
use crate::walk_bound::{WalkBound, WalkHost};

/// The enumeration looks at its [`StopCheck`] once per this many units of
/// work (a unit costs well under a microsecond, the check some
/// nanoseconds).
pub const STOP_CHECK_WORK: u32 = 1024;

/// Default largest number of nodes on an enumerated route (required nodes
/// plus the optional ones; [`Settings::enumeration_route_nodes`](crate::Settings::enumeration_route_nodes)).
/// Above it a generalized TSP of eleven or more clusters would be handed to
/// the enumeration, which the branch-and-cut solves faster.
pub const MAX_ENUMERATED_ROUTE_NODES: usize = 10;

/// The most route nodes the enumeration accepts at all: it closes each
/// subset by enumerating its orders, up to `(n - 2)!` of them.
pub const ROUTE_NODES_CEILING: usize = 20;

/// Slack of the coverage pruning tests on top of [`COVERAGE_TOLERANCE`]
/// (both relative to the demand: coverage coefficients are normalised), so
/// that summation order never prunes a subset the exact check would accept.
pub const PRUNING_SLACK: f64 = 1e-9;

/// The normalised coverage below which a target cannot be met: the pruning
/// tests compare with it ([`COVERAGE_TOLERANCE`] lowered by
/// [`PRUNING_SLACK`]).
const NEEDED_COVERAGE: f64 = 1.0 - COVERAGE_TOLERANCE - PRUNING_SLACK;

/// The coverage bound of a target skips at most this many chosen or
/// forbidden nodes of its ranking before it counts the rest whatever they
/// are (bounding the work of one test; the bound stays valid, only weaker).
const MAX_SKIPPED_IN_BOUND: usize = 64;

/// The work a level with walk bounds is first walked with, before its
/// Lagrangian bound is computed: most levels finish well within it.
const FIRST_WALK_WORK: u64 = 200_000;

/// A walk of the Lagrangian ascent that is not a feasible route is
/// repaired into one (a greedy completion and a local search) once per this
/// many walks.
const WALK_REPAIR_INTERVAL: u64 = 8;

/// What an enumeration found.
#[derive(Debug, Clone, PartialEq)]
pub struct Enumeration {
    /// The best route better than the incumbent, if one was found.
    pub improved: Option<(Vec<usize>, f64)>,
    /// Whether every route that could beat the best objective was visited:
    /// the better of the incumbent and `improved` is then optimal.
    pub proven: bool,
    /// Subsets of optional nodes visited.
    pub subsets: u64,
    /// Routes costed.
    pub routes: u64,
    /// The limit that stopped the enumeration before it finished, if one
    /// did (`proven` is then false).
    pub stopped: Option<Status>,
    /// A lower bound on the optimum, valid whether or not the enumeration
    /// finished: every level it completed excludes better routes with that
    /// many optional nodes, so a better route costs at least the fixed and
    /// cheapest optional costs of the first level not completed (and the
    /// travel into the required nodes). At most the best objective found
    /// minus the tolerance.
    pub bound: f64,
    /// Whether it stopped at a level whose routes would have more nodes
    /// than the enumeration takes by subsets
    /// ([`Settings::enumeration_route_nodes`](crate::Settings::enumeration_route_nodes))
    /// and no walk bound applies (a path or depot tour with targets and no
    /// required inner node): a larger budget would not help.
    pub too_deep: bool,
}

/// How a level of the enumeration ended ([`LevelReport`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum LevelOutcome {
    /// Its bound (or an unmet target no kept node covers) excluded it
    /// before any of its routes was visited.
    Excluded,
    /// Its routes that could beat the best objective were all visited (or
    /// a bound found on the way excluded the rest).
    Completed,
    /// The work budget or a limit stopped it.
    Stopped,
}

/// A level of the enumeration (the routes with a given number of optional
/// nodes) as it ends: what a progress log shows, so that a long
/// enumeration says where its time goes and how its bound rises.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct LevelReport {
    /// The level: its routes' number of optional nodes.
    pub optional_nodes: usize,
    /// How it ended.
    pub outcome: LevelOutcome,
    /// The enumeration's lower bound once the level ended (as
    /// [`Enumeration::bound`]: every route not yet excluded costs at least
    /// this).
    pub bound: f64,
    /// The best objective known then (the incumbent or a better route the
    /// enumeration found).
    pub best: f64,
    /// Seconds the level took, with the sweeps of later levels it ran.
    pub seconds: f64,
    /// Where those seconds went.
    pub phases: LevelPhases,
}

/// Where a level's time went ([`LevelReport::phases`]): the parts of
/// [`LevelReport::seconds`] spent in each phase, and the subgradient
/// iterations of its ascent.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub struct LevelPhases {
    /// Visiting subsets of nodes with the cover branching (and the travel
    /// bounds of the level).
    pub subsets: f64,
    /// The Lagrangian ascent of the level's walk bound
    /// ([`WalkBound::level`]), with its node and pair filters.
    pub ascent: f64,
    /// Subgradient iterations of that ascent.
    pub ascent_iterations: usize,
    /// The runs of the programme that bound the later levels
    /// ([`WalkBound::sweep`]).
    pub later_levels: f64,
    /// Visiting the level's routes as Lagrangian walks
    /// ([`WalkBound::enumerate_walks`]).
    pub walks: f64,
}

/// The largest number of optional nodes a route below `threshold` can
/// have: `cheapest_costs[k]` is the sum of the `k` cheapest optional costs.
fn max_size(fixed_cost: f64, cheapest_costs: &[f64], threshold: f64) -> Option<usize> {
    (0..cheapest_costs.len())
        .take_while(|&size| fixed_cost + cheapest_costs[size] < threshold)
        .last()
}

/// The cheapest edge into `node` from `first` or one of `inner` other than
/// `node` itself: the least the edge entering `node` costs on any order of a
/// route over those nodes (infinite when there is no other node).
fn cheapest_entering(instance: &Instance, node: usize, first: usize, inner: &[usize]) -> f64 {
    std::iter::once(first)
        .chain(inner.iter().copied())
        .filter(|&other| other != node)
        .map(|other| instance.distance(other, node))
        .fold(f64::INFINITY, f64::min)
}

/// The cheapest entering edges of a route's nodes before its last node is
/// added (see [`Walker::entering_edges`]).
struct EnteringEdges {
    /// The nodes an edge may leave: the first node and the inner ones.
    sources: Vec<usize>,
    /// Every node an edge enters (the inner nodes and the last one), with
    /// its cheapest edge from the other sources.
    entered: Vec<(usize, f64)>,
}

impl EnteringEdges {
    /// The travel bound of `close_route` once `node` joins the inner nodes:
    /// each entered node's edge may now come from `node`, and `node` is
    /// entered from one of the sources.
    fn with(&self, node: usize, distance: impl Fn(usize, usize) -> f64) -> f64 {
        let others: f64 = self
            .entered
            .iter()
            .map(|&(entered, cheapest)| cheapest.min(distance(node, entered)))
            .sum();
        let into = self
            .sources
            .iter()
            .map(|&source| distance(source, node))
            .fold(f64::INFINITY, f64::min);
        others + into
    }
}

/// Hop-limited shortest walks from a route's first node and to its last
/// (a path's start and end, a tour's depot twice), for the travel bound of
/// the module docs: `from_first[h][v]` is the shortest walk from the first
/// node to `v` whose inner nodes are at most `h` optional nodes, and
/// `to_last[h][v]` the same towards the last node (the same rows when the
/// two are one node). Rows are added as the levels deepen.
struct HopBounds {
    first: usize,
    last: usize,
    from_first: Vec<Vec<f64>>,
    to_last: Vec<Vec<f64>>,
}

impl HopBounds {
    fn new(instance: &Instance, first: usize, last: usize) -> Self {
        let row = |from: usize| -> Vec<f64> {
            (0..instance.node_count())
                .map(|node| instance.distance(from, node))
                .collect()
        };
        HopBounds {
            first,
            last,
            from_first: vec![row(first)],
            to_last: if first == last {
                Vec::new()
            } else {
                vec![row(last)]
            },
        }
    }

    /// The rows towards the last node.
    fn to_last(&self) -> &[Vec<f64>] {
        if self.first == self.last {
            &self.from_first
        } else {
            &self.to_last
        }
    }

    /// One more hop: `next[v] = min(row[v], min_u row[u] + d(u, v))` over
    /// the optional nodes `u != v`, for both directions. Walks longer than
    /// `cap` are recorded as infinite: no route of this level or a later
    /// one (whose allowance is at most `cap`) can use them, and a bound at
    /// most `cap` is still exact. `spend` is called once per node of a row.
    fn deepen(
        &mut self,
        instance: &Instance,
        optional: &[usize],
        cap: f64,
        mut spend: impl FnMut(),
    ) {
        let capped = |value: f64| if value <= cap { value } else { f64::INFINITY };
        let mut extend = |rows: &mut Vec<Vec<f64>>| {
            let Some(row) = rows.last() else {
                return;
            };
            // The nodes a walk may pass through, shortest first: the scan
            // of a node stops at the first one that cannot improve it.
            let mut vias: Vec<(f64, usize)> = optional
                .iter()
                .filter(|&&via| row[via] <= cap)
                .map(|&via| (row[via], via))
                .collect();
            vias.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut next: Vec<f64> = row.iter().map(|&value| capped(value)).collect();
            for &node in optional {
                let mut best = next[node];
                for &(walk, via) in &vias {
                    if walk >= best {
                        break;
                    }
                    // A pair whose lower bound cannot improve the walk is
                    // not computed (a lazy instance's oracle); the least
                    // is the same.
                    if via == node {
                        continue;
                    }
                    let distance = match instance.known_distance(via, node) {
                        Some(distance) => distance,
                        None if walk + instance.distance_lower_bound(via, node) >= best => {
                            continue;
                        }
                        None => instance.distance(via, node),
                    };
                    best = best.min(walk + distance);
                }
                next[node] = capped(best);
                spend();
            }
            rows.push(next);
        };
        extend(&mut self.from_first);
        if self.first != self.last {
            extend(&mut self.to_last);
        }
    }

    /// The number of rows built: bounds exist for routes of up to that
    /// many optional nodes.
    fn depth(&self) -> usize {
        self.from_first.len()
    }

    /// The least travel of a route with `size >= 1` optional nodes that
    /// visits `node` (needs `depth() >= size`).
    fn through(&self, node: usize, size: usize) -> f64 {
        let to_last = self.to_last();
        (0..size)
            .map(|before| self.from_first[before][node] + to_last[size - 1 - before][node])
            .fold(f64::INFINITY, f64::min)
    }
}

/// Where [`Walker::last_level`] takes the last node of a subset from.
#[derive(Debug, Clone, Copy)]
enum LastNodes {
    /// Any allowed node at a position of the visiting order from `next` on.
    Positions { next: usize },
    /// The first `count` ranked nodes of `target` (its candidates).
    Ranked { target: usize, count: usize },
}

struct Walker<'a> {
    instance: &'a Instance,
    /// Where the current level's time goes (its subsets' part is the rest,
    /// filled in when the level ends).
    phases: LevelPhases,
    /// The level whose walks are being visited
    /// ([`WalkHost::exclude_below`] raises its bound).
    walking: usize,
    /// The optional nodes of the current level (cheapest first): those of
    /// `all_optional` that the level's travel bound keeps.
    optional: Vec<usize>,
    /// Every optional node, cheapest first.
    all_optional: Vec<usize>,
    /// Per node: `(target, normalised coefficient)` of its probability
    /// targets, and the exactly-one targets it belongs to.
    terms: Vec<Vec<(usize, f64)>>,
    clusters: Vec<Vec<usize>>,
    /// Per probability target: prefix sums of its optional coefficients in
    /// decreasing order (`best[t][r]` = the `r` largest).
    best_sums: Vec<Vec<f64>>,
    /// Per target: its optional nodes, by decreasing coefficient for a
    /// probability target (with the coefficient), the members of an
    /// exactly-one target (coefficient 1).
    ranked: Vec<Vec<(usize, f64)>>,
    /// `ranked` over every optional node (`ranked` keeps, per level, the
    /// nodes of `optional`).
    all_ranked: Vec<Vec<(usize, f64)>>,
    /// The hop-limited walks from and to the route's ends, when they bound
    /// the travel (a path or depot tour with no required inner node).
    hops: Option<HopBounds>,
    /// Per node: the least travel of a route of the current level through
    /// it ([`HopBounds::through`]; 0 without `hops`).
    through: Vec<f64>,
    /// The Lagrangian bounds of the levels ([`WalkBound`]), when `hops`
    /// applies and there are targets to relax.
    walk_bound: Option<WalkBound>,
    /// Per level (number of optional nodes): the best lower bound known on
    /// its routes that meet the targets (`-inf` before the level is
    /// prepared).
    level_lower: Vec<f64>,
    /// The work of a level's first walk ([`FIRST_WALK_WORK`]).
    first_walk_work: u64,
    /// Walks offered by the ascent that were not routes (for
    /// [`WALK_REPAIR_INTERVAL`]).
    offers: u64,
    /// Nodes a branch of the cover branching excludes from its subtree
    /// (see [`Walker::walk`]).
    forbidden: Vec<bool>,
    /// The route's fixed ends (a path's start and end, a tour's depot) when
    /// no required node lies between them; `ranked` holds, after the
    /// targets, each end's optional nodes by increasing distance. A better
    /// route leaves the start (or the depot) and enters the end along one
    /// of its edges, so it holds a node within the travel allowance of each
    /// end: a pseudo-target the walk branches on like the others.
    ends: Vec<usize>,
    coverage: Vec<f64>,
    saved: Vec<f64>,
    members: Vec<u32>,
    cheapest_edge: Vec<f64>,
    /// Prefix sums of optional costs in increasing order.
    cheapest_costs: Vec<f64>,
    required_inner: Vec<usize>,
    fixed_cost: f64,
    required_bound: f64,
    required_count: usize,
    threshold: f64,
    best: Option<(Vec<usize>, f64)>,
    selected: Vec<bool>,
    chosen: Vec<usize>,
    subsets: u64,
    routes: u64,
    work_left: u64,
    /// The time, interrupt and memory limits.
    stop: StopCheck,
    /// The exact coverage check of the current complete subset, once made.
    leaf_feasible: Option<bool>,
    /// Scratch: targets the chosen nodes leave short (see `last_level`).
    short: Vec<bool>,
    /// Scratch: the unmet targets of a walk step with their candidate
    /// counts ([`Walker::unmet_targets`]).
    unmet_buffer: Vec<(usize, usize)>,
    /// Per node: the stamp of the last packing that marked it as a
    /// candidate ([`Walker::packing_exceeds`]); `stamp` is the current one.
    marks: Vec<u32>,
    stamp: u32,
    /// Scratch buffers of `close_route`.
    inner_buffer: Vec<usize>,
    sequence_buffer: Vec<usize>,
    used_buffer: Vec<bool>,
}

impl WalkHost for Walker<'_> {
    fn spend(&mut self) -> bool {
        Walker::spend(self);
        !self.out_of_work()
    }

    fn poll(&mut self) -> bool {
        self.stop.poll();
        !self.out_of_work()
    }

    fn exclude_below(&mut self, lower: f64) {
        self.raise_level_lower(self.walking, lower);
    }

    fn take(&mut self, walk: &[usize]) -> Option<f64> {
        let sequence = self.route_of(walk)?;
        self.routes += 1;
        let objective = self.instance.objective_of(&sequence);
        if objective >= self.threshold || self.instance.check_route(&sequence).is_err() {
            return None;
        }
        self.record(sequence, objective)
    }

    fn offer(&mut self, walk: &[usize], weights: &[f64]) -> Option<f64> {
        if let Some(objective) = self.take(walk) {
            return Some(objective);
        }
        self.offers += 1;
        if self.offers % WALK_REPAIR_INTERVAL != 1 {
            return None;
        }
        // Repair: the walk's nodes first, then the nodes of the best
        // Lagrangian weight, greedily, improved by local search.
        let mut priority: Vec<f64> = weights.iter().map(|weight| -weight).collect();
        for &node in walk {
            priority[node] = f64::INFINITY;
        }
        let route = crate::heur::round_relaxation(self.instance, &priority)
            .map(|route| crate::heur::local_search(self.instance, route))?;
        let objective = self.instance.objective_of(&route);
        self.record(route, objective)
    }
}

impl Walker<'_> {
    /// Keeps a legal route of objective `objective` as the best if it beats
    /// the threshold, which it then becomes (returned).
    fn record(&mut self, route: Vec<usize>, objective: f64) -> Option<f64> {
        if objective >= self.threshold {
            return None;
        }
        self.threshold = objective;
        self.best = Some((route, objective));
        Some(objective)
    }

    /// Raises the known lower bound of level `size` to `lower`.
    fn raise_level_lower(&mut self, size: usize, lower: f64) {
        if self.level_lower.len() <= size {
            self.level_lower.resize(size + 1, f64::NEG_INFINITY);
        }
        self.level_lower[size] = self.level_lower[size].max(lower);
    }

    /// The route through the optional nodes `walk` in order, between the
    /// path's ends or from the depot (`None` for a free tour).
    fn route_of(&self, walk: &[usize]) -> Option<Vec<usize>> {
        let (first, last) = match self.instance.route() {
            RouteKind::Path { start, end } => (start, Some(end)),
            RouteKind::DepotTour { depot } => (depot, None),
            RouteKind::FreeTour => return None,
        };
        let mut sequence = Vec::with_capacity(walk.len() + 2);
        sequence.push(first);
        sequence.extend_from_slice(walk);
        sequence.extend(last);
        Some(sequence)
    }

    /// Whether the work budget is spent or a limit was seen.
    fn out_of_work(&self) -> bool {
        self.work_left == 0 || self.stop.reached().is_some()
    }

    /// Spends a unit of work (and looks at the limits every
    /// [`STOP_CHECK_WORK`] units).
    fn spend(&mut self) {
        self.work_left = self.work_left.saturating_sub(1);
        self.stop.poll();
    }

    /// The enumeration's result so far; `level` is the first level
    /// (number of optional nodes) not completed, if any.
    fn result(&self, level: Option<usize>) -> Enumeration {
        self.result_at(level, false)
    }

    /// The least a route of `size` optional nodes costs by the cheapest
    /// costs and the required nodes' entering edges, raised to the level's
    /// Lagrangian bound where one was computed (infinite past the last
    /// level).
    fn level_bound(&self, size: usize) -> f64 {
        if size >= self.cheapest_costs.len() {
            return f64::INFINITY;
        }
        let nodes = self.required_count + size;
        let travel = if nodes >= 2 {
            self.instance.travel_weight() * self.required_bound
        } else {
            0.0
        };
        let cheapest = self.fixed_cost + self.cheapest_costs[size] + travel;
        let lagrangian = self
            .level_lower
            .get(size)
            .copied()
            .unwrap_or(f64::NEG_INFINITY);
        cheapest.max(lagrangian)
    }

    /// [`Walker::result`]; `too_deep` when the level stopped at needs more
    /// route nodes than the enumeration takes. The bound is the least over
    /// the levels not completed: the stopped one and every later one (the
    /// cheapest-cost bound grows with the level, so the next level's
    /// stands for all later ones that were not prepared).
    fn result_at(&self, level: Option<usize>, too_deep: bool) -> Enumeration {
        Enumeration {
            improved: self.best.clone(),
            proven: level.is_none(),
            subsets: self.subsets,
            routes: self.routes,
            stopped: self.stop.reached(),
            bound: level.map_or(self.threshold, |size| self.bound_from(size)),
            too_deep,
        }
    }

    /// The enumeration's bound when level `size` is the first not
    /// completed ([`Walker::result_at`]).
    fn bound_from(&self, size: usize) -> f64 {
        let mut bound = self.threshold;
        let mut later = size + 1;
        while later < self.level_lower.len() && self.level_lower[later].is_finite() {
            bound = bound.min(self.level_bound(later));
            later += 1;
        }
        bound
            .min(self.level_bound(size))
            .min(self.level_bound(later))
    }

    /// Prepares level `size` (subsets of `size` optional nodes): with
    /// [`HopBounds`], the travel bound of every optional node through a
    /// route of that level, and the nodes whose bound leaves some route
    /// below the threshold (`optional`, `ranked`). Returns false when no
    /// route of the level can beat the threshold: an unmet target (or
    /// exactly-one target) none of whose nodes is kept.
    fn prepare_level(&mut self, size: usize, tighten: bool) -> bool {
        // A bound found earlier (a sweep while an earlier level was
        // visited) may already exclude the level.
        if self
            .level_lower
            .get(size)
            .is_some_and(|&lower| lower >= self.threshold)
        {
            return false;
        }
        let Some(mut hops) = self.hops.take() else {
            return true;
        };
        let all_optional = std::mem::take(&mut self.all_optional);
        let allowance = self.travel_allowance(0.0, size);
        while size > 0 && hops.depth() < size && !self.out_of_work() {
            hops.deepen(self.instance, &all_optional, allowance, || self.spend());
        }
        let mut possible = if size == 0 || hops.depth() < size {
            // Level 0 travels the ends' own edge; an unfinished deepening
            // (out of work) leaves the level unbounded, and the walk stops.
            self.through.fill(0.0);
            true
        } else {
            for &node in &all_optional {
                self.through[node] = hops.through(node, size);
            }
            (0..self.best_sums.len()).all(|target| {
                let unmet = if self.best_sums[target].is_empty() {
                    self.members[target] == 0
                } else {
                    self.coverage[target] < NEEDED_COVERAGE
                };
                !unmet
                    || self.all_ranked[target]
                        .iter()
                        .any(|&(node, _)| self.through[node] <= allowance)
            })
        };
        let mut route_bounds = None;
        if tighten && possible && size > 0 && hops.depth() >= size {
            if let Some(mut relaxed) = self.walk_bound.take() {
                // The ascent reads nearly every pair (99.9 % on the RHTP
                // row exports): a lazy instance computes them at once.
                self.instance.complete_distances();
                let threshold = self.threshold;
                let through = &self.through;
                let candidates: Vec<usize> = all_optional
                    .iter()
                    .copied()
                    .filter(|&node| through[node] <= allowance)
                    .collect();
                let started = std::time::Instant::now();
                let found = relaxed.level(self.instance, size, threshold, &candidates, self);
                self.phases.ascent += started.elapsed().as_secs_f64();
                self.phases.ascent_iterations += found.iterations;
                self.raise_level_lower(size, found.lower);
                if found.lower >= self.threshold {
                    possible = false;
                    // The multipliers that exclude this level often
                    // exclude the later ones too, at the cost of one run.
                    let started = std::time::Instant::now();
                    let deepest = max_size(self.fixed_cost, &self.cheapest_costs, self.threshold)
                        .unwrap_or(size);
                    self.sweep_after(&mut relaxed, size, deepest);
                    self.phases.later_levels += started.elapsed().as_secs_f64();
                }
                self.walk_bound = Some(relaxed);
                route_bounds = found.through;
            }
        }
        let through = &self.through;
        let threshold = self.threshold;
        let kept = |node: usize| {
            through[node] <= allowance
                && route_bounds
                    .as_ref()
                    .is_none_or(|bounds: &Vec<f64>| bounds[node] < threshold)
        };
        self.optional.clear();
        self.optional
            .extend(all_optional.iter().copied().filter(|&node| kept(node)));
        for (ranked, all) in self.ranked.iter_mut().zip(&self.all_ranked) {
            ranked.clear();
            ranked.extend(all.iter().copied().filter(|&(node, _)| kept(node)));
        }
        self.all_optional = all_optional;
        self.hops = Some(hops);
        possible
    }

    /// Visits the subsets of level `size`. With walk bounds, the level is
    /// first walked within [`FIRST_WALK_WORK`] units; if that is not enough
    /// it is tightened by its Lagrangian bound ([`WalkBound`]), which may
    /// exclude it or drop nodes, and walked again with the rest of the
    /// budget (the subsets already visited are cheap to visit again).
    fn walk_level(&mut self, size: usize) {
        if self.walk_bound.is_none() || size == 0 {
            self.walk(0, size, 0.0, 0.0);
            return;
        }
        let total = self.work_left;
        let slice = total.min(self.first_walk_work);
        self.work_left = slice;
        self.walk(0, size, 0.0, 0.0);
        let slice_spent = self.work_left == 0;
        self.work_left = total - (slice - self.work_left);
        let prepared = slice_spent && !self.out_of_work() && self.prepare_level(size, true);
        if prepared {
            self.walk_tightened(size);
        }
    }

    /// Visits the routes of level `size`, tightened by
    /// [`Walker::prepare_level`], that may beat the threshold, in the order
    /// of the Lagrangian walks (their bound, exact on the prefix, prunes far
    /// more than the cover branching), below rising windows that raise the
    /// level's bound while they find nothing
    /// ([`WalkBound::enumerate_walks`]). One run of the programme first
    /// bounds the later levels ([`WalkBound::sweep`]). Called only with
    /// walk bounds (both callers check them).
    ///
    /// Short ascents on each later level before the walks, so that a
    /// stopped enumeration's bound covered them better than the sweep, were
    /// tried and dropped: each level's own ascent redid them. On the 30-weed
    /// row they took 2-4 s of 6; on the 50-weed row started from the greedy
    /// route, 43 of 60 s, and without them it is proven in 54 s.
    fn walk_tightened(&mut self, size: usize) {
        let Some(mut relaxed) = self.walk_bound.take() else {
            return;
        };
        // One run of the programme at the level's multipliers bounds every
        // later level, and often excludes most of them at once.
        let deepest =
            max_size(self.fixed_cost, &self.cheapest_costs, self.threshold).unwrap_or(size);
        let started = std::time::Instant::now();
        self.sweep_after(&mut relaxed, size, deepest);
        let walks_started = std::time::Instant::now();
        self.phases.later_levels += (walks_started - started).as_secs_f64();
        let (threshold, lower) = (self.threshold, self.level_bound(size));
        self.walking = size;
        relaxed.enumerate_walks(self.instance, size, threshold, lower, self);
        self.phases.walks += walks_started.elapsed().as_secs_f64();
        self.walk_bound = Some(relaxed);
    }

    /// Raises the bounds of the levels after `size` up to `deepest` by one
    /// [`WalkBound::sweep`] (nothing when there are none, or the host said
    /// stop).
    fn sweep_after(&mut self, relaxed: &mut WalkBound, size: usize, deepest: usize) {
        if deepest <= size {
            return;
        }
        let threshold = self.threshold;
        if let Some(bounds) = relaxed.sweep(self.instance, size + 1..=deepest, threshold, self) {
            for (later, lower) in bounds {
                self.raise_level_lower(later, lower);
            }
        }
    }

    /// Whether `remaining` more nodes could still cover every probability
    /// target: its coverage plus the `remaining` largest coefficients of the
    /// nodes neither chosen nor forbidden. The scan of a target's ranked
    /// nodes stops after [`MAX_SKIPPED_IN_BOUND`] unavailable ones, and the
    /// bound then counts every coefficient of the rest of the prefix (still
    /// an upper bound on what the target can receive).
    fn coverage_possible(&self, remaining: usize) -> bool {
        for (target, sums) in self.best_sums.iter().enumerate() {
            if sums.is_empty() || self.coverage[target] >= NEEDED_COVERAGE {
                continue; // exactly-one target, or met
            }
            let mut reachable = self.coverage[target];
            let mut taken = 0;
            let mut skipped = 0;
            for &(node, coefficient) in &self.ranked[target] {
                if taken == remaining {
                    break;
                }
                if self.selected[node] || self.forbidden[node] {
                    skipped += 1;
                    if skipped <= MAX_SKIPPED_IN_BOUND {
                        continue;
                    }
                }
                reachable += coefficient;
                taken += 1;
            }
            if reachable < NEEDED_COVERAGE {
                return false;
            }
        }
        true
    }

    /// The unmet targets (and ends) of a subset that still needs
    /// `remaining` nodes, each with the number of its ranked nodes that are
    /// candidates, into `unmet` (cleared first). A candidate of a
    /// probability target short of `deficit` has a coefficient of at least
    /// `deficit / remaining` (less the pruning slack): `remaining` nodes
    /// that all fall below it cannot make the deficit up, so every feasible
    /// completion holds a candidate. Every member of an empty exactly-one
    /// target is a candidate, and every node within the travel allowance of
    /// an end no chosen node is near.
    fn unmet_targets(&self, remaining: usize, chosen_cost: f64, unmet: &mut Vec<(usize, usize)>) {
        unmet.clear();
        let allowance = self.travel_allowance(chosen_cost, remaining);
        for target in 0..self.ranked.len() {
            let count = if target >= self.best_sums.len() {
                // An end's pseudo-target: met by a chosen node near it.
                let end = self.ends[target - self.best_sums.len()];
                if self.near_chosen(end, allowance) {
                    continue;
                }
                self.ranked[target].partition_point(|&(_, distance)| distance <= allowance)
            } else if self.best_sums[target].is_empty() {
                if self.members[target] > 0 {
                    continue;
                }
                self.ranked[target].len()
            } else {
                let deficit = NEEDED_COVERAGE - self.coverage[target];
                if deficit <= 0.0 {
                    continue;
                }
                let least = (deficit - PRUNING_SLACK) / remaining as f64;
                self.ranked[target].partition_point(|&(_, coefficient)| coefficient >= least)
            };
            unmet.push((target, count));
        }
    }

    /// The target to branch on among `unmet` ([`Walker::unmet_targets`]):
    /// the first with the fewest candidates. `None` when every target is
    /// met.
    fn branching_target(unmet: &[(usize, usize)]) -> Option<(usize, usize)> {
        let mut best: Option<(usize, usize)> = None;
        for &(target, count) in unmet {
            if best.is_none_or(|(_, fewest)| count < fewest) {
                best = Some((target, count));
            }
        }
        best
    }

    /// Whether the unmet targets need more than `remaining` nodes: every
    /// feasible completion holds a candidate of each of them
    /// ([`Walker::unmet_targets`]), so targets whose available candidates
    /// (neither chosen nor forbidden) are pairwise disjoint need one node
    /// each, and a target with none cannot be met. The packing is greedy,
    /// fewest candidates first (sorts `unmet`).
    fn packing_exceeds(&mut self, unmet: &mut [(usize, usize)], remaining: usize) -> bool {
        unmet.sort_by_key(|&(target, count)| (count, target));
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.marks.fill(0);
            self.stamp = 1;
        }
        let mut packed = 0;
        for &(target, count) in unmet.iter() {
            let mut available = 0;
            let mut overlaps = false;
            for &(node, _) in &self.ranked[target][..count] {
                if self.selected[node] || self.forbidden[node] {
                    continue;
                }
                available += 1;
                if self.marks[node] == self.stamp {
                    overlaps = true;
                    break;
                }
            }
            if available == 0 {
                return true;
            }
            if overlaps {
                continue;
            }
            for &(node, _) in &self.ranked[target][..count] {
                if !self.selected[node] && !self.forbidden[node] {
                    self.marks[node] = self.stamp;
                }
            }
            packed += 1;
            if packed > remaining {
                return true;
            }
        }
        false
    }

    /// The most a better route can travel with the chosen nodes and
    /// `remaining` more: what the threshold leaves after the fixed, chosen
    /// and cheapest remaining costs, over the travel weight (raised by the
    /// pruning slack; infinite for a weight of 0).
    fn travel_allowance(&self, chosen_cost: f64, remaining: usize) -> f64 {
        let weight = self.instance.travel_weight();
        if weight <= 0.0 {
            return f64::INFINITY;
        }
        let left = self.threshold - self.fixed_cost - chosen_cost - self.cheapest_costs[remaining];
        (left / weight).max(0.0) * (1.0 + PRUNING_SLACK)
    }

    /// Whether a chosen node lies within `allowance` of the end `end`.
    fn near_chosen(&self, end: usize, allowance: f64) -> bool {
        self.chosen
            .iter()
            .any(|&node| self.instance.distance(end, node) <= allowance)
    }

    /// The largest travel bound of the chosen nodes (see `through`).
    fn chosen_through(&self) -> f64 {
        self.chosen
            .iter()
            .map(|&node| self.through[node])
            .fold(0.0, f64::max)
    }

    fn lower_bound(&self, chosen_cost: f64, chosen_edges: f64, remaining: usize) -> f64 {
        let nodes = self.required_count + self.chosen.len() + remaining;
        let travel = if nodes >= 2 {
            (self.required_bound + chosen_edges).max(self.chosen_through())
        } else {
            0.0
        };
        self.fixed_cost
            + chosen_cost
            + self.cheapest_costs[remaining]
            + self.instance.travel_weight() * travel
    }

    /// Visits the subsets of `size` optional nodes that extend `chosen`
    /// with nodes neither chosen nor forbidden.
    ///
    /// While a target is unmet, the walk branches on it (a set-cover
    /// branching): the `i`-th branch adds its `i`-th candidate (see
    /// [`Walker::branching_target`]) and forbids the candidates before it,
    /// so every completion that holds a candidate is visited exactly once,
    /// under its first candidate, and a completion without one cannot be
    /// feasible. Once every target is met, the remaining nodes are any
    /// allowed ones, taken in increasing position from `next` on.
    fn walk(&mut self, next: usize, size: usize, chosen_cost: f64, chosen_edges: f64) {
        if self.out_of_work() {
            return;
        }
        self.spend();
        let remaining = size - self.chosen.len();
        if self.lower_bound(chosen_cost, chosen_edges, remaining) >= self.threshold
            || !self.coverage_possible(remaining)
        {
            return;
        }
        if remaining == 0 {
            // The coverage test above passed with nothing left to add; the
            // exact check runs only if one of this subset's routes would
            // become the best (see `order`).
            self.subsets += 1;
            self.leaf_feasible = None;
            self.close_route();
            return;
        }
        let mut unmet = std::mem::take(&mut self.unmet_buffer);
        self.unmet_targets(remaining, chosen_cost, &mut unmet);
        let branching = Self::branching_target(&unmet);
        let exceeds = remaining >= 2 && self.packing_exceeds(&mut unmet, remaining);
        self.unmet_buffer = unmet;
        if exceeds {
            return;
        }
        if remaining == 1 {
            // The last node: one of the branching target's candidates if a
            // target is unmet, else any allowed node from `next` on.
            let source = match branching {
                Some((target, count)) => LastNodes::Ranked { target, count },
                None => LastNodes::Positions { next },
            };
            self.last_level(source, chosen_cost, chosen_edges);
            return;
        }
        if let Some((target, count)) = branching {
            self.branch_on(target, count, size, chosen_cost, chosen_edges);
            return;
        }
        // The level's travel bound may leave fewer nodes than are missing.
        let Some(last_start) = self.optional.len().checked_sub(remaining) else {
            return;
        };
        for position in next..=last_start {
            let node = self.optional[position];
            if self.forbidden[node]
                || self.selected[node]
                || self.clusters[node]
                    .iter()
                    .any(|&target| self.members[target] >= 1)
            {
                continue;
            }
            self.add(node);
            let cost = self.instance.nodes()[node].cost;
            self.walk(
                position + 1,
                size,
                chosen_cost + cost,
                chosen_edges + self.cheapest_edge[node],
            );
            self.remove(node);
            if self.out_of_work() {
                return;
            }
        }
    }

    /// The branches of [`Walker::walk`] on `target`, whose first `count`
    /// ranked nodes are its candidates.
    fn branch_on(
        &mut self,
        target: usize,
        count: usize,
        size: usize,
        chosen_cost: f64,
        chosen_edges: f64,
    ) {
        let mut excluded = Vec::new();
        for index in 0..count {
            let node = self.ranked[target][index].0;
            if self.selected[node]
                || self.forbidden[node]
                || self.clusters[node]
                    .iter()
                    .any(|&cluster| self.members[cluster] >= 1)
            {
                continue;
            }
            self.add(node);
            let cost = self.instance.nodes()[node].cost;
            self.walk(
                0,
                size,
                chosen_cost + cost,
                chosen_edges + self.cheapest_edge[node],
            );
            self.remove(node);
            self.forbidden[node] = true;
            excluded.push(node);
            if self.out_of_work() {
                break;
            }
        }
        for node in excluded {
            self.forbidden[node] = false;
        }
    }

    /// The last node of a subset, among the nodes of `source`: the same
    /// tests as [`Walker::walk`] with `remaining = 0`, made per candidate
    /// without recursing (the cost test first, before any coverage is
    /// added). A candidate must on its own complete every target the chosen
    /// nodes leave short.
    fn last_level(&mut self, source: LastNodes, chosen_cost: f64, chosen_edges: f64) {
        let target_count = self.best_sums.len();
        let mut short = std::mem::take(&mut self.short);
        short.clear();
        short.resize(target_count, false);
        let mut short_count = 0;
        let mut empty_clusters = 0;
        for (target, is_short) in short.iter_mut().enumerate() {
            if self.best_sums[target].is_empty() {
                if self.members[target] == 0 {
                    *is_short = true;
                    empty_clusters += 1;
                }
            } else if self.coverage[target] < NEEDED_COVERAGE {
                *is_short = true;
                short_count += 1;
            }
        }
        let nodes = self.required_count + self.chosen.len() + 1;
        let count = match source {
            LastNodes::Positions { next } => self.optional.len().saturating_sub(next),
            LastNodes::Ranked { count, .. } => count,
        };
        let entering = self.entering_edges();
        let chosen_through = self.chosen_through();
        // The ends no chosen node is near: the last node must be.
        let allowance = self.travel_allowance(chosen_cost, 1);
        let far_ends: Vec<usize> = self
            .ends
            .iter()
            .copied()
            .filter(|&end| !self.near_chosen(end, allowance))
            .collect();
        for index in 0..count {
            if self.out_of_work() {
                break;
            }
            self.spend();
            let node = match source {
                LastNodes::Positions { next } => self.optional[next + index],
                LastNodes::Ranked { target, .. } => self.ranked[target][index].0,
            };
            if self.forbidden[node] || self.selected[node] {
                continue;
            }
            let cost = self.instance.nodes()[node].cost;
            let travel = if nodes >= 2 {
                (self.required_bound + chosen_edges + self.cheapest_edge[node])
                    .max(chosen_through)
                    .max(self.through[node])
            } else {
                0.0
            };
            if self.fixed_cost + chosen_cost + cost + self.instance.travel_weight() * travel
                >= self.threshold
            {
                continue;
            }
            let mut completed = 0;
            for &(target, coefficient) in &self.terms[node] {
                if short[target] && self.coverage[target] + coefficient >= NEEDED_COVERAGE {
                    completed += 1;
                }
            }
            if completed < short_count {
                continue;
            }
            let mut joined = 0;
            let mut conflict = false;
            for &target in &self.clusters[node] {
                if self.members[target] >= 1 {
                    conflict = true;
                } else if short[target] {
                    joined += 1;
                }
            }
            if conflict || joined < empty_clusters {
                continue;
            }
            if far_ends
                .iter()
                .any(|&end| self.instance.distance(end, node) > allowance)
            {
                continue;
            }
            if let Some(entering) = &entering {
                // The bound `close_route` would test first, made without
                // adding the node.
                let travel = entering.with(node, |from, to| self.instance.distance(from, to));
                if self.fixed_cost + chosen_cost + cost + self.instance.travel_weight() * travel
                    >= self.threshold
                {
                    self.subsets += 1;
                    continue;
                }
            }
            self.add(node);
            self.subsets += 1;
            self.leaf_feasible = None;
            self.close_route();
            self.remove(node);
        }
        self.short = short;
    }

    /// For a route with a fixed first node (a path's start, a tour's
    /// depot): the cheapest edge entering each node of the route so far from
    /// another of its nodes, as [`Walker::close_route`] bounds the travel of
    /// every order; `None` for a free tour.
    fn entering_edges(&self) -> Option<EnteringEdges> {
        let (first, last) = match self.instance.route() {
            RouteKind::Path { start, end } => (start, end),
            RouteKind::DepotTour { depot } => (depot, depot),
            RouteKind::FreeTour => return None,
        };
        let mut sources = Vec::with_capacity(1 + self.required_inner.len() + self.chosen.len());
        sources.push(first);
        sources.extend_from_slice(&self.required_inner);
        sources.extend_from_slice(&self.chosen);
        let entered: Vec<(usize, f64)> = sources[1..]
            .iter()
            .chain(std::iter::once(&last))
            .map(|&node| {
                (
                    node,
                    cheapest_entering(self.instance, node, first, &sources[1..]),
                )
            })
            .collect();
        Some(EnteringEdges { sources, entered })
    }

    fn add(&mut self, node: usize) {
        self.selected[node] = true;
        self.chosen.push(node);
        for &(target, coefficient) in &self.terms[node] {
            self.saved.push(self.coverage[target]);
            self.coverage[target] += coefficient;
        }
        for &target in &self.clusters[node] {
            self.members[target] += 1;
        }
    }

    /// Undoes [`Walker::add`] exactly (the saved sums are restored, so no
    /// floating-point drift accumulates).
    fn remove(&mut self, node: usize) {
        self.selected[node] = false;
        self.chosen.pop();
        for index in (0..self.terms[node].len()).rev() {
            let target = self.terms[node][index].0;
            self.coverage[target] = self.saved.pop().unwrap_or(0.0);
        }
        for &target in &self.clusters[node] {
            self.members[target] -= 1;
        }
    }

    fn base_coverage(&self, target: usize) -> f64 {
        self.instance
            .coverage_terms(target)
            .iter()
            .filter(|&&(node, _)| self.selected[node])
            .map(|&(_, coefficient)| coefficient)
            .sum()
    }

    /// The best order of the required and chosen nodes, if better than the
    /// threshold.
    fn close_route(&mut self) {
        // Route nodes in order: first the fixed first node (path start,
        // depot, or the smallest node of a free tour), then the nodes to
        // order, then the path's end. Buffers are reused: this runs for
        // every complete subset.
        let mut inner = std::mem::take(&mut self.inner_buffer);
        inner.clear();
        inner.extend_from_slice(&self.required_inner);
        inner.extend_from_slice(&self.chosen);
        let (first, suffix) = match self.instance.route() {
            RouteKind::Path { start, end } => (start, Some(end)),
            RouteKind::DepotTour { depot } => (depot, None),
            RouteKind::FreeTour => {
                if inner.is_empty() {
                    self.inner_buffer = inner;
                    return;
                }
                let smallest = (0..inner.len())
                    .min_by_key(|&index| inner[index])
                    .unwrap_or(0);
                (inner.swap_remove(smallest), None)
            }
        };
        let nodes = self.instance.nodes();
        let node_cost: f64 = nodes[first].cost
            + inner.iter().map(|&node| nodes[node].cost).sum::<f64>()
            + suffix.map_or(0.0, |end| nodes[end].cost);
        // Every route node but the path's start has a predecessor among the
        // route's own nodes other than the path's end (for a tour of three
        // or more nodes, cyclically; two nodes travel their edge twice), so
        // the cheapest such edge per node bounds the travel of every order.
        let route_size = 1 + inner.len() + usize::from(suffix.is_some());
        if route_size >= 2 {
            let cheapest_from = |node: usize| cheapest_entering(self.instance, node, first, &inner);
            let mut travel: f64 = inner.iter().map(|&node| cheapest_from(node)).sum();
            travel += cheapest_from(suffix.unwrap_or(first));
            if travel.is_finite()
                && node_cost + self.instance.travel_weight() * travel >= self.threshold
            {
                self.inner_buffer = inner;
                return;
            }
        }
        let mut sequence = std::mem::take(&mut self.sequence_buffer);
        sequence.clear();
        sequence.push(first);
        let mut used = std::mem::take(&mut self.used_buffer);
        used.clear();
        used.resize(inner.len(), false);
        self.order(&mut sequence, &inner, &mut used, suffix, node_cost, 0.0);
        self.inner_buffer = inner;
        self.sequence_buffer = sequence;
        self.used_buffer = used;
    }

    fn order(
        &mut self,
        sequence: &mut Vec<usize>,
        inner: &[usize],
        used: &mut [bool],
        suffix: Option<usize>,
        node_cost: f64,
        open_travel: f64,
    ) {
        // Up to 9! orders per subset: a limit must be able to stop them too.
        if self.stop.reached().is_some() {
            return;
        }
        if sequence.len() == inner.len() + 1 {
            if let Some(end) = suffix {
                sequence.push(end);
            }
            self.routes += 1;
            self.spend();
            let objective = self.instance.objective_of(sequence);
            if objective < self.threshold {
                let selected = &self.selected;
                let feasible = *self
                    .leaf_feasible
                    .get_or_insert_with(|| self.instance.selection_feasible(selected));
                if feasible {
                    self.threshold = objective;
                    self.best = Some((sequence.clone(), objective));
                }
            }
            if suffix.is_some() {
                sequence.pop();
            }
            return;
        }
        // Partial cost: every node's cost plus the travel of the open part
        // never exceeds the closed route's objective (distances are
        // non-negative), so it prunes orders safely.
        if node_cost + self.instance.travel_weight() * open_travel >= self.threshold {
            return;
        }
        let last = sequence[sequence.len() - 1];
        for index in 0..inner.len() {
            if used[index] {
                continue;
            }
            used[index] = true;
            let step = self.instance.distance(last, inner[index]);
            sequence.push(inner[index]);
            self.order(sequence, inner, used, suffix, node_cost, open_travel + step);
            sequence.pop();
            used[index] = false;
        }
    }
}

/// Enumerates, level by level, every route that could beat an incumbent of
/// objective `incumbent` by more than `tolerance`, within `budget` units of
/// work (one per search-tree node and per route costed); no other limit
/// applies (see [`enumerate_routes_until`]).
///
/// Returns `None` when the enumeration does not apply (no bound on the
/// number of optional nodes below [`MAX_ENUMERATED_ROUTE_NODES`]). With
/// `proven` set, the better of the incumbent and `improved` is optimal up to
/// `tolerance`.
pub fn enumerate_routes(
    instance: &Instance,
    incumbent: f64,
    tolerance: f64,
    budget: u64,
) -> Option<Enumeration> {
    enumerate_routes_until(instance, incumbent, tolerance, budget, StopCheck::never())
}

/// [`enumerate_routes_within`] with the default largest route,
/// [`MAX_ENUMERATED_ROUTE_NODES`] nodes.
pub fn enumerate_routes_until(
    instance: &Instance,
    incumbent: f64,
    tolerance: f64,
    budget: u64,
    stop: StopCheck,
) -> Option<Enumeration> {
    enumerate_routes_within(
        instance,
        incumbent,
        tolerance,
        budget,
        MAX_ENUMERATED_ROUTE_NODES,
        stop,
    )
}

/// [`enumerate_routes`] that also stops when a limit of `stop` is reached
/// (looked at every [`STOP_CHECK_WORK`] units of work and at each level;
/// [`Enumeration::stopped`] then names it, and the result is no proof), on
/// subsets of routes of at most `max_route_nodes` nodes (clamped to
/// [`ROUTE_NODES_CEILING`]): `None` when a better route may have more and
/// no walk bound applies, and a result without proof
/// ([`Enumeration::too_deep`]) when a level would exceed it without one.
/// With walk bounds, the longer levels are excluded by their Lagrangian
/// bound or visited as walks ([`WalkBound::enumerate_walks`]), whatever
/// their length.
pub fn enumerate_routes_within(
    instance: &Instance,
    incumbent: f64,
    tolerance: f64,
    budget: u64,
    max_route_nodes: usize,
    stop: StopCheck,
) -> Option<Enumeration> {
    enumerate_routes_reporting(
        instance,
        incumbent,
        tolerance,
        budget,
        max_route_nodes,
        stop,
        &mut |_| {},
    )
}

/// [`enumerate_routes_within`] that calls `report` as each level ends
/// ([`LevelReport`]), in order.
pub fn enumerate_routes_reporting(
    instance: &Instance,
    incumbent: f64,
    tolerance: f64,
    budget: u64,
    max_route_nodes: usize,
    stop: StopCheck,
    report: &mut dyn FnMut(&LevelReport),
) -> Option<Enumeration> {
    let work = Work {
        budget,
        max_route_nodes,
        first_walk_work: FIRST_WALK_WORK,
    };
    enumerate_with(instance, incumbent, tolerance, work, stop, report)
}

/// The work an enumeration may do ([`enumerate_with`]).
struct Work {
    budget: u64,
    max_route_nodes: usize,
    /// Work of a level's first walk before its Lagrangian bound (the
    /// tests set it to 0, so that every level is tightened).
    first_walk_work: u64,
}

/// [`enumerate_routes_reporting`] with the work of a level's first walk
/// before its Lagrangian bound as a parameter ([`Work`]).
fn enumerate_with(
    instance: &Instance,
    incumbent: f64,
    tolerance: f64,
    work: Work,
    stop: StopCheck,
    report: &mut dyn FnMut(&LevelReport),
) -> Option<Enumeration> {
    let Work {
        budget,
        max_route_nodes,
        first_walk_work,
    } = work;
    let max_route_nodes = max_route_nodes.min(ROUTE_NODES_CEILING);
    if !incumbent.is_finite() || budget == 0 {
        return None;
    }
    let count = instance.node_count();
    let required: Vec<usize> = (0..count)
        .filter(|&node| instance.is_required(node))
        .collect();
    let fixed_cost: f64 = required
        .iter()
        .map(|&node| instance.nodes()[node].cost)
        .sum();
    let mut optional: Vec<usize> = (0..count)
        .filter(|&node| !instance.is_required(node))
        .collect();
    let mut costs: Vec<f64> = optional
        .iter()
        .map(|&node| instance.nodes()[node].cost)
        .collect();
    costs.sort_by(f64::total_cmp);
    let mut cheapest_costs = vec![0.0];
    for &cost in &costs {
        cheapest_costs.push(cheapest_costs[cheapest_costs.len() - 1] + cost);
    }
    let cutoff = incumbent - tolerance;
    let Some(first_limit) = max_size(fixed_cost, &cheapest_costs, cutoff) else {
        // The required nodes alone cost the incumbent: nothing can beat it.
        return Some(Enumeration {
            improved: None,
            proven: true,
            subsets: 0,
            routes: 0,
            stopped: None,
            bound: cutoff,
            too_deep: false,
        });
    };
    let ends: Vec<usize> = match instance.route() {
        RouteKind::Path { start, end } => vec![start, end],
        RouteKind::DepotTour { depot } => vec![depot],
        RouteKind::FreeTour => Vec::new(),
    };
    let required_inner: Vec<usize> = required
        .iter()
        .copied()
        .filter(|node| !ends.contains(node))
        .collect();
    // The walk bounds (and the hop bounds) need fixed ends and no required
    // node between them. Without them no level can be excluded but by
    // enumerating it, so an incumbent that leaves routes longer than the
    // enumeration takes makes it inapplicable.
    let walk_bounds_apply =
        !ends.is_empty() && required_inner.is_empty() && !instance.targets().is_empty();
    if required.len() + first_limit > max_route_nodes && !walk_bounds_apply {
        return None;
    }

    let cheapest_edge: Vec<f64> = (0..count)
        .map(|node| instance.least_distance_from(node))
        .collect();
    // Every route node but the first is entered by its own edge; the ends of
    // a path and the depot count through their own cheapest edge where they
    // are entered (the end of a path, the depot closing a tour).
    let required_bound: f64 = required_inner
        .iter()
        .map(|&node| cheapest_edge[node])
        .sum::<f64>()
        + match instance.route() {
            RouteKind::Path { end, .. } => cheapest_edge[end],
            RouteKind::DepotTour { depot } => cheapest_edge[depot],
            RouteKind::FreeTour => 0.0,
        };
    let free_tour = matches!(instance.route(), RouteKind::FreeTour);

    let mut terms: Vec<Vec<(usize, f64)>> = vec![Vec::new(); count];
    let mut clusters: Vec<Vec<usize>> = vec![Vec::new(); count];
    let mut best_sums: Vec<Vec<f64>> = Vec::with_capacity(instance.targets().len());
    let mut ranked: Vec<Vec<(usize, f64)>> = Vec::with_capacity(instance.targets().len());
    for (target, entry) in instance.targets().iter().enumerate() {
        let mut optional_terms: Vec<(usize, f64)> = Vec::new();
        match entry.demand {
            Demand::ExactlyOne => {
                for &(node, _) in instance.coverage_terms(target) {
                    clusters[node].push(target);
                    if !instance.is_required(node) {
                        optional_terms.push((node, 1.0));
                    }
                }
                best_sums.push(Vec::new());
            }
            Demand::Probability(_) => {
                for &(node, coefficient) in instance.coverage_terms(target) {
                    terms[node].push((target, coefficient));
                    if !instance.is_required(node) {
                        optional_terms.push((node, coefficient));
                    }
                }
                optional_terms.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
                let mut sums = vec![0.0];
                for &(_, coefficient) in &optional_terms {
                    sums.push(sums[sums.len() - 1] + coefficient);
                }
                best_sums.push(sums);
            }
        }
        ranked.push(optional_terms);
    }
    let ends: Vec<usize> = if required_inner.is_empty() {
        match instance.route() {
            RouteKind::Path { start, end } => vec![start, end],
            RouteKind::DepotTour { depot } => vec![depot],
            RouteKind::FreeTour => Vec::new(),
        }
    } else {
        Vec::new()
    };
    for &end in &ends {
        let mut by_distance: Vec<(usize, f64)> = optional
            .iter()
            .map(|&node| (node, instance.distance(end, node)))
            .collect();
        by_distance.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        ranked.push(by_distance);
    }
    // Visit cheap nodes first, so that good routes are found early.
    optional.sort_by(|&a, &b| {
        instance.nodes()[a]
            .cost
            .total_cmp(&instance.nodes()[b].cost)
            .then(a.cmp(&b))
    });
    let mut selected = vec![false; count];
    let mut members = vec![0u32; instance.targets().len()];
    for &node in &required {
        selected[node] = true;
        for &target in &clusters[node] {
            members[target] += 1;
        }
    }
    let hops = match instance.route() {
        RouteKind::Path { start, end } if !ends.is_empty() => {
            Some(HopBounds::new(instance, start, end))
        }
        RouteKind::DepotTour { depot } if !ends.is_empty() => {
            Some(HopBounds::new(instance, depot, depot))
        }
        _ => None,
    };
    let mut walker = Walker {
        instance,
        phases: LevelPhases::default(),
        walking: 0,
        all_optional: optional.clone(),
        optional,
        terms,
        clusters,
        best_sums,
        all_ranked: ranked.clone(),
        ranked,
        hops,
        through: vec![0.0; count],
        walk_bound: None,
        level_lower: Vec::new(),
        offers: 0,
        first_walk_work,
        forbidden: vec![false; count],
        ends,
        coverage: vec![0.0; instance.targets().len()],
        saved: Vec::new(),
        members,
        cheapest_edge,
        cheapest_costs,
        required_inner,
        fixed_cost,
        required_bound: if free_tour { 0.0 } else { required_bound },
        required_count: required.len(),
        threshold: cutoff,
        best: None,
        selected,
        chosen: Vec::new(),
        subsets: 0,
        routes: 0,
        work_left: budget,
        stop: stop.with_interval(STOP_CHECK_WORK),
        leaf_feasible: None,
        short: Vec::new(),
        unmet_buffer: Vec::new(),
        marks: vec![0; count],
        stamp: 0,
        inner_buffer: Vec::new(),
        sequence_buffer: Vec::new(),
        used_buffer: Vec::new(),
    };
    for target in 0..instance.targets().len() {
        walker.coverage[target] = walker.base_coverage(target);
    }
    if let Some(hops) = &walker.hops {
        let needs: Vec<(usize, f64)> = (0..instance.targets().len())
            .filter_map(|target| {
                if walker.best_sums[target].is_empty() {
                    (walker.members[target] == 0).then_some((target, 1.0))
                } else {
                    let need = NEEDED_COVERAGE - walker.coverage[target];
                    (need > 0.0).then_some((target, need.min(1.0)))
                }
            })
            .collect();
        if !needs.is_empty() {
            walker.walk_bound = Some(WalkBound::new(
                instance,
                hops.first,
                hops.last,
                &walker.all_optional,
                fixed_cost,
                &needs,
            ));
        }
    }
    let mut size = 0;
    while let Some(limit) = max_size(fixed_cost, &walker.cheapest_costs, walker.threshold) {
        if size > limit || size > walker.all_optional.len() {
            break;
        }
        // Too long to enumerate by subsets: only the walk bounds, which
        // exclude the level or visit its better routes as walks, let the
        // enumeration go on.
        let too_long = walker.required_count + size > max_route_nodes;
        if too_long && walker.walk_bound.is_none() {
            return Some(walker.result_at(Some(size), !walker.out_of_work()));
        }
        if !too_long && walker.stop.check().is_some() {
            return Some(walker.result(Some(size)));
        }
        let started = std::time::Instant::now();
        walker.phases = LevelPhases::default();
        let visited = walker.prepare_level(size, too_long);
        if visited && too_long {
            walker.walk_tightened(size);
        } else if visited {
            walker.walk_level(size);
        }
        let stopped = walker.out_of_work();
        let seconds = started.elapsed().as_secs_f64();
        let mut phases = walker.phases;
        phases.subsets = (seconds - phases.ascent - phases.later_levels - phases.walks).max(0.0);
        report(&LevelReport {
            optional_nodes: size,
            outcome: match (stopped, visited) {
                (true, _) => LevelOutcome::Stopped,
                (false, true) => LevelOutcome::Completed,
                (false, false) => LevelOutcome::Excluded,
            },
            bound: walker.bound_from(if stopped { size } else { size + 1 }),
            best: walker.threshold,
            seconds,
            phases,
        });
        if stopped {
            return Some(walker.result(Some(size)));
        }
        size += 1;
    }
    Some(walker.result(None))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::exact::{solve_exact, ExactLimits};
    use crate::generate::random_instance;

    /// Over many random instances of every kind, a completed enumeration
    /// from an incumbent above the optimum ends at the optimum; the test
    /// also checks that proofs actually happen (it is not vacuous).
    #[test]
    fn proofs_agree_with_the_reference_and_happen() {
        let mut proofs = 0;
        let mut improvements = 0;
        for seed in 0..1500u64 {
            let count = 1 + (seed % 10) as usize;
            let kind = (seed % 3) as u8;
            let instance = random_instance(count, kind, seed);
            let reference = solve_exact(&instance, &ExactLimits::default()).unwrap();
            let Some(optimum) = reference.objective else {
                continue;
            };
            let incumbent = optimum + (seed % 7) as f64 * 2.5 + 0.5;
            let Some(found) = enumerate_routes(&instance, incumbent, 1e-9, 5_000_000) else {
                continue;
            };
            if let Some((route, objective)) = &found.improved {
                assert!(instance.check_route(route).is_ok());
                assert!(*objective >= optimum - 1e-9);
                improvements += 1;
            }
            if found.proven {
                proofs += 1;
                let best = found.improved.as_ref().map_or(incumbent, |entry| entry.1);
                assert!(
                    (best - optimum).abs() <= 1e-6,
                    "seed {seed}: proved {best}, optimum {optimum}"
                );
            }
        }
        assert!(proofs > 300, "only {proofs} proofs");
        assert!(improvements > 300, "only {improvements} improvements");
    }

    /// With every level tightened by its Lagrangian bound before it is
    /// walked (and levels too long to enumerate excluded by it), proofs
    /// are still the reference optimum, routes found are legal, and the
    /// bound never exceeds the optimum; on paths and depot tours with no
    /// required inner node, where the walk bounds apply (not vacuous).
    #[test]
    fn tightened_levels_agree_with_the_reference() {
        let mut applicable = 0;
        let mut proofs = 0;
        for seed in 0..3000u64 {
            let count = 3 + (seed % 7) as usize;
            let instance = random_instance(count, (seed % 2) as u8, seed);
            let ends: Vec<usize> = match instance.route() {
                RouteKind::Path { start, end } => vec![start, end],
                RouteKind::DepotTour { depot } => vec![depot],
                RouteKind::FreeTour => continue,
            };
            let inner_required =
                (0..count).any(|node| instance.is_required(node) && !ends.contains(&node));
            if inner_required || instance.targets().is_empty() {
                continue;
            }
            let reference = solve_exact(&instance, &ExactLimits::default()).unwrap();
            let Some(optimum) = reference.objective else {
                continue;
            };
            applicable += 1;
            let incumbent = optimum + (seed % 5) as f64 * 3.0 + 0.5;
            let limit = if seed % 3 == 0 {
                3
            } else {
                MAX_ENUMERATED_ROUTE_NODES
            };
            let Some(found) = enumerate_with(
                &instance,
                incumbent,
                1e-9,
                Work {
                    // Some enumerations stop, and report the bounds of
                    // their walk windows and sweeps.
                    budget: if seed % 4 == 3 { 3_000 } else { 5_000_000 },
                    max_route_nodes: limit,
                    first_walk_work: 0,
                },
                StopCheck::never(),
                &mut |_| {},
            ) else {
                continue;
            };
            let best = found.improved.as_ref().map_or(incumbent, |entry| entry.1);
            if let Some((route, objective)) = &found.improved {
                assert_eq!(instance.check_route(route), Ok(()), "seed {seed}");
                assert!(*objective >= optimum - 1e-9, "seed {seed}");
            }
            assert!(
                found.bound <= optimum + 1e-6,
                "seed {seed}: bound {} above the optimum {optimum}",
                found.bound
            );
            if found.proven {
                proofs += 1;
                assert!(
                    (best - optimum).abs() <= 1e-6,
                    "seed {seed}: proved {best}, optimum {optimum}"
                );
            }
        }
        assert!(applicable > 300, "only {applicable} applicable instances");
        assert!(
            proofs > applicable / 2,
            "only {proofs} proofs of {applicable}"
        );
    }

    /// A route-node limit is honoured: a proof under the limit is the
    /// reference optimum, every route found is legal and better than the
    /// incumbent (the Lagrangian ascent's repaired walks may be longer than
    /// the limit: it bounds what is enumerated, not what is found), and the
    /// limit actually withholds proofs that the default gives (not
    /// vacuous).
    #[test]
    fn the_route_node_limit_is_honoured() {
        let mut withheld = 0;
        for seed in 0..600u64 {
            let instance = random_instance(3 + (seed % 6) as usize, (seed % 3) as u8, seed);
            let reference = solve_exact(&instance, &ExactLimits::default()).unwrap();
            let Some(optimum) = reference.objective else {
                continue;
            };
            let incumbent = optimum + 5.0;
            let limit = 3;
            let limited = enumerate_routes_within(
                &instance,
                incumbent,
                1e-9,
                5_000_000,
                limit,
                StopCheck::never(),
            );
            let full = enumerate_routes(&instance, incumbent, 1e-9, 5_000_000);
            if let Some(found) = &limited {
                if let Some((route, objective)) = &found.improved {
                    assert_eq!(
                        instance.check_route(route),
                        Ok(()),
                        "seed {seed}: {route:?}"
                    );
                    assert!(*objective < incumbent, "seed {seed}");
                    assert!(
                        (instance.objective_of(route) - objective).abs() <= 1e-9,
                        "seed {seed}"
                    );
                }
                if found.proven {
                    let best = found.improved.as_ref().map_or(incumbent, |entry| entry.1);
                    assert!((best - optimum).abs() <= 1e-6, "seed {seed}");
                }
            }
            let limited_proof = limited.is_some_and(|found| found.proven);
            if full.is_some_and(|found| found.proven) && !limited_proof {
                withheld += 1;
            }
        }
        assert!(withheld > 20, "the limit withheld only {withheld} proofs");
    }

    /// The setting is validated against [`ROUTE_NODES_CEILING`].
    #[test]
    fn route_node_settings_are_validated() {
        use crate::Settings;
        for nodes in [1, MAX_ENUMERATED_ROUTE_NODES, ROUTE_NODES_CEILING] {
            assert!(Settings::default()
                .with_enumeration_route_nodes(nodes)
                .validate()
                .is_ok());
        }
        for nodes in [0, ROUTE_NODES_CEILING + 1] {
            assert!(Settings::default()
                .with_enumeration_route_nodes(nodes)
                .validate()
                .is_err());
        }
    }
}
