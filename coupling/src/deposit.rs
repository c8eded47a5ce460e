//! Deposition of particle volume, `V_p beta_p` and `V_p beta_p u_p` onto the coupling grid.
//!
//! For every particle the wall-aware stencil of [`crate::kernel`] spreads its volume over fluid
//! cells with weights summing to 1, so the deposited volume equals the particles' total volume up
//! to floating-point rounding (relative ~1e-15), near walls and in cut cells included. Then any
//! cell whose solid volume exceeds `max_solid_fraction` times its fluid volume hands the excess
//! (with the matching share of its beta and beta*u_p sums) to the nearest fluid cells with spare
//! room, in breadth-first order over the 26-connected fluid cells; the moved volume is reported in
//! [`DepositionReport`], never dropped. Finally the sums are turned into the per-fluid-volume
//! fields of [`DemFields`]: `eps_g = 1 - V_s / V_f`, `beta = sum(w V_p beta_p) / V_f`,
//! `beta_up = sum(w V_p beta_p u_p) / V_f`, with `V_f` the cell's fluid volume, so the integral of
//! `beta (u_p - u_g)` over the fluid volume is the sum of the particle drag forces.

use crate::error::{CouplingError, Result};
use crate::fields::{DemFields, DEM_COMPONENTS};
use crate::grid::CouplingGrid;
use crate::kernel::{stencil, Kernel, Stencil, MAX_REACH_CELLS};
use crate::redistribute::{redistribute_grid, Search};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

pub use crate::redistribute::REDISTRIBUTION_REACH;

/// Particle data for deposition, as structure-of-arrays slices of equal length.
#[derive(Debug, Clone, Copy)]
pub struct Particles<'a> {
    /// Centre positions (m).
    pub positions: &'a [[f64; 3]],
    /// Radii (m).
    pub radii: &'a [f64],
    /// Velocities (m/s).
    pub velocities: &'a [[f64; 3]],
    /// Each particle's drag, as beta_p or as V_p beta_p ([`DragWeights`]).
    pub beta: DragWeights<'a>,
}

/// Each particle's drag `F_d = V_p beta_p (u_g - u_p)`, which weighs what it deposits into the
/// beta fields: given per unit volume, or as the DEM's linear-drag coefficient (so the DEM
/// side need keep no array of beta_p beside its drag).
#[derive(Debug, Clone, Copy)]
pub enum DragWeights<'a> {
    /// beta_p per particle, kg/(m^3 s).
    Beta(&'a [f64]),
    /// V_p beta_p per particle, kg/s.
    Coefficient(&'a [f64]),
}

impl DragWeights<'_> {
    /// Number of particles given.
    pub fn len(&self) -> usize {
        match self {
            DragWeights::Beta(b) | DragWeights::Coefficient(b) => b.len(),
        }
    }
    /// True when none is given.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Particle `p`'s V_p beta_p (kg/s), its volume being `vp` (m^3).
    #[inline]
    fn volume_beta(&self, p: usize, vp: f64) -> f64 {
        match self {
            DragWeights::Beta(b) => vp * b[p],
            DragWeights::Coefficient(c) => c[p],
        }
    }
}

/// Deposition settings (from the scene file).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DepositOptions {
    /// Kernel that spreads each particle over cells.
    pub kernel: Kernel,
    /// Largest solid volume fraction a cell may hold (dimensionless, in (0, 1)); the excess is
    /// redistributed. Default 0.7: above random close packing (~0.64) so a settled bed is left
    /// alone, and below 1 so the fluid side never sees eps_g near 0.
    pub max_solid_fraction: f64,
}

impl Default for DepositOptions {
    fn default() -> Self {
        Self {
            kernel: Kernel::Trilinear,
            max_solid_fraction: 0.7,
        }
    }
}

/// Diagnostics of one deposition.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DepositionReport {
    /// Sum of the particles' volumes `4/3 pi r^3` (m^3).
    pub particle_volume: f64,
    /// Sum of the solid volume deposited onto the grid, after redistribution (m^3).
    pub deposited_volume: f64,
    /// Particles whose whole stencil lay in covered cells or outside the grid, moved to the
    /// nearest fluid cell.
    pub relocated_particles: usize,
    /// Cells that exceeded `max_solid_fraction` before redistribution.
    pub overfull_cells: usize,
    /// Solid volume moved out of overfull cells (m^3).
    pub redistributed_volume: f64,
    /// Largest cell solid fraction before redistribution (dimensionless).
    pub peak_solid_fraction: f64,
}

/// Deposition with its scratch memory (the per-step call allocates only when the particle
/// count grows). Runs in parallel over rayon's current pool, deterministically: the result is
/// bitwise the same for any thread count.
#[derive(Debug, Clone, Default)]
pub struct Depositor {
    stencil: StencilBox,
    search: Search,
    slab_start: Vec<usize>,
    order: Vec<u32>,
    relocated: Vec<bool>,
}

/// Thickness (cells along z) of the slabs deposited in parallel; at least twice the reach.
pub(crate) const SLAB: usize = 2 * MAX_REACH_CELLS;

/// Raw pointers to the accumulation arrays, shared by the slab threads (see `deposit`).
#[derive(Clone, Copy)]
struct SharedAcc {
    vol: *mut f64,
    vbeta: *mut f64,
    vbu: *mut f64,
    n: usize,
}

// SAFETY: threads write disjoint cells (slab separation), documented at the use.
unsafe impl Send for SharedAcc {}
unsafe impl Sync for SharedAcc {}

impl SharedAcc {
    /// Adds particle `p`'s weighted volume, V beta and V beta u to its stencil cells.
    ///
    /// # Safety
    /// No other thread may write the stencil's cells at the same time.
    #[inline]
    unsafe fn add(&self, st: &Stencil, particles: &Particles<'_>, p: usize) {
        let r = particles.radii[p];
        let vp = 4.0 / 3.0 * PI * r * r * r;
        let vb = particles.beta.volume_beta(p, vp);
        let u = particles.velocities[p];
        let n = self.n;
        for (&c, &w) in st.cells.iter().zip(&st.weights) {
            *self.vol.add(c) += w * vp;
            *self.vbeta.add(c) += w * vb;
            *self.vbu.add(c) += w * vb * u[0];
            *self.vbu.add(n + c) += w * vb * u[1];
            *self.vbu.add(2 * n + c) += w * vb * u[2];
        }
    }
}

/// Raw pointer to the per-particle relocation flags (each index written by one thread).
#[derive(Clone, Copy)]
struct SharedFlags(*mut bool);

// SAFETY: each flag index is written by the one thread that owns its particle's slab.
unsafe impl Send for SharedFlags {}
unsafe impl Sync for SharedFlags {}

impl SharedFlags {
    /// # Safety
    /// Only one thread may write index `p`.
    #[inline]
    unsafe fn set(&self, p: usize) {
        *self.0.add(p) = true;
    }
}

/// Checks that the particle slices and the field block `out` (protocol layout,
/// [`crate::fields`]) fit each other and the grid, and the options.
fn check_shapes(
    grid: &CouplingGrid,
    particles: &Particles<'_>,
    options: &DepositOptions,
    out: &[f64],
) -> Result<()> {
    let np = particles.positions.len();
    for (field, len) in [
        ("particles.radii", particles.radii.len()),
        ("particles.velocities", particles.velocities.len()),
        ("particles.beta", particles.beta.len()),
    ] {
        if len != np {
            return Err(CouplingError::LengthMismatch {
                field,
                got: len,
                expected: np,
            });
        }
    }
    let n = grid.n_cells();
    if out.len() != DEM_COMPONENTS * n {
        return Err(CouplingError::LengthMismatch {
            field: "deposited fields block (5 values per cell)",
            got: out.len(),
            expected: DEM_COMPONENTS * n,
        });
    }
    let smax = options.max_solid_fraction;
    if !(smax > 0.0 && smax < 1.0) {
        return Err(CouplingError::OutOfRange {
            field: "max_solid_fraction",
            value: smax,
            allowed: "(0, 1)",
        });
    }
    Ok(())
}

/// Validates every particle (the first bad one is reported) and sums their volumes
/// 4/3 pi r^3 in order (m^3).
fn checked_volume(grid: &CouplingGrid, particles: &Particles<'_>, kernel: Kernel) -> Result<f64> {
    let mut particle_volume = Neumaier::default();
    for p in 0..particles.positions.len() {
        let r = particles.radii[p];
        let b = particles.beta.volume_beta(p, 1.0);
        let x = particles.positions[p];
        if !(r.is_finite() && r > 0.0) {
            return Err(CouplingError::OutOfRange {
                field: "particle radius (m)",
                value: r,
                allowed: "finite and > 0",
            });
        }
        if !(b.is_finite() && b >= 0.0) {
            return Err(CouplingError::OutOfRange {
                field: "particle beta_p (kg/(m^3 s)) or drag coefficient V_p beta_p (kg/s)",
                value: b,
                allowed: "finite and >= 0",
            });
        }
        if let Some(bad) = x.iter().find(|v| !v.is_finite()) {
            return Err(CouplingError::OutOfRange {
                field: "particle position (m)",
                value: *bad,
                allowed: "finite",
            });
        }
        kernel.check(r, grid.dx())?;
        particle_volume.add(4.0 / 3.0 * PI * r * r * r);
    }
    Ok(particle_volume.sum())
}

/// Turns the sums into per-fluid-volume fields: eps_g = 1 - V_s / V_f, beta and beta u_p
/// divided by V_f (a covered cell, V_f = 0: eps_g = 1, its other sums left as they are).
fn per_fluid_volume(grid: &CouplingGrid, vol: &mut [f64], vbeta: &mut [f64], vbu: &mut [f64]) {
    let n = vol.len();
    for c in 0..n {
        let vf = grid.fluid_volume(c);
        if vf > 0.0 {
            let inv = 1.0 / vf;
            vol[c] = 1.0 - vol[c] * inv;
            vbeta[c] *= inv;
            vbu[c] *= inv;
            vbu[n + c] *= inv;
            vbu[2 * n + c] *= inv;
        } else {
            vol[c] = 1.0;
        }
    }
}

#[derive(Clone, Default)]
struct StencilBox(Stencil);

impl std::fmt::Debug for StencilBox {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Stencil")
    }
}

impl Depositor {
    /// Scratch for `grid` (sized on use: the same scratch serves any grid).
    pub fn new(_grid: &CouplingGrid) -> Self {
        Self {
            stencil: StencilBox::default(),
            search: Search::default(),
            slab_start: Vec::new(),
            order: Vec::new(),
            relocated: Vec::new(),
        }
    }

    /// Deposits `particles` onto `grid`, overwriting `out`.
    ///
    /// # Errors
    /// [`CouplingError::LengthMismatch`] if the slices differ in length or `out` is sized for
    /// another grid; [`CouplingError::OutOfRange`] for a non-finite position, a bad radius or
    /// beta, or bad options; [`CouplingError::InsufficientCapacity`] if the particles do not fit
    /// into the fluid cells at `max_solid_fraction`.
    pub fn deposit(
        &mut self,
        grid: &CouplingGrid,
        particles: &Particles<'_>,
        options: &DepositOptions,
        out: &mut DemFields,
    ) -> Result<DepositionReport> {
        self.deposit_into(grid, particles, options, out.as_mut_slice())
    }

    /// As [`Depositor::deposit`], into a block in protocol layout (`5 n` values: eps_g, beta,
    /// beta u_p x, y, z; [`crate::fields`]), such as a loaned message: the fields need not be
    /// held anywhere else.
    ///
    /// # Errors
    /// As [`Depositor::deposit`].
    pub fn deposit_into(
        &mut self,
        grid: &CouplingGrid,
        particles: &Particles<'_>,
        options: &DepositOptions,
        out: &mut [f64],
    ) -> Result<DepositionReport> {
        let mut report = self.spread_sums_into(grid, particles, options, out)?;
        self.finish_into(grid, options, out, &mut report)?;
        Ok(report)
    }

    /// The first half of [`Depositor::deposit`]: overwrites `out` with the raw per-cell sums
    /// of `particles`' stencils, before redistribution: solid volume (m^3) in the eps_g
    /// block, `sum w V_p beta_p` (kg/s) in the beta block and `sum w V_p beta_p u_p` (N) in
    /// the beta u_p blocks. Sums of disjoint particle sets (the ranks of a decomposed DEM)
    /// add cell by cell into the sums of their union; [`Depositor::finish`] then turns them
    /// into the fields. The report holds `particle_volume` and `relocated_particles`.
    ///
    /// # Errors
    /// As [`Depositor::deposit`], less the capacity check (that is the finish's).
    pub fn spread_sums(
        &mut self,
        grid: &CouplingGrid,
        particles: &Particles<'_>,
        options: &DepositOptions,
        out: &mut DemFields,
    ) -> Result<DepositionReport> {
        self.spread_sums_into(grid, particles, options, out.as_mut_slice())
    }

    /// [`Depositor::spread_sums`] into a block in protocol layout.
    fn spread_sums_into(
        &mut self,
        grid: &CouplingGrid,
        particles: &Particles<'_>,
        options: &DepositOptions,
        data: &mut [f64],
    ) -> Result<DepositionReport> {
        check_shapes(grid, particles, options, data)?;
        let n = grid.n_cells();
        data.fill(0.0);
        let (vol, rest) = data.split_at_mut(n);
        let (vbeta, vbu) = rest.split_at_mut(n);
        let mut report = DepositionReport {
            particle_volume: checked_volume(grid, particles, options.kernel)?,
            ..DepositionReport::default()
        };
        let n_slabs = self.bucket_by_slab(grid, particles);
        let acc = SharedAcc {
            vol: vol.as_mut_ptr(),
            vbeta: vbeta.as_mut_ptr(),
            vbu: vbu.as_mut_ptr(),
            n,
        };
        report.relocated_particles = self.spread(grid, particles, options.kernel, n_slabs, acc)?;
        Ok(report)
    }

    /// The second half of [`Depositor::deposit`]: redistributes the excess of overfull cells
    /// in the raw sums `sums` of [`Depositor::spread_sums`] and turns them into the fields
    /// (in place), filling the rest of `report`.
    ///
    /// # Errors
    /// [`CouplingError::LengthMismatch`] if `sums` is sized for another grid, bad options,
    /// [`CouplingError::InsufficientCapacity`] if the solid does not fit.
    pub fn finish(
        &mut self,
        grid: &CouplingGrid,
        options: &DepositOptions,
        sums: &mut DemFields,
        report: &mut DepositionReport,
    ) -> Result<()> {
        self.finish_into(grid, options, sums.as_mut_slice(), report)
    }

    /// The finish of sums already redistributed across the owners of the grid's cells
    /// ([`crate::redistribute::Region`]): [`Depositor::finish`] without its redistribution,
    /// filling the report's deposited volume alone.
    ///
    /// # Errors
    /// As [`Depositor::finish`], less the capacity check.
    pub fn finish_redistributed(
        &mut self,
        grid: &CouplingGrid,
        options: &DepositOptions,
        sums: &mut DemFields,
        report: &mut DepositionReport,
    ) -> Result<()> {
        self.finish_block(grid, options, sums.as_mut_slice(), report, false)
    }

    /// [`Depositor::finish`] on a block in protocol layout.
    fn finish_into(
        &mut self,
        grid: &CouplingGrid,
        options: &DepositOptions,
        data: &mut [f64],
        report: &mut DepositionReport,
    ) -> Result<()> {
        self.finish_block(grid, options, data, report, true)
    }

    /// The finish of a block in protocol layout, with or without the redistribution.
    fn finish_block(
        &mut self,
        grid: &CouplingGrid,
        options: &DepositOptions,
        data: &mut [f64],
        report: &mut DepositionReport,
        redistribute: bool,
    ) -> Result<()> {
        let no_particles = Particles {
            positions: &[],
            radii: &[],
            velocities: &[],
            beta: DragWeights::Beta(&[]),
        };
        check_shapes(grid, &no_particles, options, data)?;
        if redistribute {
            let smax = options.max_solid_fraction;
            redistribute_grid(&mut self.search, grid, smax, data, report)?;
        }
        let n = grid.n_cells();
        let (vol, rest) = data.split_at_mut(n);
        let (vbeta, vbu) = rest.split_at_mut(n);
        let mut deposited = Neumaier::default();
        vol.iter().for_each(|v| deposited.add(*v));
        report.deposited_volume = deposited.sum();
        per_fluid_volume(grid, vol, vbeta, vbu);
        Ok(())
    }

    /// Buckets the particles by z-slab of [`SLAB`] cells (a stable counting sort into
    /// `order`, slab `s` from `slab_start[s]` to `slab_start[s + 1]`); returns the slab count.
    /// Each particle's slab is found twice (to count, then to place) rather than kept: an
    /// array of them would cost 4 bytes per particle for the whole run.
    fn bucket_by_slab(&mut self, grid: &CouplingGrid, particles: &Particles<'_>) -> usize {
        let np = particles.positions.len();
        let nz = grid.counts()[2];
        let n_slabs = nz.div_ceil(SLAB);
        let slab_of = |x: &[f64; 3]| grid.cell_of(*x)[2] / SLAB;
        self.slab_start.clear();
        self.slab_start.resize(n_slabs + 1, 0);
        for x in particles.positions {
            self.slab_start[slab_of(x) + 1] += 1;
        }
        for s in 0..n_slabs {
            self.slab_start[s + 1] += self.slab_start[s];
        }
        self.order.clear();
        self.order.resize(np, 0);
        let mut next = self.slab_start.clone();
        for (p, x) in particles.positions.iter().enumerate() {
            let s = slab_of(x);
            self.order[next[s]] = p as u32;
            next[s] += 1;
        }
        n_slabs
    }

    /// Adds every particle's stencil to the sums behind `acc`: the slabs of
    /// [`Depositor::bucket_by_slab`] in parallel, then the particles whose stencil lay in no
    /// fluid cell (moved to the nearest one, possibly far away) serially, in order. Returns how
    /// many were moved.
    fn spread(
        &mut self,
        grid: &CouplingGrid,
        particles: &Particles<'_>,
        kernel: Kernel,
        n_slabs: usize,
        acc: SharedAcc,
    ) -> Result<usize> {
        let np = particles.positions.len();
        self.relocated.clear();
        self.relocated.resize(np, false);
        // Even slabs in parallel, then odd ones. A stencil reaches at most MAX_REACH_CELLS
        // cells from its centre cell and SLAB >= 2 * MAX_REACH_CELLS, so two slabs of the same
        // parity never touch the same cell; each cell therefore receives its contributions in
        // an order fixed by the particle order alone, whatever the thread count.
        let relocated = SharedFlags(self.relocated.as_mut_ptr());
        let order = &self.order;
        let starts = &self.slab_start;
        for parity in 0..2 {
            (parity..n_slabs)
                .step_by(2)
                .collect::<Vec<usize>>()
                .into_par_iter()
                .try_for_each_init(Stencil::default, |st, s| -> Result<()> {
                    for &p in &order[starts[s]..starts[s + 1]] {
                        let p = p as usize;
                        stencil(grid, kernel, particles.positions[p], particles.radii[p], st)?;
                        if st.relocated {
                            // SAFETY: index p belongs to this slab only.
                            unsafe { relocated.set(p) };
                            continue;
                        }
                        // SAFETY: cells of this slab's stencils are touched by no other slab
                        // of this parity (see above), so no two threads write one cell.
                        unsafe { acc.add(st, particles, p) };
                    }
                    Ok(())
                })?;
        }
        let st = &mut self.stencil.0;
        let mut moved = 0;
        for p in 0..np {
            if self.relocated[p] {
                moved += 1;
                stencil(grid, kernel, particles.positions[p], particles.radii[p], st)?;
                // SAFETY: no other thread runs now.
                unsafe { acc.add(st, particles, p) };
            }
        }
        Ok(moved)
    }
}

/// Neumaier's compensated sum: the report's totals over millions of particles and cells stay
/// exact to ~1e-16 relative, so the 1e-12 volume-conservation check measures the deposition,
/// not the summation of the check.
#[derive(Default, Clone, Copy)]
pub(crate) struct Neumaier {
    sum: f64,
    c: f64,
}

impl Neumaier {
    #[inline]
    pub(crate) fn add(&mut self, x: f64) {
        let t = self.sum + x;
        if self.sum.abs() >= x.abs() {
            self.c += (self.sum - t) + x;
        } else {
            self.c += (x - t) + self.sum;
        }
        self.sum = t;
    }
    pub(crate) fn sum(self) -> f64 {
        self.sum + self.c
    }
}
