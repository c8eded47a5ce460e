//! A distributed start: no rank builds or holds the whole run. Every rank generates the
//! scene's insertion twice, holding neither pass whole ([`dem::Scene::each_inserted`]): first
//! keeping the positions of its stride of the particles (every R-th, 24 B a particle: the cuts'
//! partial sums), from which the boxes are cut by particle count (or the given cuts); then
//! keeping only its own box's particles, of which it builds its run (state, lists, first
//! forces) with the whole insertion's time step and skin. The cuts are then moved to equal
//! work by one redistribution, as a start from the whole run would place them (work weights
//! from the lists, [`crate::decomp::work_weights`]). A scene with a random fill keeps the
//! particles that fill must avoid while it is placed.

use crate::comm::Comm;
use crate::rank::{initial_decomp, Options, RankSim};
use anyhow::Result;
use dem::particles::Particles;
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
    let (rank, size) = (comm.rank, comm.size);
    // this rank's stride of the positions: its share of the cuts' sums
    let (mut stride, mut i) = (Vec::new(), 0usize);
    let bounds = scene.each_inserted(|q| {
        if i % size == rank {
            stride.push(q.position);
        }
        i += 1;
    })?;
    let decomp = initial_decomp(&comm, opts, &stride, &vec![1.0; stride.len()])?;
    drop(stride);
    let mut mine = Particles::default();
    scene.each_inserted(|q| {
        if decomp.owner(q.position) == rank {
            mine.push(q);
        }
    })?;
    let mut part = scene.build_selected(mine, &bounds)?;
    prepare(&mut part);
    RankSim::from_part(part, comm, opts, decomp, bounds.count)
}
