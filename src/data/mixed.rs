//! Mixed (numeric + label) CSV tables (being written).
