//! `fluid_jet [--cells-across N] [--t-start S] [--t-end S] [--length-d L] [--half-width-d H]
//! [--out DIR]`: the paper's jet into still gas (`fluid::free_jet`, docs/jets.md) at N x N
//! cells across the window; prints the grid, wall time, the comparison with the turbulent
//! round free jet (Panchapakesan & Lumley 1993; Hussein, Capp & George 1994) and writes the
//! mean centreline and half-width to `DIR/jet_NxN.csv`.

use fluid::free_jet::{
    compare, csv, run_jet, JetOptions, HUSSEIN_CAPP_GEORGE, PANCHAPAKESAN_LUMLEY,
};
use std::process::ExitCode;

/// The range of the RMS common to the runs of scripts/jet_reference.sh: 0.9 of its shortest
/// (8 D) box, in x/D.
const COMMON_X_MAX_D: f64 = 7.2;

fn main() -> ExitCode {
    let v: Vec<String> = std::env::args().skip(1).collect();
    let mut o = JetOptions::default();
    let mut out = None;
    let mut i = 0;
    while i < v.len() {
        let arg = v.get(i + 1).map(String::as_str);
        let val = arg.and_then(|s| s.parse::<f64>().ok());
        match (v[i].as_str(), val, arg) {
            ("--cells-across", Some(x), _) if x >= 2.0 => o.cells_across = x as usize,
            ("--t-start", Some(x), _) if x >= 0.0 => o.t_start = x,
            ("--t-end", Some(x), _) if x > 0.0 => o.t_end = x,
            ("--length-d", Some(x), _) if x > 0.0 => o.length_d = x,
            ("--half-width-d", Some(x), _) if x > 0.0 => o.half_width_d = x,
            ("--out", _, Some(d)) => out = Some(d.to_string()),
            (a, _, _) => {
                eprintln!("fluid_jet: bad argument {a} (--cells-across N (even, >= 2), --t-start S >= 0, --t-end S > 0 (s), --length-d L, --half-width-d H (diameters, > 0), --out DIR)");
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
    let fit = (0.4 * o.length_d, 0.8 * o.length_d);
    for (name, rf) in [
        ("panchapakesan_lumley", PANCHAPAKESAN_LUMLEY),
        ("hussein_capp_george", HUSSEIN_CAPP_GEORGE),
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
                "jet {n}x{n} station x/D {:.2}: Uc/Uj {:.3}, r_half/D {:.3}",
                r.x_over_d[i], r.uc[i], r.half_width[i]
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
