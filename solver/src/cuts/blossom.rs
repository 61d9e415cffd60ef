//! Blossom inequalities (combs whose teeth are single edges), separated by
//! the odd-component heuristic of Padberg and Hong.
//!
//! For a handle `H` and an odd number `k >= 3` of distinct edges `T` leaving
//! `H` (the teeth),
//!
//! ```text
//! x(delta(H) \ T) - x(T) >= 1 - k
//! ```
//!
//! holds at every integer point of the degree rows whose virtual root edges
//! meet `H` an even number of times: `x(delta(H))` is then even (it is
//! `2 phi(H) - 2 x(E(H))` minus the even virtual degree), so when all `k`
//! teeth are travelled at least one more crossing edge is. No node needs
//! to be mandatory, which is why the same row serves every route kind.
//! Written over the edges inside `H` it reads
//! `x(E(H)) + x(T) <= phi(H) + (k - 1) / 2 - virtual(H) / 2`; the row takes
//! whichever form has fewer terms.

use super::{Components, CUT_VIOLATION_TOLERANCE, SUPPORT_EPSILON};
use crate::formulation::Formulation;
use crate::relax::{LpRow, RowSense};

/// Edges with a value within this of 0 or 1 are not fractional: they do not
/// join handle candidates.
pub const FRACTIONAL_EDGE_MARGIN: f64 = 1e-6;

/// The blossom row of handle `handle` (a membership flag per node) and
/// teeth `teeth` (edge indices, each leaving the handle; an odd number of
/// at least three).
pub fn blossom_row(formulation: &Formulation, handle: &[bool], teeth: &[usize]) -> LpRow {
    let count = formulation.node_count;
    let size = handle.iter().filter(|&&inside| inside).count();
    let rest = count - size;
    let teeth_count = teeth.len() as f64;
    let mut is_tooth = vec![false; formulation.edges.len()];
    for &edge in teeth {
        is_tooth[edge] = true;
    }
    let virtual_in_handle: f64 = (0..count)
        .filter(|&node| handle[node])
        .map(|node| formulation.virtual_degree(node))
        .sum();
    let mut terms = Vec::new();
    if size * rest <= size * size.saturating_sub(1) / 2 {
        for (edge, &(first, second)) in formulation.edges.iter().enumerate() {
            if handle[first] != handle[second] {
                let sign = if is_tooth[edge] { -1.0 } else { 1.0 };
                terms.push((formulation.edge_column(edge), sign));
            }
        }
        return LpRow {
            terms,
            sense: RowSense::GreaterEqual,
            rhs: 1.0 - teeth_count,
        };
    }
    for (edge, &(first, second)) in formulation.edges.iter().enumerate() {
        if (handle[first] && handle[second]) || is_tooth[edge] {
            terms.push((formulation.edge_column(edge), 1.0));
        }
    }
    terms.extend(
        handle
            .iter()
            .enumerate()
            .filter(|&(_, &inside)| inside)
            .map(|(node, _)| (node, -1.0)),
    );
    LpRow {
        terms,
        sense: RowSense::LessEqual,
        rhs: 0.5 * (teeth_count - 1.0) - 0.5 * virtual_in_handle,
    }
}

/// Blossoms violated at `values`, at most `limit`: each handle is a
/// connected component of the fractional edges, its teeth the edges
/// leaving it with value above 1/2 (made odd by dropping the weakest or
/// adding the strongest other edge, whichever violates more). Every
/// returned row is violated by more than [`CUT_VIOLATION_TOLERANCE`].
pub fn separate_blossoms(formulation: &Formulation, values: &[f64], limit: usize) -> Vec<LpRow> {
    let count = formulation.node_count;
    let mut components = Components::new(count);
    let mut fractional_nodes = vec![false; count];
    for (edge, &(first, second)) in formulation.edges.iter().enumerate() {
        let value = values[formulation.edge_column(edge)];
        if value > FRACTIONAL_EDGE_MARGIN && value < 1.0 - FRACTIONAL_EDGE_MARGIN {
            components.join(first, second);
            fractional_nodes[first] = true;
            fractional_nodes[second] = true;
        }
    }
    let mut handles: Vec<Vec<usize>> = vec![Vec::new(); count];
    for node in (0..count).filter(|&node| fractional_nodes[node]) {
        handles[components.find(node)].push(node);
    }
    let mut rows = Vec::new();
    let mut handle = vec![false; count];
    for members in handles.iter().filter(|members| members.len() >= 2) {
        if rows.len() >= limit {
            break;
        }
        for &node in members {
            handle[node] = true;
        }
        let virtual_in_handle: f64 = members
            .iter()
            .map(|&node| formulation.virtual_degree(node))
            .sum();
        if virtual_in_handle % 2.0 == 0.0 {
            if let Some(row) = best_teeth(formulation, values, &handle) {
                rows.push(row);
            }
        }
        for &node in members {
            handle[node] = false;
        }
    }
    rows
}

/// The most violated blossom on `handle` by the teeth rule above, if one
/// is violated.
fn best_teeth(formulation: &Formulation, values: &[f64], handle: &[bool]) -> Option<LpRow> {
    let mut leaving: Vec<(f64, usize)> = formulation
        .edges
        .iter()
        .enumerate()
        .filter(|&(_, &(first, second))| handle[first] != handle[second])
        .map(|(edge, _)| (values[formulation.edge_column(edge)], edge))
        .filter(|&(value, _)| value > SUPPORT_EPSILON)
        .collect();
    leaving.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let strong = leaving.iter().take_while(|entry| entry.0 > 0.5).count();
    let mut options = Vec::new();
    if strong % 2 == 1 {
        options.push(strong);
    } else {
        if strong >= 1 {
            options.push(strong - 1);
        }
        if strong < leaving.len() {
            options.push(strong + 1);
        }
    }
    options
        .into_iter()
        .filter(|&teeth| teeth >= 3)
        .map(|teeth| {
            let chosen: Vec<usize> = leaving[..teeth].iter().map(|entry| entry.1).collect();
            blossom_row(formulation, handle, &chosen)
        })
        .map(|row| (row.violation(values), row))
        .filter(|(violation, _)| *violation > CUT_VIOLATION_TOLERANCE)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, row)| row)
}
