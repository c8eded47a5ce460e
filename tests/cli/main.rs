//! The command-line suite: the `jetbed` program's subcommands on small inputs (seconds each),
//! one test binary for all of them (a binary per file cost a link each in CI).
//!
//! Run: `cargo test --release --test cli` (one module: `cargo test --release --test cli report_front`).

#[path = "../support/beads.rs"]
mod beads;

mod couple_refusals;
mod export_pressure;
mod report_front;
mod report_pressure;
mod report_study;
mod run;
mod same_case;
mod study_ladder;

/// The repository's root folder.
fn root() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}
