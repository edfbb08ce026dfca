//! Data sets: discrete codes stored column-major, soft weights, CSV in (straight into
//! codes, [`coded`]) and out.

pub mod coded;
pub mod csv;
pub mod dataset;
pub mod declared;
pub mod missing;
pub mod mixed;
pub mod raw;
pub mod split;

pub use dataset::{Codes, Dataset};
pub use declared::DeclaredStates;
pub use missing::Missing;
