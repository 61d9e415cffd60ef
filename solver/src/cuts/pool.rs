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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::relax::RelaxationOutcome;

    /// A backend that follows every removal and records it.
    #[derive(Default)]
    struct Follower {
        removed: Vec<Vec<usize>>,
    }

    impl Relaxation for Follower {
        fn solve(&mut self, _model: &LpModel) -> RelaxationOutcome {
            RelaxationOutcome::Unreliable("not used".into())
        }

        fn remove_rows(&mut self, rows: &[usize]) -> bool {
            self.removed.push(rows.to_vec());
            true
        }
    }

    fn row(terms: Vec<(usize, f64)>, rhs: f64) -> LpRow {
        LpRow {
            terms,
            sense: RowSense::GreaterEqual,
            rhs,
        }
    }

    #[test]
    fn slack_rows_age_out_and_come_back_when_violated() {
        // Base row x0 + x1 >= 1; cuts x0 >= 0.5 (tight at the point),
        // x0 + x1 >= 0.5 (slack) and x1 >= 0.25 (slack).
        let base = row(vec![(0, 1.0), (1, 1.0)], 1.0);
        let tight = row(vec![(0, 1.0)], 0.5);
        let slack = row(vec![(0, 1.0), (1, 1.0)], 0.5);
        let slack_single = row(vec![(1, 1.0)], 0.25);
        let mut model = LpModel {
            costs: vec![1.0, 1.0],
            lower: vec![0.0, 0.0],
            upper: vec![1.0, 1.0],
            rows: vec![base.clone(), tight.clone(), slack, slack_single.clone()],
        };
        let values = [0.5, 0.5];
        let mut pool = CutPool::new(1);
        let mut backend = Follower::default();
        for _ in 1..3 {
            pool.age_and_purge(&mut model, &mut backend, &values, 3);
            assert_eq!(model.rows.len(), 4, "below the age limit every row stays");
        }
        pool.age_and_purge(&mut model, &mut backend, &values, 3);
        assert_eq!(backend.removed, vec![vec![2, 3]]);
        assert_eq!(model.rows, vec![base, tight]);
        assert_eq!(pool.len(), 2);
        // A point violating x1 >= 0.25 takes exactly that row back.
        let back = pool.take_violated(&[0.9, 0.1], 10);
        assert_eq!(back, vec![slack_single]);
        assert_eq!(pool.len(), 1);
        assert!(pool.take_violated(&[0.9, 0.1], 10).is_empty());
        // Age 0 keeps every row.
        let mut kept = model.clone();
        CutPool::new(0).age_and_purge(&mut kept, &mut backend, &[1.0, 1.0], 0);
        assert_eq!(kept, model);
    }
}
