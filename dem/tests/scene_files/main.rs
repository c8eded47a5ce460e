//! DEM scene files: errors that name the key and the range, and what a scene needs.

#[path = "../common/mod.rs"]
mod common;

mod scene_errors;
mod scene_needs;
mod scene_parts;
