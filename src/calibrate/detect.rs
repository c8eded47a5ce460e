//! A calibration run's U_mf: the run's inlet-plane pressure drop against the scene's ramp of U,
//! crossing 99 % of the beads' weight per bed area (metrics::ramp_umf).
//!
//! The pressure drop is the inlet plane's mean pressure minus the outlet plane's, less the
//! weight of the gas column between them (rho_g |g| H, H the grid's height: a fluidized bed
//! then reads exactly its buoyant weight per area). The weight is the paper's N_p m g / A_bed
//! with the gas's buoyancy taken off, N_p m (1 - rho_g / rho_p) |g| / A_bed
//! (metrics::bed_weight; the two differ by rho_g / rho_p = 5e-4 for these beads), the beads
//! from the run's final DEM state and A_bed from the inlet monitor's area (the bed-area
//! monitor: the fluid cross-section of the inlet plane, cut cells included).

use anyhow::{bail, Context, Result};
use std::path::Path;

use crate::report::monitors::inlet_minus_outlet;

/// The fraction of the weight per area at which the bed counts as fluidized (the paper's 99 %).
pub const FLUIDIZED_FRACTION: f64 = 0.99;

/// The scene's velocity ramp: the last segment of `[fluid.inlet_ramp]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ramp {
    /// Start of the ramp (s).
    pub t_start: f64,
    /// U at its start (m/s).
    pub u_start: f64,
    /// dU/dt (m/s^2).
    pub rate: f64,
}

impl Ramp {
    /// The ramp of `gas`.
    ///
    /// # Errors
    /// No `[fluid.inlet_ramp]`, or a last segment that does not rise.
    pub fn of(gas: &scene::FluidCase) -> Result<Ramp> {
        let Some(r) = &gas.inlet_ramp else {
            bail!("fluid.inlet_ramp is absent: a calibration scene ramps U in its last segment");
        };
        let n = r.times.len();
        if n < 2 || r.velocities[n - 1] <= r.velocities[n - 2] {
            bail!(
                "fluid.inlet_ramp's last segment ({:?} s, {:?} m/s) does not rise: a calibration scene ramps U up in its last segment",
                &r.times[n.saturating_sub(2)..],
                &r.velocities[n.saturating_sub(2)..]
            );
        }
        Ok(Ramp {
            t_start: r.times[n - 2],
            u_start: r.velocities[n - 2],
            rate: (r.velocities[n - 1] - r.velocities[n - 2]) / (r.times[n - 1] - r.times[n - 2]),
        })
    }
}

/// Where a run crossed its threshold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossing {
    /// U_mf (m/s).
    pub u_mf: f64,
    /// Time of the crossing (s).
    pub t: f64,
    /// The threshold, 99 % of the buoyant weight per area (Pa).
    pub threshold: f64,
}

/// U_mf of the finished run in `run_dir` of scene `scene_path` on `ramp`.
///
/// # Errors
/// Missing or malformed monitors or DEM state; a record that never crosses or starts crossed.
pub fn umf_of_run(run_dir: &Path, scene_path: &Path, ramp: &Ramp) -> Result<Crossing> {
    let gas = scene::FluidCase::from_file(scene_path)?;
    let (series, area) = inlet_minus_outlet(&run_dir.join("fluid/monitors"))?;
    let g = gas.gravity_magnitude();
    let column = gas.density * g * gas.grid.dx * gas.grid.cells[1] as f64;
    let ramp_table = gas.inlet_ramp.as_ref().context("fluid.inlet_ramp")?;
    let t: Vec<f64> = series.iter().map(|s| s.0).collect();
    let u: Vec<f64> = t
        .iter()
        .map(|&x| ramp_table.velocity(x, gas.superficial_velocity))
        .collect();
    let dp: Vec<f64> = series.iter().map(|s| s.1 - column).collect();
    let cp_path = run_dir.join("dem/checkpoint.bin");
    let cp = dem::checkpoint::load(&cp_path)
        .with_context(|| format!("the DEM side's final state {}", cp_path.display()))?;
    let parts = &cp.sim.particles;
    let beads = parts.mass.iter().zip(&parts.radius).map(|(m, r)| {
        let volume = 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
        (*m, m / volume)
    });
    let weight = metrics::bed_weight::buoyant_weight_per_area(beads, gas.density, g, area);
    let threshold = FLUIDIZED_FRACTION * weight;
    let c = metrics::ramp_umf::umf_from_ramp(&t, &u, &dp, ramp.t_start, threshold)?;
    Ok(Crossing {
        u_mf: c.u_mf,
        t: c.t,
        threshold,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gas(ramp: &str) -> scene::FluidCase {
        scene::FluidCase::from_str(&format!(
            "[fluid]\nsuperficial_velocity = 0.0\nend_time = 1.0\ndt = 1e-3\n{ramp}\
             [fluid.grid]\norigin = [0.0, 0.0, 0.0]\ndx = 0.01\ncells = [2, 2, 2]\n\
             [fluid.geometry]\nkind = \"box\"\n"
        ))
        .unwrap()
    }

    #[test]
    fn the_ramp_is_the_last_rising_segment() {
        let g = gas(
            "[fluid.inlet_ramp]\ntimes = [0.0, 0.1, 0.2, 0.5]\nvelocities = [0.7, 0.0, 0.3, 0.6]\n",
        );
        let r = Ramp::of(&g).unwrap();
        assert_eq!((r.t_start, r.u_start), (0.2, 0.3));
        // (0.6 - 0.3) / (0.5 - 0.2) = 1 m/s^2, to round-off
        assert!(
            approx::abs_diff_eq!(r.rate, 1.0, epsilon = 1e-12),
            "{}",
            r.rate
        );
        let e = Ramp::of(&gas("")).unwrap_err().to_string();
        assert!(e.contains("fluid.inlet_ramp is absent"), "{e}");
        let g = gas("[fluid.inlet_ramp]\ntimes = [0.0, 0.5]\nvelocities = [0.7, 0.0]\n");
        let e = Ramp::of(&g).unwrap_err().to_string();
        assert!(e.contains("does not rise"), "{e}");
    }
}
