//! Validation 3 (issues 5/6): fluidized bed above U_mf, coupled through
//! `scripts/run_coupled.sh scenes/validation/fluidized.toml --fluid native`. A fluidized bed
//! carries its buoyant weight: dp = N V_p (rho_p - rho_g) g / A. Measured: inlet-plane minus
//! outlet-plane pressure less the gas column's own weight rho_g g H, time-averaged over
//! t = 0.15-0.5 s (after the poured bed has expanded). Tolerance 3 % (the issue's): wall
//! friction on the DEM side (mu = 0.2173) and the bubbling's fluctuations are what can move it.

mod coupled_common;
use coupled_common::*;

const RHO_G: f64 = 1.2;

#[test]
fn fluidized_bed_pressure_drop_equals_buoyant_weight_per_area() {
    let (run, wall) = run_scene("fluidized", Fluid::Native);
    let dp = bed_pressure_drop(&run);
    let (n, area, h) = (2000.0, 0.02 * 0.01, 0.1);
    let v_p = std::f64::consts::PI / 6.0 * D_P.powi(3);
    let reference = n * v_p * (RHO_P - RHO_G) * G / area;
    let value = mean_between(&dp, 0.15, 0.5) - RHO_G * G * h;
    // fluctuation and the means of the two halves of the window (is it stationary?)
    let (a, b) = (
        mean_between(&dp, 0.15, 0.325) - RHO_G * G * h,
        mean_between(&dp, 0.325, 0.5) - RHO_G * G * h,
    );
    let rel = (value - reference) / reference;
    println!(
        "time-averaged dp {value:.3} Pa (halves {a:.3}, {b:.3}), buoyant weight / area \
         {reference:.3} Pa, {:+.2} %; wall {wall:.1} s",
        100.0 * rel
    );
    record(
        "coupled_native_fluidized",
        "bed_pressure_drop_Pa",
        reference,
        value,
        wall,
    );
    assert!(rel.abs() < 0.03, "{value} Pa vs {reference} Pa");
}
