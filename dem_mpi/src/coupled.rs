//! The DEM side of a coupled run on MPI ranks, one master: every rank steps its slab
//! ([`RankSim`]: ghosts, migration) through a fluid step's substeps with the fluid forces of
//! its owned particles, and deposits its owned particles onto its window of the grid (the cell
//! layers its particles' stencils reach, [`coupling::window`]); the windows' raw sums are
//! gathered on rank 0 and added there onto the whole grid in rank order (so the fields do not
//! depend on MPI's reduction order), rank 0 redistributes and finishes them and hands each
//! rank the voidage of its window. The gas fields of each rank's window reach it from rank 0
//! (which alone talks to the fluid side, see the `dem_mpi_coupled` program). A window's
//! stencils are bitwise the whole grid's, so the fields are those of ranks that held the whole
//! grid. The per-particle arithmetic is `coupled_dem`'s own ([`set_fluid_forces`],
//! [`SubstepTally`]) and `coupling`'s ([`coupling::Interpolator`], [`Depositor`]).

use crate::comm::Comm;
use crate::rank::RankSim;
use anyhow::{bail, Result};
use coupled_dem::{set_fluid_forces, substeps, Coupler, StepOutcome, SubstepTally};
use coupling::window::{Layers, WindowPlanner};
use coupling::{
    CouplingGrid, DemFields, DepositOptions, DepositionReport, Depositor, DragWeights,
    FluidFieldsView,
};
use dem::sim::is_ghost;
use std::time::Instant;

/// The coupled DEM side of one rank.
pub struct RanksSide {
    /// This rank's slab.
    pub rs: RankSim,
    c: Coupler,
    /// Finds the window of the grid this rank's particles need.
    planner: WindowPlanner,
    /// This rank's window: the layers its particles' stencils reach after the last step (the
    /// deposition's and the next interpolation's cells).
    window: Layers,
    /// The grid of [`RanksSide::window`].
    window_grid: CouplingGrid,
    /// Every rank's window after the last step, on rank 0 (empty elsewhere): the cells rank 0
    /// hands each rank.
    windows: Vec<Layers>,
    /// The deposited fields of the whole bed after the last step, on rank 0, which sends them
    /// (an empty block on the other ranks).
    fields: DemFields,
    /// The gas volume fraction after the last step on this rank's window (what the next
    /// interpolation corrects the gas with).
    eps_g: Vec<f64>,
    /// This rank's raw deposition sums on its window.
    sums: DemFields,
    /// Rank 0's sums of the whole bed (finished into the next fields; empty elsewhere).
    total: DemFields,
    /// Rank 0's deposition scratch for the whole grid's finish (`None` elsewhere).
    finisher: Option<Depositor>,
    /// Values (f64) this rank sent to or received from rank 0 in the coupling exchanges so
    /// far (0 on rank 0).
    exchanged: u64,
}

/// Deposits the particles of each of `ranks` (one particle set per rank) as the ranks do:
/// each onto the window of `grid` its stencils need ([`WindowPlanner::covering`] along
/// `axis`) with [`Depositor::spread_sums`], the windows' sums added onto the whole grid in
/// rank order, then finished on `grid`: the fields of the union, and the report (particle
/// volume and relocations summed over the ranks).
///
/// # Errors
/// As [`Depositor::deposit`], and a window refused by [`CouplingGrid::window`].
pub fn deposit_parts(
    grid: &CouplingGrid,
    axis: usize,
    ranks: &[coupling::Particles<'_>],
    opts: &DepositOptions,
) -> coupling::Result<(DemFields, DepositionReport)> {
    let planner = WindowPlanner::new(grid, axis);
    let mut total = DemFields::new(grid.n_cells());
    let mut report = DepositionReport::default();
    for p in ranks {
        let w = planner.covering(grid, p.positions);
        let wg = grid.window(axis, w.lo, w.hi)?;
        let mut sums = DemFields::new(wg.n_cells());
        let r = Depositor::new(&wg).spread_sums(&wg, p, opts, &mut sums)?;
        w.add_into(grid.counts(), sums.as_slice(), total.as_mut_slice());
        report.particle_volume += r.particle_volume;
        report.relocated_particles += r.relocated_particles;
    }
    Depositor::new(grid).finish(grid, opts, &mut total, &mut report)?;
    Ok((total, report))
}

/// A deposition report as numbers, for the broadcast.
fn report_to_vec(r: &DepositionReport) -> [f64; 6] {
    [
        r.particle_volume,
        r.deposited_volume,
        r.relocated_particles as f64,
        r.overfull_cells as f64,
        r.redistributed_volume,
        r.peak_solid_fraction,
    ]
}

fn report_from(v: &[f64]) -> DepositionReport {
    DepositionReport {
        particle_volume: v[0],
        deposited_volume: v[1],
        relocated_particles: v[2] as usize,
        overfull_cells: v[3] as usize,
        redistributed_volume: v[4],
        peak_solid_fraction: v[5],
    }
}

/// Fails on every rank when `local` failed on any: this rank's own error, or a note that
/// another rank failed.
fn agree<T, E: std::fmt::Display>(comm: &Comm, what: &str, local: Result<T, E>) -> Result<T> {
    let failed = comm.max(if local.is_err() { 1.0 } else { 0.0 });
    match local {
        Err(e) => bail!("rank {}: {what}: {e}", comm.rank),
        Ok(_) if failed > 0.0 => bail!("rank {}: {what}: another rank failed", comm.rank),
        Ok(v) => Ok(v),
    }
}

impl RanksSide {
    /// The coupled side of rank `rs` (its particles carrying fluid forces,
    /// [`coupled_dem::allocate_fluid_forces`]) exchanging through `c` (the same on every
    /// rank); deposits the initial voidage so that the first interpolation sees the bed.
    /// Collective.
    ///
    /// # Errors
    /// When the initial deposition refuses the state (on every rank).
    pub fn new(rs: RankSim, c: Coupler) -> Result<Self> {
        let n = c.grid.n_cells();
        let root = rs.comm().rank == 0;
        let axis = rs.slabs.axis;
        let window = Layers::whole(&c.grid, axis);
        let mut side = RanksSide {
            planner: WindowPlanner::new(&c.grid, axis),
            window_grid: (*c.grid).clone(),
            window,
            windows: Vec::new(),
            fields: DemFields::new(if root { n } else { 0 }),
            eps_g: Vec::new(),
            sums: DemFields::new(n),
            total: DemFields::new(if root { n } else { 0 }),
            finisher: root.then(|| Depositor::new(&c.grid)),
            exchanged: 0,
            rs,
            c,
        };
        side.deposit()?;
        Ok(side)
    }

    /// The deposited fields of the whole bed after the last step: on rank 0, which sends
    /// them; an empty block on the other ranks, which keep only [`RanksSide::eps_g`].
    pub fn fields(&self) -> &DemFields {
        &self.fields
    }

    /// The gas volume fraction after the last step on this rank's window (every rank).
    pub fn eps_g(&self) -> &[f64] {
        &self.eps_g
    }

    /// This rank's window of the grid after the last step.
    pub fn window(&self) -> Layers {
        self.window
    }

    /// Values (f64, 8 bytes each) this rank has sent to or received from rank 0 in the
    /// coupling exchanges (gas, deposition sums, voidage) so far; 0 on rank 0, so that the
    /// sum over the ranks counts each message once.
    pub fn exchanged_values(&self) -> u64 {
        self.exchanged
    }

    /// Counts a message of `values` f64 between this rank and rank 0 (on the other rank).
    fn count_exchange(&mut self, values: usize) {
        if self.rs.comm().rank != 0 {
            self.exchanged += values as u64;
        }
    }

    /// Hands every rank the gas fields of its window: `whole` holds the whole grid's fields
    /// (u_g, grad p: six blocks) on rank 0 and is ignored elsewhere. Collective; returns this
    /// rank's six blocks.
    pub fn scatter_gas(&mut self, whole: &[f64]) -> Vec<f64> {
        let counts = self.c.grid.counts();
        let windows = &self.windows;
        let mine = self.rs.comm().scatter_from_root(|r| {
            let mut part = Vec::new();
            windows[r].extract(counts, whole, &mut part);
            part
        });
        self.count_exchange(mine.len());
        mine
    }

    /// Cells of this rank's window.
    pub fn window_cells(&self) -> usize {
        self.window_grid.n_cells()
    }

    /// Answers one fluid step on every rank: the gas `fluid` on this rank's window (from
    /// [`RanksSide::scatter_gas`]) of a step of `dt_f` s. The outcome is the whole bed's (the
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
            .c
            .interp
            .sampler(&self.window_grid, fluid, Some(&self.eps_g))
            .and_then(|gas_field| {
                set_fluid_forces(
                    &mut self.rs.sim.particles,
                    &gas_field,
                    self.c.gas,
                    &self.c.drag,
                    self.c.parcel,
                )
            });
        agree(self.rs.comm(), "interpolation", interpolated)?;
        let interp_s = ti.elapsed().as_secs_f64();
        let td = Instant::now();
        let sub = substeps(dt_f, self.c.dt_p_max);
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

    /// Moves this rank's window to the layers its particles (owned and ghosts) need now.
    /// Collective (a window refused on any rank fails on all).
    fn place_window(&mut self) -> Result<()> {
        let w = self
            .planner
            .covering(&self.c.grid, &self.rs.sim.particles.position);
        let built = if w == self.window && !self.eps_g.is_empty() {
            Ok(None)
        } else {
            self.c.grid.window(w.axis, w.lo, w.hi).map(Some)
        };
        if let Some(g) = agree(self.rs.comm(), "window of the grid", built)? {
            self.sums = DemFields::new(g.n_cells());
            self.window_grid = g;
            self.window = w;
        }
        Ok(())
    }

    /// Deposits the owned particles of every rank onto its window; rank 0 adds the windows'
    /// raw sums in rank order and finishes them (rank 0 keeps the fields it sends); the gas
    /// volume fraction of its window and the report reach every rank (not the other four
    /// fields, which only rank 0 sends). Collective.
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
            self.c
                .depositor
                .spread_sums(&self.window_grid, &mine, &self.c.opts, &mut self.sums);
        let report = agree(self.rs.comm(), "deposition", spread)?;
        // [lo, hi, the window's sums..., the report]
        let mut block = vec![self.window.lo as f64, self.window.hi as f64];
        block.extend_from_slice(self.sums.as_slice());
        block.extend(report_to_vec(&report));
        self.count_exchange(block.len());
        let parts = self.rs.comm().gather_to_root(&block);
        // [0 finished / 1 refused, the whole bed's report]
        let mut status = [0.0; 7];
        let mut refusal = Vec::new();
        if self.rs.comm().rank == 0 {
            match self.combine(&parts) {
                Ok(total) => status[1..].copy_from_slice(&report_to_vec(&total)),
                Err(e) => {
                    status[0] = 1.0;
                    refusal = e.to_string().into_bytes();
                }
            }
        }
        let comm = self.rs.comm();
        comm.broadcast(&mut status);
        if status[0] != 0.0 {
            comm.broadcast_bytes(&mut refusal);
            bail!("deposition: {}", String::from_utf8_lossy(&refusal));
        }
        let counts = self.c.grid.counts();
        let (windows, eps_g) = (&self.windows, self.fields.eps_g());
        self.eps_g = comm.scatter_from_root(|r| {
            let mut part = Vec::new();
            windows[r].extract(counts, eps_g, &mut part);
            part
        });
        self.count_exchange(self.eps_g.len());
        Ok(report_from(&status[1..]))
    }

    /// Rank 0: adds the ranks' windows of raw sums `parts` (as [`RanksSide::deposit`] sends
    /// them) in rank order, finishes them into the fields and keeps every rank's window;
    /// returns the whole bed's report.
    fn combine(&mut self, parts: &[Vec<f64>]) -> coupling::Result<DepositionReport> {
        let grid = &self.c.grid;
        let counts = grid.counts();
        let axis = self.window.axis;
        let total = self.total.as_mut_slice();
        total.fill(0.0);
        let mut report = DepositionReport::default();
        self.windows.clear();
        for part in parts {
            let w = Layers {
                axis,
                lo: part[0] as usize,
                hi: part[1] as usize,
            };
            let (sums, r) = part[2..].split_at(part.len() - 2 - 6);
            w.add_into(counts, sums, total);
            let r = report_from(r);
            report.particle_volume += r.particle_volume;
            report.relocated_particles += r.relocated_particles;
            self.windows.push(w);
        }
        self.finisher
            .as_mut()
            .expect("rank 0 finishes the deposition")
            .finish(grid, &self.c.opts, &mut self.total, &mut report)?;
        // the finished sums are the fields rank 0 sends; the old fields' block is the next
        // deposition's scratch (filled with zeros there)
        std::mem::swap(&mut self.fields, &mut self.total);
        Ok(report)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Beads straddling a cut at x = 80 mm, deposited as two ranks' sets (owner by centre),
    /// each onto its window (layers 16..48 of 64, across the cut), and combined in rank order: the deposited solid volume is the beads' volume
    /// sum 4/3 pi r^3 (computed here) to 1e-12 relative (Neumaier-summed cell volumes of
    /// weights summing to 1: ~1e-15 from rounding), and the fields equal a one-set
    /// deposition's to the rounding of the reassociated cell sums (1e-13 relative).
    #[test]
    fn deposition_across_the_cut_keeps_the_volume() {
        let grid = CouplingGrid::all_fluid([0.0; 3], 0.0025, [64, 8, 4]).unwrap();
        let (mut x, mut r, mut u, mut b) = (vec![], vec![], vec![], vec![]);
        let mut s = 0.3217f64;
        for i in 0..200 {
            s = (s * 3.91 * (1.0 - s)).clamp(1e-6, 1.0 - 1e-6);
            // centres within 2 mm of the cut, both sides
            let cx = 0.078 + 0.004 * s;
            x.push([
                cx,
                0.001 + 0.018 * ((i % 20) as f64 / 20.0),
                0.001 + 0.008 * s,
            ]);
            r.push(0.0005 + 0.0001 * s);
            u.push([0.1 * s, -0.2, 0.05]);
            b.push(1.0e4 * (1.0 + s));
        }
        let volume: f64 = r.iter().map(|r| 4.0 / 3.0 * PI * r * r * r).sum();
        let side = |lower: bool| -> Vec<usize> {
            (0..x.len())
                .filter(|&i| (x[i][0] < 0.08) == lower)
                .collect()
        };
        // positions, radii, velocities, beta of each rank's beads
        type Set = (Vec<[f64; 3]>, Vec<f64>, Vec<[f64; 3]>, Vec<f64>);
        let sets: Vec<Set> = [true, false]
            .iter()
            .map(|&lo| {
                let idx = side(lo);
                (
                    idx.iter().map(|&i| x[i]).collect(),
                    idx.iter().map(|&i| r[i]).collect(),
                    idx.iter().map(|&i| u[i]).collect(),
                    idx.iter().map(|&i| b[i]).collect(),
                )
            })
            .collect();
        assert!(sets.iter().all(|s| s.0.len() > 50), "both ranks hold beads");
        let planner = WindowPlanner::new(&grid, 0);
        for s in &sets {
            let w = planner.covering(&grid, &s.0);
            assert_eq!(
                (w.lo, w.hi),
                (16, 48),
                "a window across the cut, not the grid"
            );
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
        let opts = DepositOptions::default();
        let (two, report) = deposit_parts(&grid, 0, &parts, &opts).unwrap();
        assert_eq!(report.redistributed_volume, 0.0, "no cell overfull here");
        let rel = (report.deposited_volume - volume).abs() / volume;
        println!(
            "deposited {:e} m^3 against {volume:e} m^3: {rel:e}",
            report.deposited_volume
        );
        assert!(rel < 1e-12, "volume off by {rel:e}");
        let solid: f64 = (0..grid.n_cells())
            .map(|c| (1.0 - two.eps_g()[c]) * grid.fluid_volume(c))
            .sum();
        assert!(
            approx::abs_diff_eq!(solid, volume, epsilon = 1e-12 * volume),
            "solid in the fields {solid:e}"
        );
        let whole = coupling::Particles {
            positions: &x,
            radii: &r,
            velocities: &u,
            beta: DragWeights::Beta(&b),
        };
        let mut one = DemFields::new(grid.n_cells());
        Depositor::new(&grid)
            .deposit(&grid, &whole, &opts, &mut one)
            .unwrap();
        let scale = one.as_slice().iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (a, c) in two.as_slice().iter().zip(one.as_slice()) {
            assert!(
                approx::abs_diff_eq!(a, c, epsilon = 1e-13 * scale),
                "{a} against {c}"
            );
        }
    }
}
