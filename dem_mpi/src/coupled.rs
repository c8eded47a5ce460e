//! The DEM side of a coupled run on MPI ranks: every rank steps its slab or box ([`RankSim`]:
//! ghosts, migration) through a fluid step's substeps with the fluid forces of its owned
//! particles, and deposits its owned particles onto its window of the grid (the box of cells
//! its particles' stencils reach, [`coupling::window`]). The grid's cells are owned in boxes,
//! one per rank (slabs of layers or a grid of boxes, [`coupling::window::owner_boxes`], every
//! rank when paired with the native side or with as many OpenFOAM processors; else rank 0
//! alone):
//! each owner exchanges its cells with the fluid side over a session of its own (the
//! `dem_mpi_coupled` program), adds the windows' raw sums on its cells in rank order (so the
//! fields do not depend on MPI's reduction order), finishes them on the grid of its cells, and
//! hands every window the gas and the voidage of its cells. A window's stencils are bitwise
//! the whole grid's, so the fields are those of ranks that held the whole grid; the excess of
//! overfull cells is redistributed across the owners' boxes as on the whole grid
//! ([`crate::overfull`]). The per-particle arithmetic is `coupled_dem`'s own ([`set_fluid_forces`],
//! [`SubstepTally`]) and `coupling`'s ([`coupling::Interpolator`], [`Depositor`]).

use crate::comm::Comm;
use crate::geometry::GridGeometry;
use crate::overfull::OwnedCells;
use crate::rank::RankSim;
use anyhow::{bail, Result};
use coupled_dem::{set_fluid_forces, substeps, Exchange, StepOutcome, SubstepTally};
use coupling::window::{CellBox, WindowPlanner};
use coupling::{
    CouplingGrid, DemFields, DepositOptions, DepositionReport, Depositor, DragWeights,
    FluidFieldsView,
};
use dem::sim::is_ghost;
use std::time::Instant;

/// The coupled DEM side of one rank.
pub struct RanksSide {
    /// This rank's slab or box of particles.
    pub rs: RankSim,
    x: Exchange,
    /// The grid's geometry: its frame, the window planner, the whole grid on rank 0.
    geometry: GridGeometry,
    /// This rank's window: the cells its particles' stencils reach after the last step (the
    /// deposition's and the next interpolation's cells).
    window: CellBox,
    /// The grid of [`RanksSide::window`].
    window_grid: CouplingGrid,
    /// Every rank's window after the last step.
    windows: Vec<CellBox>,
    /// The cells every rank owns: exchanges with the fluid side, and finishes the deposition
    /// of (fixed for the run; an empty box for a rank that owns none).
    owners: Vec<CellBox>,
    /// The finished fields of this rank's owned cells after the last step (what it sends to
    /// the fluid side; an empty block where it owns none).
    owned_fields: DemFields,
    /// The gas volume fraction after the last step on this rank's window (what the next
    /// interpolation corrects the gas with).
    eps_g: Vec<f64>,
    /// This rank's raw deposition sums on its window.
    sums: DemFields,
    /// The grid of this rank's owned cells alone, where it finishes their deposition
    /// (a grid of its own, from the fractions the fluid side sent), with its deposition
    /// scratch (`None` where it owns none).
    owned_grid: Option<(CouplingGrid, Depositor)>,
    /// Values (f64) this rank sent to other ranks in the coupling exchanges so far.
    exchanged: u64,
}

/// All cells owned by rank 0 (which alone then exchanges with the fluid side), none by the
/// other `ranks - 1`.
pub fn root_owns_all(counts: [usize; 3], ranks: usize) -> Vec<CellBox> {
    (0..ranks)
        .map(|r| match r {
            0 => CellBox::whole(counts),
            _ => CellBox::default(),
        })
        .collect()
}

/// The part of `block` (component-major blocks of the cells of the box `cells`) on the box
/// `part` (inside `cells`).
fn piece(cells: &CellBox, block: &[f64], part: &CellBox) -> Vec<f64> {
    let mut out = Vec::new();
    if !part.is_empty() {
        part.from_base(cells.lo)
            .extract(cells.dims(), block, &mut out);
    }
    out
}

/// Adds `values` (blocks of the cells of the box `part`) onto `block` (blocks of the cells of
/// the box `cells`, which holds `part`).
fn add_piece(cells: &CellBox, block: &mut [f64], part: &CellBox, values: &[f64]) {
    if !part.is_empty() {
        part.from_base(cells.lo)
            .add_into(cells.dims(), values, block);
    }
}

/// Adds the cells of the box `part` (inside both `from` and `to`) of the blocks `src` (of the
/// cells of the box `from`) onto the same cells of the blocks `dst` (of the cells of the box
/// `to`), block for block: [`add_piece`] of [`piece`] without the piece.
fn add_across(from: &CellBox, src: &[f64], to: &CellBox, dst: &mut [f64], part: &CellBox) {
    if part.is_empty() {
        return;
    }
    let (df, dt, dp) = (from.dims(), to.dims(), part.dims());
    let row = |d: [usize; 3], base: [usize; 3], j: usize, k: usize| {
        part.lo[0] - base[0] + d[0] * (part.lo[1] - base[1] + j + d[1] * (part.lo[2] - base[2] + k))
    };
    for (s, d) in src
        .chunks_exact(from.n_cells())
        .zip(dst.chunks_exact_mut(to.n_cells()))
    {
        for k in 0..dp[2] {
            for j in 0..dp[1] {
                let (a, b) = (row(df, from.lo, j, k), row(dt, to.lo, j, k));
                for (y, x) in d[b..b + dp[0]].iter_mut().zip(&s[a..a + dp[0]]) {
                    *y += x;
                }
            }
        }
    }
}

/// Deposits the particles of each of `ranks` (one particle set per rank) as the ranks do:
/// each onto the window of `grid` its stencils need ([`WindowPlanner::covering`]) with
/// [`Depositor::spread_sums`], the windows' sums added onto the whole grid in
/// rank order, then finished on `grid`: the fields of the union, and the report (particle
/// volume and relocations summed over the ranks).
///
/// # Errors
/// As [`Depositor::deposit`], and a window refused by [`CouplingGrid::window`].
pub fn deposit_parts(
    grid: &CouplingGrid,
    ranks: &[coupling::Particles<'_>],
    opts: &DepositOptions,
) -> coupling::Result<(DemFields, DepositionReport)> {
    let planner = WindowPlanner::new(grid);
    let mut total = DemFields::new(grid.n_cells());
    let mut report = DepositionReport::default();
    for p in ranks {
        let w = planner.covering(p.positions);
        let wg = grid.window(&w)?;
        let mut sums = DemFields::new(wg.n_cells());
        let r = Depositor::new(&wg).spread_sums(&wg, p, opts, &mut sums)?;
        w.add_into(grid.counts(), sums.as_slice(), total.as_mut_slice());
        report.particle_volume += r.particle_volume;
        report.relocated_particles += r.relocated_particles;
    }
    Depositor::new(grid).finish(grid, opts, &mut total, &mut report)?;
    Ok((total, report))
}

/// The window of the grid the particles of `rs` (owned and ghosts) need, with its grid
/// from rank 0 ([`GridGeometry::window`]) unless it is `current` (`None`), and the windows
/// every rank moved to (`None` where one kept its own). Collective (a window refused on any
/// rank fails on all).
fn window_for(
    geometry: &GridGeometry,
    rs: &RankSim,
    current: Option<CellBox>,
) -> Result<(CellBox, Option<CouplingGrid>, Vec<Option<CellBox>>)> {
    let w = geometry.covering(&rs.sim.particles.position);
    let wanted = (current != Some(w)).then_some(w);
    let (grid, moved) = geometry.window(rs.comm(), wanted)?;
    Ok((w, grid, moved))
}

/// Fails on every rank when `local` failed on any: this rank's own error, or a note that
/// another rank failed.
pub(crate) fn agree<T, E: std::fmt::Display>(
    comm: &Comm,
    what: &str,
    local: Result<T, E>,
) -> Result<T> {
    let failed = comm.max(if local.is_err() { 1.0 } else { 0.0 });
    match local {
        Err(e) => bail!("rank {}: {what}: {e}", comm.rank),
        Ok(_) if failed > 0.0 => bail!("rank {}: {what}: another rank failed", comm.rank),
        Ok(v) => Ok(v),
    }
}

impl RanksSide {
    /// The coupled side of rank `rs` (its particles carrying fluid forces,
    /// [`coupled_dem::allocate_fluid_forces`]) exchanging through `x` (the same on every
    /// rank) on the grid `geometry`, the cells of the grid owned as `owners` says (one box
    /// per rank, disjoint: [`coupling::window::owner_boxes`] or [`root_owns_all`]), this
    /// rank's own with the fluid fractions `owned_fractions` (as the fluid side sent them;
    /// empty where it owns none); deposits the initial voidage so that the first
    /// interpolation sees the bed. The particles may be cut otherwise than the cells (slabs
    /// or boxes, moved by rebalancing): every rank's window follows its particles.
    /// Collective.
    ///
    /// # Errors
    /// Not one box of owned cells per rank, or boxes that do not cover the grid's cells once;
    /// the initial deposition refusing the state (on every rank).
    pub fn new(
        rs: RankSim,
        x: Exchange,
        geometry: GridGeometry,
        owners: Vec<CellBox>,
        owned_fractions: Vec<f64>,
    ) -> Result<Self> {
        let covered: usize = owners.iter().map(CellBox::n_cells).sum();
        let disjoint = owners.iter().enumerate().all(|(i, a)| {
            owners[i + 1..]
                .iter()
                .all(|b| a.is_empty() || a.intersect(b).is_empty())
        });
        if owners.len() != rs.comm().size || covered != geometry.n_cells() || !disjoint {
            bail!(
                "cell owners {owners:?}: allowed one box of cells per rank ({}), together every cell of the grid ({:?}) once",
                rs.comm().size,
                geometry.frame().counts
            );
        }
        let mine = owners[rs.comm().rank];
        // collective: every rank takes part in the agreement, owner or not
        let built = match mine.is_empty() {
            true => Ok(None),
            false => {
                let spec = mine.spec_of(geometry.frame());
                CouplingGrid::new(spec.origin, spec.dx, spec.counts, owned_fractions).map(Some)
            }
        };
        let owned_grid = agree(rs.comm(), "the grid of the owned cells", built)?.map(|g| {
            let d = Depositor::new(&g);
            (g, d)
        });
        // every rank takes its first window: every rank's is in `first`
        let (window, window_grid, first) = window_for(&geometry, &rs, None)?;
        let window_grid = window_grid.expect("a window where none is held");
        let windows = first
            .into_iter()
            .map(|w| w.expect("every rank's first window"))
            .collect();
        let mut side = RanksSide {
            owned_grid,
            geometry,
            sums: DemFields::new(window_grid.n_cells()),
            window_grid,
            window,
            windows,
            owned_fields: DemFields::new(mine.n_cells()),
            owners,
            eps_g: Vec::new(),
            exchanged: 0,
            rs,
            x,
        };
        side.deposit()?;
        Ok(side)
    }

    /// The finished fields of this rank's owned cells after the last step (what it sends to
    /// the fluid side; an empty block where it owns none).
    pub fn owned_fields(&self) -> &DemFields {
        &self.owned_fields
    }

    /// The cells of the grid this rank owns.
    pub fn owned(&self) -> CellBox {
        self.owners[self.rs.comm().rank]
    }

    /// The gas volume fraction after the last step on this rank's window (every rank).
    pub fn eps_g(&self) -> &[f64] {
        &self.eps_g
    }

    /// This rank's window of the grid after the last step.
    pub fn window(&self) -> CellBox {
        self.window
    }

    /// The rank's DEM state, the coupling's grids and windows dropped (the end of a run).
    pub fn into_rank(self) -> RankSim {
        self.rs
    }

    /// Values (f64, 8 bytes each) this rank has sent to other ranks in the coupling exchanges
    /// (gas, deposition sums, voidage) so far: summed over the ranks, each message once.
    pub fn exchanged_values(&self) -> u64 {
        self.exchanged
    }

    /// Sends `parts[r]` to each rank r (counting what leaves this rank) and returns what each
    /// rank sent here.
    fn trade(&mut self, parts: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let me = self.rs.comm().rank;
        self.exchanged += parts
            .iter()
            .enumerate()
            .filter(|(r, _)| *r != me)
            .map(|(_, p)| p.len() as u64)
            .sum::<u64>();
        self.rs.comm().all_to_all(parts)
    }

    /// Hands every rank the gas fields of its window from the ranks that own them:
    /// `owned_gas` holds the fields (u_g, grad p: six blocks) of this rank's owned cells as
    /// its fluid partner sent them (empty where it owns none). Collective; returns this
    /// rank's window's six blocks.
    pub fn gather_gas(&mut self, owned_gas: &[f64]) -> Vec<f64> {
        self.spread_to_windows(owned_gas, coupling::FLUID_COMPONENTS)
    }

    /// The owners' `blocks` component blocks `owned` (this rank's owned cells) handed to the
    /// windows that overlap them; returns this rank's window's blocks. Collective.
    fn spread_to_windows(&mut self, owned: &[f64], blocks: usize) -> Vec<f64> {
        let (mine, me) = (self.owned(), self.rs.comm().rank);
        // this rank's own cells of its window are copied below, not traded
        let parts: Vec<Vec<f64>> = self
            .windows
            .iter()
            .enumerate()
            .map(|(r, w)| match r == me {
                true => Vec::new(),
                false => piece(&mine, owned, &w.intersect(&mine)),
            })
            .collect();
        let got = self.trade(&parts);
        drop(parts);
        let mut out = vec![0.0; blocks * self.window_grid.n_cells()];
        for (r, (owner, values)) in self.owners.iter().zip(&got).enumerate() {
            let part = self.window.intersect(owner);
            match r == me {
                true => add_across(&mine, owned, &self.window, &mut out, &part),
                false => add_piece(&self.window, &mut out, &part, values),
            }
        }
        out
    }

    /// Cells of this rank's window.
    pub fn window_cells(&self) -> usize {
        self.window_grid.n_cells()
    }

    /// Answers one fluid step on every rank: the gas `fluid` on this rank's window (from
    /// [`RanksSide::gather_gas`]) of a step of `dt_f` s. The outcome is the whole bed's (the
    /// same on every rank); its wall times are this rank's.
    ///
    /// # Errors
    /// A bad step length, an interpolation or deposition refused on any rank, a DEM
    /// instability on any rank: on every rank.
    pub fn step(&mut self, fluid: &FluidFieldsView<'_>, dt_f: f64) -> Result<StepOutcome> {
        if !(dt_f.is_finite() && dt_f > 0.0) {
            bail!("the fluid side announced dt_f = {dt_f} s");
        }
        let ti = Instant::now();
        let interpolated = self
            .x
            .interp
            .sampler(&self.window_grid, fluid, Some(&self.eps_g))
            .and_then(|gas_field| {
                set_fluid_forces(
                    &mut self.rs.sim.particles,
                    &gas_field,
                    self.x.gas,
                    &self.x.drag,
                    self.x.parcel,
                )
            });
        agree(self.rs.comm(), "interpolation", interpolated)?;
        let interp_s = ti.elapsed().as_secs_f64();
        let td = Instant::now();
        let sub = substeps(dt_f, self.x.dt_p_max);
        self.rs.sim.dt = dt_f / sub as f64;
        let mut tally = SubstepTally::new(sub);
        for _ in 0..sub {
            self.rs.step()?;
            // the statistics are the sums over the ranks (RankSim::step)
            tally.add(&self.rs.sim.stats);
        }
        let mine = self.rs.sim.momentum()[1];
        tally.set_momentum_y(self.rs.comm().sum(&[mine])[0]);
        let dem_s = td.elapsed().as_secs_f64();
        let tp = Instant::now();
        let deposition = self.deposit()?;
        Ok(tally.outcome(deposition, interp_s, dem_s, tp.elapsed().as_secs_f64()))
    }

    /// Moves this rank's window to the cells its particles (owned and ghosts) need now and
    /// tells every rank every window that moved. Collective (a window refused on any rank
    /// fails on all).
    fn place_window(&mut self) -> Result<()> {
        let (w, grid, moved) = window_for(&self.geometry, &self.rs, Some(self.window))?;
        if let Some(g) = grid {
            self.sums = DemFields::new(g.n_cells());
            self.window_grid = g;
            self.window = w;
        }
        for (known, m) in self.windows.iter_mut().zip(moved) {
            if let Some(m) = m {
                *known = m;
            }
        }
        Ok(())
    }

    /// Deposits the owned particles of every rank onto its window; each owner of cells adds
    /// the windows' raw sums on its cells in rank order and finishes them on the grid of its
    /// cells, the excess of overfull cells redistributed across the owners as on the whole
    /// grid ([`OwnedCells::finish`]: bitwise the whole grid's finish); the gas volume fraction of
    /// each window and the whole bed's report reach every rank. Collective.
    fn deposit(&mut self) -> Result<DepositionReport> {
        self.place_window()?;
        let p = &self.rs.sim.particles;
        let ghost = &self.rs.sim.ghost;
        let own: Vec<usize> = (0..p.len()).filter(|&i| !is_ghost(ghost, i)).collect();
        let pick3 = |v: &[[f64; 3]]| own.iter().map(|&i| v[i]).collect::<Vec<_>>();
        let pick = |v: &[f64]| own.iter().map(|&i| v[i]).collect::<Vec<_>>();
        let drag = p
            .drag
            .as_ref()
            .expect("a coupled rank's particles carry fluid forces");
        let (x, u, r, c) = (
            pick3(&p.position),
            pick3(&p.velocity),
            pick(&p.radius),
            pick(&drag.coefficient),
        );
        let mine = coupling::Particles {
            positions: &x,
            radii: &r,
            velocities: &u,
            beta: DragWeights::Coefficient(&c),
        };
        let spread =
            self.x
                .depositor
                .spread_sums(&self.window_grid, &mine, &self.x.opts, &mut self.sums);
        let spread_report = agree(self.rs.comm(), "deposition", spread)?;
        // the window's raw sums to the owners of its cells, added there in rank order
        let me = self.rs.comm().rank;
        // this rank's sums on its own cells are added below, not traded
        let parts: Vec<Vec<f64>> = self
            .owners
            .iter()
            .enumerate()
            .map(|(r, o)| match r == me {
                true => Vec::new(),
                false => piece(
                    &self.window,
                    self.sums.as_slice(),
                    &self.window.intersect(o),
                ),
            })
            .collect();
        let got = self.trade(&parts);
        drop(parts);
        let owned = self.owned();
        // the finished fields of the last step are this step's scratch: every cell is added
        // anew (the pieces cover the owned cells) after a fill with zeros, in rank order
        let raw = self.owned_fields.as_mut_slice();
        raw.fill(0.0);
        for (r, (w, values)) in self.windows.iter().zip(&got).enumerate() {
            let part = w.intersect(&owned);
            match r == me {
                true => add_across(&self.window, self.sums.as_slice(), &owned, raw, &part),
                false => add_piece(&owned, raw, &part, values),
            }
        }
        let mut cells = OwnedCells {
            whole: self.geometry.whole(),
            counts: self.geometry.frame().counts,
            owned,
            grid: self.owned_grid.as_mut(),
        };
        let part = cells.finish(self.rs.comm(), &self.x.opts, &mut self.owned_fields)?;
        let report = self.whole_report(&spread_report, &part);
        let eps = self.owned_fields.eps_g().to_vec();
        self.eps_g = self.spread_to_windows(&eps, 1);
        Ok(report)
    }

    /// The whole bed's report from every rank's spread report `spread` (particle volume,
    /// relocations) and owner's finish report `part` (deposited volume, peak solid fraction,
    /// overfull cells, redistributed volume), combined in rank order on every rank.
    fn whole_report(&self, spread: &DepositionReport, part: &DepositionReport) -> DepositionReport {
        let mine = [
            spread.particle_volume,
            spread.relocated_particles as f64,
            part.deposited_volume,
            part.peak_solid_fraction,
            part.overfull_cells as f64,
            part.redistributed_volume,
        ];
        let all = self.rs.comm().all_gather(&mine);
        let mut r = DepositionReport::default();
        for v in all.chunks_exact(mine.len()) {
            r.particle_volume += v[0];
            r.relocated_particles += v[1] as usize;
            r.deposited_volume += v[2];
            r.peak_solid_fraction = r.peak_solid_fraction.max(v[3]);
            r.overfull_cells += v[4] as usize;
            r.redistributed_volume += v[5];
        }
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Adding a box's cells straight across two boxes of blocks gives what adding its piece
    /// does, value for value, for boxes whole along x or x and y in one and not the other.
    #[test]
    fn adding_across_boxes_is_adding_the_piece() {
        let b = |lo: [usize; 3], hi: [usize; 3]| CellBox { lo, hi };
        for (from, to) in [
            (b([2, 1, 0], [10, 7, 5]), b([0, 3, 1], [8, 9, 6])),
            (b([0, 0, 0], [12, 8, 4]), b([3, 2, 1], [9, 8, 4])),
            (b([0, 2, 1], [12, 6, 4]), b([0, 0, 0], [12, 8, 6])),
        ] {
            let part = from.intersect(&to);
            assert!(!part.is_empty());
            let src: Vec<f64> = (0..2 * from.n_cells())
                .map(|i| 1.0 + 0.37 * i as f64)
                .collect();
            let start: Vec<f64> = (0..2 * to.n_cells()).map(|i| (i % 7) as f64).collect();
            let (mut one, mut two) = (start.clone(), start);
            add_piece(&to, &mut one, &part, &piece(&from, &src, &part));
            add_across(&from, &src, &to, &mut two, &part);
            assert_eq!(one, two, "{from:?} to {to:?}");
        }
    }

    /// Beads around the line x = z = 80 mm (within 3 mm of it), deposited as the ranks' sets (owner by centre) of
    /// two slabs cut at x = 80 mm and of a 2 x 1 x 2 grid of boxes cut there and at z = 80 mm,
    /// each set onto its window (cells 16..48 of 64 across each cut, not the grid), and
    /// combined in rank order: the deposited solid volume is the beads' volume sum
    /// 4/3 pi r^3 (computed here) to 1e-12 relative (Neumaier-summed cell volumes of weights
    /// summing to 1: ~1e-15 from rounding), and the fields equal a one-set deposition's to the
    /// rounding of the reassociated cell sums (1e-13 relative).
    #[test]
    fn deposition_across_the_cuts_keeps_the_volume() {
        let grid = CouplingGrid::all_fluid([0.0; 3], 0.0025, [64, 8, 64]).unwrap();
        let (mut x, mut r, mut u, mut b) = (vec![], vec![], vec![], vec![]);
        // a low-discrepancy (Weyl) sequence per coordinate: every quadrant alike filled
        let weyl = |i: usize, a: f64| (0.5 + i as f64 * a).fract();
        for i in 0..240 {
            // centres within 3 mm of both cuts, on every side (a loose fill: no cell overfull)
            let (cx, cz) = (
                0.077 + 0.006 * weyl(i, 0.618034),
                0.077 + 0.006 * weyl(i, 0.754878),
            );
            let (cy, v) = (0.001 + 0.018 * weyl(i, 0.569840), weyl(i, 0.412454));
            x.push([cx, cy, cz]);
            r.push(0.0005 + 0.0001 * v);
            u.push([0.1 * v, -0.2, 0.05]);
            b.push(1.0e4 * (1.0 + v));
        }
        let volume: f64 = r.iter().map(|r| 4.0 / 3.0 * PI * r * r * r).sum();
        let whole = coupling::Particles {
            positions: &x,
            radii: &r,
            velocities: &u,
            beta: DragWeights::Beta(&b),
        };
        let opts = DepositOptions::default();
        let mut one = DemFields::new(grid.n_cells());
        Depositor::new(&grid)
            .deposit(&grid, &whole, &opts, &mut one)
            .unwrap();
        let scale = one.as_slice().iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let planner = WindowPlanner::new(&grid);
        // the owner of a centre: slabs by x; the grid's box ix + 2 iz
        let slab = |p: &[f64; 3]| usize::from(p[0] >= 0.08);
        let quadrant = |p: &[f64; 3]| usize::from(p[0] >= 0.08) + 2 * usize::from(p[2] >= 0.08);
        type Owner<'a> = &'a dyn Fn(&[f64; 3]) -> usize;
        let cuts: [(usize, Owner); 2] = [(2, &slab), (4, &quadrant)];
        for (ranks, owner) in cuts {
            // positions, radii, velocities, beta of each rank's beads
            type Set = (Vec<[f64; 3]>, Vec<f64>, Vec<[f64; 3]>, Vec<f64>);
            let sets: Vec<Set> = (0..ranks)
                .map(|rank| {
                    let idx: Vec<usize> = (0..x.len()).filter(|&i| owner(&x[i]) == rank).collect();
                    (
                        idx.iter().map(|&i| x[i]).collect(),
                        idx.iter().map(|&i| r[i]).collect(),
                        idx.iter().map(|&i| u[i]).collect(),
                        idx.iter().map(|&i| b[i]).collect(),
                    )
                })
                .collect();
            assert!(
                sets.iter().all(|s| s.0.len() > 30),
                "every rank holds beads"
            );
            for s in &sets {
                let w = planner.covering(&s.0);
                for a in [0, 2] {
                    assert_eq!(
                        (w.lo[a], w.hi[a]),
                        (16, 48),
                        "a window across the cuts, not the grid: {w:?}"
                    );
                }
            }
            let parts: Vec<coupling::Particles<'_>> = sets
                .iter()
                .map(|s| coupling::Particles {
                    positions: &s.0,
                    radii: &s.1,
                    velocities: &s.2,
                    beta: DragWeights::Beta(&s.3),
                })
                .collect();
            let (many, report) = deposit_parts(&grid, &parts, &opts).unwrap();
            assert_eq!(report.redistributed_volume, 0.0, "no cell overfull here");
            let rel = (report.deposited_volume - volume).abs() / volume;
            println!(
                "{ranks} ranks: deposited {:e} m^3 against {volume:e} m^3: {rel:e}",
                report.deposited_volume
            );
            assert!(rel < 1e-12, "volume off by {rel:e}");
            let solid: f64 = (0..grid.n_cells())
                .map(|c| (1.0 - many.eps_g()[c]) * grid.fluid_volume(c))
                .sum();
            assert!(
                approx::abs_diff_eq!(solid, volume, epsilon = 1e-12 * volume),
                "solid in the fields {solid:e}"
            );
            for (a, c) in many.as_slice().iter().zip(one.as_slice()) {
                assert!(
                    approx::abs_diff_eq!(a, c, epsilon = 1e-13 * scale),
                    "{a} against {c}"
                );
            }
        }
    }
}
