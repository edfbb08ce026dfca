//! The crate's random number generator: every seeded draw (sampling, splits, k-means
//! starts, random restarts) starts from [`rng_from_seed`]. ChaCha8's output is specified
//! bit for bit, so a seed gives the same draws on every machine.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The crate's seeded RNG: ChaCha8 from a `u64` seed.
pub fn rng_from_seed(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}
