//! `jet_figure OUT.png DIR/jet_2x2.csv [DIR/jet_4x4.csv ...]`: the free-jet figure of
//! docs/jets.md from `fluid_jet`'s CSVs (columns `x_over_d, uc_over_uj, ...,
//! ref_panchapakesan_lumley, ref_hussein_capp_george[, momentum_ratio, pressure_ratio]`); the reference curves are taken from
//! the CSV reaching furthest downstream.

use metrics::jet_figure::{draw_jet, JetCurve};
use std::path::Path;
use std::process::ExitCode;

/// Columns (x/D, U_c/U_j, P&L, HCG) of one CSV.
fn read(path: &str) -> Result<Vec<[f64; 4]>, String> {
    let t = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    t.lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').filter_map(|s| s.parse().ok()).collect();
            if v.len() == 7 || v.len() == 9 {
                Ok([v[0], v[1], v[5], v[6]])
            } else {
                Err(format!(
                    "{path}: a row without the 9 numbers of fluid_jet's CSV (7 before the momentum columns): {l}"
                ))
            }
        })
        .collect()
}

fn main() -> ExitCode {
    let a: Vec<String> = std::env::args().skip(1).collect();
    if a.len() < 2 {
        eprintln!("usage: jet_figure OUT.png JET_CSV...");
        return ExitCode::from(2);
    }
    let mut runs = vec![];
    let mut longest: Vec<[f64; 4]> = vec![];
    for p in &a[1..] {
        let rows = match read(p) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("jet_figure: {e}");
                return ExitCode::FAILURE;
            }
        };
        let stem = Path::new(p).file_stem().map_or(String::new(), |s| {
            s.to_string_lossy()
                .trim_start_matches("jet_")
                .replace('x', " x ")
        });
        runs.push(JetCurve {
            label: format!("native, {stem} cells across"),
            points: rows.iter().map(|r| (r[0], r[1])).collect(),
        });
        let reach = |r: &[[f64; 4]]| r.last().map_or(0.0, |v| v[0]);
        if reach(&rows) > reach(&longest) {
            longest = rows;
        }
    }
    let refs = [
        ("Panchapakesan & Lumley 1993: B = 6.06, x0 = 0", 2),
        ("Hussein, Capp & George 1994: B = 5.8, x0 = 4 D", 3),
    ]
    .map(|(label, col)| JetCurve {
        label: label.to_string(),
        points: longest.iter().map(|r| (r[0], r[col])).collect(),
    });
    match draw_jet(Path::new(&a[0]), &runs, &refs) {
        Ok(()) => {
            println!("figure: {}", a[0]);
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("jet_figure: {e}");
            ExitCode::FAILURE
        }
    }
}
