//! Initial gas velocity fields of a scene other than rest: `[fluid.taylor_green]`, the
//! Taylor-Green vortex array in the x-z plane, a verification field with an exact solution of
//! the Navier-Stokes equations (the same key is read by the OpenFOAM side's generator, so both
//! sides start from the same field).
//!
//! With `k = 2 pi / wavelength`, `A` the amplitude and `(x0, z0)` the grid origin:
//!   u_x =  A sin(k (x - x0)) cos(k (z - z0)),
//!   u_z = -A cos(k (x - x0)) sin(k (z - z0)),
//!   u_y = the superficial inflow velocity (uniform),
//! which decays as `exp(-2 nu k^2 t)` with the pressure
//! `p = (rho A^2 / 4) (cos 2k(x - x0) + cos 2k(z - z0)) exp(-4 nu k^2 t)` (Taylor & Green 1937).
//! Box columns only, whose x and z lengths are whole multiples of `wavelength / 2`: the side walls
//! then lie on the vortex cells' edges, where the normal velocity and the shear stress vanish
//! (with `side_walls = "slip"` the field satisfies every wall condition exactly).

use crate::geometry::face_index;
use crate::solver::Solver;
pub use scene::fluid::TaylorGreenCase;

/// Sets the solver's cell and face velocities to the Taylor-Green field `tg` (u_y = `u_y`,
/// m/s), covered cells left at rest; the face field is the analytic normal component at the
/// face centres, which is discretely divergence-free on the uniform grid.
pub fn apply_taylor_green(tg: &TaylorGreenCase, s: &mut Solver, u_y: f64) {
    let g = &s.geom;
    let [nx, ny, nz] = g.counts;
    let dx = g.dx;
    let centre = |i: usize| (i as f64 + 0.5) * dx;
    let node = |i: usize| i as f64 * dx;
    let mut u = std::mem::take(&mut s.state.u);
    let mut uf = std::mem::take(&mut s.state.uf);
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let c = i + nx * (j + ny * k);
                if g.kappa[c] == 0.0 {
                    continue;
                }
                let (ux, uz) = tg.velocity_xz(centre(i), centre(k));
                u[0][c] = ux;
                u[1][c] = u_y;
                u[2][c] = uz;
            }
        }
    }
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..=nx {
                uf[0][face_index(g.counts, 0, i, j, k)] = tg.velocity_xz(node(i), centre(k)).0;
            }
        }
        for j in 0..=ny {
            for i in 0..nx {
                uf[1][face_index(g.counts, 1, i, j, k)] = u_y;
            }
        }
    }
    for k in 0..=nz {
        for j in 0..ny {
            for i in 0..nx {
                uf[2][face_index(g.counts, 2, i, j, k)] = tg.velocity_xz(centre(i), node(k)).1;
            }
        }
    }
    s.state.u = u;
    s.state.uf = uf;
}

#[cfg(test)]
mod tests {
    use crate::case::{CaseSolver, FluidCase};

    fn scene(cells: [usize; 3], dx: f64, extra: &str) -> String {
        format!(
            "[fluid]\nsuperficial_velocity = 0.0\nend_time = 1.0\ndt = 1e-3\n\
             [fluid.grid]\norigin = [0.0, 0.0, 0.0]\ndx = {dx}\ncells = [{}, {}, {}]\n\
             [fluid.geometry]\nkind = \"box\"\nside_walls = \"slip\"\n{extra}",
            cells[0], cells[1], cells[2]
        )
    }

    /// The face field is divergence-free cell by cell (the sine differences telescope exactly)
    /// and the normal velocity on the side walls is zero.
    #[test]
    fn the_face_field_is_discretely_divergence_free() {
        let text = scene(
            [8, 4, 12],
            0.01,
            "[fluid.taylor_green]\namplitude = 2.0\nwavelength = 0.08\n",
        );
        let s = FluidCase::from_str(&text).unwrap().build().unwrap();
        let [nx, ny, nz] = s.geom.counts;
        let f = |a: usize, i: usize, j: usize, k: usize| {
            s.state.uf[a][crate::geometry::face_index(s.geom.counts, a, i, j, k)]
        };
        let mut worst = 0.0_f64;
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let div = (f(0, i + 1, j, k) - f(0, i, j, k))
                        + (f(1, i, j + 1, k) - f(1, i, j, k))
                        + (f(2, i, j, k + 1) - f(2, i, j, k));
                    worst = worst.max(div.abs());
                }
            }
        }
        // the face values are up to 2 m/s: rounding of sin/cos products only
        assert!(worst < 1e-13, "largest face-flux sum {worst} m/s");
        for k in 0..nz {
            for j in 0..ny {
                assert!(f(0, 0, j, k).abs() < 1e-14 && f(0, nx, j, k).abs() < 1e-14);
            }
        }
        // a cell centre value: u_x = A sin(k x) cos(k z) at (0.005, 0.005)
        let k = 2.0 * std::f64::consts::PI / 0.08;
        let want = 2.0 * (k * 0.005).sin() * (k * 0.005).cos();
        assert!(approx::abs_diff_eq!(s.state.u[0][0], want, epsilon = 1e-14));
    }

    #[test]
    fn a_wavelength_that_does_not_fit_the_box_is_an_error_naming_the_key() {
        let text = scene(
            [8, 4, 8],
            0.01,
            "[fluid.taylor_green]\namplitude = 1.0\nwavelength = 0.07\n",
        );
        let m = FluidCase::from_str(&text).unwrap_err().to_string();
        assert!(m.contains("fluid.taylor_green.wavelength"), "{m}");
        assert!(m.contains("x length"), "{m}");
        let text = scene(
            [8, 4, 8],
            0.01,
            "[fluid.taylor_green]\namplitude = -1.0\nwavelength = 0.08\n",
        );
        let m = FluidCase::from_str(&text).unwrap_err().to_string();
        assert!(m.contains("fluid.taylor_green.amplitude"), "{m}");
        let text = scene([8, 4, 8], 0.01, "[fluid.taylor_green]\namplitude = 1.0\n");
        assert!(
            FluidCase::from_str(&text).is_err(),
            "wavelength is required"
        );
    }
}
