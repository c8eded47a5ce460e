//! The study's statistics on synthetic signals with known answers: the calibration fit, the
//! front map, pressure statistics, the study table.

mod calibration_fit;
mod front_synthetic;
mod pressure_synthetic;
mod study_table;
