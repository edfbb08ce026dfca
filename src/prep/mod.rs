//! Per-node preparation of continuous data (being written).
