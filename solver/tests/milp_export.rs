//! The exported MILP is the same model: on small random instances of every
//! route kind (including the one- and two-node routes), its optimum, solved
//! by microlp's branch-and-bound, equals the branch-and-cut's and the
//! reference solver's. The LP and MPS texts are read back by the small
//! readers below, compared with the model in memory, and solved again.

use std::collections::HashMap;

use covertour::exact::{solve_exact, ExactLimits};
use covertour::generate::{generate, random_instance, GeneratedRoute, GeneratorConfig};
use covertour::io::milp::{build_milp, Milp, MilpColumn, MilpFormat, MilpRow, MilpSense};
use covertour::{solve, Instance, Settings, Status};
use microlp::{ComparisonOp, OptimizationDirection, Problem};

/// Absolute tolerance on objective agreement: the data are integers times a
/// weight in {0.5, 1, 2} (or Euclidean distances times 0.05), and microlp
/// accepts points within its feasibility tolerance of 1e-9.
const OBJECTIVE_TOLERANCE: f64 = 1e-6;

/// Solves a MILP with microlp: `Some(objective)` or `None` if infeasible.
fn solve_with_microlp(milp: &Milp) -> Option<f64> {
    let mut problem = Problem::new(OptimizationDirection::Minimize);
    let variables: Vec<_> = milp
        .columns
        .iter()
        .map(|column| {
            if column.integer {
                problem.add_integer_var(column.cost, (column.lower as i32, column.upper as i32))
            } else {
                problem.add_var(column.cost, (column.lower, column.upper))
            }
        })
        .collect();
    for row in &milp.rows {
        let terms: Vec<_> = row
            .terms
            .iter()
            .map(|&(column, coefficient)| (variables[column], coefficient))
            .collect();
        let operator = match row.sense {
            MilpSense::GreaterEqual => ComparisonOp::Ge,
            MilpSense::LessEqual => ComparisonOp::Le,
            MilpSense::Equal => ComparisonOp::Eq,
        };
        problem.add_constraint(terms.as_slice(), operator, row.rhs);
    }
    match problem.solve() {
        Ok(outcome) => {
            assert!(outcome.is_optimal(), "microlp did not prove optimality");
            Some(outcome.solution().expect("a solution").objective())
        }
        Err(microlp::Error::Infeasible) => None,
        Err(other) => panic!("microlp failed: {other}"),
    }
}

/// A model read back from text, keyed by names: columns with bounds and
/// integrality, rows with terms, and the objective.
#[derive(Debug, Default)]
struct Parsed {
    columns: Vec<MilpColumn>,
    index: HashMap<String, usize>,
    rows: Vec<MilpRow>,
}

impl Parsed {
    fn column(&mut self, name: &str) -> usize {
        if let Some(&index) = self.index.get(name) {
            return index;
        }
        self.columns.push(MilpColumn {
            name: name.to_string(),
            cost: 0.0,
            lower: 0.0,
            upper: f64::INFINITY,
            integer: false,
        });
        self.index.insert(name.to_string(), self.columns.len() - 1);
        self.columns.len() - 1
    }

    fn into_milp(self) -> Milp {
        Milp {
            name: String::new(),
            columns: self.columns,
            rows: self.rows,
            ..Milp::default()
        }
    }
}

fn parse_number(token: &str) -> f64 {
    match token {
        "inf" | "+inf" | "infinity" => f64::INFINITY,
        "-inf" | "-infinity" => f64::NEG_INFINITY,
        _ => token
            .parse()
            .unwrap_or_else(|_| panic!("not a number: {token}")),
    }
}

/// Reads `+ 3 x - 2 y` into terms (the writer always prints sign,
/// coefficient and name).
fn parse_terms(parsed: &mut Parsed, tokens: &[&str]) -> Vec<(usize, f64)> {
    assert_eq!(tokens.len() % 3, 0, "terms come in threes: {tokens:?}");
    tokens
        .chunks(3)
        .map(|chunk| {
            let sign = match chunk[0] {
                "+" => 1.0,
                "-" => -1.0,
                other => panic!("expected a sign, found {other}"),
            };
            (parsed.column(chunk[2]), sign * parse_number(chunk[1]))
        })
        .collect()
}

/// A tiny reader of the CPLEX LP subset the writer produces.
fn read_lp(text: &str) -> Milp {
    let mut parsed = Parsed::default();
    let mut section = "";
    let mut pending: Vec<&str> = Vec::new();
    let flush = |parsed: &mut Parsed, section: &str, pending: &mut Vec<&str>| {
        if pending.is_empty() {
            return;
        }
        let name = pending[0].trim_end_matches(':').to_string();
        let body = &pending[1..];
        if section == "Minimize" {
            let terms = parse_terms(parsed, body);
            for (column, coefficient) in terms {
                parsed.columns[column].cost += coefficient;
            }
        } else {
            let sense_at = body.len() - 2;
            let terms = parse_terms(parsed, &body[..sense_at]);
            let sense = match body[sense_at] {
                ">=" => MilpSense::GreaterEqual,
                "<=" => MilpSense::LessEqual,
                "=" => MilpSense::Equal,
                other => panic!("expected a sense, found {other}"),
            };
            parsed.rows.push(MilpRow {
                name,
                terms,
                sense,
                rhs: parse_number(body[sense_at + 1]),
            });
        }
        pending.clear();
    };
    for line in text.lines() {
        if line.starts_with('\\') {
            continue;
        }
        if !line.starts_with(' ') {
            flush(&mut parsed, section, &mut pending);
            section = match line.trim() {
                "Minimize" => "Minimize",
                "Subject To" => "Subject To",
                "Bounds" => "Bounds",
                "General" => "General",
                "Binary" => "Binary",
                "End" => "End",
                other => panic!("unknown LP section {other}"),
            };
            continue;
        }
        let tokens: Vec<&str> = line.split_whitespace().collect();
        match section {
            "Minimize" | "Subject To" => {
                // A new row starts with `name:`; continuation lines do not.
                if tokens[0].ends_with(':') {
                    flush(&mut parsed, section, &mut pending);
                }
                pending.extend(tokens);
            }
            "Bounds" => match tokens.as_slice() {
                [name, "=", value] => {
                    let column = parsed.column(name);
                    parsed.columns[column].lower = parse_number(value);
                    parsed.columns[column].upper = parse_number(value);
                }
                [name, ">=", value] => {
                    let column = parsed.column(name);
                    parsed.columns[column].lower = parse_number(value);
                }
                [lower, "<=", name, "<=", upper] => {
                    let column = parsed.column(name);
                    parsed.columns[column].lower = parse_number(lower);
                    parsed.columns[column].upper = parse_number(upper);
                }
                other => panic!("unknown bound line {other:?}"),
            },
            "General" | "Binary" => {
                for name in tokens {
                    let column = parsed.column(name);
                    parsed.columns[column].integer = true;
                    if section == "Binary" {
                        parsed.columns[column].lower = 0.0;
                        parsed.columns[column].upper = 1.0;
                    }
                }
            }
            _ => panic!("text after End"),
        }
    }
    parsed.into_milp()
}

/// A tiny reader of the free MPS subset the writer produces.
fn read_mps(text: &str) -> Milp {
    let mut parsed = Parsed::default();
    let mut row_index: HashMap<String, usize> = HashMap::new();
    let mut section = "";
    let mut integer = false;
    for line in text.lines() {
        if !line.starts_with(' ') {
            section = line.split_whitespace().next().unwrap_or("");
            continue;
        }
        let tokens: Vec<&str> = line.split_whitespace().collect();
        match section {
            "ROWS" => {
                if tokens[0] == "N" {
                    continue;
                }
                let sense = match tokens[0] {
                    "G" => MilpSense::GreaterEqual,
                    "L" => MilpSense::LessEqual,
                    "E" => MilpSense::Equal,
                    other => panic!("unknown row type {other}"),
                };
                row_index.insert(tokens[1].to_string(), parsed.rows.len());
                parsed.rows.push(MilpRow {
                    name: tokens[1].to_string(),
                    terms: Vec::new(),
                    sense,
                    rhs: 0.0,
                });
            }
            "COLUMNS" => {
                if tokens[1] == "'MARKER'" {
                    integer = tokens[2] == "'INTORG'";
                    continue;
                }
                let column = parsed.column(tokens[0]);
                parsed.columns[column].integer = integer;
                for pair in tokens[1..].chunks(2) {
                    let value = parse_number(pair[1]);
                    if pair[0] == "obj" {
                        parsed.columns[column].cost = value;
                    } else {
                        parsed.rows[row_index[pair[0]]].terms.push((column, value));
                    }
                }
            }
            "RHS" => {
                for pair in tokens[1..].chunks(2) {
                    parsed.rows[row_index[pair[0]]].rhs = parse_number(pair[1]);
                }
            }
            "BOUNDS" => {
                let column = parsed.column(tokens[2]);
                let entry = &mut parsed.columns[column];
                match tokens[0] {
                    "FX" => {
                        entry.lower = parse_number(tokens[3]);
                        entry.upper = entry.lower;
                    }
                    "BV" => {
                        entry.lower = 0.0;
                        entry.upper = 1.0;
                        entry.integer = true;
                    }
                    "LO" => entry.lower = parse_number(tokens[3]),
                    "UP" => entry.upper = parse_number(tokens[3]),
                    other => panic!("unknown bound type {other}"),
                }
            }
            other => panic!("unknown MPS section {other}"),
        }
    }
    parsed.into_milp()
}

/// The read-back model has the same columns (name, cost, bounds, integrality)
/// and rows (name, sense, rhs, terms by column name) as the original.
fn assert_same_structure(original: &Milp, read: &Milp, format: &str) {
    assert_eq!(
        original.columns.len(),
        read.columns.len(),
        "{format}: column count"
    );
    assert_eq!(original.rows.len(), read.rows.len(), "{format}: row count");
    let by_name: HashMap<&str, &MilpColumn> = read
        .columns
        .iter()
        .map(|column| (column.name.as_str(), column))
        .collect();
    for column in &original.columns {
        let found = by_name[column.name.as_str()];
        assert_eq!(column, found, "{format}: column {}", column.name);
    }
    let name_terms = |milp: &Milp, row: &MilpRow| {
        let mut terms: Vec<(String, f64)> = row
            .terms
            .iter()
            .map(|&(column, coefficient)| (milp.columns[column].name.clone(), coefficient))
            .collect();
        terms.sort_by(|first, second| first.0.cmp(&second.0));
        terms
    };
    for (first, second) in original.rows.iter().zip(&read.rows) {
        assert_eq!(first.name, second.name, "{format}: row order");
        assert_eq!(first.sense, second.sense, "{format}: row {}", first.name);
        assert_eq!(first.rhs, second.rhs, "{format}: row {}", first.name);
        assert_eq!(
            name_terms(original, first),
            name_terms(read, second),
            "{format}: row {}",
            first.name
        );
    }
}

fn check(instance: &Instance, label: &str) {
    let milp = build_milp(instance);
    let engine = solve(instance, &Settings::default()).expect("valid settings");
    let reference = solve_exact(instance, &ExactLimits::default()).expect("small instance");
    let milp_optimum = solve_with_microlp(&milp);
    match reference.status {
        Status::Infeasible => {
            assert_eq!(engine.status, Status::Infeasible, "{label}");
            assert_eq!(milp_optimum, None, "{label}: the MILP is feasible");
        }
        Status::Optimal => {
            let expected = reference.objective.unwrap();
            let engine_value = engine.objective.unwrap();
            let milp_value = milp_optimum.unwrap_or_else(|| panic!("{label}: MILP infeasible"));
            assert!(
                (engine_value - expected).abs() <= OBJECTIVE_TOLERANCE,
                "{label}: engine {engine_value} vs reference {expected}"
            );
            assert!(
                (milp_value - expected).abs() <= OBJECTIVE_TOLERANCE,
                "{label}: MILP {milp_value} vs reference {expected} (route {:?})",
                reference.route
            );
        }
        other => panic!("{label}: reference status {other:?}"),
    }
    let from_lp = read_lp(&milp.to_text(MilpFormat::Lp));
    assert_same_structure(&milp, &from_lp, "LP");
    let from_mps = read_mps(&milp.to_text(MilpFormat::Mps));
    assert_same_structure(&milp, &from_mps, "MPS");
}

#[test]
fn one_and_two_node_routes_are_exact() {
    for seed in 0..6 {
        for (count, kind) in [(1, 1), (1, 2), (2, 0), (2, 1), (2, 2), (3, 1), (3, 2)] {
            let instance = random_instance(count, kind, seed);
            check(&instance, &format!("random({count}, {kind}, {seed})"));
        }
    }
}

#[test]
fn random_instances_of_every_kind_agree_with_both_solvers() {
    let mut solved = 0;
    for seed in 0..8 {
        for kind in 0..3 {
            let count = 4 + (seed as usize % 3);
            check(
                &random_instance(count, kind, seed),
                &format!("random({count}, {kind}, {seed})"),
            );
            solved += 1;
        }
    }
    assert_eq!(solved, 24);
}

#[test]
fn generated_instances_agree_with_both_solvers() {
    for (route, seed) in [
        (GeneratedRoute::Path, 1),
        (GeneratedRoute::Tour, 2),
        (GeneratedRoute::Free, 3),
    ] {
        let instance = generate(&GeneratorConfig {
            nodes: 6,
            targets: 3,
            density: 0.6,
            route,
            seed,
        })
        .unwrap();
        check(&instance, instance.name());
    }
}

#[test]
fn the_read_back_text_solves_to_the_same_optimum() {
    for kind in 0..3 {
        let instance = random_instance(5, kind, 11);
        let milp = build_milp(&instance);
        let direct = solve_with_microlp(&milp);
        for format in [MilpFormat::Lp, MilpFormat::Mps] {
            let text = milp.to_text(format);
            let read = match format {
                MilpFormat::Lp => read_lp(&text),
                MilpFormat::Mps => read_mps(&text),
            };
            let again = solve_with_microlp(&read);
            match (direct, again) {
                (Some(first), Some(second)) => {
                    assert!((first - second).abs() <= OBJECTIVE_TOLERANCE, "{format:?}")
                }
                (None, None) => {}
                other => panic!("{format:?}: {other:?}"),
            }
        }
    }
}

#[test]
fn a_tsp_has_binary_edges_and_a_free_tour_may_double_them() {
    let tsp = covertour::io::read_tsplib_str(
        "NAME: t\nTYPE: TSP\nDIMENSION: 4\nEDGE_WEIGHT_TYPE: EUC_2D\nNODE_COORD_SECTION\n1 0 0\n2 0 3\n3 4 0\n4 4 3\nEOF\n",
        "t.tsp",
    )
    .unwrap();
    let milp = build_milp(&tsp);
    assert!(milp
        .edge_columns
        .iter()
        .all(|&(_, _, column)| milp.columns[column].upper == 1.0));
    assert!(!milp.rows.iter().any(|row| row.name == "alone"));
    assert_eq!(solve_with_microlp(&milp), Some(14.0));
    let free = random_instance(4, 2, 5);
    let milp = build_milp(&free);
    if covertour::io::milp::min_route_nodes(&free) < 3 {
        assert!(milp
            .edge_columns
            .iter()
            .all(|&(_, _, column)| milp.columns[column].upper == 2.0));
    }
}
