//! `fluid_jet [--cells-across N] [--reynolds R] [--t-start S] [--t-end S] [--length-d L]
//! [--half-width-d H] [--fit LO,HI] [--out DIR]`: the paper's jet into still gas (`fluid::free_jet`,
//! docs/jets.md) at N x N cells across the window; prints the grid, wall time, the comparison
//! with the turbulent round free jet (Panchapakesan & Lumley 1993; Hussein, Capp & George 1994)
//! and with Schlichting's laminar round jet, and writes the mean centreline and half-width to
//! `DIR/jet_NxN.csv`. The decay and spreading are fitted over x/D in `--fit` (default 0.4 to
//! 0.8 of the box). `--reynolds R` sets the jet velocity to R mu / (rho D) (the paper's jet is
//! Re = 50,700 at 197 m/s): a laminar jet (R of tens to hundreds) has an exact reference.

use fluid::free_jet::{
    compare, csv, mean_over, run_jet, JetOptions, Reference, HUSSEIN_CAPP_GEORGE,
    PANCHAPAKESAN_LUMLEY,
};
use std::process::ExitCode;

/// The range of the RMS common to the runs of scripts/jet_reference.sh: 0.9 of its shortest
/// (8 D) box, in x/D.
const COMMON_X_MAX_D: f64 = 7.2;

fn main() -> ExitCode {
    let v: Vec<String> = std::env::args().skip(1).collect();
    let mut o = JetOptions::default();
    let mut out = None;
    let mut fit = None;
    let mut i = 0;
    while i < v.len() {
        let arg = v.get(i + 1).map(String::as_str);
        let val = arg.and_then(|s| s.parse::<f64>().ok());
        match (v[i].as_str(), val, arg) {
            ("--cells-across", Some(x), _) if x >= 2.0 => o.cells_across = x as usize,
            ("--reynolds", Some(x), _) if x > 0.0 => {
                o.velocity = x * o.viscosity / (o.density * o.diameter())
            }
            ("--t-start", Some(x), _) if x >= 0.0 => o.t_start = x,
            ("--t-end", Some(x), _) if x > 0.0 => o.t_end = x,
            ("--length-d", Some(x), _) if x > 0.0 => o.length_d = x,
            ("--half-width-d", Some(x), _) if x > 0.0 => o.half_width_d = x,
            ("--out", _, Some(d)) => out = Some(d.to_string()),
            ("--fit", _, Some(r)) => match r.split_once(',').map(|(a, b)| (a.parse(), b.parse())) {
                Some((Ok(a), Ok(b))) if 0.0 <= a && a < b => fit = Some((a, b)),
                _ => {
                    eprintln!("fluid_jet: --fit {r}: want LO,HI in x/D with 0 <= LO < HI");
                    return ExitCode::from(2);
                }
            },
            (a, _, _) => {
                eprintln!("fluid_jet: bad argument {a} (--cells-across N (even, >= 2), --reynolds R > 0, --t-start S >= 0, --t-end S > 0 (s), --length-d L, --half-width-d H (diameters, > 0), --fit LO,HI (x/D), --out DIR)");
                return ExitCode::from(2);
            }
        }
        i += 2;
    }
    let r = match run_jet(&o) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("fluid_jet: {e}");
            return ExitCode::FAILURE;
        }
    };
    let n = o.cells_across;
    let [nx, ny, nz] = r.counts;
    println!(
        "jet {n}x{n}: D = {:.4e} m, dx = {:.4e} m, Re = {:.0}, cells {} ({nx} x {ny} x {nz}), threads {}",
        o.diameter(),
        o.dx(),
        o.reynolds(),
        nx * ny * nz,
        rayon::current_num_threads()
    );
    println!(
        "jet {n}x{n}: steps {}, t_end {:.3e} s, mean over [{:.3e}, {:.3e}] s, wall_s {:.1}",
        r.steps, o.t_end, o.t_start, o.t_end, r.wall_s
    );
    let x_max = 0.9 * o.length_d;
    let fit = fit.unwrap_or((0.4 * o.length_d, 0.8 * o.length_d));
    println!(
        "jet {n}x{n}: momentum flux over the fit range: rho u^2 {:.4}, pressure {:.4} of the window's rho U_j^2 W^2",
        mean_over(&r, &r.momentum_ratio, fit),
        mean_over(&r, &r.pressure_ratio, fit)
    );
    for (name, rf) in [
        ("panchapakesan_lumley", PANCHAPAKESAN_LUMLEY),
        ("hussein_capp_george", HUSSEIN_CAPP_GEORGE),
        ("schlichting_laminar", Reference::schlichting(&o)),
        (
            "schlichting_laminar_own_flux",
            Reference::schlichting_for_flux(&o, mean_over(&r, &r.momentum_ratio, fit)),
        ),
    ] {
        let c = compare(&r, &rf, fit, x_max);
        let common = compare(&r, &rf, fit, COMMON_X_MAX_D);
        println!(
            "jet {n}x{n} vs {name}: core_0.95 {:.2} D, B {:.2} (ref {:.2}), x0 {:.2} D (ref {:.2}), spreading {:.4} (ref {:.3}) [fit x/D {:.1}-{:.1}], rms {:.4} U_j [x/D <= {:.1}], rms {:.4} U_j [x/D <= {COMMON_X_MAX_D}], rms_halves {:.4} U_j",
            c.core_length, c.b, rf.b, c.x0_over_d, rf.x0_over_d, c.spreading, rf.spreading,
            fit.0, fit.1, c.rms, x_max, common.rms, c.rms_halves
        );
    }
    for xd in [1.0, 2.0, 4.0, 6.0, 8.0, 10.0, 12.0, 16.0] {
        if let Some(i) = r.x_over_d.iter().position(|&x| x >= xd) {
            println!(
                "jet {n}x{n} station x/D {:.2}: Uc/Uj {:.3}, r_half/D {:.3}, rho u^2 flux / window's {:.4}, pressure force / window's flux {:.4}",
                r.x_over_d[i], r.uc[i], r.half_width[i], r.momentum_ratio[i], r.pressure_ratio[i]
            );
        }
    }
    if let Some(d) = out {
        let path = std::path::Path::new(&d).join(format!("jet_{n}x{n}.csv"));
        if let Err(e) = std::fs::create_dir_all(&d).and_then(|_| std::fs::write(&path, csv(&r))) {
            eprintln!("fluid_jet: writing {}: {e}", path.display());
            return ExitCode::FAILURE;
        }
        println!("csv: {}", path.display());
    }
    ExitCode::SUCCESS
}
