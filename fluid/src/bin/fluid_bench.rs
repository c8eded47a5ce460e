//! `fluid_bench --cells N [--steps K] [--warmup W]`: single-phase jet into the semicircular bed,
//! prints `cell_steps_per_s: X` and the figures behind it (see `fluid::bench`).

use std::process::ExitCode;

fn main() -> ExitCode {
    let v: Vec<String> = std::env::args().skip(1).collect();
    let (mut cells, mut steps, mut warmup) = (1_000_000usize, 10usize, 3usize);
    let mut i = 0;
    while i < v.len() {
        let val = v.get(i + 1).and_then(|s| s.parse::<f64>().ok());
        match (v[i].as_str(), val) {
            ("--cells", Some(x)) if x >= 1000.0 => cells = x as usize,
            ("--steps", Some(x)) if x >= 1.0 => steps = x as usize,
            ("--warmup", Some(x)) if x >= 0.0 => warmup = x as usize,
            (a, _) => {
                eprintln!("fluid_bench: bad argument {a} (--cells N >= 1000, --steps K >= 1, --warmup W >= 0)");
                return ExitCode::from(2);
            }
        }
        i += 2;
    }
    match fluid::bench::bench_fluid(cells, warmup, steps) {
        Ok(b) => {
            println!("scene: single-phase jet into the semicircular bed (EB jets 197 m/s, U = 0.5405 m/s)");
            println!(
                "cells: {} (fluid {}), dx: {:.4e} m, threads: {}",
                b.cells,
                b.fluid_cells,
                b.dx,
                rayon::current_num_threads()
            );
            println!("steps: {} timed after {warmup} warm-up, wall_s: {:.3}, mean dt: {:.3e} s, pressure_iterations: {:.1}", b.steps, b.wall_s, b.dt, b.pressure_iterations);
            println!("cell_steps_per_s: {:.4e}", b.cell_steps_per_s);
            println!("openfoam_cell_steps_per_s: not measured (the OpenFOAM comparison on the same grid is a later step)");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("fluid_bench: error: {e}");
            ExitCode::FAILURE
        }
    }
}
