//! Windows of the coupling grid: the cell layers [lo, hi) along one axis, with every cell of
//! the other two. A DEM rank that holds only part of the bed deposits onto and interpolates
//! from the window its particles' stencils reach ([`WindowPlanner::covering`]) instead of the
//! whole grid. A window grid ([`CouplingGrid::window`]) turns positions into cells in the whole
//! grid's frame, so its stencils, and hence its deposited sums and interpolated values, are
//! bitwise those of the whole grid on the window's cells; [`Layers::extract`] and
//! [`Layers::add_into`] move field blocks between a window and the whole grid.

use crate::deposit::SLAB;
use crate::error::{CouplingError, Result};
use crate::grid::CouplingGrid;
use crate::kernel::MAX_REACH_CELLS;
use crate::session::GridSpec;

/// Window edges are multiples of this many layers: along z, a multiple of two deposition slabs
/// keeps the slabs' parity and so the order in which each cell receives its particles' weights
/// (the window's sums are then bitwise the whole grid's); it also keeps a window unchanged
/// while its particles move a little.
pub const SNAP_LAYERS: usize = 2 * SLAB;

/// The cell layers [lo, hi) along `axis` (0 = x, 1 = y, 2 = z) of a grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layers {
    /// Axis across the layers.
    pub axis: usize,
    /// First layer.
    pub lo: usize,
    /// One past the last layer.
    pub hi: usize,
}

/// The runs of consecutive cell indices of a grid of `counts` cells that make up the layers
/// [lo, hi) along `axis`, in the window's own index order: `(first index, length)`.
pub fn runs(
    counts: [usize; 3],
    axis: usize,
    lo: usize,
    hi: usize,
) -> impl Iterator<Item = (usize, usize)> {
    let [nx, ny, nz] = counts;
    let (outer, inner, len): (usize, usize, usize) = match axis {
        0 => (nz, ny, hi - lo),
        1 => (nz, 1, nx * (hi - lo)),
        _ => (1, 1, nx * ny * (hi - lo)),
    };
    (0..outer).flat_map(move |k| {
        (0..inner).map(move |j| match axis {
            0 => (lo + nx * (j + ny * k), len),
            1 => (nx * (lo + ny * k), len),
            _ => (nx * ny * lo, len),
        })
    })
}

impl Layers {
    /// Number of layers.
    pub fn len(&self) -> usize {
        self.hi.saturating_sub(self.lo)
    }

    /// Whether there are no layers.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The layers both hold (empty, at `self.lo`, when none).
    pub fn intersect(&self, other: &Layers) -> Layers {
        let (lo, hi) = (self.lo.max(other.lo), self.hi.min(other.hi));
        Layers {
            axis: self.axis,
            lo: if lo < hi { lo } else { self.lo },
            hi: if lo < hi { hi } else { self.lo },
        }
    }

    /// These layers counted from layer `base` (a block that starts there), which must not lie
    /// past `self.lo`.
    pub fn from_base(&self, base: usize) -> Layers {
        Layers {
            axis: self.axis,
            lo: self.lo - base,
            hi: self.hi - base,
        }
    }

    /// The cell counts of these layers alone, in a grid of `counts` cells.
    pub fn counts_in(&self, counts: [usize; 3]) -> [usize; 3] {
        let mut c = counts;
        c[self.axis] = self.len();
        c
    }

    /// The geometry of these layers of the grid `spec` as a grid of its own (origin at the
    /// first layer's lower face, m).
    pub fn spec_of(&self, spec: &GridSpec) -> GridSpec {
        let mut origin = spec.origin;
        origin[self.axis] += self.lo as f64 * spec.dx;
        GridSpec {
            origin,
            dx: spec.dx,
            counts: self.counts_in(spec.counts),
        }
    }

    /// Every layer of `grid` along `axis`.
    pub fn whole(grid: &CouplingGrid, axis: usize) -> Self {
        Layers {
            axis,
            lo: 0,
            hi: grid.counts()[axis],
        }
    }

    /// Cells of these layers in a grid of `counts` cells.
    pub fn n_cells(&self, counts: [usize; 3]) -> usize {
        self.counts_in(counts).iter().product()
    }

    /// The window's part of `whole`, field blocks of a grid of `counts` cells one after the
    /// other (component-major, as in the protocol), into `out` (overwritten): the same blocks
    /// of the window's cells.
    pub fn extract(&self, counts: [usize; 3], whole: &[f64], out: &mut Vec<f64>) {
        let n: usize = counts.iter().product();
        out.clear();
        for block in whole.chunks_exact(n) {
            for (start, len) in runs(counts, self.axis, self.lo, self.hi) {
                out.extend_from_slice(&block[start..start + len]);
            }
        }
    }

    /// Adds the window's blocks `part` (as [`Layers::extract`] gives them) onto the same cells
    /// of `whole` (the blocks of a grid of `counts` cells).
    ///
    /// # Panics
    /// When the lengths do not match the layers.
    pub fn add_into(&self, counts: [usize; 3], part: &[f64], whole: &mut [f64]) {
        let (n, m) = (counts.iter().product::<usize>(), self.n_cells(counts));
        assert_eq!(whole.len() / n, part.len() / m, "blocks of one layout");
        for (block, mine) in whole.chunks_exact_mut(n).zip(part.chunks_exact(m)) {
            let mut at = 0;
            for (start, len) in runs(counts, self.axis, self.lo, self.hi) {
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

/// A grid of its own of the cells of `layers` of `grid` (origin at the first layer's lower
/// face, the same fractions, nearest fluid cells sought among these cells only): where the
/// owner of those cells finishes their deposition ([`crate::Depositor::finish`]). Its fields
/// are bitwise the whole grid's finish on those cells when none of the whole grid's cells is
/// overfull; the excess of an overfull cell is redistributed among the layers' cells only.
///
/// # Errors
/// Empty layers, or layers without a fluid cell ([`CouplingGrid::new`]).
pub fn grid_of(grid: &CouplingGrid, layers: &Layers) -> Result<CouplingGrid> {
    if layers.is_empty() {
        return Err(CouplingError::OutOfRange {
            field: "layers of a part of the grid",
            value: 0.0,
            allowed: "at least one layer",
        });
    }
    let spec = layers.spec_of(&GridSpec {
        origin: grid.origin(),
        dx: grid.dx(),
        counts: grid.counts(),
    });
    let mut fractions = Vec::new();
    layers.extract(grid.counts(), grid.fluid_fraction(), &mut fractions);
    CouplingGrid::new(spec.origin, spec.dx, spec.counts, fractions)
}

/// The layers of `counts[axis]` cells split into `ranks` blocks of (nearly) equal thickness,
/// in rank order: the cells each DEM rank owns when every rank exchanges its own cells with
/// the fluid side.
pub fn equal_blocks(counts: [usize; 3], axis: usize, ranks: usize) -> Vec<Layers> {
    let n = counts[axis];
    (0..ranks)
        .map(|r| Layers {
            axis,
            lo: r * n / ranks,
            hi: (r + 1) * n / ranks,
        })
        .collect()
}

/// The horizontal axis (x or z; y is the vertical of the scenes, up from the distributor) of
/// a grid of `counts` cells with the more cells (x on a tie): the axis along which DEM ranks
/// that each exchange their own cells cut the grid and the bed. Cutting across the height
/// would give the upper ranks the freeboard's cells and few particles; across the width, equal
/// blocks of cells hold alike shares of a bed that fills the width.
pub fn cut_axis(counts: [usize; 3]) -> usize {
    if counts[2] > counts[0] {
        2
    } else {
        0
    }
}

/// The run name of the channels between DEM rank `rank` and the fluid side when every DEM
/// rank exchanges its own cells (`RUN_rR`).
pub fn pair_run_name(run: &str, rank: usize) -> String {
    format!("{run}_r{rank}")
}

/// Finds the window a set of particles needs on a grid: every layer their stencils reach and
/// every layer holding the nearest fluid cell of their centre cells (where a particle whose
/// stencil holds no fluid goes), snapped outwards to [`SNAP_LAYERS`].
#[derive(Debug, Clone)]
pub struct WindowPlanner {
    axis: usize,
    /// Per layer: the lowest layer holding the nearest fluid cell of one of its cells.
    target_lo: Vec<usize>,
    /// Per layer: the highest such layer.
    target_hi: Vec<usize>,
}

impl WindowPlanner {
    /// The planner of windows along `axis` of `grid` (one pass over the grid).
    pub fn new(grid: &CouplingGrid, axis: usize) -> Self {
        let layers = grid.counts()[axis];
        let (mut target_lo, mut target_hi): (Vec<usize>, Vec<usize>) =
            (0..layers).map(|l| (l, l)).unzip();
        for idx in 0..grid.n_cells() {
            let l = grid.ijk(idx)[axis];
            let t = grid.ijk(grid.nearest_fluid_cell(idx))[axis];
            target_lo[l] = target_lo[l].min(t);
            target_hi[l] = target_hi[l].max(t);
        }
        WindowPlanner {
            axis,
            target_lo,
            target_hi,
        }
    }

    /// The window of `grid` (the grid this planner was made for) that every stencil of
    /// particles centred at `positions` (m) lies in, with the nearest fluid cells of their
    /// centre cells; a single snapped block of layers at the grid's bottom when there are no
    /// particles.
    pub fn covering(&self, grid: &CouplingGrid, positions: &[[f64; 3]]) -> Layers {
        let a = self.axis;
        let n = grid.counts()[a];
        let (lo, hi) = positions
            .iter()
            .map(|x| grid.cell_of(*x)[a])
            .fold((usize::MAX, 0), |(lo, hi), c| (lo.min(c), hi.max(c)));
        if lo > hi {
            return Layers {
                axis: a,
                lo: 0,
                hi: SNAP_LAYERS.min(n),
            };
        }
        let mut first = lo.saturating_sub(MAX_REACH_CELLS);
        let mut last = (hi + MAX_REACH_CELLS).min(n - 1);
        for l in lo..=hi {
            first = first.min(self.target_lo[l]);
            last = last.max(self.target_hi[l]);
        }
        Layers {
            axis: a,
            lo: first / SNAP_LAYERS * SNAP_LAYERS,
            hi: ((last + 1).div_ceil(SNAP_LAYERS) * SNAP_LAYERS).min(n),
        }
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

    /// The indices of the whole grid's cells of a window, in window order.
    fn whole_index(g: &CouplingGrid, l: &Layers) -> Vec<usize> {
        runs(g.counts(), l.axis, l.lo, l.hi)
            .flat_map(|(s, n)| s..s + n)
            .collect()
    }

    #[test]
    fn extract_and_add_move_the_windows_cells() {
        let g = walled_grid();
        let n = g.n_cells();
        let whole: Vec<f64> = (0..2 * n).map(|i| i as f64 * 0.5).collect();
        for axis in 0..3 {
            let l = Layers { axis, lo: 2, hi: 7 };
            let idx = whole_index(&g, &l);
            assert_eq!(idx.len(), l.n_cells(g.counts()));
            for &c in &idx {
                assert!((2..7).contains(&g.ijk(c)[axis]), "cell {c} in the layers");
            }
            let mut part = Vec::new();
            l.extract(g.counts(), &whole, &mut part);
            let m = idx.len();
            for (w, &c) in idx.iter().enumerate() {
                assert_eq!(part[w], whole[c]);
                assert_eq!(part[m + w], whole[n + c]);
            }
            let mut sum = vec![1.0; 2 * n];
            l.add_into(g.counts(), &part, &mut sum);
            for c in 0..n {
                let inside = (2..7).contains(&g.ijk(c)[axis]);
                assert_eq!(sum[c], 1.0 + if inside { whole[c] } else { 0.0 });
            }
        }
    }

    /// On a window that covers them, every particle's stencil is the whole grid's, bit for
    /// bit (same cells, same weights, same relocations), for each kernel and axis.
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
        for axis in 0..3 {
            let planner = WindowPlanner::new(&g, axis);
            // the particles of one slab of the whole grid, as a rank holds them
            let n_ax = g.counts()[axis] as f64 * g.dx();
            let (a, b) = (g.origin()[axis] + 0.4 * n_ax, g.origin()[axis] + 0.7 * n_ax);
            let mine: Vec<[f64; 3]> = xs
                .iter()
                .copied()
                .filter(|x| (a..b).contains(&x[axis]))
                .collect();
            let l = planner.covering(&g, &mine);
            assert!(
                l.hi - l.lo < g.counts()[axis],
                "the window is a part: {l:?}"
            );
            let w = g.window(axis, l.lo, l.hi).unwrap();
            let idx = whole_index(&g, &l);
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

    /// Deposited onto their window, a slab's particles give bitwise the sums the whole grid
    /// gets on those cells, and nothing elsewhere.
    #[test]
    fn deposition_on_a_window_is_the_whole_grids() {
        let g = walled_grid();
        let xs = positions(&g, 4000);
        for axis in 0..3 {
            let n_ax = g.counts()[axis] as f64 * g.dx();
            let cut = g.origin()[axis] + 0.55 * n_ax;
            let mine: Vec<[f64; 3]> = xs.iter().copied().filter(|x| x[axis] >= cut).collect();
            let (r, u, beta) = bead_state(&mine, 0.0006);
            let p = particles(&mine, &r, &u, &beta);
            let opts = DepositOptions::default();
            let mut whole = DemFields::new(g.n_cells());
            Depositor::new(&g)
                .spread_sums(&g, &p, &opts, &mut whole)
                .unwrap();
            let l = WindowPlanner::new(&g, axis).covering(&g, &mine);
            let w = g.window(axis, l.lo, l.hi).unwrap();
            let mut part = DemFields::new(w.n_cells());
            Depositor::new(&w)
                .spread_sums(&w, &p, &opts, &mut part)
                .unwrap();
            let mut back = vec![0.0; whole.as_slice().len()];
            l.add_into(g.counts(), part.as_slice(), &mut back);
            assert_eq!(back, whole.as_slice(), "axis {axis}, window {l:?}");
        }
    }

    /// Finished part by part on grids of their own (owned layers), the raw sums give
    /// bitwise the whole grid's fields on each part when nothing is overfull; with an
    /// overfull cell, a part redistributes among its own cells and keeps its solid volume.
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
        for axis in 0..3 {
            let n = g.counts()[axis];
            let mut deposited = 0.0;
            for (lo, hi) in [(0, n / 3), (n / 3, n)] {
                let l = Layers { axis, lo, hi };
                let own = grid_of(&g, &l).unwrap();
                let mut part = Vec::new();
                l.extract(g.counts(), raw.as_slice(), &mut part);
                let (fields, rep) = finished(&own, &part, &opts);
                let mut want = Vec::new();
                l.extract(g.counts(), whole.as_slice(), &mut want);
                assert_eq!(
                    fields.as_slice(),
                    &want[..],
                    "axis {axis}, layers {lo}..{hi}"
                );
                deposited += rep.deposited_volume;
            }
            assert!((deposited - report.deposited_volume).abs() < 1e-14 * deposited);
        }
        // one full cell overfilled: its part redistributes the excess among its own cells
        let l = Layers {
            axis: 1,
            lo: 0,
            hi: 5,
        };
        let own = grid_of(&g, &l).unwrap();
        let mut part = Vec::new();
        l.extract(g.counts(), raw.as_slice(), &mut part);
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
    fn a_window_without_its_nearest_fluid_cells_is_refused() {
        // fluid only in the last layer along y: every other cell's nearest fluid cell is there
        let counts = [2, 8, 2];
        let g0 = CouplingGrid::all_fluid([0.0; 3], 1.0, counts).unwrap();
        let f = (0..g0.n_cells())
            .map(|c| if g0.ijk(c)[1] == 7 { 1.0 } else { 0.0 })
            .collect();
        let g = CouplingGrid::new([0.0; 3], 1.0, counts, f).unwrap();
        let e = g.window(1, 0, 4).unwrap_err().to_string();
        assert!(e.contains("widen"), "{e}");
        // the planner's window for a particle in layer 0 reaches the fluid layer
        let l = WindowPlanner::new(&g, 1).covering(&g, &[[0.5, 0.5, 0.5]]);
        assert_eq!((l.lo, l.hi), (0, 8));
        assert!(g.window(1, l.lo, l.hi).is_ok());
        assert!(g.window(1, 3, 3).is_err(), "an empty range");
    }
}
