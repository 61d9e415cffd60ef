//! The tree loop: building the formulation and its backend
//! ([`Search::branch_and_cut`]), the open list, and the loop that prunes by
//! bound, checks the gap and the limits, selects a node, processes it and
//! files its children.

use super::children::BranchOrigin;
use super::enumeration::EnumerationEnd;
use super::node::{NodeOutcome, NodeTools};
use super::units::InstanceUnits;
use super::{formulation_bytes, Search};
use crate::branch::{rule_for, Pseudocosts};
use crate::cuts::pool::CutPool;
use crate::fallback::{build_backend, FallbackRelaxation};
use crate::formulation::Formulation;
use crate::limits::{available_memory, resident_memory};
use crate::nodesel::{selector_for, OpenNode, SelectionContext};
use crate::relax::Relaxation;
use crate::settings::Backend;
use crate::solution::{relative_gap, Status};

/// A node of the tree: as the node selectors see it, and where it came
/// from.
pub(super) struct TreeNode {
    /// The node's bound, estimate, depth and fixings.
    pub(super) open: OpenNode,
    /// The branching that made it, to learn pseudocosts (none for the root
    /// and for children a rule specified itself).
    pub(super) origin: Option<BranchOrigin>,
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

impl Search<'_> {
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
        self.log_info(|| {
            format!(
                "memory: the formulation needs about {estimate} bytes, {what} leaves {room}; not building it"
            )
        });
        true
    }

    pub(super) fn branch_and_cut(&mut self) -> (Status, f64) {
        if self.limit_reached() {
            return (
                self.limit_hit.unwrap_or(Status::TimeLimit),
                f64::NEG_INFINITY,
            );
        }
        if self.formulation_too_big() {
            // The enumeration needs next to no memory: when it applies, it
            // goes on alone with growing budgets.
            while let Some(retry) = self.enumeration_retry {
                match self.enumerate(retry.budget) {
                    EnumerationEnd::Proven => return (Status::Optimal, self.upper()),
                    EnumerationEnd::Stopped(status, bound) => return (status, bound),
                    EnumerationEnd::BudgetSpent | EnumerationEnd::NotApplicable => {}
                }
            }
            self.limit_hit = Some(Status::MemoryLimit);
            return (Status::MemoryLimit, f64::NEG_INFINITY);
        }
        let started = std::time::Instant::now();
        let formulation = Formulation::new(self.instance);
        self.stats.timings.formulation += started.elapsed().as_secs_f64();
        self.log_info(|| {
            format!(
                "formulation: {} columns, {} rows",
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
        self.log_info(|| format!("backend: {}", backend.name()));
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
        self.cut_pool = CutPool::new(model.rows.len());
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
            if self.enumeration_proved {
                return (Status::Optimal, self.upper());
            }
            let proven_elsewhere = self.enumeration_bound;
            open.retain(|node| {
                !self.prunes(
                    node.bound.max(proven_elsewhere),
                    formulation.integral_objective,
                )
            });
            let global_bound = open.lowest_bound().max(proven_elsewhere);
            if let Some(end) = self.tree_end(&open, global_bound, model.rows.len()) {
                return end;
            }
            if let Some(end) = self.retry_enumeration(global_bound) {
                return end;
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
            let mut tools = NodeTools {
                formulation,
                model: &mut model,
                backend: &mut *backend,
                rule: rule.as_mut(),
                pseudocosts: &mut pseudocosts,
            };
            let outcome = self.process(&mut tools, &node);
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
                    let lower = open
                        .lowest_bound()
                        .max(self.enumeration_bound)
                        .min(self.upper());
                    return (self.limit_hit.unwrap_or(Status::TimeLimit), lower);
                }
            }
        }
    }

    /// Runs the enumeration again when its retry is due
    /// ([`super::enumeration::EnumerationRetry`]); the tree search ends when
    /// it proves the incumbent optimal or a limit stops it (with the better
    /// of its bound and the tree's, `global_bound`).
    fn retry_enumeration(&mut self, global_bound: f64) -> Option<(Status, f64)> {
        match self.enumeration_due()? {
            EnumerationEnd::Proven => Some((Status::Optimal, self.upper())),
            EnumerationEnd::Stopped(status, bound) => {
                Some((status, bound.max(global_bound).min(self.upper())))
            }
            EnumerationEnd::BudgetSpent | EnumerationEnd::NotApplicable => None,
        }
    }

    /// Whether the tree search ends before the next node, and how: the open
    /// list is empty, the gap limit is met, or a limit is reached. Reports
    /// the global bound (the open nodes' `global_bound`, capped by the
    /// incumbent) and the progress first when there are open nodes.
    fn tree_end(
        &mut self,
        open: &OpenList,
        global_bound: f64,
        rows: usize,
    ) -> Option<(Status, f64)> {
        if open.nodes.is_empty() {
            return Some((self.exhausted_status(), self.upper()));
        }
        let lower = global_bound.min(self.upper());
        self.progress.open_nodes = open.nodes.len();
        self.progress.rows = rows;
        self.progress.bound = lower;
        self.progress(' ', false);
        if self.settings.gap_limit > 0.0
            && self.incumbent.is_some()
            && relative_gap(self.upper(), lower) <= self.settings.gap_limit
        {
            return Some((Status::GapLimit, lower));
        }
        if self.node_limit_reached() || self.limit_reached() {
            return Some((self.limit_hit.unwrap_or(Status::TimeLimit), lower));
        }
        None
    }
}
