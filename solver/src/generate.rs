//! Seeded random instances: small probabilistic-coverage-routing problems of
//! every route kind, for property tests and benchmarks. The same seed gives
//! the same instance on every machine.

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
    let route = match kind {
        0 if count >= 2 => {
            let start = rng.below(count);
            let end = (start + 1 + rng.below(count - 1)) % count;
            RouteKind::Path { start, end }
        }
        0 | 1 => RouteKind::DepotTour {
            depot: rng.below(count),
        },
        _ => RouteKind::FreeTour,
    };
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
        let mut cover: Vec<(usize, f64)> = (0..count)
            .filter(|_| rng.below(3) == 0)
            .map(|node| (node, 0.0))
            .collect();
        if cover.is_empty() {
            cover.push((rng.below(count), 0.0));
        }
        targets.push(Target {
            demand: Demand::ExactlyOne,
            cover,
        });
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
