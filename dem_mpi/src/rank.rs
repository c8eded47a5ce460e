//! One rank's part of a distributed DEM run: its box's particles plus ghosts, the step (the
//! `dem` kernels between the exchanges) and the redistribution at neighbour-list rebuilds
//! (rebalance, migration with histories, new ghost layers). Every exchange runs along the cut
//! axes in turn ([`crate::decomp`]).

use crate::checkpoint::RankState;
use crate::comm::Comm;
use crate::decomp::{balance, longest_axis, work_weights, Decomp};
use crate::history::{self, HistoryMap};
use crate::state::{self, Row};
use crate::wire::{decode, encode, select, GhostUpdate, Migrants, Record};
use anyhow::{bail, Result};
use dem::particles::Particles;
use dem::sim::{is_ghost, StepStats};
use dem::Simulation;
use std::borrow::Cow;
use std::collections::{HashMap, HashSet};

/// How the boxes are chosen.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// Slabs: the axis normal to the cuts (0, 1, 2); `None`: the longest extent of the
    /// particles. Not with `grid`.
    pub axis: Option<usize>,
    /// Fixed initial cuts, m: for slabs R - 1 values; for a grid the cuts of each axis in
    /// turn, x's first. `None`: equal work (weighted particle counts).
    pub cuts: Option<Vec<f64>>,
    /// A grid of ranks along x, y and z (their product the rank count), cut to equal work
    /// along each axis; `None`: slabs.
    pub grid: Option<[usize; 3]>,
    /// Move the cuts to equal work (weighted particle counts) at every neighbour-list rebuild.
    pub rebalance: bool,
}

/// Bytes and particles that crossed between ranks (this rank's sends).
#[derive(Clone, Copy, Debug, Default)]
pub struct Traffic {
    /// Bytes of ghost messages (new ghost layers and per-step updates).
    pub ghost_bytes: u64,
    /// Bytes of migrant messages (particles and their histories).
    pub migrant_bytes: u64,
    /// Particles sent away as migrants.
    pub migrants: u64,
    /// Pair histories sent with migrants that were not zero (contacts in progress).
    pub migrant_active_histories: u64,
    /// Redistributions (neighbour-list rebuilds of the whole run).
    pub redistributions: u64,
    /// Wall time in the step's messages (ghost updates, reductions; waiting for the other
    /// ranks included), s.
    pub message_seconds: f64,
}

/// One rank's state.
pub struct RankSim {
    /// The local simulation: owned particles and ghosts (`sim.ghost` marks the ghosts).
    pub sim: Simulation,
    /// The current boxes.
    pub decomp: Decomp,
    /// What this rank sent.
    pub traffic: Traffic,
    comm: Comm,
    ghost_width: f64,
    rebalance: bool,
    /// Per cut axis (in exchange order), the local indices of the particles sent as ghosts to
    /// the neighbour below / above (owned ones and ghosts received along earlier axes).
    send_idx: Vec<[Vec<usize>; 2]>,
    /// Per cut axis, the local indices of the ghosts received from below / above, in order.
    recv_idx: Vec<[Vec<usize>; 2]>,
    /// The common mass of all particles of the run, when they are equal, kg.
    uniform_mass: Option<f64>,
}

impl RankSim {
    /// The rank of a distributed start: `part` is the run of this rank's box's particles
    /// alone, built by every rank for its own box of `decomp` (cut by particle count, or the
    /// given cuts; [`crate::start`]) out of a scene of `n_total` particles. The ghosts and lists
    /// are built, the cuts moved to equal work (as a start from the whole run would place
    /// them) unless they were given, and the first forces evaluated. Collective.
    ///
    /// # Errors
    /// More ranks than particles, bad cuts, boxes thinner than the neighbour cutoff, particles
    /// with an external-force array (a coupled run folds its pressure force into the drag),
    /// frozen regions. The fluid forces (`drag`: the drag coefficient V_p beta_p, which the
    /// deposition also spreads, and the target velocity) are carried with the particles.
    pub fn from_part(
        part: Simulation,
        comm: Comm,
        opts: &Options,
        decomp: Decomp,
        n_total: usize,
    ) -> Result<Self> {
        refuse_unsupported(&part, &comm, n_total, opts)?;
        let ghost_width = 2.0 * comm.max(part.particles.max_radius()) + part.neighbours.skin;
        decomp.check(ghost_width)?;
        let mut rs = Self::of_owned(
            part,
            decomp,
            comm,
            opts,
            ghost_width,
            &HistoryMap::default(),
        );
        if opts.cuts.is_none() {
            rs.redistribute_with(true)?;
        }
        Ok(rs.first_forces())
    }

    /// The first force pass of a start, the step statistics summed over the ranks and the
    /// guard's references taken from them. Collective.
    fn first_forces(mut self) -> Self {
        let rs = &mut self;
        let site = rs.sim.force_stage();
        let (ke_t, ke_r, pe, _) = rs.sim.kinetic_and_potential();
        rs.reduce_stats(ke_t, ke_r, pe, 0.0);
        let _ = site;
        let scale = rs.comm.sum(&[rs.sim.potential_scale()])[0];
        let stats = rs.sim.stats.clone();
        rs.sim.guard.start(&stats, scale);
        self
    }

    /// The local simulation and the communicator, the rest of the rank's state dropped (the
    /// end of a run: [`crate::gather::whole_on_root`]).
    pub fn into_sim_and_comm(self) -> (Simulation, Comm) {
        (self.sim, self.comm)
    }

    /// The rank of a run resumed on another rank count: `full` is the whole run as a set
    /// written by other ranks holds it ([`crate::checkpoint::Loaded::Gathered`]: every
    /// particle with its stored forces, the run's clock, stats and guard; no lists), or as one
    /// process wrote it (with its lists), `map` its tangential histories. Lists are built
    /// where `full` has none, the boxes cut anew as at a start (work weights, `opts`) and every
    /// rank takes its box with its histories; no force pass (the next step's first half kick
    /// uses the stored forces, as in the run that wrote the set), and the guard goes on from
    /// the run's state. Collective.
    ///
    /// # Errors
    /// As [`RankSim::from_part`].
    pub fn redistributed(
        mut full: Simulation,
        map: &HistoryMap,
        comm: Comm,
        opts: &Options,
    ) -> Result<Self> {
        // a one process's state comes with its lists (valid for its positions): the work
        // weights need no second build of the whole bed's
        if full.neighbours.offsets.len() != full.particles.len() + 1 {
            full.rebuild();
        }
        Self::split(full, map, comm, opts)
    }

    /// `full` (identical on every rank) cut into boxes (`opts`): this rank's owned particles with
    /// their ghosts and lists, histories from `map`. Collective.
    fn split(full: Simulation, map: &HistoryMap, comm: Comm, opts: &Options) -> Result<Self> {
        let n = full.particles.len();
        refuse_unsupported(&full, &comm, n, opts)?;
        let ghost_width = 2.0 * full.particles.max_radius() + full.neighbours.skin;
        let weights = work_weights(&full.particles, &full.neighbours);
        let p = &full.particles;
        // this rank's stride of the particles: its share of the cuts' sums
        let stride = (comm.rank..n).step_by(comm.size);
        let x: Vec<_> = stride.clone().map(|i| p.position[i]).collect();
        let w: Vec<f64> = stride.map(|i| weights[i]).collect();
        let decomp = initial_decomp(&comm, opts, &x, &w)?;
        drop(weights);
        decomp.check(ghost_width)?;
        let mine = (0..n).filter(|&i| decomp.owner(full.particles.position[i]) == comm.rank);
        let particles = select(&full.particles, mine);
        let mut sim = full;
        sim.particles = particles;
        Ok(Self::of_owned(sim, decomp, comm, opts, ghost_width, map))
    }

    /// The rank whose run `sim` holds its owned particles of `decomp` only: the ghosts and
    /// lists built, the histories taken from `map`. Collective.
    fn of_owned(
        mut sim: Simulation,
        decomp: Decomp,
        comm: Comm,
        opts: &Options,
        ghost_width: f64,
        map: &HistoryMap,
    ) -> Self {
        let uniform_mass = uniform_mass(&comm, &sim.particles);
        sim.ghost = vec![false; sim.particles.len()];
        let mut rs = RankSim {
            sim,
            decomp,
            traffic: Traffic::default(),
            comm,
            ghost_width,
            rebalance: opts.rebalance,
            send_idx: Vec::new(),
            recv_idx: Vec::new(),
            uniform_mass,
        };
        rs.build_ghosts_and_lists(map);
        rs
    }

    /// This rank's whole state as a checkpoint part (see [`crate::checkpoint`]).
    pub fn to_state(&self, scene_text: &str) -> RankState<'_> {
        RankState {
            format_version: crate::checkpoint::FORMAT_VERSION,
            ranks: self.comm.size,
            rank: self.comm.rank,
            scene_text: scene_text.to_string(),
            sim: Cow::Borrowed(&self.sim),
            ghost: Cow::Borrowed(&self.sim.ghost),
            decomp: self.decomp.clone(),
            send_idx: self.send_idx.clone(),
            recv_idx: self.recv_idx.clone(),
            uniform_mass: self.uniform_mass,
            ghost_width: self.ghost_width,
            rebalance: self.rebalance,
        }
    }

    /// The rank of a resumed run: exactly the state [`RankSim::to_state`] took (the traffic
    /// counters start again at zero).
    pub fn from_state(state: RankState<'static>, comm: Comm) -> Self {
        let mut sim = state.sim.into_owned();
        sim.ghost = state.ghost.into_owned();
        RankSim {
            sim,
            decomp: state.decomp,
            traffic: Traffic::default(),
            comm,
            ghost_width: state.ghost_width,
            rebalance: state.rebalance,
            send_idx: state.send_idx,
            recv_idx: state.recv_idx,
            uniform_mass: state.uniform_mass,
        }
    }

    /// This rank's index.
    pub fn rank(&self) -> usize {
        self.comm.rank
    }

    /// The communicator.
    pub fn comm(&self) -> &Comm {
        &self.comm
    }

    /// Advances one time step on all ranks together.
    ///
    /// # Errors
    /// The stability guard's diagnosis (on the rank that saw it; the others report that a
    /// rank failed), or a redistribution error.
    pub fn step(&mut self) -> Result<()> {
        let before = self.sim.stats.clone();
        let (work, disp2) = self.sim.kick_drift();
        let t0 = std::time::Instant::now();
        self.update_ghosts();
        let disp2 = self.comm.max(disp2);
        self.traffic.message_seconds += t0.elapsed().as_secs_f64();
        if disp2 > self.sim.neighbours.rebuild_displacement2() {
            self.redistribute()?;
        }
        let site = self.sim.force_stage();
        let (ke_t, ke_r, pe, bad, work2) = self.sim.kick_and_energies();
        let t1 = std::time::Instant::now();
        self.reduce_stats(ke_t, ke_r, pe, work + work2);
        self.traffic.message_seconds += t1.elapsed().as_secs_f64();
        self.sim.stats.external_work += before.external_work;
        self.sim.step += 1;
        self.sim.time += self.sim.dt;
        let mut guard = self.sim.guard.clone();
        let scale = guard.potential_scale;
        let verdict = guard.check(&self.sim, &before, bad, site, scale);
        self.sim.guard = guard;
        let t2 = std::time::Instant::now();
        let failed = self.comm.max(if verdict.is_err() { 1.0 } else { 0.0 });
        self.traffic.message_seconds += t2.elapsed().as_secs_f64();
        match verdict {
            Err(e) => bail!("rank {}: {e}", self.comm.rank),
            Ok(()) if failed > 0.0 => bail!("rank {}: another rank failed", self.comm.rank),
            Ok(()) => Ok(()),
        }
    }

    /// Replaces the local step statistics by the sums over all ranks (energies, contacts,
    /// wall forces; largest overlap); `work` is this rank's external work of the step, J.
    fn reduce_stats(&mut self, ke_t: f64, ke_r: f64, pe: f64, work: f64) {
        let s = &self.sim.stats;
        let mut local = vec![
            ke_t,
            ke_r,
            pe,
            s.elastic,
            // A contact across a face is counted on both of its ranks, with one ghost each.
            s.pair_contacts as f64 - 0.5 * s.ghost_pair_contacts as f64,
            s.wall_contacts as f64,
            work,
        ];
        for f in &s.wall_force {
            local.extend_from_slice(f);
        }
        let g = self.comm.sum(&local);
        // the largest overlap, of pairs and of walls: one reduction for the three
        let overlap = self.comm.max_each(&[
            s.max_overlap_ratio,
            s.max_pair_overlap_ratio,
            s.max_wall_overlap_ratio,
        ]);
        let wall_force = g[7..].chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
        self.sim.stats = StepStats {
            kinetic_translational: g[0],
            kinetic_rotational: g[1],
            potential: g[2],
            elastic: g[3],
            pair_contacts: g[4].round() as u64,
            ghost_pair_contacts: 0,
            wall_contacts: g[5] as u64,
            max_overlap_ratio: overlap[0],
            max_pair_overlap_ratio: overlap[1],
            max_wall_overlap_ratio: overlap[2],
            wall_force,
            external_work: g[6],
        };
    }

    /// Sends the moving state of this rank's ghosts to its neighbours and takes theirs, along
    /// one cut axis after the other (a ghost passed on along a later axis carries the state
    /// just received along an earlier one).
    fn update_ghosts(&mut self) {
        let axes: Vec<usize> = self.decomp.cut_axes().collect();
        for (k, &a) in axes.iter().enumerate() {
            let peers = self.decomp.neighbours(self.comm.rank, a);
            let p = &self.sim.particles;
            let msg: [Vec<u8>; 2] = std::array::from_fn(|s| {
                let u: GhostUpdate = self.send_idx[k][s]
                    .iter()
                    .map(|&i| [p.position[i], p.velocity[i], p.omega[i]])
                    .collect();
                encode(&u)
            });
            self.traffic.ghost_bytes += sent_bytes(peers, &msg);
            let got = self.comm.exchange(peers, [&msg[0], &msg[1]]);
            let p = &mut self.sim.particles;
            for (idx, bytes) in self.recv_idx[k].iter().zip(&got) {
                if idx.is_empty() {
                    continue;
                }
                let u: GhostUpdate = decode(bytes);
                for (&i, [x, v, w]) in idx.iter().zip(u) {
                    p.position[i] = x;
                    p.velocity[i] = v;
                    p.omega[i] = w;
                }
            }
        }
    }

    /// At a rebuild: drops the ghosts, rebalances the cuts, migrates, and builds new ghost
    /// layers and lists, carrying every tangential history by particle id.
    fn redistribute(&mut self) -> Result<()> {
        self.redistribute_with(self.rebalance)
    }

    /// [`RankSim::redistribute`], the cuts moved to equal work if `rebalance`.
    fn redistribute_with(&mut self, rebalance: bool) -> Result<()> {
        let mut map = history::collect(&self.sim.particles, &self.sim.neighbours, &self.sim.ghost);
        let weights = rebalance.then(|| work_weights(&self.sim.particles, &self.sim.neighbours));
        let ghost = std::mem::take(&mut self.sim.ghost);
        let p = &self.sim.particles;
        let owned: Vec<usize> = (0..p.len()).filter(|&i| !is_ghost(&ghost, i)).collect();
        if let Some(w) = weights {
            let x: Vec<_> = owned.iter().map(|&i| p.position[i]).collect();
            let w: Vec<f64> = owned.iter().map(|&i| w[i]).collect();
            balance(&mut self.decomp, &self.comm, &x, &w);
            self.decomp.check(self.ghost_width)?;
        }
        self.sim.particles = select(p, owned.into_iter());
        self.migrate(&mut map);
        self.build_ghosts_and_lists(&map);
        Ok(())
    }

    /// Sends owned particles outside this rank's box one box towards their owner, with their
    /// histories, along one cut axis after the other, until every particle is home.
    fn migrate(&mut self, map: &mut HistoryMap) {
        let axes: Vec<usize> = self.decomp.cut_axes().collect();
        for a in axes {
            self.migrate_along(a, map);
        }
    }

    /// [`RankSim::migrate`] along axis `a`: until every particle is in its owner's layer.
    fn migrate_along(&mut self, a: usize, map: &mut HistoryMap) {
        let peers = self.decomp.neighbours(self.comm.rank, a);
        let (lo, hi) = self.decomp.bounds(self.comm.rank, a);
        loop {
            let p = &self.sim.particles;
            let side_of = |i: usize| {
                let x = p.position[i][a];
                if x < lo {
                    Some(0)
                } else if x >= hi {
                    Some(1)
                } else {
                    None
                }
            };
            let leaving = (0..p.len()).filter(|&i| side_of(i).is_some()).count();
            if self.comm.sum_u64(&[leaving as u64])[0] == 0 {
                return;
            }
            let mut msg: [Vec<u8>; 2] = [Vec::new(), Vec::new()];
            for (s, out) in msg.iter_mut().enumerate() {
                let idx: Vec<usize> = (0..p.len()).filter(|&i| side_of(i) == Some(s)).collect();
                let mut ids: Vec<u32> = idx.iter().map(|&i| p.id[i]).collect();
                ids.sort_unstable();
                let mut m = history::entries_of(map, &ids);
                m.particles = idx.iter().map(|&i| Record::of(p, i)).collect();
                self.traffic.migrant_active_histories +=
                    m.pairs.iter().filter(|(_, h)| *h != [0.0; 3]).count() as u64;
                *out = encode(&m);
            }
            self.traffic.migrant_bytes += sent_bytes(peers, &msg);
            self.traffic.migrants += leaving as u64;
            let stay: Vec<usize> = (0..p.len()).filter(|&i| side_of(i).is_none()).collect();
            let got = self.comm.exchange(peers, [&msg[0], &msg[1]]);
            let mut next = select(p, stay.into_iter());
            for b in got.iter().filter(|b| !b.is_empty()) {
                let m: Migrants = decode(b);
                for r in &m.particles {
                    r.push_to(&mut next);
                }
                map.pairs.extend(m.pairs);
                map.walls.extend(m.walls);
            }
            self.sim.particles = next;
        }
    }

    /// Sends the particles within the neighbour cutoff of each face to that neighbour, one cut
    /// axis after the other (the ghosts received along an axis are candidates along the later
    /// ones), appends the ghosts received, rebuilds the lists and fills their histories from
    /// `map`.
    fn build_ghosts_and_lists(&mut self, map: &HistoryMap) {
        let owned = self.sim.particles.len();
        let axes: Vec<usize> = self.decomp.cut_axes().collect();
        let mut send_ids: Vec<[Vec<u32>; 2]> = Vec::with_capacity(axes.len());
        let mut recv_ids: Vec<[Vec<u32>; 2]> = Vec::with_capacity(axes.len());
        for &a in &axes {
            let (sent, got) = self.ghost_layer_along(a);
            send_ids.push(sent);
            recv_ids.push(got);
        }
        let ghost_ids: HashSet<u32> = self.sim.particles.id[owned..].iter().copied().collect();
        self.sim.neighbours.history.clear();
        self.sim.neighbours.wall_history.clear();
        self.sim.ghost.clear();
        self.sim.rebuild();
        let p = &self.sim.particles;
        self.sim.ghost = p.id.iter().map(|id| ghost_ids.contains(id)).collect();
        self.sim.neighbours.uniform_mass = self.uniform_mass;
        let only_touching = self.sim.law.pair_history_until_rebuild();
        history::apply(p, &mut self.sim.neighbours, map, only_touching);
        let index: HashMap<u32, usize> = p.id.iter().enumerate().map(|(i, &id)| (id, i)).collect();
        let to_idx = |ids: [Vec<u32>; 2]| ids.map(|ids| ids.iter().map(|id| index[id]).collect());
        self.send_idx = send_ids.into_iter().map(to_idx).collect();
        self.recv_idx = recv_ids.into_iter().map(to_idx).collect();
        self.traffic.redistributions += 1;
    }

    /// One axis of [`RankSim::build_ghosts_and_lists`]: sends every local particle within the
    /// ghost width of a face along `a` to the neighbour across it and appends what arrives;
    /// returns the ids sent and received, below / above.
    fn ghost_layer_along(&mut self, a: usize) -> ([Vec<u32>; 2], [Vec<u32>; 2]) {
        let w = self.ghost_width;
        let peers = self.decomp.neighbours(self.comm.rank, a);
        let (lo, hi) = self.decomp.bounds(self.comm.rank, a);
        let p = &self.sim.particles;
        let near = |s: usize, i: usize| {
            let x = p.position[i][a];
            if s == 0 {
                x < lo + w
            } else {
                x >= hi - w
            }
        };
        let recs: [Vec<Record>; 2] = std::array::from_fn(|s| {
            (0..p.len())
                .filter(|&i| near(s, i))
                .map(|i| Record::of(p, i))
                .collect()
        });
        let msg: [Vec<u8>; 2] = std::array::from_fn(|s| encode(&recs[s]));
        let sent = recs.map(|r| r.iter().map(|r| r.id).collect());
        self.traffic.ghost_bytes += sent_bytes(peers, &msg);
        let got = self.comm.exchange(peers, [&msg[0], &msg[1]]);
        let mut received: [Vec<u32>; 2] = [Vec::new(), Vec::new()];
        for s in 0..2 {
            if got[s].is_empty() {
                continue;
            }
            let recs: Vec<Record> = decode(&got[s]);
            for r in &recs {
                r.push_to(&mut self.sim.particles);
                received[s].push(r.id);
            }
        }
        (sent, received)
    }

    /// The final state of all particles, on rank 0 (empty elsewhere), sorted by id.
    pub fn gather_rows(&self) -> Vec<Row> {
        let mine = encode(&state::rows(&self.sim.particles, &self.sim.ghost));
        let mut all: Vec<Row> = self
            .comm
            .gather_to_root(&mine)
            .iter()
            .flat_map(|b| decode::<Vec<Row>>(b))
            .collect();
        all.sort_by_key(|r| r.id);
        all
    }

    /// This rank's owned particles.
    pub fn owned(&self) -> usize {
        self.sim.ghost.iter().filter(|g| !**g).count()
    }

    /// Width of the ghost layers, m: 2 r_max + the neighbour list's skin (every pair that can
    /// touch before the next rebuild has its partner within it).
    pub fn ghost_width(&self) -> f64 {
        self.ghost_width
    }
}

/// Bytes of `msg` that go to an existing neighbour (`peers`, below / above).
fn sent_bytes(peers: [Option<usize>; 2], msg: &[Vec<u8>; 2]) -> u64 {
    (0..2)
        .filter(|&s| peers[s].is_some())
        .map(|s| msg[s].len() as u64)
        .sum()
}

/// Refuses what the distributed engine does not carry: frozen regions, more ranks than the
/// run's `n` particles when the cuts are to be balanced, an external-force array.
fn refuse_unsupported(sim: &Simulation, comm: &Comm, n: usize, opts: &Options) -> Result<()> {
    if !sim.freeze_pending.is_empty() || sim.frozen_count() > 0 {
        bail!(
            "the scene has frozen regions ([[frozen]]): the distributed engine does not carry \
             frozen beads; run it on one rank (without --ranks)"
        );
    }
    // equal-work cuts need a particle per rank; given cuts may leave a box empty
    if comm.size > n && opts.cuts.is_none() {
        bail!(
            "ranks = {} but the scene has {n} particles; allowed: 1 <= ranks <= {n}",
            comm.size
        );
    }
    if sim.particles.external_force.is_some() {
        bail!("the particles carry an external-force array, which ranks do not pass on; allowed: none (a coupled run folds its pressure force into the linear drag)");
    }
    Ok(())
}

/// The common mass of all particles of the run (each rank holding `p`), when they are equal,
/// kg. Collective.
fn uniform_mass(comm: &Comm, p: &Particles) -> Option<f64> {
    let m_lo = comm.min(p.min_mass());
    let m_hi = comm.max(p.mass.iter().copied().fold(0.0, f64::max));
    (m_lo == m_hi).then_some(m_lo)
}

/// The boxes of a start: `opts`'s grid or slabs, cut to equal weight where no cuts are given,
/// over the run's particles, of which this rank counts a disjoint share (every rank's
/// together the whole run): at `position` (m), weighing `weight`. Collective.
///
/// # Errors
/// A grid whose rank count is not the run's, a grid with `axis`, a wrong number of cuts.
pub(crate) fn initial_decomp(
    comm: &Comm,
    opts: &Options,
    position: &[dem::vec3::Vec3],
    weight: &[f64],
) -> Result<Decomp> {
    let mut decomp = match opts.grid {
        Some(shape) => {
            let n: usize = shape.iter().product();
            if n != comm.size {
                bail!(
                    "--grid {}x{}x{} has {n} ranks but the run has {}; allowed: a grid whose \
                     product is the rank count",
                    shape[0],
                    shape[1],
                    shape[2],
                    comm.size
                );
            }
            if opts.axis.is_some() {
                bail!("--grid with --axis; allowed: one of them (--axis is the slabs' axis)");
            }
            let axis = (0..3).find(|&a| shape[a] > 1).unwrap_or(0);
            let mut decomp = Decomp {
                shape,
                cuts: std::array::from_fn(|a| vec![0.0; shape[a] - 1]),
                axis,
            };
            if let Some(c) = &opts.cuts {
                let want: usize = shape.iter().map(|p| p - 1).sum();
                if c.len() != want {
                    bail!(
                        "--cuts has {} values; allowed with --grid: the cuts of each axis in turn, x's first, (Px - 1) + (Py - 1) + (Pz - 1) = {want}",
                        c.len()
                    );
                }
                let mut rest = &c[..];
                for (cuts, p) in decomp.cuts.iter_mut().zip(shape) {
                    let (mine, more) = rest.split_at(p - 1);
                    *cuts = mine.to_vec();
                    rest = more;
                }
                return Ok(decomp);
            }
            decomp
        }
        None => {
            let axis = opts.axis.unwrap_or_else(|| longest_axis(comm, position));
            if let Some(c) = &opts.cuts {
                if c.len() != comm.size - 1 {
                    bail!(
                        "--cuts has {} values; allowed: exactly ranks - 1 = {}",
                        c.len(),
                        comm.size - 1
                    );
                }
                return Ok(Decomp::slabs(axis, c.clone()));
            }
            Decomp::slabs(axis, vec![0.0; comm.size - 1])
        }
    };
    balance(&mut decomp, comm, position, weight);
    Ok(decomp)
}
