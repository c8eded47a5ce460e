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

    /// Interpolates `fluid` (in parallel over rayon's current pool) (and, if given, the voidage `eps_g` per cell, e.g. the one DEM last
    /// deposited) to every position in `positions` (m), writing `out[p]`.
    ///
    /// Particles whose stencil holds no fluid cell take the values of the
    /// nearest fluid cell. Without `eps_g`, `out[p].eps_g` is 1.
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
        for (field, len) in [("radii", radii.len()), ("out", out.len())] {
            if len != positions.len() {
                return Err(CouplingError::LengthMismatch {
                    field,
                    got: len,
                    expected: positions.len(),
                });
            }
        }
        let u = [fluid.u_g(0), fluid.u_g(1), fluid.u_g(2)];
        let g = [fluid.grad_p(0), fluid.grad_p(1), fluid.grad_p(2)];
        let kernel = self.kernel;
        // Particles are independent: split them over rayon's pool in fixed chunks. Each
        // particle's arithmetic is the same whatever the thread count, so results are too.
        const CHUNK: usize = 4096;
        out.par_chunks_mut(CHUNK)
            .zip(positions.par_chunks(CHUNK))
            .zip(radii.par_chunks(CHUNK))
            .try_for_each_init(Stencil::default, |st, ((out, pos), rad)| -> Result<()> {
                for ((o, x), r) in out.iter_mut().zip(pos).zip(rad) {
                    stencil(grid, kernel, *x, *r, st)?;
                    let mut v = GasAtParticle::default();
                    let mut e_sum = 0.0;
                    for (&c, &w) in st.cells.iter().zip(&st.weights) {
                        for a in 0..3 {
                            v.u_g[a] += w * u[a][c];
                            v.grad_p[a] += w * g[a][c];
                        }
                        if let Some(e) = eps_g {
                            e_sum += w * e[c];
                        }
                    }
                    v.eps_g = if eps_g.is_some() { e_sum } else { 1.0 };
                    *o = v;
                }
                Ok(())
            })?;
        Ok(())
    }
}
