//! `fluid_profile --cells N [--steps K] [--warmup W] [--tolerance T] [--dump FILE]`: the `fluid` benchmark's
//! case (single-phase jet into the semicircular bed, `fluid::bench::jet_case`, default fixed dt,
//! TVD van Leer) run natively, printing the wall time per phase of the timed steps
//! ([`fluid::profile::PhaseTimes`]), the tap pressure and the left-jet centreline u_x after the
//! last step. `--tolerance` sets the pressure solve's relative residual tolerance (default
//! the case's, 1e-9). `--dump FILE` writes u_x, u_y, u_z and p of the final state as little-endian f64
//! (cell order, 4 n values), for comparing two builds field by field (`--compare FILE`
//! prints the largest differences against such a file). With `FLUID_PROFILE_CPU` set in the
//! environment the phases are timed by the process's CPU time instead of the wall clock.

use fluid::bench::{centreline_points, default_dt, jet_case, probe};
use fluid::case::CaseSolver;
use fluid::monitors::Monitors;
use fluid::solver::GasOnly;
use std::process::ExitCode;
use std::time::Instant;

fn main() -> ExitCode {
    let v: Vec<String> = std::env::args().skip(1).collect();
    let (mut cells, mut steps, mut warmup) = (175_616usize, 20usize, 3usize);
    let (mut dump, mut compare, mut tol) = (None, None, None);
    let mut i = 0;
    while i < v.len() {
        let arg = v.get(i + 1).cloned();
        let num = arg.as_deref().and_then(|s| s.parse::<f64>().ok());
        match (v[i].as_str(), num) {
            ("--cells", Some(x)) if x >= 1000.0 => cells = x as usize,
            ("--steps", Some(x)) if x >= 1.0 => steps = x as usize,
            ("--warmup", Some(x)) if x >= 0.0 => warmup = x as usize,
            ("--tolerance", Some(x)) if x > 0.0 && x <= 1e-2 => tol = Some(x),
            ("--dump", _) if arg.is_some() => dump = arg,
            ("--compare", _) if arg.is_some() => compare = arg,
            (a, _) => {
                eprintln!("fluid_profile: bad argument {a} (--cells N, --steps K, --warmup W, --tolerance T, --dump FILE, --compare FILE)");
                return ExitCode::from(2);
            }
        }
        i += 2;
    }
    let case = jet_case(cells);
    let mut s = match case.build() {
        Ok(s) => s,
        Err(e) => {
            eprintln!("fluid_profile: {e}");
            return ExitCode::FAILURE;
        }
    };
    if let Some(t) = tol {
        s.params.pressure_tolerance = t;
    }
    let dt = default_dt(&s);
    let n = s.geom.n_cells();
    let gas = GasOnly::new(n);
    let pf = gas.fields();
    let run = |s: &mut fluid::Solver, k: usize| -> fluid::Result<()> {
        for _ in 0..k {
            s.step(dt, &pf)?;
        }
        Ok(())
    };
    if let Err(e) = run(&mut s, warmup) {
        eprintln!("fluid_profile: {e}");
        return ExitCode::FAILURE;
    }
    s.phase_times = fluid::profile::PhaseTimes {
        cpu_clock: std::env::var_os("FLUID_PROFILE_CPU").is_some(),
        ..Default::default()
    };
    let c0 = fluid::bench::process_cpu_s();
    let t0 = Instant::now();
    if let Err(e) = run(&mut s, steps) {
        eprintln!("fluid_profile: {e}");
        return ExitCode::FAILURE;
    }
    let wall = t0.elapsed().as_secs_f64();
    let cpu = fluid::bench::process_cpu_s() - c0;
    let pt = s.phase_times;
    if let Err(e) = run(&mut s, 1) {
        eprintln!("fluid_profile: {e}");
        return ExitCode::FAILURE;
    }
    println!(
        "cells: {n} ({:?}), threads: {}, dt: {dt:.4e} s, steps: {steps} timed after {warmup} (+1)",
        s.geom.counts,
        rayon::current_num_threads()
    );
    println!(
        "wall_s: {wall:.3}, cpu_s: {cpu:.2}, cell_steps_per_s: {:.4e}, pressure_iterations: {:.2}",
        n as f64 * steps as f64 / wall,
        pt.pressure_iterations as f64 / steps as f64
    );
    for line in pt.lines("phase", steps as u64) {
        println!("{line}");
    }
    let tap_y = case.tap_elevation();
    println!(
        "tap_pressure_pa: {:.12e}",
        Monitors::new(&s, tap_y).tap_pressure(&s)
    );
    let ux: Vec<String> = centreline_points(&case, &s, 16)
        .into_iter()
        .map(|p| format!("{:.9e}", probe(&s, p).u[0]))
        .collect();
    println!("centreline_ux: {}", ux.join(" "));
    let fields = [&s.state.u[0], &s.state.u[1], &s.state.u[2], &s.state.p];
    if let Some(f) = dump {
        let mut b = Vec::with_capacity(4 * n * 8);
        for fv in fields {
            for x in fv.iter() {
                b.extend_from_slice(&x.to_le_bytes());
            }
        }
        if let Err(e) = std::fs::write(&f, b) {
            eprintln!("fluid_profile: writing {f}: {e}");
            return ExitCode::FAILURE;
        }
    }
    if let Some(f) = compare {
        let Ok(b) = std::fs::read(&f) else {
            eprintln!("fluid_profile: cannot read {f}");
            return ExitCode::FAILURE;
        };
        if b.len() != 4 * n * 8 {
            eprintln!("fluid_profile: {f} has the wrong length");
            return ExitCode::FAILURE;
        }
        for (q, (name, fv)) in ["u_x", "u_y", "u_z", "p"].iter().zip(fields).enumerate() {
            let (mut dmax, mut vmax) = (0.0f64, 0.0f64);
            for (c, x) in fv.iter().enumerate() {
                let o = 8 * (q * n + c);
                let r = f64::from_le_bytes(b[o..o + 8].try_into().unwrap());
                dmax = dmax.max((x - r).abs());
                vmax = vmax.max(r.abs());
            }
            println!("compare {name}: max |diff| {dmax:.3e}, max |ref| {vmax:.3e}");
        }
    }
    ExitCode::SUCCESS
}
