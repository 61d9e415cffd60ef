//! The integer program the branch-and-cut works on: one column per node
//! (`phi_j`, the node is visited) and one per edge (`xi_e`, the edge is
//! travelled), degree rows, capped coverage rows and exactly-one rows.
//!
//! Every route kind is cast as a tour: a path from `s` to `t` is a tour
//! through a virtual root joined to `s` and `t` by edges fixed at 1 (the
//! virtual edges are not columns: they appear as constants in the rows). With
//! `xi_e <= 1` the integer points of the degree rows are unions of cycles
//! through at least three nodes, so tours through one or two nodes are
//! enumerated apart ([`crate::search`]).

use crate::model::{Demand, Instance, RouteKind};
use crate::relax::{LpModel, LpRow, RowSense};

/// What the subtour cuts are anchored to.
#[derive(Debug, Clone, PartialEq)]
pub enum Root {
    /// A path: a virtual root joined to both ends by fixed edges.
    Virtual {
        /// Start of the path.
        start: usize,
        /// End of the path.
        end: usize,
    },
    /// A set of nodes of which every route visits exactly one: a depot (or a
    /// mandatory node), or an exactly-one cluster. A set `S` disjoint from it
    /// must be entered and left: `x(delta(S)) >= 2 phi_k` for `k` in `S`.
    Set(Vec<usize>),
    /// No anchor: the two-node form `x(delta(S)) >= 2 (phi_k + phi_l - 1)`.
    Free,
}

/// The columns and root rows of the branch-and-cut.
#[derive(Debug, Clone)]
pub struct Formulation {
    /// Number of nodes (node `j` is column `j`).
    pub node_count: usize,
    /// The edges with a column (edge `e` is column `node_count + e`).
    pub edges: Vec<(usize, usize)>,
    /// The cut anchor.
    pub root: Root,
    /// The root model: bounds, objective, degree, coverage and exactly-one
    /// rows. Its objective is the instance's divided by
    /// [`Formulation::objective_scale`].
    pub model: LpModel,
    /// The power of two that the model's objective coefficients were divided
    /// by, so that the largest is about 1 whatever the units of the input
    /// (exact in floating point); every bound and reduced cost of the model
    /// is multiplied by it to give the instance's units.
    pub objective_scale: f64,
    /// Whether every objective coefficient is an integer, so that every
    /// route's objective is one (bounds may then be rounded up).
    pub integral_objective: bool,
    /// The exactly-one clusters (member lists).
    pub clusters: Vec<Vec<usize>>,
    /// Per node, the first exactly-one cluster it belongs to.
    pub cluster_of: Vec<Option<usize>>,
}

/// Objective coefficients within this of an integer count as integers.
pub const INTEGRALITY_OF_DATA: f64 = 1e-9;

impl Formulation {
    /// Builds the formulation of an instance over all its edges.
    pub fn new(instance: &Instance) -> Self {
        let node_count = instance.node_count();
        let root = choose_root(instance);
        let mut model = LpModel::default();
        let mut integral = true;
        let mut note = |value: f64| {
            if (value - value.round()).abs() > INTEGRALITY_OF_DATA {
                integral = false;
            }
        };
        for node in 0..node_count {
            let cost = instance.nodes()[node].cost;
            note(cost);
            let lower = if instance.is_required(node) { 1.0 } else { 0.0 };
            model.add_column(cost, lower, 1.0);
        }
        let clusters: Vec<Vec<usize>> = instance
            .targets()
            .iter()
            .filter(|target| target.demand == Demand::ExactlyOne)
            .map(|target| target.cover.iter().map(|entry| entry.0).collect())
            .collect();
        let mut cluster_of = vec![None; node_count];
        for (index, members) in clusters.iter().enumerate() {
            for &member in members {
                cluster_of[member].get_or_insert(index);
            }
        }
        let conflicts = conflicting_pairs(node_count, &clusters);
        let mut edges = Vec::with_capacity(node_count * node_count.saturating_sub(1) / 2);
        for first in 0..node_count {
            for second in first + 1..node_count {
                let cost = instance.travel_weight() * instance.distance(first, second);
                note(cost);
                edges.push((first, second));
                // Presolve: no route visits both ends of a conflicting pair.
                let upper = if conflicts[first * node_count + second] {
                    0.0
                } else {
                    1.0
                };
                model.add_column(cost, 0.0, upper);
            }
        }
        let objective_scale = power_of_two_near(instance.objective_scale());
        for cost in &mut model.costs {
            *cost /= objective_scale;
        }
        let mut formulation = Formulation {
            node_count,
            edges,
            root,
            model,
            objective_scale,
            integral_objective: integral,
            clusters,
            cluster_of,
        };
        formulation.add_root_rows(instance);
        formulation
    }

    /// The column of edge `edge`.
    #[inline]
    pub fn edge_column(&self, edge: usize) -> usize {
        self.node_count + edge
    }

    /// The edge between two distinct nodes.
    pub fn edge_between(&self, first: usize, second: usize) -> usize {
        let (low, high) = if first < second {
            (first, second)
        } else {
            (second, first)
        };
        // Row `low` starts after the edges of rows 0..low.
        let count = self.node_count;
        low * count - low * (low + 1) / 2 + (high - low - 1)
    }

    /// The initially active columns for a pricing backend: every node
    /// column and, for each node, the edges to its `neighbours` cheapest
    /// neighbours. `None` when `neighbours` is 0 or that is every edge.
    pub fn candidate_columns(&self, neighbours: usize) -> Option<Vec<bool>> {
        let count = self.node_count;
        if neighbours == 0 || neighbours + 1 >= count {
            return None;
        }
        let mut active = vec![false; self.model.column_count()];
        active[..count].iter_mut().for_each(|flag| *flag = true);
        let mut around: Vec<(f64, usize)> = Vec::with_capacity(count);
        for node in 0..count {
            around.clear();
            around.extend((0..count).filter(|&other| other != node).map(|other| {
                let edge = self.edge_between(node, other);
                (self.model.costs[self.edge_column(edge)], edge)
            }));
            around.sort_by(|a, b| a.0.total_cmp(&b.0));
            for &(_, edge) in around.iter().take(neighbours) {
                active[self.edge_column(edge)] = true;
            }
        }
        Some(active)
    }

    /// The number of virtual root edges at a node (1 at each end of a path).
    pub fn virtual_degree(&self, node: usize) -> f64 {
        match self.root {
            Root::Virtual { start, end } if node == start || node == end => 1.0,
            _ => 0.0,
        }
    }

    fn add_root_rows(&mut self, instance: &Instance) {
        let count = self.node_count;
        let mut incident: Vec<Vec<(usize, f64)>> = vec![Vec::new(); count];
        for (edge, &(first, second)) in self.edges.iter().enumerate() {
            let column = self.edge_column(edge);
            incident[first].push((column, 1.0));
            incident[second].push((column, 1.0));
        }
        for (node, mut terms) in incident.into_iter().enumerate() {
            // x(delta(j)) + virtual = 2 phi_j.
            terms.push((node, -2.0));
            self.model.rows.push(LpRow {
                terms,
                sense: RowSense::Equal,
                rhs: -self.virtual_degree(node),
            });
        }
        for row in instance.coverage_rows() {
            self.model.rows.push(LpRow {
                terms: row.terms,
                sense: RowSense::GreaterEqual,
                rhs: 1.0,
            });
        }
        for target in instance.targets() {
            if target.demand == Demand::ExactlyOne {
                self.model.rows.push(LpRow {
                    terms: target.cover.iter().map(|&(node, _)| (node, 1.0)).collect(),
                    sense: RowSense::Equal,
                    rhs: 1.0,
                });
            }
        }
        if !matches!(self.root, Root::Virtual { .. }) {
            // Only tours through at least three nodes are integer points here.
            self.model.rows.push(LpRow {
                terms: (0..count).map(|node| (node, 1.0)).collect(),
                sense: RowSense::GreaterEqual,
                rhs: 3.0,
            });
        }
    }

    /// The anchor set of a subtour cut on `set` through node `node`: the
    /// members of `set` in `node`'s exactly-one cluster (at most one of them
    /// is visited, so their sum may stand for `phi_node`), or `node` alone.
    pub fn anchor_set(&self, set: &[usize], node: usize) -> Vec<usize> {
        match self.cluster_of[node] {
            Some(cluster) => {
                let members = &self.clusters[cluster];
                set.iter()
                    .copied()
                    .filter(|member| members.contains(member))
                    .collect()
            }
            None => vec![node],
        }
    }

    /// The row of the subtour cut `x(delta(S)) >= 2 phi(A)` for set `set`
    /// (sorted node indices, not meeting a [`Root::Set`]), anchored at the
    /// nodes `anchor` of the set (one node, or members of one exactly-one
    /// cluster) and, for a [`Root::Free`] formulation, `partner` outside it:
    /// `x(delta(S)) >= 2 (phi(A) + phi_l - 1)`. Virtual root edges at the
    /// path's ends count as constants.
    ///
    /// The row is written in whichever of three forms, equal on the degree
    /// rows `x(delta(j)) = 2 phi_j - virtual(j)`, has the fewest terms: the
    /// crossing edges as above, the edges inside `S`
    /// (`x(E(S)) <= phi(S \ A) [+ 1 - phi_l]`) or the edges inside the
    /// complement `T` (`x(E(T)) <= phi(T) - phi(A) [- phi_l + 1] +
    /// (virtual(S) - virtual(T)) / 2`).
    pub fn subtour_row(&self, set: &[usize], anchor: &[usize], partner: Option<usize>) -> LpRow {
        let cut = self.set_cut(set);
        let mut terms = self.form_edges(&cut);
        if cut.form == CutForm::Crossing {
            let mut rhs = -cut.virtual_in_set;
            terms.extend(anchor.iter().map(|&node| (node, -2.0)));
            if let Some(partner) = partner {
                terms.push((partner, -2.0));
                rhs -= 2.0;
            }
            return LpRow {
                terms,
                sense: RowSense::GreaterEqual,
                rhs,
            };
        }
        let mut is_anchor = vec![false; self.node_count];
        for &node in anchor {
            is_anchor[node] = true;
        }
        let mut rhs = if partner.is_some() { 1.0 } else { 0.0 };
        if cut.form == CutForm::InsideSet {
            for &node in set {
                if !is_anchor[node] {
                    terms.push((node, -1.0));
                }
            }
            if let Some(partner) = partner {
                terms.push((partner, 1.0));
            }
        } else {
            for (node, &in_set) in cut.inside.iter().enumerate() {
                if !in_set && Some(node) != partner {
                    terms.push((node, -1.0));
                }
            }
            terms.extend(anchor.iter().map(|&node| (node, 1.0)));
            rhs += 0.5 * (cut.virtual_in_set - cut.virtual_in_rest);
        }
        LpRow {
            terms,
            sense: RowSense::LessEqual,
            rhs,
        }
    }

    /// A node set's membership, the form of its cut with the fewest terms
    /// (the crossing edges when they are no more than either side's inner
    /// edges, else the smaller side's inner edges) and the virtual degrees
    /// on each side: what every cut row on a node set is written from.
    pub(crate) fn set_cut(&self, set: &[usize]) -> SetCut {
        let count = self.node_count;
        let mut inside = vec![false; count];
        for &node in set {
            inside[node] = true;
        }
        let size = set.len();
        let rest = count - size;
        let crossing = size * rest;
        let within_set = size * size.saturating_sub(1) / 2;
        let within_rest = rest * rest.saturating_sub(1) / 2;
        let virtual_in_set: f64 = set.iter().map(|&node| self.virtual_degree(node)).sum();
        let virtual_total: f64 = (0..count).map(|node| self.virtual_degree(node)).sum();
        let form = if crossing <= within_set.min(within_rest) {
            CutForm::Crossing
        } else if within_set <= within_rest {
            CutForm::InsideSet
        } else {
            CutForm::InsideRest
        };
        SetCut {
            inside,
            form,
            virtual_in_set,
            virtual_in_rest: virtual_total - virtual_in_set,
        }
    }

    /// The edge terms (coefficient 1) of a set's cut in its form: the
    /// crossing edges, or those inside the set, or inside its complement.
    pub(crate) fn form_edges(&self, cut: &SetCut) -> Vec<(usize, f64)> {
        let keep = |first: bool, second: bool| match cut.form {
            CutForm::Crossing => first != second,
            CutForm::InsideSet => first && second,
            CutForm::InsideRest => !first && !second,
        };
        self.edges
            .iter()
            .enumerate()
            .filter(|(_, &(first, second))| keep(cut.inside[first], cut.inside[second]))
            .map(|(edge, _)| (self.edge_column(edge), 1.0))
            .collect()
    }
}

/// Which of the three forms of a cut on a node set `S`, equal on the degree
/// rows, a row is written in (see [`Formulation::set_cut`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum CutForm {
    /// The edges crossing `S`.
    Crossing,
    /// The edges inside `S`.
    InsideSet,
    /// The edges inside the complement of `S`.
    InsideRest,
}

/// A node set prepared for writing a cut row on it
/// ([`Formulation::set_cut`]).
pub(crate) struct SetCut {
    /// Per node, whether it is in the set.
    pub(crate) inside: Vec<bool>,
    /// The form with the fewest terms.
    pub(crate) form: CutForm,
    /// Virtual root degrees of the set's nodes, summed.
    pub(crate) virtual_in_set: f64,
    /// Virtual root degrees of the other nodes, summed.
    pub(crate) virtual_in_rest: f64,
}

/// The power of two nearest to a positive finite value in log scale, kept
/// within the normal range so that dividing by it is exact.
fn power_of_two_near(value: f64) -> f64 {
    let exponent = value.log2().round().clamp(-1000.0, 1000.0);
    2f64.powi(exponent as i32)
}

/// Per ordered pair of nodes (row-major, `node_count` squared), whether
/// the two nodes share an exactly-one cluster, so that no route visits both
/// and the edge between them is never travelled.
fn conflicting_pairs(node_count: usize, clusters: &[Vec<usize>]) -> Vec<bool> {
    let mut conflicts = vec![false; node_count * node_count];
    for members in clusters {
        for &first in members {
            for &second in members {
                if first != second {
                    conflicts[first * node_count + second] = true;
                }
            }
        }
    }
    conflicts
}

/// The anchor of the subtour cuts: the virtual root of a path, the depot, a
/// mandatory node, the smallest exactly-one cluster, or none.
fn choose_root(instance: &Instance) -> Root {
    match instance.route() {
        RouteKind::Path { start, end } => Root::Virtual { start, end },
        RouteKind::DepotTour { depot } => Root::Set(vec![depot]),
        RouteKind::FreeTour => {
            if let Some(node) = (0..instance.node_count()).find(|&node| instance.is_required(node))
            {
                return Root::Set(vec![node]);
            }
            instance
                .targets()
                .iter()
                .filter(|target| target.demand == Demand::ExactlyOne)
                .min_by_key(|target| target.cover.len())
                .map(|target| Root::Set(target.cover.iter().map(|entry| entry.0).collect()))
                .unwrap_or(Root::Free)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Distances, Node};

    fn instance(count: usize) -> Instance {
        let nodes = (0..count)
            .map(|index| Node {
                position: Some((index as f64, 0.0)),
                ..Node::with_cost(1.0)
            })
            .collect();
        Instance::new(
            "line",
            RouteKind::Path {
                start: 0,
                end: count - 1,
            },
            nodes,
            Distances::Euclidean,
            1.0,
            vec![],
        )
        .unwrap()
    }

    #[test]
    fn edge_index_matches_enumeration() {
        let formulation = Formulation::new(&instance(7));
        for (edge, &(first, second)) in formulation.edges.iter().enumerate() {
            assert_eq!(formulation.edge_between(first, second), edge);
            assert_eq!(formulation.edge_between(second, first), edge);
        }
    }

    #[test]
    fn path_degree_rows_count_the_virtual_edges() {
        let formulation = Formulation::new(&instance(4));
        assert_eq!(formulation.root, Root::Virtual { start: 0, end: 3 });
        assert_eq!(formulation.model.rows[0].rhs, -1.0);
        assert_eq!(formulation.model.rows[1].rhs, 0.0);
    }
}
