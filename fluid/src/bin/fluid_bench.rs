//! `fluid_bench --cells N [--steps K] [--warmup W] [--dt DT] [--advection tvd|koren|minmod|upwind]`:
//! single-phase jet into the semicircular bed, the native solver alone; prints
//! `cell_steps_per_s: X`, the figures behind it (see `fluid::bench`) and the time per stage of
//! the step (`stage NAME: MS ms/step SHARE %`, [`fluid::step`]). The comparison with
//! OpenFOAM on the same grid is `jetbed bench fluid`.

use fluid::bench::{bench_fluid, BenchOptions};
use fluid::solver::{Advection, Limiter};
use std::process::ExitCode;

fn main() -> ExitCode {
    let v: Vec<String> = std::env::args().skip(1).collect();
    let mut o = BenchOptions {
        cells: 1_000_000,
        warmup: 3,
        steps: 10,
        dt: None,
        advection: Advection::default(),
        own_courant: None,
    };
    let mut i = 0;
    while i < v.len() {
        let arg = v.get(i + 1).map(String::as_str);
        let val = arg.and_then(|s| s.parse::<f64>().ok());
        match (v[i].as_str(), val, arg) {
            ("--cells", Some(x), _) if x >= 1000.0 => o.cells = x as usize,
            ("--steps", Some(x), _) if x >= 1.0 => o.steps = x as usize,
            ("--warmup", Some(x), _) if x >= 0.0 => o.warmup = x as usize,
            ("--dt", Some(x), _) if x > 0.0 => o.dt = Some(x),
            ("--advection", _, Some("tvd" | "van_leer")) => o.advection = Advection::default(),
            ("--advection", _, Some("koren")) => o.advection = Advection::Tvd(Limiter::Koren),
            ("--advection", _, Some("minmod")) => o.advection = Advection::Tvd(Limiter::Minmod),
            ("--advection", _, Some("upwind")) => o.advection = Advection::Upwind,
            (a, _, _) => {
                eprintln!("fluid_bench: bad argument {a} (--cells N >= 1000, --steps K >= 1, --warmup W >= 0, --dt DT > 0 (s), --advection tvd|van_leer|koren|minmod|upwind)");
                return ExitCode::from(2);
            }
        }
        i += 2;
    }
    match bench_fluid(&o) {
        Ok(b) => {
            println!("scene: single-phase jet into the semicircular bed (EB jets 197 m/s, U = 0.5405 m/s), advection {:?}", o.advection);
            println!(
                "cells: {} ({} x {} x {}; fluid {}), dx: {:.4e} m, threads: {}",
                b.cells,
                b.counts[0],
                b.counts[1],
                b.counts[2],
                b.fluid_cells,
                b.dx,
                rayon::current_num_threads()
            );
            println!(
                "steps: {} timed after {} warm-up (+1), dt: {:.4e} s (stable step at the end / dt = {:.2}), wall_s: {:.3}, pressure_iterations: {:.1}",
                b.steps, b.warmup, b.dt, b.stability_margin, b.wall_s, b.pressure_iterations
            );
            println!("cell_steps_per_s: {:.4e}", b.cell_steps_per_s);
            println!("fluid_cell_steps_per_s: {:.4e}", b.fluid_cell_steps_per_s);
            for line in b.stages.lines("stage", b.steps as u64) {
                println!("{line}");
            }
            println!(
                "tap_pressure_pa: {:.6e} at t = {:.4e} s",
                b.tap_pressure, b.t_end
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("fluid_bench: error: {e}");
            ExitCode::FAILURE
        }
    }
}
