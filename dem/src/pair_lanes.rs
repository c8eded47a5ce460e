//! The vectorised particle-particle kernel: the contacts of a chunk, taken in list order in
//! blocks, are evaluated four at a time ([`crate::lanes`], one contact per lane, state gathered
//! from the per-particle arrays), then the per-contact results are added to the particles'
//! forces and torques one contact at a time in list order, exactly as the scalar kernel adds
//! them. Each lane performs the scalar kernel's IEEE operations in the same order, so the
//! results are bitwise those of [`crate::forces::PairKernel::Scalar`] for both contact laws.

use crate::contact::{ContactLaw, LaneGeometry, PairCoefficients};
use crate::forces::{ForceStats, Kinematics, OverlapSite};
use crate::history::HistoryWord;
use crate::lanes::*;
use crate::vec3::*;

/// Contacts per block: evaluated together, then reduced in list order.
const BLOCK: usize = 64;

/// One block of contacts: list places, then the touching contacts compacted and their results.
/// Arrays are padded by one lane group so that whole groups are stored.
struct BlockOut {
    /// Owner i of each contact of the block.
    owner: [u32; BLOCK + LANES],
    /// Partner j of each contact of the block.
    partner: [u32; BLOCK + LANES],
    /// Whether each contact of the block overlaps.
    touch: [bool; BLOCK + LANES],
    /// Block places of the touching contacts, in list order.
    place: [u32; BLOCK + LANES],
    /// Force on i, N (component-major), per touching contact.
    force: [[f64; BLOCK + LANES]; 3],
    /// arm_i (n x f_t): torque on i, N m, per touching contact.
    torque_i: [[f64; BLOCK + LANES]; 3],
    /// arm_j (n x f_t): torque on j, N m, per touching contact.
    torque_j: [[f64; BLOCK + LANES]; 3],
    /// Elastic energy, J, per touching contact.
    energy: [f64; BLOCK + LANES],
    /// Overlap over the smaller radius, per touching contact.
    ratio: [f64; BLOCK + LANES],
}

impl BlockOut {
    fn new() -> Self {
        BlockOut {
            owner: [0; BLOCK + LANES],
            partner: [0; BLOCK + LANES],
            touch: [false; BLOCK + LANES],
            place: [0; BLOCK + LANES],
            force: [[0.0; BLOCK + LANES]; 3],
            torque_i: [[0.0; BLOCK + LANES]; 3],
            torque_j: [[0.0; BLOCK + LANES]; 3],
            energy: [0.0; BLOCK + LANES],
            ratio: [0.0; BLOCK + LANES],
        }
    }
}

/// Inputs shared by every lane group of a chunk.
pub(crate) struct ChunkInput<'a> {
    /// Contact coefficients of particle pairs.
    pub coef: &'a PairCoefficients,
    /// Particle state.
    pub kin: &'a Kinematics<'a>,
    /// Neighbour-list offsets.
    pub offsets: &'a [u32],
    /// Neighbour-list partners.
    pub partners: &'a [u32],
    /// Time step, s.
    pub dt: f64,
    /// Effective mass and its root of a monodisperse run.
    pub mono: Option<(f64, f64)>,
    /// First particle of the chunk.
    pub i0: usize,
    /// One past its last particle.
    pub i1: usize,
    /// Number of walls (for the statistics).
    pub nwall: usize,
}

/// What one chunk's kernel writes: the force and torque slots from its first particle on (two
/// chunks' worth), and the tangential histories of its list entries.
pub(crate) struct ChunkSlots<'a, H> {
    /// Forces, N, from particle `i0` on.
    pub f: &'a mut [Vec3],
    /// Torques, N m, from particle `i0` on.
    pub t: &'a mut [Vec3],
    /// Histories of the chunk's list entries, m (`None` without friction).
    pub hist: Option<&'a mut [H]>,
}

/// The lanes kernel over particles [i0, i1): same contract as the scalar `pair_chunk`.
/// Chooses the AVX build of the same code when the processor has AVX.
pub(crate) fn pair_chunk_lanes<L: ContactLaw, H: HistoryWord>(
    law: L,
    inp: &ChunkInput,
    slots: ChunkSlots<H>,
) -> ForceStats {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the processor supports AVX (checked just above).
            return unsafe { pair_chunk_avx(law, inp, slots) };
        }
    }
    pair_chunk_generic(law, inp, slots)
}

/// [`pair_chunk_generic`] compiled with AVX (256-bit lanes). AVX has no fused multiply-add
/// and Rust never contracts, so the arithmetic is the same IEEE operations.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn pair_chunk_avx<L: ContactLaw, H: HistoryWord>(
    law: L,
    inp: &ChunkInput,
    slots: ChunkSlots<H>,
) -> ForceStats {
    pair_chunk_generic(law, inp, slots)
}

/// Blocks of contacts: overlap test in lanes, touching contacts compacted, their forces in
/// lanes, then the reduction in list order.
#[inline(always)]
fn pair_chunk_generic<L: ContactLaw, H: HistoryWord>(
    law: L,
    inp: &ChunkInput,
    slots: ChunkSlots<H>,
) -> ForceStats {
    let ChunkSlots { f, t, mut hist } = slots;
    let (i0, i1) = (inp.i0, inp.i1);
    let mut st = ForceStats::empty(inp.nwall);
    let offsets = inp.offsets;
    let (e_begin, e_end) = (offsets[i0] as usize, offsets[i1] as usize);
    let mut out = BlockOut::new();
    // Owner of the next contact to list; the per-particle sums in list order.
    let mut owner = i0;
    let mut sums = ListSums::new(i0);
    let mut b0 = e_begin;
    while b0 < e_end {
        let nb = BLOCK.min(e_end - b0);
        for q in 0..nb {
            while b0 + q >= offsets[owner + 1] as usize {
                owner += 1;
            }
            out.owner[q] = owner as u32;
            out.partner[q] = inp.partners[b0 + q];
        }
        let mut h = hist
            .as_deref_mut()
            .map(|hs| &mut hs[b0 - e_begin..b0 - e_begin + nb]);
        let mut g = 0;
        while g < nb {
            overlap_group::<L, H>(inp, &mut out, g, nb, h.as_deref_mut());
            g += LANES;
        }
        let mut nt = 0;
        for q in 0..nb {
            out.place[nt] = q as u32;
            nt += usize::from(out.touch[q]);
        }
        let mut g = 0;
        while g < nt {
            force_group(law, inp, &mut out, g, nt, h.as_deref_mut());
            g += LANES;
        }
        for k in 0..nt {
            let q = out.place[k] as usize;
            let comp = |a: &[[f64; BLOCK + LANES]; 3]| -> Vec3 { [a[0][k], a[1][k], a[2][k]] };
            let (i, j) = (out.owner[q] as usize, out.partner[q] as usize);
            let c = ContactResult {
                force: comp(&out.force),
                torque_i: comp(&out.torque_i),
                torque_j: comp(&out.torque_j),
                energy: out.energy[k],
                ratio: out.ratio[k],
            };
            sums.add(inp, f, t, &mut st, i, j, &c);
        }
        b0 += nb;
    }
    sums.finish(i1, f, t);
    st
}

/// One touching contact's results, in double precision: force on i (N), torques on i and j
/// (N m), elastic energy (J) and overlap over the smaller radius.
pub(crate) struct ContactResult {
    pub(crate) force: Vec3,
    pub(crate) torque_i: Vec3,
    pub(crate) torque_j: Vec3,
    pub(crate) energy: f64,
    pub(crate) ratio: f64,
}

/// The forces and torques of a chunk's contacts added to its particles in list order (the
/// owner's sums kept until its last contact, the partner's added at once), and the contact
/// statistics: the reduction every lanes kernel shares, so that all give the scalar kernel's
/// sums.
pub(crate) struct ListSums {
    i0: usize,
    cur: usize,
    fi: Vec3,
    ti: Vec3,
}

impl ListSums {
    /// Sums of a chunk starting at particle `i0`.
    pub(crate) fn new(i0: usize) -> Self {
        ListSums {
            i0,
            cur: i0,
            fi: [0.0; 3],
            ti: [0.0; 3],
        }
    }

    /// Adds contact (i, j) (particle indices, i its list's owner) with results `c` to the
    /// chunk's forces `f` and torques `t` (indexed from `i0`) and to `st`.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(crate) fn add(
        &mut self,
        inp: &ChunkInput,
        f: &mut [Vec3],
        t: &mut [Vec3],
        st: &mut ForceStats,
        i: usize,
        j: usize,
        c: &ContactResult,
    ) {
        self.flush_until(i, f, t);
        self.fi = add(self.fi, c.force);
        let lj = j - self.i0;
        f[lj] = sub(f[lj], c.force);
        self.ti = add(self.ti, c.torque_i);
        t[lj] = add(t[lj], c.torque_j);
        // a pair with a ghost counts half (its owner's rank counts the other half), a pair of
        // two ghosts not at all; without ghosts the share is 1
        let share = inp.kin.share(i, j);
        if share > 0.0 {
            st.elastic_energy += c.energy * share;
            st.pair_contacts += 1;
            st.ghost_pair_contacts += u64::from(share < 1.0);
            st.note_overlap(c.ratio, OverlapSite::Pair(i, j));
        }
    }

    /// Adds the owners' sums of every particle before `i`.
    #[inline(always)]
    fn flush_until(&mut self, i: usize, f: &mut [Vec3], t: &mut [Vec3]) {
        while self.cur < i {
            let li = self.cur - self.i0;
            f[li] = add(f[li], self.fi);
            t[li] = add(t[li], self.ti);
            (self.fi, self.ti) = ([0.0; 3], [0.0; 3]);
            self.cur += 1;
        }
    }

    /// Adds the sums of the chunk's last owners (up to particle `i1`).
    pub(crate) fn finish(mut self, i1: usize, f: &mut [Vec3], t: &mut [Vec3]) {
        self.flush_until(i1, f, t);
    }
}

/// Overlap test of the contacts at block places g..g+4 (those below `nb`), into `out.touch`.
/// The physical law forgets the history of a pair that does not touch.
#[inline(always)]
fn overlap_group<L: ContactLaw, H: HistoryWord>(
    inp: &ChunkInput,
    out: &mut BlockOut,
    g: usize,
    nb: usize,
    hist: Option<&mut [H]>,
) {
    let k = inp.kin;
    let qs: [usize; LANES] = std::array::from_fn(|l| (g + l).min(nb - 1));
    let ii: [usize; LANES] = qs.map(|q| out.owner[q] as usize);
    let jj: [usize; LANES] = qs.map(|q| out.partner[q] as usize);
    let d = sub3(gather3(k.x, &jj), gather3(k.x, &ii));
    let dist2 = norm2_3(d);
    let rsum = gather(k.r, &ii) + gather(k.r, &jj);
    let touch = not(dist2.ge(rsum * rsum));
    out.touch[g..g + LANES].copy_from_slice(&touch);
    if let (Some(hs), false) = (hist, L::PAIR_HISTORY_UNTIL_REBUILD) {
        for l in 0..LANES.min(nb - g) {
            if !touch[l] {
                hs[g + l] = H::ZERO;
            }
        }
    }
}

/// Forces of the touching contacts g..g+4 of the compacted list (those below `nt`), into
/// `out` at their compacted places. `hist` starts at the block's first contact. Unused lanes
/// repeat the last contact; their results are stored past `nt` and never read.
#[inline(always)]
fn force_group<L: ContactLaw, H: HistoryWord>(
    law: L,
    inp: &ChunkInput,
    out: &mut BlockOut,
    g: usize,
    nt: usize,
    hist: Option<&mut [H]>,
) {
    let k = inp.kin;
    let m = LANES.min(nt - g);
    let qs: [usize; LANES] = std::array::from_fn(|l| out.place[(g + l).min(nt - 1)] as usize);
    let ii: [usize; LANES] = qs.map(|q| out.owner[q] as usize);
    let jj: [usize; LANES] = qs.map(|q| out.partner[q] as usize);
    let d = sub3(gather3(k.x, &jj), gather3(k.x, &ii));
    let dist2 = norm2_3(d);
    let ri = gather(k.r, &ii);
    let rj = gather(k.r, &jj);
    let rsum = ri + rj;
    let dist = dist2.sqrt();
    let overlap = rsum - dist;
    let nrm = scale3(d, F4::splat(1.0) / dist);
    let arm_i = F4::from_fn(|l| law.lever_arm(ri.0[l], overlap.0[l]));
    let arm_j = F4::from_fn(|l| law.lever_arm(rj.0[l], overlap.0[l]));
    let spin = add3(
        scale3(gather3(k.w, &ii), arm_i),
        scale3(gather3(k.w, &jj), arm_j),
    );
    let vrel = add3(
        sub3(gather3(k.v, &ii), gather3(k.v, &jj)),
        cross3(spin, nrm),
    );
    let (m_eff, sqrt_m_eff) = match inp.mono {
        Some((a, b)) => (F4::splat(a), F4::splat(b)),
        None => {
            let mi = gather(k.m, &ii);
            let mj = gather(k.m, &jj);
            let me = mi * mj / (mi + mj);
            (me, me.sqrt())
        }
    };
    let geom = LaneGeometry {
        normal: nrm,
        overlap,
        relative_velocity: vrel,
        effective_mass: m_eff,
        sqrt_effective_mass: sqrt_m_eff,
        dt: inp.dt,
    };
    let cf = match hist {
        Some(hs) => {
            let old: [Vec3; LANES] = std::array::from_fn(|l| hs[qs[l]].load());
            let mut s = gather3(&old, &std::array::from_fn(|l| l));
            let cf = law.force_lanes(&geom, inp.coef, Some(&mut s));
            for l in 0..m {
                hs[qs[l]] = H::store(lane3(&s, l));
            }
            cf
        }
        None => law.force_lanes(&geom, inp.coef, None),
    };
    let c = cross3(nrm, cf.tangential);
    let ratio = overlap / ri.min(rj);
    for (a, &ca) in c.iter().enumerate() {
        out.force[a][g..g + LANES].copy_from_slice(&cf.force[a].0);
        out.torque_i[a][g..g + LANES].copy_from_slice(&(arm_i * ca).0);
        out.torque_j[a][g..g + LANES].copy_from_slice(&(arm_j * ca).0);
    }
    out.energy[g..g + LANES].copy_from_slice(&cf.elastic_energy.0);
    out.ratio[g..g + LANES].copy_from_slice(&ratio.0);
}
