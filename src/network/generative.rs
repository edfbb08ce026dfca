//! Generative mixed models (being written).
