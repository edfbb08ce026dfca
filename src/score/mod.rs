//! Scoring: contingency counts (hard and fractional), decomposable local scores and a cache.

pub mod cache;
pub mod counts;
pub mod local;
pub mod sum;

pub use cache::{CacheStats, Scorer};
pub use counts::{family_counts, FamilyCounts};
pub use local::{local_score, ScoreKind};
pub use sum::{order_free_sum, OrderFreeSum};
