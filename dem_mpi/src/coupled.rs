//! The DEM side of a coupled run on MPI ranks, one master: every rank steps its slab
//! ([`RankSim`]: ghosts, migration) through a fluid step's substeps with the fluid forces of
//! its owned particles, and deposits its owned particles; the ranks' raw deposition sums are
//! gathered on rank 0 and added there in rank order ([`combine_in_rank_order`], so the fields
//! do not depend on MPI's reduction order), rank 0 redistributes and finishes them and
//! broadcasts the fields back. The gas fields reach every rank from rank 0 (which alone talks
//! to the fluid side, see the `dem_mpi_coupled` program). The per-particle arithmetic is
//! `coupled_dem`'s own ([`set_fluid_forces`], [`SubstepTally`]) and `coupling`'s
//! ([`Interpolator`], [`Depositor`]).

use crate::comm::Comm;
use crate::rank::RankSim;
use crate::wire::{decode, encode};
use anyhow::{bail, Result};
use coupled_dem::{set_fluid_forces, substeps, Coupler, StepOutcome, SubstepTally};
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
    /// The deposited fields of the whole bed after the last step, on rank 0, which sends them
    /// (an empty block on the other ranks).
    fields: DemFields,
    /// The gas volume fraction of the whole bed after the last step, per cell (on every rank:
    /// what the next interpolation corrects the gas with).
    eps_g: Vec<f64>,
    /// This rank's raw deposition sums.
    sums: DemFields,
}

/// Sums the ranks' raw deposition sums `parts` (one block each, all of one length) cell by
/// cell, in the order given (rank 0 first): the same additions whatever MPI's reduction
/// order would have been.
pub fn combine_in_rank_order(parts: &[Vec<f64>]) -> Vec<f64> {
    let mut total = vec![0.0; parts.first().map_or(0, Vec::len)];
    for part in parts {
        assert_eq!(part.len(), total.len(), "deposition blocks of one grid");
        for (t, x) in total.iter_mut().zip(part) {
            *t += x;
        }
    }
    total
}

/// Deposits the particles of each of `ranks` (one particle set per rank) with
/// [`Depositor::spread_sums`], combines the sums in rank order and finishes them on `grid`:
/// the fields of the union, and the report (particle volume and relocations summed over the
/// ranks).
///
/// # Errors
/// As [`Depositor::deposit`].
pub fn deposit_parts(
    depositor: &mut Depositor,
    grid: &CouplingGrid,
    ranks: &[coupling::Particles<'_>],
    opts: &DepositOptions,
) -> coupling::Result<(DemFields, DepositionReport)> {
    let mut sums = DemFields::new(grid.n_cells());
    let mut parts = Vec::new();
    for p in ranks {
        let r = depositor.spread_sums(grid, p, opts, &mut sums)?;
        parts.push((sums.as_slice().to_vec(), r));
    }
    let report = finish_parts(depositor, grid, opts, &parts, &mut sums)?;
    Ok((sums, report))
}

/// Combines the ranks' raw sums and partial reports `parts` (rank order) into `sums` and
/// finishes them ([`Depositor::finish`]); returns the whole bed's report.
fn finish_parts(
    depositor: &mut Depositor,
    grid: &CouplingGrid,
    opts: &DepositOptions,
    parts: &[(Vec<f64>, DepositionReport)],
    sums: &mut DemFields,
) -> coupling::Result<DepositionReport> {
    let mut report = DepositionReport::default();
    for (_, r) in parts {
        report.particle_volume += r.particle_volume;
        report.relocated_particles += r.relocated_particles;
    }
    let blocks: Vec<Vec<f64>> = parts.iter().map(|(b, _)| b.clone()).collect();
    sums.as_mut_slice()
        .copy_from_slice(&combine_in_rank_order(&blocks));
    depositor.finish(grid, opts, sums, &mut report)?;
    Ok(report)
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
        let mut side = RanksSide {
            rs,
            fields: DemFields::new(if root { n } else { 0 }),
            eps_g: Vec::new(),
            sums: DemFields::new(n),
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

    /// The gas volume fraction of the whole bed after the last step, per cell (every rank).
    pub fn eps_g(&self) -> &[f64] {
        &self.eps_g
    }

    /// Answers one fluid step on every rank: the gas `fluid` (the same on every rank) of a
    /// step of `dt_f` s. The outcome is the whole bed's (the same on every rank); its wall
    /// times are this rank's.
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
            .sampler(&self.c.grid, fluid, Some(&self.eps_g))
            .and_then(|gas_field| {
                set_fluid_forces(
                    &mut self.rs.sim.particles,
                    &gas_field,
                    Some(&mut self.rs.beta),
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

    /// Deposits the owned particles of every rank, combined on rank 0 in rank order and
    /// finished there (rank 0 keeps the fields it sends); the gas volume fraction and the
    /// report reach every rank (not the other four fields, which only rank 0 sends).
    /// Collective.
    fn deposit(&mut self) -> Result<DepositionReport> {
        let p = &self.rs.sim.particles;
        let ghost = &self.rs.sim.ghost;
        let own: Vec<usize> = (0..p.len()).filter(|&i| !is_ghost(ghost, i)).collect();
        let pick3 = |v: &[[f64; 3]]| own.iter().map(|&i| v[i]).collect::<Vec<_>>();
        let pick = |v: &[f64]| own.iter().map(|&i| v[i]).collect::<Vec<_>>();
        let (x, u, r, b) = (
            pick3(&p.position),
            pick3(&p.velocity),
            pick(&p.radius),
            pick(&self.rs.beta),
        );
        let mine = coupling::Particles {
            positions: &x,
            radii: &r,
            velocities: &u,
            beta: DragWeights::Beta(&b),
        };
        let spread =
            self.c
                .depositor
                .spread_sums(&self.c.grid, &mine, &self.c.opts, &mut self.sums);
        let report = agree(self.rs.comm(), "deposition", spread)?;
        let mut block = self.sums.as_slice().to_vec();
        block.extend(report_to_vec(&report));
        let comm = self.rs.comm();
        let parts = comm.gather_to_root(&encode(&block));
        let mut answer = Vec::new();
        if comm.rank == 0 {
            let n = self.sums.as_slice().len();
            let parts: Vec<(Vec<f64>, DepositionReport)> = parts
                .iter()
                .map(|b| {
                    let mut v: Vec<f64> = decode(b);
                    let r = report_from(&v[n..]);
                    v.truncate(n);
                    (v, r)
                })
                .collect();
            let finished = finish_parts(
                &mut self.c.depositor,
                &self.c.grid,
                &self.c.opts,
                &parts,
                &mut self.sums,
            )
            .map(|total| {
                let mut out = self.sums.eps_g().to_vec();
                out.extend(report_to_vec(&total));
                out
            })
            .map_err(|e| e.to_string());
            answer = encode(&finished);
            if finished.is_ok() {
                // the finished sums are the fields rank 0 sends; the old fields' block is the
                // next deposition's scratch (spread_sums overwrites all of it)
                std::mem::swap(&mut self.fields, &mut self.sums);
            }
        }
        comm.broadcast_bytes(&mut answer);
        let finished: std::result::Result<Vec<f64>, String> = decode(&answer);
        let mut out = match finished {
            Ok(v) => v,
            Err(e) => bail!("deposition: {e}"),
        };
        let n = self.c.grid.n_cells();
        let report = report_from(&out[n..]);
        out.truncate(n);
        self.eps_g = out;
        Ok(report)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Beads straddling a cut at x = 10 mm, deposited as two ranks' sets (owner by centre)
    /// and combined in rank order: the deposited solid volume is the beads' volume
    /// sum 4/3 pi r^3 (computed here) to 1e-12 relative (Neumaier-summed cell volumes of
    /// weights summing to 1: ~1e-15 from rounding), and the fields equal a one-set
    /// deposition's to the rounding of the reassociated cell sums (1e-13 relative).
    #[test]
    fn deposition_across_the_cut_keeps_the_volume() {
        let grid = CouplingGrid::all_fluid([0.0; 3], 0.0025, [8, 8, 4]).unwrap();
        let (mut x, mut r, mut u, mut b) = (vec![], vec![], vec![], vec![]);
        let mut s = 0.3217f64;
        for i in 0..200 {
            s = (s * 3.91 * (1.0 - s)).clamp(1e-6, 1.0 - 1e-6);
            // centres within 2 mm of the cut, both sides
            let cx = 0.008 + 0.004 * s;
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
                .filter(|&i| (x[i][0] < 0.01) == lower)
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
        let mut dep = Depositor::new(&grid);
        let (two, report) = deposit_parts(&mut dep, &grid, &parts, &opts).unwrap();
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
        dep.deposit(&grid, &whole, &opts, &mut one).unwrap();
        let scale = one.as_slice().iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (a, c) in two.as_slice().iter().zip(one.as_slice()) {
            assert!(
                approx::abs_diff_eq!(a, c, epsilon = 1e-13 * scale),
                "{a} against {c}"
            );
        }
    }
}
