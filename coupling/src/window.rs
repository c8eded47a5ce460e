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

mod owners;
pub use owners::{
    box_owners, boxes_of, cut_axis, equal_cuts, grid_box_owners, owner_boxes, owner_cuts,
    owner_shape, pair_run_name, parse_shape,
};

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

    /// Whether the box holds cells and lies inside a grid of `counts` cells.
    pub fn fits(&self, counts: [usize; 3]) -> bool {
        !self.is_empty() && (0..3).all(|a| self.hi[a] <= counts[a])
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
}
