//! [`DemSide`]: the DEM side's answer to one fluid step, with no transport in it. Given the gas
//! fields of step k (u_g and grad p at t_k, with dt_f), it interpolates the gas to every
//! particle, sets each particle's drag (V_p beta_p toward u_g, integrated exactly by the DEM's
//! kicks) and pressure force (-V_p grad p), subcycles ceil(dt_f / dt_p) DEM steps and deposits
//! eps_g, beta and beta u_p for t_k + dt_f. The same code answers the shared-memory channel and
//! the in-process link ([`crate::run`]).

use anyhow::Result;
use coupling::kernel::Stencil;
use coupling::{
    parcel_fluid_force, CouplingGrid, DemFields, DepositOptions, DepositionReport, Depositor,
    DragLaw, DragWeights, FluidFieldsView, FluidForceInput, GasAtParticle, GasSampler,
    Interpolator, SAMPLE_CHUNK,
};
use dem::particles::LinearDrag;
use dem::Simulation;
use std::sync::Arc;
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
    /// Vertical momentum of all particles at the end of the step, kg m/s (sum of m v_y; a
    /// parcel's mass is its beads'): its change over a window is the bed's inertia term in the
    /// momentum balance.
    pub momentum_y: f64,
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

/// What every DEM side (one process, or ranks) exchanges with, the grid aside: the kernels
/// with their scratch, and the drag law with its inputs (the same on every rank).
pub struct Exchange {
    /// Deposition and its scratch.
    pub depositor: Depositor,
    /// Interpolation of the gas to the particles.
    pub interp: Interpolator,
    /// Deposition kernel and solid-fraction limit.
    pub opts: DepositOptions,
    /// The drag law.
    pub drag: DragLaw,
    /// Gas properties.
    pub gas: Gas,
    /// What each particle stands for.
    pub parcel: Parcel,
    /// Largest DEM substep, s.
    pub dt_p_max: f64,
}

impl Exchange {
    /// The exchange of the scene's `coupling` section, for particles standing for `parcel`
    /// in gas `gas`, subcycling with DEM steps of at most `dt_p_max` s.
    pub fn new(coupling: &scene::CouplingSection, gas: Gas, parcel: Parcel, dt_p_max: f64) -> Self {
        Self {
            depositor: Depositor::default(),
            interp: Interpolator::new(coupling.kernel),
            opts: DepositOptions {
                kernel: coupling.kernel,
                max_solid_fraction: coupling.max_solid_fraction,
            },
            drag: coupling.drag,
            gas,
            parcel,
            dt_p_max,
        }
    }
}

/// What a one-process DEM side exchanges with: the coupling grid and the [`Exchange`].
pub struct Coupler {
    /// The coupling grid (with the fluid side's fractions), shared with the session.
    pub grid: Arc<CouplingGrid>,
    /// The kernels, the drag law and their inputs.
    pub x: Exchange,
}

impl Coupler {
    /// The coupler on `grid` with the scene's `coupling` section, for particles standing for
    /// `parcel` in gas `gas`, subcycling with DEM steps of at most `dt_p_max` s.
    pub fn new(
        grid: impl Into<Arc<CouplingGrid>>,
        coupling: &scene::CouplingSection,
        gas: Gas,
        parcel: Parcel,
        dt_p_max: f64,
    ) -> Self {
        Self {
            grid: grid.into(),
            x: Exchange::new(coupling, gas, parcel, dt_p_max),
        }
    }
}

/// The DEM side's state between fluid steps.
pub struct DemSide {
    sim: Simulation,
    c: Coupler,
    /// The gas volume fraction of the last deposition, per cell (what the next interpolation
    /// corrects the gas fields with); the other deposited fields are written straight into
    /// the message that sends them ([`DemSide::deposit_into`]).
    eps_g: Vec<f64>,
}

/// A fluid step's DEM substeps, done: what they measured, waiting for the deposition.
#[derive(Debug, Clone, Copy)]
pub struct Advanced {
    tally: SubstepTally,
    /// Wall time of the interpolation and the drag law, s.
    pub interp_s: f64,
    /// Wall time of the DEM substeps, s.
    pub dem_s: f64,
}

impl Advanced {
    /// The step's outcome with its `deposition`, which took `deposit_s` s.
    pub fn outcome(&self, deposition: DepositionReport, deposit_s: f64) -> StepOutcome {
        self.tally
            .outcome(deposition, self.interp_s, self.dem_s, deposit_s)
    }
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
        grid: impl Into<Arc<CouplingGrid>>,
        coupling: &scene::CouplingSection,
        gas: Gas,
        parcel: Parcel,
        dt_p_max: f64,
    ) -> Result<Self> {
        allocate_fluid_forces(&mut sim.particles);
        let mut side = Self {
            eps_g: Vec::new(),
            c: Coupler::new(grid, coupling, gas, parcel, dt_p_max),
            sim,
        };
        // The initial voidage, through a block of its own that is freed at once.
        let mut first = DemFields::new(side.c.grid.n_cells());
        side.deposit_into(first.as_mut_slice())?;
        Ok(side)
    }

    /// The particles.
    pub fn sim(&self) -> &Simulation {
        &self.sim
    }

    /// The gas volume fraction of the last deposition (or the initial one), per cell.
    pub fn eps_g(&self) -> &[f64] {
        &self.eps_g
    }

    /// Answers one fluid step up to its deposition: the gas `fields` of the step of length
    /// `dt_f` (s) interpolated to the particles, their fluid forces set and the DEM substeps
    /// run. [`DemSide::deposit_into`] then writes what is sent back.
    ///
    /// # Errors
    /// [`StepError`]: a bad step length (nothing is changed), an unstable DEM (the particles
    /// are left as they were when it stopped), a refused interpolation.
    pub fn step(
        &mut self,
        fields: &FluidFieldsView<'_>,
        dt_f: f64,
    ) -> std::result::Result<Advanced, StepError> {
        if !(dt_f.is_finite() && dt_f > 0.0) {
            return Err(StepError::BadStepLength(dt_f));
        }
        let ti = Instant::now();
        let gas_field = self
            .c
            .x
            .interp
            .sampler(&self.c.grid, fields, Some(&self.eps_g))?;
        set_fluid_forces(
            &mut self.sim.particles,
            &gas_field,
            self.c.x.gas,
            &self.c.x.drag,
            self.c.x.parcel,
        )?;
        let interp_s = ti.elapsed().as_secs_f64();
        let td = Instant::now();
        let sub = substeps(dt_f, self.c.x.dt_p_max);
        self.sim.dt = dt_f / sub as f64;
        let mut tally = SubstepTally::new(sub);
        for _ in 0..sub {
            let stepped = self.sim.step();
            tally.add(&self.sim.stats);
            stepped.map_err(StepError::Unstable)?;
        }
        tally.set_momentum_y(self.sim.momentum()[1]);
        Ok(Advanced {
            tally,
            interp_s,
            dem_s: td.elapsed().as_secs_f64(),
        })
    }

    /// Deposits the particles into `out` (the `5 n` values of the DEM fields in protocol
    /// layout, typically the loaned message that sends them) and keeps its gas volume fraction
    /// for the next interpolation.
    ///
    /// # Errors
    /// The deposition's (a state it refuses; `out` is then partly written).
    pub fn deposit_into(&mut self, out: &mut [f64]) -> coupling::Result<DepositionReport> {
        let p = &self.sim.particles;
        let report = self.c.x.depositor.deposit_into(
            &self.c.grid,
            &coupling::Particles {
                positions: &p.position,
                radii: &p.radius,
                velocities: &p.velocity,
                // the drag coefficient V_p beta_p moves with the particles through the
                // neighbour search's reorderings: no beta_p array to carry by id
                beta: DragWeights::Coefficient(
                    &p.drag
                        .as_ref()
                        .expect("allocated by allocate_fluid_forces")
                        .coefficient,
                ),
            },
            &self.c.x.opts,
            out,
        )?;
        let n = self.c.grid.n_cells();
        self.eps_g.clear();
        self.eps_g.extend_from_slice(&out[..n]);
        Ok(report)
    }
}

/// DEM substeps of one fluid step of `dt_f` s with DEM steps of at most `dt_p_max` s:
/// ceil(dt_f / dt_p_max), at least 1.
pub fn substeps(dt_f: f64, dt_p_max: f64) -> u64 {
    (dt_f / dt_p_max).ceil().max(1.0) as u64
}

/// Gives `p` a zeroed per-particle linear drag where it has none (the fluid forces
/// [`set_fluid_forces`] writes: the pressure force is folded into the drag's target velocity, so
/// no external-force array is kept, and one that a state of an older build carries, its last
/// pressure force, is dropped rather than applied again at every step).
pub fn allocate_fluid_forces(p: &mut dem::particles::Particles) {
    p.external_force = None;
    let n = p.len();
    if p.drag.is_none() {
        p.drag = Some(LinearDrag {
            coefficient: vec![0.0; n],
            target_velocity: vec![[0.0; 3]; n],
        });
    }
}

/// Sets each particle's drag and pressure force from the gas that `gas_field` samples at it (a
/// parcel feels the drag of its alpha^3 beads, each at the real bead's Reynolds number): the
/// gas is interpolated and used chunk by chunk, over rayon's pool, so no per-particle array of
/// it is kept (the same arithmetic per particle whatever the thread count, so the results are
/// too). `p` must hold the drag ([`allocate_fluid_forces`]). The deposition spreads the drag
/// coefficient itself ([`coupling::DragWeights::Coefficient`]): no beta_p array is kept.
///
/// Both forces are stored as one linear drag: `c (u_g - v) + F_p = c (u_t - v)` with the drag
/// coefficient `c = V_p beta_p` (kg/s) and the target velocity `u_t = u_g + F_p / c` (m/s),
/// which the DEM's kicks integrate exactly. That saves the 24 bytes per particle of a separate
/// pressure-force array; it needs `c > 0`, which every drag law gives (Stokes' limit at zero
/// slip).
///
/// # Errors
/// The interpolation's (a non-finite position); a drag coefficient that is not positive.
pub fn set_fluid_forces(
    p: &mut dem::particles::Particles,
    gas_field: &GasSampler<'_>,
    gas: Gas,
    law: &DragLaw,
    parcel: Parcel,
) -> coupling::Result<()> {
    use rayon::prelude::*;
    let drag = p.drag.as_mut().expect("allocated by allocate_fluid_forces");
    let (position, radius, velocity) = (&p.position, &p.radius, &p.velocity);
    drag.coefficient
        .par_chunks_mut(SAMPLE_CHUNK)
        .zip(drag.target_velocity.par_chunks_mut(SAMPLE_CHUNK))
        .enumerate()
        .try_for_each_init(
            || (Stencil::default(), Vec::new()),
            |(st, at), (k, (c, target))| {
                let i0 = k * SAMPLE_CHUNK;
                let i1 = i0 + c.len();
                at.resize(c.len(), GasAtParticle::default());
                gas_field.sample(&position[i0..i1], &radius[i0..i1], at, st)?;
                for (q, g) in at.iter().enumerate() {
                    let i = i0 + q;
                    let f = parcel_fluid_force(
                        &FluidForceInput {
                            d_p: 2.0 * radius[i] / parcel.alpha,
                            u_p: velocity[i],
                            u_g: g.u_g,
                            grad_p: g.grad_p,
                            eps_g: g.eps_g,
                            rho_g: gas.density,
                            mu_g: gas.viscosity,
                        },
                        law,
                        parcel.beads,
                    );
                    if !(f.beta_vp > 0.0 && f.beta_vp.is_finite()) {
                        return Err(coupling::CouplingError::OutOfRange {
                            field: "drag coefficient V_p beta_p of a particle (kg/s)",
                            value: f.beta_vp,
                            allowed: "a positive finite value (every drag law gives one)",
                        });
                    }
                    c[q] = f.beta_vp;
                    let inv_c = 1.0 / f.beta_vp;
                    target[q] = [
                        g.u_g[0] + f.pressure[0] * inv_c,
                        g.u_g[1] + f.pressure[1] * inv_c,
                        g.u_g[2] + f.pressure[2] * inv_c,
                    ];
                }
                Ok(())
            },
        )
}

/// What the substeps of one fluid step measured, gathered step by step: the walls' vertical
/// force (mean over the substeps, N) and the largest overlap ratios.
#[derive(Debug, Clone, Copy)]
pub struct SubstepTally {
    substeps: u64,
    wall_force_y: f64,
    momentum_y: f64,
    // largest overlap / radius over the substeps (a max-reduction of what each step's contact
    // pass measured)
    pair_ratio: f64,
    wall_ratio: f64,
}

impl SubstepTally {
    /// An empty tally of a fluid step of `substeps` DEM steps.
    pub fn new(substeps: u64) -> Self {
        Self {
            substeps,
            wall_force_y: 0.0,
            momentum_y: 0.0,
            pair_ratio: 0.0,
            wall_ratio: 0.0,
        }
    }

    /// Adds the statistics of one substep (the whole bed's: summed over the ranks of a
    /// decomposed run).
    pub fn add(&mut self, st: &dem::sim::StepStats) {
        self.wall_force_y += st.wall_force.iter().map(|f| f[1]).sum::<f64>() / self.substeps as f64;
        self.pair_ratio = self.pair_ratio.max(st.max_pair_overlap_ratio);
        self.wall_ratio = self.wall_ratio.max(st.max_wall_overlap_ratio);
    }

    /// Records the particles' vertical momentum after the last substep, kg m/s (the whole
    /// bed's: summed over the ranks of a decomposed run).
    pub fn set_momentum_y(&mut self, momentum_y: f64) {
        self.momentum_y = momentum_y;
    }

    /// The step's outcome with its deposition and wall times (s).
    pub fn outcome(
        &self,
        deposition: DepositionReport,
        interp_s: f64,
        dem_s: f64,
        deposit_s: f64,
    ) -> StepOutcome {
        StepOutcome {
            substeps: self.substeps,
            wall_force_y: self.wall_force_y,
            momentum_y: self.momentum_y,
            deposition,
            max_pair_overlap: 0.5 * self.pair_ratio,
            max_wall_overlap: 0.5 * self.wall_ratio,
            interp_s,
            dem_s,
            deposit_s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::allocate_fluid_forces;
    use dem::particles::Particles;

    /// A state of an older build carries its last pressure force as an external-force array:
    /// the coupled side drops it (the pressure force is now part of the drag) and gives every
    /// particle a zeroed drag.
    #[test]
    fn an_older_states_external_force_is_dropped() {
        let mut p = Particles::default();
        for k in 0..3 {
            p.id.push(k + 1);
            p.position.push([k as f64, 0.0, 0.0]);
            p.velocity.push([0.0; 3]);
            p.omega.push([0.0; 3]);
            p.force.push([0.0; 3]);
            p.torque.push([0.0; 3]);
            p.radius.push(0.5);
            p.mass.push(1.0);
        }
        p.external_force = Some(vec![[0.0, 1e-3, 0.0]; 3]);
        allocate_fluid_forces(&mut p);
        assert!(p.external_force.is_none());
        let d = p.drag.as_ref().expect("a drag");
        assert_eq!(d.coefficient, vec![0.0; 3]);
        assert_eq!(d.target_velocity, vec![[0.0; 3]; 3]);
    }
}
