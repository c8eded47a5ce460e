//! The Rust-native fluid process.
//!
//! `fluid_native CASE.toml --out DIR [--run NAME] [--resume CKPT] [--steps K] [--peer-timeout-s S]
//! [--paired-ranks R [--paired-grid PxxPyxPz]]`
//!
//! With `--run`, it is the fluid side of coupled run NAME (start the DEM side with the same
//! name); with `--paired-ranks R` it exchanges with R DEM ranks, each over channels of its own
//! (`NAME_rR`) on its block of layers, or with `--paired-grid` on its box of that grid of boxes
//! (`dem_mpi_coupled --paired [--grid]`); without `--run`, it runs standalone with the case's `[fluid.fixed_bed]` particle phase (or none).
//! At the end it prints the steps, throughput and iteration counts and the time per stage of the
//! step (`stage NAME: MS ms/step SHARE %`, [`fluid::step`]).
//! Exit status 0 on a clean end, 1 on any error (printed).

use fluid::run::{run, RunOptions};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

fn parse() -> Result<RunOptions, String> {
    let v: Vec<String> = std::env::args().skip(1).collect();
    let mut o = RunOptions {
        case: PathBuf::new(),
        out: PathBuf::from("target/fluid_native"),
        run: None,
        resume: None,
        max_steps: None,
        peer_timeout: Duration::from_secs(3),
        paired_ranks: 1,
        paired_grid: None,
    };
    let mut i = 0;
    let mut case = None;
    while i < v.len() {
        let a = v[i].as_str();
        let val = || v.get(i + 1).cloned().ok_or(format!("{a} needs a value"));
        match a {
            "--out" => o.out = PathBuf::from(val()?),
            "--run" => o.run = Some(val()?),
            "--resume" => o.resume = Some(PathBuf::from(val()?)),
            "--steps" => o.max_steps = Some(val()?.parse().map_err(|e| format!("--steps: {e}"))?),
            "--paired-ranks" => {
                let r: usize = val()?.parse().map_err(|e| format!("--paired-ranks: {e}"))?;
                if !(1..=4096).contains(&r) {
                    return Err(format!("--paired-ranks = {r}: allowed 1..=4096"));
                }
                o.paired_ranks = r;
            }
            "--paired-grid" => {
                o.paired_grid = Some(coupling::window::parse_shape(&val()?)?);
            }
            "--peer-timeout-s" => {
                let s: f64 = val()?
                    .parse()
                    .map_err(|e| format!("--peer-timeout-s: {e}"))?;
                if !(s > 0.0 && s <= 600.0) {
                    return Err(format!("--peer-timeout-s = {s}: allowed (0, 600]"));
                }
                o.peer_timeout = Duration::from_secs_f64(s);
            }
            "-h" | "--help" => return Err(String::new()),
            s if !s.starts_with('-') && case.is_none() => {
                case = Some(PathBuf::from(s));
                i += 1;
                continue;
            }
            other => return Err(format!("unknown argument {other}")),
        }
        i += 2;
    }
    if let Some(g) = o.paired_grid {
        let n: usize = g.iter().product();
        if n != o.paired_ranks {
            return Err(format!("--paired-grid {g:?} has {n} boxes for --paired-ranks {}; allowed: a grid whose product is --paired-ranks", o.paired_ranks));
        }
    }
    o.case = case.ok_or("missing CASE file")?;
    Ok(o)
}

fn main() -> ExitCode {
    let o = match parse() {
        Ok(o) => o,
        Err(e) => {
            if !e.is_empty() {
                eprintln!("fluid_native: {e}");
            }
            eprintln!("usage: fluid_native CASE.toml --out DIR [--run NAME] [--resume CKPT] [--steps K] [--peer-timeout-s S] [--paired-ranks R [--paired-grid PxxPyxPz]]");
            return ExitCode::from(2);
        }
    };
    match run(&o) {
        Ok(s) => {
            println!(
                "fluid_native: {} steps to t = {:.6e} s in {:.2} s wall, cell_steps_per_s: {:.4e}, pressure iterations per step {:.2}, implicit viscous steps {} (CG iterations per component solve {:.1})",
                s.steps,
                s.t,
                s.wall_s,
                s.cell_steps_per_s,
                s.phases.pressure_iterations as f64 / s.phases.steps.max(1) as f64,
                s.phases.implicit_viscous_steps,
                s.phases.viscous_iterations as f64 / s.phases.viscous_solves.max(1) as f64
            );
            for line in s.phases.lines("stage", s.phases.steps) {
                println!("{line}");
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("fluid_native: error: {e}");
            ExitCode::FAILURE
        }
    }
}
