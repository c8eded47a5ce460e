//! DEM crate.
