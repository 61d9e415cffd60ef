//! Travel costs computed on demand ([`DistanceOracle`]), for instances whose
//! full matrix is expensive to compute or to hold.
//!
//! An instance built with [`Distances::Lazy`](crate::model::Distances::Lazy)
//! asks its oracle for a pair's travel cost the first time any part of the
//! solver reads it, and keeps the answer (one number per unordered pair,
//! half the memory of a full matrix). Where a search only needs to know
//! that a pair cannot improve on what it has (the least edge at a node, a
//! shortest walk, a cheapest insertion), it first asks the oracle's cheap
//! [`DistanceOracle::lower_bound`] and skips the exact value when the bound
//! already settles it. Those skips never change an answer: a lazy instance
//! and the same instance with its full matrix give the same routes, bounds
//! and statuses, only with fewer distances computed.

use std::fmt;

use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

use crate::error::ModelError;

/// Travel costs between the nodes of an instance, computed when asked.
///
/// The contract (checked as values arrive; see [`Instance::distance_violation`](crate::Instance::distance_violation)):
/// [`distance`](DistanceOracle::distance) is finite, at least 0, at most
/// [`largest_distance`](DistanceOracle::largest_distance), the same for
/// `(a, b)` and `(b, a)`, and the same every time it is asked;
/// [`lower_bound`](DistanceOracle::lower_bound) never exceeds it. The
/// solver asks only for distinct nodes, with `from < to`.
///
/// ```
/// use covertour::model::DistanceOracle;
///
/// /// Points on a line, at their absolute differences.
/// #[derive(Debug)]
/// struct Line(Vec<f64>);
///
/// impl DistanceOracle for Line {
///     fn distance(&self, from: usize, to: usize) -> f64 {
///         (self.0[from] - self.0[to]).abs()
///     }
///     fn largest_distance(&self) -> f64 {
///         let (low, high) = self.0.iter().fold((f64::MAX, f64::MIN), |(low, high), &x| {
///             (low.min(x), high.max(x))
///         });
///         high - low
///     }
/// }
/// assert_eq!(Line(vec![0.0, 2.5, 1.0]).distance(1, 2), 1.5);
/// ```
pub trait DistanceOracle: Send + Sync + fmt::Debug {
    /// The travel cost between two distinct nodes (`from < to`).
    fn distance(&self, from: usize, to: usize) -> f64;

    /// An upper bound on every travel cost of the instance (0 when all are
    /// 0): the unit of the solver's relative travel tolerances and of its
    /// overflow check, in place of a full matrix's largest entry.
    fn largest_distance(&self) -> f64;

    /// A lower bound on [`distance`](DistanceOracle::distance), cheaper to
    /// compute; the default, 0, never lets the solver skip a value.
    fn lower_bound(&self, from: usize, to: usize) -> f64 {
        let _ = (from, to);
        0.0
    }
}

/// Slack allowed between an oracle's lower bound and its exact value before
/// the pair is reported as a contract violation (relative to
/// [`DistanceOracle::largest_distance`]); the bound itself is always used as
/// given.
pub const LOWER_BOUND_SLACK: f64 = 1e-12;

/// The stored form of a value not computed yet (a stored value is its bits
/// plus one, so a zeroed table means nothing is known).
const UNKNOWN: u64 = 0;

/// An oracle with the values it has given, one per unordered pair.
pub(crate) struct LazyDistances {
    oracle: Arc<dyn DistanceOracle>,
    /// The lower triangle `(high, low)`, `high > low`, row by row.
    known: Vec<AtomicU64>,
    /// The number of nodes.
    count: usize,
    computed: AtomicUsize,
    largest: f64,
    violation: OnceLock<(usize, usize, f64)>,
}

impl fmt::Debug for LazyDistances {
    fn fmt(&self, formatter: &mut fmt::Formatter<'_>) -> fmt::Result {
        formatter
            .debug_struct("LazyDistances")
            .field("oracle", &self.oracle)
            .field("computed", &self.computed.load(Ordering::Relaxed))
            .field("pairs", &self.known.len())
            .finish()
    }
}

impl LazyDistances {
    /// The table of an oracle over `count` nodes; its largest distance must
    /// be finite and at least 0.
    pub(crate) fn new(oracle: Arc<dyn DistanceOracle>, count: usize) -> Result<Self, ModelError> {
        let largest = oracle.largest_distance();
        if !largest.is_finite() || largest < 0.0 {
            return Err(ModelError::InvalidNumber {
                field: "distance oracle's largest_distance".into(),
                value: largest,
                expected: "a finite number >= 0",
            });
        }
        let pairs = count * count.saturating_sub(1) / 2;
        Ok(LazyDistances {
            oracle,
            known: (0..pairs).map(|_| AtomicU64::new(UNKNOWN)).collect(),
            count,
            computed: AtomicUsize::new(0),
            largest,
            violation: OnceLock::new(),
        })
    }

    /// The oracle's bound on every distance.
    pub(crate) fn largest(&self) -> f64 {
        self.largest
    }

    /// Where the pair's value is kept (`from != to`), with the pair ordered.
    #[inline]
    fn slot(from: usize, to: usize) -> (usize, usize, usize) {
        let (low, high) = if from < to { (from, to) } else { (to, from) };
        (high * (high - 1) / 2 + low, low, high)
    }

    /// The exact distance, computed and kept on the first request. A value
    /// breaking the contract is recorded and replaced by the nearest legal
    /// one (0 for NaN), so that the search stays finite.
    #[inline]
    pub(crate) fn distance(&self, from: usize, to: usize) -> f64 {
        self.known(from, to).unwrap_or_else(|| {
            let (slot, low, high) = Self::slot(from, to);
            self.compute(slot, low, high)
        })
    }

    #[cold]
    #[inline(never)]
    fn compute(&self, slot: usize, low: usize, high: usize) -> f64 {
        let value = self.oracle.distance(low, high);
        let legal = if value.is_nan() {
            0.0
        } else {
            value.clamp(0.0, self.largest)
        };
        let bound = self.oracle.lower_bound(low, high);
        let bound_holds = bound <= value + LOWER_BOUND_SLACK * self.largest;
        // A NaN value or bound fails both tests.
        if legal != value || !bound_holds {
            let _ = self.violation.set((low, high, value));
        }
        self.known[slot].store(legal.to_bits() + 1, Ordering::Relaxed);
        self.computed.fetch_add(1, Ordering::Relaxed);
        legal
    }

    /// The distance if it is known already (computed before).
    #[inline]
    pub(crate) fn known(&self, from: usize, to: usize) -> Option<f64> {
        if from == to {
            return Some(0.0);
        }
        let (slot, _, _) = Self::slot(from, to);
        match self.known[slot].load(Ordering::Relaxed) {
            UNKNOWN => None,
            stored => Some(f64::from_bits(stored - 1)),
        }
    }

    /// A lower bound on the distance: the exact value when it is known,
    /// else the oracle's bound (never below 0; 0 for NaN).
    #[inline(never)]
    pub(crate) fn lower_bound(&self, from: usize, to: usize) -> f64 {
        self.known(from, to).unwrap_or_else(|| {
            let (_, low, high) = Self::slot(from, to);
            self.oracle.lower_bound(low, high).max(0.0)
        })
    }

    /// Computes every pair not known yet, rows of the triangle in parallel
    /// (rayon): for a search about to read nearly all of them, at once and
    /// in order beats one by one behind lower bounds.
    pub(crate) fn complete(&self) {
        if self.computed() >= self.pairs() {
            return;
        }
        (1..self.count).into_par_iter().for_each(|high| {
            for low in 0..high {
                let slot = high * (high - 1) / 2 + low;
                if self.known[slot].load(Ordering::Relaxed) == UNKNOWN {
                    self.compute(slot, low, high);
                }
            }
        });
    }

    /// Number of pairs computed so far (a pair two threads computed at
    /// once may count twice).
    pub(crate) fn computed(&self) -> usize {
        self.computed.load(Ordering::Relaxed)
    }

    /// Number of unordered pairs of distinct nodes.
    pub(crate) fn pairs(&self) -> usize {
        self.known.len()
    }

    /// The first value that broke the oracle's contract, if any.
    pub(crate) fn violation(&self) -> Option<ModelError> {
        self.violation
            .get()
            .map(|&(from, to, value)| ModelError::InvalidNumber {
                field: format!("distance oracle's distance({from}, {to})"),
                value,
                expected:
                    "a finite number between the oracle's lower bound and its largest distance",
            })
    }
}
