//! The coupling grid: one Cartesian grid (origin, spacing, cell counts) that both sides agree on,
//! with the fluid-volume fraction of every cell supplied by the fluid side at handshake.
//!
//! Cells are indexed `idx = i + nx * (j + ny * k)` (x fastest). Cell `(i, j, k)` spans
//! `origin + dx * [i, i+1) x [j, j+1) x [k, k+1)`, its centre is at `origin + dx * (i + 1/2, ...)`.
//! A fluid fraction of 0 marks a covered cell (outside the fluid region), 1 a full fluid cell, and
//! values in between a cut cell whose fluid volume is `fluid_fraction * dx^3`.

use crate::error::{CouplingError, Result};
use crate::session::GridSpec;
use crate::window::CellBox;
use std::collections::VecDeque;

/// The nearest-fluid entry of a window cell whose nearest fluid cell lies outside the window.
const OUTSIDE: u32 = u32::MAX;

/// Cartesian coupling grid with per-cell fluid-volume fractions.
///
/// Built once per run by [`CouplingGrid::new`], which validates the inputs and precomputes, for
/// every covered cell, the nearest fluid cell (used to place particle volume that would otherwise
/// land in covered cells). The fields are private so that table cannot go stale.
#[derive(Debug, Clone)]
pub struct CouplingGrid {
    origin: [f64; 3],
    /// The lower corner of the grid this one is a window of (its own `origin` for a whole
    /// grid): the frame in which positions are turned into cells, so that a window finds
    /// bitwise the cells and weights the whole grid finds ([`crate::window`]).
    frame_origin: [f64; 3],
    /// Cells of the whole grid before this window's cell (0, 0, 0), per axis (0 for a whole
    /// grid).
    offset: [usize; 3],
    dx: f64,
    counts: [usize; 3],
    fluid_fraction: Vec<f64>,
    /// For each cell: itself if it holds fluid, else the nearest fluid cell (6-connected
    /// breadth-first distance).
    nearest_fluid: Vec<u32>,
}

impl CouplingGrid {
    /// Builds a grid.
    ///
    /// * `origin` - lower corner of cell (0, 0, 0) (m).
    /// * `dx` - cell edge length (m), finite and > 0.
    /// * `counts` - cells along x, y, z, each >= 1, product < 2^32.
    /// * `fluid_fraction` - fluid volume / cell volume per cell (dimensionless, in [0, 1]),
    ///   length `counts[0] * counts[1] * counts[2]`; at least one cell must be > 0.
    ///
    /// # Errors
    /// [`CouplingError::OutOfRange`] for a bad `dx`, count or fraction (naming the cell),
    /// [`CouplingError::LengthMismatch`] for a wrong `fluid_fraction` length,
    /// [`CouplingError::NoFluidCell`] if every fraction is 0.
    pub fn new(
        origin: [f64; 3],
        dx: f64,
        counts: [usize; 3],
        fluid_fraction: Vec<f64>,
    ) -> Result<Self> {
        if !(dx.is_finite() && dx > 0.0) {
            return Err(CouplingError::OutOfRange {
                field: "grid dx (m)",
                value: dx,
                allowed: "finite and > 0",
            });
        }
        for (axis, &o) in origin.iter().enumerate() {
            if !o.is_finite() {
                return Err(CouplingError::OutOfRange {
                    field: [
                        "grid origin x (m)",
                        "grid origin y (m)",
                        "grid origin z (m)",
                    ][axis],
                    value: o,
                    allowed: "finite",
                });
            }
        }
        for (axis, &c) in counts.iter().enumerate() {
            if c == 0 {
                return Err(CouplingError::OutOfRange {
                    field: ["grid counts x", "grid counts y", "grid counts z"][axis],
                    value: 0.0,
                    allowed: ">= 1",
                });
            }
        }
        let n = counts[0]
            .checked_mul(counts[1])
            .and_then(|v| v.checked_mul(counts[2]))
            .unwrap_or(usize::MAX);
        if n >= u32::MAX as usize {
            return Err(CouplingError::OutOfRange {
                field: "grid cell count",
                value: n as f64,
                allowed: "< 2^32",
            });
        }
        if fluid_fraction.len() != n {
            return Err(CouplingError::LengthMismatch {
                field: "fluid_fraction",
                got: fluid_fraction.len(),
                expected: n,
            });
        }
        check_fractions(&fluid_fraction)?;
        let nearest_fluid = nearest_fluid_table(counts, &fluid_fraction)?;
        Ok(Self {
            origin,
            frame_origin: origin,
            offset: [0; 3],
            dx,
            counts,
            fluid_fraction,
            nearest_fluid,
        })
    }

    /// The window `cells` of this grid (a box of its cells): the same cells (fractions,
    /// nearest fluid cells), its own indices from 0, and positions turned into cells in this
    /// grid's frame, so that stencils on the window are bitwise those on this grid wherever
    /// they lie inside it. A window cell whose nearest fluid cell lies outside the window has
    /// none in it ([`CouplingGrid::nearest_fluid_cell`]); a particle centred there is refused
    /// by the stencil ([`crate::kernel::stencil`]: widen the window, as
    /// [`crate::window::WindowPlanner`] does).
    ///
    /// # Errors
    /// [`CouplingError::OutOfRange`] for an empty or out-of-grid box.
    pub fn window(&self, cells: &CellBox) -> Result<Self> {
        check_box(cells, self.counts)?;
        let counts = cells.dims();
        let n: usize = counts.iter().product();
        let mut fluid_fraction = Vec::with_capacity(n);
        let mut nearest_fluid = Vec::with_capacity(n);
        let window_index = |t: usize| -> u32 {
            let c = self.ijk(t);
            match (0..3).all(|a| (cells.lo[a]..cells.hi[a]).contains(&c[a])) {
                true => {
                    let l: [usize; 3] = std::array::from_fn(|a| c[a] - cells.lo[a]);
                    (l[0] + counts[0] * (l[1] + counts[1] * l[2])) as u32
                }
                false => OUTSIDE,
            }
        };
        for (start, len) in cells.runs(self.counts) {
            fluid_fraction.extend_from_slice(&self.fluid_fraction[start..start + len]);
            for &t in &self.nearest_fluid[start..start + len] {
                nearest_fluid.push(match t {
                    OUTSIDE => OUTSIDE,
                    t => window_index(t as usize),
                });
            }
        }
        let offset: [usize; 3] = std::array::from_fn(|a| self.offset[a] + cells.lo[a]);
        let origin = std::array::from_fn(|a| self.frame_origin[a] + offset[a] as f64 * self.dx);
        Ok(Self {
            origin,
            frame_origin: self.frame_origin,
            offset,
            dx: self.dx,
            counts,
            fluid_fraction,
            nearest_fluid,
        })
    }

    /// The window `cells` of a whole grid (`frame`: its lower corner, cell edge and cells)
    /// from the parts [`CouplingGrid::window`] gave another process: the window's fluid
    /// fractions and its table of nearest fluid cells ([`CouplingGrid::nearest_fluid_table`]).
    /// The same grid as `window` made there, value for value.
    ///
    /// # Errors
    /// [`CouplingError::OutOfRange`] for an empty or out-of-grid box, a bad fraction or a
    /// nearest fluid cell that is neither outside nor a fluid cell of the window;
    /// [`CouplingError::LengthMismatch`] for parts of another size than the box.
    pub fn window_from_parts(
        frame: &GridSpec,
        cells: &CellBox,
        fluid_fraction: Vec<f64>,
        nearest_fluid: Vec<u32>,
    ) -> Result<Self> {
        check_box(cells, frame.counts)?;
        let n = cells.n_cells();
        for (field, got) in [
            ("window fluid_fraction", fluid_fraction.len()),
            ("window nearest_fluid", nearest_fluid.len()),
        ] {
            if got != n {
                return Err(CouplingError::LengthMismatch {
                    field,
                    got,
                    expected: n,
                });
            }
        }
        check_fractions(&fluid_fraction)?;
        let bad = nearest_fluid.iter().position(|&t| {
            t != OUTSIDE && !fluid_fraction.get(t as usize).is_some_and(|&f| f > 0.0)
        });
        if let Some(bad) = bad {
            return Err(CouplingError::OutOfRange {
                field: "window nearest_fluid (first bad cell)",
                value: nearest_fluid[bad] as f64,
                allowed: "a fluid cell of the window, or outside it",
            });
        }
        let (offset, dx) = (cells.lo, frame.dx);
        Ok(Self {
            origin: std::array::from_fn(|a| frame.origin[a] + offset[a] as f64 * dx),
            frame_origin: frame.origin,
            offset,
            dx,
            counts: cells.dims(),
            fluid_fraction,
            nearest_fluid,
        })
    }

    /// Per cell: itself if it holds fluid, else its nearest fluid cell (indices of this
    /// grid; `u32::MAX` in a window where that cell lies outside it): the part of a window
    /// [`CouplingGrid::window_from_parts`] takes with the fractions.
    pub fn nearest_fluid_table(&self) -> &[u32] {
        &self.nearest_fluid
    }

    /// The lower corner of the whole grid this one is a window of (its own origin for a
    /// whole grid), m: positions become cells relative to it.
    pub fn frame_origin(&self) -> [f64; 3] {
        self.frame_origin
    }

    /// Cells of the whole grid before this window's cell (0, 0, 0), per axis (0 for a whole
    /// grid).
    pub fn offset(&self) -> [usize; 3] {
        self.offset
    }

    /// A grid whose every cell is full fluid (fraction 1).
    ///
    /// # Errors
    /// As [`CouplingGrid::new`].
    pub fn all_fluid(origin: [f64; 3], dx: f64, counts: [usize; 3]) -> Result<Self> {
        let n = counts.iter().product();
        Self::new(origin, dx, counts, vec![1.0; n])
    }

    /// Lower corner of cell (0, 0, 0) (m).
    pub fn origin(&self) -> [f64; 3] {
        self.origin
    }

    /// Cell edge length (m).
    pub fn dx(&self) -> f64 {
        self.dx
    }

    /// Cells along x, y, z.
    pub fn counts(&self) -> [usize; 3] {
        self.counts
    }

    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        self.fluid_fraction.len()
    }

    /// Fluid volume fraction per cell (dimensionless), indexed as in the module doc.
    pub fn fluid_fraction(&self) -> &[f64] {
        &self.fluid_fraction
    }

    /// Volume of one whole cell, `dx^3` (m^3).
    pub fn cell_volume(&self) -> f64 {
        self.dx * self.dx * self.dx
    }

    /// Fluid volume of cell `idx`, `fluid_fraction * dx^3` (m^3).
    pub fn fluid_volume(&self, idx: usize) -> f64 {
        self.fluid_fraction[idx] * self.cell_volume()
    }

    /// Linear index of cell `(i, j, k)` (x fastest).
    #[inline]
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.counts[0] * (j + self.counts[1] * k)
    }

    /// `(i, j, k)` of linear index `idx`.
    #[inline]
    pub fn ijk(&self, idx: usize) -> [usize; 3] {
        let nx = self.counts[0];
        let ny = self.counts[1];
        [idx % nx, (idx / nx) % ny, idx / (nx * ny)]
    }

    /// Centre of cell `(i, j, k)` (m).
    pub fn cell_centre(&self, i: usize, j: usize, k: usize) -> [f64; 3] {
        let o = self.frame_origin;
        let c = [i, j, k];
        std::array::from_fn(|a| o[a] + ((c[a] + self.offset[a]) as f64 + 0.5) * self.dx)
    }

    /// The cell that holds point `x` (m), clamped into the grid for points outside it.
    pub fn cell_of(&self, x: [f64; 3]) -> [usize; 3] {
        cell_in_frame(self.frame_origin, self.dx, self.offset, self.counts, x)
    }

    /// Whether point `x` (m) lies inside the grid's bounding box.
    pub fn contains(&self, x: [f64; 3]) -> bool {
        (0..3).all(|a| {
            let s = (x[a] - self.frame_origin[a]) / self.dx - self.offset[a] as f64;
            s >= 0.0 && s <= self.counts[a] as f64
        })
    }

    /// Whether cell `idx` holds any fluid.
    #[inline]
    pub fn is_fluid(&self, idx: usize) -> bool {
        self.fluid_fraction[idx] > 0.0
    }

    /// Cell `idx` itself if it holds fluid, else the nearest fluid cell (6-connected
    /// breadth-first distance; ties broken by the search order, deterministic); `None` in a
    /// window ([`CouplingGrid::window`]) whose cell `idx` has its nearest fluid cell outside
    /// the window.
    #[inline]
    pub fn nearest_fluid_cell(&self, idx: usize) -> Option<usize> {
        match self.nearest_fluid[idx] {
            OUTSIDE => None,
            t => Some(t as usize),
        }
    }

    /// Total fluid volume of the grid (m^3).
    pub fn total_fluid_volume(&self) -> f64 {
        self.fluid_fraction.iter().sum::<f64>() * self.cell_volume()
    }
}

/// The cell of the whole grid `frame` that holds point `x` (m), clamped into the grid for
/// points outside it: bitwise the cell [`CouplingGrid::cell_of`] gives on that grid.
pub fn whole_cell_of(frame: &GridSpec, x: [f64; 3]) -> [usize; 3] {
    cell_in_frame(frame.origin, frame.dx, [0; 3], frame.counts, x)
}

/// The cell holding `x` (m) of a grid of `counts` cells that starts `offset` cells into a
/// whole grid with lower corner `frame_origin` (m) and cell edge `dx` (m), clamped into it.
fn cell_in_frame(
    frame_origin: [f64; 3],
    dx: f64,
    offset: [usize; 3],
    counts: [usize; 3],
    x: [f64; 3],
) -> [usize; 3] {
    std::array::from_fn(|a| {
        // in the whole grid's frame, then clamped into this window
        let s = ((x[a] - frame_origin[a]) / dx).floor() - offset[a] as f64;
        if s.is_nan() || s < 0.0 {
            0
        } else {
            (s as usize).min(counts[a] - 1)
        }
    })
}

/// Refuses a box of cells that is empty or reaches past a grid of `counts` cells.
fn check_box(cells: &CellBox, counts: [usize; 3]) -> Result<()> {
    match cells.fits(counts) {
        false => Err(CouplingError::OutOfRange {
            field: "window cells (lo, hi) along an axis",
            value: cells.n_cells() as f64,
            allowed: "lo < hi <= the grid's cells along every axis",
        }),
        true => Ok(()),
    }
}

/// Refuses a fluid fraction outside [0, 1], naming the first bad cell's value.
fn check_fractions(fluid_fraction: &[f64]) -> Result<()> {
    match fluid_fraction
        .iter()
        .position(|f| !(f.is_finite() && (0.0..=1.0).contains(f)))
    {
        Some(bad) => Err(CouplingError::OutOfRange {
            field: "fluid_fraction (first bad cell)",
            value: fluid_fraction[bad],
            allowed: "[0, 1]",
        }),
        None => Ok(()),
    }
}

/// Multi-source breadth-first search from every fluid cell over the 6-connected grid.
fn nearest_fluid_table(counts: [usize; 3], frac: &[f64]) -> Result<Vec<u32>> {
    let n = frac.len();
    let mut table = vec![u32::MAX; n];
    let mut queue = VecDeque::new();
    for (idx, &f) in frac.iter().enumerate() {
        if f > 0.0 {
            table[idx] = idx as u32;
            queue.push_back(idx);
        }
    }
    if queue.is_empty() {
        return Err(CouplingError::NoFluidCell);
    }
    let [nx, ny, nz] = counts;
    while let Some(idx) = queue.pop_front() {
        let (i, j, k) = (idx % nx, (idx / nx) % ny, idx / (nx * ny));
        let src = table[idx];
        let mut visit = |m: usize| {
            if table[m] == u32::MAX {
                table[m] = src;
                queue.push_back(m);
            }
        };
        if i > 0 {
            visit(idx - 1);
        }
        if i + 1 < nx {
            visit(idx + 1);
        }
        if j > 0 {
            visit(idx - nx);
        }
        if j + 1 < ny {
            visit(idx + nx);
        }
        if k > 0 {
            visit(idx - nx * ny);
        }
        if k + 1 < nz {
            visit(idx + nx * ny);
        }
    }
    Ok(table)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_round_trip() {
        let g = CouplingGrid::all_fluid([0.0; 3], 0.1, [3, 4, 5]).unwrap();
        for idx in 0..g.n_cells() {
            let [i, j, k] = g.ijk(idx);
            assert_eq!(g.index(i, j, k), idx);
        }
    }

    #[test]
    fn rejects_bad_inputs() {
        assert!(matches!(
            CouplingGrid::new([0.0; 3], -1.0, [1, 1, 1], vec![1.0]),
            Err(CouplingError::OutOfRange { .. })
        ));
        assert!(matches!(
            CouplingGrid::new([0.0; 3], 1.0, [2, 1, 1], vec![1.0]),
            Err(CouplingError::LengthMismatch { .. })
        ));
        assert!(matches!(
            CouplingGrid::new([0.0; 3], 1.0, [1, 1, 1], vec![1.5]),
            Err(CouplingError::OutOfRange { .. })
        ));
        assert!(matches!(
            CouplingGrid::new([0.0; 3], 1.0, [2, 1, 1], vec![0.0, 0.0]),
            Err(CouplingError::NoFluidCell)
        ));
    }

    #[test]
    fn nearest_fluid_is_fluid_and_close() {
        // Fluid only in the cell column i = 0.
        let counts = [4, 3, 2];
        let n = 24;
        let mut f = vec![0.0; n];
        let g0 = CouplingGrid::all_fluid([0.0; 3], 1.0, counts).unwrap();
        for (idx, v) in f.iter_mut().enumerate() {
            if g0.ijk(idx)[0] == 0 {
                *v = 0.5;
            }
        }
        let g = CouplingGrid::new([0.0; 3], 1.0, counts, f).unwrap();
        for idx in 0..n {
            let m = g
                .nearest_fluid_cell(idx)
                .expect("a whole grid's cell has one");
            assert!(g.is_fluid(m));
            let [_, j, k] = g.ijk(idx);
            assert_eq!(
                g.ijk(m),
                [0, j, k],
                "nearest fluid of a covered cell is in its own row"
            );
        }
    }
}
