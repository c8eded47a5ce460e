//! The force pass: particle-particle contacts over the half list in two phases of disjoint
//! chunks (even chunks, then odd chunks), then particle-wall contacts per particle. No atomics:
//! each task owns the force slots it writes, and every per-particle sum runs in a fixed order
//! set by the neighbour list, so results are bitwise identical for any number of threads.

use crate::contact::{
    ContactGeometry, ContactLaw, PairCoefficients, SingleCoefficients, SingleLaneLaw,
};
use crate::history::{HistoryWord, PairHistory};
use crate::neighbour::NeighbourList;
use crate::pair_lanes::{pair_chunk_lanes, ChunkInput, ChunkSlots};
use crate::pair_lanes8::pair_chunk_lanes8;
use crate::particles::Particles;
use crate::vec3::*;
use crate::wall::Wall;
use rayon::prelude::*;

/// Particles per block of the wall pass (fixed, so the reduction order is fixed).
const WALL_BLOCK: usize = 4096;

/// Which contact produced the largest overlap.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OverlapSite {
    /// No contact.
    None,
    /// Between particles at indices (i, j).
    Pair(usize, usize),
    /// Between particle at index i and wall w.
    Wall(usize, usize),
}

/// Sums over one force evaluation.
#[derive(Clone, Debug)]
pub struct ForceStats {
    /// Elastic energy in all contact springs, J.
    pub elastic_energy: f64,
    /// Number of particle-particle contacts (with a ghost mask: those with an owned particle).
    pub pair_contacts: u64,
    /// Of those, the contacts between an owned particle and a ghost (0 without ghosts): each is
    /// counted on both ranks that hold its particles.
    pub ghost_pair_contacts: u64,
    /// Number of particle-wall contacts.
    pub wall_contacts: u64,
    /// Largest overlap divided by the smaller radius of the pair (or the particle's radius).
    pub max_overlap_ratio: f64,
    /// Where the largest overlap is.
    pub max_overlap_site: OverlapSite,
    /// Largest particle-particle overlap divided by the smaller radius of the pair (0 without
    /// pair contacts).
    pub max_pair_overlap_ratio: f64,
    /// Largest particle-wall overlap divided by the particle's radius (0 without wall contacts).
    pub max_wall_overlap_ratio: f64,
    /// Force exerted by the particles on each wall, N.
    pub wall_force: Vec<Vec3>,
    /// Wall time of the particle-particle part, s.
    pub pair_seconds: f64,
    /// Wall time of the particle-wall part, s.
    pub wall_seconds: f64,
}

impl ForceStats {
    pub(crate) fn empty(nwall: usize) -> Self {
        ForceStats {
            elastic_energy: 0.0,
            pair_contacts: 0,
            ghost_pair_contacts: 0,
            wall_contacts: 0,
            max_overlap_ratio: 0.0,
            max_overlap_site: OverlapSite::None,
            max_pair_overlap_ratio: 0.0,
            max_wall_overlap_ratio: 0.0,
            wall_force: vec![[0.0; 3]; nwall],
            pair_seconds: 0.0,
            wall_seconds: 0.0,
        }
    }

    /// Adds `o` after `self` (fixed order keeps sums reproducible).
    fn merge(&mut self, o: ForceStats) {
        self.elastic_energy += o.elastic_energy;
        self.pair_contacts += o.pair_contacts;
        self.ghost_pair_contacts += o.ghost_pair_contacts;
        self.wall_contacts += o.wall_contacts;
        if o.max_overlap_ratio > self.max_overlap_ratio {
            self.max_overlap_ratio = o.max_overlap_ratio;
            self.max_overlap_site = o.max_overlap_site;
        }
        for (a, b) in self.wall_force.iter_mut().zip(o.wall_force) {
            *a = add(*a, b);
        }
    }

    pub(crate) fn note_overlap(&mut self, ratio: f64, site: OverlapSite) {
        if ratio > self.max_overlap_ratio || ratio.is_nan() {
            self.max_overlap_ratio = ratio;
            self.max_overlap_site = site;
        }
    }
}

/// Contact coefficients of a run: particle-particle and particle-wall.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactCoefficients {
    /// Particle-particle coefficients.
    pub pp: PairCoefficients,
    /// Particle-wall coefficients.
    pub pw: PairCoefficients,
}

/// Which particle-particle kernel a force pass uses. `Lanes` and `Scalar` give bitwise
/// identical results; `LanesF32` evaluates the contacts of a law with a single-precision form
/// (the default law) in single precision, within the bound of docs/dem.md ("The
/// single-precision pair kernel"), and runs every other law (the LIGGGHTS-exact law) as
/// `Lanes`. Every kernel gives the same bits for any number of threads. `Lanes` is the
/// default: `LanesF32` missed one LIGGGHTS regression row (docs/performance.md).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PairKernel {
    /// Eight contacts at a time in single-precision SIMD lanes for the default law; `Lanes`
    /// for a law without a single-precision form.
    LanesF32,
    /// Four contacts at a time in double-precision SIMD lanes, reduced in list order: bitwise
    /// the scalar kernel (the default).
    #[default]
    Lanes,
    /// One contact at a time: the reference the lanes kernels are tested against.
    Scalar,
}

/// The kernel a law actually runs when `kernel` is asked for: `LanesF32` only for a law with
/// a single-precision form (`single`), `Lanes` otherwise.
pub fn effective_kernel(kernel: PairKernel, single: bool) -> PairKernel {
    match kernel {
        PairKernel::LanesF32 if !single => PairKernel::Lanes,
        k => k,
    }
}

/// Evaluates all contact forces and torques into `p.force` / `p.torque` (overwritten).
/// `ghost` (empty: none) marks copies of particles owned elsewhere (a distributed run): they
/// get no wall contacts, the energy sums count a pair with a ghost as half a pair (its other
/// half is counted by the rank that owns the ghost) and a pair of two ghosts not at all, and
/// the contact counts leave out pairs of two ghosts (in every kernel). A law without a
/// single-precision form runs `PairKernel::LanesF32` as `PairKernel::Lanes`; see
/// [`compute_forces_single`] for the laws with one.
#[allow(clippy::too_many_arguments)]
pub fn compute_forces<L: ContactLaw>(
    law: L,
    kernel: PairKernel,
    coef: &ContactCoefficients,
    p: &mut Particles,
    nl: &mut NeighbourList,
    walls: &[Wall],
    dt: f64,
    ghost: &[bool],
) -> ForceStats {
    let chunk = DoubleChunk(effective_kernel(kernel, false));
    forces_with(law, chunk, coef, p, nl, walls, dt, ghost)
}

/// [`compute_forces`] for a law with a single-precision form: `PairKernel::LanesF32` runs its
/// particle-particle contacts in single precision ([`crate::contact::SingleLaneLaw`]).
#[allow(clippy::too_many_arguments)]
pub fn compute_forces_single<L: SingleLaneLaw>(
    law: L,
    kernel: PairKernel,
    coef: &ContactCoefficients,
    p: &mut Particles,
    nl: &mut NeighbourList,
    walls: &[Wall],
    dt: f64,
    ghost: &[bool],
) -> ForceStats {
    match kernel {
        PairKernel::LanesF32 => {
            let chunk = SingleChunk(SingleCoefficients::new(&coef.pp, dt));
            forces_with(law, chunk, coef, p, nl, walls, dt, ghost)
        }
        k => forces_with(law, DoubleChunk(k), coef, p, nl, walls, dt, ghost),
    }
}

/// The force pass with the particle-particle chunk kernel `chunk`.
#[allow(clippy::too_many_arguments)]
fn forces_with<L: ContactLaw, K: ChunkKernel<L>>(
    law: L,
    chunk: K,
    coef: &ContactCoefficients,
    p: &mut Particles,
    nl: &mut NeighbourList,
    walls: &[Wall],
    dt: f64,
    ghost: &[bool],
) -> ForceStats {
    let n = p.len();
    let Particles {
        position,
        velocity,
        omega,
        force,
        torque,
        radius,
        mass,
        ..
    } = p;
    let kin = Kinematics {
        x: position,
        v: velocity,
        w: omega,
        r: radius,
        m: mass,
        ghost,
    };
    let mut stats = ForceStats::empty(walls.len());
    if n == 0 {
        return stats;
    }
    let t_pairs = std::time::Instant::now();
    let pass = PairPass {
        law,
        chunk,
        coef: &coef.pp,
        kin: &kin,
        offsets: &nl.offsets,
        partners: &nl.partners,
        chunk_len: nl.chunk_len.max(1),
        // Monodisperse runs (one mass): the effective mass and its root are constants.
        mono: nl.uniform_mass.map(|m0| (0.5 * m0, (0.5 * m0).sqrt())),
        dt,
        nwall: walls.len(),
    };
    match &mut nl.history {
        PairHistory::Double(h) => pass.run(force, torque, h, &mut stats),
        PairHistory::Single(h) => pass.run(force, torque, h, &mut stats),
    }

    stats.pair_seconds = t_pairs.elapsed().as_secs_f64();
    // The pair pass alone has been merged so far: its largest overlap is the pairs'.
    stats.max_pair_overlap_ratio = stats.max_overlap_ratio;
    // Walls: each particle only touches its own force.
    let t_walls = std::time::Instant::now();
    if !walls.is_empty() {
        for s in wall_pass(law, &coef.pw, &kin, nl, walls, force, torque, dt) {
            // a max-reduction: the same value in any block order, for any thread count
            stats.max_wall_overlap_ratio = stats.max_wall_overlap_ratio.max(s.max_overlap_ratio);
            stats.merge(s);
        }
    }
    stats.wall_seconds = t_walls.elapsed().as_secs_f64();
    stats
}

/// The particle-wall pass: each particle's wall contacts, in blocks of [`WALL_BLOCK`]
/// particles (a fixed reduction order), adding into its own `force`/`torque` slots; ghosts
/// (`kin.ghost`) are skipped. Returns one partial sum per block, in block order.
#[allow(clippy::too_many_arguments)]
fn wall_pass<L: ContactLaw>(
    law: L,
    coef: &PairCoefficients,
    kin: &Kinematics<'_>,
    nl: &mut NeighbourList,
    walls: &[Wall],
    force: &mut [Vec3],
    torque: &mut [Vec3],
    dt: f64,
) -> Vec<ForceStats> {
    let n = force.len();
    let woff = &nl.wall_offsets;
    let wids = &nl.wall_ids;
    let mut wh_pieces: Vec<Option<&mut [Vec3]>> = Vec::new();
    let nblock = n.div_ceil(WALL_BLOCK);
    if !nl.wall_history.is_empty() {
        let mut rest: &mut [Vec3] = &mut nl.wall_history;
        let mut consumed = 0usize;
        for b in 0..nblock {
            let end = woff[((b + 1) * WALL_BLOCK).min(n)] as usize;
            let (head, tail) = rest.split_at_mut(end - consumed);
            consumed = end;
            rest = tail;
            wh_pieces.push(Some(head));
        }
    } else {
        wh_pieces.resize_with(nblock, || None);
    }
    let skin = nl.skin;
    force
        .par_chunks_mut(WALL_BLOCK)
        .zip(torque.par_chunks_mut(WALL_BLOCK))
        .zip(wh_pieces.into_par_iter())
        .enumerate()
        .map(|(b, ((f, t), mut h))| {
            let mut st = ForceStats::empty(walls.len());
            let base = b * WALL_BLOCK;
            let hbase = woff[base] as usize;
            for (li, (fi, ti)) in f.iter_mut().zip(t.iter_mut()).enumerate() {
                let i = base + li;
                if crate::sim::is_ghost(kin.ghost, i) {
                    continue;
                }
                for e in woff[i] as usize..woff[i + 1] as usize {
                    let w = wids[e] as usize;
                    let ri = kin.r[i];
                    let (phi, g) = walls[w].level_set(kin.x[i], ri + skin);
                    let overlap = ri - phi;
                    let hist = h.as_deref_mut().map(|hs| &mut hs[e - hbase]);
                    if overlap <= 0.0 {
                        if let Some(s) = hist {
                            *s = [0.0; 3];
                        }
                        continue;
                    }
                    let nrm = scale(g, -1.0);
                    let arm = law.lever_arm(ri, overlap);
                    let vrel = add(kin.v[i], cross(scale(kin.w[i], arm), nrm));
                    let geom = ContactGeometry {
                        normal: nrm,
                        overlap,
                        relative_velocity: vrel,
                        effective_mass: kin.m[i],
                        sqrt_effective_mass: kin.m[i].sqrt(),
                        dt,
                    };
                    let cf = law.force(&geom, coef, hist);
                    *fi = add(*fi, cf.force);
                    *ti = add(*ti, scale(cross(nrm, cf.tangential), arm));
                    st.wall_force[w] = sub(st.wall_force[w], cf.force);
                    st.elastic_energy += cf.elastic_energy;
                    st.wall_contacts += 1;
                    st.note_overlap(overlap / ri, OverlapSite::Wall(i, w));
                }
            }
            st
        })
        .collect()
}

/// Read-only particle state used by the kernels.
pub(crate) struct Kinematics<'a> {
    /// Positions, m.
    pub x: &'a [Vec3],
    /// Velocities, m/s.
    pub v: &'a [Vec3],
    /// Angular velocities, rad/s.
    pub w: &'a [Vec3],
    /// Radii, m.
    pub r: &'a [f64],
    /// Masses, kg.
    pub m: &'a [f64],
    /// Ghost mask (empty: every particle owned).
    pub ghost: &'a [bool],
}

impl Kinematics<'_> {
    /// Share of a pair (i, j) in the sums: 1 for two owned particles, 1/2 with one ghost, 0
    /// for two ghosts.
    #[inline(always)]
    pub(crate) fn share(&self, i: usize, j: usize) -> f64 {
        if self.ghost.is_empty() {
            1.0
        } else {
            0.5 * ((!self.ghost[i]) as u8 + (!self.ghost[j]) as u8) as f64
        }
    }
}

/// A particle-particle kernel over one chunk of particles: adds the chunk's contact forces
/// and torques into `slots`, updates its histories and returns its sums.
trait ChunkKernel<L: ContactLaw>: Copy + Send + Sync {
    /// The contacts of the particles [inp.i0, inp.i1).
    fn chunk<H: HistoryWord>(&self, law: L, inp: &ChunkInput, slots: ChunkSlots<H>) -> ForceStats;
}

/// The double-precision kernels (`Lanes` or `Scalar`; bitwise the same).
#[derive(Clone, Copy)]
struct DoubleChunk(PairKernel);

impl<L: ContactLaw> ChunkKernel<L> for DoubleChunk {
    #[inline(always)]
    fn chunk<H: HistoryWord>(&self, law: L, inp: &ChunkInput, slots: ChunkSlots<H>) -> ForceStats {
        if self.0 == PairKernel::Scalar {
            return pair_chunk(law, inp, slots);
        }
        pair_chunk_lanes(law, inp, slots)
    }
}

/// The single-precision kernel with its coefficients.
#[derive(Clone, Copy)]
struct SingleChunk(SingleCoefficients);

impl<L: SingleLaneLaw> ChunkKernel<L> for SingleChunk {
    #[inline(always)]
    fn chunk<H: HistoryWord>(&self, law: L, inp: &ChunkInput, slots: ChunkSlots<H>) -> ForceStats {
        pair_chunk_lanes8(law, inp, &self.0, slots)
    }
}

/// The particle-particle part of a force pass: what every chunk's kernel reads.
struct PairPass<'a, L: ContactLaw, K: ChunkKernel<L>> {
    law: L,
    chunk: K,
    coef: &'a PairCoefficients,
    kin: &'a Kinematics<'a>,
    offsets: &'a [u32],
    partners: &'a [u32],
    chunk_len: usize,
    mono: Option<(f64, f64)>,
    dt: f64,
    nwall: usize,
}

impl<L: ContactLaw, K: ChunkKernel<L>> PairPass<'_, L, K> {
    /// Runs the chunks in two phases (even, then odd), writing `force` and `torque` (zeroed by
    /// the even phase) and the histories `history` (empty: frictionless), merging each chunk's
    /// sums into `stats` in chunk order.
    fn run<H: HistoryWord>(
        &self,
        force: &mut [Vec3],
        torque: &mut [Vec3],
        history: &mut [H],
        stats: &mut ForceStats,
    ) {
        let len = self.chunk_len;
        let n = force.len();
        let kin = self.kin;
        let (offsets, partners) = (self.offsets, self.partners);
        let (law, chunk, dt, mono) = (self.law, self.chunk, self.dt, self.mono);
        let nchunk = n.div_ceil(len);
        let with_history = !history.is_empty();
        // Split the history into one slice per chunk (entries of the particles of that chunk).
        let mut hist_even: Vec<&mut [H]> = Vec::new();
        let mut hist_odd: Vec<&mut [H]> = Vec::new();
        if with_history {
            let mut rest: &mut [H] = history;
            let mut consumed = 0usize;
            for c in 0..nchunk {
                let end = offsets[((c + 1) * len).min(n)] as usize;
                let (head, tail) = rest.split_at_mut(end - consumed);
                consumed = end;
                rest = tail;
                if c % 2 == 0 {
                    hist_even.push(head);
                } else {
                    hist_odd.push(head);
                }
            }
        }
        for phase in 0..2usize {
            let start = phase * len;
            if start >= n {
                break;
            }
            let hist = if phase == 0 {
                std::mem::take(&mut hist_even)
            } else {
                std::mem::take(&mut hist_odd)
            };
            let mut hist_iter: Vec<Option<&mut [H]>> = hist.into_iter().map(Some).collect();
            let npiece = (n - start).div_ceil(2 * len);
            hist_iter.resize_with(npiece, || None);
            let partials: Vec<ForceStats> = force[start..]
                .par_chunks_mut(2 * len)
                .zip(torque[start..].par_chunks_mut(2 * len))
                .zip(hist_iter.into_par_iter())
                .enumerate()
                .map(|(k, ((f, t), h))| {
                    if phase == 0 {
                        // The even phase is the first writer of every slot: zero here instead of
                        // in a separate pass (the pieces of the even phase cover all particles).
                        f.fill([0.0; 3]);
                        t.fill([0.0; 3]);
                    }
                    let c = 2 * k + phase;
                    let base = c * len;
                    let inp = ChunkInput {
                        coef: self.coef,
                        kin,
                        offsets,
                        partners,
                        dt,
                        mono,
                        i0: base,
                        i1: (base + len).min(n),
                        nwall: self.nwall,
                    };
                    chunk.chunk(law, &inp, ChunkSlots { f, t, hist: h })
                })
                .collect();
            for s in partials {
                stats.merge(s);
            }
        }
    }
}

/// The scalar kernel: contacts of the particles [inp.i0, inp.i1), one at a time; `slots.f` /
/// `slots.t` start at particle `i0` and cover two chunks.
#[inline(never)]
fn pair_chunk<L: ContactLaw, H: HistoryWord>(
    law: L,
    inp: &ChunkInput,
    slots: ChunkSlots<H>,
) -> ForceStats {
    let ChunkSlots { f, t, mut hist } = slots;
    let (coef, k, offsets, partners) = (inp.coef, inp.kin, inp.offsets, inp.partners);
    let (i0, i1, dt, nwall, mono) = (inp.i0, inp.i1, inp.dt, inp.nwall, inp.mono);
    let mut st = ForceStats::empty(nwall);
    let hbase = offsets[i0] as usize;
    for i in i0..i1 {
        let xi = k.x[i];
        let ri = k.r[i];
        let mi = k.m[i];
        let (e0, e1) = (offsets[i] as usize, offsets[i + 1] as usize);
        let mut fi = [0.0; 3];
        let mut ti = [0.0; 3];
        for e in e0..e1 {
            let j = partners[e] as usize;
            let d = sub(k.x[j], xi);
            let dist2 = norm2(d);
            let rj = k.r[j];
            let rsum = ri + rj;
            let slot = hist.as_deref_mut().map(|hs| &mut hs[e - hbase]);
            if dist2 >= rsum * rsum {
                // Not touching: the physical law forgets the history now; the LIGGGHTS law
                // keeps it until the next list rebuild (NeighbourList::rebuild clears it then).
                if !L::PAIR_HISTORY_UNTIL_REBUILD {
                    if let Some(s) = slot {
                        *s = H::ZERO;
                    }
                }
                continue;
            }
            let dist = dist2.sqrt();
            let overlap = rsum - dist;
            let nrm = scale(d, 1.0 / dist);
            let arm_i = law.lever_arm(ri, overlap);
            let arm_j = law.lever_arm(rj, overlap);
            let spin = add(scale(k.w[i], arm_i), scale(k.w[j], arm_j));
            let vrel = add(sub(k.v[i], k.v[j]), cross(spin, nrm));
            let (m_eff, sqrt_m_eff) = match mono {
                Some(c) => c,
                None => {
                    let mj = k.m[j];
                    let m = mi * mj / (mi + mj);
                    (m, m.sqrt())
                }
            };
            let geom = ContactGeometry {
                normal: nrm,
                overlap,
                relative_velocity: vrel,
                effective_mass: m_eff,
                sqrt_effective_mass: sqrt_m_eff,
                dt,
            };
            let cf = match slot {
                Some(s) => {
                    let mut h = s.load();
                    let cf = law.force(&geom, coef, Some(&mut h));
                    *s = H::store(h);
                    cf
                }
                None => law.force(&geom, coef, None),
            };
            fi = add(fi, cf.force);
            let lj = j - i0;
            f[lj] = sub(f[lj], cf.force);
            let c = cross(nrm, cf.tangential);
            ti = add_scaled(ti, c, arm_i);
            t[lj] = add_scaled(t[lj], c, arm_j);
            let share = k.share(i, j);
            if share > 0.0 {
                st.elastic_energy += cf.elastic_energy * share;
                st.pair_contacts += 1;
                st.ghost_pair_contacts += (share < 1.0) as u64;
                st.note_overlap(overlap / ri.min(rj), OverlapSite::Pair(i, j));
            }
        }
        let li = i - i0;
        f[li] = add(f[li], fi);
        t[li] = add(t[li], ti);
    }
    st
}
