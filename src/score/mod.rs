//! Scoring: contingency counts (hard and fractional), decomposable local scores and a cache.

pub mod bitsets;
pub mod cache;
pub mod counts;
pub mod gaussian;
pub mod generations;
pub mod local;
pub mod mixed;
pub mod moments;
pub mod row_ids;
pub mod sum;

pub use cache::{default_cache_bytes, CacheStats, Scorer, CACHE_BYTES_ENV};
pub use counts::{family_counts, FamilyCounts};
pub use local::{local_score, ScoreKind};
pub use sum::{order_free_sum, OrderFreeSum};
