//! Data sets: discrete codes stored column-major, soft weights, CSV in and out.

pub mod csv;
pub mod dataset;

pub use dataset::{Codes, Dataset};
