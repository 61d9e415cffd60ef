//! Proptest strategies over the seeded generator.

use proptest::prelude::*;

use crate::generate::random_instance;
pub(crate) use crate::generate::Rng;
use crate::model::Instance;

/// Random instances with `min..=max` nodes and every route kind.
pub(crate) fn instance_strategy(min: usize, max: usize) -> impl Strategy<Value = Instance> {
    (min..=max, 0u8..3, any::<u64>())
        .prop_map(|(count, kind, seed)| random_instance(count, kind, seed))
}

/// A matrix behind a [`crate::model::DistanceOracle`] whose lower bounds
/// are fixed random shares (0 to 1, in tenths) of each entry.
#[derive(Debug)]
struct SharedMatrix {
    matrix: Vec<Vec<f64>>,
    shares: Vec<f64>,
}

impl crate::model::DistanceOracle for SharedMatrix {
    fn distance(&self, from: usize, to: usize) -> f64 {
        self.matrix[from][to]
    }

    fn largest_distance(&self) -> f64 {
        self.matrix.iter().flatten().copied().fold(0.0, f64::max)
    }

    fn lower_bound(&self, from: usize, to: usize) -> f64 {
        self.matrix[from][to] * self.shares[from * self.matrix.len() + to]
    }
}

/// `instance` with its distances behind an oracle ([`SharedMatrix`],
/// shares drawn from `seed`).
pub(crate) fn lazy_copy(instance: &Instance, seed: u64) -> Instance {
    let matrix = instance.distance_matrix();
    let mut rng = Rng::new(seed);
    let shares = (0..matrix.len().pow(2))
        .map(|_| rng.below(11) as f64 / 10.0)
        .collect();
    Instance::new(
        instance.name(),
        instance.route(),
        instance.nodes().to_vec(),
        crate::model::Distances::Lazy(std::sync::Arc::new(SharedMatrix { matrix, shares })),
        instance.travel_weight(),
        instance.targets().to_vec(),
    )
    .expect("the copy of a valid instance is valid")
}
