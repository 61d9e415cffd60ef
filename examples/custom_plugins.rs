//! A coverage-routing problem of its own, solved with a separator and a
//! heuristic written here and registered with [`covertour::Solver`].
//!
//! The problem: an inspection drone leaves its dock, hovers at some of 16
//! candidate waypoints on a 4 x 4 grid and returns. Each of 6 assets must be
//! photographed sharply with probability at least 0.9; a photo from a
//! waypoint succeeds with a probability that falls off with the distance to
//! the asset. Hovering costs energy (the node cost), and so does flying (the
//! travel weight).
//!
//! The separator adds *cardinality cuts*: when the best `k - 1` waypoints
//! of an asset cannot reach its demand, every route visits at least `k` of
//! its waypoints, `sum_{j in cover} phi_j >= k`, a row the capped coverage
//! relaxation does not imply. The heuristic takes, for each asset, its
//! waypoints in decreasing probability until the asset is covered, and routes
//! through the union.
//!
//! Run: `cargo run --release --example custom_plugins`. It checks that the
//! plugins leave the optimum unchanged, prints their statistics and exits 0.

use covertour::heur::{local_search_until, route_through};
use covertour::model::{Demand, Distances, Instance, Node, RouteKind, Target};
use covertour::plugin::{
    Event, HeuristicContext, HeuristicResult, HeuristicTiming, Observer, PrimalHeuristic,
    SeparationContext, SeparationResult, Separator,
};
use covertour::relax::{LpRow, RowSense};
use covertour::{Settings, Solver, Status};

/// Rows violated by less than this are not worth adding.
const VIOLATION: f64 = 1e-6;

/// Cardinality cuts from the coverage coefficients.
struct CardinalityCuts {
    /// Per target: the cover nodes and the number `k` they must reach.
    rows: Vec<(Vec<usize>, usize)>,
}

impl CardinalityCuts {
    fn new(instance: &Instance) -> Self {
        let mut rows = Vec::new();
        for target in 0..instance.targets().len() {
            let mut coefficients: Vec<f64> = instance
                .coverage_terms(target)
                .iter()
                .map(|entry| entry.1)
                .collect();
            coefficients.sort_by(|a, b| b.total_cmp(a));
            // The fewest nodes whose coefficients can reach the demand
            // (with the model's own tolerance, so the cut stays valid).
            let mut total = 0.0;
            let mut needed = 0;
            for coefficient in &coefficients {
                if total >= 1.0 - covertour::model::COVERAGE_TOLERANCE {
                    break;
                }
                total += coefficient;
                needed += 1;
            }
            if needed >= 2 {
                let nodes = instance
                    .coverage_terms(target)
                    .iter()
                    .map(|entry| entry.0)
                    .collect();
                rows.push((nodes, needed));
            }
        }
        CardinalityCuts { rows }
    }
}

impl Separator for CardinalityCuts {
    fn name(&self) -> &str {
        "cardinality"
    }

    fn separate(&mut self, context: &SeparationContext<'_>) -> SeparationResult {
        let mut found = Vec::new();
        for (nodes, needed) in &self.rows {
            let activity: f64 = nodes.iter().map(|&node| context.values[node]).sum();
            if activity < *needed as f64 - VIOLATION {
                found.push(LpRow {
                    terms: nodes.iter().map(|&node| (node, 1.0)).collect(),
                    sense: RowSense::GreaterEqual,
                    rhs: *needed as f64,
                });
            }
        }
        if found.is_empty() {
            SeparationResult::NothingFound
        } else {
            SeparationResult::Separated(found)
        }
    }
}

/// Best waypoints per asset, routed by the crate's insertion and 2-opt,
/// then improved by its local search within the search's limits.
struct BestWaypoints;

impl PrimalHeuristic for BestWaypoints {
    fn name(&self) -> &str {
        "best-waypoints"
    }

    fn run(&mut self, context: &HeuristicContext<'_>) -> HeuristicResult {
        if context.timing != HeuristicTiming::BeforeSearch {
            return HeuristicResult::DidNotRun;
        }
        let instance = context.instance;
        let mut selected: Vec<bool> = (0..instance.node_count())
            .map(|node| instance.is_required(node))
            .collect();
        for target in 0..instance.targets().len() {
            let mut cover = instance.coverage_terms(target).to_vec();
            cover.sort_by(|a, b| b.1.total_cmp(&a.1));
            for (node, _) in cover {
                if instance.coverage_satisfied(target, &selected) {
                    break;
                }
                selected[node] = true;
            }
        }
        let nodes: Vec<usize> = (0..selected.len()).filter(|&node| selected[node]).collect();
        // Anything that loops polls the search's limits through a copy of
        // its stop check, so that a short time limit is kept.
        let mut stop = context.stop.clone();
        let route = local_search_until(instance, route_through(instance, &nodes), &mut stop);
        HeuristicResult::Found(vec![route])
    }
}

/// Counts the events of a solve.
#[derive(Default)]
struct EventCount {
    incumbents: usize,
    bounds: usize,
    progress: usize,
}

impl Observer for &mut EventCount {
    fn notify(&mut self, event: &Event) {
        match event {
            Event::NewIncumbent { .. } => self.incumbents += 1,
            Event::BoundChanged { .. } => self.bounds += 1,
            Event::Progress(_) => self.progress += 1,
            _ => {}
        }
    }
}

/// The inspection instance: the dock at node 0, waypoints 1..=16.
fn inspection() -> Result<Instance, covertour::ModelError> {
    let mut nodes = vec![Node {
        position: Some((0.0, 0.0)),
        label: Some("dock".into()),
        ..Node::with_cost(0.0)
    }];
    for row in 0..4 {
        for column in 0..4 {
            nodes.push(Node {
                position: Some((1.0 + 2.0 * column as f64, 1.0 + 2.0 * row as f64)),
                ..Node::with_cost(3.0)
            });
        }
    }
    let assets = [
        (2.0, 2.5),
        (6.5, 1.5),
        (4.0, 6.0),
        (7.5, 7.0),
        (1.5, 6.5),
        (5.0, 3.5),
    ];
    let targets = assets
        .iter()
        .map(|&(x, y)| {
            let cover = nodes
                .iter()
                .enumerate()
                .skip(1)
                .filter_map(|(index, node)| {
                    let (px, py) = node.position?;
                    let distance = ((px - x).powi(2) + (py - y).powi(2)).sqrt();
                    let probability = 0.6 * (-distance / 3.0).exp();
                    (probability > 0.05).then_some((index, probability))
                })
                .collect();
            Target {
                demand: Demand::Probability(0.9),
                cover,
            }
        })
        .collect();
    Instance::new(
        "inspection",
        RouteKind::DepotTour { depot: 0 },
        nodes,
        Distances::Euclidean,
        0.5,
        targets,
    )
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let instance = inspection()?;
    // The enumeration would prove this small instance before any LP; it is
    // off so that the separator has relaxations to cut.
    let settings = Settings::default().with_enumeration_budget(0);
    let plain = covertour::solve(&instance, &settings)?;
    let mut events = EventCount::default();
    let solution = Solver::new(&instance, settings)
        .with_separator(CardinalityCuts::new(&instance))
        .with_heuristic(BestWaypoints)
        .with_observer(&mut events)
        .solve()?;
    if solution.status != Status::Optimal || plain.status != Status::Optimal {
        return Err(format!("not proven: {:?} and {:?}", solution.status, plain.status).into());
    }
    let (with_plugins, without) = (
        solution.objective.unwrap_or(f64::NAN),
        plain.objective.unwrap_or(f64::NAN),
    );
    if (with_plugins - without).abs() > 1e-6 * without.abs() {
        return Err(format!("the plugins changed the optimum: {with_plugins} vs {without}").into());
    }
    println!(
        "inspection: {} waypoints, {} assets; optimum {with_plugins:.4} (without the plugins {without:.4}), route {:?}",
        instance.node_count() - 1,
        instance.targets().len(),
        solution.route
    );
    println!(
        "B&B nodes {} with the plugins, {} without",
        solution.stats.nodes, plain.stats.nodes
    );
    println!(
        "{:<22} {:>6} {:>6} {:>9}",
        "plugin", "calls", "found", "time (s)"
    );
    for plugin in &solution.stats.plugins {
        println!(
            "{:<22} {:>6} {:>6} {:>9.4}",
            plugin.name, plugin.calls, plugin.found, plugin.time_seconds
        );
    }
    let ours = |name: &str| {
        solution
            .stats
            .plugins
            .iter()
            .find(|plugin| plugin.name == name)
    };
    if ours("cardinality").is_none_or(|plugin| plugin.calls == 0)
        || ours("best-waypoints").is_none_or(|plugin| plugin.calls == 0)
    {
        return Err("a registered plugin was never called".into());
    }
    println!(
        "events: {} incumbents, {} bound changes, {} progress reports",
        events.incumbents, events.bounds, events.progress
    );
    Ok(())
}
