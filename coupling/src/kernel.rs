//! Weight stencils shared by deposition and interpolation.
//!
//! A kernel gives, for a particle at `x` with radius `r`, weights over nearby cells that sum to 1.
//! Wall awareness is applied here, once, for both directions: each raw weight is multiplied by the
//! cell's fluid fraction (0 for covered cells and for cells outside the grid) and the result is
//! renormalised to sum 1. Away from walls every fraction is 1 and the weights are the plain kernel
//! weights, so trilinear interpolation stays exact for linear fields there. Cut cells receive
//! weight in proportion to the fluid volume they hold, so a sliver cell is not over-filled. If no
//! cell of the stencil holds fluid, the whole weight goes to the nearest fluid cell of the cell
//! holding the centre (counted as a relocation). Using the same weights to deposit and to
//! interpolate makes the two operators adjoint: the drag force the gas feels is exactly minus
//! the sum of the forces the particles feel.

use crate::error::{CouplingError, Result};
use crate::grid::CouplingGrid;
use serde::{Deserialize, Serialize};

/// Most cells a stencil may span along one axis.
pub const MAX_AXIS_CELLS: usize = 8;

/// Deposition / interpolation kernel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Kernel {
    /// Trilinear (cloud-in-cell) weights on the 2x2x2 cell centres around the particle.
    Trilinear,
    /// Particle-centred: all weight into the cell that holds the particle centre.
    Centroid,
    /// Particle-centred cube: the weight of a cell is the fraction of the cube of half-width
    /// `h = max(half_width_factor * r, dx / 2)` centred on the particle that the cell overlaps.
    /// With `h = dx / 2` it equals [`Kernel::Trilinear`]; larger `h` smooths the voidage of
    /// particles comparable to or larger than a cell. `h` may not exceed 3.5 dx.
    Cube {
        /// Cube half-width in particle radii (dimensionless, > 0).
        half_width_factor: f64,
    },
}

/// Farthest a stencil reaches from the cell holding the particle centre, in cells per axis.
pub const MAX_REACH_CELLS: usize = 4;

impl Kernel {
    /// Checks the kernel can be used for a particle of radius `r` (m) on a grid of spacing
    /// `dx` (m): a `Cube` needs a positive factor and a half-width of at most 3.5 dx (so it
    /// reaches at most [`MAX_REACH_CELLS`] cells from the centre cell).
    ///
    /// # Errors
    /// [`CouplingError::OutOfRange`] naming the parameter.
    pub fn check(&self, r: f64, dx: f64) -> Result<()> {
        if let Kernel::Cube { half_width_factor } = *self {
            if !(half_width_factor.is_finite() && half_width_factor > 0.0) {
                return Err(CouplingError::OutOfRange {
                    field: "Cube half_width_factor",
                    value: half_width_factor,
                    allowed: "finite and > 0",
                });
            }
            let h = (half_width_factor * r).max(0.5 * dx);
            if h > 3.5 * dx {
                return Err(CouplingError::OutOfRange {
                    field: "Cube kernel half-width (m)",
                    value: h,
                    allowed: "<= 3.5 dx",
                });
            }
        }
        Ok(())
    }
}

/// Per-axis weights: `(first cell index (may be negative or past the end), weights)`.
#[derive(Clone, Copy)]
struct Axis {
    first: i64,
    len: usize,
    w: [f64; MAX_AXIS_CELLS],
}

/// Weights of one particle over at most `MAX_AXIS_CELLS^3` cells, filled by [`stencil`].
#[derive(Clone)]
pub struct Stencil {
    /// Number of valid entries.
    pub len: usize,
    /// Linear cell indices.
    pub cells: Vec<usize>,
    /// Weights (dimensionless, sum 1).
    pub weights: Vec<f64>,
    /// Whether the particle's whole weight had to be moved to the nearest fluid cell.
    pub relocated: bool,
}

impl Default for Stencil {
    fn default() -> Self {
        let cap = MAX_AXIS_CELLS * MAX_AXIS_CELLS * MAX_AXIS_CELLS;
        Self {
            len: 0,
            cells: Vec::with_capacity(cap),
            weights: Vec::with_capacity(cap),
            relocated: false,
        }
    }
}

fn axis_linear(s: f64) -> Axis {
    // s is the position in cell units measured from the first cell centre.
    let i0 = s.floor();
    let f = s - i0;
    let mut w = [0.0; MAX_AXIS_CELLS];
    w[0] = 1.0 - f;
    w[1] = f;
    Axis {
        first: i0 as i64,
        len: 2,
        w,
    }
}

fn axis_cube(lo: f64, hi: f64) -> Axis {
    // lo, hi: cube extent in cell units from the grid origin; overlap with [i, i+1).
    let first = lo.floor();
    let mut w = [0.0; MAX_AXIS_CELLS];
    let mut len = 0;
    let width = hi - lo;
    let mut c = first;
    while c < hi && len < MAX_AXIS_CELLS {
        let overlap = (hi.min(c + 1.0) - lo.max(c)).max(0.0);
        w[len] = overlap / width;
        len += 1;
        c += 1.0;
    }
    Axis {
        first: first as i64,
        len,
        w,
    }
}

/// `a` with its first cell counted from `offset` cells further on (a window's indices).
fn shifted(mut a: Axis, offset: usize) -> Axis {
    a.first -= offset as i64;
    a
}

/// The raw weights of the cells of `axes` inside the grid that hold fluid, pushed onto `out`
/// in z, y, x order; returns their sum (0: no cell of the stencil holds fluid).
fn raw_weights(grid: &CouplingGrid, axes: &[Axis; 3], out: &mut Stencil) -> f64 {
    let (counts, frac) = (grid.counts(), grid.fluid_fraction());
    let mut sum = 0.0;
    for c in 0..axes[2].len {
        let k = axes[2].first + c as i64;
        if k < 0 || k >= counts[2] as i64 {
            continue;
        }
        for b in 0..axes[1].len {
            let j = axes[1].first + b as i64;
            if j < 0 || j >= counts[1] as i64 {
                continue;
            }
            let wjk = axes[2].w[c] * axes[1].w[b];
            for a in 0..axes[0].len {
                let i = axes[0].first + a as i64;
                if i < 0 || i >= counts[0] as i64 {
                    continue;
                }
                let idx = grid.index(i as usize, j as usize, k as usize);
                let w = wjk * axes[0].w[a] * frac[idx];
                if w > 0.0 {
                    out.cells.push(idx);
                    out.weights.push(w);
                    sum += w;
                }
            }
        }
    }
    sum
}

/// The trilinear stencil of a particle whose 2 x 2 x 2 cells all lie in the grid (most
/// particles), into `out`: the general loop of [`stencil`] without its per-cell range tests
/// and index products, the same products, sum and order, so bitwise the same weights. `false`
/// (nothing written) when a cell lies outside the grid or no cell holds fluid: the general
/// loop handles those.
#[inline]
fn trilinear_inside(axes: &[Axis; 3], counts: [usize; 3], frac: &[f64], out: &mut Stencil) -> bool {
    if (0..3).any(|a| axes[a].first < 0 || axes[a].first + 1 >= counts[a] as i64) {
        return false;
    }
    let (i0, j0, k0) = (
        axes[0].first as usize,
        axes[1].first as usize,
        axes[2].first as usize,
    );
    let (sy, sz) = (counts[0], counts[0] * counts[1]);
    let base = i0 + counts[0] * (j0 + counts[1] * k0);
    let mut cells = [0usize; 8];
    let mut weights = [0.0f64; 8];
    let mut n = 0;
    let mut sum = 0.0;
    for c in 0..2 {
        for b in 0..2 {
            let wjk = axes[2].w[c] * axes[1].w[b];
            let row = base + b * sy + c * sz;
            for a in 0..2 {
                let idx = row + a;
                let w = wjk * axes[0].w[a] * frac[idx];
                if w > 0.0 {
                    cells[n] = idx;
                    weights[n] = w;
                    n += 1;
                    sum += w;
                }
            }
        }
    }
    if sum <= 0.0 {
        return false;
    }
    let inv = 1.0 / sum;
    for w in &mut weights[..n] {
        *w *= inv;
    }
    out.cells.extend_from_slice(&cells[..n]);
    out.weights.extend_from_slice(&weights[..n]);
    out.len = n;
    true
}

/// Fills `out` with the wall-aware weights of a particle at `x` (m) with radius `r` (m).
///
/// # Errors
/// [`CouplingError::OutOfRange`] if a `Cube` kernel's half-width exceeds 3.5 dx or its factor is
/// not positive, if `x` is not finite, or if the particle is relocated on a window whose
/// cell at `x` has its nearest fluid cell outside the window ([`CouplingGrid::window`]).
pub fn stencil(
    grid: &CouplingGrid,
    kernel: Kernel,
    x: [f64; 3],
    r: f64,
    out: &mut Stencil,
) -> Result<()> {
    out.cells.clear();
    out.weights.clear();
    out.relocated = false;
    if !(x[0].is_finite() && x[1].is_finite() && x[2].is_finite()) {
        return Err(CouplingError::OutOfRange {
            field: "particle position (m)",
            value: if x[0].is_finite() {
                if x[1].is_finite() {
                    x[2]
                } else {
                    x[1]
                }
            } else {
                x[0]
            },
            allowed: "finite",
        });
    }
    let dx = grid.dx();
    // positions become cells in the whole grid's frame, then shift into a window's indices
    // (zero offset for a whole grid): a window's weights are bitwise the whole grid's
    let o = grid.frame_origin();
    let off = grid.offset();
    let counts = grid.counts();
    let axes: [Axis; 3] = match kernel {
        Kernel::Centroid => {
            let c = grid.cell_of(x);
            let mut w = [0.0; MAX_AXIS_CELLS];
            w[0] = 1.0;
            let a = |ax: usize| Axis {
                first: c[ax] as i64,
                len: 1,
                w,
            };
            [a(0), a(1), a(2)]
        }
        Kernel::Trilinear => {
            let a = |ax: usize| shifted(axis_linear((x[ax] - o[ax]) / dx - 0.5), off[ax]);
            [a(0), a(1), a(2)]
        }
        Kernel::Cube { half_width_factor } => {
            kernel.check(r, dx)?;
            let h = (half_width_factor * r).max(0.5 * dx);
            let a = |ax: usize| {
                let s = (x[ax] - o[ax]) / dx;
                shifted(axis_cube(s - h / dx, s + h / dx), off[ax])
            };
            [a(0), a(1), a(2)]
        }
    };
    if kernel == Kernel::Trilinear && trilinear_inside(&axes, counts, grid.fluid_fraction(), out) {
        return Ok(());
    }
    let sum = raw_weights(grid, &axes, out);
    if sum > 0.0 {
        let inv = 1.0 / sum;
        for w in out.weights.iter_mut() {
            *w *= inv;
        }
    } else {
        let [i, j, k] = grid.cell_of(x);
        out.cells.clear();
        out.weights.clear();
        let target =
            grid.nearest_fluid_cell(grid.index(i, j, k))
                .ok_or(CouplingError::OutOfRange {
                    field: "nearest fluid cell of a particle's centre cell (a window of the grid)",
                    value: x[0],
                    allowed: "inside the window (widen the window to hold it)",
                })?;
        out.cells.push(target);
        out.weights.push(1.0);
        out.relocated = true;
    }
    out.len = out.cells.len();
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trilinear_equals_cube_of_half_cell() {
        let g = CouplingGrid::all_fluid([0.1, -0.2, 0.3], 0.05, [6, 5, 7]).unwrap();
        let mut a = Stencil::default();
        let mut b = Stencil::default();
        for &x in &[[0.21, -0.13, 0.41], [0.15, -0.05, 0.5], [0.3, 0.0, 0.6]] {
            stencil(&g, Kernel::Trilinear, x, 0.001, &mut a).unwrap();
            stencil(
                &g,
                Kernel::Cube {
                    half_width_factor: 1.0,
                },
                x,
                0.001,
                &mut b,
            )
            .unwrap();
            let dense = |s: &Stencil| {
                let mut d = vec![0.0; g.n_cells()];
                for (c, w) in s.cells.iter().zip(&s.weights) {
                    d[*c] += w;
                }
                d
            };
            let (da, db) = (dense(&a), dense(&b));
            for (p, q) in da.iter().zip(&db) {
                // Both are sums of products of the same few numbers: rounding only.
                assert!(approx::abs_diff_eq!(p, q, epsilon = 1e-14), "{p} vs {q}");
            }
        }
    }

    #[test]
    fn trilinear_fast_path_gives_the_general_loops_weights_bitwise() {
        // Cut-cell fractions in (0, 1], some cells covered (0), on a grid whose edges the
        // stencils cross: every particle's stencil is compared with the general loop's
        // (`raw_weights` and its normalisation), cell for cell and bit for bit.
        let counts = [7, 6, 5];
        let n = counts[0] * counts[1] * counts[2];
        let mut frac = vec![1.0; n];
        let mut state = 12345u64;
        let mut next = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for f in frac.iter_mut() {
            let u = next();
            *f = if u < 0.15 {
                0.0
            } else if u < 0.4 {
                1e-4 + u
            } else {
                1.0
            };
        }
        let (origin, dx) = ([0.1, -0.2, 0.3], 0.05);
        let g = CouplingGrid::new(origin, dx, counts, frac).unwrap();
        let (mut fast, mut general) = (Stencil::default(), Stencil::default());
        let mut inside = 0;
        for _ in 0..2000 {
            let x = [0, 1, 2].map(|a| origin[a] + (next() * 1.2 - 0.1) * dx * counts[a] as f64);
            if (0..3).any(|a| x[a] < origin[a] || x[a] >= origin[a] + dx * counts[a] as f64) {
                continue;
            }
            stencil(&g, Kernel::Trilinear, x, 0.001, &mut fast).unwrap();
            let axes = [0, 1, 2].map(|a| axis_linear((x[a] - origin[a]) / dx - 0.5));
            general.cells.clear();
            general.weights.clear();
            let sum = raw_weights(&g, &axes, &mut general);
            if sum <= 0.0 {
                assert!(fast.relocated);
                continue;
            }
            for w in general.weights.iter_mut() {
                *w *= 1.0 / sum;
            }
            assert_eq!(fast.cells, general.cells, "cells at {x:?}");
            let bits = |s: &Stencil| s.weights.iter().map(|w| w.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&fast), bits(&general), "weights at {x:?}");
            assert_eq!(fast.len, fast.cells.len());
            if (0..3).all(|a| axes[a].first >= 0 && axes[a].first + 1 < counts[a] as i64) {
                inside += 1;
            }
        }
        assert!(inside > 500, "only {inside} particles took the fast path");
    }
}
