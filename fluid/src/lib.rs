//! Rust-native fluid solver (being written).
