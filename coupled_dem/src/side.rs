//! [`DemSide`]: the DEM side's answer to one fluid step, with no transport in it. Given the gas
//! fields of step k (u_g and grad p at t_k, with dt_f), it interpolates the gas to every
//! particle, sets each particle's drag (V_p beta_p toward u_g, integrated exactly by the DEM's
//! kicks) and pressure force (-V_p grad p), subcycles ceil(dt_f / dt_p) DEM steps and deposits
//! eps_g, beta and beta u_p for t_k + dt_f. The same code answers the shared-memory channel and
//! the in-process link ([`crate::run`]).

use anyhow::Result;
use coupling::{
    parcel_fluid_force, CouplingGrid, DemFields, DepositOptions, DepositionReport, Depositor,
    DragLaw, FluidFieldsView, FluidForceInput, GasAtParticle, Interpolator,
};
use dem::particles::LinearDrag;
use dem::Simulation;
use std::time::Instant;

/// What a DEM particle stands for: one bead, or a coarse-grained parcel of diameter alpha d_p
/// that stands for alpha^3 beads ([fidelity], docs/fidelity.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Parcel {
    /// The coarse-graining factor alpha (1: the particles are the beads).
    pub alpha: f64,
    /// Beads per particle, alpha^3.
    pub beads: f64,
}

impl Parcel {
    /// A particle that is one bead.
    pub const BEAD: Parcel = Parcel {
        alpha: 1.0,
        beads: 1.0,
    };
}

/// Gas properties the drag law needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gas {
    /// Density rho_g, kg/m^3.
    pub density: f64,
    /// Dynamic viscosity mu_g, Pa s.
    pub viscosity: f64,
}

/// What one fluid step did on the DEM side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome {
    /// DEM substeps taken.
    pub substeps: u64,
    /// Vertical force of the particles on all walls, averaged over the substeps, N: what the
    /// walls carry of the bed's weight (the fluidized bed's momentum balance).
    pub wall_force_y: f64,
    /// The deposition's redistributed volume and peak solid fraction.
    pub deposition: DepositionReport,
    /// Largest particle-particle overlap over the substeps, as a fraction of the smaller
    /// particle diameter of the pair (dimensionless; a parcel's own diameter in a
    /// coarse-grained run).
    pub max_pair_overlap: f64,
    /// Largest particle-wall overlap over the substeps, as a fraction of the particle's
    /// diameter (dimensionless).
    pub max_wall_overlap: f64,
    /// Wall time of the interpolation and the drag law, s.
    pub interp_s: f64,
    /// Wall time of the DEM substeps, s.
    pub dem_s: f64,
    /// Wall time of the deposition, s.
    pub deposit_s: f64,
}

/// Why a step failed.
#[derive(Debug, thiserror::Error)]
pub enum StepError {
    /// The fluid side announced a step length that is not a positive finite number (s).
    #[error("the fluid side announced dt_f = {0} s")]
    BadStepLength(f64),
    /// The DEM became unstable inside the subcycles (a state inside them is no resume point).
    #[error("DEM unstable: {0}")]
    Unstable(dem::DemError),
    /// Interpolation or deposition refused the state.
    #[error("{0}")]
    Coupling(#[from] coupling::CouplingError),
}

/// The DEM side's state between fluid steps.
pub struct DemSide {
    sim: Simulation,
    grid: CouplingGrid,
    depositor: Depositor,
    interp: Interpolator,
    opts: DepositOptions,
    fields: DemFields,
    gas_at: Vec<GasAtParticle>,
    beta: Vec<f64>,
    drag: DragLaw,
    gas: Gas,
    parcel: Parcel,
    dt_p_max: f64,
}

impl DemSide {
    /// The DEM side of `sim` on `grid` (with the fluid side's fractions), its particles each
    /// standing for `parcel`, subcycling with DEM steps of at most `dt_p_max` s; deposits the
    /// initial voidage so that the first interpolation sees the bed.
    ///
    /// # Errors
    /// When the initial deposition refuses the state.
    pub fn new(
        mut sim: Simulation,
        grid: CouplingGrid,
        coupling: &scene::CouplingSection,
        gas: Gas,
        parcel: Parcel,
        dt_p_max: f64,
    ) -> Result<Self> {
        let n = sim.particles.len();
        if sim.particles.external_force.is_none() {
            sim.particles.external_force = Some(vec![[0.0; 3]; n]);
        }
        if sim.particles.drag.is_none() {
            sim.particles.drag = Some(LinearDrag {
                coefficient: vec![0.0; n],
                target_velocity: vec![[0.0; 3]; n],
            });
        }
        let mut side = Self {
            depositor: Depositor::new(&grid),
            interp: Interpolator::new(coupling.kernel),
            opts: DepositOptions {
                kernel: coupling.kernel,
                max_solid_fraction: coupling.max_solid_fraction,
            },
            fields: DemFields::new(grid.n_cells()),
            gas_at: vec![GasAtParticle::default(); n],
            beta: vec![0.0; n],
            drag: coupling.drag,
            gas,
            parcel,
            dt_p_max,
            grid,
            sim,
        };
        side.deposit()?;
        Ok(side)
    }

    /// The particles.
    pub fn sim(&self) -> &Simulation {
        &self.sim
    }

    /// The deposited fields of the last step (or the initial voidage): what is sent back.
    pub fn fields(&self) -> &DemFields {
        &self.fields
    }

    /// Answers one fluid step: the gas `fields` of the step of length `dt_f` (s).
    ///
    /// # Errors
    /// [`StepError`]: a bad step length (nothing is changed), an unstable DEM (the particles
    /// are left as they were when it stopped), a refused interpolation or deposition.
    pub fn step(
        &mut self,
        fields: &FluidFieldsView<'_>,
        dt_f: f64,
    ) -> std::result::Result<StepOutcome, StepError> {
        if !(dt_f.is_finite() && dt_f > 0.0) {
            return Err(StepError::BadStepLength(dt_f));
        }
        let ti = Instant::now();
        let p = &self.sim.particles;
        self.interp.interpolate(
            &self.grid,
            fields,
            Some(self.fields.eps_g()),
            &p.position,
            &p.radius,
            &mut self.gas_at,
        )?;
        self.set_fluid_forces();
        let interp_s = ti.elapsed().as_secs_f64();
        let td = Instant::now();
        let sub = (dt_f / self.dt_p_max).ceil().max(1.0) as u64;
        self.sim.dt = dt_f / sub as f64;
        // beta follows the particles through neighbour-list reorderings inside the subcycles:
        // it is per particle for deposition, so it is carried by id.
        let ids_before = self.sim.particles.id.clone();
        let mut wall_force_y = 0.0;
        // largest overlap / radius over the substeps (a max-reduction of what each step's
        // contact pass measured)
        let (mut pair_ratio, mut wall_ratio) = (0.0f64, 0.0f64);
        for _ in 0..sub {
            let stepped = self.sim.step();
            let st = &self.sim.stats;
            wall_force_y += st.wall_force.iter().map(|f| f[1]).sum::<f64>() / sub as f64;
            pair_ratio = pair_ratio.max(st.max_pair_overlap_ratio);
            wall_ratio = wall_ratio.max(st.max_wall_overlap_ratio);
            stepped.map_err(StepError::Unstable)?;
        }
        if self.sim.particles.id != ids_before {
            self.beta = carry_by_id(&ids_before, &self.beta, &self.sim.particles.id);
        }
        let dem_s = td.elapsed().as_secs_f64();
        let tp = Instant::now();
        let deposition = self.deposit()?;
        Ok(StepOutcome {
            substeps: sub,
            wall_force_y,
            deposition,
            max_pair_overlap: 0.5 * pair_ratio,
            max_wall_overlap: 0.5 * wall_ratio,
            interp_s,
            dem_s,
            deposit_s: tp.elapsed().as_secs_f64(),
        })
    }

    /// Each particle's drag and pressure force from the gas at it (a parcel feels the drag of
    /// its alpha^3 beads, each at the real bead's Reynolds number): independent per particle,
    /// over rayon's pool (the same arithmetic per particle whatever the thread count, so the
    /// results are too).
    fn set_fluid_forces(&mut self) {
        use rayon::prelude::*;
        let p = &mut self.sim.particles;
        let (ext, drag) = (
            p.external_force.as_mut().expect("set in DemSide::new"),
            p.drag.as_mut().expect("set in DemSide::new"),
        );
        let (radius, velocity, gas_at) = (&p.radius, &p.velocity, &self.gas_at);
        let (gas, law, parcel) = (self.gas, &self.drag, self.parcel);
        self.beta
            .par_iter_mut()
            .zip(drag.coefficient.par_iter_mut())
            .zip(drag.target_velocity.par_iter_mut())
            .zip(ext.par_iter_mut())
            .enumerate()
            .for_each(|(i, (((b, c), target), e))| {
                let f = parcel_fluid_force(
                    &FluidForceInput {
                        d_p: 2.0 * radius[i] / parcel.alpha,
                        u_p: velocity[i],
                        u_g: gas_at[i].u_g,
                        grad_p: gas_at[i].grad_p,
                        eps_g: gas_at[i].eps_g,
                        rho_g: gas.density,
                        mu_g: gas.viscosity,
                    },
                    law,
                    parcel.beads,
                );
                *b = f.beta_p;
                *c = f.beta_vp;
                *target = gas_at[i].u_g;
                *e = f.pressure;
            });
    }

    fn deposit(&mut self) -> std::result::Result<DepositionReport, coupling::CouplingError> {
        let p = &self.sim.particles;
        self.depositor.deposit(
            &self.grid,
            &coupling::Particles {
                positions: &p.position,
                radii: &p.radius,
                velocities: &p.velocity,
                beta: &self.beta,
            },
            &self.opts,
            &mut self.fields,
        )
    }
}

/// `values[i]` belongs to the particle with id `before[i]`; returns them in the order of
/// `after` (the same ids, reordered by the neighbour search). A dense table indexed by id where
/// the ids are compact (insertion numbers them 1..N), a hash map otherwise.
fn carry_by_id(before: &[u32], values: &[f64], after: &[u32]) -> Vec<f64> {
    let max_id = before.iter().copied().max().unwrap_or(0) as usize;
    if max_id <= 4 * before.len() + 16 {
        let mut slot = vec![u32::MAX; max_id + 1];
        for (i, &id) in before.iter().enumerate() {
            slot[id as usize] = i as u32;
        }
        after
            .iter()
            .map(|&id| values[slot[id as usize] as usize])
            .collect()
    } else {
        let by_id: std::collections::HashMap<u32, f64> =
            before.iter().copied().zip(values.iter().copied()).collect();
        after.iter().map(|id| by_id[id]).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::carry_by_id;

    #[test]
    fn values_follow_their_particles_through_a_reordering() {
        let before = [3u32, 1, 2, 5, 4];
        let values = [30.0, 10.0, 20.0, 50.0, 40.0];
        let after = [1u32, 2, 3, 4, 5];
        assert_eq!(
            carry_by_id(&before, &values, &after),
            vec![10.0, 20.0, 30.0, 40.0, 50.0]
        );
        // sparse ids take the hash-map path
        let before = [7_000_000u32, 9, 1];
        let after = [1u32, 7_000_000, 9];
        assert_eq!(
            carry_by_id(&before, &[1.0, 2.0, 3.0], &after),
            vec![3.0, 1.0, 2.0]
        );
    }
}
