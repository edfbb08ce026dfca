//! Sharding (issue 31 §6: the library side, gathered in one module): an ensemble's plan split
//! over machines (SLURM array tasks), one part file per shard, merged back into the result
//! one machine gives.
//!
//! - [`split`]: which runs each shard holds (`i mod N`), and `--shard K/N | auto`;
//! - [`fingerprint`]: the hashes of data, settings and plan every part carries;
//! - [`part`]: the part file format (header, run lines, end line; sidecars);
//! - [`run`]: running one shard and writing its part and progress file;
//! - [`merge`]: parts back into plan order, and the edge matrix over them;
//! - [`slurm`]: SLURM job directories (the scripts, the job description, shard status);
//! - [`session`]: a session's learning step run as shards and merged into it.
//!
//! It sits above `ensemble` and `session`, which know nothing of shards (the engine's
//! `run_ensemble_only` and the session's finished runs are what it builds on); the CLI
//! (`ensemble --shard`, `replay --shard`, `merge`, `slurm`) and the TUI's SLURM export and
//! import call it.

pub mod fingerprint;
pub mod merge;
pub mod part;
pub mod run;
pub mod session;
pub mod slurm;
pub mod split;

pub use fingerprint::Fingerprint;
pub use merge::{merge_parts, Merged};
pub use part::{Part, PartHeader, PART_FORMAT};
pub use run::{run_shard, run_to_file, shard_header, ShardSource};
pub use slurm::SlurmJob;
pub use split::Shard;
