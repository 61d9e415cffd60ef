//! Branching rules: which fractional column the search splits on.
//!
//! A rule implements [`BranchingRule::choose`]; the engine builds the
//! candidate list (fractional node columns, or fractional edge columns when
//! every node column is integral) and creates the children.

use crate::settings::Branching;

/// Fractional parts below this (or above one minus this) count as integral.
pub const INTEGRALITY_TOLERANCE: f64 = 1e-6;

/// A fractional column.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// The column.
    pub column: usize,
    /// Its relaxation value, strictly between 0 and 1.
    pub value: f64,
}

/// What a probe of one child found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ProbeResult {
    /// The child's relaxation bound.
    Bound(f64),
    /// The child is infeasible (or cut off by the incumbent).
    Infeasible,
    /// The backend gave no reliable answer.
    Unknown,
}

/// Per-column pseudocosts: average bound gain per unit of change, learned
/// from solved children and strong-branching probes.
#[derive(Debug, Clone, Default)]
pub struct Pseudocosts {
    down_sum: Vec<f64>,
    down_count: Vec<u32>,
    up_sum: Vec<f64>,
    up_count: Vec<u32>,
}

impl Pseudocosts {
    /// Pseudocosts for `columns` columns, all unobserved.
    pub fn new(columns: usize) -> Self {
        Pseudocosts {
            down_sum: vec![0.0; columns],
            down_count: vec![0; columns],
            up_sum: vec![0.0; columns],
            up_count: vec![0; columns],
        }
    }

    /// Records that moving `column` from `value` down to 0 (`up == false`) or
    /// up to 1 raised the bound by `gain`.
    pub fn record(&mut self, column: usize, value: f64, up: bool, gain: f64) {
        let gain = gain.max(0.0);
        if up {
            let change = (1.0 - value).max(INTEGRALITY_TOLERANCE);
            self.up_sum[column] += gain / change;
            self.up_count[column] += 1;
        } else {
            let change = value.max(INTEGRALITY_TOLERANCE);
            self.down_sum[column] += gain / change;
            self.down_count[column] += 1;
        }
    }

    /// The smaller number of observations of the two directions.
    pub fn reliability(&self, column: usize) -> u32 {
        self.down_count[column].min(self.up_count[column])
    }

    fn average(sums: &[f64], counts: &[u32]) -> f64 {
        let (sum, count) = sums
            .iter()
            .zip(counts)
            .filter(|pair| *pair.1 > 0)
            .fold((0.0, 0u32), |acc, pair| {
                (acc.0 + pair.0 / *pair.1 as f64, acc.1 + 1)
            });
        if count == 0 {
            1.0
        } else {
            sum / count as f64
        }
    }

    /// Estimated `(down, up)` gains of branching on `column` at `value`
    /// (unobserved directions use the average over observed columns).
    pub fn estimate(&self, column: usize, value: f64) -> (f64, f64) {
        let down_rate = if self.down_count[column] > 0 {
            self.down_sum[column] / self.down_count[column] as f64
        } else {
            Self::average(&self.down_sum, &self.down_count)
        };
        let up_rate = if self.up_count[column] > 0 {
            self.up_sum[column] / self.up_count[column] as f64
        } else {
            Self::average(&self.up_sum, &self.up_count)
        };
        (down_rate * value, up_rate * (1.0 - value))
    }
}

/// The product score of two child gains (as in SCIP).
pub fn product_score(down: f64, up: f64) -> f64 {
    const SCORE_EPSILON: f64 = 1e-6;
    down.max(SCORE_EPSILON) * up.max(SCORE_EPSILON)
}

/// What a rule is given.
pub struct BranchContext<'a> {
    /// The fractional candidates (non-empty).
    pub candidates: &'a [Candidate],
    /// The node's relaxation bound.
    pub bound: f64,
    /// Shared pseudocosts (rules may record strong-branching results).
    pub pseudocosts: &'a mut Pseudocosts,
    /// Solves the node's relaxation with a column fixed at 0 or 1.
    pub probe: &'a mut dyn FnMut(usize, f64) -> ProbeResult,
    /// Observations after which a pseudocost is reliable.
    pub reliability_threshold: u32,
    /// Maximum number of strong-branching candidates.
    pub strong_candidates: usize,
}

/// One child of a [`BranchingResult::Children`] decision.
#[derive(Debug, Clone, PartialEq)]
pub struct ChildSpec {
    /// Column fixings `(column, value)` added to the parent's.
    pub fixings: Vec<(usize, f64)>,
    /// A lower bound on the child's routes, if the rule knows one better
    /// than the parent's.
    pub bound: Option<f64>,
}

/// The branching decision, in SCIP's vocabulary.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum BranchingResult {
    /// Branch on `column`; the probes of the children, where strong branching
    /// computed them.
    Branched {
        /// The column.
        column: usize,
        /// The child with the column at 0.
        down: Option<ProbeResult>,
        /// The child with the column at 1.
        up: Option<ProbeResult>,
    },
    /// The node holds no route better than the incumbent (for example every
    /// probe found its child infeasible).
    Cutoff,
    /// These children instead of a split on one column. Together they must
    /// contain every route of the node: the rule answers for that, as a
    /// separator answers for its cuts.
    Children(Vec<ChildSpec>),
}

/// A branching rule.
pub trait BranchingRule {
    /// Chooses the column to branch on.
    fn choose(&mut self, context: &mut BranchContext<'_>) -> BranchingResult;

    /// The rule's name, for logs.
    fn name(&self) -> &'static str;
}

/// The candidate closest to 1/2 (ties to the lowest column).
#[derive(Debug, Default)]
pub struct MostFractional;

impl BranchingRule for MostFractional {
    fn choose(&mut self, context: &mut BranchContext<'_>) -> BranchingResult {
        let best = context
            .candidates
            .iter()
            .min_by(|a, b| {
                (a.value - 0.5)
                    .abs()
                    .total_cmp(&(b.value - 0.5).abs())
                    .then(a.column.cmp(&b.column))
            })
            .map(|candidate| candidate.column)
            .unwrap_or(0);
        BranchingResult::Branched {
            column: best,
            down: None,
            up: None,
        }
    }

    fn name(&self) -> &'static str {
        "most-fractional"
    }
}

fn best_by_pseudocost(context: &BranchContext<'_>) -> usize {
    context
        .candidates
        .iter()
        .map(|candidate| {
            let (down, up) = context
                .pseudocosts
                .estimate(candidate.column, candidate.value);
            (candidate.column, product_score(down, up))
        })
        .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))
        .map(|pair| pair.0)
        .unwrap_or(0)
}

/// Pseudocost branching (product score).
#[derive(Debug, Default)]
pub struct PseudocostBranching;

impl BranchingRule for PseudocostBranching {
    fn choose(&mut self, context: &mut BranchContext<'_>) -> BranchingResult {
        BranchingResult::Branched {
            column: best_by_pseudocost(context),
            down: None,
            up: None,
        }
    }

    fn name(&self) -> &'static str {
        "pseudocost"
    }
}

/// Reliability branching: strong branching on the most fractional
/// candidates whose pseudocosts are unreliable, then the best score.
#[derive(Debug, Default)]
pub struct ReliabilityBranching;

impl BranchingRule for ReliabilityBranching {
    fn choose(&mut self, context: &mut BranchContext<'_>) -> BranchingResult {
        let mut unreliable: Vec<Candidate> = context
            .candidates
            .iter()
            .copied()
            .filter(|candidate| {
                context.pseudocosts.reliability(candidate.column) < context.reliability_threshold
            })
            .collect();
        unreliable.sort_by(|a, b| {
            (a.value - 0.5)
                .abs()
                .total_cmp(&(b.value - 0.5).abs())
                .then(a.column.cmp(&b.column))
        });
        unreliable.truncate(context.strong_candidates);
        let mut best: Option<(usize, f64, ProbeResult, ProbeResult)> = None;
        for candidate in unreliable {
            let down = (context.probe)(candidate.column, 0.0);
            let up = (context.probe)(candidate.column, 1.0);
            let gain = |result: ProbeResult| match result {
                ProbeResult::Bound(bound) => Some((bound - context.bound).max(0.0)),
                ProbeResult::Infeasible => Some(f64::INFINITY),
                ProbeResult::Unknown => None,
            };
            let (Some(down_gain), Some(up_gain)) = (gain(down), gain(up)) else {
                continue;
            };
            if down_gain.is_finite() {
                context
                    .pseudocosts
                    .record(candidate.column, candidate.value, false, down_gain);
            }
            if up_gain.is_finite() {
                context
                    .pseudocosts
                    .record(candidate.column, candidate.value, true, up_gain);
            }
            let score = product_score(down_gain.min(1e12), up_gain.min(1e12));
            if best.is_none_or(|entry| score > entry.1) {
                best = Some((candidate.column, score, down, up));
            }
            if down == ProbeResult::Infeasible || up == ProbeResult::Infeasible {
                // A child that can be dropped: branch here at once.
                break;
            }
        }
        match best {
            Some((column, _, down, up))
                if down == ProbeResult::Infeasible || up == ProbeResult::Infeasible =>
            {
                BranchingResult::Branched {
                    column,
                    down: Some(down),
                    up: Some(up),
                }
            }
            Some((column, score, down, up)) => {
                let pseudo = best_by_pseudocost(context);
                let candidate_value = context
                    .candidates
                    .iter()
                    .find(|candidate| candidate.column == pseudo)
                    .map(|candidate| candidate.value)
                    .unwrap_or(0.5);
                let (pd, pu) = context.pseudocosts.estimate(pseudo, candidate_value);
                if pseudo != column
                    && context.pseudocosts.reliability(pseudo) >= context.reliability_threshold
                    && product_score(pd, pu) > score
                {
                    BranchingResult::Branched {
                        column: pseudo,
                        down: None,
                        up: None,
                    }
                } else {
                    BranchingResult::Branched {
                        column,
                        down: Some(down),
                        up: Some(up),
                    }
                }
            }
            None => BranchingResult::Branched {
                column: best_by_pseudocost(context),
                down: None,
                up: None,
            },
        }
    }

    fn name(&self) -> &'static str {
        "reliability"
    }
}

/// The rule a setting names.
pub fn rule_for(setting: Branching) -> Box<dyn BranchingRule> {
    match setting {
        Branching::MostFractional => Box::new(MostFractional),
        Branching::Pseudocost => Box::new(PseudocostBranching),
        Branching::Reliability => Box::new(ReliabilityBranching),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(rule: &mut dyn BranchingRule, candidates: &[Candidate]) -> usize {
        let mut pseudocosts = Pseudocosts::new(10);
        let mut probe = |column: usize, value: f64| {
            ProbeResult::Bound(if column == 3 { 10.0 } else { 1.0 + value })
        };
        let mut context = BranchContext {
            candidates,
            bound: 0.0,
            pseudocosts: &mut pseudocosts,
            probe: &mut probe,
            reliability_threshold: 4,
            strong_candidates: 8,
        };
        match rule.choose(&mut context) {
            BranchingResult::Branched { column, .. } => column,
            other => panic!("the built-in rules split on a column, not {other:?}"),
        }
    }

    #[test]
    fn most_fractional_picks_the_half() {
        let candidates = [
            Candidate {
                column: 1,
                value: 0.9,
            },
            Candidate {
                column: 2,
                value: 0.45,
            },
            Candidate {
                column: 3,
                value: 0.2,
            },
        ];
        assert_eq!(run(&mut MostFractional, &candidates), 2);
    }

    #[test]
    fn strong_branching_finds_the_big_gain() {
        let candidates = [
            Candidate {
                column: 1,
                value: 0.5,
            },
            Candidate {
                column: 3,
                value: 0.2,
            },
        ];
        assert_eq!(run(&mut ReliabilityBranching, &candidates), 3);
    }

    #[test]
    fn pseudocosts_learn_rates() {
        let mut pseudocosts = Pseudocosts::new(2);
        pseudocosts.record(0, 0.5, true, 2.0);
        pseudocosts.record(0, 0.5, false, 1.0);
        let (down, up) = pseudocosts.estimate(0, 0.5);
        assert!((down - 1.0).abs() < 1e-12 && (up - 2.0).abs() < 1e-12);
        assert_eq!(pseudocosts.reliability(0), 1);
        assert_eq!(pseudocosts.reliability(1), 0);
    }
}
