//! The scene crate's schema: every scene of the repository parses, errors name the key and the
//! range, fidelity and study sections, and the fuzzed parser never panics.

#[path = "../common/mod.rs"]
mod common;

mod every_scene;
mod fidelity_errors;
mod fuzz_parser;
mod scene_errors;
mod study_scenes;
