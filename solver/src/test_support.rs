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
