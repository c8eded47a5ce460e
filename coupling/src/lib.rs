//! Coupling crate (being written).
