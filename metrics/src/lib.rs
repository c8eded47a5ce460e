//! The study's metrics, computed from records a run (or a lab) wrote: pure functions of the
//! records, no simulation inside. SI units throughout (s, m, m/s, Pa, Hz).
//!
//! The CLI's `jetbed report ...` commands read files, call these functions and write the
//! tables and figures; tests feed them synthetic signals whose answers are known analytically.

pub mod bed_weight;
pub mod calibration;
pub mod front;
pub mod jet_figure;
pub mod ladder;
pub mod ladder_figure;
pub mod overview;
pub mod plot;
pub mod pressure;
pub mod ramp_umf;
pub mod reference;
pub mod study_figure;
pub mod study_table;
