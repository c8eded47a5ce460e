//! Validation 1: a single bead settling in a quiescent gas column, coupled through
//! `scripts/run_coupled.sh scenes/validation/settling.toml --fluid native|openfoam`. The bead must reach
//! the terminal velocity of the drag law's own force balance, beta_p(u_t) u_t =
//! (rho_p - rho_g) g (Model A: the pressure force -V_p grad p of the hydrostatic gas supplies
//! the buoyancy), solved here by bisection on Wen & Yu's published formula (written out below,
//! not taken from the coupling crate). Tolerance 2 % (the issue's).
//!
//! The scene uses a viscous dense "gas" (rho_g = 1000 kg/m^3, mu_g = 1 Pa s): Stokes regime,
//! response time 0.22 ms, 4 ms simulated. Gas back-reaction: the bead's drag reaction is
//! deposited into 5 cm cells; the test reads the gas velocity field at the end and requires it
//! below 0.5 % of u_t, so the slip velocity and the settling velocity are the same to that
//! accuracy (the bead's lab-frame velocity is compared).

use super::*;

const RHO_G: f64 = 1000.0;
const MU_G: f64 = 1.0;

/// The Wen-Yu terminal velocity (m/s) of the bead in the scene's gas at voidage `eps`.
pub fn terminal_velocity(eps: f64) -> f64 {
    bisect(
        |u| wen_yu_beta(RHO_G, MU_G, eps, u) * u - (RHO_P - RHO_G) * G,
        1e-9,
        10.0,
    )
}

/// Runs the check with fluid side `fluid`; panics if it fails.
pub fn check(fluid: Fluid) {
    let (run, wall) = run_scene("settling", fluid);
    let sim = dem::checkpoint::load(&run.join("dem/checkpoint.bin"))
        .unwrap()
        .sim;
    assert_eq!(sim.particles.len(), 1);
    let v = -sim.particles.velocity[0][1];
    let fields = field_files(&run, fluid);
    let last = fields.last().expect("written fluid fields");
    assert!(
        approx::abs_diff_eq!(last.t, 0.004, epsilon = 1e-9),
        "final VTK at t = {}",
        last.t
    );
    let u_gas_max = last
        .u
        .iter()
        .map(|u| (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt())
        .fold(0.0, f64::max);
    // the voidage the bead sees lies between its cell's (bead volume in one 5 cm cell) and 1
    let v_p = std::f64::consts::PI / 6.0 * D_P.powi(3);
    let eps_min = 1.0 - v_p / 0.05f64.powi(3);
    let (ut_lo, ut_1) = (terminal_velocity(eps_min), terminal_velocity(1.0));
    let re = RHO_G * D_P * ut_1 / MU_G;
    let stokes = (RHO_P - RHO_G) * G * D_P * D_P / (18.0 * MU_G);
    println!(
        "settling velocity {v:.6e} m/s; Wen-Yu terminal velocity {ut_1:.6e} m/s (eps = 1), \
         {ut_lo:.6e} (eps = {eps_min:.8}); Re = {re:.2e}; Stokes {stokes:.6e}; \
         max gas speed {u_gas_max:.3e} m/s ({:.3} % of u_t); wall {wall:.1} s",
        100.0 * u_gas_max / ut_1
    );
    record(
        &format!("{}_settling", fluid.case_prefix()),
        "terminal_velocity_m_s",
        ut_1,
        v,
        wall,
    );
    assert!(
        u_gas_max < 0.005 * ut_1,
        "the bead's back-reaction moves the gas at {u_gas_max} m/s, not negligible against u_t = {ut_1}"
    );
    // 2 % (the settling row's tolerance in docs/validation.md), around the range of voidage the bead can see
    assert!(
        v > 0.98 * ut_lo.min(ut_1) && v < 1.02 * ut_lo.max(ut_1),
        "settling velocity {v} m/s against the drag law's {ut_1} m/s ({:+.2} %)",
        100.0 * (v - ut_1) / ut_1
    );
}
