//! Fluidized-bed plateau with the OpenFOAM fluid side: scenes/fluidized_column.toml (3,000
//! beads d = 1.231 mm, rho_p = 2615 kg/m^3, in a 25 x 100 x 12.5 mm column, U = 0.8 m/s, above
//! U_mf) run by scripts/run_coupled.sh --fluid openfoam under another run name.
//!
//! Reference (independent of both codes): above U_mf the bed is carried by the gas, so the
//! vertical momentum balance of gas + particles over the column gives the pressure drop
//! between the inlet and outlet planes
//!     dp = N m (1 - rho_g / rho_p) |g| / A  +  rho_g |g| H
//! (buoyant weight of the particles per area, plus the gas's own hydrostatic head over the
//! column height H: 1.18 Pa here, 0.5 % of the total). Measured: inlet-plane minus
//! outlet-plane area average of p (Pa) from fluid/monitors/*.csv, time-averaged over the second
//! half of the run (0.05-0.1 s). Tolerance 3 % (issue 5).
//!
//! Run: `CARGO_TARGET_DIR=target/openfoam-helper cargo test --release --test openfoam_coupled_fluidized`
//! (one coupled run, 3-4 min on 2 idle cores).

use std::fs::OpenOptions;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn series(path: &Path, col: &str) -> Vec<(f64, f64)> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let it = header
        .iter()
        .position(|h| *h == "Time")
        .expect("Time column");
    let ic = header
        .iter()
        .position(|h| *h == col)
        .unwrap_or_else(|| panic!("{col} column in {header:?}"));
    lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            (v[it].parse().unwrap(), v[ic].parse().unwrap())
        })
        .collect()
}

#[test]
fn fluidized_bed_pressure_drop_equals_buoyant_weight() {
    let name = "of_fluidized_column";
    let text = std::fs::read_to_string(root().join("scenes/fluidized_column.toml")).unwrap();
    assert!(text.contains("name = \"fluidized_column\""));
    let dir = root().join("target/openfoam-helper/scenes");
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join(format!("{name}.toml"));
    std::fs::write(
        &scene,
        text.replace("name = \"fluidized_column\"", &format!("name = \"{name}\"")),
    )
    .unwrap();

    let t0 = Instant::now();
    let out = Command::new(root().join("scripts/run_coupled.sh"))
        .arg(&scene)
        .args(["--fluid", "openfoam", "--force"])
        .current_dir(root())
        .output()
        .expect("starting run_coupled.sh");
    let wall = t0.elapsed().as_secs_f64();
    let so = String::from_utf8_lossy(&out.stdout);
    println!("{so}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "coupled run failed");

    // Reference from the scene's own numbers (read here, not from the codes).
    let v: toml::Value = toml::from_str(&std::fs::read_to_string(&scene).unwrap()).unwrap();
    let ins = &v["insert"].as_array().unwrap()[0];
    let n = ins["count"].as_integer().unwrap() as f64;
    let d = ins["diameter"].as_float().unwrap();
    let rho_p = ins["density"].as_float().unwrap();
    let rho_g = v["fluid"]["density"].as_float().unwrap();
    let cells = v["fluid"]["grid"]["cells"].as_array().unwrap();
    let dx = v["fluid"]["grid"]["dx"].as_float().unwrap();
    let (lx, ly, lz) = (
        cells[0].as_integer().unwrap() as f64 * dx,
        cells[1].as_integer().unwrap() as f64 * dx,
        cells[2].as_integer().unwrap() as f64 * dx,
    );
    let g = 9.81;
    let m = rho_p * std::f64::consts::PI / 6.0 * d.powi(3);
    let reference = n * m * (1.0 - rho_g / rho_p) * g / (lx * lz) + rho_g * g * ly;

    let mon = root().join("target/runs").join(name).join("fluid/monitors");
    let pin = series(&mon.join("inletPressure.csv"), "areaAverage(p)");
    let pout: std::collections::HashMap<u64, f64> =
        series(&mon.join("outletPressure.csv"), "areaAverage(p)")
            .into_iter()
            .map(|(t, p)| ((t * 1e9).round() as u64, p))
            .collect();
    let t_end = pin.last().unwrap().0;
    assert!(
        (t_end - 0.1).abs() < 1e-9,
        "run ended at t = {t_end}, expected 0.1 s"
    );
    let dps: Vec<f64> = pin
        .iter()
        .filter(|(t, _)| *t >= 0.5 * t_end)
        .map(|(t, p)| p - pout[&((t * 1e9).round() as u64)])
        .collect();
    let mean = dps.iter().sum::<f64>() / dps.len() as f64;
    let rel = (mean - reference) / reference;
    println!(
        "fluidized bed (OpenFOAM side): dp = {mean:.3} Pa over {} samples, reference {reference:.3} Pa, rel. error {rel:+.4}, wall {wall:.1} s",
        dps.len()
    );
    let path = root().join("target/validation/results.csv");
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    let new = !path.exists();
    let mut f = OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .unwrap();
    if new {
        writeln!(f, "case,quantity,reference,value,rel_error,wall_s").unwrap();
    }
    writeln!(f, "openfoam_coupled_fluidized_column,bed_pressure_drop_Pa,{reference:.4},{mean:.4},{rel:.5},{wall:.1}").unwrap();
    assert!(
        rel.abs() < 0.03,
        "bed pressure drop {mean:.3} Pa vs {reference:.3} Pa: {rel:+.4} (tolerance 3 %)"
    );
}
