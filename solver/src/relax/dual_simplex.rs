//! A bounded revised dual simplex with duals, written for the relaxations of
//! this crate: a few hundred rows, up to some ten thousand boxed columns,
//! re-solved after added rows, removed rows, added columns and changed
//! bounds.
//!
//! # Form
//!
//! ```text
//! min c^T x   s.t.   A x - s = 0,   lo <= x <= up,   row_lo <= s <= row_up
//! ```
//!
//! Every row has a logical variable `s_i` (its activity) whose bounds encode
//! the sense: `[rhs, inf)` for `>=`, `(-inf, rhs]` for `<=`, `[rhs, rhs]`
//! for `=`. The basis holds one variable per row; its column is the
//! structural column `a_j` or the logical column `-e_i`.
//!
//! # Method
//!
//! - **Dual simplex** (phase 2) with dual steepest-edge pricing
//!   (Forrest and Goldfarb's update) and a bound-flipping ratio test that
//!   chooses the entering variable by Harris' two-pass rule. A nonbasic
//!   boxed column is placed at whichever bound makes its reduced cost dual
//!   feasible, so after a bound change, an added row or an added column the
//!   old basis is a dual feasible start.
//! - A nonbasic variable whose reduced cost asks for an infinite bound is put
//!   at an **artificial bound** [`ARTIFICIAL_BOUND`] away; when the dual
//!   simplex stops optimal with such a variable still there, a **primal
//!   simplex** (phase 2, the basis is then primal feasible for the true
//!   bounds) finishes the job.
//! - Against **dual degeneracy** (long runs of zero dual steps on the cut
//!   LPs of the branch-and-cut), the costs of the nonbasic columns are
//!   perturbed once per solve after [`STALL_ITERATIONS`] degenerate steps
//!   in a row; once the perturbed problem is optimal the true costs come
//!   back and the dual simplex finishes from that basis.
//! - An infeasibility claim is **verified** by a Farkas certificate over the
//!   true bounds ([`DualSimplex::farkas_slope`]); a claim that fails the
//!   check is retried from the slack basis once and otherwise reported as
//!   [`SimplexStatus::Numerical`].
//! - **Basis factorisation**: the logical columns of the basis are unit
//!   columns, so only the kernel (the rows whose logical is nonbasic times
//!   the basic structural columns) is factorised, as a sparse LU: the
//!   elimination (on a dense working copy) runs in Markowitz order (among
//!   the few sparsest active columns, the pivot of least `(r - 1)(c - 1)`)
//!   with threshold pivoting (a pivot is at least [`MARKOWITZ_THRESHOLD`] =
//!   0.5 of the largest remaining entry of its column), and `L` and `U` are
//!   stored packed, by row and by column, so that solves skip zeros. Updates
//!   are product-form etas, refactorised every [`REFACTOR_INTERVAL`] pivots.
//!   A singular kernel is repaired by making logicals basic.
//!
//! # Duals
//!
//! Row duals `y` follow the usual signs of a minimisation: `y_i >= 0` on a
//! `>=` row, `<= 0` on a `<=` row, free on `=`. Reduced costs are
//! `r = c - A^T y`. [`safe_bound`] turns any `y` into a valid lower bound.
//!
//! # References
//!
//! - A. Koberstein, *The dual simplex method, techniques for a fast and
//!   stable implementation*, PhD thesis, Paderborn, 2005.
//! - J. J. Forrest and D. Goldfarb, *Steepest-edge simplex algorithms for
//!   linear programming*, Math. Programming 57 (1992).
//! - P. M. J. Harris, *Pivot selection methods of the Devex LP code*, Math.
//!   Programming 5 (1973).

// Index loops over parallel arrays are the clearest form of these kernels.
#![allow(clippy::needless_range_loop)]

use crate::limits::StopCheck;

use super::{LpModel, RowSense};

/// A basic variable may violate its bounds by this much (absolute) and
/// still count as feasible.
pub const PRIMAL_FEASIBILITY_TOLERANCE: f64 = 1e-9;

/// A nonbasic reduced cost may have the wrong sign by this much (absolute)
/// and still count as dual feasible; also the slack of Harris' first pass.
pub const DUAL_FEASIBILITY_TOLERANCE: f64 = 1e-9;

/// Pivot-row entries smaller than this in magnitude are not eligible as
/// pivots in the ratio tests.
pub const PIVOT_TOLERANCE: f64 = 1e-7;

/// A kernel column whose largest remaining entry in the elimination is
/// below this counts as dependent (the basis is repaired).
pub const SINGULARITY_TOLERANCE: f64 = 1e-10;

/// Distance of an artificial bound from the finite bound (or from 0) of a
/// variable whose reduced cost asks for an infinite bound.
pub const ARTIFICIAL_BOUND: f64 = 1e6;

/// Number of product-form updates after which the basis is factorised anew.
pub const REFACTOR_INTERVAL: usize = 64;

/// Threshold pivoting of the basis factorisation: a pivot is at least this
/// fraction of the largest entry of its column among the rows left.
pub const MARKOWITZ_THRESHOLD: f64 = 0.5;

/// Columns (of the fewest nonzeros) searched for each pivot of the basis
/// factorisation.
const MARKOWITZ_CANDIDATES: usize = 4;

/// Default limit on simplex iterations per [`DualSimplex::solve`].
pub const DEFAULT_ITERATION_LIMIT: u64 = 200_000;

/// The simplex looks at its [`StopCheck`] every this many iterations (an
/// iteration costs microseconds to milliseconds, the check nanoseconds).
pub const STOP_CHECK_ITERATIONS: u32 = 16;

/// Relative disagreement between the pivot element computed from the row
/// and from the column beyond which the factorisation is refreshed.
const PIVOT_CONSISTENCY_TOLERANCE: f64 = 1e-7;

/// Breakpoints of the ratio test ordered up front (the rest only when the
/// walk reaches them).
const BREAKPOINT_BATCH: usize = 32;

/// Smallest dual steepest-edge weight kept after an update.
const MINIMUM_WEIGHT: f64 = 1e-8;

/// A dual step `theta` at most this (absolute) is degenerate: the
/// objective does not move.
pub const DEGENERATE_STEP: f64 = 1e-12;

/// After this many degenerate dual steps in a row the costs of the nonbasic
/// columns are perturbed (once per solve), see [`COST_PERTURBATION`].
pub const STALL_ITERATIONS: u32 = 200;

/// Scale of the cost perturbation against dual degeneracy: a nonbasic
/// column's cost moves away from dual infeasibility by between half and
/// all of this times `1 + |cost|`. The costs are restored before a solve
/// returns, and an optimal answer is always optimal for them.
pub const COST_PERTURBATION: f64 = 1e-7;

/// What a solve found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SimplexStatus {
    /// Primal and dual feasible within the tolerances.
    Optimal,
    /// Infeasible, with a verified Farkas certificate.
    Infeasible,
    /// The objective is unbounded below (only with infinite bounds).
    Unbounded,
    /// The iteration limit stopped the solve; the point is not optimal.
    IterationLimit,
    /// A limit of the [`StopCheck`] given to [`DualSimplex::set_stop`]
    /// stopped the solve (looked at every [`STOP_CHECK_ITERATIONS`]
    /// iterations); the point is not optimal, the basis stays usable.
    Stopped,
    /// The method could not reach a reliable answer.
    Numerical,
}

/// A variable of the bounded form: a structural column or a row's logical.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Var {
    Column(usize),
    Logical(usize),
}

/// Where a variable is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    /// Basic, at this basis position.
    Basic(usize),
    /// Nonbasic at its lower bound (or an artificial one).
    Lower,
    /// Nonbasic at its upper bound (or an artificial one).
    Upper,
    /// Nonbasic at a value between its bounds (free, or left by the primal
    /// simplex): its reduced cost must be zero.
    Between,
}

#[derive(Debug, Clone)]
struct Row {
    terms: Vec<(usize, f64)>,
    lower: f64,
    upper: f64,
}

/// Per-variable data of one kind (columns or logicals).
#[derive(Debug, Clone, Default)]
struct Vars {
    lower: Vec<f64>,
    upper: Vec<f64>,
    value: Vec<f64>,
    reduced: Vec<f64>,
    state: Vec<State>,
    /// Whether the (nonbasic) value is an artificial bound.
    artificial: Vec<bool>,
}

impl Vars {
    fn push(&mut self, lower: f64, upper: f64, value: f64, state: State) {
        self.lower.push(lower);
        self.upper.push(upper);
        self.value.push(value);
        self.reduced.push(0.0);
        self.state.push(state);
        self.artificial.push(false);
    }

    fn retain(&mut self, keep: &[bool]) {
        fn filter<T: Copy>(values: &mut Vec<T>, keep: &[bool]) {
            let mut index = 0;
            values.retain(|_| {
                index += 1;
                keep[index - 1]
            });
        }
        filter(&mut self.lower, keep);
        filter(&mut self.upper, keep);
        filter(&mut self.value, keep);
        filter(&mut self.reduced, keep);
        filter(&mut self.state, keep);
        filter(&mut self.artificial, keep);
    }
}

/// One product-form update: `E z` replaces `z_p` by `pivot * z_p` and adds
/// `entry * z_p` to the other listed positions.
#[derive(Debug, Clone)]
struct Eta {
    position: usize,
    pivot: f64,
    entries: Vec<(usize, f64)>,
}

/// The factorised basis: a sparse LU of the kernel (Markowitz order) plus
/// etas.
#[derive(Debug, Clone)]
struct Factor {
    /// Kernel row -> model row.
    kernel_rows: Vec<usize>,
    /// Kernel column -> basis position (a structural column).
    kernel_positions: Vec<usize>,
    /// Model row -> basis position of its logical, when basic.
    logical_position: Vec<Option<usize>>,
    /// The unit lower factor `L` of the permuted kernel without its
    /// diagonal, by column and by row.
    lower_by_column: Packed,
    lower_by_row: Packed,
    /// The upper factor `U` without its diagonal, by column and by row.
    upper_by_column: Packed,
    upper_by_row: Packed,
    /// The diagonal of `U`.
    diagonal: Vec<f64>,
    /// LU row (pivot step) -> kernel row.
    permutation: Vec<usize>,
    /// LU column (pivot step) -> kernel column.
    column_order: Vec<usize>,
    etas: Vec<Eta>,
    /// Per kernel column, its entries `(row, coefficient)` in the rows whose
    /// logical is basic.
    logical_entries: Vec<Vec<(usize, f64)>>,
    /// The same entries by model row, as `(kernel column, coefficient)`, so
    /// that [`DualSimplex::btran`] visits only the rows whose dual is
    /// nonzero.
    logical_entries_by_row: Packed,
}

impl Factor {
    fn size(&self) -> usize {
        self.kernel_rows.len()
    }

    /// Solves `K z = b` (`b` indexed by kernel row, the result by kernel
    /// column), column by column over the nonzeros of the factors, so that
    /// zeros of the right-hand side are skipped.
    fn kernel_solve(&self, rhs: &[f64]) -> Vec<f64> {
        let size = self.size();
        let mut work: Vec<f64> = self.permutation.iter().map(|&row| rhs[row]).collect();
        // L y = b, forward; U z = y, backward.
        eliminate(&mut work, &self.lower_by_column, 0..size, None);
        eliminate(
            &mut work,
            &self.upper_by_column,
            (0..size).rev(),
            Some(&self.diagonal),
        );
        let mut result = vec![0.0; size];
        for (step, &column) in self.column_order.iter().enumerate() {
            result[column] = work[step];
        }
        result
    }

    /// Solves `K^T w = c` (`c` by kernel column, the result by kernel row).
    fn kernel_solve_transposed(&self, rhs: &[f64]) -> Vec<f64> {
        let size = self.size();
        let mut work: Vec<f64> = self
            .column_order
            .iter()
            .map(|&column| rhs[column])
            .collect();
        // U^T g = c, forward; L^T h = g, backward.
        eliminate(&mut work, &self.upper_by_row, 0..size, Some(&self.diagonal));
        eliminate(&mut work, &self.lower_by_row, (0..size).rev(), None);
        let mut result = vec![0.0; size];
        for (i, &row) in self.permutation.iter().enumerate() {
            result[row] = work[i];
        }
        result
    }
}

/// One triangular sweep over `work`, in the order `steps`: each step `j`
/// divides `work[j]` by `diagonal[j]` (a unit diagonal when `None`) and
/// subtracts its multiple of line `j` of `factor` from the later entries,
/// skipping zeros.
fn eliminate(
    work: &mut [f64],
    factor: &Packed,
    steps: impl Iterator<Item = usize>,
    diagonal: Option<&[f64]>,
) {
    for j in steps {
        let value = match diagonal {
            Some(diagonal) => work[j] / diagonal[j],
            None => work[j],
        };
        work[j] = value;
        if value != 0.0 {
            let (indices, values) = factor.line(j);
            for (&i, &entry) in indices.iter().zip(values) {
                work[i] -= entry * value;
            }
        }
    }
}

/// Sparse lines (columns or rows) of a matrix, packed.
#[derive(Debug, Clone, Default)]
struct Packed {
    starts: Vec<usize>,
    indices: Vec<usize>,
    values: Vec<f64>,
}

impl Packed {
    /// Packs lines given as `(line, index, value)` triplets, `lines` lines.
    fn from_triplets(lines: usize, triplets: &[(usize, usize, f64)]) -> Self {
        let mut counts = vec![0usize; lines + 1];
        for &(line, _, _) in triplets {
            counts[line + 1] += 1;
        }
        for line in 0..lines {
            counts[line + 1] += counts[line];
        }
        let mut next = counts.clone();
        let mut indices = vec![0; triplets.len()];
        let mut values = vec![0.0; triplets.len()];
        for &(line, index, value) in triplets {
            indices[next[line]] = index;
            values[next[line]] = value;
            next[line] += 1;
        }
        Packed {
            starts: counts,
            indices,
            values,
        }
    }

    fn line(&self, line: usize) -> (&[usize], &[f64]) {
        let range = self.starts[line]..self.starts[line + 1];
        (&self.indices[range.clone()], &self.values[range])
    }
}

/// The outcome of factorising a basis.
enum Factorisation {
    Done(Box<Factor>),
    /// Basis positions whose columns were dependent, and model rows that
    /// got no pivot.
    Singular {
        dropped: Vec<usize>,
        unpivoted: Vec<usize>,
    },
}

/// The pivot row of the dual simplex over the structural columns, kept
/// sparse: only the columns it touched are nonzero and reset.
struct PivotRow {
    /// Per column, its pivot-row entry `rho^T a_j`.
    alpha: Vec<f64>,
    /// The columns with a (possibly) nonzero entry.
    touched: Vec<usize>,
    is_touched: Vec<bool>,
}

impl PivotRow {
    fn new(column_count: usize) -> Self {
        PivotRow {
            alpha: vec![0.0; column_count],
            touched: Vec::new(),
            is_touched: vec![false; column_count],
        }
    }

    /// Recomputes the row as `rho^T A` over the rows' terms.
    fn compute(&mut self, rows: &[Row], rho: &[f64]) {
        for &column in &self.touched {
            self.alpha[column] = 0.0;
            self.is_touched[column] = false;
        }
        self.touched.clear();
        for (row, &multiplier) in rho.iter().enumerate() {
            if multiplier == 0.0 {
                continue;
            }
            for &(column, coefficient) in &rows[row].terms {
                self.alpha[column] += multiplier * coefficient;
                if !self.is_touched[column] {
                    self.is_touched[column] = true;
                    self.touched.push(column);
                }
            }
        }
    }
}

/// The slope `sigma alpha` of a nonbasic variable in the dual ratio test,
/// when the variable is a candidate to enter: not fixed, a pivot entry above
/// [`PIVOT_TOLERANCE`], and a reduced cost that moves towards zero.
fn ratio_slope(vars: &Vars, index: usize, alpha: f64, sigma: f64) -> Option<f64> {
    if vars.lower[index] == vars.upper[index] {
        return None;
    }
    let slope = sigma * alpha;
    if slope.abs() <= PIVOT_TOLERANCE {
        return None;
    }
    let eligible = match vars.state[index] {
        State::Basic(_) => false,
        State::Lower => slope < 0.0,
        State::Upper => slope > 0.0,
        State::Between => true,
    };
    eligible.then_some(slope)
}

impl Breakpoint {
    /// The breakpoint of candidate `var` (entry `index` of `vars`) with
    /// ratio-test slope `slope`.
    fn new(vars: &Vars, index: usize, slope: f64, var: Var) -> Self {
        let reduced = vars.reduced[index];
        let relaxed = if slope < 0.0 {
            reduced + DUAL_FEASIBILITY_TOLERANCE
        } else {
            reduced - DUAL_FEASIBILITY_TOLERANCE
        };
        let boxed = matches!(vars.state[index], State::Lower | State::Upper)
            && vars.lower[index].is_finite()
            && vars.upper[index].is_finite()
            && !vars.artificial[index];
        Breakpoint {
            ratio: (reduced / -slope).max(0.0),
            relaxed: relaxed / -slope,
            magnitude: slope.abs(),
            range: if boxed {
                vars.upper[index] - vars.lower[index]
            } else {
                f64::INFINITY
            },
            var,
        }
    }
}

/// The bound-flipping ratio test: passes the breakpoints of boxed
/// candidates (flipping them to their other bound) while the leaving row,
/// `remaining` away from its bound, stays infeasible, then chooses the
/// entering variable among the rest by Harris' rule. Returns the number of
/// breakpoints passed (the flips, `breakpoints[..start]` in ratio order)
/// and the index of the entering one; `None` when every breakpoint is
/// passed (the row proves the LP infeasible).
fn dual_ratio_test(breakpoints: &mut [Breakpoint], mut remaining: f64) -> Option<(usize, usize)> {
    // Only the first breakpoints are usually passed: order a prefix and the
    // rest only when the walk reaches it.
    let by_ratio = |a: &Breakpoint, b: &Breakpoint| a.ratio.total_cmp(&b.ratio);
    let mut ordered = breakpoints.len().min(BREAKPOINT_BATCH);
    if ordered < breakpoints.len() {
        breakpoints.select_nth_unstable_by(ordered, by_ratio);
    }
    breakpoints[..ordered].sort_unstable_by(by_ratio);
    let mut start = 0;
    while start < breakpoints.len() {
        if start == ordered {
            breakpoints[ordered..].sort_unstable_by(by_ratio);
            ordered = breakpoints.len();
        }
        let point = &breakpoints[start];
        let after = remaining - point.magnitude * point.range;
        if !after.is_finite() || after <= PRIMAL_FEASIBILITY_TOLERANCE {
            break;
        }
        remaining = after;
        start += 1;
    }
    if start == breakpoints.len() {
        return None;
    }
    let theta_max = breakpoints[start..]
        .iter()
        .map(|point| point.relaxed)
        .fold(f64::INFINITY, f64::min);
    let mut chosen = start;
    // Every breakpoint from `start` on has a ratio at least that of `start`
    // (the unordered tail lies above the ordered prefix).
    for (index, point) in breakpoints.iter().enumerate().skip(start) {
        if point.ratio <= theta_max && point.magnitude > breakpoints[chosen].magnitude {
            chosen = index;
        }
    }
    Some((start, chosen))
}

/// The kernel of a basis, gathered for factorisation.
struct Kernel {
    /// Model row -> basis position of its logical, when basic.
    logical_position: Vec<Option<usize>>,
    /// Kernel column -> basis position (a structural column).
    positions: Vec<usize>,
    /// Kernel row -> model row.
    rows: Vec<usize>,
    /// Kernel column -> model column.
    columns: Vec<usize>,
    /// Row-major `rows.len() x positions.len()`.
    matrix: Vec<f64>,
}

/// Markowitz elimination with threshold pivoting on a dense working copy of
/// a kernel: each step takes, among the few ([`MARKOWITZ_CANDIDATES`])
/// active columns with the fewest nonzeros, the entry within
/// [`MARKOWITZ_THRESHOLD`] of its column's largest that minimises
/// `(row count - 1) (column count - 1)`, which keeps the factors sparse
/// (most basis columns of these LPs have a handful of entries).
///
/// The values live in the dense copy, but every column also lists the rows
/// where it has (or had) a nonzero, so that the column scans of a step (the
/// pivot search and the pivot column) visit those rows only instead of the
/// whole height through a row-major matrix.
struct Elimination {
    height: usize,
    width: usize,
    /// Row-major `height x width`; its active part is the Schur complement.
    matrix: Vec<f64>,
    /// Nonzeros per row and per column of the active part.
    row_count: Vec<usize>,
    column_count: Vec<usize>,
    /// Per column, the rows where it has a nonzero (a superset: rows
    /// pivoted since, entries cancelled to zero and repeated rows are
    /// skipped by the scans and dropped when the column is searched).
    column_rows: Vec<Vec<usize>>,
    row_active: Vec<bool>,
    column_active: Vec<bool>,
    /// Kernel row or column -> the step that pivoted it.
    row_step: Vec<usize>,
    column_step: Vec<usize>,
    /// Step -> kernel row, and step -> kernel column.
    permutation: Vec<usize>,
    column_order: Vec<usize>,
    /// Kernel columns found dependent, in the order found.
    dropped: Vec<usize>,
    /// `(kernel row, step, multiplier)` and `(step, kernel column, value)`.
    lower_entries: Vec<(usize, usize, f64)>,
    upper_entries: Vec<(usize, usize, f64)>,
    /// The pivots, by step.
    diagonal: Vec<f64>,
    /// Scratch: the pivot row's active entries, the pivot column's active
    /// rows, the candidate columns.
    pivot_row: Vec<(usize, f64)>,
    pivot_column: Vec<usize>,
    candidates: Vec<usize>,
}

impl Elimination {
    fn new(matrix: Vec<f64>, height: usize, width: usize) -> Self {
        let mut row_count = vec![0usize; height];
        let mut column_count = vec![0usize; width];
        let mut column_rows = vec![Vec::new(); width];
        for row in 0..height {
            for column in 0..width {
                if matrix[row * width + column] != 0.0 {
                    row_count[row] += 1;
                    column_count[column] += 1;
                    column_rows[column].push(row);
                }
            }
        }
        Elimination {
            height,
            width,
            matrix,
            row_count,
            column_count,
            column_rows,
            row_active: vec![true; height],
            column_active: vec![true; width],
            row_step: vec![usize::MAX; height],
            column_step: vec![usize::MAX; width],
            permutation: Vec::with_capacity(height),
            column_order: Vec::with_capacity(width),
            dropped: Vec::new(),
            lower_entries: Vec::new(),
            upper_entries: Vec::new(),
            diagonal: Vec::with_capacity(height),
            pivot_row: Vec::new(),
            pivot_column: Vec::new(),
            candidates: Vec::with_capacity(MARKOWITZ_CANDIDATES + 1),
        }
    }

    /// Pivots until every row has a pivot or no active column is left;
    /// columns without an acceptable pivot, and those left over, are
    /// dropped as dependent.
    fn run(&mut self) {
        while self.permutation.len() < self.height {
            self.collect_candidates();
            if self.candidates.is_empty() {
                break;
            }
            match self.choose_pivot() {
                Some((row, column)) => self.pivot_on(row, column),
                None => {
                    // Every candidate column is (numerically) zero on the
                    // active rows: dependent on the pivoted ones.
                    for &column in &self.candidates {
                        self.column_active[column] = false;
                        self.dropped.push(column);
                    }
                }
            }
        }
        for column in 0..self.width {
            if self.column_active[column] {
                self.dropped.push(column);
            }
        }
    }

    /// The active columns with the fewest nonzeros, fewest first.
    fn collect_candidates(&mut self) {
        self.candidates.clear();
        for column in 0..self.width {
            if !self.column_active[column] {
                continue;
            }
            let position = self
                .candidates
                .iter()
                .position(|&other| self.column_count[column] < self.column_count[other])
                .unwrap_or(self.candidates.len());
            if position < MARKOWITZ_CANDIDATES {
                self.candidates.insert(position, column);
                self.candidates.truncate(MARKOWITZ_CANDIDATES);
            }
        }
    }

    /// The acceptable entry of the candidate columns with the least
    /// Markowitz cost, as `(row, column)`: on ties the earlier candidate
    /// and, within a column, the lower row (the first found by a scan of
    /// the candidates in order and each column's rows in ascending order).
    /// Drops the pivoted rows from the candidates' row lists.
    fn choose_pivot(&mut self) -> Option<(usize, usize)> {
        let width = self.width;
        let mut best: Option<(usize, usize, usize)> = None;
        for &column in &self.candidates {
            let row_active = &self.row_active;
            let rows = &mut self.column_rows[column];
            rows.retain(|&row| row_active[row]);
            let matrix = &self.matrix;
            let largest = rows
                .iter()
                .map(|&row| matrix[row * width + column].abs())
                .fold(0.0f64, f64::max);
            if largest < SINGULARITY_TOLERANCE {
                continue;
            }
            let mut in_column: Option<(usize, usize)> = None;
            for &row in rows.iter() {
                let value = matrix[row * width + column].abs();
                if value < SINGULARITY_TOLERANCE || value < MARKOWITZ_THRESHOLD * largest {
                    continue;
                }
                let cost = (self.row_count[row] - 1) * (self.column_count[column] - 1);
                if in_column.is_none_or(|(known_row, known)| (cost, row) < (known, known_row)) {
                    in_column = Some((row, cost));
                }
            }
            if let Some((row, cost)) = in_column {
                if best.is_none_or(|(_, _, known)| cost < known) {
                    best = Some((row, column, cost));
                }
            }
        }
        best.map(|(row, column, _)| (row, column))
    }

    /// One elimination step on the pivot `(pivot_at_row, pivot_at_column)`:
    /// records the row of `U` and the column of `L`, and updates the Schur
    /// complement and the nonzero counts.
    fn pivot_on(&mut self, pivot_at_row: usize, pivot_at_column: usize) {
        let width = self.width;
        let step = self.permutation.len();
        self.permutation.push(pivot_at_row);
        self.column_order.push(pivot_at_column);
        self.row_step[pivot_at_row] = step;
        self.column_step[pivot_at_column] = step;
        self.row_active[pivot_at_row] = false;
        self.column_active[pivot_at_column] = false;
        let matrix = &mut self.matrix;
        let pivot = matrix[pivot_at_row * width + pivot_at_column];
        self.diagonal.push(pivot);
        let column_active = &self.column_active;
        self.pivot_row.clear();
        self.pivot_row.extend(
            (0..width)
                .filter(|&column| column_active[column])
                .map(|column| (column, matrix[pivot_at_row * width + column]))
                .filter(|&(_, value)| value != 0.0),
        );
        for &(column, value) in &self.pivot_row {
            self.upper_entries.push((step, column, value));
            self.column_count[column] -= 1;
        }
        let row_active = &self.row_active;
        self.pivot_column.clear();
        self.pivot_column.extend(
            std::mem::take(&mut self.column_rows[pivot_at_column])
                .into_iter()
                .filter(|&row| row_active[row])
                .filter(|&row| matrix[row * width + pivot_at_column] != 0.0),
        );
        // In ascending row order and once each, as a scan of the column.
        self.pivot_column.sort_unstable();
        self.pivot_column.dedup();
        for &row in &self.pivot_column {
            let factor = matrix[row * width + pivot_at_column] / pivot;
            matrix[row * width + pivot_at_column] = 0.0;
            self.row_count[row] -= 1;
            self.lower_entries.push((row, step, factor));
            for &(column, above) in &self.pivot_row {
                let entry = &mut matrix[row * width + column];
                if *entry == 0.0 {
                    self.row_count[row] += 1;
                    self.column_count[column] += 1;
                    self.column_rows[column].push(row);
                }
                *entry -= factor * above;
            }
        }
    }
}

/// A breakpoint of the dual ratio test.
struct Breakpoint {
    /// `d_j / -slope_j`, at least 0.
    ratio: f64,
    /// The same with the dual feasibility tolerance (Harris).
    relaxed: f64,
    /// `|slope_j|`, the pivot-row entry's magnitude.
    magnitude: f64,
    /// `up_j - lo_j` of a boxed nonbasic variable, else infinite.
    range: f64,
    var: Var,
}

/// How a phase ended.
enum Phase {
    Optimal,
    Infeasible { row_ray: Vec<f64> },
    Unbounded,
    IterationLimit,
    Stopped,
    Numerical,
}

/// The state of a [`DualSimplex`] apart from its rows, columns and costs:
/// bounds, basis, values, duals and factorisation. Restoring it undoes bound
/// changes and the solves since it was taken (used to probe a fixing).
#[derive(Debug, Clone)]
pub struct Snapshot {
    structural: Vars,
    logical: Vars,
    basis: Vec<Var>,
    weights: Vec<f64>,
    factor: Option<Factor>,
    values_stale: bool,
    status: Option<SimplexStatus>,
    column_removals: u64,
}

/// A bounded revised dual simplex, re-solvable after edits. See the module
/// documentation for the method.
#[derive(Debug, Clone)]
pub struct DualSimplex {
    costs: Vec<f64>,
    /// Per column, `(row, coefficient)`.
    columns: Vec<Vec<(usize, f64)>>,
    rows: Vec<Row>,
    structural: Vars,
    logical: Vars,
    basis: Vec<Var>,
    weights: Vec<f64>,
    factor: Option<Factor>,
    /// Basic values must be recomputed before the next iteration.
    values_stale: bool,
    iteration_limit: u64,
    iterations: u64,
    total_iterations: u64,
    /// The time, interrupt and memory limits (none by default).
    stop: StopCheck,
    status: Option<SimplexStatus>,
    /// The verified Farkas ray of the last infeasible solve.
    ray: Option<Vec<f64>>,
    /// Number of [`DualSimplex::remove_columns`] calls that removed
    /// columns (a snapshot from before one cannot be restored).
    column_removals: u64,
    /// The true costs while they are perturbed (only within a solve).
    true_costs: Option<Vec<f64>>,
    /// Whether the costs were perturbed in the current solve.
    perturbed: bool,
    /// Degenerate steps in a row before the perturbation.
    stall_iterations: u32,
}

impl Default for DualSimplex {
    fn default() -> Self {
        Self::new()
    }
}

fn sense_bounds(sense: RowSense, rhs: f64) -> (f64, f64) {
    match sense {
        RowSense::GreaterEqual => (rhs, f64::INFINITY),
        RowSense::LessEqual => (f64::NEG_INFINITY, rhs),
        RowSense::Equal => (rhs, rhs),
    }
}

/// Where a nonbasic variable with reduced cost `reduced` goes: the state,
/// the value and whether the value is artificial.
fn placement(lower: f64, upper: f64, reduced: f64) -> (State, f64, bool) {
    if lower == upper {
        return (State::Lower, lower, false);
    }
    if lower.is_infinite() && upper.is_infinite() && reduced.abs() <= DUAL_FEASIBILITY_TOLERANCE {
        return (State::Between, 0.0, false);
    }
    let wants_lower = reduced > 0.0 || (reduced == 0.0 && lower.is_finite());
    if wants_lower {
        if lower.is_finite() {
            (State::Lower, lower, false)
        } else {
            let base = if upper.is_finite() { upper } else { 0.0 };
            (State::Lower, base - ARTIFICIAL_BOUND, true)
        }
    } else if upper.is_finite() {
        (State::Upper, upper, false)
    } else {
        let base = if lower.is_finite() { lower } else { 0.0 };
        (State::Upper, base + ARTIFICIAL_BOUND, true)
    }
}

/// The minimum of `coefficient * value` over `lower <= value <= upper`
/// (`-inf` when unbounded; 0 for a zero coefficient).
fn box_minimum(coefficient: f64, lower: f64, upper: f64) -> f64 {
    if coefficient > 0.0 {
        coefficient * lower
    } else if coefficient < 0.0 {
        coefficient * upper
    } else {
        0.0
    }
}

/// Sign-corrects a row dual: `>= 0` on a `>=` row, `<= 0` on a `<=` row.
pub fn sign_corrected(sense: RowSense, dual: f64) -> f64 {
    match sense {
        RowSense::GreaterEqual => dual.max(0.0),
        RowSense::LessEqual => dual.min(0.0),
        RowSense::Equal => dual,
    }
}

/// The Lagrangian (weak-duality) bound of `model` at row duals `duals`:
///
/// ```text
/// L(y) = sum_i y_i rhs_i + sum_j min(r_j lo_j, r_j up_j),   r = c - A^T y,
/// ```
///
/// after sign-correcting each `y_i` for its row's sense
/// ([`sign_corrected`]). It is a lower bound on the model's optimum for
/// **any** `y` (up to floating-point rounding of the sum itself), so an
/// inexact dual can only weaken it, never make it wrong. `-inf` when a
/// reduced cost asks for an infinite bound.
///
/// # Complexity
/// `O(nnz(A) + columns)`.
pub fn safe_bound(model: &LpModel, duals: &[f64]) -> f64 {
    lagrangian(
        model,
        duals,
        |column| (model.lower[column], model.upper[column]),
        true,
    )
    .0
}

/// The Lagrangian of `model` at sign-corrected row duals `duals` with
/// column bounds `bounds` and (when `with_costs` is false) zero costs: its
/// value and the reduced costs `c - A^T y`. With zero costs and a ray for
/// `duals`, a positive value is a Farkas certificate of infeasibility.
pub fn lagrangian(
    model: &LpModel,
    duals: &[f64],
    bounds: impl Fn(usize) -> (f64, f64),
    with_costs: bool,
) -> (f64, Vec<f64>) {
    let mut reduced = if with_costs {
        model.costs.clone()
    } else {
        vec![0.0; model.column_count()]
    };
    let mut value = 0.0;
    for (row, &dual) in model.rows.iter().zip(duals) {
        let dual = sign_corrected(row.sense, dual);
        if dual == 0.0 {
            continue;
        }
        value += dual * row.rhs;
        for &(column, coefficient) in &row.terms {
            reduced[column] -= dual * coefficient;
        }
    }
    for (column, &cost) in reduced.iter().enumerate() {
        let (lower, upper) = bounds(column);
        value += box_minimum(cost, lower, upper);
    }
    (value, reduced)
}

impl DualSimplex {
    /// An empty problem (no rows, no columns).
    pub fn new() -> Self {
        DualSimplex {
            costs: Vec::new(),
            columns: Vec::new(),
            rows: Vec::new(),
            structural: Vars::default(),
            logical: Vars::default(),
            basis: Vec::new(),
            weights: Vec::new(),
            factor: None,
            values_stale: true,
            iteration_limit: DEFAULT_ITERATION_LIMIT,
            stall_iterations: STALL_ITERATIONS,
            iterations: 0,
            total_iterations: 0,
            stop: StopCheck::never(),
            status: None,
            ray: None,
            column_removals: 0,
            true_costs: None,
            perturbed: false,
        }
    }

    /// The problem of an [`LpModel`].
    pub fn from_model(model: &LpModel) -> Self {
        let mut simplex = Self::new();
        for column in 0..model.column_count() {
            simplex.add_column(
                model.costs[column],
                model.lower[column],
                model.upper[column],
                &[],
            );
        }
        for row in &model.rows {
            simplex.add_row(&row.terms, row.sense, row.rhs);
        }
        simplex
    }

    /// Sets the iteration limit per solve (default
    /// [`DEFAULT_ITERATION_LIMIT`]).
    pub fn with_iteration_limit(mut self, limit: u64) -> Self {
        self.iteration_limit = limit;
        self
    }

    /// Sets the number of degenerate dual steps in a row after which the
    /// costs are perturbed (default [`STALL_ITERATIONS`]; 0 perturbs at the
    /// start of every solve).
    pub fn with_stall_iterations(mut self, steps: u32) -> Self {
        self.stall_iterations = steps;
        self
    }

    /// The limit that stopped the last solve with
    /// [`SimplexStatus::Stopped`], if one did.
    pub fn stopped_by(&self) -> Option<crate::solution::Status> {
        self.stop.reached()
    }

    /// Sets the limits the iterations look at (every
    /// [`STOP_CHECK_ITERATIONS`]); a limit reached ends the solve with
    /// [`SimplexStatus::Stopped`].
    pub fn set_stop(&mut self, stop: StopCheck) {
        self.stop = stop.with_interval(STOP_CHECK_ITERATIONS);
    }

    /// Number of rows.
    pub fn row_count(&self) -> usize {
        self.rows.len()
    }

    /// Number of columns.
    pub fn column_count(&self) -> usize {
        self.costs.len()
    }

    /// Simplex iterations of the last solve.
    pub fn iterations(&self) -> u64 {
        self.iterations
    }

    /// Simplex iterations over the lifetime of the problem.
    pub fn total_iterations(&self) -> u64 {
        self.total_iterations
    }

    /// Adds a column with cost, bounds (`lower` finite or `-inf`, `upper`
    /// finite or `+inf`, `lower <= upper`) and `(row, coefficient)` entries
    /// in existing rows; it enters nonbasic at the bound its reduced cost
    /// asks for. Returns its index.
    pub fn add_column(
        &mut self,
        cost: f64,
        lower: f64,
        upper: f64,
        terms: &[(usize, f64)],
    ) -> usize {
        let column = self.costs.len();
        self.costs.push(cost);
        let mut entries = Vec::with_capacity(terms.len());
        let mut reduced = cost;
        for &(row, coefficient) in terms {
            if coefficient == 0.0 {
                continue;
            }
            entries.push((row, coefficient));
            self.rows[row].terms.push((column, coefficient));
            reduced -= coefficient * self.logical.reduced[row];
        }
        self.columns.push(entries);
        let (state, value, artificial) = placement(lower, upper, reduced);
        self.structural.push(lower, upper, value, state);
        self.structural.reduced[column] = reduced;
        self.structural.artificial[column] = artificial;
        if value != 0.0 && !self.columns[column].is_empty() {
            self.values_stale = true;
        }
        self.status = None;
        column
    }

    /// Adds a row `terms (sense) rhs` over existing columns; its logical
    /// enters the basis. Returns its index.
    pub fn add_row(&mut self, terms: &[(usize, f64)], sense: RowSense, rhs: f64) -> usize {
        let row = self.rows.len();
        let (lower, upper) = sense_bounds(sense, rhs);
        let mut kept = Vec::with_capacity(terms.len());
        let mut activity = 0.0;
        for &(column, coefficient) in terms {
            if coefficient == 0.0 {
                continue;
            }
            kept.push((column, coefficient));
            self.columns[column].push((row, coefficient));
            activity += coefficient * self.structural.value[column];
        }
        self.rows.push(Row {
            terms: kept,
            lower,
            upper,
        });
        let position = self.basis.len();
        self.basis.push(Var::Logical(row));
        self.weights.push(1.0);
        self.logical
            .push(lower, upper, activity, State::Basic(position));
        // The factor lists the kernel columns' entries per row: rebuild.
        self.factor = None;
        self.status = None;
        row
    }

    /// Removes rows (indices into the current rows; the others keep their
    /// order). Removed rows whose logical was nonbasic take a basic column
    /// with them; the next solve repairs the basis.
    pub fn remove_rows(&mut self, rows: &[usize]) {
        if rows.is_empty() {
            return;
        }
        let count = self.rows.len();
        let mut keep = vec![true; count];
        for &row in rows {
            keep[row] = false;
        }
        let mut new_index = vec![None; count];
        let mut next = 0;
        for row in 0..count {
            if keep[row] {
                new_index[row] = Some(next);
                next += 1;
            }
        }
        let mut basis = Vec::with_capacity(self.basis.len());
        let mut weights = Vec::with_capacity(self.basis.len());
        for (position, &var) in self.basis.iter().enumerate() {
            match var {
                Var::Logical(row) => {
                    if let Some(index) = new_index[row] {
                        basis.push(Var::Logical(index));
                        weights.push(self.weights[position]);
                    }
                }
                Var::Column(_) => {
                    basis.push(var);
                    weights.push(self.weights[position]);
                }
            }
        }
        let mut index = 0;
        self.rows.retain(|_| {
            index += 1;
            keep[index - 1]
        });
        self.logical.retain(&keep);
        for entries in &mut self.columns {
            entries.retain(|&(row, _)| keep[row]);
            for entry in entries.iter_mut() {
                entry.0 = new_index[entry.0].unwrap_or(0);
            }
        }
        self.basis = basis;
        self.weights = weights;
        self.renumber_basis();
        self.factor = None;
        self.values_stale = true;
        self.status = None;
    }

    /// Removes the listed columns that are nonbasic at the value 0 (the
    /// others stay) and renumbers the rest in order. The basis, its
    /// factorisation, the values and the duals stay as they were (a column
    /// at 0 outside the basis takes part in none of them), so an optimal
    /// solve stays optimal for the smaller problem. Returns, per column
    /// before the removal, its new index (`None`: removed). A
    /// [`Snapshot`] taken before cannot be restored afterwards.
    pub fn remove_columns(&mut self, columns: &[usize]) -> Vec<Option<usize>> {
        let count = self.costs.len();
        let mut keep = vec![true; count];
        for &column in columns {
            let removable = !matches!(self.structural.state[column], State::Basic(_))
                && self.structural.value[column] == 0.0;
            if removable {
                keep[column] = false;
            }
        }
        let mut new_index = vec![None; count];
        let mut next = 0;
        for column in 0..count {
            if keep[column] {
                new_index[column] = Some(next);
                next += 1;
            }
        }
        if next == count {
            return new_index;
        }
        let mut index = 0;
        self.costs.retain(|_| {
            index += 1;
            keep[index - 1]
        });
        let mut index = 0;
        self.columns.retain(|_| {
            index += 1;
            keep[index - 1]
        });
        self.structural.retain(&keep);
        for row in &mut self.rows {
            row.terms.retain(|&(column, _)| keep[column]);
            for term in row.terms.iter_mut() {
                term.0 = new_index[term.0].unwrap_or(0);
            }
        }
        for var in &mut self.basis {
            if let Var::Column(column) = var {
                *column = new_index[*column].expect("basic columns are kept");
            }
        }
        self.column_removals += 1;
        new_index
    }

    /// Changes a column's bounds.
    pub fn set_bounds(&mut self, column: usize, lower: f64, upper: f64) {
        if self.structural.lower[column] == lower && self.structural.upper[column] == upper {
            return;
        }
        self.structural.lower[column] = lower;
        self.structural.upper[column] = upper;
        if !matches!(self.structural.state[column], State::Basic(_)) {
            let (state, value, artificial) =
                placement(lower, upper, self.structural.reduced[column]);
            self.structural.state[column] = state;
            self.structural.artificial[column] = artificial;
            if value != self.structural.value[column] {
                self.structural.value[column] = value;
                self.values_stale = true;
            }
        }
        self.status = None;
    }

    /// Takes a [`Snapshot`] of the current state.
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            structural: self.structural.clone(),
            logical: self.logical.clone(),
            basis: self.basis.clone(),
            weights: self.weights.clone(),
            factor: self.factor.clone(),
            values_stale: self.values_stale,
            status: self.status,
            column_removals: self.column_removals,
        }
    }

    /// Restores a [`Snapshot`] taken with the same rows. Columns added
    /// since stay, nonbasic at the bound their reduced cost (at the restored
    /// duals) asks for. Returns false (and changes nothing) when rows were
    /// added or removed since, or columns removed.
    pub fn restore(&mut self, snapshot: Snapshot) -> bool {
        let old_columns = snapshot.structural.state.len();
        if old_columns > self.costs.len()
            || snapshot.logical.state.len() != self.rows.len()
            || snapshot.column_removals != self.column_removals
        {
            return false;
        }
        let added = old_columns..self.costs.len();
        let added_bounds: Vec<(f64, f64)> = added
            .clone()
            .map(|column| (self.structural.lower[column], self.structural.upper[column]))
            .collect();
        self.structural = snapshot.structural;
        self.logical = snapshot.logical;
        self.basis = snapshot.basis;
        self.weights = snapshot.weights;
        self.factor = snapshot.factor;
        self.values_stale = snapshot.values_stale;
        self.status = snapshot.status;
        for (column, (lower, upper)) in added.zip(added_bounds) {
            let mut reduced = self.costs[column];
            for &(row, coefficient) in &self.columns[column] {
                reduced -= coefficient * self.logical.reduced[row];
            }
            let (state, value, artificial) = placement(lower, upper, reduced);
            self.structural.push(lower, upper, value, state);
            self.structural.reduced[column] = reduced;
            self.structural.artificial[column] = artificial;
            if value != 0.0 {
                self.values_stale = true;
                self.status = None;
            }
            if Self::dual_infeasible(&self.structural, column, DUAL_FEASIBILITY_TOLERANCE) {
                self.status = None;
            }
        }
        true
    }

    /// A column's bounds.
    pub fn bounds(&self, column: usize) -> (f64, f64) {
        (self.structural.lower[column], self.structural.upper[column])
    }

    /// Column values of the last solve.
    pub fn values(&self) -> &[f64] {
        &self.structural.value
    }

    /// Row duals of the last solve (signs as in the module documentation).
    pub fn row_duals(&self) -> &[f64] {
        &self.logical.reduced
    }

    /// Reduced costs `c - A^T y` of the last solve.
    pub fn reduced_costs(&self) -> &[f64] {
        &self.structural.reduced
    }

    /// The objective `c^T x` at the current point.
    pub fn objective(&self) -> f64 {
        self.costs
            .iter()
            .zip(&self.structural.value)
            .map(|(cost, value)| cost * value)
            .sum()
    }

    /// After an infeasible solve: the row-dual direction (unit maximum norm)
    /// whose Lagrangian slope over this problem's bounds is positive
    /// ([`DualSimplex::farkas_slope`]).
    pub fn infeasibility_ray(&self) -> Option<&[f64]> {
        self.ray.as_deref()
    }

    /// The status of the last solve, `None` after an edit.
    pub fn status(&self) -> Option<SimplexStatus> {
        self.status
    }

    /// The Lagrangian bound at the current row duals over this problem's
    /// own rows and bounds (see [`safe_bound`]).
    pub fn safe_bound(&self) -> f64 {
        self.row_lagrangian(self.costs.clone(), &self.logical.reduced)
    }

    /// `sum_rows min over the row's range of y_i * activity + sum_cols min
    /// over the column's bounds of r_j * x_j` with `r = start - A^T y`, after
    /// dropping multiplier entries of the wrong sign for their row (a free
    /// row gets multiplier 0). With `start` the costs this is the Lagrangian
    /// bound; with zeros, the Farkas slope of the direction `y`.
    fn row_lagrangian(&self, mut reduced: Vec<f64>, multipliers: &[f64]) -> f64 {
        let mut total = 0.0;
        for (row, data) in self.rows.iter().enumerate() {
            let mut value = multipliers[row];
            if data.upper.is_infinite() {
                value = value.max(0.0);
            }
            if data.lower.is_infinite() {
                value = value.min(0.0);
            }
            if value == 0.0 {
                continue;
            }
            total += box_minimum(value, data.lower, data.upper);
            for &(column, coefficient) in &data.terms {
                reduced[column] -= value * coefficient;
            }
        }
        for (column, &value) in reduced.iter().enumerate() {
            total += box_minimum(
                value,
                self.structural.lower[column],
                self.structural.upper[column],
            );
        }
        total
    }

    // ----- variable access -------------------------------------------------

    fn vars(&self, var: Var) -> (&Vars, usize) {
        match var {
            Var::Column(index) => (&self.structural, index),
            Var::Logical(index) => (&self.logical, index),
        }
    }

    fn vars_mut(&mut self, var: Var) -> (&mut Vars, usize) {
        match var {
            Var::Column(index) => (&mut self.structural, index),
            Var::Logical(index) => (&mut self.logical, index),
        }
    }

    fn value(&self, var: Var) -> f64 {
        let (vars, index) = self.vars(var);
        vars.value[index]
    }

    fn bounds_of(&self, var: Var) -> (f64, f64) {
        let (vars, index) = self.vars(var);
        (vars.lower[index], vars.upper[index])
    }

    fn cost(&self, var: Var) -> f64 {
        match var {
            Var::Column(index) => self.costs[index],
            Var::Logical(_) => 0.0,
        }
    }

    fn renumber_basis(&mut self) {
        for (position, &var) in self.basis.clone().iter().enumerate() {
            let (vars, index) = self.vars_mut(var);
            vars.state[index] = State::Basic(position);
            vars.artificial[index] = false;
        }
    }

    /// The column of a variable as a dense row-space vector.
    fn dense_column(&self, var: Var) -> Vec<f64> {
        let mut column = vec![0.0; self.rows.len()];
        match var {
            Var::Column(index) => {
                for &(row, coefficient) in &self.columns[index] {
                    column[row] = coefficient;
                }
            }
            Var::Logical(row) => column[row] = -1.0,
        }
        column
    }

    // ----- factorisation ---------------------------------------------------

    /// Factorises the basis: gathers the kernel, eliminates it in Markowitz
    /// order with threshold pivoting, and packs the factors; or names the
    /// dependent basis positions and the rows left without a pivot.
    fn factorise(&self) -> Factorisation {
        let kernel = self.kernel();
        let height = kernel.rows.len();
        let width = kernel.positions.len();
        let mut elimination = Elimination::new(kernel.matrix, height, width);
        elimination.run();
        if !elimination.dropped.is_empty() || elimination.permutation.len() < height {
            let dropped = elimination
                .dropped
                .iter()
                .map(|&column| kernel.positions[column])
                .collect();
            let unpivoted = (0..height)
                .filter(|&row| elimination.row_active[row])
                .map(|kernel_row| kernel.rows[kernel_row])
                .collect();
            return Factorisation::Singular { dropped, unpivoted };
        }
        // In step order: L below the diagonal, U above it.
        let lower: Vec<(usize, usize, f64)> = elimination
            .lower_entries
            .into_iter()
            .map(|(row, step, value)| (elimination.row_step[row], step, value))
            .collect();
        let upper: Vec<(usize, usize, f64)> = elimination
            .upper_entries
            .into_iter()
            .map(|(step, column, value)| (step, elimination.column_step[column], value))
            .collect();
        let transpose = |triplets: &[(usize, usize, f64)]| -> Vec<(usize, usize, f64)> {
            triplets
                .iter()
                .map(|&(row, column, value)| (column, row, value))
                .collect()
        };
        let lower_by_row = Packed::from_triplets(height, &lower);
        let upper_by_row = Packed::from_triplets(height, &upper);
        let lower_by_column = Packed::from_triplets(height, &transpose(&lower));
        let upper_by_column = Packed::from_triplets(height, &transpose(&upper));
        let logical_position = kernel.logical_position;
        let logical_entries: Vec<Vec<(usize, f64)>> = kernel
            .columns
            .iter()
            .map(|&column| {
                self.columns[column]
                    .iter()
                    .filter(|&&(row, _)| logical_position[row].is_some())
                    .copied()
                    .collect()
            })
            .collect();
        // Kernel columns in order, each column's rows ascending: every row's
        // line lists its kernel columns in order, so the row-wise sums of
        // `btran` add the same terms in the same order as a column-wise one.
        let by_row: Vec<(usize, usize, f64)> = logical_entries
            .iter()
            .enumerate()
            .flat_map(|(index, entries)| {
                entries
                    .iter()
                    .map(move |&(row, coefficient)| (row, index, coefficient))
            })
            .collect();
        let logical_entries_by_row = Packed::from_triplets(self.rows.len(), &by_row);
        Factorisation::Done(Box::new(Factor {
            lower_by_column,
            lower_by_row,
            upper_by_column,
            upper_by_row,
            diagonal: elimination.diagonal,
            kernel_rows: kernel.rows,
            kernel_positions: kernel.positions,
            logical_position,
            permutation: elimination.permutation,
            column_order: elimination.column_order,
            etas: Vec::new(),
            logical_entries,
            logical_entries_by_row,
        }))
    }

    /// The kernel of the basis: the rows whose logical is nonbasic times the
    /// basic structural columns, densely.
    fn kernel(&self) -> Kernel {
        let row_count = self.rows.len();
        let mut logical_position = vec![None; row_count];
        let mut positions = Vec::new();
        for (position, &var) in self.basis.iter().enumerate() {
            match var {
                Var::Logical(row) => logical_position[row] = Some(position),
                Var::Column(_) => positions.push(position),
            }
        }
        let rows: Vec<usize> = (0..row_count)
            .filter(|&row| logical_position[row].is_none())
            .collect();
        let mut row_in_kernel = vec![None; row_count];
        for (index, &row) in rows.iter().enumerate() {
            row_in_kernel[row] = Some(index);
        }
        let columns: Vec<usize> = positions
            .iter()
            .map(|&position| match self.basis[position] {
                Var::Column(column) => column,
                Var::Logical(_) => unreachable!("kernel positions hold structural columns"),
            })
            .collect();
        let width = positions.len();
        let mut matrix = vec![0.0; rows.len() * width];
        for (column_index, &column) in columns.iter().enumerate() {
            for &(row, coefficient) in &self.columns[column] {
                if let Some(kernel_row) = row_in_kernel[row] {
                    matrix[kernel_row * width + column_index] = coefficient;
                }
            }
        }
        Kernel {
            logical_position,
            positions,
            rows,
            columns,
            matrix,
        }
    }

    /// Factorises the basis, repairing it when singular. Returns whether the
    /// basis changed.
    fn refactor(&mut self) -> bool {
        let mut repaired = false;
        for _ in 0..4 {
            match self.factorise() {
                Factorisation::Done(factor) => {
                    self.factor = Some(*factor);
                    if repaired {
                        self.weights = vec![1.0; self.basis.len()];
                    }
                    return repaired;
                }
                Factorisation::Singular { dropped, unpivoted } => {
                    repaired = true;
                    let mut free_positions = Vec::new();
                    for &position in &dropped {
                        let var = self.basis[position];
                        let (lower, upper) = self.bounds_of(var);
                        let value = self.value(var);
                        let to_lower = if lower.is_finite() && upper.is_finite() {
                            value - lower <= upper - value
                        } else {
                            lower.is_finite()
                        };
                        let (state, bound) = if to_lower && lower.is_finite() {
                            (State::Lower, lower)
                        } else if upper.is_finite() {
                            (State::Upper, upper)
                        } else {
                            (State::Between, 0.0)
                        };
                        let (vars, index) = self.vars_mut(var);
                        vars.state[index] = state;
                        vars.value[index] = bound;
                        vars.artificial[index] = false;
                        free_positions.push(position);
                    }
                    free_positions.sort_unstable();
                    let mut rows = unpivoted.into_iter();
                    let mut removed = Vec::new();
                    for &position in &free_positions {
                        match rows.next() {
                            Some(row) => self.basis[position] = Var::Logical(row),
                            None => removed.push(position),
                        }
                    }
                    for row in rows {
                        self.basis.push(Var::Logical(row));
                    }
                    for &position in removed.iter().rev() {
                        self.basis.remove(position);
                    }
                    self.weights = vec![1.0; self.basis.len()];
                    self.renumber_basis();
                    self.values_stale = true;
                }
            }
        }
        // Could not factorise: fall back to the slack basis.
        self.slack_basis();
        if let Factorisation::Done(factor) = self.factorise() {
            self.factor = Some(*factor);
        }
        true
    }

    /// Makes every logical basic and every column nonbasic.
    fn slack_basis(&mut self) {
        for column in 0..self.costs.len() {
            let (state, value, artificial) = placement(
                self.structural.lower[column],
                self.structural.upper[column],
                self.costs[column],
            );
            self.structural.state[column] = state;
            self.structural.value[column] = value;
            self.structural.artificial[column] = artificial;
        }
        self.basis = (0..self.rows.len()).map(Var::Logical).collect();
        self.weights = vec![1.0; self.basis.len()];
        self.renumber_basis();
        self.factor = None;
        self.values_stale = true;
    }

    fn factor(&self) -> &Factor {
        self.factor.as_ref().expect("factorised basis")
    }

    /// `B^-1 b` for a row-space `b`, by basis position.
    fn ftran(&self, rhs: &[f64]) -> Vec<f64> {
        let [result] = self.ftran_many([rhs]);
        result
    }

    /// `B^-1 b` for `N` row-space right-hand sides at once, by basis
    /// position: the same operations in the same order per vector as `N`
    /// calls of [`DualSimplex::ftran`] (so the same bits), but one pass
    /// over the entries of the rows whose logical is basic and over the eta
    /// file for all of them, which is where the time of a solve goes when
    /// those entries are many (the cut rows of the GTSP root).
    fn ftran_many<const N: usize>(&self, rhs: [&[f64]; N]) -> [Vec<f64>; N] {
        let factor = self.factor();
        let kernels: [Vec<f64>; N] = std::array::from_fn(|vector| {
            let kernel_rhs: Vec<f64> = factor
                .kernel_rows
                .iter()
                .map(|&row| rhs[vector][row])
                .collect();
            factor.kernel_solve(&kernel_rhs)
        });
        // Interleaved by position (and by row), so that one entry of the
        // factor updates all vectors in one place; a vector whose
        // multiplier is zero is skipped, as a single solve skips it.
        let mut result = vec![[0.0; N]; self.basis.len()];
        let mut activity = vec![[0.0; N]; self.rows.len()];
        for (index, &position) in factor.kernel_positions.iter().enumerate() {
            let values: [f64; N] = std::array::from_fn(|vector| kernels[vector][index]);
            result[position] = values;
            if values.iter().all(|&value| value == 0.0) {
                continue;
            }
            for &(row, coefficient) in &factor.logical_entries[index] {
                for vector in 0..N {
                    if values[vector] != 0.0 {
                        activity[row][vector] += coefficient * values[vector];
                    }
                }
            }
        }
        for (row, position) in factor.logical_position.iter().enumerate() {
            if let Some(position) = *position {
                for vector in 0..N {
                    result[position][vector] = activity[row][vector] - rhs[vector][row];
                }
            }
        }
        for eta in &factor.etas {
            let pivot_values = result[eta.position];
            if pivot_values.iter().all(|&value| value == 0.0) {
                continue;
            }
            for vector in 0..N {
                if pivot_values[vector] != 0.0 {
                    result[eta.position][vector] = pivot_values[vector] * eta.pivot;
                }
            }
            for &(position, entry) in &eta.entries {
                for vector in 0..N {
                    if pivot_values[vector] != 0.0 {
                        result[position][vector] += entry * pivot_values[vector];
                    }
                }
            }
        }
        std::array::from_fn(|vector| result.iter().map(|values| values[vector]).collect())
    }

    /// `c^T B^-1` for a position-space `c`, as a row-space vector.
    fn btran(&self, rhs: &[f64]) -> Vec<f64> {
        let factor = self.factor();
        let mut work = rhs.to_vec();
        for eta in factor.etas.iter().rev() {
            let mut sum = eta.pivot * work[eta.position];
            for &(position, entry) in &eta.entries {
                sum += entry * work[position];
            }
            work[eta.position] = sum;
        }
        // The duals of the rows whose logical is basic, then their terms
        // moved to the kernel's right-hand side row by row, skipping the
        // (typically many) rows whose dual is zero.
        let mut result = vec![0.0; self.rows.len()];
        let mut kernel_rhs: Vec<f64> = factor
            .kernel_positions
            .iter()
            .map(|&position| work[position])
            .collect();
        for (row, position) in factor.logical_position.iter().enumerate() {
            if let Some(position) = *position {
                let dual = -work[position];
                result[row] = dual;
                if dual != 0.0 {
                    let (indices, values) = factor.logical_entries_by_row.line(row);
                    for (&index, &coefficient) in indices.iter().zip(values) {
                        kernel_rhs[index] -= coefficient * dual;
                    }
                }
            }
        }
        let kernel = factor.kernel_solve_transposed(&kernel_rhs);
        for (index, &row) in factor.kernel_rows.iter().enumerate() {
            result[row] = kernel[index];
        }
        result
    }
}

/// Normalises a vector to unit maximum norm (unchanged when zero).
fn normalised(vector: &[f64]) -> Vec<f64> {
    let scale = vector
        .iter()
        .fold(0.0f64, |max, value| max.max(value.abs()));
    if scale == 0.0 {
        return vector.to_vec();
    }
    vector.iter().map(|value| value / scale).collect()
}

/// A Farkas certificate's slope must exceed this (the ray is normalised to
/// unit maximum norm first).
pub const FARKAS_TOLERANCE: f64 = 1e-9;

impl DualSimplex {
    /// The slope of the Lagrangian along the row-dual direction `ray` over
    /// this problem's true bounds (after dropping entries of the wrong sign
    /// for their row): a positive value proves infeasibility.
    pub fn farkas_slope(&self, ray: &[f64]) -> f64 {
        self.row_lagrangian(vec![0.0; self.costs.len()], &normalised(ray))
    }

    /// Solves from the current basis. See [`SimplexStatus`].
    pub fn solve(&mut self) -> SimplexStatus {
        self.iterations = 0;
        self.ray = None;
        self.perturbed = false;
        let status = self.run();
        if self.restore_true_costs() && self.factor.is_some() {
            // Left early (a limit, a failure): the reduced costs follow the
            // true costs again.
            self.recompute_duals();
        }
        self.total_iterations += self.iterations;
        self.status = Some(status);
        status
    }

    fn run(&mut self) -> SimplexStatus {
        let mut restarted = false;
        self.refresh();
        for _ in 0..16 {
            let phase = self.dual_phase();
            match phase {
                Phase::Optimal if self.restore_true_costs() => {
                    // Optimal for the perturbed costs: on with the true ones.
                    self.refresh();
                    continue;
                }
                Phase::Optimal => {}
                Phase::Infeasible { row_ray } => {
                    if self.farkas_slope(&row_ray) > FARKAS_TOLERANCE {
                        self.ray = Some(normalised(&row_ray));
                        return SimplexStatus::Infeasible;
                    }
                    if restarted {
                        return SimplexStatus::Numerical;
                    }
                    restarted = true;
                    self.slack_basis();
                    self.refresh();
                    continue;
                }
                Phase::IterationLimit => return SimplexStatus::IterationLimit,
                Phase::Stopped => return SimplexStatus::Stopped,
                Phase::Unbounded | Phase::Numerical => {
                    if restarted {
                        return SimplexStatus::Numerical;
                    }
                    restarted = true;
                    self.slack_basis();
                    self.refresh();
                    continue;
                }
            }
            if self.release_artificials() {
                match self.primal_phase() {
                    Phase::Optimal => {}
                    Phase::Unbounded => return SimplexStatus::Unbounded,
                    Phase::IterationLimit => return SimplexStatus::IterationLimit,
                    Phase::Stopped => return SimplexStatus::Stopped,
                    Phase::Infeasible { .. } | Phase::Numerical => {
                        if restarted {
                            return SimplexStatus::Numerical;
                        }
                        restarted = true;
                        self.slack_basis();
                        self.refresh();
                        continue;
                    }
                }
            }
            let changed = self.refresh();
            if !changed && self.primal_infeasibility() <= PRIMAL_FEASIBILITY_TOLERANCE {
                return SimplexStatus::Optimal;
            }
        }
        SimplexStatus::Numerical
    }

    /// Perturbs the cost of every nonbasic boxed column away from dual
    /// infeasibility (by [`COST_PERTURBATION`], a deterministic spread per
    /// column), keeping the true costs to restore.
    fn perturb_costs(&mut self) {
        self.true_costs = Some(self.costs.clone());
        self.perturbed = true;
        for column in 0..self.costs.len() {
            let direction = match self.structural.state[column] {
                _ if self.structural.lower[column] == self.structural.upper[column] => continue,
                State::Lower => 1.0,
                State::Upper => -1.0,
                State::Basic(_) | State::Between => continue,
            };
            // splitmix64 of the column: a spread in [0.5, 1).
            let mut hash = (column as u64).wrapping_add(0x9E37_79B9_7F4A_7C15);
            hash = (hash ^ (hash >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            hash = (hash ^ (hash >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            hash ^= hash >> 31;
            let spread = 0.5 + 0.5 * (hash >> 11) as f64 / (1u64 << 53) as f64;
            let shift = direction * COST_PERTURBATION * (1.0 + self.costs[column].abs()) * spread;
            self.costs[column] += shift;
            self.structural.reduced[column] += shift;
        }
    }

    /// Puts the true costs back after a perturbation; returns whether there
    /// was one (the reduced costs are then stale).
    fn restore_true_costs(&mut self) -> bool {
        match self.true_costs.take() {
            Some(costs) => {
                self.costs = costs;
                true
            }
            None => false,
        }
    }

    /// Factorises if needed and recomputes values and reduced costs from
    /// scratch; moves dual infeasible nonbasic variables to the bound their
    /// reduced cost asks for. Returns whether a variable moved.
    fn refresh(&mut self) -> bool {
        if self.factor.is_none() {
            self.refactor();
        }
        self.recompute_duals();
        let moved = self.fix_dual_signs();
        self.recompute_values();
        moved
    }

    fn recompute_values(&mut self) {
        let mut rhs = vec![0.0; self.rows.len()];
        for column in 0..self.costs.len() {
            if matches!(self.structural.state[column], State::Basic(_)) {
                continue;
            }
            let value = self.structural.value[column];
            if value != 0.0 {
                for &(row, coefficient) in &self.columns[column] {
                    rhs[row] -= coefficient * value;
                }
            }
        }
        for (row, entry) in rhs.iter_mut().enumerate() {
            if !matches!(self.logical.state[row], State::Basic(_)) {
                *entry += self.logical.value[row];
            }
        }
        let basic = self.ftran(&rhs);
        for (position, &var) in self.basis.clone().iter().enumerate() {
            let (vars, index) = self.vars_mut(var);
            vars.value[index] = basic[position];
        }
        self.values_stale = false;
    }

    fn recompute_duals(&mut self) {
        let basic_costs: Vec<f64> = self.basis.iter().map(|&var| self.cost(var)).collect();
        let duals = self.btran(&basic_costs);
        for column in 0..self.costs.len() {
            self.structural.reduced[column] =
                if matches!(self.structural.state[column], State::Basic(_)) {
                    0.0
                } else {
                    let mut reduced = self.costs[column];
                    for &(row, coefficient) in &self.columns[column] {
                        reduced -= coefficient * duals[row];
                    }
                    reduced
                };
        }
        for (row, &dual) in duals.iter().enumerate() {
            self.logical.reduced[row] = if matches!(self.logical.state[row], State::Basic(_)) {
                0.0
            } else {
                dual
            };
        }
    }

    /// Whether a nonbasic variable's reduced cost has the wrong sign for
    /// its state by more than `tolerance`.
    fn dual_infeasible(vars: &Vars, index: usize, tolerance: f64) -> bool {
        if vars.lower[index] == vars.upper[index] {
            return false;
        }
        let reduced = vars.reduced[index];
        match vars.state[index] {
            State::Basic(_) => false,
            State::Lower => reduced < -tolerance,
            State::Upper => reduced > tolerance,
            State::Between => reduced.abs() > tolerance,
        }
    }

    fn fix_dual_signs(&mut self) -> bool {
        let mut moved = false;
        for vars in [&mut self.structural, &mut self.logical] {
            for index in 0..vars.state.len() {
                if Self::dual_infeasible(vars, index, DUAL_FEASIBILITY_TOLERANCE) {
                    let (state, value, artificial) =
                        placement(vars.lower[index], vars.upper[index], vars.reduced[index]);
                    vars.state[index] = state;
                    vars.value[index] = value;
                    vars.artificial[index] = artificial;
                    moved = true;
                }
            }
        }
        if moved {
            self.values_stale = true;
        }
        moved
    }

    /// Turns nonbasic variables at artificial bounds into "between"
    /// variables for the primal simplex. Returns whether there were any.
    fn release_artificials(&mut self) -> bool {
        let mut any = false;
        for vars in [&mut self.structural, &mut self.logical] {
            for index in 0..vars.state.len() {
                if vars.artificial[index] && !matches!(vars.state[index], State::Basic(_)) {
                    vars.artificial[index] = false;
                    vars.state[index] = State::Between;
                    any = true;
                }
            }
        }
        any
    }

    fn primal_infeasibility(&self) -> f64 {
        self.basis
            .iter()
            .map(|&var| {
                let (lower, upper) = self.bounds_of(var);
                let value = self.value(var);
                (lower - value).max(value - upper).max(0.0)
            })
            .fold(0.0, f64::max)
    }

    /// Refactorises when the eta file is long or the basis unknown.
    fn maybe_refactor(&mut self) {
        let due = self
            .factor
            .as_ref()
            .is_none_or(|factor| factor.etas.len() >= REFACTOR_INTERVAL);
        if due {
            self.factor = None;
            self.refresh();
        } else if self.values_stale {
            self.recompute_values();
        }
    }

    /// Replaces the basic variable at `position` by `entering`, whose
    /// column is `alpha = B^-1 a` in position space.
    fn pivot(&mut self, position: usize, entering: Var, alpha: &[f64]) {
        let pivot = alpha[position];
        let entries = alpha
            .iter()
            .enumerate()
            .filter(|&(index, &value)| index != position && value != 0.0)
            .map(|(index, &value)| (index, -value / pivot))
            .collect();
        if let Some(factor) = self.factor.as_mut() {
            factor.etas.push(Eta {
                position,
                pivot: 1.0 / pivot,
                entries,
            });
        }
        self.basis[position] = entering;
        let (vars, index) = self.vars_mut(entering);
        vars.state[index] = State::Basic(position);
        vars.artificial[index] = false;
        vars.reduced[index] = 0.0;
    }

    /// The dual simplex from a dual feasible basis.
    fn dual_phase(&mut self) -> Phase {
        let mut pivot_row = PivotRow::new(self.costs.len());
        let mut retried_consistency = false;
        let mut degenerate_steps = 0u32;
        loop {
            if degenerate_steps >= self.stall_iterations && !self.perturbed {
                self.perturb_costs();
            }
            if self.iterations >= self.iteration_limit {
                return Phase::IterationLimit;
            }
            if self.stop.poll().is_some() {
                return Phase::Stopped;
            }
            self.maybe_refactor();
            let Some(position) = self.dual_pricing() else {
                return Phase::Optimal;
            };
            let leaving_var = self.basis[position];
            let (lower, upper) = self.bounds_of(leaving_var);
            let to_lower = self.value(leaving_var) < lower;
            let (sigma, target) = if to_lower {
                (1.0, lower)
            } else {
                (-1.0, upper)
            };
            let mut unit = vec![0.0; self.basis.len()];
            unit[position] = 1.0;
            let rho = self.btran(&unit);
            pivot_row.compute(&self.rows, &rho);
            let mut breakpoints = self.dual_breakpoints(&pivot_row, &rho, sigma);
            let remaining = if to_lower {
                lower - self.value(leaving_var)
            } else {
                self.value(leaving_var) - upper
            };
            let Some((start, chosen)) = dual_ratio_test(&mut breakpoints, remaining) else {
                let ray: Vec<f64> = rho.iter().map(|value| -sigma * value).collect();
                return Phase::Infeasible { row_ray: ray };
            };
            let entering = breakpoints[chosen].var;
            let theta = breakpoints[chosen].ratio;
            if theta.abs() <= DEGENERATE_STEP {
                degenerate_steps += 1;
            } else {
                degenerate_steps = 0;
            }
            let flips: Vec<Var> = breakpoints[..start].iter().map(|point| point.var).collect();
            // The entering column and `tau = B^-1 rho` of the weight update
            // in one pass over the factor.
            let [alpha, tau] = self.ftran_many([&self.dense_column(entering), &rho]);
            let pivot_from_row = match entering {
                Var::Column(column) => pivot_row.alpha[column],
                Var::Logical(row) => -rho[row],
            };
            let pivot = alpha[position];
            if (pivot - pivot_from_row).abs() > PIVOT_CONSISTENCY_TOLERANCE * (1.0 + pivot.abs())
                || pivot.abs() <= PIVOT_TOLERANCE * 0.1
            {
                if retried_consistency {
                    return Phase::Numerical;
                }
                retried_consistency = true;
                self.factor = None;
                self.refresh();
                continue;
            }
            retried_consistency = false;
            let step = sigma * theta;
            self.update_reduced_costs(step, &pivot_row, &rho);
            // Bound flips, then the primal step.
            self.flip_bounds(&flips);
            let delta = (self.value(leaving_var) - target) / pivot;
            for (index, &var) in self.basis.clone().iter().enumerate() {
                if alpha[index] != 0.0 {
                    let (vars, at) = self.vars_mut(var);
                    vars.value[at] -= delta * alpha[index];
                }
            }
            {
                let (vars, at) = self.vars_mut(entering);
                vars.value[at] += delta;
            }
            self.update_dual_weights(position, &alpha, &rho, &tau);
            {
                let (vars, at) = self.vars_mut(leaving_var);
                vars.value[at] = target;
                vars.state[at] = if to_lower { State::Lower } else { State::Upper };
                vars.reduced[at] = step;
                vars.artificial[at] = false;
            }
            self.pivot(position, entering, &alpha);
            self.iterations += 1;
        }
    }

    /// Dual pricing: the basis position with the largest scaled primal
    /// infeasibility (squared, over its steepest-edge weight), if any.
    fn dual_pricing(&self) -> Option<usize> {
        let mut leaving = None;
        let mut best_score = 0.0;
        for (position, &var) in self.basis.iter().enumerate() {
            let (lower, upper) = self.bounds_of(var);
            let value = self.value(var);
            let infeasibility = if value < lower - PRIMAL_FEASIBILITY_TOLERANCE {
                lower - value
            } else if value > upper + PRIMAL_FEASIBILITY_TOLERANCE {
                value - upper
            } else {
                continue;
            };
            let score = infeasibility * infeasibility / self.weights[position];
            if score > best_score {
                best_score = score;
                leaving = Some(position);
            }
        }
        leaving
    }

    /// The breakpoints of the dual ratio test over the pivot row (the
    /// logical entries are `-rho`), for a leaving row moving in direction
    /// `sigma`.
    fn dual_breakpoints(&self, pivot_row: &PivotRow, rho: &[f64], sigma: f64) -> Vec<Breakpoint> {
        let mut breakpoints: Vec<Breakpoint> = Vec::new();
        for &column in &pivot_row.touched {
            if let Some(slope) =
                ratio_slope(&self.structural, column, pivot_row.alpha[column], sigma)
            {
                breakpoints.push(Breakpoint::new(
                    &self.structural,
                    column,
                    slope,
                    Var::Column(column),
                ));
            }
        }
        for row in 0..self.rows.len() {
            if let Some(slope) = ratio_slope(&self.logical, row, -rho[row], sigma) {
                breakpoints.push(Breakpoint::new(
                    &self.logical,
                    row,
                    slope,
                    Var::Logical(row),
                ));
            }
        }
        breakpoints
    }

    /// The dual update: the nonbasic reduced costs move by `step` times the
    /// pivot row.
    fn update_reduced_costs(&mut self, step: f64, pivot_row: &PivotRow, rho: &[f64]) {
        if step == 0.0 {
            return;
        }
        for &column in &pivot_row.touched {
            if !matches!(self.structural.state[column], State::Basic(_)) {
                self.structural.reduced[column] += step * pivot_row.alpha[column];
            }
        }
        for row in 0..self.rows.len() {
            if !matches!(self.logical.state[row], State::Basic(_)) {
                self.logical.reduced[row] += step * -rho[row];
            }
        }
    }

    /// Moves the boxed nonbasic variables `flips` to their other bound and
    /// shifts the basic values to match.
    fn flip_bounds(&mut self, flips: &[Var]) {
        if flips.is_empty() {
            return;
        }
        let mut moved = vec![0.0; self.rows.len()];
        for &var in flips {
            let (vars, at) = self.vars_mut(var);
            let (state, value) = if vars.state[at] == State::Lower {
                (State::Upper, vars.upper[at])
            } else {
                (State::Lower, vars.lower[at])
            };
            let change = value - vars.value[at];
            vars.state[at] = state;
            vars.value[at] = value;
            match var {
                Var::Column(column) => {
                    for &(row, coefficient) in &self.columns[column] {
                        moved[row] += coefficient * change;
                    }
                }
                Var::Logical(row) => moved[row] -= change,
            }
        }
        let shift = self.ftran(&moved);
        for (index, &var) in self.basis.clone().iter().enumerate() {
            if shift[index] != 0.0 {
                let (vars, at) = self.vars_mut(var);
                vars.value[at] -= shift[index];
            }
        }
    }

    /// Forrest and Goldfarb's update of the dual steepest-edge weights for
    /// a pivot at `position` with entering column `alpha`, `rho` the
    /// leaving row of the inverse and `tau = B^-1 rho`.
    fn update_dual_weights(&mut self, position: usize, alpha: &[f64], rho: &[f64], tau: &[f64]) {
        let pivot = alpha[position];
        let leaving_weight: f64 = rho.iter().map(|value| value * value).sum();
        for (index, weight) in self.weights.iter_mut().enumerate() {
            if index == position || alpha[index] == 0.0 {
                continue;
            }
            let ratio = alpha[index] / pivot;
            *weight =
                (*weight + ratio * (ratio * leaving_weight - 2.0 * tau[index])).max(MINIMUM_WEIGHT);
        }
        self.weights[position] = (leaving_weight / (pivot * pivot)).max(MINIMUM_WEIGHT);
    }

    /// The primal simplex from a primal feasible basis (used after the
    /// dual simplex when artificial bounds were involved).
    fn primal_phase(&mut self) -> Phase {
        loop {
            if self.iterations >= self.iteration_limit {
                return Phase::IterationLimit;
            }
            if self.stop.poll().is_some() {
                return Phase::Stopped;
            }
            self.maybe_refactor();
            self.recompute_duals();
            // Pricing: the largest dual infeasibility.
            let mut entering = None;
            let mut best = DUAL_FEASIBILITY_TOLERANCE;
            for (kind, vars) in [(0, &self.structural), (1, &self.logical)] {
                for index in 0..vars.state.len() {
                    if Self::dual_infeasible(vars, index, DUAL_FEASIBILITY_TOLERANCE)
                        && vars.reduced[index].abs() > best
                    {
                        best = vars.reduced[index].abs();
                        entering = Some(if kind == 0 {
                            Var::Column(index)
                        } else {
                            Var::Logical(index)
                        });
                    }
                }
            }
            let Some(entering) = entering else {
                return Phase::Optimal;
            };
            let (vars, at) = self.vars(entering);
            let direction = if vars.reduced[at] < 0.0 { 1.0 } else { -1.0 };
            let (lower, upper) = (vars.lower[at], vars.upper[at]);
            let current = vars.value[at];
            let alpha = self.ftran(&self.dense_column(entering));
            let mut step = if direction > 0.0 {
                upper - current
            } else {
                current - lower
            };
            let mut leaving = None;
            for (position, &var) in self.basis.iter().enumerate() {
                let change = direction * alpha[position];
                if change.abs() <= PIVOT_TOLERANCE {
                    continue;
                }
                let (basic_lower, basic_upper) = self.bounds_of(var);
                let value = self.value(var);
                let (limit, to_lower) = if change > 0.0 {
                    ((value - basic_lower) / change, true)
                } else {
                    ((basic_upper - value) / -change, false)
                };
                if !limit.is_finite() {
                    continue;
                }
                let limit = limit.max(0.0);
                if limit < step {
                    step = limit;
                    leaving = Some((position, to_lower));
                }
            }
            if step.is_infinite() {
                return Phase::Unbounded;
            }
            for (position, &var) in self.basis.clone().iter().enumerate() {
                if alpha[position] != 0.0 {
                    let (vars, at) = self.vars_mut(var);
                    vars.value[at] -= step * direction * alpha[position];
                }
            }
            match leaving {
                None => {
                    let (vars, at) = self.vars_mut(entering);
                    if direction > 0.0 {
                        vars.value[at] = upper;
                        vars.state[at] = State::Upper;
                    } else {
                        vars.value[at] = lower;
                        vars.state[at] = State::Lower;
                    }
                }
                Some((position, to_lower)) => {
                    {
                        let (vars, at) = self.vars_mut(entering);
                        vars.value[at] = current + direction * step;
                    }
                    let leaving_var = self.basis[position];
                    let (vars, at) = self.vars_mut(leaving_var);
                    if to_lower {
                        vars.value[at] = vars.lower[at];
                        vars.state[at] = State::Lower;
                    } else {
                        vars.value[at] = vars.upper[at];
                        vars.state[at] = State::Upper;
                    }
                    self.pivot(position, entering, &alpha);
                    self.weights[position] = 1.0;
                }
            }
            self.iterations += 1;
        }
    }
}

#[cfg(test)]
#[path = "dual_simplex_tests.rs"]
mod tests;
