//! A compact mixed-integer program of an instance, written as CPLEX LP or
//! free MPS text, so that any MILP solver can solve the same model. Nothing
//! here solves anything.
//!
//! # The model ([`build_milp`])
//! - `y<j>` in {0, 1}: node `j` is visited (fixed at 1 for a required node:
//!   mandatory, a path end, the depot).
//! - `x<j>_<k>` (`j < k`): how often edge `jk` is travelled, in {0, 1}, or in
//!   {0, 1, 2} where a route through exactly two nodes may use it there and
//!   back (see below).
//! - `f<j>_<k>`, `f<k>_<j>` >= 0: a single-commodity flow along the edges.
//! - objective `sum_j c_j y_j + gamma * sum_e d_e x_e`;
//! - `deg<j>`: `x(delta(j)) = 2 y_j`, or `= 1` at the ends of a path;
//! - `cov<i>`: the capped, log-transformed coverage row of probability
//!   target `i` exactly as [`Instance::coverage_rows`] gives it,
//!   `sum_j min(a_ij / b_i, 1) y_j >= 1 - COVERAGE_TOLERANCE` (the one
//!   definition of "covered" that the solver, the reference solver and the
//!   route check use, see [`COVERAGE_TOLERANCE`]);
//! - `one<i>`: `sum_{j in C_i} y_j = 1` for an exactly-one target;
//! - connectivity: the source (path start, depot, or for a free tour the one
//!   node with `r<j> = 1`, `sum_j r_j = 1`, `r_j <= y_j`) sends one unit to
//!   every other visited node: `bal<j>`: inflow - outflow `= y_j` (free tour:
//!   `= y_j - g_j` with a supply `0 <= g_j <= n r_j`), and `cap<a>`:
//!   `f_a <= (n - 1) x_e` on both arcs of every edge.
//!
//! # Small routes
//! The model is exact for every route the crate accepts. With the degree
//! rows, the travelled edges form cycles (and, for a path, one path from
//! start to end); the flow leaves only one of them. A double edge (`x_e = 2`)
//! is a cycle through its two nodes alone, so connectivity allows it only
//! when the route visits exactly those two nodes, which is what the route
//! kinds prescribe (a depot tour through one other node, a free tour through
//! two nodes, both travelling that edge twice). A depot tour through the
//! depot alone and a free tour through one node travel nothing. Edges are
//! therefore integer in {0, 1, 2} where such a two-node route is possible:
//! edges at the depot of a depot tour, every edge of a free tour; but binary
//! when every route is known to visit at least three nodes
//! ([`min_route_nodes`]: required nodes plus disjoint exactly-one clusters),
//! and always binary for a path (a path with no stop travels `start`–`end`
//! once).

use std::fmt::Write as _;
use std::path::Path;

use crate::error::ReadError;
use crate::model::{Demand, Instance, RouteKind, COVERAGE_TOLERANCE};

/// The two text formats of [`Milp`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MilpFormat {
    /// CPLEX LP format.
    Lp,
    /// Free-format MPS.
    Mps,
}

/// The sense of a [`MilpRow`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MilpSense {
    /// `terms >= rhs`.
    GreaterEqual,
    /// `terms <= rhs`.
    LessEqual,
    /// `terms = rhs`.
    Equal,
}

/// One column of a [`Milp`].
#[derive(Debug, Clone, PartialEq)]
pub struct MilpColumn {
    /// The column name (letters, digits and `_`, never starting with `e`).
    pub name: String,
    /// Objective coefficient.
    pub cost: f64,
    /// Lower bound (finite).
    pub lower: f64,
    /// Upper bound (`f64::INFINITY` for none).
    pub upper: f64,
    /// Whether the column is integer.
    pub integer: bool,
}

/// One row of a [`Milp`].
#[derive(Debug, Clone, PartialEq)]
pub struct MilpRow {
    /// The row name.
    pub name: String,
    /// `(column, coefficient)` pairs, columns distinct.
    pub terms: Vec<(usize, f64)>,
    /// The sense.
    pub sense: MilpSense,
    /// The right-hand side.
    pub rhs: f64,
}

/// A mixed-integer linear program in minimisation form.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Milp {
    /// The model name (the instance name).
    pub name: String,
    /// The columns.
    pub columns: Vec<MilpColumn>,
    /// The rows.
    pub rows: Vec<MilpRow>,
    /// Column of `y<j>` for node `j`.
    pub node_columns: Vec<usize>,
    /// `(j, k, column)` of every edge `x<j>_<k>`, `j < k`.
    pub edge_columns: Vec<(usize, usize, usize)>,
}

impl Milp {
    fn column(&mut self, name: String, cost: f64, bounds: (f64, f64), integer: bool) -> usize {
        self.columns.push(MilpColumn {
            name,
            cost,
            lower: bounds.0,
            upper: bounds.1,
            integer,
        });
        self.columns.len() - 1
    }

    fn row(&mut self, name: String, terms: Vec<(usize, f64)>, sense: MilpSense, rhs: f64) {
        self.rows.push(MilpRow {
            name,
            terms,
            sense,
            rhs,
        });
    }

    /// The objective of a point (one value per column).
    pub fn objective_of(&self, values: &[f64]) -> f64 {
        self.columns
            .iter()
            .zip(values)
            .map(|(column, value)| column.cost * value)
            .sum()
    }

    /// The model as text in the given format.
    pub fn to_text(&self, format: MilpFormat) -> String {
        match format {
            MilpFormat::Lp => self.to_lp_string(),
            MilpFormat::Mps => self.to_mps_string(),
        }
    }

    /// The model in CPLEX LP format: `Minimize`, `Subject To`, `Bounds`,
    /// `General`, `Binary`, `End`; long expressions are wrapped, eight terms
    /// to a line.
    pub fn to_lp_string(&self) -> String {
        let mut text = String::new();
        let _ = writeln!(text, "\\ covertour MILP of {}", self.name);
        text.push_str("Minimize\n obj:");
        let objective: Vec<(usize, f64)> = self
            .columns
            .iter()
            .enumerate()
            .filter(|(_, column)| column.cost != 0.0)
            .map(|(index, column)| (index, column.cost))
            .collect();
        if objective.is_empty() {
            // An empty objective still needs a term.
            let _ = write!(
                text,
                " + 0 {}",
                self.columns.first().map_or("y0", |column| &column.name)
            );
        }
        self.write_lp_terms(&mut text, &objective);
        text.push_str("\nSubject To\n");
        for row in &self.rows {
            let _ = write!(text, " {}:", row.name);
            self.write_lp_terms(&mut text, &row.terms);
            let sense = match row.sense {
                MilpSense::GreaterEqual => ">=",
                MilpSense::LessEqual => "<=",
                MilpSense::Equal => "=",
            };
            let _ = writeln!(text, " {sense} {}", number(row.rhs));
        }
        text.push_str("Bounds\n");
        for column in &self.columns {
            let binary = column.integer && column.lower == 0.0 && column.upper == 1.0;
            if binary {
                continue;
            }
            if column.lower == column.upper {
                let _ = writeln!(text, " {} = {}", column.name, number(column.lower));
            } else if column.upper.is_infinite() {
                if column.lower != 0.0 {
                    let _ = writeln!(text, " {} >= {}", column.name, number(column.lower));
                }
            } else {
                let _ = writeln!(
                    text,
                    " {} <= {} <= {}",
                    number(column.lower),
                    column.name,
                    number(column.upper)
                );
            }
        }
        let general: Vec<&str> = self
            .columns
            .iter()
            .filter(|column| column.integer && !(column.lower == 0.0 && column.upper == 1.0))
            .map(|column| column.name.as_str())
            .collect();
        let binary: Vec<&str> = self
            .columns
            .iter()
            .filter(|column| column.integer && column.lower == 0.0 && column.upper == 1.0)
            .map(|column| column.name.as_str())
            .collect();
        for (header, names) in [("General", general), ("Binary", binary)] {
            if names.is_empty() {
                continue;
            }
            let _ = writeln!(text, "{header}");
            for chunk in names.chunks(8) {
                let _ = writeln!(text, " {}", chunk.join(" "));
            }
        }
        text.push_str("End\n");
        text
    }

    fn write_lp_terms(&self, text: &mut String, terms: &[(usize, f64)]) {
        for (position, &(column, coefficient)) in terms.iter().enumerate() {
            if position > 0 && position % 8 == 0 {
                text.push_str("\n   ");
            }
            let sign = if coefficient < 0.0 { '-' } else { '+' };
            let _ = write!(
                text,
                " {sign} {} {}",
                number(coefficient.abs()),
                self.columns[column].name
            );
        }
    }

    /// The model in free MPS format. Every column carries explicit bounds
    /// (`BV` for binaries, `UP` for other integers, `FX` for fixed
    /// columns), so that no reader's default for integer columns matters.
    pub fn to_mps_string(&self) -> String {
        let mut text = String::new();
        let _ = writeln!(text, "NAME {}", mps_name(&self.name));
        text.push_str("ROWS\n N obj\n");
        for row in &self.rows {
            let sense = match row.sense {
                MilpSense::GreaterEqual => 'G',
                MilpSense::LessEqual => 'L',
                MilpSense::Equal => 'E',
            };
            let _ = writeln!(text, " {sense} {}", row.name);
        }
        let mut by_column: Vec<Vec<(usize, f64)>> = vec![Vec::new(); self.columns.len()];
        for (row_index, row) in self.rows.iter().enumerate() {
            for &(column, coefficient) in &row.terms {
                by_column[column].push((row_index, coefficient));
            }
        }
        text.push_str("COLUMNS\n");
        let mut in_integer_block = false;
        let mut markers = 0;
        for (index, column) in self.columns.iter().enumerate() {
            if column.integer != in_integer_block {
                let kind = if column.integer { "INTORG" } else { "INTEND" };
                let _ = writeln!(text, " MARKER{markers} 'MARKER' '{kind}'");
                markers += 1;
                in_integer_block = column.integer;
            }
            let _ = writeln!(text, " {} obj {}", column.name, number(column.cost));
            for &(row, coefficient) in &by_column[index] {
                let _ = writeln!(
                    text,
                    " {} {} {}",
                    column.name,
                    self.rows[row].name,
                    number(coefficient)
                );
            }
        }
        if in_integer_block {
            let _ = writeln!(text, " MARKER{markers} 'MARKER' 'INTEND'");
        }
        text.push_str("RHS\n");
        for row in &self.rows {
            if row.rhs != 0.0 {
                let _ = writeln!(text, " RHS {} {}", row.name, number(row.rhs));
            }
        }
        text.push_str("BOUNDS\n");
        for column in &self.columns {
            let name = &column.name;
            if column.lower == column.upper {
                let _ = writeln!(text, " FX BND {name} {}", number(column.lower));
            } else if column.integer && column.lower == 0.0 && column.upper == 1.0 {
                let _ = writeln!(text, " BV BND {name}");
            } else {
                if column.lower != 0.0 {
                    let _ = writeln!(text, " LO BND {name} {}", number(column.lower));
                }
                if column.upper.is_finite() {
                    let _ = writeln!(text, " UP BND {name} {}", number(column.upper));
                }
            }
        }
        text.push_str("ENDATA\n");
        text
    }
}

/// A number in the shortest form that reads back to the same `f64`.
fn number(value: f64) -> String {
    if value == 0.0 {
        "0".into()
    } else {
        format!("{value}")
    }
}

/// A name without white space, for the MPS `NAME` line.
fn mps_name(name: &str) -> String {
    let cleaned: String = name
        .chars()
        .map(|character| {
            if character.is_ascii_graphic() {
                character
            } else {
                '_'
            }
        })
        .collect();
    if cleaned.is_empty() {
        "covertour".into()
    } else {
        cleaned
    }
}

/// A lower bound on the number of nodes of every route: the required nodes,
/// plus a greedy set of exactly-one clusters disjoint from them and from
/// each other (each must contribute a node of its own).
pub fn min_route_nodes(instance: &Instance) -> usize {
    let count = instance.node_count();
    let mut taken: Vec<bool> = (0..count).map(|node| instance.is_required(node)).collect();
    let mut total = taken.iter().filter(|&&required| required).count();
    for target in instance.targets() {
        if target.demand != Demand::ExactlyOne {
            continue;
        }
        if target.cover.iter().all(|&(node, _)| !taken[node]) {
            total += 1;
            for &(node, _) in &target.cover {
                taken[node] = true;
            }
        }
    }
    total
}

/// Builds the MILP of an instance (see the [module documentation](self)).
pub fn build_milp(instance: &Instance) -> Milp {
    let count = instance.node_count();
    let route = instance.route();
    let mut milp = Milp {
        name: instance.name().to_string(),
        ..Milp::default()
    };
    for node in 0..count {
        let lower = if instance.is_required(node) { 1.0 } else { 0.0 };
        let column = milp.column(
            format!("y{node}"),
            instance.nodes()[node].cost,
            (lower, 1.0),
            true,
        );
        milp.node_columns.push(column);
    }
    let at_least_three = min_route_nodes(instance) >= 3;
    let double_allowed = |first: usize, second: usize| match route {
        RouteKind::Path { .. } => false,
        _ if at_least_three => false,
        RouteKind::DepotTour { depot } => first == depot || second == depot,
        RouteKind::FreeTour => true,
    };
    for first in 0..count {
        for second in first + 1..count {
            let upper = if double_allowed(first, second) {
                2.0
            } else {
                1.0
            };
            let cost = instance.travel_weight() * instance.distance(first, second);
            let column = milp.column(format!("x{first}_{second}"), cost, (0.0, upper), true);
            milp.edge_columns.push((first, second, column));
        }
    }
    // Degree rows.
    let mut incident: Vec<Vec<usize>> = vec![Vec::new(); count];
    for &(first, second, column) in &milp.edge_columns {
        incident[first].push(column);
        incident[second].push(column);
    }
    // A tour through one node travels nothing: `a<j>` = 1 marks that node
    // (its degree row then reads 0), and `alone` keeps every other node out.
    let single_possible =
        !matches!(route, RouteKind::Path { .. }) && min_route_nodes(instance) <= 1;
    let mut alone_terms = Vec::new();
    for (node, edges_at_node) in incident.iter().enumerate() {
        let mut terms: Vec<(usize, f64)> =
            edges_at_node.iter().map(|&column| (column, 1.0)).collect();
        let is_path_end =
            matches!(route, RouteKind::Path { start, end } if node == start || node == end);
        let rhs = if is_path_end {
            1.0
        } else {
            terms.push((milp.node_columns[node], -2.0));
            0.0
        };
        let may_be_alone = single_possible
            && match route {
                RouteKind::DepotTour { depot } => node == depot,
                _ => true,
            };
        if may_be_alone {
            let alone = milp.column(format!("a{node}"), 0.0, (0.0, 1.0), true);
            terms.push((alone, 2.0));
            alone_terms.push(alone);
            milp.row(
                format!("alonesel{node}"),
                vec![(alone, 1.0), (milp.node_columns[node], -1.0)],
                MilpSense::LessEqual,
                0.0,
            );
        }
        milp.row(format!("deg{node}"), terms, MilpSense::Equal, rhs);
    }
    if !alone_terms.is_empty() {
        // sum_j y_j + (n - 1) sum_j a_j <= n: a node alone means no other.
        let mut terms: Vec<(usize, f64)> = milp
            .node_columns
            .iter()
            .map(|&column| (column, 1.0))
            .collect();
        terms.extend(
            alone_terms
                .iter()
                .map(|&column| (column, (count - 1) as f64)),
        );
        milp.row("alone".into(), terms, MilpSense::LessEqual, count as f64);
    }
    if route == RouteKind::FreeTour {
        let terms = milp
            .node_columns
            .iter()
            .map(|&column| (column, 1.0))
            .collect();
        milp.row("nonempty".into(), terms, MilpSense::GreaterEqual, 1.0);
    }
    // Coverage and exactly-one rows.
    for row in instance.coverage_rows() {
        let rhs = 1.0 - COVERAGE_TOLERANCE;
        let terms = row
            .terms
            .iter()
            .map(|&(node, coefficient)| (milp.node_columns[node], coefficient))
            .collect();
        milp.row(
            format!("cov{}", row.target),
            terms,
            MilpSense::GreaterEqual,
            rhs,
        );
    }
    for (index, target) in instance.targets().iter().enumerate() {
        if target.demand == Demand::ExactlyOne {
            let terms = target
                .cover
                .iter()
                .map(|&(node, _)| (milp.node_columns[node], 1.0))
                .collect();
            milp.row(format!("one{index}"), terms, MilpSense::Equal, 1.0);
        }
    }
    add_flow(&mut milp, instance);
    milp
}

/// The single-commodity flow of the connectivity constraints.
fn add_flow(milp: &mut Milp, instance: &Instance) {
    let count = instance.node_count();
    if count < 2 {
        return;
    }
    let capacity = (count - 1) as f64;
    let mut inflow: Vec<Vec<(usize, f64)>> = vec![Vec::new(); count];
    let edges = milp.edge_columns.clone();
    for (first, second, edge) in edges {
        for (from, to) in [(first, second), (second, first)] {
            let arc = milp.column(format!("f{from}_{to}"), 0.0, (0.0, f64::INFINITY), false);
            inflow[to].push((arc, 1.0));
            inflow[from].push((arc, -1.0));
            milp.row(
                format!("cap{from}_{to}"),
                vec![(arc, 1.0), (edge, -capacity)],
                MilpSense::LessEqual,
                0.0,
            );
        }
    }
    let source = match instance.route() {
        RouteKind::Path { start, .. } => Some(start),
        RouteKind::DepotTour { depot } => Some(depot),
        RouteKind::FreeTour => None,
    };
    match source {
        Some(source) => {
            for (node, balance) in inflow.into_iter().enumerate() {
                if node == source {
                    continue;
                }
                let mut terms = balance;
                terms.push((milp.node_columns[node], -1.0));
                milp.row(format!("bal{node}"), terms, MilpSense::Equal, 0.0);
            }
        }
        None => {
            let mut roots = Vec::with_capacity(count);
            for (node, balance) in inflow.into_iter().enumerate() {
                let root = milp.column(format!("r{node}"), 0.0, (0.0, 1.0), true);
                let supply = milp.column(format!("g{node}"), 0.0, (0.0, f64::INFINITY), false);
                roots.push((root, 1.0));
                let node_column = milp.node_columns[node];
                let mut terms = balance;
                terms.push((node_column, -1.0));
                terms.push((supply, 1.0));
                milp.row(format!("bal{node}"), terms, MilpSense::Equal, 0.0);
                milp.row(
                    format!("sup{node}"),
                    vec![(supply, 1.0), (root, -(count as f64))],
                    MilpSense::LessEqual,
                    0.0,
                );
                milp.row(
                    format!("rootsel{node}"),
                    vec![(root, 1.0), (node_column, -1.0)],
                    MilpSense::LessEqual,
                    0.0,
                );
            }
            milp.row("oneroot".into(), roots, MilpSense::Equal, 1.0);
        }
    }
}

/// Writes the MILP of an instance to a file in the given format, through a
/// temporary file beside it that is renamed into place.
///
/// # Errors
/// [`ReadError::Io`] if the file cannot be written.
pub fn write_milp_file(milp: &Milp, format: MilpFormat, path: &Path) -> Result<(), ReadError> {
    super::write_atomically(path, &milp.to_text(format))
}
