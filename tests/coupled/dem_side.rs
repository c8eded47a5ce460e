//! The DEM side of the coupling (`jetbed run SCENE --couple RUN`) against a fluid side that
//! imposes a known gas state: quiescent gas with the hydrostatic pressure gradient
//! grad p = rho_g g. A single bead must reach the terminal velocity of the drag law's own force
//! balance, V_p beta(u_t) u_t = V_p (rho_p - rho_g) |g| (the pressure force supplies the
//! buoyancy), solved here independently by bisection on Wen & Yu's published formula. The fluid
//! side of this test is the test harness, not a solver: it holds the gas still so that the
//! DEM side's interpolation, drag, subcycling and deposition are checked alone; the coupled
//! validations with a real gas solver are in tests/openfoam_*.rs and fluid/tests.
//!
//! A viscous, dense "gas" (rho_g = 1000 kg/m^3, mu_g = 1 Pa s) puts the bead in the Stokes
//! regime with a response time of 0.2 ms, so the terminal state is reached in a few thousand
//! DEM steps.

use crate::support::beads::CONTACT_TOML;
use crate::support::{D_P as D, G, RHO_P};
use coupling::{CouplingGrid, Incoming, Session, SessionConfig};

/// A liquid-like gas (kg/m^3, Pa s): the bead settles slowly enough to be resolved.
const RHO_G: f64 = 1000.0;
const MU_G: f64 = 1.0;

fn wen_yu_beta(eps: f64, slip: f64) -> f64 {
    crate::support::wen_yu_beta(RHO_G, MU_G, eps, slip)
}

fn terminal_velocity(eps: f64) -> f64 {
    let target = (RHO_P - RHO_G) * G;
    let (mut lo, mut hi) = (1e-9, 10.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if wen_yu_beta(eps, mid) * mid > target {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn single_bead_reaches_the_drag_law_terminal_velocity() {
    let run = format!("dem_side_{}", std::process::id());
    let dir = std::env::temp_dir().join(&run);
    std::fs::create_dir_all(&dir).unwrap();
    let (dx, cells) = (0.004, [4usize, 8, 4]);
    let scene = format!(
        r#"
name = "{run}"
[simulation]
duration = 1.0
gravity = [0.0, -{G}, 0.0]
{CONTACT_TOML}
[[insert]]
type = "particle"
position = [0.008, 0.024, 0.008]
diameter = {D}
density = {RHO_P}
[fluid]
density = {RHO_G}
viscosity = {MU_G}
superficial_velocity = 0.0
end_time = 0.003
dt = 1.0e-5
[fluid.grid]
origin = [0.0, 0.0, 0.0]
dx = {dx}
cells = {cells:?}
[fluid.geometry]
kind = "box"
side_walls = "slip"
[coupling]
drag = {{ WenYu = {{ sphericity = 1.0 }} }}
"#
    );
    let mut dem = crate::spawn_dem_side(&dir, &run, &scene);

    let grid = CouplingGrid::all_fluid([0.0; 3], dx, cells).unwrap();
    let n = grid.n_cells();
    let mut fluid = Session::connect_fluid(&SessionConfig::new(&run), &grid).unwrap();
    let dt_f = 1e-5;
    let steps = 300; // 3 ms = 15 response times
    let mut eps_at_bead = 1.0;
    for k in 0..steps {
        let mut loan = fluid.loan_step(k, k as f64 * dt_f, dt_f).unwrap();
        loan.append(&vec![0.0; 3 * n]).unwrap(); // u_g = 0
        let mut grad = vec![0.0; 3 * n];
        grad[n..2 * n].fill(-RHO_G * G); // dp/dy = -rho_g g (hydrostatic)
        loan.append(&grad).unwrap();
        fluid.send_step(loan, k).unwrap();
        match fluid.receive().unwrap() {
            Incoming::Step(m) => {
                let eps = &m.payload()[..n];
                eps_at_bead = eps.iter().copied().fold(1.0, f64::min);
            }
            Incoming::Shutdown { .. } => panic!("DEM side stopped early"),
        }
    }
    fluid.shutdown().unwrap();
    let status = dem.wait().unwrap();
    assert!(status.success());
    let sim = dem::checkpoint::load(&dir.join("dem/checkpoint.bin"))
        .unwrap()
        .sim;
    let v = -sim.particles.velocity[0][1];
    // the bead sees the interpolated voidage, between the minimum cell value and 1
    let (ut_lo, ut_hi) = (terminal_velocity(eps_at_bead), terminal_velocity(1.0));
    println!(
        "settling velocity {v:.6e} m/s, drag-law terminal velocity {ut_lo:.6e} .. {ut_hi:.6e}"
    );
    // 2% (the settling row's tolerance in docs/validation.md); the range covers the voidage the bead sees in its own cell
    assert!(
        v > ut_lo.min(ut_hi) * 0.98 && v < ut_lo.max(ut_hi) * 1.02,
        "{v}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
