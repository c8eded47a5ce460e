//! Windows of the coupling grid: boxes of cells [lo, hi) along each axis. A DEM rank that
//! holds only part of the bed deposits onto and interpolates from the window its particles'
//! stencils reach ([`WindowPlanner::covering`]) instead of the whole grid, and the cells are
//! owned (exchanged with the fluid side, their deposition finished) in boxes of a grid of
//! owners ([`owner_boxes`]: slabs of layers along one axis, or a Px x Py x Pz grid of boxes).
//! A window grid ([`CouplingGrid::window`]) turns positions into cells in the whole grid's
//! frame, so its stencils, and hence its deposited sums and interpolated values, are bitwise
//! those of the whole grid on the window's cells; [`CellBox::extract`] and
//! [`CellBox::add_into`] move field blocks between a box and the whole grid.

use crate::deposit::SLAB;
use crate::error::{CouplingError, Result};
use crate::grid::{whole_cell_of, CouplingGrid};
use crate::kernel::MAX_REACH_CELLS;
use crate::session::GridSpec;

/// Window edges are multiples of this many layers: along z, a multiple of two deposition slabs
/// keeps the slabs' parity and so the order in which each cell receives its particles' weights
/// (the window's sums are then bitwise the whole grid's); along every axis it also keeps a
/// window unchanged while its particles move a little.
pub const SNAP_LAYERS: usize = 2 * SLAB;

/// The cells [lo[a], hi[a]) along each axis a (0 = x, 1 = y, 2 = z) of a grid: a window, or
/// the cells a rank owns. Empty when any axis has no layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CellBox {
    /// First cell along each axis.
    pub lo: [usize; 3],
    /// One past the last cell along each axis.
    pub hi: [usize; 3],
}

impl CellBox {
    /// Every cell of a grid of `counts` cells.
    pub fn whole(counts: [usize; 3]) -> Self {
        CellBox {
            lo: [0; 3],
            hi: counts,
        }
    }

    /// Cells along each axis.
    pub fn dims(&self) -> [usize; 3] {
        std::array::from_fn(|a| self.hi[a].saturating_sub(self.lo[a]))
    }

    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        self.dims().iter().product()
    }

    /// Whether the box holds no cell.
    pub fn is_empty(&self) -> bool {
        self.n_cells() == 0
    }

    /// The cells both hold (empty, at `self.lo`, when none).
    pub fn intersect(&self, other: &CellBox) -> CellBox {
        let lo: [usize; 3] = std::array::from_fn(|a| self.lo[a].max(other.lo[a]));
        let hi: [usize; 3] = std::array::from_fn(|a| self.hi[a].min(other.hi[a]));
        match (0..3).all(|a| lo[a] < hi[a]) {
            true => CellBox { lo, hi },
            false => CellBox {
                lo: self.lo,
                hi: self.lo,
            },
        }
    }

    /// This box counted from cell `base` (a box that starts there), which must not lie past
    /// `self.lo` on any axis.
    pub fn from_base(&self, base: [usize; 3]) -> CellBox {
        CellBox {
            lo: std::array::from_fn(|a| self.lo[a] - base[a]),
            hi: std::array::from_fn(|a| self.hi[a] - base[a]),
        }
    }

    /// The geometry of this box of the grid `spec` as a grid of its own (origin at the box's
    /// lower corner, m).
    pub fn spec_of(&self, spec: &GridSpec) -> GridSpec {
        GridSpec {
            origin: std::array::from_fn(|a| spec.origin[a] + self.lo[a] as f64 * spec.dx),
            dx: spec.dx,
            counts: self.dims(),
        }
    }

    /// The runs of consecutive cell indices of a grid of `counts` cells that make up this
    /// box, in the box's own index order (x fastest): `(first index, length)`. A box that
    /// spans the grid along x (and y) is a run per z-y row (per z layer, or one run).
    pub fn runs(&self, counts: [usize; 3]) -> impl Iterator<Item = (usize, usize)> {
        let [nx, ny, _] = counts;
        let (lo, hi, d) = (self.lo, self.hi, self.dims());
        let full_x = lo[0] == 0 && hi[0] == nx;
        let full_xy = full_x && lo[1] == 0 && hi[1] == ny;
        let (ks, js, len) = match (self.is_empty(), full_xy, full_x) {
            (true, _, _) => (0..0, 0..0, 0),
            (false, true, _) => (lo[2]..lo[2] + 1, 0..1, nx * ny * d[2]),
            (false, false, true) => (lo[2]..hi[2], lo[1]..lo[1] + 1, nx * d[1]),
            _ => (lo[2]..hi[2], lo[1]..hi[1], d[0]),
        };
        ks.flat_map(move |k| js.clone().map(move |j| (lo[0] + nx * (j + ny * k), len)))
    }

    /// The box's part of `whole`, field blocks of a grid of `counts` cells one after the
    /// other (component-major, as in the protocol), into `out` (overwritten): the same blocks
    /// of the box's cells.
    pub fn extract(&self, counts: [usize; 3], whole: &[f64], out: &mut Vec<f64>) {
        let n: usize = counts.iter().product();
        out.clear();
        for block in whole.chunks_exact(n) {
            for (start, len) in self.runs(counts) {
                out.extend_from_slice(&block[start..start + len]);
            }
        }
    }

    /// Adds the box's blocks `part` (as [`CellBox::extract`] gives them) onto the same cells
    /// of `whole` (the blocks of a grid of `counts` cells).
    ///
    /// # Panics
    /// When the lengths do not match the box.
    pub fn add_into(&self, counts: [usize; 3], part: &[f64], whole: &mut [f64]) {
        let (n, m) = (counts.iter().product::<usize>(), self.n_cells());
        assert_eq!(whole.len() / n, part.len() / m, "blocks of one layout");
        for (block, mine) in whole.chunks_exact_mut(n).zip(part.chunks_exact(m)) {
            let mut at = 0;
            for (start, len) in self.runs(counts) {
                for (w, x) in block[start..start + len]
                    .iter_mut()
                    .zip(&mine[at..at + len])
                {
                    *w += x;
                }
                at += len;
            }
        }
    }
}

/// A grid of its own of the cells of `cells` of `grid` (origin at the box's lower corner, the
/// same fractions, nearest fluid cells sought among these cells only): where the owner of
/// those cells finishes their deposition ([`crate::Depositor::finish`]). Its fields are
/// bitwise the whole grid's finish on those cells when none of the whole grid's cells is
/// overfull; the excess of an overfull cell is redistributed among the box's cells only.
///
/// # Errors
/// An empty box, or a box without a fluid cell ([`CouplingGrid::new`]).
pub fn grid_of(grid: &CouplingGrid, cells: &CellBox) -> Result<CouplingGrid> {
    if cells.is_empty() {
        return Err(CouplingError::OutOfRange {
            field: "cells of a part of the grid",
            value: 0.0,
            allowed: "at least one cell",
        });
    }
    let spec = cells.spec_of(&GridSpec {
        origin: grid.origin(),
        dx: grid.dx(),
        counts: grid.counts(),
    });
    let mut fractions = Vec::new();
    cells.extract(grid.counts(), grid.fluid_fraction(), &mut fractions);
    CouplingGrid::new(spec.origin, spec.dx, spec.counts, fractions)
}

/// The bounds of `n` layers split into `parts` blocks of (nearly) equal thickness: `parts + 1`
/// values rising from 0 to `n` (equal values where a block is empty, `parts > n`).
pub fn equal_cuts(n: usize, parts: usize) -> Vec<usize> {
    (0..=parts).map(|p| p * n / parts).collect()
}

/// The boxes of the grid of owners with the layer bounds `cuts` along each axis (each as
/// [`equal_cuts`] gives them), in rank order: rank r = ix + Px (iy + Py iz), as the DEM
/// ranks' grid of boxes numbers its boxes.
pub fn boxes_of(cuts: &[Vec<usize>; 3]) -> Vec<CellBox> {
    let shape: [usize; 3] = std::array::from_fn(|a| cuts[a].len().saturating_sub(1));
    let mut out = Vec::with_capacity(shape.iter().product());
    for iz in 0..shape[2] {
        for iy in 0..shape[1] {
            for ix in 0..shape[0] {
                let i = [ix, iy, iz];
                out.push(CellBox {
                    lo: std::array::from_fn(|a| cuts[a][i[a]]),
                    hi: std::array::from_fn(|a| cuts[a][i[a] + 1]),
                });
            }
        }
    }
    out
}

/// The shape (owners along x, y, z) of the grid of owners of `ranks` DEM ranks that each
/// exchange their own cells of a grid of `counts` cells: `grid` when given (a Px x Py x Pz
/// grid of boxes, as the DEM ranks' `--grid`), else slabs along [`cut_axis`].
///
/// # Errors
/// A `grid` whose product is not `ranks`.
pub fn owner_shape(
    counts: [usize; 3],
    ranks: usize,
    grid: Option<[usize; 3]>,
) -> Result<[usize; 3]> {
    match grid {
        Some(g) if g.iter().product::<usize>() != ranks => Err(CouplingError::OutOfRange {
            field: "grid of cell owners (product of its counts)",
            value: g.iter().product::<usize>() as f64,
            allowed: "the number of DEM ranks",
        }),
        Some(g) => Ok(g),
        None => {
            let mut s = [1; 3];
            s[cut_axis(counts)] = ranks;
            Ok(s)
        }
    }
}

/// The layer bounds along each axis of the grid of owners of shape `shape` on a grid of
/// `counts` cells: equal blocks ([`equal_cuts`]) along every axis.
pub fn owner_cuts(counts: [usize; 3], shape: [usize; 3]) -> [Vec<usize>; 3] {
    std::array::from_fn(|a| equal_cuts(counts[a], shape[a]))
}

/// The cells each DEM rank owns when every rank exchanges its own cells with the fluid side:
/// the boxes of the grid of owners of shape `shape` ([`owner_shape`]), in rank order. The
/// DEM side, the native fluid side and the OpenFOAM case generator all cut by this.
pub fn owner_boxes(counts: [usize; 3], shape: [usize; 3]) -> Vec<CellBox> {
    boxes_of(&owner_cuts(counts, shape))
}

/// The horizontal axis (x or z; y is the vertical of the scenes, up from the distributor) of
/// a grid of `counts` cells with the more cells (x on a tie): the axis along which DEM ranks
/// on slabs that each exchange their own cells cut the grid and the bed. Cutting across the
/// height would give the upper ranks the freeboard's cells and few particles; across the
/// width, equal blocks of cells hold alike shares of a bed that fills the width.
pub fn cut_axis(counts: [usize; 3]) -> usize {
    if counts[2] > counts[0] {
        2
    } else {
        0
    }
}

/// Parses a grid of ranks `PxxPyxPz` (for example `2x2x1`: ranks along x, y and z), the form
/// of every `--grid` option (the DEM ranks' boxes, the cell owners').
///
/// # Errors
/// A text naming the option, the text and the allowed form.
pub fn parse_shape(text: &str) -> std::result::Result<[usize; 3], String> {
    let parts: Vec<Option<usize>> = text
        .split('x')
        .map(|s| s.trim().parse::<usize>().ok().filter(|&n| n > 0))
        .collect();
    match parts[..] {
        [Some(a), Some(b), Some(c)] => Ok([a, b, c]),
        _ => Err(format!(
            "--grid is {text:?}; allowed: three positive rank counts along x, y and z as PxxPyxPz \
             (for example 2x2x1)"
        )),
    }
}

/// The run name of the channels of the fluid side's box `pair` of cells (its processor or
/// paired rank `pair`) and the DEM rank that owns it (`RUN_rP`).
pub fn pair_run_name(run: &str, pair: usize) -> String {
    format!("{run}_r{pair}")
}

/// The DEM rank that exchanges each of `boxes` boxes of cells (slabs along one axis, in
/// order) when `boxes` fluid processors pair with `ranks` DEM ranks: box j goes to rank
/// floor(j R / B). With fewer boxes than ranks that is the first of the DEM slabs that equal
/// cuts would place in slab j; with more, every rank gets adjacent boxes (at least one);
/// with as many, every rank its own.
pub fn box_owners(boxes: usize, ranks: usize) -> Vec<usize> {
    (0..boxes).map(|j| j * ranks / boxes.max(1)).collect()
}

/// The DEM rank that exchanges each box of a grid of fluid boxes of shape `fluid` (the boxes
/// in [`owner_boxes`]'s order) when the DEM ranks' cells are owned in a grid of shape
/// `ranks` (rank ix + Px (iy + Py iz)): along each axis, fluid layer j of F goes to rank
/// layer floor(j P / F) ([`box_owners`] per axis). The boxes a rank gets make one box (a run
/// of adjacent layers along each axis); with fewer fluid layers than rank layers along an
/// axis, the ranks past the first of each share get none.
pub fn grid_box_owners(fluid: [usize; 3], ranks: [usize; 3]) -> Vec<usize> {
    let per_axis: [Vec<usize>; 3] = std::array::from_fn(|a| box_owners(fluid[a], ranks[a]));
    let mut out = Vec::with_capacity(fluid.iter().product());
    for &iz in &per_axis[2] {
        for &iy in &per_axis[1] {
            for &ix in &per_axis[0] {
                out.push(ix + ranks[0] * (iy + ranks[1] * iz));
            }
        }
    }
    out
}

/// Finds the window a set of particles needs on a grid: along each axis, every layer their
/// stencils reach and every layer holding the nearest fluid cell of a cell in their layers
/// (where a particle whose stencil holds no fluid goes), snapped outwards to [`SNAP_LAYERS`].
#[derive(Debug, Clone)]
pub struct WindowPlanner {
    /// The whole grid's lower corner, cell edge and cells.
    frame: GridSpec,
    /// Per axis, per layer: the lowest layer holding the nearest fluid cell of one of its
    /// cells.
    target_lo: [Vec<usize>; 3],
    /// Per axis, per layer: the highest such layer.
    target_hi: [Vec<usize>; 3],
}

impl WindowPlanner {
    /// The planner of windows of the whole grid `grid` (one pass over the grid).
    pub fn new(grid: &CouplingGrid) -> Self {
        let counts = grid.counts();
        let mut target_lo: [Vec<usize>; 3] = std::array::from_fn(|a| (0..counts[a]).collect());
        let mut target_hi = target_lo.clone();
        for idx in 0..grid.n_cells() {
            // every cell of a whole grid has a nearest fluid cell
            let Some(t) = grid.nearest_fluid_cell(idx) else {
                continue;
            };
            let (c, t) = (grid.ijk(idx), grid.ijk(t));
            for a in 0..3 {
                target_lo[a][c[a]] = target_lo[a][c[a]].min(t[a]);
                target_hi[a][c[a]] = target_hi[a][c[a]].max(t[a]);
            }
        }
        WindowPlanner {
            frame: GridSpec {
                origin: grid.origin(),
                dx: grid.dx(),
                counts,
            },
            target_lo,
            target_hi,
        }
    }

    /// The whole grid's lower corner (m), cell edge (m) and cells.
    pub fn frame(&self) -> &GridSpec {
        &self.frame
    }

    /// The planner's layer tables, for [`WindowPlanner::from_layers`] on another process:
    /// per axis its lowest then its highest target layers (2 (nx + ny + nz) values).
    pub fn layers(&self) -> Vec<usize> {
        (0..3)
            .flat_map(|a| self.target_lo[a].iter().chain(&self.target_hi[a]))
            .copied()
            .collect()
    }

    /// The planner of the whole grid `frame` from the layer tables `layers` that
    /// [`WindowPlanner::layers`] gave on another process: the same planner.
    ///
    /// # Errors
    /// [`CouplingError::LengthMismatch`] for tables of another size than the grid's layers;
    /// [`CouplingError::OutOfRange`] for a target layer outside its axis.
    pub fn from_layers(frame: GridSpec, layers: &[usize]) -> Result<Self> {
        let n = frame.counts;
        let expected = 2 * n.iter().sum::<usize>();
        if layers.len() != expected {
            return Err(CouplingError::LengthMismatch {
                field: "window planner layers",
                got: layers.len(),
                expected,
            });
        }
        let (mut lo, mut hi): ([Vec<usize>; 3], [Vec<usize>; 3]) = Default::default();
        let mut rest = layers;
        for a in 0..3 {
            let (l, r) = rest.split_at(n[a]);
            let (h, r) = r.split_at(n[a]);
            if let Some(&bad) = l.iter().chain(h).find(|&&t| t >= n[a]) {
                return Err(CouplingError::OutOfRange {
                    field: "window planner target layer",
                    value: bad as f64,
                    allowed: "below the grid's layers along its axis",
                });
            }
            (lo[a], hi[a], rest) = (l.to_vec(), h.to_vec(), r);
        }
        Ok(WindowPlanner {
            frame,
            target_lo: lo,
            target_hi: hi,
        })
    }

    /// The window of the whole grid that every stencil of particles centred at `positions`
    /// (m) lies in, with the nearest fluid cells of their centre cells; a single snapped
    /// block at the grid's lower corner when there are no particles.
    pub fn covering(&self, positions: &[[f64; 3]]) -> CellBox {
        let n = self.frame.counts;
        let cell_of = |x: &[f64; 3]| whole_cell_of(&self.frame, *x);
        let (lo, hi) =
            positions
                .iter()
                .map(cell_of)
                .fold(([usize::MAX; 3], [0; 3]), |(lo, hi), c| {
                    (
                        std::array::from_fn(|a| lo[a].min(c[a])),
                        std::array::from_fn(|a| hi[a].max(c[a])),
                    )
                });
        if positions.is_empty() {
            return CellBox {
                lo: [0; 3],
                hi: n.map(|c| SNAP_LAYERS.min(c)),
            };
        }
        let mut b = CellBox::default();
        for a in 0..3 {
            let mut first = lo[a].saturating_sub(MAX_REACH_CELLS);
            let mut last = (hi[a] + MAX_REACH_CELLS).min(n[a] - 1);
            for l in lo[a]..=hi[a] {
                first = first.min(self.target_lo[a][l]);
                last = last.max(self.target_hi[a][l]);
            }
            b.lo[a] = first / SNAP_LAYERS * SNAP_LAYERS;
            b.hi[a] = ((last + 1).div_ceil(SNAP_LAYERS) * SNAP_LAYERS).min(n[a]);
        }
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deposit::{DepositOptions, Depositor, DragWeights, Particles};
    use crate::fields::DemFields;
    use crate::kernel::{stencil, Kernel, Stencil};

    /// A grid with a covered block (fraction 0), cut cells (fraction 0.3) and full cells, so
    /// that windows meet every kind of cell and relocations happen.
    fn walled_grid() -> CouplingGrid {
        let counts = [36, 64, 70];
        let g0 = CouplingGrid::all_fluid([0.01, -0.02, 0.003], 0.002, counts).unwrap();
        let f = (0..g0.n_cells())
            .map(|idx| {
                let [i, j, k] = g0.ijk(idx);
                if i < 12 && (20..44).contains(&j) {
                    0.0
                } else if i == 12 || k % 11 == 0 {
                    0.3
                } else {
                    1.0
                }
            })
            .collect();
        CouplingGrid::new(g0.origin(), g0.dx(), counts, f).unwrap()
    }

    /// Pseudo-random positions over the grid (some inside the covered block: relocated).
    fn positions(g: &CouplingGrid, n: usize) -> Vec<[f64; 3]> {
        let mut s = 0.2718f64;
        let ext = g.counts().map(|c| c as f64 * g.dx());
        (0..n)
            .map(|_| {
                std::array::from_fn(|a| {
                    s = (s * 3.97 * (1.0 - s)).clamp(1e-9, 1.0 - 1e-9);
                    g.origin()[a] + ext[a] * s
                })
            })
            .collect()
    }

    /// Radii (all `r`, m), velocities and beta_p of beads at `xs`, made up from the positions.
    fn bead_state(xs: &[[f64; 3]], r: f64) -> (Vec<f64>, Vec<[f64; 3]>, Vec<f64>) {
        (
            vec![r; xs.len()],
            xs.iter().map(|x| [x[1], -x[0], 0.3]).collect(),
            xs.iter().map(|x| 1e4 * (1.0 + x[2])).collect(),
        )
    }

    /// The raw sums `raw` of grid `g` finished there, with the finish's report.
    fn finished(
        g: &CouplingGrid,
        raw: &[f64],
        opts: &DepositOptions,
    ) -> (DemFields, crate::DepositionReport) {
        let mut fields = DemFields::new(g.n_cells());
        fields.as_mut_slice().copy_from_slice(raw);
        let mut rep = crate::DepositionReport::default();
        Depositor::new(g)
            .finish(g, opts, &mut fields, &mut rep)
            .unwrap();
        (fields, rep)
    }

    /// The deposition's view of beads.
    fn particles<'a>(
        xs: &'a [[f64; 3]],
        r: &'a [f64],
        u: &'a [[f64; 3]],
        beta: &'a [f64],
    ) -> Particles<'a> {
        Particles {
            positions: xs,
            radii: r,
            velocities: u,
            beta: DragWeights::Beta(beta),
        }
    }

    /// The layers [lo, hi) along `axis` of a grid of `counts` cells, with every cell of the
    /// other two axes (a slab).
    fn layers(counts: [usize; 3], axis: usize, lo: usize, hi: usize) -> CellBox {
        let mut b = CellBox::whole(counts);
        b.lo[axis] = lo;
        b.hi[axis] = hi;
        b
    }

    /// The indices of the whole grid's cells of a box, in the box's order.
    fn whole_index(g: &CouplingGrid, b: &CellBox) -> Vec<usize> {
        b.runs(g.counts()).flat_map(|(s, n)| s..s + n).collect()
    }

    /// Boxes of every shape the runs distinguish: slabs along each axis (whole in x, in x
    /// and y, or neither) and a box that is whole along no axis.
    fn boxes(counts: [usize; 3]) -> Vec<CellBox> {
        let mut out: Vec<CellBox> = (0..3).map(|a| layers(counts, a, 2, 7)).collect();
        out.push(CellBox {
            lo: [3, 10, 4],
            hi: [20, 30, 33],
        });
        out
    }

    #[test]
    fn extract_and_add_move_the_boxes_cells() {
        let g = walled_grid();
        let n = g.n_cells();
        let whole: Vec<f64> = (0..2 * n).map(|i| i as f64 * 0.5).collect();
        for b in boxes(g.counts()) {
            let inside = |c: usize| (0..3).all(|a| (b.lo[a]..b.hi[a]).contains(&g.ijk(c)[a]));
            let idx = whole_index(&g, &b);
            assert_eq!(idx.len(), b.n_cells());
            let mut sorted = idx.clone();
            sorted.sort_unstable();
            assert_eq!(sorted, idx, "the box's own order is the grid's");
            assert!(idx.iter().all(|&c| inside(c)), "{b:?}");
            let mut part = Vec::new();
            b.extract(g.counts(), &whole, &mut part);
            let m = idx.len();
            for (w, &c) in idx.iter().enumerate() {
                assert_eq!(part[w], whole[c]);
                assert_eq!(part[m + w], whole[n + c]);
            }
            let mut sum = vec![1.0; 2 * n];
            b.add_into(g.counts(), &part, &mut sum);
            for c in 0..n {
                assert_eq!(sum[c], 1.0 + if inside(c) { whole[c] } else { 0.0 });
            }
        }
    }

    /// The particles of `xs` inside the fractions [0.4, 0.7) of the grid's extent along
    /// `axes` (as a rank of slabs or of a grid of boxes holds them).
    fn in_part(g: &CouplingGrid, xs: &[[f64; 3]], axes: &[usize]) -> Vec<[f64; 3]> {
        let inside = |x: &[f64; 3]| {
            axes.iter().all(|&a| {
                let ext = g.counts()[a] as f64 * g.dx();
                (g.origin()[a] + 0.4 * ext..g.origin()[a] + 0.7 * ext).contains(&x[a])
            })
        };
        xs.iter().copied().filter(inside).collect()
    }

    /// The parts of the grid a rank may hold: a slab along each axis, and a box cut along x
    /// and z.
    const PARTS: [&[usize]; 4] = [&[0], &[1], &[2], &[0, 2]];

    /// On a window that covers them, every particle's stencil is the whole grid's, bit for
    /// bit (same cells, same weights, same relocations), for each kernel, on slabs and boxes.
    #[test]
    fn stencils_on_a_window_are_the_whole_grids() {
        let g = walled_grid();
        let xs = positions(&g, 3000);
        let kernels = [
            Kernel::Trilinear,
            Kernel::Centroid,
            Kernel::Cube {
                half_width_factor: 3.0,
            },
        ];
        let mut relocated = 0;
        let planner = WindowPlanner::new(&g);
        for axes in PARTS {
            let mine = in_part(&g, &xs, axes);
            let b = planner.covering(&mine);
            assert!(b.n_cells() < g.n_cells(), "the window is a part: {b:?}");
            let w = g.window(&b).unwrap();
            let idx = whole_index(&g, &b);
            for kernel in kernels {
                let (mut sw, mut sg) = (Stencil::default(), Stencil::default());
                for x in &mine {
                    stencil(&g, kernel, *x, 0.0006, &mut sg).unwrap();
                    stencil(&w, kernel, *x, 0.0006, &mut sw).unwrap();
                    relocated += sg.relocated as usize;
                    assert_eq!(sw.relocated, sg.relocated);
                    let cells: Vec<usize> = sw.cells.iter().map(|&c| idx[c]).collect();
                    assert_eq!(cells, sg.cells, "cells at {x:?}");
                    assert_eq!(sw.weights, sg.weights, "weights at {x:?}");
                }
            }
        }
        assert!(relocated > 0, "some particles lie in the covered block");
    }

    /// A planner and a window sent to another process as their parts
    /// ([`WindowPlanner::layers`], [`CouplingGrid::fluid_fraction`] and
    /// [`CouplingGrid::nearest_fluid_table`]) are rebuilt there the same: the same coverings,
    /// the same cells, frame and tables; parts that do not fit the box are refused by name.
    #[test]
    fn a_planner_and_a_window_rebuilt_from_their_parts_are_the_same() {
        let g = walled_grid();
        let xs = positions(&g, 3000);
        let planner = WindowPlanner::new(&g);
        let frame = *planner.frame();
        let sent = WindowPlanner::from_layers(frame, &planner.layers()).unwrap();
        for axes in PARTS {
            let mine = in_part(&g, &xs, axes);
            let b = planner.covering(&mine);
            assert_eq!(sent.covering(&mine), b);
            let w = g.window(&b).unwrap();
            let (f, t) = (
                w.fluid_fraction().to_vec(),
                w.nearest_fluid_table().to_vec(),
            );
            let r = CouplingGrid::window_from_parts(&frame, &b, f, t).unwrap();
            assert_eq!(r.fluid_fraction(), w.fluid_fraction());
            assert_eq!(r.nearest_fluid_table(), w.nearest_fluid_table());
            assert_eq!(
                (r.origin(), r.frame_origin(), r.offset(), r.dx(), r.counts()),
                (w.origin(), w.frame_origin(), w.offset(), w.dx(), w.counts())
            );
            for x in &mine {
                assert_eq!(r.cell_of(*x), w.cell_of(*x));
            }
        }
        // the whole grid as a window: it holds the covered block
        let b = CellBox::whole(g.counts());
        let w = g.window(&b).unwrap();
        let (f, t) = (
            w.fluid_fraction().to_vec(),
            w.nearest_fluid_table().to_vec(),
        );
        let short = CouplingGrid::window_from_parts(&frame, &b, f[1..].to_vec(), t.clone());
        assert!(format!("{}", short.unwrap_err()).contains("window fluid_fraction"));
        // a covered cell named as its own nearest fluid cell
        let c = f.iter().position(|&v| v == 0.0).expect("a covered cell");
        let mut bad = t.clone();
        bad[c] = c as u32;
        let e = CouplingGrid::window_from_parts(&frame, &b, f.clone(), bad).unwrap_err();
        assert!(format!("{e}").contains("nearest_fluid"), "{e}");
        let past = CellBox {
            lo: [0; 3],
            hi: [frame.counts[0] + 1, 1, 1],
        };
        assert!(CouplingGrid::window_from_parts(&frame, &past, f, t).is_err());
        let e = WindowPlanner::from_layers(frame, &planner.layers()[1..])
            .err()
            .unwrap();
        assert!(format!("{e}").contains("window planner layers"), "{e}");
    }

    /// Deposited onto their window, a slab's or a box's particles give bitwise the sums the
    /// whole grid gets on those cells, and nothing elsewhere.
    #[test]
    fn deposition_on_a_window_is_the_whole_grids() {
        let g = walled_grid();
        let xs = positions(&g, 4000);
        let planner = WindowPlanner::new(&g);
        for axes in PARTS {
            let mine = in_part(&g, &xs, axes);
            let (r, u, beta) = bead_state(&mine, 0.0006);
            let p = particles(&mine, &r, &u, &beta);
            let opts = DepositOptions::default();
            let mut whole = DemFields::new(g.n_cells());
            Depositor::new(&g)
                .spread_sums(&g, &p, &opts, &mut whole)
                .unwrap();
            let b = planner.covering(&mine);
            let w = g.window(&b).unwrap();
            let mut part = DemFields::new(w.n_cells());
            Depositor::new(&w)
                .spread_sums(&w, &p, &opts, &mut part)
                .unwrap();
            let mut back = vec![0.0; whole.as_slice().len()];
            b.add_into(g.counts(), part.as_slice(), &mut back);
            assert_eq!(back, whole.as_slice(), "parts along {axes:?}, window {b:?}");
        }
    }

    /// Finished part by part on grids of their own (owned slabs or boxes of a grid of
    /// owners), the raw sums give bitwise the whole grid's fields on each part when nothing
    /// is overfull; with an overfull cell, a part redistributes among its own cells and
    /// keeps its solid volume.
    #[test]
    fn parts_finish_as_the_whole_grid() {
        let g = walled_grid();
        let xs = positions(&g, 5000);
        let (r, u, beta) = bead_state(&xs, 0.0001);
        let p = particles(&xs, &r, &u, &beta);
        let opts = DepositOptions::default();
        let mut raw = DemFields::new(g.n_cells());
        let mut dep = Depositor::new(&g);
        dep.spread_sums(&g, &p, &opts, &mut raw).unwrap();
        let mut whole = raw.clone();
        let mut report = crate::DepositionReport::default();
        dep.finish(&g, &opts, &mut whole, &mut report).unwrap();
        assert_eq!(report.overfull_cells, 0, "a loose fill");
        let counts = g.counts();
        let owners = [[3, 1, 1], [1, 2, 1], [1, 1, 3], [2, 1, 2], [2, 2, 3]];
        for shape in owners {
            let mut deposited = 0.0;
            for b in owner_boxes(counts, shape) {
                let own = grid_of(&g, &b).unwrap();
                let mut part = Vec::new();
                b.extract(counts, raw.as_slice(), &mut part);
                let (fields, rep) = finished(&own, &part, &opts);
                let mut want = Vec::new();
                b.extract(counts, whole.as_slice(), &mut want);
                assert_eq!(fields.as_slice(), &want[..], "owners {shape:?}, box {b:?}");
                deposited += rep.deposited_volume;
            }
            assert!((deposited - report.deposited_volume).abs() < 1e-14 * deposited);
        }
        // one full cell overfilled: its part redistributes the excess among its own cells
        let b = layers(counts, 1, 0, 5);
        let own = grid_of(&g, &b).unwrap();
        let mut part = Vec::new();
        b.extract(counts, raw.as_slice(), &mut part);
        let c = own.index(30, 2, 5);
        assert_eq!(own.fluid_fraction()[c], 1.0);
        part[c] = 0.9 * g.cell_volume();
        let before: f64 = part[..own.n_cells()].iter().sum();
        let (fields, rep) = finished(&own, &part, &opts);
        assert_eq!(rep.overfull_cells, 1);
        assert!((rep.deposited_volume - before).abs() < 1e-12 * before);
        assert!(fields
            .eps_g()
            .iter()
            .all(|e| *e >= 1.0 - opts.max_solid_fraction - 1e-12));
    }

    /// The owners' boxes cover every cell once, in rank order ix + Px (iy + Py iz); slabs
    /// along the longer horizontal axis without a grid; a grid of another rank count is
    /// refused by name.
    #[test]
    fn owner_boxes_tile_the_grid_in_rank_order() {
        let counts = [10, 7, 12];
        let shape = owner_shape(counts, 12, Some([2, 3, 2])).unwrap();
        let boxes = owner_boxes(counts, shape);
        assert_eq!(boxes.len(), 12);
        let mut owner = vec![usize::MAX; counts.iter().product()];
        for (r, b) in boxes.iter().enumerate() {
            for (s, n) in b.runs(counts) {
                for c in &mut owner[s..s + n] {
                    assert_eq!(*c, usize::MAX, "cell {s}.. owned twice");
                    *c = r;
                }
            }
        }
        assert!(owner.iter().all(|&r| r < 12), "every cell owned");
        // rank 1 is the next box along x, rank 2 the next along y, rank 6 the next along z
        assert_eq!(
            (boxes[1].lo, boxes[2].lo, boxes[6].lo),
            ([5, 0, 0], [0, 2, 0], [0, 0, 6])
        );
        assert_eq!(
            owner_shape(counts, 3, None).unwrap(),
            [1, 1, 3],
            "slabs along z"
        );
        assert_eq!(owner_shape([12, 7, 10], 3, None).unwrap(), [3, 1, 1]);
        let e = owner_shape(counts, 8, Some([2, 3, 2]))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("grid of cell owners") && e.contains("DEM ranks"),
            "{e}"
        );
    }

    #[test]
    fn a_particle_whose_nearest_fluid_cell_is_outside_its_window_is_refused() {
        // fluid only in the last layer along y: every other cell's nearest fluid cell is there
        let counts = [2, 8, 2];
        let g0 = CouplingGrid::all_fluid([0.0; 3], 1.0, counts).unwrap();
        let f = (0..g0.n_cells())
            .map(|c| if g0.ijk(c)[1] == 7 { 1.0 } else { 0.0 })
            .collect();
        let g = CouplingGrid::new([0.0; 3], 1.0, counts, f).unwrap();
        let narrow = g.window(&layers(counts, 1, 0, 4)).unwrap();
        let x = [0.5, 0.5, 0.5];
        let mut st = Stencil::default();
        let e = stencil(&narrow, Kernel::Trilinear, x, 0.1, &mut st)
            .unwrap_err()
            .to_string();
        assert!(e.contains("widen"), "{e}");
        // the planner's window for a particle in layer 0 reaches the fluid layer
        let b = WindowPlanner::new(&g).covering(&[x]);
        assert_eq!((b.lo[1], b.hi[1]), (0, 8));
        let w = g.window(&b).unwrap();
        stencil(&w, Kernel::Trilinear, x, 0.1, &mut st).unwrap();
        stencil(&g, Kernel::Trilinear, x, 0.1, &mut Stencil::default()).unwrap();
        assert!(st.relocated);
        assert!(g.window(&layers(counts, 1, 3, 3)).is_err(), "an empty box");
    }

    /// A grid of fluid boxes against a grid of owners: each fluid box goes to one rank, the
    /// boxes of a rank make one box of cells, and together they tile the grid; slabs against
    /// slabs are [`box_owners`]'s.
    #[test]
    fn fluid_boxes_of_another_grid_make_one_box_per_rank() {
        let counts = [24, 12, 8];
        for (fluid, ranks) in [
            ([2, 1, 1], [2, 1, 2]),
            ([4, 1, 1], [2, 1, 2]),
            ([4, 1, 2], [2, 1, 2]),
            ([1, 1, 2], [4, 1, 1]),
            ([3, 2, 1], [2, 1, 2]),
            ([6, 1, 1], [4, 1, 1]),
        ] {
            let boxes = owner_boxes(counts, fluid);
            let by = grid_box_owners(fluid, ranks);
            assert_eq!(by.len(), boxes.len());
            let n_ranks: usize = ranks.iter().product();
            let mut total = 0;
            for r in 0..n_ranks {
                let mine: Vec<&CellBox> = boxes
                    .iter()
                    .zip(&by)
                    .filter(|(_, &o)| o == r)
                    .map(|(b, _)| b)
                    .collect();
                if mine.is_empty() {
                    continue;
                }
                let hull = CellBox {
                    lo: std::array::from_fn(|a| mine.iter().map(|b| b.lo[a]).min().unwrap()),
                    hi: std::array::from_fn(|a| mine.iter().map(|b| b.hi[a]).max().unwrap()),
                };
                let cells: usize = mine.iter().map(|b| b.n_cells()).sum();
                assert_eq!(
                    cells,
                    hull.n_cells(),
                    "rank {r}'s boxes make its hull ({fluid:?} on {ranks:?})"
                );
                total += cells;
            }
            assert_eq!(total, counts.iter().product::<usize>(), "every cell once");
        }
        assert_eq!(grid_box_owners([4, 1, 1], [2, 1, 1]), box_owners(4, 2));
        assert_eq!(grid_box_owners([2, 1, 1], [2, 1, 2]), vec![0, 1]);
        assert_eq!(grid_box_owners([1, 1, 2], [2, 1, 2]), vec![0, 2]);
    }

    /// Fewer fluid boxes than DEM ranks: each box has its own owner, the first rank of its
    /// share, ascending; as many boxes as ranks: every rank its own; more: every rank a run
    /// of adjacent boxes.
    #[test]
    fn fewer_boxes_than_ranks_have_distinct_owners() {
        assert_eq!(box_owners(4, 4), vec![0, 1, 2, 3]);
        assert_eq!(box_owners(2, 4), vec![0, 2]);
        assert_eq!(box_owners(3, 8), vec![0, 2, 5]);
        for ranks in 1..12 {
            for boxes in 1..=ranks {
                let o = box_owners(boxes, ranks);
                assert!(o.windows(2).all(|w| w[0] < w[1]) && o[boxes - 1] < ranks);
            }
        }
        // more boxes than ranks: every rank a run of adjacent boxes, at least one
        assert_eq!(box_owners(4, 2), vec![0, 0, 1, 1]);
        assert_eq!(box_owners(5, 3), vec![0, 0, 1, 1, 2]);
        for ranks in 1..8 {
            for boxes in ranks..3 * ranks {
                let o = box_owners(boxes, ranks);
                assert!(o.windows(2).all(|w| w[1] == w[0] || w[1] == w[0] + 1));
                assert_eq!((o[0], o[boxes - 1]), (0, ranks - 1));
            }
        }
    }
}
