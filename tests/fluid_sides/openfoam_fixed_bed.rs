//! jetbedFoam (openfoam_case/solver/jetbedFoam) on a fixed, uniform particle bed: the pressure
//! drop of uniform gas flow through it against the analytic momentum balance.
//!
//! Model A momentum (docs/design.md, "Gas"), per unit volume:
//!   d(eps rho u)/dt + div(eps rho u u) = -eps grad p + div(eps tau) + eps rho g + beta (u_p - u).
//! Column with slip side walls, eps = eps_g and beta uniform and fixed, particles at rest
//! (u_p = 0), inflow of superficial velocity U_s along +y. Continuity d(eps)/dt + div(eps u) = 0
//! with eps constant gives a uniform interstitial velocity u = U_s / eps; then the time
//! derivative, convection and viscous terms vanish, and the y component reads
//!   0 = -eps dp/dy - eps rho |g| - beta U_s / eps
//!   =>  dp/dy = -(beta U_s / eps^2 + rho |g|),   p(0) - p(H) = (beta U_s / eps^2 + rho |g|) H.
//! The scene (scenes/fluid_only/fixed_bed_column.toml): eps = 0.4, beta = 5000 kg/m^3/s,
//! U_s = 0.5 m/s, rho = 1.2 kg/m^3, g = 9.81 m/s^2, H = 50 x 2 mm = 0.1 m: 1563.68 Pa.
//!
//! The pressure is linear, which Gauss-linear gradients and the fixed-flux inlet reproduce
//! exactly, so the only error left is the linear solvers' (GAMG to 1e-8 absolute on p, final
//! corrector relTol 0): tolerance 1e-5 relative.
//!
//! Also: the d(eps_g)/dt term of continuity (draining_bed_outflow_matches_continuity).
//!
//! Run: `CARGO_TARGET_DIR=target/openfoam-helper cargo test --release --test fluid_sides openfoam_fixed_bed::`.

use crate::support::{foam, record, root};
use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

/// Last row's last column of an OpenFOAM function-object .dat file (time, area, value).
fn last_value(path: &PathBuf) -> f64 {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let line = text
        .lines()
        .rfind(|l| !l.starts_with('#') && !l.trim().is_empty())
        .expect("no rows");
    line.split_whitespace()
        .last()
        .unwrap()
        .parse()
        .expect("number")
}

#[test]
fn fixed_bed_pressure_drop_matches_momentum_balance_serial() {
    fixed_bed(1);
}

/// Same case on 2 MPI ranks (decomposed along y, so the pressure drop crosses the processor
/// boundary).
#[test]
fn fixed_bed_pressure_drop_matches_momentum_balance_np2() {
    fixed_bed(2);
}

fn fixed_bed(np: usize) {
    foam::run_command(
        &mut Command::new(root().join("scripts/setup_openfoam.sh")),
        "setup_openfoam.sh",
    );
    let case = root().join(format!("target/openfoam/cases/test_fixed_bed_np{np}"));
    let scene = root().join("scenes/fluid_only/fixed_bed_column.toml");
    foam::generate_and_mesh(&root(), &scene, &case, np);
    let t0 = Instant::now();
    foam::decompose(&root(), &case, np);
    foam::run_jetbedfoam(&root(), &case, np);
    let wall_s = t0.elapsed().as_secs_f64();

    let (eps, beta, us, rho, g, h) = (0.4_f64, 5000.0_f64, 0.5_f64, 1.2_f64, 9.81_f64, 0.1_f64);
    let reference = (beta * us / (eps * eps) + rho * g) * h;
    let p_in = last_value(&case.join("postProcessing/inletPressure/0/surfaceFieldValue.dat"));
    let p_out = last_value(&case.join("postProcessing/outletPressure/0/surfaceFieldValue.dat"));
    let dp = p_in - p_out;
    let rel = (dp - reference) / reference;
    println!("fixed bed (np {np}): dp = {dp:.6} Pa, analytic {reference:.6} Pa, rel. error {rel:+.2e}, solver {wall_s:.1} s");

    record(
        &format!("openfoam_fixed_bed_column_np{np}"),
        "pressure_drop_pa",
        reference,
        dp,
        wall_s,
    );
    assert!(
        rel.abs() < 1e-5,
        "fixed-bed pressure drop {dp} Pa vs analytic {reference} Pa (rel {rel:+.2e})"
    );
}

/// The d(eps_g)/dt term of continuity. scenes/fluid_only/draining_bed_column.toml prescribes
/// eps_g(t) = 0.4 - 1 /s * t everywhere (exchange `uniformRate`), same column otherwise.
/// Integrating d(eps)/dt + div(eps u) = 0 over the column (volume A H, slip side walls):
///   Q_out - Q_in = -(d eps/dt) A H,   Q_in = U_s A
/// so Q_out = 0.5 * 1e-4 + 1 * 1e-4 * 0.1 = 6e-5 m^3/s. The finite-volume balance is exact
/// per step (the same Euler difference enters the pressure equation), so only the linear
/// solvers' tolerance is left: 1e-6 relative.
#[test]
fn draining_bed_outflow_matches_continuity() {
    foam::run_command(
        &mut Command::new(root().join("scripts/setup_openfoam.sh")),
        "setup_openfoam.sh",
    );
    let case = root().join("target/openfoam/cases/test_draining_bed");
    let scene = root().join("scenes/fluid_only/draining_bed_column.toml");
    foam::generate_and_mesh(&root(), &scene, &case, 1);
    let t0 = Instant::now();
    foam::run_jetbedfoam(&root(), &case, 1);
    let wall_s = t0.elapsed().as_secs_f64();
    let (us, area, height, rate) = (0.5_f64, 1e-4_f64, 0.1_f64, -1.0_f64);
    let reference = us * area - rate * area * height;
    let q_out = last_value(&case.join("postProcessing/outletFlow/0/surfaceFieldValue.dat"));
    let q_in = -last_value(&case.join("postProcessing/inletFlow/0/surfaceFieldValue.dat"));
    let rel = (q_out - reference) / reference;
    println!(
        "draining bed: Q_in {q_in:.9e}, Q_out {q_out:.9e} m^3/s, expected {reference:.9e}, rel. error {rel:+.2e}, solver {wall_s:.1} s"
    );
    record(
        "openfoam_draining_bed_column",
        "outlet_flow_m3_s",
        reference,
        q_out,
        wall_s,
    );
    assert!(
        ((q_in - us * area) / (us * area)).abs() < 1e-9,
        "inlet flow {q_in} != U_s A"
    );
    assert!(
        rel.abs() < 1e-6,
        "outlet flow {q_out} vs continuity {reference} (rel {rel:+.2e})"
    );
}
