//! The cut pool: cut rows that stayed slack for a while are taken out of
//! the LP (when the backend follows the removal) and kept here, and are
//! put back when a later relaxation point violates them.
//!
//! The pool also holds the age of every row of the working LP: the number
//! of consecutive solves the row was slack. Rows of the root formulation
//! (the first [`CutPool::new`] `base_rows`) are never aged nor removed.

use crate::cuts::CUT_VIOLATION_TOLERANCE;
use crate::relax::{LpModel, LpRow, Relaxation, RowSense};

/// A cut row whose slack exceeds this (absolute) counts as slack for the
/// cut pool.
pub const POOL_SLACK: f64 = 1e-6;

/// Cut rows removed from the LP, and the ages of the rows still in it.
#[derive(Debug, Clone, Default)]
pub struct CutPool {
    /// Cut rows removed from the LP (re-added when violated).
    rows: Vec<LpRow>,
    /// Per model row, the number of consecutive solves it was slack.
    ages: Vec<u32>,
    /// Rows of the root formulation (never removed).
    base_rows: usize,
}

impl CutPool {
    /// An empty pool for an LP whose first `base_rows` rows (the root
    /// formulation) are never removed.
    pub fn new(base_rows: usize) -> Self {
        CutPool {
            rows: Vec::new(),
            ages: Vec::new(),
            base_rows,
        }
    }

    /// The number of rows in the pool (out of the LP).
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether the pool holds no row.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Ages the cut rows of `model` at the relaxation point `values` and
    /// moves the rows slack (by more than [`POOL_SLACK`]) for `age_limit`
    /// consecutive solves from `model` to the pool, when `backend` follows
    /// the removal ([`Relaxation::remove_rows`]). The point stays optimal
    /// for the smaller LP. An `age_limit` of 0 keeps every row.
    pub fn age_and_purge(
        &mut self,
        model: &mut LpModel,
        backend: &mut dyn Relaxation,
        values: &[f64],
        age_limit: u32,
    ) {
        if age_limit == 0 {
            return;
        }
        self.ages.resize(model.rows.len(), 0);
        let mut stale = Vec::new();
        for index in self.base_rows..model.rows.len() {
            if row_slack(&model.rows[index], values) > POOL_SLACK {
                self.ages[index] += 1;
            } else {
                self.ages[index] = 0;
            }
            if self.ages[index] >= age_limit {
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
        let ages = std::mem::take(&mut self.ages);
        for ((row, age), gone) in rows.into_iter().zip(ages).zip(removed) {
            if gone {
                self.rows.push(row);
            } else {
                model.rows.push(row);
                self.ages.push(age);
            }
        }
    }

    /// Takes the pool rows violated at `values` (by more than
    /// [`CUT_VIOLATION_TOLERANCE`]) out of the pool, at most `limit` of
    /// them, for the caller to add back to the LP.
    pub fn take_violated(&mut self, values: &[f64], limit: usize) -> Vec<LpRow> {
        let mut back = Vec::new();
        let mut index = 0;
        while index < self.rows.len() && back.len() < limit {
            if self.rows[index].violation(values) > CUT_VIOLATION_TOLERANCE {
                back.push(self.rows.swap_remove(index));
            } else {
                index += 1;
            }
        }
        back
    }
}

/// How far a point is inside a row (0 for an equality).
fn row_slack(row: &LpRow, values: &[f64]) -> f64 {
    let activity = row.activity(values);
    match row.sense {
        RowSense::GreaterEqual => activity - row.rhs,
        RowSense::LessEqual => row.rhs - activity,
        RowSense::Equal => 0.0,
    }
}
