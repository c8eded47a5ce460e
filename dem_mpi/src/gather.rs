//! The whole bed on rank 0 at the end of a run (the final state for the report and the VTK,
//! not a resume point), gathered one message at a time so that rank 0 never holds more than
//! the whole bed's particle arrays and one message besides: the ranks' lists are freed first,
//! the particles are placed straight into arrays sized for the whole bed, and every other rank
//! sends its records in messages of [`GATHER_CHUNK`].

use crate::rank::RankSim;
use crate::wire::{decode, empty_like, encode, Record};
use anyhow::{bail, Result};
use dem::neighbour::NeighbourList;
use dem::sim::is_ghost;
use dem::Simulation;

/// Particle records per gather message (~180 B each: about 47 MB).
pub const GATHER_CHUNK: usize = 1 << 18;

/// The whole bed of `n_total` particles on rank 0, sorted by id, with its lists rebuilt and
/// no tangential histories (they are the ranks' and stay in their step checkpoints); `None` on
/// the other ranks. Collective; consumes the rank.
///
/// # Errors
/// A particle count at the end different from `n_total`.
pub fn whole_on_root(rs: RankSim, n_total: usize) -> Result<Option<Simulation>> {
    let (mut sim, comm) = rs.into_sim_and_comm();
    // the rank's lists go first: the whole bed's are built at the end
    let builds = sim.neighbours.builds;
    sim.neighbours = NeighbourList::new(sim.neighbours.skin);
    sim.neighbours.builds = builds;
    let local = std::mem::take(&mut sim.particles);
    let ghost = std::mem::take(&mut sim.ghost);
    let owned: Vec<usize> = (0..local.len()).filter(|&i| !is_ghost(&ghost, i)).collect();
    drop(ghost);
    if comm.rank != 0 {
        let messages = owned.chunks(GATHER_CHUNK).map(|c| {
            let records: Vec<Record> = c.iter().map(|&i| Record::of(&local, i)).collect();
            encode(&records)
        });
        comm.send_parts_to_root(owned.len().div_ceil(GATHER_CHUNK) as u64, messages);
        return Ok(None);
    }
    let mut all = empty_like(&local);
    all.reserve(n_total);
    for &i in &owned {
        Record::of(&local, i).push_to(&mut all);
    }
    drop((local, owned));
    for r in 1..comm.size {
        comm.receive_parts_from(r, |bytes| {
            for rec in decode::<Vec<Record>>(&bytes) {
                rec.push_to(&mut all);
            }
        });
    }
    if all.len() != n_total {
        bail!("{} particles at the end, {n_total} at the start", all.len());
    }
    let mut by_id: Vec<u32> = (0..all.len() as u32).collect();
    by_id.sort_unstable_by_key(|&k| all.id[k as usize]);
    all.permute(&by_id);
    drop(by_id);
    sim.particles = all;
    sim.rebuild();
    Ok(Some(sim))
}
