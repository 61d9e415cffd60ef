//! Processing one node: its bounds on the working LP, the cut loop (solve,
//! prune, age the cut pool, add violated pool rows or separate, accept
//! integer points, stop on tailing off), then the heuristics, reduced-cost
//! fixing and branching.

use super::enumeration::EnumerationEnd;
use super::tree::TreeNode;
use super::{Search, TAILING_OFF_IMPROVEMENT, TAILING_OFF_ROUNDS};
use crate::branch::{BranchingRule, Pseudocosts, INTEGRALITY_TOLERANCE};
use crate::formulation::{Formulation, Root};
use crate::model::{Instance, RouteKind};
use crate::plugin::HeuristicTiming;
use crate::relax::{Duals, LpModel, LpRow, Relaxation, RelaxationOutcome};
use crate::settings::CutPolicy;

/// What a processed node leaves to the tree.
pub(super) enum NodeOutcome {
    /// The node is settled: pruned, infeasible or an accepted integer point.
    Done,
    /// These children replace it.
    Branch(Vec<TreeNode>),
    /// A limit stopped the node's cut loop; the best bound its relaxations
    /// reached so far (the node's own bound when none was solved).
    Stopped(f64),
}

/// What the tree lends a node while it is processed.
pub(super) struct NodeTools<'t> {
    /// The formulation of the instance.
    pub(super) formulation: &'t Formulation,
    /// The working LP: the formulation's rows and the cuts kept so far,
    /// with the node's column bounds.
    pub(super) model: &'t mut LpModel,
    /// The relaxation backend, in the instance's units.
    pub(super) backend: &'t mut dyn Relaxation,
    /// The branching rule.
    pub(super) rule: &'t mut dyn BranchingRule,
    /// The pseudocosts learned in the tree.
    pub(super) pseudocosts: &'t mut Pseudocosts,
}

/// One solved relaxation of a node: the backend's bound, point and duals.
struct LpPoint {
    lp_bound: f64,
    values: Vec<f64>,
    duals: Option<Duals>,
}

/// A node's last relaxation once its cut loop ended without settling it.
struct CutLoopEnd {
    /// The LP's bound, at least the node's own.
    bound: f64,
    /// The last relaxation.
    point: LpPoint,
    /// The cut rounds made.
    rounds: u32,
}

impl Search<'_> {
    /// Solves a node: cut rounds, integer points, heuristics, branching.
    pub(super) fn process(&mut self, tools: &mut NodeTools<'_>, node: &TreeNode) -> NodeOutcome {
        self.apply_node_bounds(tools.formulation, tools.model, node);
        let end = match self.cut_loop(tools, node) {
            Ok(end) => end,
            Err(outcome) => return outcome,
        };
        if node.open.depth == 0 {
            self.log_info(|| {
                format!(
                    "root bound {:.9e} after {} cut rounds, {} rows",
                    end.bound,
                    end.rounds,
                    tools.model.rows.len()
                )
            });
        }
        self.after_cut_loop(tools, node, end)
    }

    /// Sets the column bounds of the working LP to the global ones (after
    /// re-applying the root's reduced-cost fixing) and the node's fixings.
    fn apply_node_bounds(
        &mut self,
        formulation: &Formulation,
        model: &mut LpModel,
        node: &TreeNode,
    ) {
        self.apply_root_fixings(formulation.integral_objective);
        model.lower.clone_from(&self.global_lower);
        model.upper.clone_from(&self.global_upper);
        for &(column, value) in &node.open.fixings {
            model.lower[column] = value;
            model.upper[column] = value;
        }
    }

    /// The node's cut rounds: returns its last relaxation when no row is
    /// violated any more (or the rounds are spent or tail off), or
    /// `Err` with the node's outcome when a round settles it.
    fn cut_loop(
        &mut self,
        tools: &mut NodeTools<'_>,
        node: &TreeNode,
    ) -> Result<CutLoopEnd, NodeOutcome> {
        let integral_objective = tools.formulation.integral_objective;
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
        loop {
            // A retried enumeration may settle the whole search between two
            // rounds (a long root cut loop must not hold it up).
            match self.enumeration_due() {
                Some(EnumerationEnd::Proven) => return Err(NodeOutcome::Done),
                Some(EnumerationEnd::Stopped(..)) => return Err(NodeOutcome::Stopped(reached)),
                _ => {}
            }
            let point = self.solve_node_lp(tools, node, reached)?;
            let bound = point.lp_bound.max(node.open.bound);
            reached = reached.max(bound);
            self.progress.rows = tools.model.rows.len();
            self.progress.lp_iterations = tools.backend.iterations();
            if is_root {
                self.stats.root_bound = bound;
                self.progress.open_nodes = 1;
                self.progress.bound = bound;
            }
            // A line at each root round, at least every interval elsewhere.
            self.progress(if is_root { 'r' } else { ' ' }, is_root);
            if rounds == 0 {
                if let Some(origin) = node.origin {
                    tools.pseudocosts.record(
                        origin.column,
                        origin.value,
                        origin.up,
                        bound - origin.parent_bound,
                    );
                }
            }
            if self.prunes(bound, integral_objective) {
                return Err(NodeOutcome::Done);
            }
            let values = &point.values;
            let age_limit = if is_root {
                self.settings.root_pool_age
            } else {
                self.settings.pool_age
            };
            self.cut_pool
                .age_and_purge(tools.model, tools.backend, values, age_limit);
            let integral = values
                .iter()
                .all(|value| value.min(1.0 - value).abs() <= INTEGRALITY_TOLERANCE);
            let cutting = integral || (rounds < max_rounds && stall_rounds < TAILING_OFF_ROUNDS);
            let rows = if cutting {
                self.round_rows(
                    tools.formulation,
                    values,
                    integral,
                    fractional_allowed,
                    node,
                )?
            } else {
                Vec::new()
            };
            if integral && rows.is_empty() {
                return Err(self.integer_point(tools, node, values));
            }
            if rows.is_empty() {
                return Ok(CutLoopEnd {
                    bound,
                    point,
                    rounds,
                });
            }
            if is_root {
                if bound > stall_bound + TAILING_OFF_IMPROVEMENT * bound.abs() {
                    stall_bound = bound;
                    stall_rounds = 0;
                } else {
                    stall_rounds += 1;
                }
            }
            tools.model.rows.extend(rows);
            rounds += 1;
        }
    }

    /// Solves the node's working LP (one LP solve), unless a limit is
    /// reached; `Err` with the node's outcome when there is no point to cut:
    /// infeasible, stopped (with the bound `reached` so far) or unreliable
    /// (then the node branches without one).
    fn solve_node_lp(
        &mut self,
        tools: &mut NodeTools<'_>,
        node: &TreeNode,
        reached: f64,
    ) -> Result<LpPoint, NodeOutcome> {
        if self.limit_reached() {
            return Err(NodeOutcome::Stopped(reached));
        }
        self.stats.lp_solves += 1;
        let started = std::time::Instant::now();
        let outcome = tools.backend.solve(tools.model);
        self.stats.timings.relaxation += started.elapsed().as_secs_f64();
        match outcome {
            RelaxationOutcome::Optimal {
                bound,
                values,
                duals,
            } => Ok(LpPoint {
                lp_bound: bound,
                values,
                duals,
            }),
            RelaxationOutcome::Infeasible => Err(NodeOutcome::Done),
            RelaxationOutcome::Unreliable(reason) => {
                self.log_info(|| {
                    format!("unreliable relaxation at node {}: {reason}", node.open.id)
                });
                Err(self.branch_unreliable(tools.formulation, tools.model, node))
            }
            RelaxationOutcome::Stopped(status) => {
                self.limit_hit = Some(status);
                Err(NodeOutcome::Stopped(reached))
            }
        }
    }

    /// The rows of one cut round at `values`: the violated pool rows, or
    /// when there are none the rows of the separators; `Err(Done)` when a
    /// separator cut the node off.
    fn round_rows(
        &mut self,
        formulation: &Formulation,
        values: &[f64],
        integral: bool,
        fractional_allowed: bool,
        node: &TreeNode,
    ) -> Result<Vec<LpRow>, NodeOutcome> {
        let rows = self
            .cut_pool
            .take_violated(values, self.settings.max_cuts_per_round);
        if !rows.is_empty() {
            return Ok(rows);
        }
        self.separate(
            formulation,
            values,
            integral,
            fractional_allowed,
            node.open.depth,
        )
        .ok_or(NodeOutcome::Done)
    }

    /// An integer point that no row cuts off: its route becomes an
    /// incumbent candidate, or, when it is not one legal route, the node
    /// branches without a point.
    fn integer_point(
        &mut self,
        tools: &NodeTools<'_>,
        node: &TreeNode,
        values: &[f64],
    ) -> NodeOutcome {
        match extract_route(self.instance, tools.formulation, values) {
            Some(route) => {
                self.offer(route, "integer relaxation");
                NodeOutcome::Done
            }
            None => self.branch_unreliable(tools.formulation, tools.model, node),
        }
    }

    /// After the cut loop: the heuristics on the node's point, reduced-cost
    /// fixing with its duals, then branching.
    fn after_cut_loop(
        &mut self,
        tools: &mut NodeTools<'_>,
        node: &TreeNode,
        end: CutLoopEnd,
    ) -> NodeOutcome {
        let CutLoopEnd { bound, point, .. } = end;
        let LpPoint {
            lp_bound,
            values,
            duals,
        } = point;
        let integral_objective = tools.formulation.integral_objective;
        let is_root = node.open.depth == 0;
        if self.settings.heuristics {
            self.run_heuristics(
                HeuristicTiming::AfterNodeRelaxation,
                Some(&values[..tools.formulation.node_count]),
                node.open.depth,
            );
            if self.prunes(bound, integral_objective) {
                return NodeOutcome::Done;
            }
        }
        let implied = match &duals {
            Some(duals) => {
                self.reduced_cost_fixings(tools.model, lp_bound, duals, integral_objective)
            }
            None => Vec::new(),
        };
        if is_root {
            if let Some(duals) = duals {
                self.root_reduced = Some((lp_bound, duals.reduced_costs));
            }
        }
        if implied.is_empty() {
            return self.branch(tools, node, bound, &values);
        }
        let fixed = self.fix_by_reduced_cost(tools.model, node, &implied);
        self.branch(tools, &fixed, bound, &values)
    }
}

/// The route of an integer point, if it is one legal route.
pub(super) fn extract_route(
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
