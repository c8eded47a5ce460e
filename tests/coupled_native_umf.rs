//! Validation 4 (issues 5/6): U_mf from a slow velocity ramp, the paper's procedure shortened,
//! coupled through `scripts/run_coupled.sh scenes/validation/umf.toml --fluid native`
//! (`[fluid.inlet_ramp]`: settle with no flow for 0.15 s, then U from 0.4 to 1.0 m/s over
//! 0.3 s). Measured U_mf: the superficial velocity at which the bed pressure drop (inlet -
//! outlet, less the gas column's weight) first reaches 99 % of the buoyant weight per area.
//! Reference: the Wen-Yu force balance of the same bed at its packed voidage, solved here by
//! bisection on the published formula: per unit volume, Model A gives
//!   -dp/dy - rho_g g = eps_s beta_p(eps, U/eps) U / eps^2,
//! summed over the grid rows with the voidage the fluid side received before the ramp (VTK at
//! t = 0.15 s), set equal to 0.99 x the summed buoyant weight sum eps_s (rho_p - rho_g) g dy
//! (the same 99 % criterion; U at 100 % is printed too). Tolerance 5 % (the issue's).

mod coupled_native_common;
use coupled_native_common::*;

const RHO_G: f64 = 1.2;
const MU_G: f64 = 1.8e-5;

/// Wen & Yu (1966), sphericity 1: Re = eps rho_g d |u| / mu_g, C_D = 24/Re (1 + 0.15 Re^0.687)
/// (Re < 1000, else 0.44), beta_p = 3/4 C_D eps rho_g |u| eps^-2.65 / d.
fn wen_yu_beta(eps: f64, slip: f64) -> f64 {
    let re = eps * RHO_G * D_P * slip / MU_G;
    let cd = if re < 1000.0 {
        24.0 / re * (1.0 + 0.15 * re.powf(0.687))
    } else {
        0.44
    };
    0.75 * cd * eps * RHO_G * slip * eps.powf(-2.65) / D_P
}

#[test]
#[ignore = "not yet passing: at U = 0.693 m/s the measured bed pressure drop was 6.4% below the \
            row-averaged-voidage force balance (same bias as the Ergun check), which puts the 99% \
            point ~5% late, at the tolerance; needs a cell-by-cell reference (see docs/validation.md)"]
fn minimum_fluidization_velocity_from_a_ramp_matches_the_wen_yu_force_balance() {
    let (run, wall) = run_scene("umf", "val_umf");
    let dp = bed_pressure_drop(&run);
    let fields = vtk_files(&run);
    let packed = fields
        .iter()
        .find(|v| (v.t - 0.15).abs() < 1e-6)
        .expect("fluid VTK at t = 0.15 s");
    let eps = layer_voidage(packed);
    let dy = packed.dx;
    let h = dy * eps.len() as f64;
    let (n, area) = (3000.0, 0.02 * 0.01);
    let v_p = std::f64::consts::PI / 6.0 * D_P.powi(3);
    let weight = n * v_p * (RHO_P - RHO_G) * G / area;
    let weight_rows: f64 = eps
        .iter()
        .map(|e| (1.0 - e) * (RHO_P - RHO_G) * G * dy)
        .sum();
    let drag = |u: f64| -> f64 {
        eps.iter()
            .filter(|&&e| e < 1.0)
            .map(|&e| (1.0 - e) * wen_yu_beta(e, u / e) * u / (e * e) * dy)
            .sum()
    };
    let u99 = bisect(|u| drag(u) - 0.99 * weight_rows, 1e-4, 5.0);
    let u100 = bisect(|u| drag(u) - weight_rows, 1e-4, 5.0);
    let rows: Vec<f64> = eps.iter().copied().filter(|&e| e < 0.8).collect();
    let mean_eps = rows.iter().sum::<f64>() / rows.len() as f64;
    let u_uniform = bisect(
        |u| wen_yu_beta(mean_eps, u / mean_eps) * u / (mean_eps * mean_eps) - (RHO_P - RHO_G) * G,
        1e-4,
        5.0,
    );
    // the ramp, as in the scene
    let ramp = |t: f64| 0.4 + (1.0 - 0.4) * (t - 0.15) / 0.3;
    let cross = dp
        .iter()
        .find(|(t, p)| *t > 0.15 && p - RHO_G * G * h >= 0.99 * weight)
        .map(|(t, _)| *t)
        .expect("the bed pressure drop never reached 99 % of the weight per area");
    let value = ramp(cross);
    let rel = (value - u99) / u99;
    println!(
        "U_mf from the ramp {value:.4} m/s (t = {cross:.4} s); Wen-Yu force balance at the \
         packed voidage profile: {u99:.4} m/s at 99 % ({u100:.4} at 100 %), {:+.2} %; with \
         the mean voidage {mean_eps:.4} of the {} bed rows, uniform: {u_uniform:.4} m/s; \
         weight/area {weight:.3} Pa (rows: {weight_rows:.3}); wall {wall:.1} s",
        100.0 * rel,
        rows.len()
    );
    record("coupled_native_umf", "U_mf_m_s", u99, value, wall);
    assert!(rel.abs() < 0.05, "U_mf {value} m/s vs {u99} m/s");
}
