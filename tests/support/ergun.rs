//! Validation 2: packed-bed pressure drop below U_mf against the Ergun equation,
//! coupled through `scripts/run_coupled.sh scenes/validation/ergun.toml --fluid native|openfoam`.
//! The bed is run with Gidaspow drag, whose dense branch (eps_g < 0.8) is Ergun (docs/design.md,
//! "Validation ladder"), so the reference is Ergun (1952) itself, written out below:
//!   -dp/dy = 150 (1 - eps)^2 mu U / (eps^3 d^2) + 1.75 (1 - eps) rho U^2 / (eps^3 d),
//! applied cell by cell to the bed's measured voidage (the eps_g the fluid side received from
//! the DEM side, read from its written fields at the end of each velocity step) in the two
//! network limits of tests/support/network.rs (layers in series, columns in parallel),
//! which bracket how the gas shares itself among the looser and denser cells of a row. Measured
//! value: inlet-plane minus outlet-plane pressure, less the gas column's own weight rho_g g H,
//! averaged over the last 0.02 s of each step; it must lie within the bracket widened by 5 %
//! (the tolerance), and the bracket must be narrower than +-5 % about its centre, which
//! is the results row's reference. Ergun at each row's mean voidage (the earlier reference, 4-5 %
//! above the measured dp on both fluid sides) is printed beside it.

use super::network::Bed;
use super::*;

const RHO_G: f64 = 1.2;
const MU_G: f64 = 1.8e-5;

/// Ergun pressure gradient (Pa/m) at voidage `eps` and superficial velocity `u` (m/s).
fn ergun_gradient(eps: f64, u: f64) -> f64 {
    let s = 1.0 - eps;
    150.0 * s * s * MU_G * u / (eps.powi(3) * D_P * D_P)
        + 1.75 * s * RHO_G * u * u / (eps.powi(3) * D_P)
}

/// Runs the check with fluid side `fluid`; panics if it fails.
pub fn check(fluid: Fluid) {
    let (run, wall) = run_scene("ergun", fluid);
    let dp = bed_pressure_drop(&run);
    let fields = field_files(&run, fluid);
    let at = |t: f64| field_at(&fields, t);
    let settled = layer_voidage(at(0.15));
    let dy = at(0.15).dx;
    let h = dy * settled.len() as f64;
    let n_p = 3000.0;
    let v_p = std::f64::consts::PI / 6.0 * D_P.powi(3);
    let area = 0.02 * 0.01;
    let mut failures = vec![];
    for (u, t0, t1) in [(0.15, 0.17, 0.19), (0.30, 0.21, 0.23), (0.45, 0.25, 0.27)] {
        let eps = layer_voidage(at(t1));
        let moved = eps
            .iter()
            .zip(&settled)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let row_mean: f64 = eps.iter().map(|&e| dy * ergun_gradient(e, u)).sum();
        let bed = Bed::new(at(t1), ergun_gradient);
        let (lo, hi) = (bed.dp_layers(u), bed.dp_columns(u));
        let reference = 0.5 * (lo + hi);
        let dilute: f64 = eps
            .iter()
            .filter(|&&e| e >= 0.8)
            .map(|&e| dy * ergun_gradient(e, u))
            .sum();
        let solid: f64 = eps.iter().map(|e| (1.0 - e) * dy * area).sum();
        // the bed's mean voidage over the rows that hold it (eps < 0.8)
        let rows: Vec<f64> = eps.iter().copied().filter(|&e| e < 0.8).collect();
        let mean_eps = rows.iter().sum::<f64>() / rows.len() as f64;
        let value = mean_between(&dp, t0, t1) - RHO_G * G * h;
        let rel = (value - reference) / reference;
        println!(
            "{}: U = {u} m/s: dp = {value:.3} Pa; Ergun cell network of the measured voidage: \
             layers in series {lo:.3} Pa, columns in parallel {hi:.3} Pa, centre {reference:.3} \
             Pa ({:+.2} %); Ergun at each row's mean voidage {row_mean:.3} Pa ({:+.2} %); rows \
             with eps >= 0.8 give {dilute:.3} Pa of it; mean voidage of the {} bed rows \
             {mean_eps:.4}; deposited solid volume / N V_p = {:.6}; largest change of a row's \
             voidage since t = 0.15 s {moved:.2e}",
            fluid.arg(),
            100.0 * rel,
            100.0 * (value - row_mean) / row_mean,
            rows.len(),
            solid / (n_p * v_p)
        );
        record(
            &format!("{}_ergun", fluid.case_prefix()),
            &format!("bed_pressure_drop_Pa_U{u}"),
            reference,
            value,
            wall,
        );
        if hi - lo > 0.1 * reference {
            failures.push(format!(
                "U = {u}: network bracket [{lo}, {hi}] Pa wider than +-5 %: the check could not fail"
            ));
        }
        if value < 0.95 * lo || value > 1.05 * hi {
            failures.push(format!(
                "U = {u}: {value} Pa outside the Ergun bracket [{lo}, {hi}] Pa widened by 5 %"
            ));
        }
    }
    println!("wall {wall:.1} s");
    assert!(failures.is_empty(), "{failures:?}");
}
