//! Seeded random instances: small probabilistic-coverage-routing problems of
//! every route kind, for property tests and benchmarks. The same seed gives
//! the same instance on every machine. [`random_instance`] serves the
//! property tests (tiny non-metric instances), [`random_edge_instance`] the
//! tests of exactness at the numerical edges; [`generate`] builds instances
//! of a chosen size and cover density for benchmarks and the command line.

use crate::model::{Demand, Distances, Instance, Node, RouteKind, Target};

/// A tiny deterministic generator (splitmix64), so that one seed describes a
/// whole instance.
pub struct Rng(u64);

impl Rng {
    /// A generator started from `seed`.
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    /// The next 64 random bits.
    #[allow(clippy::should_implement_trait)]
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// A number in `0..bound` (`bound > 0`).
    pub fn below(&mut self, bound: usize) -> usize {
        (self.next() % bound as u64) as usize
    }

    /// One element of a non-empty slice.
    pub fn pick<T: Copy>(&mut self, items: &[T]) -> T {
        items[self.below(items.len())]
    }
}

/// An exactly-one target of the random generators: each node joins with
/// probability `1 / one_in`, and one random node when none did.
fn random_cluster(rng: &mut Rng, count: usize, one_in: usize) -> Target {
    let mut cover: Vec<(usize, f64)> = (0..count)
        .filter(|_| rng.below(one_in) == 0)
        .map(|node| (node, 0.0))
        .collect();
    if cover.is_empty() {
        cover.push((rng.below(count), 0.0));
    }
    Target {
        demand: Demand::ExactlyOne,
        cover,
    }
}

/// The route kind of the random generators: `kind` 0 a path between two
/// random distinct nodes (a depot tour for one node), 1 a depot tour at a
/// random node, otherwise a free tour.
fn random_route(rng: &mut Rng, count: usize, kind: u8) -> RouteKind {
    match kind {
        0 if count >= 2 => {
            let start = rng.below(count);
            let end = (start + 1 + rng.below(count - 1)) % count;
            RouteKind::Path { start, end }
        }
        0 | 1 => RouteKind::DepotTour {
            depot: rng.below(count),
        },
        _ => RouteKind::FreeTour,
    }
}

/// Builds a random instance: symmetric non-metric integer distances in
/// `0..20`, integer costs in `0..10`, some mandatory nodes, up to five
/// probability targets (deltas lowered to what the cover can reach) and up to
/// two exactly-one targets. `kind` 0 is a path, 1 a depot tour, 2 a free tour.
pub fn random_instance(count: usize, kind: u8, seed: u64) -> Instance {
    let mut rng = Rng::new(seed);
    let mut rows = vec![vec![0.0; count]; count];
    for pair in 0..count * count {
        let (row, column) = (pair / count, pair % count);
        if row < column {
            let value = rng.below(20) as f64;
            rows[row][column] = value;
            rows[column][row] = value;
        }
    }
    let nodes: Vec<Node> = (0..count)
        .map(|_| Node {
            mandatory: rng.below(6) == 0,
            ..Node::with_cost(rng.below(10) as f64)
        })
        .collect();
    let route = random_route(&mut rng, count, kind);
    let travel_weight = rng.pick(&[0.5, 1.0, 2.0]);
    let mut targets = Vec::new();
    for _ in 0..rng.below(6) {
        let mut cover: Vec<(usize, f64)> = Vec::new();
        for node in 0..count {
            if rng.below(2) == 0 {
                cover.push((node, rng.pick(&[0.2, 0.5, 0.8, 1.0])));
            }
        }
        let best = 1.0 - cover.iter().map(|entry| 1.0 - entry.1).product::<f64>();
        if best <= 0.0 {
            continue;
        }
        let mut delta: f64 = rng.pick(&[0.3, 0.6, 0.9, 0.99, 1.0]);
        if delta > best {
            delta = best * 0.999;
        }
        targets.push(Target {
            demand: Demand::Probability(delta),
            cover,
        });
    }
    for _ in 0..rng.below(3) {
        targets.push(random_cluster(&mut rng, count, 3));
    }
    Instance::new(
        "random",
        route,
        nodes,
        Distances::Matrix(rows),
        travel_weight,
        targets,
    )
    .expect("the generator builds valid instances")
}

/// Coverage probabilities at the edges of `[0, 1]` that
/// [`random_edge_instance`] draws from: exactly 0 and 1, within `1e-15` of
/// either, and a few ordinary values.
pub const EDGE_PROBABILITIES: [f64; 8] = [0.0, 1e-15, 1e-9, 0.001, 0.5, 0.9, 1.0 - 1e-15, 1.0];

/// Required probabilities at the edges of `(0, 1]` that
/// [`random_edge_instance`] draws from: down to `1e-12`, exactly 1, and a
/// few ordinary values. It also draws deltas just above one of a target's
/// own probabilities (`p + 1e-9`, e.g. `0.001000001` for `p = 0.001`).
pub const EDGE_DELTAS: [f64; 7] = [1e-12, 1e-9, 0.001, 0.5, 0.999, 1.0 - 1e-12, 1.0];

/// Builds a random instance with values at the numerical edges, for the
/// property tests of exactness (issue 12): probabilities from
/// [`EDGE_PROBABILITIES`], deltas from [`EDGE_DELTAS`] or just above one of
/// the target's probabilities, an explicit symmetric non-metric distance
/// matrix with off-diagonal zeros (entries in {0, 0, 1, 3, 7, 20}), costs in
/// {0, 0.5, 1, 4, 10}, some mandatory nodes and, now and then, one
/// exactly-one target. `kind` 0 is a path, 1 a depot tour, 2 a free tour.
///
/// Every probability target is reachable in exact arithmetic with every
/// node selected (the capped log-coefficients `min(a_ij, b_i)` sum to at
/// least `b_i`, or a node has `p = 1` for `delta = 1`). An unreachable drawn
/// delta is replaced by `1 - exp(-min(0.999 * total, -ln 1e-12))`, where
/// `total` sums the cover's `a_ij`; a target whose cover cannot reach
/// `1e-12` is left out. The same seed gives the same instance on every
/// machine.
pub fn random_edge_instance(count: usize, kind: u8, seed: u64) -> Instance {
    let mut rng = Rng::new(seed);
    let mut rows = vec![vec![0.0; count]; count];
    for pair in 0..count * count {
        let (row, column) = (pair / count, pair % count);
        if row < column {
            let value = rng.pick(&[0.0, 0.0, 1.0, 3.0, 7.0, 20.0]);
            rows[row][column] = value;
            rows[column][row] = value;
        }
    }
    let nodes: Vec<Node> = (0..count)
        .map(|_| Node {
            mandatory: rng.below(8) == 0,
            ..Node::with_cost(rng.pick(&[0.0, 0.5, 1.0, 4.0, 10.0]))
        })
        .collect();
    let route = random_route(&mut rng, count, kind);
    let travel_weight = rng.pick(&[0.5, 1.0, 2.0]);
    let mut targets = Vec::new();
    for _ in 0..1 + rng.below(4) {
        let mut cover: Vec<(usize, f64)> = Vec::new();
        for node in 0..count {
            if rng.below(2) == 0 {
                cover.push((node, rng.pick(&EDGE_PROBABILITIES)));
            }
        }
        let ordinary: Vec<f64> = cover
            .iter()
            .map(|entry| entry.1)
            .filter(|&probability| probability > 0.0 && probability < 0.5)
            .collect();
        let mut delta = if !ordinary.is_empty() && rng.below(3) == 0 {
            // Just above a probability the target's cover offers.
            rng.pick(&ordinary) + 1e-9
        } else {
            rng.pick(&EDGE_DELTAS)
        };
        let requirement = -(-delta).ln_1p();
        let reachable = if requirement.is_infinite() {
            cover.iter().any(|entry| entry.1 == 1.0)
        } else {
            let total: f64 = cover
                .iter()
                .map(|entry| (-(-entry.1).ln_1p()).min(requirement))
                .sum();
            total >= requirement
        };
        if !reachable {
            // Capped at -ln(1e-12), so that the new delta stays below 1.
            let total: f64 = cover.iter().map(|entry| -(-entry.1).ln_1p()).sum();
            delta = -(-(0.999 * total).min(-(1e-12f64).ln())).exp_m1();
            if delta < 1e-12 {
                continue;
            }
        }
        targets.push(Target {
            demand: Demand::Probability(delta),
            cover,
        });
    }
    if rng.below(4) == 0 {
        targets.push(random_cluster(&mut rng, count, 2));
    }
    Instance::new(
        "random-edge",
        route,
        nodes,
        Distances::Matrix(rows),
        travel_weight,
        targets,
    )
    .expect("the edge generator builds valid instances")
}

/// The route kind of a generated instance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum GeneratedRoute {
    /// A path from node 0 to the last node.
    Path,
    /// A tour through the depot, node 0.
    Tour,
    /// A tour with no fixed node.
    Free,
}

/// What [`generate`] builds: the size of the instance, the density of its
/// cover matrix, the route kind and the seed.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GeneratorConfig {
    /// Number of candidate nodes (at least 1, at least 2 for a path, at most
    /// [`crate::model::MAX_NODES`]).
    pub nodes: usize,
    /// Number of probability targets (may be 0).
    pub targets: usize,
    /// Probability, in `(0, 1]`, that a node has a positive probability of
    /// covering a given target (the density of the cover matrix).
    pub density: f64,
    /// The route kind.
    pub route: GeneratedRoute,
    /// The seed: the same configuration gives the same instance everywhere.
    pub seed: u64,
}

/// A generator configuration out of range.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum GenerateError {
    /// A field of [`GeneratorConfig`] is out of its range.
    #[error("generator {field} = {value} is invalid: expected {expected}")]
    OutOfRange {
        /// The field (`nodes`, `density`).
        field: &'static str,
        /// The value given.
        value: f64,
        /// The accepted range.
        expected: &'static str,
    },
}

/// Builds a random probabilistic-coverage-routing instance.
///
/// Nodes sit at integer coordinates in a 100 x 100 square (plain Euclidean
/// distances), with integer costs in `0..10`; the route's ends (node 0 and the
/// last node of a path, the depot 0 of a tour) cost 0. Every target sits at a
/// random point; each node covers it with probability `density` (at least
/// one node always does), with a coverage probability that falls from 0.9 next
/// to the target to 0.1 at distance 100 or more. The target's `delta` is drawn
/// from {0.5, 0.7, 0.9} and lowered to 99.9 % of what its whole cover can reach.
/// The travel weight is 0.05, so that node costs and travel weigh alike.
///
/// # Errors
/// [`GenerateError::OutOfRange`] for a node count outside
/// `1..=MAX_NODES` (`2..` for a path) or a density outside `(0, 1]`.
pub fn generate(config: &GeneratorConfig) -> Result<Instance, GenerateError> {
    let minimum = if config.route == GeneratedRoute::Path {
        2
    } else {
        1
    };
    if config.nodes < minimum || config.nodes > crate::model::MAX_NODES {
        return Err(GenerateError::OutOfRange {
            field: "nodes",
            value: config.nodes as f64,
            expected: if minimum == 2 {
                "2 ..= 20000 for a path"
            } else {
                "1 ..= 20000"
            },
        });
    }
    if !(config.density > 0.0 && config.density <= 1.0) {
        return Err(GenerateError::OutOfRange {
            field: "density",
            value: config.density,
            expected: "a number in (0, 1]",
        });
    }
    const SIDE: usize = 101;
    let mut rng = Rng::new(config.seed);
    let count = config.nodes;
    let route = match config.route {
        GeneratedRoute::Path => RouteKind::Path {
            start: 0,
            end: count - 1,
        },
        GeneratedRoute::Tour => RouteKind::DepotTour { depot: 0 },
        GeneratedRoute::Free => RouteKind::FreeTour,
    };
    let is_end = |node: usize| match route {
        RouteKind::Path { start, end } => node == start || node == end,
        RouteKind::DepotTour { depot } => node == depot,
        RouteKind::FreeTour => false,
    };
    let nodes: Vec<Node> = (0..count)
        .map(|node| {
            let position = (rng.below(SIDE) as f64, rng.below(SIDE) as f64);
            let cost = rng.below(10) as f64;
            Node {
                position: Some(position),
                ..Node::with_cost(if is_end(node) { 0.0 } else { cost })
            }
        })
        .collect();
    // Bernoulli draws at a resolution of 1e-6.
    const RESOLUTION: u64 = 1_000_000;
    let threshold = (config.density * RESOLUTION as f64).round() as u64;
    let mut targets = Vec::with_capacity(config.targets);
    for _ in 0..config.targets {
        let spot = (rng.below(SIDE) as f64, rng.below(SIDE) as f64);
        let mut cover: Vec<(usize, f64)> = Vec::new();
        for (index, node) in nodes.iter().enumerate() {
            if rng.next() % RESOLUTION < threshold {
                let (x, y) = node.position.unwrap_or_default();
                let distance = ((x - spot.0).powi(2) + (y - spot.1).powi(2)).sqrt();
                let probability = (0.9 - 0.8 * (distance / 100.0).min(1.0)).max(0.1);
                // Two decimals, so that the file is readable.
                cover.push((index, (probability * 100.0).round() / 100.0));
            }
        }
        if cover.is_empty() {
            cover.push((rng.below(count), 0.9));
        }
        let best = 1.0 - cover.iter().map(|entry| 1.0 - entry.1).product::<f64>();
        let delta = rng.pick(&[0.5_f64, 0.7, 0.9]).min(best * 0.999);
        targets.push(Target {
            demand: Demand::Probability(delta),
            cover,
        });
    }
    Ok(Instance::new(
        format!(
            "random-{}-n{}-t{}-d{}-s{}",
            match config.route {
                GeneratedRoute::Path => "path",
                GeneratedRoute::Tour => "tour",
                GeneratedRoute::Free => "free",
            },
            count,
            config.targets,
            config.density,
            config.seed
        ),
        route,
        nodes,
        Distances::Euclidean,
        0.05,
        targets,
    )
    .expect("the generator builds valid instances"))
}

/// The number of property-test cases: `PROPTEST_CASES` from the
/// environment when it is set to a number, else `default`. Property tests
/// that set their own case count use this so that the variable still runs
/// them longer on demand (`PROPTEST_CASES=3000 cargo test --release`).
pub fn cases_from_env(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|value| value.parse().ok())
        .unwrap_or(default)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(route: GeneratedRoute) -> GeneratorConfig {
        GeneratorConfig {
            nodes: 12,
            targets: 4,
            density: 0.5,
            route,
            seed: 3,
        }
    }

    #[test]
    fn same_seed_same_instance_and_the_sizes_asked_for() {
        for route in [
            GeneratedRoute::Path,
            GeneratedRoute::Tour,
            GeneratedRoute::Free,
        ] {
            let first = generate(&config(route)).unwrap();
            let second = generate(&config(route)).unwrap();
            assert_eq!(
                crate::io::to_json_string(&first),
                crate::io::to_json_string(&second)
            );
            assert_eq!(first.node_count(), 12);
            assert_eq!(first.targets().len(), 4);
        }
        let other = generate(&GeneratorConfig {
            seed: 4,
            ..config(GeneratedRoute::Tour)
        })
        .unwrap();
        assert_ne!(
            crate::io::to_json_string(&other),
            crate::io::to_json_string(&generate(&config(GeneratedRoute::Tour)).unwrap())
        );
    }

    #[test]
    fn density_controls_the_cover_size() {
        let count_entries = |density: f64| {
            let instance = generate(&GeneratorConfig {
                nodes: 200,
                targets: 10,
                density,
                route: GeneratedRoute::Free,
                seed: 1,
            })
            .unwrap();
            instance
                .targets()
                .iter()
                .map(|target| target.cover.len())
                .sum::<usize>()
        };
        let sparse = count_entries(0.1);
        let dense = count_entries(1.0);
        assert_eq!(dense, 2000);
        assert!((100..=300).contains(&sparse), "{sparse} entries at 0.1");
    }

    #[test]
    fn edge_instances_are_reproducible_and_reach_the_edges() {
        let text = |seed| crate::io::to_json_string(&random_edge_instance(6, 0, seed));
        assert_eq!(text(7), text(7));
        let (mut deltas, mut probabilities) = (Vec::new(), Vec::new());
        let mut non_metric_with_zeros = false;
        for seed in 0..200 {
            let instance = random_edge_instance(6, (seed % 3) as u8, seed);
            for target in instance.targets() {
                if let Demand::Probability(delta) = target.demand {
                    deltas.push(delta);
                }
                probabilities.extend(target.cover.iter().map(|entry| entry.1));
            }
            let distance = |first, second| instance.distance(first, second);
            let triples =
                (0..6).flat_map(|a| (0..6).flat_map(move |b| (0..6).map(move |c| (a, b, c))));
            non_metric_with_zeros |= (0..5).any(|node| distance(node, node + 1) == 0.0)
                && triples
                    .into_iter()
                    .any(|(a, b, c)| distance(a, c) > distance(a, b) + distance(b, c));
        }
        assert!(deltas.iter().all(|delta| (1e-12..=1.0).contains(delta)));
        for edge in [1e-12, 0.001 + 1e-9, 1.0] {
            assert!(deltas.contains(&edge), "delta {edge} never drawn");
        }
        for edge in [0.0, 1e-15, 1.0 - 1e-15, 1.0] {
            assert!(
                probabilities.contains(&edge),
                "probability {edge} never drawn"
            );
        }
        assert!(non_metric_with_zeros);
    }

    #[test]
    fn bad_configurations_are_errors_naming_the_field() {
        let error = generate(&GeneratorConfig {
            nodes: 1,
            ..config(GeneratedRoute::Path)
        })
        .unwrap_err();
        assert!(error.to_string().contains("nodes = 1"), "{error}");
        let error = generate(&GeneratorConfig {
            density: 0.0,
            ..config(GeneratedRoute::Tour)
        })
        .unwrap_err();
        assert!(error.to_string().contains("density = 0"), "{error}");
        assert!(generate(&GeneratorConfig {
            density: f64::NAN,
            ..config(GeneratedRoute::Tour)
        })
        .is_err());
    }
}
