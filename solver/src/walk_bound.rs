//! Lagrangian bounds on the routes of one enumeration level: the routes
//! from a path's start to its end (or from a tour's depot back to it) that
//! visit exactly `k` optional nodes.
//!
//! Every route of the level that covers the targets costs at least
//!
//! `L(lambda) = fixed + sum_i lambda_i r_i + min over walks W of
//!   sum_{v in W} (c_v - sum_i lambda_i a_iv) + gamma * travel(W)
//!   + sum_{consecutive u, v in W} kappa(u, v)`
//!
//! for any multipliers `lambda >= 0`, where `r_i` is what target `i` still
//! needs (normalised, at most 1), `a_iv` the normalised coefficients of the
//! optional nodes, and `kappa(u, v) = sum_i lambda_i (a_iu + a_iv - 1)^+`.
//! The walks run from the first to the last node through exactly `k`
//! optional nodes, any two consecutive ones distinct, so every route of the
//! level is one of them. The `kappa` term is what makes the bound strong on
//! the regions of a partition, where many nodes cover the same target
//! alone: along any sequence of nodes, the pairs of consecutive nodes that
//! together over-cover a target sum to no more than the sequence's coverage
//! of it beyond 1 (by induction along the sequence), so subtracting the
//! coverage a route collects beyond its need never makes the bound exceed
//! the route's cost. Without it a walk would collect one target's prize
//! again at every step between two neighbouring regions that both cover it.
//!
//! The minimum over walks is a dynamic programme over the number of nodes
//! walked (`O(k n^2)`, each row scanned from the smallest prefix value and
//! stopped where no prefix can improve), and the multipliers follow a
//! subgradient ascent with Polyak steps towards the threshold to beat. No
//! triangle inequality is assumed: a region that "teleports" between two
//! others is still an edge of the walk. With the best multipliers the same
//! programme, run from both ends, bounds every route of the level through
//! a given node, so nodes that cannot lie on a better route leave the
//! level.

use rayon::prelude::*;

use crate::model::{Demand, Instance};

/// Relative margin (of the threshold's size, at least 1) taken off every
/// walk bound before it is compared with a threshold: it covers the
/// rounding of the programme's sums, so no better route is ever excluded.
pub const WALK_BOUND_MARGIN: f64 = 1e-9;

/// The most subgradient iterations spent on one level.
pub const WALK_BOUND_ITERATIONS: usize = 100;

/// Iterations without a better bound after which the step factor halves.
const STALL_ITERATIONS: usize = 12;

/// The ascent steps towards the threshold raised by this fraction of it.
/// On the 30-weed row, started from a route 4.5 % above the optimum, a
/// target at the threshold itself left the 6-stop level's bound at 13.10
/// and its walks spent the enumeration's budget (18 s in all); 0.005 did
/// the same, 0.01 and 0.02 proved it in 6.2-6.5 s.
const STEP_TARGET_OVERSHOOT: f64 = 0.02;

/// The walks of a level are visited below a sequence of rising windows:
/// the first lies this fraction of the way from the level's lower bound to
/// the threshold, and each next one twice as far from the bound, until the
/// threshold itself. A window that holds a route completes the level; one
/// that holds none proves the level's routes cost at least the window.
/// On the 30-weed row the 6-stop level's bound was 13.18 against a
/// threshold of 13.79 and its best route 13.27: below the threshold its
/// walks took 8 million units of work before they met that route.
const FIRST_WALK_WINDOW: f64 = 1.0 / 8.0;

/// The first iteration at which the nodes and the consecutive pairs whose
/// bound reaches the threshold leave the level's walks; the filter runs
/// again every [`FILTER_INTERVAL`] iterations after it.
const FIRST_FILTER: usize = 2;

/// Iterations between two filters of the level's nodes and pairs (2: the
/// programme on fewer pairs pays for the filter's runs; 4 was 7-10 %
/// slower on the row exports).
const FILTER_INTERVAL: usize = 2;

/// Rows of the programme over at least this many nodes are computed in
/// parallel (rayon), in chunks of [`PARALLEL_CHUNK_NODES`] nodes.
const PARALLEL_ROW_NODES: usize = 256;

/// Nodes per parallel chunk of a row.
const PARALLEL_CHUNK_NODES: usize = 64;

/// The step factor at which the ascent stops.
const SMALLEST_STEP: f64 = 1.0 / 32.0;

/// What the ascent works for: its work accounting, and a taker for the
/// walks that are routes.
pub trait WalkHost {
    /// Records one unit of work (a row of the programme); false when the
    /// work is to stop.
    fn spend(&mut self) -> bool;

    /// Looks at the limits (once per node of a row, without spending
    /// work); false when the work is to stop.
    fn poll(&mut self) -> bool;

    /// Offers the walk of an iteration (its optional nodes in order) and
    /// the node weights `c_v - sum_i lambda_i a_iv` it was found with: if
    /// the host makes a feasible route of it (or repairs it into one) that
    /// beats the threshold, it keeps the route and returns its objective,
    /// the new threshold.
    fn offer(&mut self, walk: &[usize], weights: &[f64]) -> Option<f64>;

    /// Takes the route through the walk's optional nodes (in order) if it
    /// is feasible and beats the threshold, returning its objective, the
    /// new threshold (no repair).
    fn take(&mut self, walk: &[usize]) -> Option<f64>;

    /// Says that every route of the level costs at least `lower`: the
    /// walks below it were all visited and none was a route
    /// ([`WalkBound::enumerate_walks`]). Ignored by default.
    fn exclude_below(&mut self, lower: f64) {
        let _ = lower;
    }
}

/// The tests' host: it never stops, and with an instance and the route's
/// ends it takes every feasible route below its threshold (which each
/// lowers) and records the windows the walks exclude; without, it takes
/// nothing.
#[cfg(test)]
#[derive(Default)]
struct TestHost<'a> {
    taking: Option<(&'a Instance, (usize, usize))>,
    threshold: f64,
    best: f64,
    excluded: Vec<f64>,
}

#[cfg(test)]
impl WalkHost for TestHost<'_> {
    fn spend(&mut self) -> bool {
        true
    }

    fn poll(&mut self) -> bool {
        true
    }

    fn offer(&mut self, _walk: &[usize], _weights: &[f64]) -> Option<f64> {
        None
    }

    fn take(&mut self, walk: &[usize]) -> Option<f64> {
        let (instance, (first, last)) = self.taking?;
        let mut sequence = vec![first];
        sequence.extend(walk);
        if first != last {
            sequence.push(last);
        }
        let objective = instance.objective_of(&sequence);
        if objective >= self.threshold || instance.check_route(&sequence).is_err() {
            return None;
        }
        self.threshold = objective;
        self.best = self.best.min(objective);
        Some(objective)
    }

    fn exclude_below(&mut self, lower: f64) {
        self.excluded.push(lower);
    }
}

/// What the ascent on one level found.
#[derive(Debug, Clone)]
pub struct LevelBound {
    /// A lower bound on every route of the level that meets the targets.
    pub lower: f64,
    /// Per node, a lower bound on every such route through it; infinite
    /// for nodes no walk may use, among them the nodes the ascent found
    /// no route of the level below the threshold through. `None` when the
    /// work ran out first.
    pub through: Option<Vec<f64>>,
    /// The subgradient iterations the ascent ran.
    pub iterations: usize,
}

/// The relaxed problem of a path or depot tour: its ends, the optional
/// nodes, and the targets still to meet.
#[derive(Debug, Clone)]
pub struct WalkBound {
    first: usize,
    last: usize,
    travel_weight: f64,
    /// The cost every route pays whatever it visits (required nodes).
    fixed: f64,
    /// The optional nodes, which walks may visit.
    optional: Vec<usize>,
    allowed: Vec<bool>,
    /// The nodes the relaxation was built over (`allowed` is the subset the
    /// current level's walks may use).
    known: Vec<bool>,
    costs: Vec<f64>,
    /// Per relaxed target: what it still needs, and its optional nodes'
    /// coefficients.
    needs: Vec<f64>,
    covers: Vec<Vec<(usize, f64)>>,
    /// Per node: `(relaxed target, coefficient)`, by target.
    node_terms: Vec<Vec<(usize, f64)>>,
    /// The multipliers, kept from level to level (a warm start).
    multipliers: Vec<f64>,
    // Scratch of one evaluation.
    weights: Vec<f64>,
    pairs: Vec<Vec<(u32, f64)>>,
    extra: Vec<f64>,
    /// Per node: the terms of `kappa` with the other nodes of the level
    /// ([`WalkBound::link`]).
    links: Vec<Vec<(u32, u32, f64)>>,
    /// Whether `links` were listed for other nodes than the level's (by a
    /// [`WalkBound::sweep`]).
    links_stale: bool,
    /// Rows over at least this many nodes run in parallel
    /// ([`PARALLEL_ROW_NODES`]; the tests also force either way).
    parallel_from: usize,
    /// The pairs of optional nodes that may still be consecutive on a
    /// route of the level below the threshold (`None`: every pair).
    edges: Option<Edges>,
    rows: Vec<Vec<f64>>,
    predecessors: Vec<Vec<u32>>,
    vias: Vec<(f64, usize)>,
}

/// The pairs of optional nodes a level's walks may step between, kept by
/// the pair filter of [`WalkBound`]: symmetric, as a bit matrix with one
/// row of whole words per node, which also lists a node's neighbours (by
/// index) without a list per node.
#[derive(Debug, Clone)]
struct Edges {
    /// Words of a node's row.
    words_per_row: usize,
    bits: Vec<u64>,
}

impl Edges {
    /// No pairs yet, over `count` nodes.
    fn empty(count: usize) -> Self {
        let words_per_row = count.div_ceil(64);
        Edges {
            words_per_row,
            bits: vec![0; words_per_row * count],
        }
    }

    /// Whether `first` and `second` may be consecutive.
    fn contains(&self, first: usize, second: usize) -> bool {
        self.bits[first * self.words_per_row + second / 64] >> (second % 64) & 1 == 1
    }

    /// Keeps the pair `first`, `second` (both orders).
    fn insert(&mut self, first: usize, second: usize) {
        for (from, to) in [(first, second), (second, first)] {
            self.bits[from * self.words_per_row + to / 64] |= 1 << (to % 64);
        }
    }

    /// Calls `visit` with every node paired with `node`, by index.
    fn for_each_neighbour(&self, node: usize, mut visit: impl FnMut(usize)) {
        let row = &self.bits[node * self.words_per_row..(node + 1) * self.words_per_row];
        for (index, &word) in row.iter().enumerate() {
            let mut rest = word;
            while rest != 0 {
                visit(index * 64 + rest.trailing_zeros() as usize);
                rest &= rest - 1;
            }
        }
    }
}

impl WalkBound {
    /// The relaxation of the routes from `first` to `last` (equal for a
    /// depot tour) over the optional nodes `optional`, for the targets
    /// given as `(target, need)`: a probability target's normalised
    /// coverage still missing, or 1 for an exactly-one target none of whose
    /// members is required. `fixed` is the cost of the required nodes.
    pub fn new(
        instance: &Instance,
        first: usize,
        last: usize,
        optional: &[usize],
        fixed: f64,
        needs: &[(usize, f64)],
    ) -> Self {
        let count = instance.node_count();
        let mut allowed = vec![false; count];
        for &node in optional {
            allowed[node] = true;
        }
        let mut covers = Vec::with_capacity(needs.len());
        let mut node_terms: Vec<Vec<(usize, f64)>> = vec![Vec::new(); count];
        for (relaxed, &(target, _)) in needs.iter().enumerate() {
            let exactly_one = matches!(instance.targets()[target].demand, Demand::ExactlyOne);
            let cover: Vec<(usize, f64)> = instance
                .coverage_terms(target)
                .iter()
                .filter(|&&(node, _)| allowed[node])
                .map(|&(node, coefficient)| {
                    let coefficient = if exactly_one {
                        1.0
                    } else {
                        coefficient.min(1.0)
                    };
                    (node, coefficient)
                })
                .filter(|&(_, coefficient)| coefficient > 0.0)
                .collect();
            for &(node, coefficient) in &cover {
                node_terms[node].push((relaxed, coefficient));
            }
            covers.push(cover);
        }
        WalkBound {
            first,
            last,
            travel_weight: instance.travel_weight(),
            fixed,
            optional: optional.to_vec(),
            known: allowed.clone(),
            allowed,
            costs: instance.nodes().iter().map(|node| node.cost).collect(),
            needs: needs.iter().map(|&(_, need)| need).collect(),
            covers,
            node_terms,
            multipliers: vec![0.0; needs.len()],
            weights: vec![0.0; count],
            pairs: vec![Vec::new(); count],
            extra: vec![0.0; count],
            links: vec![Vec::new(); count],
            links_stale: false,
            parallel_from: PARALLEL_ROW_NODES,
            edges: None,
            rows: Vec::new(),
            predecessors: Vec::new(),
            vias: Vec::new(),
        }
    }

    /// The margin below which a bound does not beat `threshold`.
    pub fn margin(threshold: f64) -> f64 {
        WALK_BOUND_MARGIN * threshold.abs().max(1.0)
    }

    /// The ascent on the routes with `size >= 1` optional nodes of
    /// `candidates`, towards `threshold` (it stops once a bound reaches
    /// it). When the host says stop, the bound found so far is returned,
    /// without node bounds. The returned bounds already have the margin taken off.
    pub fn level(
        &mut self,
        instance: &Instance,
        size: usize,
        threshold: f64,
        candidates: &[usize],
        host: &mut dyn WalkHost,
    ) -> LevelBound {
        self.ascend(
            instance,
            size,
            threshold,
            candidates,
            host,
            WALK_BOUND_ITERATIONS,
        )
    }

    /// Lower bounds on the levels `sizes` (each of at least one optional
    /// node) from one run of the programme at the multipliers of the last
    /// [`WalkBound::level`] over every node of the relaxation, without
    /// pair filter: its rows
    /// from the first node hold the least walks of every length at once,
    /// and `L` at any multipliers bounds its level, so the run of the
    /// deepest level bounds them all. Margins of `threshold` taken off;
    /// `None` when the host said stop. The level's nodes and pairs stay as
    /// they were (its links are listed again when its walks need them).
    pub fn sweep(
        &mut self,
        instance: &Instance,
        sizes: std::ops::RangeInclusive<usize>,
        threshold: f64,
        host: &mut dyn WalkHost,
    ) -> Option<Vec<(usize, f64)>> {
        let deepest = *sizes.end();
        if sizes.is_empty() || *sizes.start() == 0 {
            return Some(Vec::new());
        }
        let saved = (
            self.optional.clone(),
            self.allowed.clone(),
            self.edges.take(),
        );
        self.optional.clear();
        for node in 0..self.known.len() {
            self.allowed[node] = self.known[node];
            if self.known[node] {
                self.optional.push(node);
            }
        }
        let ran = self.link(host) && {
            self.prepare();
            self.run_rows(instance, self.first, deepest, host)
        };
        let bounds = ran.then(|| {
            let constant = self.constant() - Self::margin(threshold);
            let weight = self.travel_weight;
            sizes
                .map(|size| {
                    let last_row = &self.rows[size - 1];
                    let least = self
                        .optional
                        .iter()
                        .map(|&node| last_row[node] + weight * instance.distance(node, self.last))
                        .fold(f64::INFINITY, f64::min);
                    (size, least + constant)
                })
                .collect()
        });
        (self.optional, self.allowed, self.edges) = saved;
        self.links_stale = true;
        bounds
    }

    fn ascend(
        &mut self,
        instance: &Instance,
        size: usize,
        mut threshold: f64,
        candidates: &[usize],
        host: &mut dyn WalkHost,
        iterations: usize,
    ) -> LevelBound {
        self.optional.clear();
        self.allowed.fill(false);
        for &node in candidates {
            if self.known[node] {
                self.optional.push(node);
                self.allowed[node] = true;
            }
        }
        self.edges = None;
        if !self.link(host) {
            return LevelBound {
                lower: f64::NEG_INFINITY,
                through: None,
                iterations: 0,
            };
        }
        let mut margin = Self::margin(threshold);
        let mut best = f64::NEG_INFINITY;
        let mut best_multipliers = self.multipliers.clone();
        let mut step = 1.0;
        let mut stalled = 0;
        let mut subgradient = vec![0.0; self.needs.len()];
        // Multipliers from an earlier level filter well after one
        // evaluation (which may already reach the threshold).
        let first_filter = if self.multipliers.iter().any(|&multiplier| multiplier > 0.0) {
            1
        } else {
            FIRST_FILTER
        };
        let mut ran = 0;
        for iteration in 0..iterations {
            ran = iteration + 1;
            if iteration >= first_filter && (iteration - first_filter) % FILTER_INTERVAL == 0 {
                // Nodes and pairs that no better route of the level visits
                // leave the walks (the bound stays valid, and the programme
                // shrinks).
                let Some(through) = self.through(instance, size, threshold, host) else {
                    break;
                };
                let allowed = &mut self.allowed;
                self.optional.retain(|&node| {
                    let keep = through[node] - margin < threshold;
                    allowed[node] = keep;
                    keep
                });
            }
            let Some((value, walk)) = self.evaluate(instance, size, host) else {
                self.multipliers = best_multipliers;
                return LevelBound {
                    lower: best,
                    through: None,
                    iterations: ran,
                };
            };
            let value = value - margin;
            if walk.len() == size {
                if let Some(objective) = host.offer(&walk, &self.weights) {
                    threshold = objective;
                    margin = Self::margin(threshold);
                }
            }
            if value > best {
                best = value;
                best_multipliers.clone_from(&self.multipliers);
                stalled = 0;
            } else {
                stalled += 1;
                if stalled >= STALL_ITERATIONS {
                    step /= 2.0;
                    stalled = 0;
                }
            }
            if best >= threshold || step < SMALLEST_STEP {
                break;
            }
            self.subgradient(&walk, &mut subgradient);
            let norm: f64 = subgradient.iter().map(|value| value * value).sum();
            if norm <= 0.0 || !value.is_finite() {
                break;
            }
            // Polyak's step towards a target a little above the threshold:
            // with the threshold itself, a good incumbent (close to the
            // bound) makes the steps too short to converge.
            let target = threshold + STEP_TARGET_OVERSHOOT * threshold.abs();
            let length = step * (target - value).max(margin) / norm;
            for (multiplier, direction) in self.multipliers.iter_mut().zip(&subgradient) {
                *multiplier = (*multiplier + length * direction).max(0.0);
            }
        }
        self.multipliers = best_multipliers;
        if best >= threshold {
            return LevelBound {
                lower: best,
                through: None,
                iterations: ran,
            };
        }
        let through = self
            .through(instance, size, threshold, host)
            .map(|mut through| {
                for value in &mut through {
                    *value -= margin;
                }
                through
            });
        LevelBound {
            lower: best,
            through,
            iterations: ran,
        }
    }

    /// The constant part of `L`: the fixed cost and `sum_i lambda_i r_i`.
    fn constant(&self) -> f64 {
        self.fixed
            + self
                .multipliers
                .iter()
                .zip(&self.needs)
                .map(|(multiplier, need)| multiplier * need)
                .sum::<f64>()
    }

    /// Node weights `c_v - sum_i lambda_i a_iv` and, per node, the
    /// non-zero `kappa(u, v)` of the current multipliers.
    fn prepare(&mut self) {
        for &node in &self.optional {
            let prize: f64 = self.node_terms[node]
                .iter()
                .map(|&(relaxed, coefficient)| self.multipliers[relaxed] * coefficient)
                .sum();
            self.weights[node] = self.costs[node] - prize;
        }
        let (links, multipliers) = (&self.links, &self.multipliers);
        let kappa_of = |node: usize, pairs: &mut Vec<(u32, f64)>| {
            pairs.clear();
            let links = &links[node];
            let mut index = 0;
            while index < links.len() {
                let other = links[index].0;
                let mut kappa = 0.0;
                while index < links.len() && links[index].0 == other {
                    let (_, relaxed, excess) = links[index];
                    kappa += multipliers[relaxed as usize] * excess;
                    index += 1;
                }
                if kappa > 0.0 {
                    pairs.push((other, kappa));
                }
            }
        };
        if self.optional.len() >= self.parallel_from {
            // The nodes are independent: the same lists as in order.
            let in_level = membership(&self.optional, self.pairs.len());
            self.pairs
                .par_iter_mut()
                .enumerate()
                .filter(|(node, _)| in_level[*node])
                .for_each(|(node, pairs)| kappa_of(node, pairs));
        } else {
            for &node in &self.optional {
                kappa_of(node, &mut self.pairs[node]);
            }
        }
    }

    /// Per allowed node, the allowed nodes that over-cover a target with
    /// it, `(other, relaxed target, a_iu + a_iv - 1)` by other node: the
    /// terms of `kappa`, listed once per level so that each evaluation
    /// only weighs them. Each list is kept at its exact length: on a row of
    /// 2,962 regions they are the relaxation's largest part.
    fn link(&mut self, host: &mut dyn WalkHost) -> bool {
        self.links_stale = true;
        let count = self.allowed.len();
        let (allowed, edges, covers) = (&self.allowed, self.edges.as_ref(), &self.covers);
        // Zero scratch, left zero: a bit per other node met, and per other
        // node its number of terms, then where its next term goes.
        let mut met = vec![0u64; count.div_ceil(64)];
        let mut slots = vec![0u32; count];
        // In order: built in parallel, the lists (117 MB on row-50) spread
        // over the threads' allocator arenas, 80 MB more at the peak, for
        // no measurable gain.
        for &node in &self.optional {
            if !host.poll() {
                return false;
            }
            let terms = &self.node_terms[node];
            // The terms in the order of the targets (each target lists
            // `other` once), for the kept pairs.
            let each_term = |visit: &mut dyn FnMut(usize, usize, f64)| {
                for &(relaxed, coefficient) in terms {
                    for &(other, other_coefficient) in &covers[relaxed] {
                        let excess = coefficient + other_coefficient - 1.0;
                        if other != node
                            && excess > 0.0
                            && allowed[other]
                            && edges.is_none_or(|edges| edges.contains(node, other))
                        {
                            visit(other, relaxed, excess);
                        }
                    }
                }
            };
            let mut total = 0;
            each_term(&mut |other, _, _| {
                met[other / 64] |= 1 << (other % 64);
                slots[other] += 1;
                total += 1;
            });
            // By other node, then by target: what sorting the terms by
            // `(other, relaxed)` gives, without the sort.
            let mut offset = 0;
            for (index, word) in met.iter_mut().enumerate() {
                while *word != 0 {
                    let other = index * 64 + word.trailing_zeros() as usize;
                    let terms_of_other = slots[other];
                    slots[other] = offset;
                    offset += terms_of_other;
                    *word &= *word - 1;
                }
            }
            let links = &mut self.links[node];
            links.clear();
            links.resize(total, (0, 0, 0.0));
            links.shrink_to_fit();
            each_term(&mut |other, relaxed, excess| {
                links[slots[other] as usize] = (other as u32, relaxed as u32, excess);
                slots[other] += 1;
            });
            for &(other, _, _) in links.iter() {
                slots[other as usize] = 0;
            }
        }
        self.links_stale = false;
        true
    }

    /// The rows of the programme from `origin`: `rows[h][v]` is the least
    /// `L`-cost (without the constant) of a walk from `origin` through
    /// `h + 1` optional nodes ending at `v`, with the weight of `v`
    /// included. Returns false when `spend` says stop.
    fn run_rows(
        &mut self,
        instance: &Instance,
        origin: usize,
        size: usize,
        host: &mut dyn WalkHost,
    ) -> bool {
        let count = instance.node_count();
        let weight = self.travel_weight;
        self.rows.resize_with(size, Vec::new);
        self.predecessors.resize_with(size, Vec::new);
        let first_row = &mut self.rows[0];
        first_row.clear();
        first_row.resize(count, f64::INFINITY);
        for &node in &self.optional {
            first_row[node] = weight * instance.distance(origin, node) + self.weights[node];
        }
        for hop in 1..size {
            let (done, rest) = self.rows.split_at_mut(hop);
            let previous = &done[hop - 1];
            if self.edges.is_none() {
                by_value(&self.optional, previous, &mut self.vias);
            }
            let row = &mut rest[0];
            row.clear();
            row.resize(count, f64::INFINITY);
            let predecessors = &mut self.predecessors[hop];
            predecessors.clear();
            predecessors.resize(count, u32::MAX);
            if !host.spend() {
                return false;
            }
            let steps = Steps {
                instance,
                weight,
                previous,
                by_value: &self.vias,
                edges: self.edges.as_ref(),
                pairs: &self.pairs,
            };
            let Some(entries) = visit_nodes(
                &self.optional,
                count,
                self.optional.len() >= self.parallel_from,
                &mut self.extra,
                host,
                |node, extra, found| found.push(steps.best_entry(node, extra)),
            ) else {
                return false;
            };
            let nodes = self.optional.iter();
            for (&node, &(best, from)) in nodes.zip(entries.iter().flatten()) {
                row[node] = best + self.weights[node];
                predecessors[node] = from;
            }
        }
        true
    }

    /// `L` at the current multipliers, with a walk attaining it (its
    /// optional nodes in order); `None` when `spend` says stop.
    fn evaluate(
        &mut self,
        instance: &Instance,
        size: usize,
        host: &mut dyn WalkHost,
    ) -> Option<(f64, Vec<usize>)> {
        self.prepare();
        if !self.run_rows(instance, self.first, size, host) {
            return None;
        }
        let weight = self.travel_weight;
        let last_row = &self.rows[size - 1];
        let mut best = f64::INFINITY;
        let mut end = usize::MAX;
        for &node in &self.optional {
            let value = last_row[node] + weight * instance.distance(node, self.last);
            if value < best {
                best = value;
                end = node;
            }
        }
        if end == usize::MAX {
            return Some((f64::INFINITY, Vec::new()));
        }
        let mut walk = vec![end];
        for hop in (1..size).rev() {
            let previous = self.predecessors[hop][walk[walk.len() - 1]];
            walk.push(previous as usize);
        }
        walk.reverse();
        Some((best + self.constant(), walk))
    }

    /// The subgradient of `L` at the walk: per target, its need less the
    /// walk's coverage plus the over-coverage of its consecutive pairs.
    fn subgradient(&self, walk: &[usize], subgradient: &mut [f64]) {
        subgradient.copy_from_slice(&self.needs);
        for &node in walk {
            for &(relaxed, coefficient) in &self.node_terms[node] {
                subgradient[relaxed] -= coefficient;
            }
        }
        for pair in walk.windows(2) {
            let (before, after) = (&self.node_terms[pair[0]], &self.node_terms[pair[1]]);
            for &(relaxed, coefficient) in after {
                if let Ok(index) = before.binary_search_by_key(&relaxed, |&(target, _)| target) {
                    let excess = before[index].1 + coefficient - 1.0;
                    if excess > 0.0 {
                        subgradient[relaxed] += excess;
                    }
                }
            }
        }
    }

    /// Visits every route of the level that may beat `threshold`, at the
    /// multipliers of the last [`WalkBound::level`], depth first from the
    /// first node: a prefix `P` ending at `v` is extended by `u` only while
    /// `fixed + sum_i lambda_i r_i + Phi(P) + gamma d(v, u) + G(u)` stays
    /// below the threshold, where `Phi(P)` is the prefix's cost less its
    /// prizes capped at each target's need (exact for the prefix), and
    /// `G(u)` the programme's least completion from `u` to the last node
    /// (a relaxation of every suffix). Complete walks go to
    /// [`WalkHost::take`], whose objectives lower the threshold. Returns
    /// whether every such route was visited (false when the host said
    /// stop).
    ///
    /// `lower` is a known lower bound on the level's routes. Above it the
    /// search runs below rising windows (the first an eighth of the way to
    /// the threshold, each next twice as far from the bound), each
    /// visiting every route below it: a route found below its window is
    /// the best of the level, and a window without one is reported to
    /// [`WalkHost::exclude_below`] before the next. A near route thus
    /// lowers the threshold before the search far above it is paid for.
    pub fn enumerate_walks(
        &mut self,
        instance: &Instance,
        size: usize,
        threshold: f64,
        lower: f64,
        host: &mut dyn WalkHost,
    ) -> bool {
        if size == 0 {
            return true;
        }
        if self.links_stale && !self.link(host) {
            return false;
        }
        self.prepare();
        if !self.run_rows(instance, self.last, size, host) {
            return false;
        }
        let completions = std::mem::take(&mut self.rows);
        let orders: Vec<Vec<usize>> = completions
            .iter()
            .map(|completion| {
                let mut order: Vec<usize> = self
                    .optional
                    .iter()
                    .copied()
                    .filter(|&node| completion[node].is_finite())
                    .collect();
                order.sort_by(|&a, &b| completion[a].total_cmp(&completion[b]));
                order
            })
            .collect();
        let mut search = WalkSearch {
            relaxed: self,
            instance,
            completions: &completions,
            orders: &orders,
            size,
            threshold,
            found: None,
            prefix: Vec::with_capacity(size),
            in_prefix: vec![false; instance.node_count()],
            coverage: vec![0.0; self.needs.len()],
            saved: Vec::new(),
        };
        let constant = search.relaxed.constant();
        let first = search.relaxed.first;
        let mut threshold = threshold;
        let mut gap = if lower.is_finite() && lower < threshold {
            FIRST_WALK_WINDOW * (threshold - lower)
        } else {
            f64::INFINITY
        };
        let done = loop {
            // Without a finite bound there is one window, the threshold
            // (not `-inf + inf`, which only `min` turned into it).
            let window = if gap.is_finite() {
                (lower + gap).min(threshold)
            } else {
                threshold
            };
            search.threshold = window;
            search.found = None;
            if !search.extend(first, constant, host) {
                break false;
            }
            let last_window = window >= threshold;
            match search.found {
                // Every route below the route found was visited.
                Some(objective) if objective < window => break true,
                Some(objective) => threshold = threshold.min(objective),
                None => {}
            }
            if last_window {
                break true;
            }
            host.exclude_below(window);
            gap *= 2.0;
        };
        self.rows = completions;
        done
    }

    /// Per node, the bound on the level's routes through it at the current
    /// multipliers (infinite for nodes no walk may use); `None` when
    /// `spend` says stop. On the way, the pairs of nodes whose bound on
    /// every route of the level stepping between them reaches `threshold`
    /// stop being consecutive in the walks ([`WalkBound::filter_pairs`]).
    fn through(
        &mut self,
        instance: &Instance,
        size: usize,
        threshold: f64,
        host: &mut dyn WalkHost,
    ) -> Option<Vec<f64>> {
        self.prepare();
        if !self.run_rows(instance, self.first, size, host) {
            return None;
        }
        let from_first = std::mem::take(&mut self.rows);
        let to_last = if self.last == self.first {
            from_first.clone()
        } else {
            if !self.run_rows(instance, self.last, size, host) {
                return None;
            }
            std::mem::take(&mut self.rows)
        };
        let constant = self.constant();
        if size >= 2 && !self.filter_pairs(instance, size, &from_first, &to_last, threshold, host) {
            return None;
        }
        let mut through = vec![f64::INFINITY; instance.node_count()];
        for &node in &self.optional {
            through[node] = (0..size)
                .map(|before| {
                    from_first[before][node] + to_last[size - 1 - before][node] - self.weights[node]
                })
                .fold(f64::INFINITY, f64::min)
                + constant;
        }
        self.rows = from_first;
        Some(through)
    }
}

impl WalkBound {
    /// Keeps the pairs of optional nodes that some walk of the level below
    /// `threshold` (plus the margin) steps between, at the current
    /// multipliers: the pair `u, v` is kept when, for some position `h`,
    /// the programme's least prefix ending at `u` with `h + 1` nodes
    /// (`from_first`), the step `gamma d(u, v) + kappa(u, v)` and its
    /// least suffix from `v` (`to_last`) sum below it, in either order. No
    /// route of the level below the threshold steps between the others,
    /// since a route's bound never exceeds its cost; the threshold only
    /// falls, so the filter stays valid for the rest of the level. False
    /// when the host said stop (the pairs are then unchanged).
    fn filter_pairs(
        &mut self,
        instance: &Instance,
        size: usize,
        from_first: &[Vec<f64>],
        to_last: &[Vec<f64>],
        threshold: f64,
        host: &mut dyn WalkHost,
    ) -> bool {
        let limit = threshold + Self::margin(threshold) - self.constant();
        let weight = self.travel_weight;
        let mut kept = Edges::empty(instance.node_count());
        let mut order: Vec<(f64, usize)> = Vec::with_capacity(self.optional.len());
        for position in 0..size - 1 {
            if !host.spend() {
                return false;
            }
            let prefix = &from_first[position];
            let suffix = &to_last[size - 2 - position];
            if self.edges.is_none() {
                by_value(&self.optional, prefix, &mut order);
            }
            let steps = Steps {
                instance,
                weight,
                previous: prefix,
                by_value: &order,
                edges: self.edges.as_ref(),
                pairs: &self.pairs,
            };
            let Some(found) = visit_nodes(
                &self.optional,
                instance.node_count(),
                self.optional.len() >= self.parallel_from,
                &mut self.extra,
                host,
                |node, extra, found| {
                    // No walk has `node` here without a suffix.
                    if suffix[node].is_finite() {
                        steps.kept_into(node, limit - suffix[node], extra, found);
                    }
                },
            ) else {
                return false;
            };
            for &(before, node) in found.iter().flatten() {
                kept.insert(before as usize, node as usize);
            }
        }
        self.edges = Some(kept);
        // The terms of `kappa` of the pairs that left.
        if let Some(edges) = &self.edges {
            for &node in &self.optional {
                let links = &mut self.links[node];
                links.retain(|&(other, _, _)| edges.contains(node, other as usize));
                links.shrink_to_fit();
            }
        }
        true
    }
}

/// What one row of the programme, or the pair filter at one position,
/// reads: the previous row (the prefixes) and the steps between nodes.
struct Steps<'a> {
    instance: &'a Instance,
    weight: f64,
    previous: &'a [f64],
    /// The previous row's nodes by increasing value (without a pair
    /// filter: [`by_value`]).
    by_value: &'a [(f64, usize)],
    edges: Option<&'a Edges>,
    pairs: &'a [Vec<(u32, f64)>],
}

impl Steps<'_> {
    /// Calls `visit(via, previous value + step into node)` for the nodes
    /// `via` that may step into `node` (its kept pairs, or every other
    /// node from the least previous value on) whose previous value is
    /// below the cutoff, which starts at `cutoff` and is what `visit`
    /// returns. `extra` is zero scratch of the node count, left zero.
    ///
    /// Every `visit` acts only on a candidate below the cutoff, so on a
    /// lazy instance a pair whose candidate at the distance's lower bound
    /// already reaches the cutoff is passed over uncomputed: the same
    /// visits.
    fn scan(
        &self,
        node: usize,
        extra: &mut [f64],
        cutoff: f64,
        visit: impl FnMut(usize, f64) -> f64,
    ) {
        for &(other, kappa) in &self.pairs[node] {
            extra[other as usize] = kappa;
        }
        match self.instance.dense_matrix() {
            // A plain read of the matrix row, as fast as it gets.
            Some(matrix) => {
                let row = &matrix[node * self.instance.node_count()..];
                self.scan_steps(node, extra, cutoff, visit, |via, _, _, _| Some(row[via]));
            }
            None => {
                let instance = self.instance;
                let weight = self.weight;
                self.scan_steps(node, extra, cutoff, visit, |via, value, cutoff, extra| {
                    if let Some(distance) = instance.known_distance(node, via) {
                        return Some(distance);
                    }
                    let lower = instance.distance_lower_bound(node, via);
                    (value + weight * lower + extra[via] < cutoff)
                        .then(|| instance.distance(node, via))
                });
            }
        }
        for &(other, _) in &self.pairs[node] {
            extra[other as usize] = 0.0;
        }
    }

    /// The loop of [`Steps::scan`], with `step(via, value, cutoff, extra)`
    /// the step into `node` from `via` (`None`: a pair passed over).
    #[inline]
    fn scan_steps(
        &self,
        node: usize,
        extra: &mut [f64],
        mut cutoff: f64,
        mut visit: impl FnMut(usize, f64) -> f64,
        step: impl Fn(usize, f64, f64, &[f64]) -> Option<f64>,
    ) {
        if let Some(edges) = self.edges {
            edges.for_each_neighbour(node, |via| {
                let value = self.previous[via];
                if value < cutoff {
                    if let Some(distance) = step(via, value, cutoff, extra) {
                        cutoff = visit(via, value + self.weight * distance + extra[via]);
                    }
                }
            });
        } else {
            for &(value, via) in self.by_value {
                if value >= cutoff {
                    break;
                }
                if via != node {
                    if let Some(distance) = step(via, value, cutoff, extra) {
                        cutoff = visit(via, value + self.weight * distance + extra[via]);
                    }
                }
            }
        }
    }

    /// The least previous value plus step into `node`, and the node it
    /// comes from (`u32::MAX` for none).
    fn best_entry(&self, node: usize, extra: &mut [f64]) -> (f64, u32) {
        let (mut best, mut from) = (f64::INFINITY, u32::MAX);
        self.scan(node, extra, f64::INFINITY, |via, candidate| {
            if candidate < best {
                (best, from) = (candidate, via as u32);
            }
            best
        });
        (best, from)
    }

    /// Pushes `(before, node)` for every `before` whose prefix plus the
    /// step into `node` stays below `room` (the limit less `node`'s finite
    /// suffix).
    fn kept_into(&self, node: usize, room: f64, extra: &mut [f64], found: &mut Vec<(u32, u32)>) {
        self.scan(node, extra, room, |before, candidate| {
            if candidate < room {
                found.push((before as u32, node as u32));
            }
            room
        });
    }
}

/// Which of `count` nodes are among `nodes`.
fn membership(nodes: &[usize], count: usize) -> Vec<bool> {
    let mut member = vec![false; count];
    for &node in nodes {
        member[node] = true;
    }
    member
}

/// `nodes` with a finite value, by increasing value.
fn by_value(nodes: &[usize], values: &[f64], sorted: &mut Vec<(f64, usize)>) {
    sorted.clear();
    sorted.extend(
        nodes
            .iter()
            .filter(|&&node| values[node].is_finite())
            .map(|&node| (values[node], node)),
    );
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
}

/// Runs `visit(node, scratch, found)` for every node of `nodes`, in
/// parallel chunks of [`PARALLEL_CHUNK_NODES`] (each with its own zero
/// scratch of `count` entries) when `parallel`, else in order with
/// `extra` as scratch; the found entries come out in the nodes' order.
/// The host is polled once per node (in parallel, after the chunks);
/// `None` when it says stop.
fn visit_nodes<T: Send>(
    nodes: &[usize],
    count: usize,
    parallel: bool,
    extra: &mut [f64],
    host: &mut dyn WalkHost,
    visit: impl Fn(usize, &mut [f64], &mut Vec<T>) + Sync,
) -> Option<Vec<Vec<T>>> {
    if parallel {
        // The nodes are independent: the same answers as in order.
        let found: Vec<Vec<T>> = nodes
            .par_chunks(PARALLEL_CHUNK_NODES)
            .map_init(
                || vec![0.0; count],
                |scratch, chunk| {
                    let mut found = Vec::new();
                    for &node in chunk {
                        visit(node, scratch, &mut found);
                    }
                    found
                },
            )
            .collect();
        // Polled once per node, as in order, so that the host's limit
        // checks keep their cadence (a row of thousands of nodes polled
        // once would look at the clock only every thousand rows).
        for _ in nodes {
            if !host.poll() {
                return None;
            }
        }
        return Some(found);
    }
    let mut found = Vec::new();
    for &node in nodes {
        if !host.poll() {
            return None;
        }
        visit(node, extra, &mut found);
    }
    Some(vec![found])
}

/// The depth-first search of [`WalkBound::enumerate_walks`].
struct WalkSearch<'a> {
    relaxed: &'a WalkBound,
    instance: &'a Instance,
    /// `completions[m - 1][u]`: the least relaxed cost of a walk from `u`
    /// through `m` optional nodes (`u` first) to the last node.
    completions: &'a [Vec<f64>],
    /// Per number of nodes still to add, the optional nodes by increasing
    /// completion.
    orders: &'a [Vec<usize>],
    size: usize,
    /// The walks visited are those below it: the window, lowered by the
    /// routes found.
    threshold: f64,
    /// The least objective of the routes the host took in this window.
    found: Option<f64>,
    prefix: Vec<usize>,
    in_prefix: Vec<bool>,
    /// Per relaxed target: the prefix's coverage.
    coverage: Vec<f64>,
    /// The coverages that the nodes of the prefix replaced.
    saved: Vec<f64>,
}

impl WalkSearch<'_> {
    /// Extends the prefix, which ends at `at` and whose bound so far (the
    /// constant plus `Phi`) is `bound`; false when the host said stop.
    fn extend(&mut self, at: usize, bound: f64, host: &mut dyn WalkHost) -> bool {
        let remaining = self.size - self.prefix.len();
        if remaining == 0 {
            // A walk short of a need (which is below the exact demand) is
            // not feasible: only the others go to the host's exact check.
            let relaxed = self.relaxed;
            if self
                .coverage
                .iter()
                .zip(&relaxed.needs)
                .any(|(coverage, need)| coverage < need)
            {
                return true;
            }
            if let Some(objective) = host.take(&self.prefix) {
                // A route at or above its window lowers the host's
                // threshold, not the window.
                self.threshold = self.threshold.min(objective);
                self.found = Some(self.found.map_or(objective, |found| found.min(objective)));
            }
            return true;
        }
        if !host.spend() {
            return false;
        }
        let relaxed = self.relaxed;
        let weight = relaxed.travel_weight;
        let completion = &self.completions[remaining - 1];
        // By increasing completion: once the bound without the step
        // reaches the threshold, no later node can pass.
        let order = &self.orders[remaining - 1][..];
        // The threshold only changes inside a recursion: the margin is
        // recomputed after each.
        let mut margin = WalkBound::margin(self.threshold);
        for &next in order {
            if bound + completion[next] - margin >= self.threshold {
                break;
            }
            if self.in_prefix[next] {
                continue;
            }
            if at != relaxed.first
                && relaxed
                    .edges
                    .as_ref()
                    .is_some_and(|edges| !edges.contains(at, next))
            {
                continue; // no route below the threshold steps between them
            }
            let step = weight * self.instance.distance(at, next);
            if bound + step + completion[next] - margin >= self.threshold {
                continue;
            }
            // The prefix's capped prize grows by what `next` adds below
            // each need.
            let mut gained = 0.0;
            for &(target, coefficient) in &relaxed.node_terms[next] {
                let need = relaxed.needs[target];
                let before = self.coverage[target];
                let after = before + coefficient;
                gained += relaxed.multipliers[target] * (after.min(need) - before.min(need));
                self.saved.push(before);
                self.coverage[target] = after;
            }
            self.prefix.push(next);
            self.in_prefix[next] = true;
            let next_bound = bound + relaxed.costs[next] + step - gained;
            let going = self.extend(next, next_bound, host);
            margin = WalkBound::margin(self.threshold);
            self.in_prefix[next] = false;
            self.prefix.pop();
            // Restored exactly (no drift from subtracting).
            for &(target, _) in relaxed.node_terms[next].iter().rev() {
                self.coverage[target] = self.saved.pop().unwrap_or(0.0);
            }
            if !going {
                return false;
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::random_instance;
    use crate::model::RouteKind;

    /// Rows and pair filters computed in parallel give the same bounds,
    /// bit for bit, as in order (random instances of 300 nodes, where the
    /// parallel chunks are many).
    #[test]
    fn parallel_rows_agree_with_rows_in_order() {
        for seed in 0..6u64 {
            let instance = random_instance(300, (seed % 2) as u8, seed);
            let optional: Vec<usize> = (2..300).collect();
            let needs: Vec<(usize, f64)> = (0..instance.targets().len())
                .filter(|&target| {
                    matches!(instance.targets()[target].demand, Demand::Probability(_))
                })
                .map(|target| (target, 0.9))
                .collect();
            if needs.is_empty() {
                continue;
            }
            let run = |parallel_from: usize| {
                let mut relaxed = WalkBound::new(&instance, 0, 1, &optional, 0.0, &needs);
                relaxed.parallel_from = parallel_from;
                (1..=4)
                    .map(|size| {
                        let found = relaxed.level(
                            &instance,
                            size,
                            60.0,
                            &optional,
                            &mut TestHost::default(),
                        );
                        let pairs = relaxed.edges.as_ref().map(|edges| edges.bits.clone());
                        (
                            pairs,
                            found.lower.to_bits(),
                            found.through.map(|through| {
                                through
                                    .iter()
                                    .map(|value| value.to_bits())
                                    .collect::<Vec<_>>()
                            }),
                        )
                    })
                    .collect::<Vec<_>>()
            };
            assert_eq!(run(0), run(usize::MAX), "seed {seed}");
        }
    }

    /// A lazy instance ([`crate::model::Distances::Lazy`]) gives the same
    /// bounds and kept pairs, bit for bit, as its matrix (random instances
    /// of 300 nodes, random lower bounds; on these non-metric distances
    /// nearly every pair is computed, and which ones depends on the order
    /// in which parallel rows fill the cache, so only the answers are
    /// compared).
    #[test]
    fn lazy_distances_give_the_same_bounds() {
        for seed in 0..4u64 {
            let dense = random_instance(300, (seed % 2) as u8, seed);
            let lazy = crate::test_support::lazy_copy(&dense, seed + 17);
            let optional: Vec<usize> = (2..300).collect();
            let needs: Vec<(usize, f64)> = (0..dense.targets().len())
                .filter(|&target| matches!(dense.targets()[target].demand, Demand::Probability(_)))
                .map(|target| (target, 0.9))
                .collect();
            if needs.is_empty() {
                continue;
            }
            let run = |instance: &Instance| {
                let mut relaxed = WalkBound::new(instance, 0, 1, &optional, 0.0, &needs);
                (1..=4)
                    .map(|size| {
                        let found = relaxed.level(
                            instance,
                            size,
                            60.0,
                            &optional,
                            &mut TestHost::default(),
                        );
                        let pairs = relaxed.edges.as_ref().map(|edges| edges.bits.clone());
                        let through = found.through.map(|through| {
                            through
                                .iter()
                                .map(|value| value.to_bits())
                                .collect::<Vec<_>>()
                        });
                        (pairs, found.lower.to_bits(), through)
                    })
                    .collect::<Vec<_>>()
            };
            assert_eq!(run(&dense), run(&lazy), "seed {seed}");
        }
    }

    /// Every ordered choice of `size` distinct nodes of `pool`.
    fn arrangements(pool: &[usize], size: usize) -> Vec<Vec<usize>> {
        if size == 0 {
            return vec![Vec::new()];
        }
        let mut all = Vec::new();
        for (index, &node) in pool.iter().enumerate() {
            let mut rest = pool.to_vec();
            rest.remove(index);
            for mut tail in arrangements(&rest, size - 1) {
                tail.insert(0, node);
                all.push(tail);
            }
        }
        all
    }

    /// The relaxation's inputs for a random instance with fixed ends and
    /// no required inner node: `(first, last, optional, fixed, needs)`.
    #[allow(clippy::type_complexity)]
    fn relaxation_inputs(
        instance: &Instance,
    ) -> Option<(usize, usize, Vec<usize>, f64, Vec<(usize, f64)>)> {
        let (first, last) = match instance.route() {
            RouteKind::Path { start, end } => (start, end),
            RouteKind::DepotTour { depot } => (depot, depot),
            RouteKind::FreeTour => return None,
        };
        let count = instance.node_count();
        let required: Vec<usize> = (0..count)
            .filter(|&node| instance.is_required(node))
            .collect();
        if required.iter().any(|&node| node != first && node != last) {
            return None;
        }
        let optional: Vec<usize> = (0..count)
            .filter(|&node| !instance.is_required(node))
            .collect();
        let fixed: f64 = required
            .iter()
            .map(|&node| instance.nodes()[node].cost)
            .sum();
        let needs: Vec<(usize, f64)> = (0..instance.targets().len())
            .filter_map(|target| match instance.targets()[target].demand {
                Demand::ExactlyOne => {
                    let met = instance
                        .coverage_terms(target)
                        .iter()
                        .any(|&(node, _)| instance.is_required(node));
                    (!met).then_some((target, 1.0))
                }
                Demand::Probability(_) => {
                    let base: f64 = instance
                        .coverage_terms(target)
                        .iter()
                        .filter(|&&(node, _)| instance.is_required(node))
                        .map(|&(_, coefficient)| coefficient)
                        .sum();
                    let need = 1.0 - crate::model::COVERAGE_TOLERANCE - 1e-9 - base;
                    (need > 0.0).then_some((target, need.min(1.0)))
                }
            })
            .collect();
        if needs.is_empty() {
            return None;
        }
        Some((first, last, optional, fixed, needs))
    }

    /// On random paths and depot tours (non-metric distances, zero costs,
    /// partial coverage, exactly-one targets), the level bound never
    /// exceeds the cheapest feasible route of the level, and the bound
    /// through a node never exceeds the cheapest feasible route of the
    /// level through it, whatever threshold the ascent aims at; and the
    /// bounds are not vacuous (they exceed the plain cost bound often).
    #[test]
    fn level_bounds_never_exceed_a_feasible_route() {
        let mut compared = 0;
        let mut raised = 0;
        let mut filtered = 0;
        for seed in 0..400u64 {
            let instance = random_instance(4 + (seed % 5) as usize, (seed % 2) as u8, seed);
            let Some((first, last, optional, fixed, needs)) = relaxation_inputs(&instance) else {
                continue;
            };
            let count = instance.node_count();
            let mut relaxed = WalkBound::new(&instance, first, last, &optional, fixed, &needs);
            for size in 1..=optional.len().min(4) {
                let mut cheapest = f64::INFINITY;
                let mut cheapest_through = vec![f64::INFINITY; count];
                let mut feasible = Vec::new();
                for inner in arrangements(&optional, size) {
                    let mut sequence = vec![first];
                    sequence.extend(&inner);
                    if first != last {
                        sequence.push(last);
                    }
                    if instance.check_route(&sequence).is_err() {
                        continue;
                    }
                    let objective = instance.objective_of(&sequence);
                    cheapest = cheapest.min(objective);
                    for &node in &inner {
                        cheapest_through[node] = cheapest_through[node].min(objective);
                    }
                    feasible.push((inner, objective));
                }
                for aim in [cheapest, cheapest + 7.0, 1e3] {
                    if !aim.is_finite() {
                        continue;
                    }
                    let found =
                        relaxed.level(&instance, size, aim, &optional, &mut TestHost::default());
                    // The pair filter keeps every step of every route up
                    // to the aim.
                    if let Some(edges) = &relaxed.edges {
                        filtered += 1;
                        for (inner, objective) in &feasible {
                            if *objective > aim {
                                continue;
                            }
                            for pair in inner.windows(2) {
                                assert!(
                                    edges.contains(pair[0], pair[1]),
                                    "seed {seed} level {size}: the pair {pair:?} of a route \
                                     of {objective} left (aim {aim})"
                                );
                            }
                        }
                    }
                    assert!(
                        found.lower <= cheapest + 1e-9,
                        "seed {seed} level {size}: bound {} above the route {cheapest}",
                        found.lower
                    );
                    if let Some(through) = &found.through {
                        for &node in &optional {
                            // A node left out of the walks (infinite) has no
                            // route through it below the aim.
                            let dropped = through[node].is_infinite();
                            assert!(
                                through[node] <= cheapest_through[node] + 1e-9
                                    || (dropped && cheapest_through[node] >= aim - 1e-9),
                                "seed {seed} level {size} node {node}: {} above {}",
                                through[node],
                                cheapest_through[node]
                            );
                        }
                    }
                    let plain = plain_bound(&instance, &optional, fixed, size);
                    compared += 1;
                    if found.lower > plain + 1e-6 {
                        raised += 1;
                    }
                }
            }
        }
        assert!(compared > 500, "only {compared} comparisons");
        assert!(filtered > compared / 4, "pairs filtered {filtered} times");
        assert!(
            raised > compared / 4,
            "the bound beat the plain cost bound {raised} of {compared} times"
        );
    }

    /// The fixed cost plus the `size` cheapest costs of `optional`: the
    /// bound the walk bounds must beat to be of use.
    fn plain_bound(instance: &Instance, optional: &[usize], fixed: f64, size: usize) -> f64 {
        let mut costs: Vec<f64> = optional
            .iter()
            .map(|&node| instance.nodes()[node].cost)
            .collect();
        costs.sort_by(f64::total_cmp);
        fixed + costs[..size].iter().sum::<f64>()
    }

    /// The cheapest feasible route through `size` optional nodes of
    /// `optional` between the ends, by brute force (infinite for none).
    /// The walks below rising windows find the cheapest route of the level
    /// whatever the threshold above it, and every window they report as
    /// empty lies at or below that route; with no known lower bound (one
    /// window, the threshold) they find the same route. Windows happen
    /// (not vacuous).
    #[test]
    fn walk_windows_find_the_level_best() {
        let (mut compared, mut windows) = (0, 0);
        for seed in 0..400u64 {
            let instance = random_instance(4 + (seed % 5) as usize, (seed % 2) as u8, seed);
            let Some((first, last, optional, fixed, needs)) = relaxation_inputs(&instance) else {
                continue;
            };
            let mut relaxed = WalkBound::new(&instance, first, last, &optional, fixed, &needs);
            for size in 1..=optional.len().min(4) {
                let cheapest = cheapest_of_level(&instance, (first, last), &optional, size);
                if !cheapest.is_finite() {
                    continue;
                }
                for aim in [cheapest + 0.5, cheapest + 7.0, 1e3] {
                    let found =
                        relaxed.level(&instance, size, aim, &optional, &mut TestHost::default());
                    for lower in [found.lower, f64::NEG_INFINITY] {
                        let mut host = TestHost {
                            taking: Some((&instance, (first, last))),
                            threshold: aim,
                            best: f64::INFINITY,
                            excluded: Vec::new(),
                        };
                        assert!(relaxed.enumerate_walks(&instance, size, aim, lower, &mut host));
                        assert!(
                            (host.best - cheapest).abs() <= 1e-9,
                            "seed {seed} level {size} aim {aim}: found {} for {cheapest}",
                            host.best
                        );
                        for &window in &host.excluded {
                            assert!(
                                window <= cheapest + 1e-9,
                                "seed {seed} level {size}: window {window} excluded, \
                                 the route {cheapest} is below it"
                            );
                        }
                        windows += host.excluded.len();
                        compared += 1;
                    }
                }
            }
        }
        assert!(compared > 500, "only {compared} comparisons");
        assert!(
            windows > compared / 4,
            "only {windows} windows in {compared} walks"
        );
    }

    fn cheapest_of_level(
        instance: &Instance,
        (first, last): (usize, usize),
        optional: &[usize],
        size: usize,
    ) -> f64 {
        arrangements(optional, size)
            .into_iter()
            .filter_map(|inner| {
                let mut sequence = vec![first];
                sequence.extend(&inner);
                if first != last {
                    sequence.push(last);
                }
                instance
                    .check_route(&sequence)
                    .is_ok()
                    .then(|| instance.objective_of(&sequence))
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn sweeps_never_exceed_a_feasible_route() {
        let mut compared = 0;
        let mut raised = 0;
        for seed in 0..300u64 {
            let instance = random_instance(4 + (seed % 5) as usize, (seed % 2) as u8, seed);
            let Some((first, last, optional, fixed, needs)) = relaxation_inputs(&instance) else {
                continue;
            };
            let deepest = optional.len().min(4);
            let cheapest: Vec<f64> = (0..=deepest)
                .map(|size| cheapest_of_level(&instance, (first, last), &optional, size))
                .collect();
            let mut relaxed = WalkBound::new(&instance, first, last, &optional, fixed, &needs);
            let aim = cheapest
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min)
                .min(1e3)
                + 1.0;
            // At the multipliers of the first and of the second level's
            // ascent.
            for size in [1, 2].into_iter().filter(|&size| size <= deepest) {
                relaxed.level(&instance, size, aim, &optional, &mut TestHost::default());
                let bounds = relaxed
                    .sweep(&instance, 1..=deepest, aim, &mut TestHost::default())
                    .expect("never stopped");
                assert_eq!(bounds.len(), deepest, "seed {seed}");
                for (size, lower) in bounds {
                    compared += 1;
                    assert!(
                        lower <= cheapest[size] + 1e-9,
                        "seed {seed} level {size}: sweep bound {lower} above the route {}",
                        cheapest[size]
                    );
                    let plain = plain_bound(&instance, &optional, fixed, size);
                    if lower > plain + 1e-6 {
                        raised += 1;
                    }
                }
            }
        }
        assert!(compared > 500, "only {compared} comparisons");
        assert!(
            raised > compared / 4,
            "the sweep beat the plain cost bound {raised} of {compared} times"
        );
    }
}
