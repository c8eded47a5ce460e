//! Interpolation of the fluid fields (gas velocity, pressure gradient) from the grid to particles.
//!
//! Uses the same wall-aware stencil as deposition ([`crate::kernel`]): trilinear weights on cell
//! centres, covered cells (and cells outside the grid) excluded and the rest renormalised. Away
//! from walls the weights are the plain trilinear ones, so a field linear in x, y, z is reproduced
//! exactly (to rounding). Near walls the value is a convex combination of fluid-cell values.

use crate::error::{CouplingError, Result};
use crate::fields::FluidFieldsView;
use crate::grid::CouplingGrid;
use crate::kernel::{stencil, Kernel, Stencil};
use rayon::prelude::*;

/// Gas state at one particle.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GasAtParticle {
    /// Gas velocity u_g (m/s).
    pub u_g: [f64; 3],
    /// Pressure gradient grad p (Pa/m).
    pub grad_p: [f64; 3],
    /// Gas volume fraction eps_g (dimensionless), if a voidage field was given.
    pub eps_g: f64,
}

/// Interpolation with its scratch memory.
#[derive(Clone)]
pub struct Interpolator {
    kernel: Kernel,
}

impl std::fmt::Debug for Interpolator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Interpolator")
    }
}

impl Interpolator {
    /// New interpolator with `kernel` (normally [`Kernel::Trilinear`]; particle radii only
    /// matter for [`Kernel::Cube`]).
    pub fn new(kernel: Kernel) -> Self {
        Self { kernel }
    }

    /// The gas of `fluid` (and, if given, the voidage `eps_g` per cell, e.g. the one DEM last
    /// deposited) on `grid`, checked once, to be sampled at particles chunk by chunk (what a
    /// caller uses to interpolate and use the values at once, without an array of them).
    ///
    /// # Errors
    /// [`CouplingError::LengthMismatch`] for fields of another grid.
    pub fn sampler<'a>(
        &self,
        grid: &'a CouplingGrid,
        fluid: &FluidFieldsView<'a>,
        eps_g: Option<&'a [f64]>,
    ) -> Result<GasSampler<'a>> {
        let n = grid.n_cells();
        if fluid.n_cells() != n {
            return Err(CouplingError::LengthMismatch {
                field: "fluid fields cells",
                got: fluid.n_cells(),
                expected: n,
            });
        }
        if let Some(e) = eps_g {
            if e.len() != n {
                return Err(CouplingError::LengthMismatch {
                    field: "eps_g cells",
                    got: e.len(),
                    expected: n,
                });
            }
        }
        Ok(GasSampler {
            grid,
            kernel: self.kernel,
            u: [fluid.u_g(0), fluid.u_g(1), fluid.u_g(2)],
            g: [fluid.grad_p(0), fluid.grad_p(1), fluid.grad_p(2)],
            eps_g,
        })
    }

    /// Interpolates `fluid` (in parallel over rayon's current pool) (and, if given, the voidage
    /// `eps_g` per cell) to every position in `positions` (m), writing `out[p]`; see
    /// [`GasSampler::sample`].
    ///
    /// # Errors
    /// [`CouplingError::LengthMismatch`] for slices of different lengths or fields of another
    /// grid; [`CouplingError::OutOfRange`] for a non-finite position.
    pub fn interpolate(
        &mut self,
        grid: &CouplingGrid,
        fluid: &FluidFieldsView<'_>,
        eps_g: Option<&[f64]>,
        positions: &[[f64; 3]],
        radii: &[f64],
        out: &mut [GasAtParticle],
    ) -> Result<()> {
        let sampler = self.sampler(grid, fluid, eps_g)?;
        for (field, len) in [("radii", radii.len()), ("out", out.len())] {
            if len != positions.len() {
                return Err(CouplingError::LengthMismatch {
                    field,
                    got: len,
                    expected: positions.len(),
                });
            }
        }
        // Particles are independent: split them over rayon's pool in fixed chunks. Each
        // particle's arithmetic is the same whatever the thread count, so results are too.
        out.par_chunks_mut(SAMPLE_CHUNK)
            .zip(positions.par_chunks(SAMPLE_CHUNK))
            .zip(radii.par_chunks(SAMPLE_CHUNK))
            .try_for_each_init(Stencil::default, |st, ((out, pos), rad)| {
                sampler.sample(pos, rad, out, st)
            })
    }
}

/// Particles per task of a parallel interpolation (fixed: any split gives the same values).
pub const SAMPLE_CHUNK: usize = 4096;

/// One step's gas fields, checked against the grid ([`Interpolator::sampler`]).
#[derive(Clone, Copy)]
pub struct GasSampler<'a> {
    grid: &'a CouplingGrid,
    kernel: Kernel,
    u: [&'a [f64]; 3],
    g: [&'a [f64]; 3],
    eps_g: Option<&'a [f64]>,
}

impl GasSampler<'_> {
    /// The gas at each of `positions` (m; `radii` in m matter only for [`Kernel::Cube`]) into
    /// `out`, one particle after the other, with `st` as the stencil's scratch memory.
    /// Particles whose stencil holds no fluid cell take the values of the nearest fluid cell.
    /// Without a voidage field, `eps_g` is 1.
    ///
    /// # Errors
    /// [`CouplingError::OutOfRange`] for a non-finite position.
    pub fn sample(
        &self,
        positions: &[[f64; 3]],
        radii: &[f64],
        out: &mut [GasAtParticle],
        st: &mut Stencil,
    ) -> Result<()> {
        let (u, g) = (&self.u, &self.g);
        for ((o, x), r) in out.iter_mut().zip(positions).zip(radii) {
            stencil(self.grid, self.kernel, *x, *r, st)?;
            let mut v = GasAtParticle::default();
            let mut e_sum = 0.0;
            for (&c, &w) in st.cells.iter().zip(&st.weights) {
                for a in 0..3 {
                    v.u_g[a] += w * u[a][c];
                    v.grad_p[a] += w * g[a][c];
                }
                if let Some(e) = self.eps_g {
                    e_sum += w * e[c];
                }
            }
            v.eps_g = if self.eps_g.is_some() { e_sum } else { 1.0 };
            *o = v;
        }
        Ok(())
    }
}
