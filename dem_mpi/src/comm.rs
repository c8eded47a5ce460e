//! The ranks' messages: collective reductions and byte-buffer exchanges with the two
//! neighbours along an axis of the rank grid.

use mpi::collective::SystemOperation;
use mpi::datatype::Equivalence;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

/// The world communicator of a run and this rank's place in it.
pub struct Comm {
    /// The communicator of all ranks.
    pub world: SimpleCommunicator,
    /// This rank.
    pub rank: usize,
    /// Number of ranks.
    pub size: usize,
}

impl Comm {
    /// Wraps the world communicator.
    pub fn new(world: SimpleCommunicator) -> Self {
        let (rank, size) = (world.rank() as usize, world.size() as usize);
        Comm { world, rank, size }
    }

    /// Waits until every rank has reached this point.
    pub fn barrier(&self) {
        self.world.barrier();
    }

    /// Element-wise sum over all ranks.
    pub fn sum(&self, x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; x.len()];
        self.world
            .all_reduce_into(x, &mut y[..], SystemOperation::sum());
        y
    }

    /// Element-wise sum over all ranks of counts.
    pub fn sum_u64(&self, x: &[u64]) -> Vec<u64> {
        let mut y = vec![0u64; x.len()];
        self.world
            .all_reduce_into(x, &mut y[..], SystemOperation::sum());
        y
    }

    /// Largest value over all ranks.
    pub fn max(&self, x: f64) -> f64 {
        let mut y = 0.0;
        self.world
            .all_reduce_into(&x, &mut y, SystemOperation::max());
        y
    }

    /// Element-wise largest value over all ranks.
    pub fn max_each(&self, x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; x.len()];
        self.world
            .all_reduce_into(x, &mut y[..], SystemOperation::max());
        y
    }

    /// Smallest value over all ranks.
    pub fn min(&self, x: f64) -> f64 {
        -self.max(-x)
    }

    /// Sends `to[0]` to the neighbour below and `to[1]` to the neighbour above (`peers`, where
    /// they exist; two different ranks) and returns what those two sent here (empty where
    /// there is no neighbour). Every rank of an axis's exchange calls it together.
    pub fn exchange(&self, peers: [Option<usize>; 2], to: [&[u8]; 2]) -> [Vec<u8>; 2] {
        let world = &self.world;
        let mut got = [Vec::new(), Vec::new()];
        mpi::request::scope(|scope| {
            let mut pending = Vec::new();
            for (side, peer) in peers.into_iter().enumerate() {
                if let Some(p) = peer {
                    pending.push(
                        world
                            .process_at_rank(p as i32)
                            .immediate_send(scope, to[side]),
                    );
                }
            }
            for (side, peer) in peers.into_iter().enumerate() {
                if let Some(p) = peer {
                    got[side] = world.process_at_rank(p as i32).receive_vec::<u8>().0;
                }
            }
            for r in pending {
                r.wait();
            }
        });
        got
    }

    /// On a rank other than 0: sends `parts` (`count` byte messages, the count first) to
    /// rank 0, one at a time, for [`Comm::receive_parts_from`].
    pub fn send_parts_to_root(&self, count: u64, parts: impl Iterator<Item = Vec<u8>>) {
        let root = self.world.process_at_rank(0);
        root.send(&count);
        for p in parts {
            root.send(&p[..]);
        }
    }

    /// On rank 0: the messages [`Comm::send_parts_to_root`] sends from rank `from`, each
    /// handed to `take` as it arrives (one held at a time).
    pub fn receive_parts_from(&self, from: usize, mut take: impl FnMut(Vec<u8>)) {
        let peer = self.world.process_at_rank(from as i32);
        let (count, _) = peer.receive::<u64>();
        for _ in 0..count {
            take(peer.receive_vec::<u8>().0);
        }
    }

    /// Gathers every rank's buffer on rank 0 (in rank order); other ranks get an empty list.
    pub fn gather_to_root<T: Equivalence + Clone>(&self, mine: &[T]) -> Vec<Vec<T>> {
        if self.rank == 0 {
            let mut all = vec![mine.to_vec()];
            for r in 1..self.size {
                all.push(self.world.process_at_rank(r as i32).receive_vec::<T>().0);
            }
            all
        } else {
            self.world.process_at_rank(0).send(mine);
            Vec::new()
        }
    }

    /// Every rank's `mine` (all of one length), one after the other in rank order, on every
    /// rank.
    pub fn all_gather<T: Equivalence + Clone + Default>(&self, mine: &[T]) -> Vec<T> {
        let mut all = vec![T::default(); mine.len() * self.size];
        self.world.all_gather_into(mine, &mut all[..]);
        all
    }

    /// Sends `parts[r]` to every rank r (this rank's own part stays here) and returns what
    /// every rank sent here, in rank order (each message counted once on each end; empty
    /// parts travel too, so every rank posts the same messages).
    pub fn all_to_all<T: Equivalence + Clone>(&self, parts: &[Vec<T>]) -> Vec<Vec<T>> {
        assert_eq!(parts.len(), self.size, "one part per rank");
        let world = &self.world;
        let mut got: Vec<Vec<T>> = vec![Vec::new(); self.size];
        mpi::request::scope(|scope| {
            let mut pending = Vec::new();
            for (r, part) in parts.iter().enumerate() {
                if r != self.rank {
                    pending.push(
                        world
                            .process_at_rank(r as i32)
                            .immediate_send(scope, &part[..]),
                    );
                }
            }
            for (r, slot) in got.iter_mut().enumerate() {
                *slot = if r == self.rank {
                    parts[r].clone()
                } else {
                    world.process_at_rank(r as i32).receive_vec::<T>().0
                };
            }
            for p in pending {
                p.wait();
            }
        });
        got
    }

    /// Hands every rank r its pair of buffers `part(r)`, made on rank 0 one rank at a time
    /// (one pair held there at a time beside rank 0's own); `part` runs on rank 0 only.
    /// Returns this rank's pair.
    pub fn scatter_pairs_from_root<A: Equivalence + Clone, B: Equivalence + Clone>(
        &self,
        mut part: impl FnMut(usize) -> (Vec<A>, Vec<B>),
    ) -> (Vec<A>, Vec<B>) {
        match self.rank {
            0 => {
                for r in 1..self.size {
                    let (a, b) = part(r);
                    let to = self.world.process_at_rank(r as i32);
                    to.send(&a[..]);
                    to.send(&b[..]);
                }
                part(0)
            }
            _ => {
                let root = self.world.process_at_rank(0);
                let a = root.receive_vec::<A>().0;
                (a, root.receive_vec::<B>().0)
            }
        }
    }

    /// Overwrites `x` on every rank with rank 0's `x` (all ranks pass the same length).
    pub fn broadcast(&self, x: &mut [f64]) {
        self.world.process_at_rank(0).broadcast_into(x);
    }
}
