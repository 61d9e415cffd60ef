//! Branching and children: the fractional candidates of a node, the
//! branching rule's decision with its strong-branching probes, the
//! children it makes (with their bounds, estimates and pseudocost
//! origins), and the split on a free column when the relaxation gave no
//! usable point.

use super::node::{extract_route, NodeOutcome, NodeTools};
use super::tree::TreeNode;
use super::{bound_reaches, Search};
use crate::branch::{
    BranchContext, BranchingResult, Candidate, ChildSpec, ProbeResult, INTEGRALITY_TOLERANCE,
};
use crate::formulation::Formulation;
use crate::nodesel::OpenNode;
use crate::relax::{LpModel, RelaxationOutcome};

/// Where a node came from, to learn pseudocosts once it is solved.
#[derive(Debug, Clone, Copy)]
pub(super) struct BranchOrigin {
    /// The column branched on.
    pub(super) column: usize,
    /// Its value in the parent's relaxation.
    pub(super) value: f64,
    /// Whether this is the child with the column at 1.
    pub(super) up: bool,
    /// The parent's bound.
    pub(super) parent_bound: f64,
}

/// The split a branching rule chose on one column: the column and the
/// probes of its down (0) and up (1) children, where strong branching
/// computed them.
struct Split {
    column: usize,
    down: Option<ProbeResult>,
    up: Option<ProbeResult>,
}

impl Search<'_> {
    /// Branches a node whose relaxation at `values` has the bound `bound`:
    /// on a fractional column chosen by the branching rule (node columns
    /// first), or as the rule decides otherwise.
    pub(super) fn branch(
        &mut self,
        tools: &mut NodeTools<'_>,
        node: &TreeNode,
        bound: f64,
        values: &[f64],
    ) -> NodeOutcome {
        let candidates = branching_candidates(tools.formulation, tools.model, values);
        if candidates.is_empty() {
            return self.branch_unreliable(tools.formulation, tools.model, node);
        }
        let split = match self.choose_branching(tools, &candidates, bound) {
            BranchingResult::Branched { column, down, up } => Split { column, down, up },
            BranchingResult::Cutoff => return NodeOutcome::Done,
            BranchingResult::Children(specs) => {
                return NodeOutcome::Branch(self.rule_children(node, specs, bound))
            }
        };
        NodeOutcome::Branch(self.split_children(tools, node, &candidates, split, bound, values))
    }

    /// Asks the branching rule for its decision over `candidates`, with
    /// strong-branching probes through the backend (counted as LP solves).
    fn choose_branching(
        &mut self,
        tools: &mut NodeTools<'_>,
        candidates: &[Candidate],
        bound: f64,
    ) -> BranchingResult {
        let integral_objective = tools.formulation.integral_objective;
        let upper = self.upper();
        let mut probes = 0u64;
        let mut probe_seconds = 0.0;
        // A limit reached during strong branching makes the remaining
        // probes unknown (skipped by the rule); the node still branches, and
        // the search stops before the next node.
        let mut stop = self.stop.clone();
        let mut stopped_by = None;
        let model: &LpModel = tools.model;
        let backend = &mut *tools.backend;
        let mut probe = |column: usize, value: f64| -> ProbeResult {
            if stopped_by.is_some() || stop.check().is_some() {
                return ProbeResult::Unknown;
            }
            probes += 1;
            let started = std::time::Instant::now();
            let outcome = backend.probe(model, column, value);
            probe_seconds += started.elapsed().as_secs_f64();
            match outcome {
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
            candidates,
            bound,
            pseudocosts: tools.pseudocosts,
            probe: &mut probe,
            reliability_threshold: self.settings.reliability_threshold,
            strong_candidates: self.settings.strong_candidates,
        };
        let decision = tools.rule.choose(&mut context);
        self.stats.lp_solves += probes;
        self.stats.timings.relaxation += probe_seconds;
        if let Some(status) = stopped_by.or(stop.reached()) {
            self.limit_hit = Some(status);
        }
        decision
    }

    /// The children a rule specified itself ([`BranchingResult::Children`]),
    /// each with the parent's fixings and bound (or the rule's better one).
    fn rule_children(
        &mut self,
        node: &TreeNode,
        specs: Vec<ChildSpec>,
        bound: f64,
    ) -> Vec<TreeNode> {
        specs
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
            .collect()
    }

    /// The two children of a split on one column (less the ones its probes
    /// found infeasible), with bounds from the probes and estimates from the
    /// pseudocosts; the preferred child comes last.
    fn split_children(
        &mut self,
        tools: &NodeTools<'_>,
        node: &TreeNode,
        candidates: &[Candidate],
        split: Split,
        bound: f64,
        values: &[f64],
    ) -> Vec<TreeNode> {
        let Split { column, down, up } = split;
        let pseudocosts = &*tools.pseudocosts;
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
        planned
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
            .collect()
    }

    /// Branching when the relaxation gave no usable point: split on the
    /// first free column (node columns first) without pruning.
    pub(super) fn branch_unreliable(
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

    /// The child of `node` with `column` fixed at `value`.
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
}

/// The free columns fractional at `values`: the node columns, or the edge
/// columns when no node column is fractional.
fn branching_candidates(
    formulation: &Formulation,
    model: &LpModel,
    values: &[f64],
) -> Vec<Candidate> {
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
    candidates
}
