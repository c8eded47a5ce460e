//! The LIGGGHTS side of `jetbed bench mpi`: the regression harness's own translation of a scene
//! into a LIGGGHTS input and its runner (src/bin/liggghts_regression/translate.rs and
//! engine.rs, compiled in here from the same files, so the benchmark runs exactly the input the
//! harness runs). The imports below are the names those modules take from their parent.

use anyhow::{bail, ensure, Context, Result};
use dem::contact::PairCoefficients;
use dem::insert::{read_liggghts_data, write_liggghts_data};
use dem::particles::Particles;
use dem::scene::{ContactSection, WallSpec};
use dem::sim::LawChoice;
use dem::vec3::*;
use dem::Scene;
use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;

#[path = "../bin/liggghts_regression/engine.rs"]
pub(super) mod engine;
// the walls' names serve the harness's force rows only
#[allow(dead_code)]
#[path = "../bin/liggghts_regression/translate.rs"]
pub(super) mod translate;
