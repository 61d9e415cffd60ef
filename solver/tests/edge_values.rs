//! Exactness at the numerical edges (issue 12): deltas down to `1e-12` and
//! equal to 1, deltas just above a covering probability, probabilities
//! within `1e-15` of 0 and 1, objectives from `1e-9` to `1e9`, explicit
//! non-metric matrices with zeros, and every setting compared with every
//! other and with the reference solver.
//!
//! Coverage is checked here independently of the crate, in probability
//! space, by the documented definition: target `i` is covered when
//! `sum_j min(a_ij, b_i) >= (1 - COVERAGE_TOLERANCE) * b_i` over the selected
//! nodes, with `a_ij = -ln(1 - p_ij)` and `b_i = -ln(1 - delta_i)` (computed
//! with `ln_1p`), and for `delta_i = 1` when a selected node has `p_ij = 1`.
//! A target with `delta > 0` is never covered at probability 0.

use std::time::Duration;

use covertour::exact::{solve_exact, ExactLimits};
use covertour::generate::{cases_from_env, random_edge_instance, random_instance};
use covertour::io::milp::{build_milp, Milp, MilpSense};
use covertour::model::{Demand, Distances, Instance, Node, RouteKind, Target, COVERAGE_TOLERANCE};
use covertour::settings::{Backend, Branching, CutPolicy, NodeSelection, Settings};
use covertour::{solve, Solution, Status};
use proptest::prelude::*;

/// Relative tolerance on objectives: between two answers, against the
/// reference, and between a bound and its objective when `Optimal`.
const RELATIVE_TOLERANCE: f64 = 1e-6;

/// Round-off allowed when a bound is compared with an objective or with the
/// reference optimum (a bound above either by more is not a bound).
const ROUND_OFF: f64 = 1e-9;

/// Per-solve time limit: every instance here solves in milliseconds, so a
/// solve that reaches it is a search that does not converge (and shows up
/// as a status disagreement).
const TIME_LIMIT: Duration = Duration::from_secs(2);

/// Proptest shrinking stops after this long (a failing case may run into
/// [`TIME_LIMIT`] on every try).
const SHRINK_MILLISECONDS: u32 = 30_000;

/// The settings compared with each other, each with a label.
fn settings_list() -> Vec<(&'static str, Settings)> {
    let base = Settings::default().with_time_limit(TIME_LIMIT);
    let plain = base.clone().with_enumeration_budget(0);
    vec![
        ("default", base.clone()),
        ("no heuristics", base.clone().with_heuristics(false)),
        ("no enumeration", plain.clone()),
        (
            "no enumeration, no heuristics",
            plain.clone().with_heuristics(false),
        ),
        (
            "DualSimplex, every edge loaded",
            plain
                .clone()
                .with_backend(Backend::DualSimplex)
                .with_candidate_neighbours(0),
        ),
        (
            "Simplex (microlp)",
            plain.clone().with_backend(Backend::Simplex),
        ),
        (
            "InteriorPoint (clarabel)",
            plain.clone().with_backend(Backend::InteriorPoint),
        ),
        (
            "root-only cuts",
            plain.clone().with_cut_policy(CutPolicy::RootOnly),
        ),
        (
            "depth-first, most fractional, no heuristics",
            plain
                .clone()
                .with_node_selection(NodeSelection::DepthFirst)
                .with_branching(Branching::MostFractional)
                .with_heuristics(false),
        ),
        (
            "best bound, pseudocost",
            plain
                .clone()
                .with_node_selection(NodeSelection::BestBound)
                .with_branching(Branching::Pseudocost),
        ),
        (
            "no fractional separation",
            plain.with_fractional_separation(false),
        ),
    ]
}

/// The settings of the scaling test: the default and one per backend, with
/// the enumeration and the heuristics off where they could hide the tree
/// search's own pruning.
fn scaling_settings() -> Vec<(&'static str, Settings)> {
    let plain = Settings::default()
        .with_time_limit(TIME_LIMIT)
        .with_enumeration_budget(0);
    vec![
        ("default", Settings::default().with_time_limit(TIME_LIMIT)),
        (
            "no enumeration, no heuristics",
            plain.clone().with_heuristics(false),
        ),
        (
            "Simplex (microlp)",
            plain.clone().with_backend(Backend::Simplex),
        ),
        (
            "InteriorPoint (clarabel)",
            plain.with_backend(Backend::InteriorPoint),
        ),
    ]
}

/// `-ln(1 - p)`, infinite for `p = 1`.
fn log_coefficient(probability: f64) -> f64 {
    -(-probability).ln_1p()
}

/// Whether the marked nodes cover probability target `target` by the
/// documented definition, written out here; `None` for an exactly-one
/// target. Returns the verdict and the relative margin
/// `(sum - (1 - tol) b) / b` (infinite for `delta = 1`).
fn covered_by_definition(target: &Target, selected: &[bool]) -> Option<(bool, f64)> {
    let Demand::Probability(delta) = target.demand else {
        return None;
    };
    let chosen = target.cover.iter().filter(|entry| selected[entry.0]);
    if delta == 1.0 {
        let covered = chosen.clone().any(|entry| entry.1 == 1.0);
        return Some((covered, f64::INFINITY));
    }
    let requirement = log_coefficient(delta);
    let total: f64 = chosen
        .map(|entry| log_coefficient(entry.1).min(requirement))
        .sum();
    let needed = (1.0 - COVERAGE_TOLERANCE) * requirement;
    Some((total >= needed, (total - needed) / requirement))
}

/// `1 - prod (1 - p)` over the marked nodes of a target's cover.
fn probability_reached(target: &Target, selected: &[bool]) -> f64 {
    1.0 - target
        .cover
        .iter()
        .filter(|entry| selected[entry.0])
        .map(|entry| 1.0 - entry.1)
        .product::<f64>()
}

/// Every way in which `route` is not a legal answer of `instance`, checked
/// without the instance's own rules: nodes in range and distinct, the
/// route's ends, mandatory nodes, every demand by
/// [`covered_by_definition`].
fn route_violations(instance: &Instance, route: &[usize]) -> Vec<String> {
    let count = instance.node_count();
    let mut problems = Vec::new();
    let mut selected = vec![false; count];
    for &node in route {
        if node >= count {
            problems.push(format!("node {node} out of range"));
            return problems;
        }
        if selected[node] {
            problems.push(format!("node {node} visited twice"));
        }
        selected[node] = true;
    }
    let ends: Vec<usize> = match instance.route() {
        RouteKind::Path { start, end } => {
            if route.first() != Some(&start) || route.last() != Some(&end) {
                problems.push(format!("the path does not run from {start} to {end}"));
            }
            vec![start, end]
        }
        RouteKind::DepotTour { depot } => {
            if route.first() != Some(&depot) {
                problems.push(format!("the tour does not start at depot {depot}"));
            }
            vec![depot]
        }
        RouteKind::FreeTour => {
            if route.is_empty() {
                problems.push("the tour is empty".into());
            }
            Vec::new()
        }
    };
    for (node, details) in instance.nodes().iter().enumerate() {
        if (details.mandatory || ends.contains(&node)) && !selected[node] {
            problems.push(format!("required node {node} is not visited"));
        }
    }
    for (index, target) in instance.targets().iter().enumerate() {
        match covered_by_definition(target, &selected) {
            Some((true, _)) => {}
            Some((false, margin)) => problems.push(format!(
                "target {index} (delta {:?}) is not covered: probability {:e}, relative \
                 log-space margin {margin:e}",
                target.demand,
                probability_reached(target, &selected)
            )),
            None => {
                let members = target.cover.iter().filter(|entry| selected[entry.0]);
                if members.count() != 1 {
                    problems.push(format!("exactly-one target {index} is not met"));
                }
            }
        }
    }
    problems
}

/// The objective of a route, recomputed here: node costs plus the travel
/// weight times the travel (a tour closes, a one-node tour travels nothing).
fn recomputed_objective(instance: &Instance, route: &[usize]) -> f64 {
    let costs: f64 = route.iter().map(|&node| instance.nodes()[node].cost).sum();
    let mut travel: f64 = route
        .windows(2)
        .map(|pair| instance.distance(pair[0], pair[1]))
        .sum();
    if !matches!(instance.route(), RouteKind::Path { .. }) && route.len() >= 2 {
        travel += instance.distance(route[route.len() - 1], route[0]);
    }
    costs + instance.travel_weight() * travel
}

/// Whether two objectives agree to [`RELATIVE_TOLERANCE`].
fn agree(first: f64, second: f64) -> bool {
    (first - second).abs() <= RELATIVE_TOLERANCE * first.abs().max(second.abs())
}

/// One solver's answer, labelled.
struct Answer {
    label: String,
    solution: Solution,
}

impl std::fmt::Display for Answer {
    fn fmt(&self, formatter: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            formatter,
            "{}: {:?}, objective {:?}, bound {:e}, route {:?}",
            self.label,
            self.solution.status,
            self.solution.objective,
            self.solution.bound,
            self.solution.route
        )
    }
}

/// Everything wrong with one answer taken alone: an illegal route, an
/// objective that is not the route's, a bound above the objective or, when
/// `Optimal`, further below it than [`RELATIVE_TOLERANCE`].
fn answer_problems(instance: &Instance, answer: &Answer) -> Vec<String> {
    let solution = &answer.solution;
    let label = &answer.label;
    let mut problems = Vec::new();
    let Some(objective) = solution.objective else {
        if solution.status == Status::Optimal {
            problems.push(format!("{label}: Optimal without a route"));
        }
        return problems;
    };
    for problem in route_violations(instance, &solution.route) {
        problems.push(format!("{label}: route {:?}: {problem}", solution.route));
    }
    let recomputed = recomputed_objective(instance, &solution.route);
    if (objective - recomputed).abs() > ROUND_OFF * recomputed.abs() {
        problems.push(format!(
            "{label}: objective {objective:e} but the route costs {recomputed:e}"
        ));
    }
    let mut visited = solution.route.clone();
    visited.sort_unstable();
    if visited != solution.selected {
        problems.push(format!(
            "{label}: selected {:?} is not the route's nodes",
            solution.selected
        ));
    }
    if solution.bound > objective + ROUND_OFF * objective.abs() {
        problems.push(format!(
            "{label}: bound {:e} above objective {objective:e}",
            solution.bound
        ));
    }
    if solution.status == Status::Optimal
        && objective - solution.bound > RELATIVE_TOLERANCE * objective.abs().max(1e-12)
    {
        problems.push(format!(
            "{label}: Optimal with objective {objective:e} but bound {:e}",
            solution.bound
        ));
    }
    problems
}

/// Every disagreement between two answers: different statuses, or both
/// `Optimal` with objectives further apart than [`RELATIVE_TOLERANCE`], or
/// a bound above the other's `Optimal` objective.
fn pair_problems(first: &Answer, second: &Answer) -> Vec<String> {
    let mut problems = Vec::new();
    let (one, two) = (&first.solution, &second.solution);
    if one.status != two.status {
        problems.push(format!(
            "{} says {:?}, {} says {:?}",
            first.label, one.status, second.label, two.status
        ));
    }
    if let (Status::Optimal, Status::Optimal, Some(a), Some(b)) =
        (one.status, two.status, one.objective, two.objective)
    {
        if !agree(a, b) {
            problems.push(format!(
                "{} Optimal {a:e} ({:?}), {} Optimal {b:e} ({:?})",
                first.label, one.route, second.label, two.route
            ));
        }
    }
    for (bounded, other) in [(first, second), (second, first)] {
        if let (Status::Optimal, Some(optimum)) = (other.solution.status, other.solution.objective)
        {
            if bounded.solution.bound > optimum + ROUND_OFF * optimum.abs() {
                problems.push(format!(
                    "{} bound {:e} above {}'s Optimal {optimum:e}",
                    bounded.label, bounded.solution.bound, other.label
                ));
            }
        }
    }
    problems
}

/// Solves `instance` under every setting of `settings` and with the
/// reference solver; returns the answers (reference first) and every
/// problem found by [`answer_problems`] and [`pair_problems`] over all
/// pairs.
fn compare(instance: &Instance, settings: &[(&str, Settings)]) -> (Vec<Answer>, Vec<String>) {
    let mut answers = vec![Answer {
        label: "reference".into(),
        solution: solve_exact(instance, &ExactLimits::default()).expect("small instance"),
    }];
    for (label, setting) in settings {
        answers.push(Answer {
            label: (*label).to_string(),
            solution: solve(instance, setting).expect("valid settings"),
        });
    }
    let mut problems = Vec::new();
    for answer in &answers {
        problems.extend(answer_problems(instance, answer));
    }
    for (position, first) in answers.iter().enumerate() {
        for second in &answers[position + 1..] {
            problems.extend(pair_problems(first, second));
        }
    }
    (answers, problems)
}

/// The instance as one line of covertour JSON.
fn compact_json(instance: &Instance) -> String {
    let text = covertour::io::to_json_string(instance);
    serde_json::from_str::<serde_json::Value>(&text).map_or(text, |value| value.to_string())
}

/// A failure report: the instance as JSON, every answer, every problem.
fn report(instance: &Instance, answers: &[Answer], problems: &[String]) -> String {
    let mut text = format!(
        "{} problem(s) on instance\n{}\n",
        problems.len(),
        compact_json(instance)
    );
    for answer in answers {
        text.push_str(&format!("  {answer}\n"));
    }
    for problem in problems {
        text.push_str(&format!("  - {problem}\n"));
    }
    text
}

/// Asserts that every setting agrees with every other and with the
/// reference, and that every answer is legal.
fn assert_all_agree(instance: &Instance) {
    let (answers, problems) = compare(instance, &settings_list());
    assert!(
        problems.is_empty(),
        "{}",
        report(instance, &answers, &problems)
    );
}

/// A copy of `instance` with every node cost and every distance multiplied
/// by `factor`.
fn scaled(instance: &Instance, factor: f64) -> Instance {
    let nodes = instance
        .nodes()
        .iter()
        .map(|node| Node {
            cost: node.cost * factor,
            ..node.clone()
        })
        .collect();
    let matrix = instance
        .distance_matrix()
        .into_iter()
        .map(|row| row.into_iter().map(|value| value * factor).collect())
        .collect();
    Instance::new(
        format!("{}-scaled-{factor:e}", instance.name()),
        instance.route(),
        nodes,
        Distances::Matrix(matrix),
        instance.travel_weight(),
        instance.targets().to_vec(),
    )
    .expect("a scaled valid instance is valid")
}

/// A symmetric matrix from its upper triangle, row by row.
fn symmetric(count: usize, upper: &[f64]) -> Vec<Vec<f64>> {
    assert_eq!(
        upper.len(),
        count * (count - 1) / 2,
        "a full upper triangle"
    );
    // Entry (row, column), row < column, of the upper triangle read row by row.
    let entry =
        |row: usize, column: usize| upper[row * count - row * (row + 1) / 2 + column - row - 1];
    (0..count)
        .map(|row| {
            (0..count)
                .map(|column| match row.cmp(&column) {
                    std::cmp::Ordering::Less => entry(row, column),
                    std::cmp::Ordering::Greater => entry(column, row),
                    std::cmp::Ordering::Equal => 0.0,
                })
                .collect()
        })
        .collect()
}

/// Issue 12, minimal case (a): a path 0 -> 2 and one target with
/// `delta = 1e-12` that only node 1 covers (`p = 0.5`).
fn tiny_delta_instance() -> Instance {
    Instance::new(
        "tiny-delta",
        RouteKind::Path { start: 0, end: 2 },
        vec![
            Node::with_cost(0.0),
            Node::with_cost(1.0),
            Node::with_cost(0.0),
        ],
        Distances::Matrix(symmetric(3, &[1.0, 1.0, 1.0])),
        1.0,
        vec![Target {
            demand: Demand::Probability(1e-12),
            cover: vec![(1, 0.5)],
        }],
    )
    .expect("valid instance")
}

#[test]
fn a_delta_of_1e_minus_12_is_covered_by_every_setting() {
    let instance = tiny_delta_instance();
    let (answers, mut problems) = compare(&instance, &settings_list());
    for answer in &answers {
        if answer.solution.route != [0, 1, 2] {
            problems.push(format!(
                "{}: route {:?}, expected [0, 1, 2]",
                answer.label, answer.solution.route
            ));
        }
    }
    assert!(
        problems.is_empty(),
        "{}",
        report(&instance, &answers, &problems)
    );
}

#[test]
fn a_delta_just_above_a_covering_probability_agrees_with_the_reference() {
    // delta = 0.001000001: node 1 (p = 0.001) and node 2 (p = 1e-9) together
    // fall short of (1 - COVERAGE_TOLERANCE) * b by a relative 5e-13, so
    // that node 3 (p = 0.5) is needed.
    let instance = Instance::new(
        "just-above",
        RouteKind::Path { start: 0, end: 4 },
        vec![
            Node::with_cost(0.0),
            Node::with_cost(1.0),
            Node::with_cost(1.0),
            Node::with_cost(10.0),
            Node::with_cost(0.0),
        ],
        Distances::Matrix(symmetric(5, &[1.0; 10])),
        1.0,
        vec![Target {
            demand: Demand::Probability(0.001000001),
            cover: vec![(1, 0.001), (2, 1e-9), (3, 0.5)],
        }],
    )
    .expect("valid instance");
    assert_all_agree(&instance);
}

#[test]
fn probabilities_next_to_zero_and_one_agree_everywhere() {
    let nodes = || {
        vec![
            Node::with_cost(0.0),
            Node::with_cost(1.0),
            Node::with_cost(1.0),
            Node::with_cost(5.0),
            Node::with_cost(0.0),
        ]
    };
    // A non-metric matrix with zeros: 0-1 and 1-4 are free, 0-4 is not.
    let matrix = || {
        Distances::Matrix(symmetric(
            5,
            &[0.0, 3.0, 7.0, 20.0, 1.0, 0.0, 0.0, 7.0, 3.0, 1.0],
        ))
    };
    let cases = [
        // delta = 1: only p = 1 counts, 1 - 1e-15 does not.
        vec![(1, 1.0 - 1e-15), (2, 1.0 - 1e-15), (3, 1.0)],
        // delta = 1e-12: p = 1e-15 nodes fall 1000-fold short.
        vec![(1, 1e-15), (2, 1e-15), (3, 0.5)],
        // p = 0 entries and a p = 1e-15 entry beside an ordinary one.
        vec![(1, 0.0), (2, 1e-15), (3, 0.9)],
    ];
    let deltas = [1.0, 1e-12, 0.5];
    for (cover, delta) in cases.into_iter().zip(deltas) {
        let instance = Instance::new(
            "near-edges",
            RouteKind::Path { start: 0, end: 4 },
            nodes(),
            matrix(),
            1.0,
            vec![Target {
                demand: Demand::Probability(delta),
                cover,
            }],
        )
        .expect("valid instance");
        assert_all_agree(&instance);
    }
}

/// The value of one row of `milp` at the point where the nodes marked in
/// `selected` are 1 and every other column is 0.
fn row_activity(milp: &Milp, row: usize, selected: &[bool]) -> f64 {
    milp.rows[row]
        .terms
        .iter()
        .map(|&(column, coefficient)| {
            let node = milp.node_columns.iter().position(|&entry| entry == column);
            match node {
                Some(node) if selected[node] => coefficient,
                _ => 0.0,
            }
        })
        .sum()
}

#[test]
fn the_lp_export_keeps_a_delta_of_1e_minus_12() {
    let instance = tiny_delta_instance();
    let milp = build_milp(&instance);
    let row = milp
        .rows
        .iter()
        .position(|row| row.name == "cov0")
        .expect("a coverage row for target 0");
    assert_eq!(milp.rows[row].sense, MilpSense::GreaterEqual);
    let empty = vec![false; instance.node_count()];
    let activity = row_activity(&milp, row, &empty);
    assert!(
        milp.rows[row].rhs > 0.0 && activity < milp.rows[row].rhs,
        "row cov0 {:?} is met by the empty selection (activity {activity})",
        milp.rows[row]
    );
    // The written text says the same.
    let text = milp.to_lp_string();
    let line = text
        .lines()
        .find(|line| line.trim_start().starts_with("cov0:"))
        .expect("a cov0 line in the LP text");
    let (_, rhs) = line.split_once(">=").expect("a >= row");
    let rhs: f64 = rhs.trim().parse().expect("a number after >=");
    assert!(rhs > 0.0, "the LP text drops the target: {line}");
}

/// Every subset of the nodes (as marks) of an instance this small.
fn subsets(count: usize) -> impl Iterator<Item = Vec<bool>> {
    (0u32..1 << count).map(move |mask| (0..count).map(|node| mask >> node & 1 == 1).collect())
}

/// Relative margins closer to the threshold than this are ties: the rules
/// below may then differ by round-off in the last bits, or by the
/// negligible coefficients the model drops by design (at most
/// `NEGLIGIBLE_COVERAGE` of the demand, see `covertour::model`).
const TIE: f64 = covertour::model::NEGLIGIBLE_COVERAGE + 1e-12;

proptest! {
    #![proptest_config(ProptestConfig {
        cases: cases_from_env(128),
        max_shrink_time: SHRINK_MILLISECONDS,
        ..ProptestConfig::default()
    })]

    /// Edge-valued instances: every setting agrees with every other and with
    /// the reference, and every returned route covers every target by the
    /// definition.
    #[test]
    fn edge_instances_agree_across_settings(
        count in 1usize..=9, kind in 0u8..3, seed in any::<u64>()
    ) {
        let instance = random_edge_instance(count, kind, seed);
        let (answers, problems) = compare(&instance, &settings_list());
        prop_assert!(problems.is_empty(), "{}", report(&instance, &answers, &problems));
    }

    /// On every subset of the nodes, the instance's own coverage rule and
    /// the MILP export's coverage rows give the definition's verdict (ties
    /// within round-off excepted).
    #[test]
    fn every_rule_for_covered_is_the_definition(
        count in 1usize..=8, kind in 0u8..3, seed in any::<u64>()
    ) {
        let instance = random_edge_instance(count, kind, seed);
        let milp = build_milp(&instance);
        for selected in subsets(count) {
            for (index, target) in instance.targets().iter().enumerate() {
                let Some((expected, margin)) = covered_by_definition(target, &selected) else {
                    continue;
                };
                if margin.abs() < TIE {
                    continue;
                }
                let context = format!(
                    "target {index} {target:?}, selection {selected:?}, probability {:e}, \
                     definition says {expected}",
                    probability_reached(target, &selected)
                );
                prop_assert_eq!(
                    instance.coverage_satisfied(index, &selected), expected,
                    "Instance::coverage_satisfied: {}", context
                );
                let name = format!("cov{index}");
                let row = milp.rows.iter().position(|row| row.name == name);
                prop_assert!(row.is_some(), "no MILP row {}: {}", name, context);
                let row = row.unwrap();
                let met = row_activity(&milp, row, &selected) >= milp.rows[row].rhs;
                prop_assert_eq!(met, expected, "MILP row {:?}: {}", milp.rows[row], context);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: cases_from_env(32),
        max_shrink_time: SHRINK_MILLISECONDS,
        ..ProptestConfig::default()
    })]

    /// Costs and distances scaled by `10^k`, `k` in `-9..=9`: the engine's
    /// optimum is the reference's of the same scaled instance to a relative
    /// `1e-6`, the reference's scales with the factor, the bound is at most
    /// the objective and, when `Optimal`, within the same relative tolerance.
    #[test]
    fn optima_scale_over_eighteen_orders_of_magnitude(
        count in 2usize..=9, kind in 0u8..3, seed in any::<u64>()
    ) {
        let instance = random_instance(count, kind, seed);
        let unscaled = solve_exact(&instance, &ExactLimits::default()).expect("small instance");
        for exponent in -9i32..=9 {
            let factor = 10f64.powi(exponent);
            let scaled = scaled(&instance, factor);
            let (answers, mut problems) = compare(&scaled, &scaling_settings());
            let reference = &answers[0].solution;
            prop_assert_eq!(reference.status, unscaled.status);
            if let (Some(small), Some(large)) = (unscaled.objective, reference.objective) {
                if !agree(small * factor, large) {
                    problems.push(format!(
                        "the reference optimum {large:e} is not {small:e} times {factor:e}"
                    ));
                }
            }
            prop_assert!(
                problems.is_empty(),
                "at scale {:e}: {}", factor, report(&scaled, &answers, &problems)
            );
        }
    }
}
