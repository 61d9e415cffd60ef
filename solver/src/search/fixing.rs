//! Reduced-cost fixing: the columns a node's Lagrangian bound and reduced
//! costs fix in its subtree, their application (globally at the root), and
//! the re-fixing with the root's reduced costs when the incumbent improves.

use super::tree::TreeNode;
use super::Search;
use crate::relax::{Duals, LpModel};

impl Search<'_> {
    /// Re-applies reduced-cost fixing with the root's Lagrangian bound and
    /// reduced costs to the global bounds (the incumbent may have improved
    /// since the root).
    pub(super) fn apply_root_fixings(&mut self, integral_objective: bool) {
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
    pub(super) fn reduced_cost_fixings(
        &self,
        model: &LpModel,
        lp_bound: f64,
        duals: &Duals,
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

    /// Applies the reduced-cost fixings `implied` of `node` to the working
    /// LP and returns the node to branch: at the root the fixings hold in
    /// the whole tree and go to the global bounds, elsewhere they join the
    /// node's own fixings.
    pub(super) fn fix_by_reduced_cost(
        &mut self,
        model: &mut LpModel,
        node: &TreeNode,
        implied: &[(usize, f64)],
    ) -> TreeNode {
        let is_root = node.open.depth == 0;
        self.stats.reduced_cost_fixings += implied.len() as u64;
        if is_root {
            self.log_info(|| {
                format!(
                    "{} columns fixed by reduced cost at the root",
                    implied.len()
                )
            });
        }
        let mut fixed = TreeNode {
            open: node.open.clone(),
            origin: node.origin,
        };
        for &(column, value) in implied {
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
        fixed
    }
}
