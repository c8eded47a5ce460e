//! A distributed start: no rank builds the whole run. Every rank places the scene's particles
//! (the insertion alone: 96 B a particle, freed before the run is stepped), the boxes are cut
//! by particle count (or the given cuts), each rank builds the run of its own box's particles
//! only (its state, lists and first forces), and the cuts are then moved to equal work by one
//! redistribution, as a start from the whole run would place them (work weights from the
//! lists, [`crate::decomp::work_weights`]).

use crate::comm::Comm;
use crate::rank::{initial_decomp, Options, RankSim};
use anyhow::Result;
use dem::Simulation;

/// This rank's part of `scene` started on the ranks of `comm`; `prepare` is applied to the
/// part's run before it is cut (a coupled run allocates its fluid forces there). Collective.
///
/// # Errors
/// The scene's build errors; as [`RankSim::from_part`].
pub fn start(
    scene: &dem::Scene,
    comm: Comm,
    opts: &Options,
    prepare: impl FnOnce(&mut Simulation),
) -> Result<RankSim> {
    let all = scene.inserted()?;
    let n = all.len();
    let decomp = initial_decomp(&comm, opts, n, |i| all[i].position, |_| 1.0)?;
    let rank = comm.rank;
    let mut part = scene.build_part(&all, |q| decomp.owner(q.position) == rank)?;
    drop(all);
    prepare(&mut part);
    RankSim::from_part(part, comm, opts, decomp, n)
}
