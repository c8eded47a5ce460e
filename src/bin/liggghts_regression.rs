//! Regression runs against LIGGGHTS 3.8 (Debian `liggghts`): the same scenes in both engines,
//! results and speed compared (facts and measured results in docs/liggghts.md).
//!
//! Every scene has one source of truth, our TOML scene in `scenes/regression/`. For each one this
//! program builds the initial particles with our insertion, writes them as a LIGGGHTS data file
//! that both engines read (17 significant digits: identical initial states), writes the LIGGGHTS
//! input script from the scene (contact law, walls, gravity, time step, skin), runs LIGGGHTS and
//! our engine, and compares. Output: `target/regression/liggghts.csv` with columns
//! `scene,quantity,liggghts,ours,rel_diff,tolerance,pass` and a table on stdout.
//!
//! Comparison rules (the reasons are in docs/liggghts.md):
//! - exact mode (`law = "liggghts_hooke"`, single contacts): each component of displacement,
//!   velocity and spin after the contact agrees to 1e-9 of its vector's magnitude (floored by
//!   the scene's speed scale, so that a zero component compares against round-off of the scale);
//! - exact mode, re-contacts (`recontact_*`): the same rule at every step of a run in which a
//!   pair separates and touches again (with and without a list rebuild in between) and a
//!   particle hits a wall twice, plus the number of neighbour-list builds (equal);
//! - settling column: statistics (solid fraction absolute 0.01, 0.02 for the 500-bead
//!   `settle_small`; coordination number 5%, mean centre height 3%, surface d/2, floor load
//!   1%, peak kinetic energy 2%, decay times 15%, final kinetic energy below 1e-3 of its peak
//!   in each engine), for our exact mode and our default law;
//! - throughput: particle-steps per second on the dense bed, `rel_diff` = ours/liggghts - 1,
//!   pass when ours >= 3x (our throughput goal; reported, not a correctness check);
//! - the shipped example hysteresis/in.noHysteresis: final packing statistics.
//!
//! Parts: `translate` (scene to LIGGGHTS input), `engine` (running LIGGGHTS, its log),
//! `parse` (dumps), `packing` (statistics shared by both engines' states), `rows` (comparison
//! rules), and one module per scenario (`contact`, `recontact`, `settle`, `throughput`,
//! `example`).

use anyhow::{bail, ensure, Context, Result};
use clap::Parser;
use dem::contact::PairCoefficients;
use dem::insert::{read_liggghts_data, write_liggghts_data, InsertSpec};
use dem::particles::Particles;
use dem::scene::{ContactSection, WallSpec};
use dem::sim::LawChoice;
use dem::vec3::*;
use dem::{Scene, Simulation};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

#[path = "liggghts_regression/contact.rs"]
mod contact;
#[path = "liggghts_regression/engine.rs"]
mod engine;
#[path = "liggghts_regression/example.rs"]
mod example;
#[path = "liggghts_regression/packing.rs"]
mod packing;
#[path = "liggghts_regression/parse.rs"]
mod parse;
#[path = "liggghts_regression/recontact.rs"]
mod recontact;
#[path = "liggghts_regression/rows.rs"]
mod rows;
#[path = "liggghts_regression/settle.rs"]
mod settle;
#[path = "liggghts_regression/throughput.rs"]
mod throughput;
#[path = "liggghts_regression/translate.rs"]
mod translate;

use engine::*;
use packing::*;
use parse::*;
use rows::*;
use translate::*;

/// Command line.
#[derive(Parser)]
#[command(about = "Regression runs against LIGGGHTS 3.8: same scenes, results and speed compared")]
struct Args {
    /// Quick subset: single contacts and a small settle (the test suite runs this).
    #[arg(long)]
    quick: bool,
    /// Folder of the regression scenes.
    #[arg(long, default_value = "scenes/regression")]
    scenes: PathBuf,
    /// Output folder (LIGGGHTS inputs, logs, data files, liggghts.csv).
    #[arg(long, default_value = "target/regression")]
    out: PathBuf,
    /// Only scenes whose name contains this text.
    #[arg(long)]
    only: Option<String>,
}

/// What a scene checks.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Kind {
    /// Exact-mode single contact: final state to 1e-9.
    Contact,
    /// Exact-mode re-contacts of one pair and at walls: every step to 1e-9. `rebuild_between`:
    /// both engines rebuild the list while the pair is apart but listed (LIGGGHTS then forgets
    /// the pair's history); otherwise no rebuild happens between its contacts (LIGGGHTS keeps it).
    Recontact { rebuild_between: bool },
    /// Settling to rest: packing statistics, energy history, wall forces.
    Settle,
    /// Dense bed: particle-steps per second on 1 and 2 cores.
    Throughput,
    /// A shipped LIGGGHTS example run unmodified, against its translation.
    Example,
}

/// The regression scenes: file stem, kind, part of the quick set.
const SCENES: &[(&str, Kind, bool)] = &[
    ("contact_pp_head_on", Kind::Contact, true),
    ("contact_pw_normal", Kind::Contact, true),
    ("contact_pw_oblique_sliding", Kind::Contact, true),
    ("contact_pw_oblique_sticking", Kind::Contact, true),
    ("contact_pp_oblique_sliding", Kind::Contact, true),
    ("contact_pp_oblique_sticking", Kind::Contact, true),
    (
        "recontact_channel",
        Kind::Recontact {
            rebuild_between: false,
        },
        true,
    ),
    (
        "recontact_channel_rebuild",
        Kind::Recontact {
            rebuild_between: true,
        },
        true,
    ),
    ("settle_small", Kind::Settle, true),
    ("settle_column", Kind::Settle, false),
    ("dense_bed", Kind::Throughput, false),
    ("example_nohysteresis", Kind::Example, false),
];

/// Folder of the shipped example (package liggghts-doc).
const EXAMPLE_DIR: &str = "/usr/share/doc/liggghts/examples/LIGGGHTS/Tutorials_public/hysteresis";

fn main() -> Result<()> {
    let args = Args::parse();
    std::fs::create_dir_all(&args.out)?;
    let out = std::fs::canonicalize(&args.out)?;
    let mut rows: Vec<Row> = Vec::new();
    for &(name, kind, quick) in SCENES {
        if args.quick && !quick {
            continue;
        }
        if let Some(f) = &args.only {
            if !name.contains(f.as_str()) {
                continue;
            }
        }
        let path = args.scenes.join(format!("{name}.toml"));
        let dir = out.join(name);
        std::fs::create_dir_all(&dir)?;
        let t0 = Instant::now();
        let new = match kind {
            Kind::Contact => contact::contact(&path, &dir),
            Kind::Recontact { rebuild_between } => {
                recontact::recontact(&path, &dir, rebuild_between)
            }
            Kind::Settle => settle::settle(&path, &dir),
            Kind::Throughput => throughput::throughput(&path, &dir),
            Kind::Example => example::example(&path, &dir),
        }
        .with_context(|| format!("scene {name}"))?;
        eprintln!(
            "liggghts_regression: {name}: {} rows in {:.1} s",
            new.len(),
            t0.elapsed().as_secs_f64()
        );
        rows.extend(new);
    }
    let csv = out.join("liggghts.csv");
    let mut s = String::from("scene,quantity,liggghts,ours,rel_diff,tolerance,pass\n");
    for r in &rows {
        let _ = writeln!(
            s,
            "{},{},{:.17e},{:.17e},{:.6e},{:.3e},{}",
            r.scene, r.quantity, r.liggghts, r.ours, r.rel_diff, r.tolerance, r.pass
        );
    }
    std::fs::write(&csv, s)?;
    println!(
        "{:<28} {:<26} {:>16} {:>16} {:>10} {:>9} pass",
        "scene", "quantity", "liggghts", "ours", "rel_diff", "tol"
    );
    for r in &rows {
        println!(
            "{:<28} {:<26} {:>16.9e} {:>16.9e} {:>10.3e} {:>9.2e} {}",
            r.scene,
            r.quantity,
            r.liggghts,
            r.ours,
            r.rel_diff,
            r.tolerance,
            if r.pass { "ok" } else { "FAIL" }
        );
    }
    let failed = rows.iter().filter(|r| !r.pass).count();
    println!(
        "{} rows, {} failed; written {}",
        rows.len(),
        failed,
        csv.display()
    );
    if failed > 0 {
        bail!("{failed} regression rows failed");
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Scenes -> LIGGGHTS

/// The scene with its insertion replaced by the shared data file.
fn from_data(scene: &Scene, data: &Path) -> Scene {
    let mut s = scene.clone();
    s.insert = vec![InsertSpec::File {
        path: data.to_path_buf(),
    }];
    s
}

/// Builds the scene's particles with our insertion and writes them as the shared data file.
fn write_shared_data(scene: &Scene, dir: &Path, steps: u64) -> Result<(PathBuf, Simulation)> {
    let sim = scene.build().map_err(anyhow::Error::from)?;
    let (lo, hi) = domain(scene, &sim.particles, steps, sim.dt);
    let data = dir.join("particles.data");
    write_shared_data_file(&data, &sim.particles, lo, hi)?;
    Ok((data, sim))
}

/// Reads the scene at `path`, builds it once for its time step and writes the shared data file
/// into `dir`: returns the scene, its name, its time step (s), its step count and the data file
/// both engines start from.
fn prepare(path: &Path, dir: &Path) -> Result<(Scene, String, f64, u64, PathBuf)> {
    let scene = Scene::from_file(path).map_err(anyhow::Error::from)?;
    let name = scene.name.clone();
    let dt = scene.build().map_err(anyhow::Error::from)?.dt;
    let steps = steps_of(&scene, dt);
    let (data, _) = write_shared_data(&scene, dir, steps)?;
    Ok((scene, name, dt, steps, data))
}

fn steps_of(scene: &Scene, dt: f64) -> u64 {
    (scene.simulation.duration / dt).round() as u64
}

fn pool(threads: usize) -> Result<rayon::ThreadPool> {
    Ok(rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?)
}

// ---------------------------------------------------------------------------------------------
// Kind::Contact

/// The largest particle speed of a state (m/s): the scale against which the contact scenes
/// compare velocity components.
fn speed_scale(p: &Particles) -> f64 {
    p.velocity.iter().map(|v| norm(*v)).fold(0.0, f64::max)
}
