//! Coverage-connectivity cuts: cuts that couple the route to the cover.
//!
//! Let `R` be a set of nodes every route visits (the virtual root of a path,
//! the depot or a mandatory node, an exactly-one cluster, or for a free tour
//! the cover of one probability target), and `S` a node set disjoint from
//! `R` whose complement cannot cover some probability target `i`: the
//! coverage coefficients of target `i` outside `S` sum to less than
//! `1 - COVERAGE_TOLERANCE` ([`crate::model::COVERAGE_TOLERANCE`], checked
//! by [`Instance::coverage_satisfied`] itself). Every route then visits a
//! node of `S` and a node of `R`, so it crosses the boundary of `S` at least
//! twice:
//!
//! `x(delta(S)) >= 2` (virtual root edges at a path's ends count as
//! constants).
//!
//! The generalized subtour cuts only give `x(delta(S)) >= 2 phi_k` for one
//! node `k` of `S`, which is weak when the relaxation spreads a target's
//! coverage over many nodes with small `phi`. These are the cuts of the
//! covering tour problem (Gendreau, Laporte and Semet), generalised from
//! "`S` contains the whole cover" to partial coverage.
//!
//! Separation: for every probability target a minimum cut (Dinic) in the
//! support graph from `R` to the target's cover outside `R`; a cut below 2
//! gives the set `S` (the sink side).
//!
//! # References
//! - M. Gendreau, G. Laporte, F. Semet (1997). The covering tour problem.
//!   *Operations Research* 45(4), 568-576.

use std::collections::HashSet;

use super::maxflow::FlowNetwork;
use super::{CUT_VIOLATION_TOLERANCE, SUPPORT_EPSILON};
use crate::formulation::{CutForm, Formulation, Root};
use crate::limits::StopCheck;
use crate::model::{Demand, Instance};
use crate::plugin::{Schedule, SeparationContext, SeparationResult, Separator};
use crate::relax::{LpRow, RowSense};

/// Capacity of the arcs that join the super source and super sink to their
/// members: more than any cut this separator looks for (2).
const JOIN_CAPACITY: f64 = 4.0;

/// The nodes every route visits at least one of, as the cuts anchor them:
/// `None` for a path (the virtual root, joined to both ends by edges of
/// value 1), the members of a [`Root::Set`], or for a free tour the cover of
/// the probability target with the fewest covering nodes (with that
/// target's index). `None` when there is no such set.
fn anchor(instance: &Instance, formulation: &Formulation) -> Option<AnchorSet> {
    match &formulation.root {
        Root::Virtual { start, end } => Some(AnchorSet {
            members: Vec::new(),
            ends: Some((*start, *end)),
            target: None,
        }),
        Root::Set(members) => Some(AnchorSet {
            members: members.clone(),
            ends: None,
            target: None,
        }),
        Root::Free => {
            let target = (0..instance.targets().len())
                .filter(|&target| instance.targets()[target].demand != Demand::ExactlyOne)
                .filter(|&target| !instance.coverage_terms(target).is_empty())
                .min_by_key(|&target| instance.coverage_terms(target).len())?;
            Some(AnchorSet {
                members: instance
                    .coverage_terms(target)
                    .iter()
                    .map(|entry| entry.0)
                    .collect(),
                ends: None,
                target: Some(target),
            })
        }
    }
}

/// See [`anchor`].
struct AnchorSet {
    members: Vec<usize>,
    ends: Option<(usize, usize)>,
    target: Option<usize>,
}

/// The nodes a set `S` must contain so that target `target` cannot be
/// covered without it, given that `S` misses `anchor` (marked): the
/// target's covering nodes outside the anchor. `None` when the nodes
/// outside them (the anchor's included) still cover the target, so that no
/// such `S` exists.
pub fn required_set(instance: &Instance, target: usize, anchor: &[bool]) -> Option<Vec<usize>> {
    if instance.targets()[target].demand == Demand::ExactlyOne {
        return None;
    }
    let members: Vec<usize> = instance
        .coverage_terms(target)
        .iter()
        .map(|entry| entry.0)
        .filter(|&node| !anchor[node])
        .collect();
    let mut outside = vec![true; instance.node_count()];
    for &node in &members {
        outside[node] = false;
    }
    if members.is_empty() || instance.coverage_satisfied(target, &outside) {
        None
    } else {
        Some(members)
    }
}

/// The row `x(delta(S)) >= 2` of node set `set` (virtual root edges at the
/// path's ends count as constants), in whichever of three forms, equal on
/// the degree rows `x(delta(j)) = 2 phi_j - virtual(j)`, has the fewest
/// terms: the crossing edges, the edges inside `S`
/// (`x(E(S)) <= phi(S) - 1`) or the edges inside the complement `T`
/// (`x(E(T)) <= phi(T) - 1 + (virtual(S) - virtual(T)) / 2`).
///
/// Valid for every route when `S` misses a set every route visits and the
/// nodes outside `S` cannot cover some probability target (see the module
/// documentation); the caller is responsible for that.
pub fn coverage_connectivity_row(formulation: &Formulation, set: &[usize]) -> LpRow {
    let cut = formulation.set_cut(set);
    let mut terms = formulation.form_edges(&cut);
    let rhs = match cut.form {
        CutForm::Crossing => {
            return LpRow {
                terms,
                sense: RowSense::GreaterEqual,
                rhs: 2.0 - cut.virtual_in_set,
            };
        }
        CutForm::InsideSet => -1.0,
        CutForm::InsideRest => -1.0 + 0.5 * (cut.virtual_in_set - cut.virtual_in_rest),
    };
    let side = cut.form == CutForm::InsideSet;
    for (node, &in_set) in cut.inside.iter().enumerate() {
        if in_set == side {
            terms.push((node, -1.0));
        }
    }
    LpRow {
        terms,
        sense: RowSense::LessEqual,
        rhs,
    }
}

/// The coverage-connectivity cuts violated by `values`: per probability
/// target, the minimum cut from the anchor set to the target's cover in the
/// support graph, when it is below 2. Returns each cut's set `S` (sorted)
/// with its row ([`coverage_connectivity_row`]), at most `limit` of them;
/// looks at `stop` before each target and returns what it has once a limit
/// is reached.
pub fn separate_coverage_connectivity(
    instance: &Instance,
    formulation: &Formulation,
    values: &[f64],
    limit: usize,
    stop: &mut StopCheck,
) -> Vec<(Vec<usize>, LpRow)> {
    let mut found: Vec<(Vec<usize>, LpRow)> = Vec::new();
    let has_probability_target = instance
        .targets()
        .iter()
        .any(|target| target.demand != Demand::ExactlyOne);
    let Some(anchor) = anchor(instance, formulation).filter(|_| has_probability_target) else {
        return found;
    };
    let count = formulation.node_count;
    let mut in_anchor = vec![false; count];
    for &node in &anchor.members {
        in_anchor[node] = true;
    }
    let source = count;
    let sink = count + 1;
    let support: Vec<(usize, usize, f64)> = formulation
        .edges
        .iter()
        .enumerate()
        .map(|(edge, &(first, second))| (first, second, values[formulation.edge_column(edge)]))
        .filter(|entry| entry.2 > SUPPORT_EPSILON)
        .collect();
    for target in 0..instance.targets().len() {
        if found.len() >= limit || stop.check().is_some() {
            break;
        }
        if anchor.target == Some(target) {
            continue;
        }
        let Some(required) = required_set(instance, target, &in_anchor) else {
            continue;
        };
        let mut network = FlowNetwork::new(count + 2);
        for &(first, second, value) in &support {
            network.add_edge(first, second, value);
        }
        match anchor.ends {
            Some((start, end)) => {
                network.add_edge(source, start, 1.0);
                network.add_edge(source, end, 1.0);
            }
            None => {
                for &node in &anchor.members {
                    network.add_edge(source, node, JOIN_CAPACITY);
                }
            }
        }
        for &node in &required {
            network.add_edge(node, sink, JOIN_CAPACITY);
        }
        let flow = network.max_flow(source, sink, 2.0);
        if flow >= 2.0 - CUT_VIOLATION_TOLERANCE {
            continue;
        }
        let reached = network.source_side(source);
        let set: Vec<usize> = (0..count).filter(|&node| !reached[node]).collect();
        // The cut misses the anchor and holds the required nodes (its join
        // arcs are larger than the flow), but check it: the row is only
        // valid then.
        if set.iter().any(|&node| in_anchor[node]) || required.iter().any(|&node| reached[node]) {
            continue;
        }
        let row = coverage_connectivity_row(formulation, &set);
        if row.violation(values) > CUT_VIOLATION_TOLERANCE
            && !found.iter().any(|entry| entry.0 == set)
        {
            found.push((set, row));
        }
    }
    found
}

/// Coverage-connectivity cuts `x(delta(S)) >= 2` as a [`Separator`]
/// ([`separate_coverage_connectivity`]), at fractional points where
/// fractional separation is allowed and at integer points. A cut is
/// returned once per search (the search keeps it in its pool afterwards).
///
/// Registered among the built-ins but **off by default** (frequency
/// `None`): on the long RHTP rows it raises the bound per cut round but
/// makes the relaxations slower, which costs more than it gains within 30 s
/// on a 1,050-node row and doubles the time of one small reference instance
/// without enumeration (measurements: `docs/large-rhtp.md`). Switch it on
/// with [`crate::Settings::with_schedule`]`("coverage-connectivity",
/// Schedule::EVERY_NODE.with_priority(45))`.
#[derive(Debug, Default)]
pub struct CoverageConnectivitySeparator {
    seen: HashSet<Vec<usize>>,
}

impl Separator for CoverageConnectivitySeparator {
    fn name(&self) -> &str {
        "coverage-connectivity"
    }

    fn separate(&mut self, context: &SeparationContext<'_>) -> SeparationResult {
        if !context.fractional_allowed && !context.integral {
            return SeparationResult::DidNotRun;
        }
        let mut stop = context.stop.clone();
        let mut rows = Vec::new();
        for (set, row) in separate_coverage_connectivity(
            context.instance,
            context.formulation,
            context.values,
            context.limit,
            &mut stop,
        ) {
            if self.seen.insert(set) {
                rows.push(row);
            }
        }
        if rows.is_empty() {
            SeparationResult::NothingFound
        } else {
            SeparationResult::Separated(rows)
        }
    }

    fn default_schedule(&self) -> Schedule {
        Schedule {
            frequency: None,
            ..Schedule::EVERY_NODE.with_priority(45)
        }
    }
}
