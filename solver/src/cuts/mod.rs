//! Separation of generalized subtour elimination cuts: exactly on integer
//! points (connected components of the support graph) and on fractional
//! points (minimum cuts from the root), plus the two-node cuts
//! `xi_jk <= phi_k`, the node-cluster cuts `x(j : C) <= phi_j` of
//! exactly-one clusters and blossom inequalities ([`blossom`]).

pub mod blossom;
pub mod coverage_connectivity;
pub mod global_cut;
pub mod maxflow;
pub mod pool;
pub mod separators;

use crate::formulation::{Formulation, Root};
use crate::limits::StopCheck;
use crate::relax::{LpRow, RowSense};
use maxflow::FlowNetwork;

/// A cut is added only when the point violates it by more than this.
pub const CUT_VIOLATION_TOLERANCE: f64 = 1e-6;

/// Edge values at or below this are left out of the support graph.
pub const SUPPORT_EPSILON: f64 = 1e-9;

/// A separated generalized subtour elimination cut.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct SubtourCut {
    /// The node set `S`, sorted.
    pub set: Vec<usize>,
    /// The nodes `A` of `S` whose visit forces the crossing: one node, or
    /// the members of `S` in one exactly-one cluster.
    pub anchor: Vec<usize>,
    /// For a free tour, the node `l` outside `S`.
    pub partner: Option<usize>,
}

/// How a cut was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CutOrigin {
    /// A connected component of the support graph.
    Component,
    /// A minimum cut.
    MinimumCut,
}

/// Union-find over node indices.
struct Components {
    parent: Vec<usize>,
}

impl Components {
    fn new(count: usize) -> Self {
        Components {
            parent: (0..count).collect(),
        }
    }
    fn find(&mut self, node: usize) -> usize {
        let mut current = node;
        while self.parent[current] != current {
            self.parent[current] = self.parent[self.parent[current]];
            current = self.parent[current];
        }
        current
    }
    fn join(&mut self, first: usize, second: usize) {
        let (a, b) = (self.find(first), self.find(second));
        if a != b {
            self.parent[a] = b;
        }
    }
}

/// The node of `set` with the largest `phi`, ties to the lowest index.
fn strongest(set: &[usize], values: &[f64]) -> Option<usize> {
    set.iter()
        .copied()
        .max_by(|&a, &b| values[a].total_cmp(&values[b]).then(b.cmp(&a)))
}

/// Separates subtour cuts at `values`.
///
/// Always checks the connected components of the support graph (which finds
/// a violated cut at every integer point that is not one route); when
/// `fractional` is true and the components give nothing, computes a global
/// minimum cut ([`global_cut`]), tries the light cuts of its phases when
/// every node value is 0 or 1 (within [`WHOLE_VISIT_TOLERANCE`]), and when
/// none of those is violated runs minimum cuts from the root, which find a
/// violated cut whenever one exists for the chosen root. Every returned cut
/// is violated by more than [`CUT_VIOLATION_TOLERANCE`].
pub fn separate_subtours(
    formulation: &Formulation,
    values: &[f64],
    fractional: bool,
    limit: usize,
) -> Vec<(SubtourCut, LpRow, CutOrigin)> {
    separate_subtours_until(
        formulation,
        values,
        fractional,
        limit,
        &mut StopCheck::never(),
    )
}

/// [`separate_subtours`] that looks at `stop` before each connected
/// component and each minimum cut (a round over thousands of nodes can take
/// a second) and returns the cuts found so far once a limit is reached:
/// every one of them is valid, the round is only incomplete.
pub fn separate_subtours_until(
    formulation: &Formulation,
    values: &[f64],
    fractional: bool,
    limit: usize,
    stop: &mut StopCheck,
) -> Vec<(SubtourCut, LpRow, CutOrigin)> {
    let mut found = component_cuts(formulation, values, limit, stop);
    if fractional && found.len() < limit && stop.check().is_none() {
        // One global minimum cut first: when it reaches every threshold no
        // maximum flow below can find a violated cut. When every node is
        // visited or not (every threshold is 2) and a light cut of its
        // phases is violated, that round has its cuts without the flows.
        let Some(light) = light_phase_sets(formulation, values) else {
            return found;
        };
        if whole_visits(formulation, values) {
            let before = found.len();
            phase_cuts(formulation, values, &light, limit, &mut found, stop);
            if found.len() > before {
                return found;
            }
        }
        // Vertex `count` is a super source for the virtual and set roots,
        // vertex `count + 1` a super sink standing for a whole cluster.
        let support = support_network(formulation, values, 2);
        for entry in minimum_cuts(formulation, values, &support, limit - found.len(), stop) {
            if !found.iter().any(|known| known.0 == entry.0) {
                found.push(entry);
            }
        }
        other_root_cuts(formulation, values, &support, limit, &mut found, stop);
    }
    found
}

/// A node value within this of 0 or 1 counts as a whole visit (or none):
/// at a point whose visits are all whole, the subtour separation tries the
/// light cuts of the global minimum cut's phases before the maximum flows.
pub const WHOLE_VISIT_TOLERANCE: f64 = 1e-9;

/// Whether every node's value at `values` is within
/// [`WHOLE_VISIT_TOLERANCE`] of 0 or 1, as on a plain TSP whose nodes are
/// all mandatory: every subtour threshold is then 2, the same for every
/// set, so the light cuts of the global cut's phases are as good
/// candidates as the minimum cuts from the root (on fractional visits the
/// thresholds differ by set and the flows find far more cuts per round).
fn whole_visits(formulation: &Formulation, values: &[f64]) -> bool {
    values[..formulation.node_count]
        .iter()
        .all(|&value| value <= WHOLE_VISIT_TOLERANCE || value >= 1.0 - WHOLE_VISIT_TOLERANCE)
}

/// The largest right-hand side a minimum cut of the separation below is
/// compared with: `2 phi_k` for a sink `k` (a free tour's
/// `2 (phi_k + phi_l - 1)` is smaller) and `2 phi(C)` for an exactly-one
/// cluster `C`.
fn largest_threshold(formulation: &Formulation, values: &[f64]) -> f64 {
    let nodes = values[..formulation.node_count]
        .iter()
        .fold(0.0f64, |largest, &value| largest.max(value));
    let clusters = formulation
        .clusters
        .iter()
        .map(|members| members.iter().map(|&node| values[node]).sum::<f64>())
        .fold(0.0f64, f64::max);
    2.0 * nodes.max(clusters)
}

/// Whether the maximum flows of [`minimum_cuts`], [`cluster_cuts`] and
/// [`other_root_cuts`] may find a violated cut at `values`: `None` when the
/// global minimum cut of the support graph (with the virtual root's vertex
/// `node_count` and its edges when the route is a path) reaches
/// [`largest_threshold`] less the tolerance they use, since every cut they
/// compute is at least as heavy. Otherwise the node sets of the phase cuts
/// below that threshold ([`global_cut::minimum_cut_phases`]), as sides of
/// the support graph (a side may hold the virtual vertex), for
/// [`phase_cuts`]; empty when the global cut was not computed.
fn light_phase_sets(formulation: &Formulation, values: &[f64]) -> Option<Vec<Vec<usize>>> {
    let count = formulation.node_count;
    let mut edges: Vec<(usize, usize, f64)> = Vec::new();
    let mut active = vec![false; count + 1];
    for (edge, &(first, second)) in formulation.edges.iter().enumerate() {
        let value = values[formulation.edge_column(edge)];
        if value > SUPPORT_EPSILON {
            edges.push((first, second, value));
            active[first] = true;
            active[second] = true;
        }
    }
    for (node, flag) in active.iter_mut().enumerate().take(count) {
        *flag |= values[node] > SUPPORT_EPSILON;
    }
    match &formulation.root {
        Root::Virtual { start, end } => {
            edges.push((count, *start, 1.0));
            edges.push((count, *end, 1.0));
            active[count] = true;
            active[*start] = true;
            active[*end] = true;
        }
        Root::Set(members) => {
            for &member in members {
                active[member] = true;
            }
        }
        Root::Free => {}
    }
    // A cluster without support is a source of [`other_root_cuts`] that
    // the graph below does not see (at an LP point of the exactly-one rows
    // every cluster has a member with value).
    if formulation
        .clusters
        .iter()
        .any(|members| members.iter().all(|&member| !active[member]))
    {
        return Some(Vec::new());
    }
    // Only vertices with support or value and the root take part (an
    // isolated vertex without value would make every cut weightless); renumber
    // them.
    let mut local = vec![usize::MAX; count + 1];
    let mut global_of = Vec::new();
    for (vertex, &flag) in active.iter().enumerate() {
        if flag {
            local[vertex] = global_of.len();
            global_of.push(vertex);
        }
    }
    let renumbered: Vec<(usize, usize, f64)> = edges
        .iter()
        .map(|&(a, b, weight)| (local[a], local[b], weight))
        .collect();
    let below = largest_threshold(formulation, values) - CUT_VIOLATION_TOLERANCE;
    let shrunk = if whole_visits(formulation, values) {
        shrink_unit_edges(global_of.len(), &renumbered)
    } else {
        Shrunk::identity(global_of.len(), &renumbered)
    };
    let phases = global_cut::minimum_cut_phases(shrunk.members.len(), &shrunk.edges, below);
    (phases.minimum < below + shrunk.margin).then(|| {
        phases
            .light
            .iter()
            .map(|side| {
                let mut set: Vec<usize> = side
                    .iter()
                    .flat_map(|&group| shrunk.members[group].iter())
                    .map(|&vertex| global_of[vertex])
                    .collect();
                set.sort_unstable();
                set
            })
            .collect()
    })
}

/// At a point whose visits are all whole, the edges at least this heavy
/// are contracted before the global minimum cut (Padberg and Rinaldi's
/// first shrinking rule).
pub const SHRINK_EDGE_MINIMUM: f64 = 1.0 - 1e-9;

/// A graph with some edges contracted: the member vertices of each group,
/// the edges between groups, and how much lighter than the lightest cut of
/// the groups a cut of the original graph may be.
struct Shrunk {
    members: Vec<Vec<usize>>,
    edges: Vec<(usize, usize, f64)>,
    margin: f64,
}

impl Shrunk {
    /// Every vertex its own group.
    fn identity(vertices: usize, edges: &[(usize, usize, f64)]) -> Self {
        Shrunk {
            members: (0..vertices).map(|vertex| vec![vertex]).collect(),
            edges: edges.to_vec(),
            margin: 0.0,
        }
    }
}

/// Padberg and Rinaldi's first shrinking rule for a point whose visits are
/// all whole (every vertex of degree about 2, or 0): contracts the edges of
/// weight at least [`SHRINK_EDGE_MINIMUM`], keeping at least three groups.
///
/// A cut `S` that separates the ends `u`, `v` of a contracted edge gives a
/// cut that does not, `S` with `v` moved to `u`'s side, heavier by at most
/// `deg(v) - 2 x_uv` (about 0); contracting edge by edge (the degree of a
/// merged group is at most the sum of its parts' less twice the edge), the
/// sum of these bounds over the contracted edges is the margin: every cut
/// of the original graph is at least the lightest cut of the groups less
/// the margin, and every cut of the groups is a cut of the original graph
/// of the same weight. Nothing here relies on the degrees being right:
/// the margin is computed from the actual weights.
fn shrink_unit_edges(vertices: usize, edges: &[(usize, usize, f64)]) -> Shrunk {
    let mut degree = vec![0.0f64; vertices];
    for &(a, b, weight) in edges {
        if a != b {
            degree[a] += weight;
            degree[b] += weight;
        }
    }
    let mut components = Components::new(vertices);
    let mut groups = vertices;
    let mut margin = 0.0;
    let mut contracted = vec![false; edges.len()];
    for (index, &(a, b, weight)) in edges.iter().enumerate() {
        if groups <= 3 || weight < SHRINK_EDGE_MINIMUM {
            continue;
        }
        let (first, second) = (components.find(a), components.find(b));
        if first == second {
            continue;
        }
        margin += (degree[first].max(degree[second]) - 2.0 * weight).max(0.0);
        let merged = degree[first] + degree[second] - 2.0 * weight;
        components.join(first, second);
        degree[components.find(first)] = merged;
        groups -= 1;
        contracted[index] = true;
    }
    let mut group_of = vec![usize::MAX; vertices];
    let mut members: Vec<Vec<usize>> = Vec::with_capacity(groups);
    for vertex in 0..vertices {
        let leader = components.find(vertex);
        if group_of[leader] == usize::MAX {
            group_of[leader] = members.len();
            members.push(Vec::new());
        }
        members[group_of[leader]].push(vertex);
    }
    let shrunk_edges = edges
        .iter()
        .zip(&contracted)
        .filter(|&(_, &gone)| !gone)
        .map(|(&(a, b, weight), _)| {
            let (first, second) = (components.find(a), components.find(b));
            (group_of[first], group_of[second], weight)
        })
        .collect();
    Shrunk {
        members,
        edges: shrunk_edges,
        margin,
    }
}

/// The subtour cuts of the light phase sets `sides` ([`light_phase_sets`])
/// that `values` violates, until `found` holds `limit` cuts: each side is
/// turned into a node set `S` that a route must enter and leave (the side
/// without the virtual vertex; for a [`Root::Set`], the side disjoint
/// from the root, none when both sides meet it), anchored at its strongest
/// node and, for a [`Root::Free`] formulation, partnered with the
/// strongest node outside. Every cut is checked like the others
/// ([`accept`]); which sets are tried decides only how many are found.
fn phase_cuts(
    formulation: &Formulation,
    values: &[f64],
    sides: &[Vec<usize>],
    limit: usize,
    found: &mut Vec<(SubtourCut, LpRow, CutOrigin)>,
    stop: &mut StopCheck,
) {
    let count = formulation.node_count;
    let mut inside = vec![false; count + 1];
    for side in sides {
        if found.len() >= limit || stop.check().is_some() {
            return;
        }
        side.iter().for_each(|&vertex| inside[vertex] = true);
        let mut keep_side = !inside[count];
        if let Root::Set(members) = &formulation.root {
            let meets_side = members.iter().any(|&member| inside[member]);
            let meets_rest = members.iter().any(|&member| !inside[member]);
            if meets_side && meets_rest {
                side.iter().for_each(|&vertex| inside[vertex] = false);
                continue;
            }
            keep_side = !meets_side;
        }
        let set: Vec<usize> = (0..count)
            .filter(|&node| inside[node] == keep_side)
            .collect();
        side.iter().for_each(|&vertex| inside[vertex] = false);
        let Some(strong) = strongest(&set, values) else {
            continue;
        };
        let partner = match formulation.root {
            Root::Free => {
                let outside: Vec<usize> = (0..count).filter(|node| !set.contains(node)).collect();
                match strongest(&outside, values) {
                    Some(node) => Some(node),
                    None => continue,
                }
            }
            _ => None,
        };
        let anchor = formulation.anchor_set(&set, strong);
        let cut = SubtourCut {
            set,
            anchor,
            partner,
        };
        accept(formulation, values, cut, CutOrigin::MinimumCut, found);
    }
}

fn is_root_node(formulation: &Formulation, node: usize) -> bool {
    match &formulation.root {
        Root::Set(members) => members.contains(&node),
        _ => false,
    }
}

fn accept(
    formulation: &Formulation,
    values: &[f64],
    cut: SubtourCut,
    origin: CutOrigin,
    found: &mut Vec<(SubtourCut, LpRow, CutOrigin)>,
) {
    let row = formulation.subtour_row(&cut.set, &cut.anchor, cut.partner);
    if row.violation(values) > CUT_VIOLATION_TOLERANCE && !found.iter().any(|entry| entry.0 == cut)
    {
        found.push((cut, row, origin));
    }
}

fn component_cuts(
    formulation: &Formulation,
    values: &[f64],
    limit: usize,
    stop: &mut StopCheck,
) -> Vec<(SubtourCut, LpRow, CutOrigin)> {
    let count = formulation.node_count;
    let mut components = Components::new(count);
    for (edge, &(first, second)) in formulation.edges.iter().enumerate() {
        if values[formulation.edge_column(edge)] > SUPPORT_EPSILON {
            components.join(first, second);
        }
    }
    match formulation.root {
        Root::Virtual { start, end } => components.join(start, end),
        Root::Set(ref members) => {
            for pair in members.windows(2) {
                components.join(pair[0], pair[1]);
            }
        }
        Root::Free => {}
    }
    let mut groups: Vec<Vec<usize>> = vec![Vec::new(); count];
    for node in 0..count {
        let leader = components.find(node);
        groups[leader].push(node);
    }
    let groups: Vec<Vec<usize>> = groups
        .into_iter()
        .filter(|group| group.iter().any(|&node| values[node] > SUPPORT_EPSILON))
        .collect();
    let mut found = Vec::new();
    if groups.len() < 2 {
        return found;
    }
    for group in &groups {
        if found.len() >= limit || stop.check().is_some() {
            break;
        }
        let Some(strong) = strongest(group, values) else {
            continue;
        };
        let anchor = formulation.anchor_set(group, strong);
        let cut = match formulation.root {
            Root::Virtual { start, .. } => {
                if group.contains(&start) {
                    continue;
                }
                SubtourCut {
                    set: group.clone(),
                    anchor,
                    partner: None,
                }
            }
            Root::Set(_) => {
                if group.iter().any(|&node| is_root_node(formulation, node)) {
                    continue;
                }
                SubtourCut {
                    set: group.clone(),
                    anchor,
                    partner: None,
                }
            }
            Root::Free => {
                let outside: Vec<usize> = (0..count).filter(|node| !group.contains(node)).collect();
                let Some(partner) = strongest(&outside, values) else {
                    continue;
                };
                SubtourCut {
                    set: group.clone(),
                    anchor,
                    partner: Some(partner),
                }
            }
        };
        accept(formulation, values, cut, CutOrigin::Component, &mut found);
    }
    found
}

/// Minimum cuts from the formulation's root over `support` (the support
/// network of `values` with its two extra vertices).
fn minimum_cuts(
    formulation: &Formulation,
    values: &[f64],
    support: &FlowNetwork,
    limit: usize,
    stop: &mut StopCheck,
) -> Vec<(SubtourCut, LpRow, CutOrigin)> {
    let count = formulation.node_count;
    let mut network = support.clone();
    let (source, free_partner) = match &formulation.root {
        Root::Virtual { start, end } => {
            network.add_edge(count, *start, 1.0);
            network.add_edge(count, *end, 1.0);
            (count, None)
        }
        Root::Set(members) => {
            for &member in members {
                network.add_edge(count, member, f64::INFINITY);
            }
            (count, None)
        }
        Root::Free => {
            let all: Vec<usize> = (0..count).collect();
            match strongest(&all, values) {
                Some(node) => (node, Some(node)),
                None => return Vec::new(),
            }
        }
    };
    let mut order: Vec<usize> = (0..count)
        .filter(|&node| node != source && values[node] > SUPPORT_EPSILON)
        .filter(|&node| !is_root_node(formulation, node))
        .collect();
    order.sort_by(|&a, &b| values[b].total_cmp(&values[a]).then(a.cmp(&b)));
    let mut found = Vec::new();
    sink_cuts(
        formulation,
        values,
        &mut network,
        (source, free_partner),
        &order,
        limit,
        &mut found,
        stop,
    );
    if free_partner.is_none() {
        cluster_cuts(
            formulation,
            values,
            &network,
            source,
            limit,
            &mut found,
            stop,
        );
    }
    found
}

/// The support graph of `values` as a flow network, with `extra` more
/// vertices after the nodes (super sources and sinks).
fn support_network(formulation: &Formulation, values: &[f64], extra: usize) -> FlowNetwork {
    let mut network = FlowNetwork::new(formulation.node_count + extra);
    for (edge, &(first, second)) in formulation.edges.iter().enumerate() {
        let value = values[formulation.edge_column(edge)];
        if value > SUPPORT_EPSILON {
            network.add_edge(first, second, value);
        }
    }
    network
}

/// Minimum cuts from `source` (with, for a free tour, its `partner`: the
/// same node) to each of `sinks` in turn, skipping sinks already inside a
/// cut found here: the sink side `S` of a cut below `2 phi_sink` (with a
/// partner: `2 (phi_sink + phi_partner - 1)`) gives the subtour cut of `S`,
/// anchored at its strongest node. Stops when `found` holds `limit` cuts.
#[allow(clippy::too_many_arguments)]
fn sink_cuts(
    formulation: &Formulation,
    values: &[f64],
    network: &mut FlowNetwork,
    (source, partner): (usize, Option<usize>),
    sinks: &[usize],
    limit: usize,
    found: &mut Vec<(SubtourCut, LpRow, CutOrigin)>,
    stop: &mut StopCheck,
) {
    let count = formulation.node_count;
    let mut covered = vec![false; count];
    for &sink in sinks {
        if found.len() >= limit || stop.check().is_some() {
            return;
        }
        if covered[sink] {
            continue;
        }
        let threshold = match partner {
            Some(partner) => 2.0 * (values[sink] + values[partner] - 1.0),
            None => 2.0 * values[sink],
        };
        if threshold <= CUT_VIOLATION_TOLERANCE {
            continue;
        }
        network.reset();
        let flow = network.max_flow(source, sink, threshold);
        if flow >= threshold - CUT_VIOLATION_TOLERANCE {
            continue;
        }
        let source_side = network.source_side(source);
        let set: Vec<usize> = (0..count).filter(|&node| !source_side[node]).collect();
        for &node in &set {
            covered[node] = true;
        }
        let strong = strongest(&set, values).unwrap_or(sink);
        let anchor = formulation.anchor_set(&set, strong);
        let cut = SubtourCut {
            set,
            anchor,
            partner,
        };
        accept(formulation, values, cut, CutOrigin::MinimumCut, found);
    }
}

/// Cuts separating the root from a whole exactly-one cluster `C` (one of
/// whose members every route visits): `x(delta(S)) >= 2 phi(C)` for
/// `S` containing `C`, found by a minimum cut to a super sink joined to the
/// members of `C`.
fn cluster_cuts(
    formulation: &Formulation,
    values: &[f64],
    base: &FlowNetwork,
    source: usize,
    limit: usize,
    found: &mut Vec<(SubtourCut, LpRow, CutOrigin)>,
    stop: &mut StopCheck,
) {
    let count = formulation.node_count;
    let super_sink = count + 1;
    for members in &formulation.clusters {
        if found.len() >= limit || stop.check().is_some() {
            break;
        }
        if members.iter().any(|&node| is_root_node(formulation, node)) {
            continue;
        }
        let threshold = 2.0 * members.iter().map(|&node| values[node]).sum::<f64>();
        let mut network = base.clone();
        network.reset();
        for &member in members {
            network.add_edge(super_sink, member, f64::INFINITY);
        }
        let flow = network.max_flow(source, super_sink, threshold);
        if flow >= threshold - CUT_VIOLATION_TOLERANCE {
            continue;
        }
        let source_side = network.source_side(source);
        let set: Vec<usize> = (0..count).filter(|&node| !source_side[node]).collect();
        let anchor: Vec<usize> = members
            .iter()
            .copied()
            .filter(|member| set.contains(member))
            .collect();
        let cut = SubtourCut {
            set,
            anchor,
            partner: None,
        };
        accept(formulation, values, cut, CutOrigin::MinimumCut, found);
    }
}

/// The two-node cuts `xi_jk <= phi_k` (the subtour cuts of the pairs) that
/// `values` violates, at most `limit` of them.
pub fn separate_edge_node(formulation: &Formulation, values: &[f64], limit: usize) -> Vec<LpRow> {
    let mut rows = Vec::new();
    for (edge, &(first, second)) in formulation.edges.iter().enumerate() {
        let column = formulation.edge_column(edge);
        let value = values[column];
        if value <= SUPPORT_EPSILON {
            continue;
        }
        for node in [first, second] {
            if value > values[node] + CUT_VIOLATION_TOLERANCE && formulation.model.lower[node] < 1.0
            {
                rows.push(LpRow {
                    terms: vec![(column, 1.0), (node, -1.0)],
                    sense: RowSense::LessEqual,
                    rhs: 0.0,
                });
                if rows.len() >= limit {
                    return rows;
                }
            }
        }
    }
    rows
}

/// The node-cluster cuts `x(j : C) <= phi_j` that `values` violates, at
/// most `limit` of them: a route through at least three nodes leaves a
/// node `j` along two edges to distinct nodes, and at most one member of an
/// exactly-one cluster `C` is visited, so at most one of `j`'s edges goes
/// into `C`. (Members of `C` itself have no edge into `C`: the formulation
/// fixes those edges at 0.)
pub fn separate_node_cluster(
    formulation: &Formulation,
    values: &[f64],
    limit: usize,
) -> Vec<LpRow> {
    let mut rows = Vec::new();
    if formulation.clusters.is_empty() {
        return rows;
    }
    let count = formulation.node_count;
    let mut incident: Vec<Vec<(usize, usize)>> = vec![Vec::new(); count];
    for (edge, &(first, second)) in formulation.edges.iter().enumerate() {
        let column = formulation.edge_column(edge);
        if values[column] > SUPPORT_EPSILON {
            incident[first].push((second, column));
            incident[second].push((first, column));
        }
    }
    let mut into_cluster = vec![0.0; formulation.clusters.len()];
    let mut touched: Vec<usize> = Vec::new();
    for (node, edges) in incident.iter().enumerate() {
        if edges.len() < 2 {
            continue;
        }
        for &(other, column) in edges {
            if let Some(cluster) = formulation.cluster_of[other] {
                if into_cluster[cluster] == 0.0 {
                    touched.push(cluster);
                }
                into_cluster[cluster] += values[column];
            }
        }
        for &cluster in &touched {
            if into_cluster[cluster] > values[node] + CUT_VIOLATION_TOLERANCE && rows.len() < limit
            {
                let members = &formulation.clusters[cluster];
                let mut terms: Vec<(usize, f64)> = members
                    .iter()
                    .filter(|&&member| member != node)
                    .map(|&member| {
                        (
                            formulation.edge_column(formulation.edge_between(node, member)),
                            1.0,
                        )
                    })
                    .collect();
                terms.push((node, -1.0));
                rows.push(LpRow {
                    terms,
                    sense: RowSense::LessEqual,
                    rhs: 0.0,
                });
            }
            into_cluster[cluster] = 0.0;
        }
        touched.clear();
    }
    rows
}

/// Minimum cuts from other exactly-one clusters than the formulation's
/// root, when the root is a cluster: a set `S` that misses any cluster
/// must be entered and left, so the cuts of sets that split the root
/// cluster are found from a cluster they miss. Clusters are tried in
/// decreasing order of their largest `phi` until `found` holds `limit`
/// cuts, each over a copy of `base` (the support network, whose vertex
/// `node_count` becomes the cluster's super source).
fn other_root_cuts(
    formulation: &Formulation,
    values: &[f64],
    base: &FlowNetwork,
    limit: usize,
    found: &mut Vec<(SubtourCut, LpRow, CutOrigin)>,
    stop: &mut StopCheck,
) {
    let Root::Set(root) = &formulation.root else {
        return;
    };
    if !formulation.clusters.iter().any(|members| members == root) {
        return;
    }
    let count = formulation.node_count;
    let largest = |members: &[usize]| {
        members
            .iter()
            .map(|&node| values[node])
            .fold(0.0f64, f64::max)
    };
    let mut order: Vec<usize> = (0..formulation.clusters.len())
        .filter(|&cluster| formulation.clusters[cluster] != *root)
        .collect();
    order.sort_by(|&a, &b| {
        largest(&formulation.clusters[b])
            .total_cmp(&largest(&formulation.clusters[a]))
            .then(a.cmp(&b))
    });
    let source = count;
    for &cluster in &order {
        if found.len() >= limit || stop.check().is_some() {
            return;
        }
        let members = &formulation.clusters[cluster];
        let mut network = base.clone();
        for &member in members {
            network.add_edge(source, member, f64::INFINITY);
        }
        let mut sinks: Vec<usize> = (0..count)
            .filter(|node| values[*node] > SUPPORT_EPSILON && !members.contains(node))
            .collect();
        sinks.sort_by(|&a, &b| values[b].total_cmp(&values[a]).then(a.cmp(&b)));
        sink_cuts(
            formulation,
            values,
            &mut network,
            (source, None),
            &sinks,
            limit,
            found,
            stop,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::{random_instance, Rng};
    use proptest::prelude::*;

    /// Everything the maximum-flow stage finds at `values`.
    fn flow_stage_cuts(formulation: &Formulation, values: &[f64]) -> usize {
        let mut stop = StopCheck::never();
        let support = support_network(formulation, values, 2);
        let mut found = minimum_cuts(formulation, values, &support, usize::MAX, &mut stop);
        other_root_cuts(
            formulation,
            values,
            &support,
            usize::MAX,
            &mut found,
            &mut stop,
        );
        found.len()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(3000))]

        /// The global minimum cut only skips the maximum flows when they
        /// would find nothing: at random points (values in quarters, many
        /// of them 0 or 1) of random instances of every kind.
        #[test]
        fn a_skipped_flow_stage_would_have_found_nothing(
            count in 3usize..=9,
            kind in 0u8..3,
            seed in any::<u64>(),
        ) {
            let instance = random_instance(count, kind, seed);
            let formulation = Formulation::new(&instance);
            let mut rng = Rng::new(seed ^ 0xc0ffee);
            let columns = formulation.node_count + formulation.edges.len();
            for _ in 0..8 {
                let values: Vec<f64> = (0..columns)
                    .map(|_| [0.0, 0.0, 0.25, 0.5, 0.75, 1.0, 1.0][rng.below(7)])
                    .collect();
                if light_phase_sets(&formulation, &values).is_none() {
                    prop_assert_eq!(flow_stage_cuts(&formulation, &values), 0);
                }
            }
        }

        /// The same at points whose visits are all whole, where the unit
        /// edges are shrunk and the phase cuts may replace the flows: half
        /// the sum of two random 2-factors of the visited nodes (many
        /// edges at 1, degrees exactly 2, often subtours), and whenever
        /// the flows find a cut the separation finds one too.
        #[test]
        fn shrinking_keeps_every_violated_cut_in_reach(
            count in 6usize..=12,
            kind in 0u8..3,
            seed in any::<u64>(),
        ) {
            let instance = random_instance(count, kind, seed);
            let formulation = Formulation::new(&instance);
            let mut rng = Rng::new(seed ^ 0x5a1e);
            let columns = formulation.node_count + formulation.edges.len();
            for _ in 0..8 {
                let mut values = vec![0.0; columns];
                let visited: Vec<usize> = (0..count)
                    .filter(|&node| {
                        formulation.model.lower[node] >= 1.0 || rng.below(4) != 0
                    })
                    .collect();
                if visited.len() < 3 {
                    continue;
                }
                for &node in &visited {
                    values[node] = 1.0;
                }
                for _ in 0..2 {
                    let mut order = visited.clone();
                    for index in (1..order.len()).rev() {
                        order.swap(index, rng.below(index + 1));
                    }
                    // Cycles of at least three nodes along the shuffled order.
                    let mut start = 0;
                    while start < order.len() {
                        let left = order.len() - start;
                        let length = if left < 6 { left } else { 3 + rng.below(left - 5) };
                        let cycle = &order[start..start + length];
                        for index in 0..length {
                            let (first, second) = (cycle[index], cycle[(index + 1) % length]);
                            let column = formulation.edge_column(formulation.edge_between(first, second));
                            values[column] += 0.5;
                        }
                        start += length;
                    }
                }
                let flows = flow_stage_cuts(&formulation, &values);
                if light_phase_sets(&formulation, &values).is_none() {
                    prop_assert_eq!(flows, 0);
                }
                if flows > 0 {
                    prop_assert!(!separate_subtours(&formulation, &values, true, usize::MAX).is_empty());
                }
            }
        }
    }
}
