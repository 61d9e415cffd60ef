//! The random numbers of the simulation: the true MPOIs of every run and
//! Naive-CAPM's fixed draws of the priors.
//!
//! Every draw comes from a PCG generator of the `rand_pcg` crate
//! ([`Pcg64`], PCG XSL RR 128/64), started by [`generator`] from a fixed
//! state and a fixed stream: the 64-bit seed is spread over the 128-bit state
//! by the splitmix64 finaliser ([`mix`]), and each purpose draws on a stream
//! of its own ([`Stream`]), so that two purposes never share a sequence. The
//! same seed therefore gives the same numbers on every machine and for any
//! number of threads (every run has its own generator); the crate's version
//! is pinned by `Cargo.lock`, and a test records the first numbers of each
//! stream so that a change of the generator cannot pass unnoticed.
//!
//! [`uniform`] and [`normal_pair`] turn the bits of any `rand_core`
//! generator into numbers.
//!
//! # References
//! M. E. O'Neill, "PCG: a family of simple fast space-efficient statistically
//! good algorithms for random number generation", Harvey Mudd College,
//! HMC-CS-2014-0905 (2014).

pub use rand_pcg::rand_core::Rng;
pub use rand_pcg::Pcg64;

/// What a generator draws for; each purpose has a PCG stream of its own.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stream {
    /// The true MPOIs of one simulated run
    /// ([`crate::simulate::sample_mpois`]).
    TrueMpois,
    /// Naive-CAPM's fixed draws of one target's prior
    /// ([`crate::simulate::NaiveCapm`]).
    NaivePrior,
    /// The weeds of a generated field ([`crate::field::generate_field`]).
    Field,
    /// The random obstacles of a generated field
    /// ([`crate::field::add_obstacles`]).
    Obstacles,
}

impl Stream {
    /// The PCG stream (increment) selector of the purpose.
    fn selector(self) -> u128 {
        match self {
            Stream::TrueMpois => 1,
            Stream::NaivePrior => 2,
            Stream::Field => 3,
            Stream::Obstacles => 4,
        }
    }
}

/// The splitmix64 finaliser (Steele, Lea and Flood): a bijection of `u64`
/// whose outputs for neighbouring inputs look independent, used to derive
/// seeds from seeds.
pub fn mix(value: u64) -> u64 {
    let mut z = value.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The generator of one purpose and seed: [`Pcg64`] with the state
/// `mix(seed) * 2^64 + mix(mix(seed))` on the purpose's stream.
pub fn generator(stream: Stream, seed: u64) -> Pcg64 {
    let high = mix(seed);
    let low = mix(high);
    Pcg64::new(
        (u128::from(high) << 64) | u128::from(low),
        stream.selector(),
    )
}

/// A uniform number in `[0, 1)`: the top 53 bits of the next 64.
pub fn uniform<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

/// A pair of independent standard normal numbers (Box-Muller, from two
/// uniform numbers).
pub fn normal_pair<R: Rng + ?Sized>(rng: &mut R) -> (f64, f64) {
    let radius = (-2.0 * (1.0 - uniform(rng)).ln()).sqrt();
    let angle = 2.0 * std::f64::consts::PI * uniform(rng);
    (radius * angle.cos(), radius * angle.sin())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first numbers of each stream: every simulated number of the
    /// project follows from them. They were computed apart from `rand_pcg`,
    /// by a transcription of PCG XSL RR 128/64 from O'Neill's definition
    /// (multiplier 0x2360ed051fc65da44385df649fccf645, increment
    /// `2 * stream + 1`, the state advanced once on seeding, then once per
    /// output), and agree with it. A change here (of `rand_pcg`, of the seeding) changes
    /// every result of the experiments, which must then be measured again.
    #[test]
    fn the_streams_are_pinned() {
        let first = |stream, seed| {
            let mut rng = generator(stream, seed);
            [rng.next_u64(), rng.next_u64()]
        };
        assert_eq!(first(Stream::TrueMpois, 1), TRUE_MPOIS_1);
        assert_eq!(first(Stream::NaivePrior, 0), NAIVE_PRIOR_0);
    }

    const TRUE_MPOIS_1: [u64; 2] = [13_888_608_215_613_482_474, 10_908_537_594_473_143_345];
    const NAIVE_PRIOR_0: [u64; 2] = [2_884_313_370_664_341_015, 3_979_102_010_880_014_289];

    #[test]
    fn streams_and_seeds_give_different_sequences() {
        let mut draws: Vec<u64> = Vec::new();
        for stream in [
            Stream::TrueMpois,
            Stream::NaivePrior,
            Stream::Field,
            Stream::Obstacles,
        ] {
            for seed in 0..64 {
                draws.push(generator(stream, seed).next_u64());
            }
        }
        let count = draws.len();
        draws.sort_unstable();
        draws.dedup();
        assert_eq!(draws.len(), count);
    }

    #[test]
    fn uniform_and_normal_numbers_have_their_moments() {
        let mut rng = generator(Stream::TrueMpois, 7);
        let count = 200_000;
        let (mut sum, mut low) = (0.0, 0usize);
        for _ in 0..count {
            let value = uniform(&mut rng);
            assert!((0.0..1.0).contains(&value));
            sum += value;
            low += usize::from(value < 0.25);
        }
        assert!((sum / count as f64 - 0.5).abs() < 0.005);
        assert!((low as f64 / count as f64 - 0.25).abs() < 0.005);
        let (mut first, mut second, mut square, mut product) = (0.0, 0.0, 0.0, 0.0);
        for _ in 0..count {
            let (a, b) = normal_pair(&mut rng);
            first += a;
            second += b;
            square += a * a;
            product += a * b;
        }
        let n = count as f64;
        assert!((first / n).abs() < 0.01 && (second / n).abs() < 0.01);
        assert!((square / n - 1.0).abs() < 0.02);
        assert!((product / n).abs() < 0.01);
    }
}
