//! Train/test splits (being written).
