//! Validation 4: U_mf from a slow velocity ramp, the paper's procedure shortened,
//! coupled through `scripts/run_coupled.sh scenes/validation/umf.toml --fluid native|openfoam`
//! (`[fluid.inlet_ramp]`: settle with no flow for 0.15 s, then U from 0.4 to 1.0 m/s over
//! 0.3 s). Measured U_mf: the superficial velocity at which the bed pressure drop (inlet -
//! outlet, less the gas column's weight) first reaches 99 % of the buoyant weight per area.
//!
//! Reference: the Wen-Yu force balance of this bed, cell by cell. Per unit volume, Model A gives
//!   -dp/dy - rho_g g = eps_s beta_p(eps, u/eps) u / eps^2   (u: local superficial velocity)
//! with the voidage eps of every grid cell that the fluid side received before the ramp
//! (fields written at t = 0.15 s). How the gas shares itself among the cells of a row is what
//! a uniform-voidage formula cannot say (a row-averaged voidage put the measured dp 6.4 % low,
//! as the bed's looser wall cells carry more gas), so the reference is the pair of network
//! limits of the same cells (tests/support/network.rs: columns in parallel, highest dp,
//! lowest U_mf; layers in series, lowest dp, highest U_mf), which bracket any flow the grid can
//! carry, solved by nested bisection on the published formula. The measured U_mf must lie
//! within the bracket widened by 5 % (the tolerance) on each side, and the
//! bracket itself must be narrower than +-5 % about its centre (so the check can fail); the
//! results row reports the error against the bracket's centre.

use super::network::{invert, Bed};
use super::*;

const RHO_G: f64 = 1.2;
const MU_G: f64 = 1.8e-5;
/// Start and end of the ramp (s) and its velocities (m/s), as in the scene.
const RAMP: (f64, f64, f64, f64) = (0.15, 0.45, 0.4, 1.0);

/// Drag per unit bed volume (Pa/m) at local superficial velocity `u` (m/s) through voidage `eps`.
fn drag_gradient(eps: f64, u: f64) -> f64 {
    if eps >= 1.0 - 1e-12 || u <= 0.0 {
        return 0.0;
    }
    (1.0 - eps) * wen_yu_beta(RHO_G, MU_G, eps, u / eps) * u / (eps * eps)
}

/// Runs the check with fluid side `fluid`; panics if it fails.
pub fn check(fluid: Fluid) {
    check_scene("umf", fluid);
}

/// Runs the check on `scenes/validation/SCENE.toml` (the column of umf.toml, possibly
/// coarse-grained: its bead count is its parcels times the beads each stands for) with fluid
/// side `fluid`; panics if it fails; returns the measured U_mf and the bracket (m/s).
pub fn check_scene(scene: &str, fluid: Fluid) -> (f64, f64, f64) {
    let whole = scene::Scene::from_file(&root().join(format!("scenes/validation/{scene}.toml")))
        .expect("validation scene");
    let parcels = match &whole.dem().expect("DEM sections").insert[0] {
        dem::insert::InsertSpec::Random { count, .. } => *count as f64,
        other => panic!("{scene}: a random insert block, not {other:?}"),
    };
    let beads = parcels * whole.beads_per_parcel();
    let (run, wall) = run_scene(scene, fluid);
    let dp = bed_pressure_drop(&run);
    let fields = field_files(&run, fluid);
    let packed = field_at(&fields, RAMP.0);
    let bed = Bed::new(packed, drag_gradient);
    let h = bed.dy * bed.columns[0].len() as f64;
    let (n, area) = (beads, 0.02 * 0.01);
    let v_p = std::f64::consts::PI / 6.0 * D_P.powi(3);
    let weight = n * v_p * (RHO_P - RHO_G) * G / area;
    let cell_solid: f64 =
        bed.columns.iter().flatten().map(|e| 1.0 - e).sum::<f64>() * bed.dy.powi(3) / (n * v_p);
    let u_columns = invert(|u| bed.dp_columns(u), 0.99 * weight, 5.0);
    let u_layers = invert(|u| bed.dp_layers(u), 0.99 * weight, 5.0);
    let centre = 0.5 * (u_columns + u_layers);
    let half = 0.5 * (u_layers - u_columns);
    let (t0, t1, u0, u1) = RAMP;
    let ramp = |t: f64| u0 + (u1 - u0) * (t - t0) / (t1 - t0);
    let cross = dp
        .iter()
        .find(|(t, p)| *t > t0 && p - RHO_G * G * h >= 0.99 * weight)
        .map(|(t, _)| *t)
        .expect("the bed pressure drop never reached 99 % of the weight per area");
    let value = ramp(cross);
    println!(
        "{}: U_mf from the ramp {value:.4} m/s (t = {cross:.4} s); Wen-Yu cell network of the \
         packed bed at 99 % of the weight: columns in parallel {u_columns:.4} m/s, layers in \
         series {u_layers:.4} m/s (centre {centre:.4}, +-{:.2} %); measured vs centre {:+.2} %; \
         weight/area {weight:.3} Pa; deposited solid / N V_p = {cell_solid:.6}; wall {wall:.1} s",
        fluid.arg(),
        100.0 * half / centre,
        100.0 * (value - centre) / centre
    );
    record(
        &format!("{}_{scene}", fluid.case_prefix()),
        "U_mf_m_s",
        centre,
        value,
        wall,
    );
    assert!(
        half < 0.05 * centre,
        "the network bracket [{u_columns}, {u_layers}] m/s is wider than +-5 %: the check \
         could not fail"
    );
    assert!(
        value > 0.95 * u_columns && value < 1.05 * u_layers,
        "U_mf {value} m/s outside [{u_columns}, {u_layers}] m/s widened by 5 %"
    );
    (value, u_columns, u_layers)
}
