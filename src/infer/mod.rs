//! Parameter fitting, exact inference and classification (being written).
