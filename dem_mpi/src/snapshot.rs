//! VTK snapshots of a run on MPI ranks: one legacy VTK file of the whole bed, the format
//! `jetbed run` writes ([`dem::output`]), written by rank 0 array by array from every rank's
//! owned particles in rank order, so that rank 0 holds one rank's values of one array at a
//! time (24 B a particle for the positions), never the whole bed.

use crate::rank::RankSim;
use anyhow::{bail, Context, Result};
use dem::output::{vtk_array_bytes, vtk_array_start, vtk_begin, vtk_end, VTK_ARRAYS};
use dem::sim::is_ghost;
use std::io::Write;
use std::path::Path;

/// Writes the snapshot of the run of `rs` (`n_total` particles over all ranks) to `path`
/// (rank 0 writes; the file is made there). Collective.
///
/// # Errors
/// The file cannot be made or written (on every rank).
pub fn write_vtk(rs: &RankSim, path: &Path, n_total: usize) -> Result<()> {
    let (sim, comm) = (&rs.sim, rs.comm());
    let owned: Vec<usize> = (0..sim.particles.len())
        .filter(|&i| !is_ghost(&sim.ghost, i))
        .collect();
    let out = match comm.rank {
        0 => Some(
            std::fs::File::create(path)
                .map(|f| std::io::BufWriter::with_capacity(1 << 20, f))
                .with_context(|| format!("creating {}", path.display())),
        ),
        _ => None,
    };
    let opened = out.as_ref().is_none_or(Result::is_ok);
    if comm.max(if opened { 0.0 } else { 1.0 }) > 0.0 {
        match out {
            Some(Err(e)) => return Err(e),
            _ => bail!(
                "rank {}: the snapshot could not be made on rank 0",
                comm.rank
            ),
        }
    }
    let mut w = out.map(|o| o.expect("opened"));
    // a write error on rank 0 is kept while the other ranks' values are still received
    let mut failed: std::io::Result<()> = Ok(());
    let mut keep = |r: std::io::Result<()>| {
        if failed.is_ok() {
            failed = r;
        }
    };
    if let Some(w) = w.as_mut() {
        keep(vtk_begin(w, sim.step, sim.time, n_total));
    }
    let mut bytes = Vec::new();
    for array in VTK_ARRAYS {
        bytes.clear();
        vtk_array_bytes(&sim.particles, array, owned.iter().copied(), &mut bytes);
        match w.as_mut() {
            None => comm.send_parts_to_root(1, std::iter::once(std::mem::take(&mut bytes))),
            Some(w) => {
                keep(vtk_array_start(w, array, n_total).and_then(|()| w.write_all(&bytes)));
                for r in 1..comm.size {
                    comm.receive_parts_from(r, |part| keep(w.write_all(&part)));
                }
            }
        }
    }
    if let Some(w) = w.as_mut() {
        keep(vtk_end(w).and_then(|()| w.flush()));
    }
    let bad = comm.max(if failed.is_ok() { 0.0 } else { 1.0 }) > 0.0;
    match failed {
        Err(e) => Err(e).with_context(|| format!("writing {}", path.display())),
        Ok(()) if bad => bail!("rank {}: rank 0 could not write the snapshot", comm.rank),
        Ok(()) => Ok(()),
    }
}
