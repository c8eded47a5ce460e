//! The single-precision particle-particle kernel ([`crate::forces::PairKernel::LanesF32`]) of
//! a law with a single-precision form ([`SingleLaneLaw`]; the default law).
//!
//! Each chunk first rounds the velocities, spins, radii and masses of the particles it reads
//! (its own two chunks' worth) to single precision, packed eight floats per particle so that
//! one load fetches a particle's whole state. The contacts of the chunk are then taken in list
//! order in blocks. The overlap test runs in double precision, four contacts at a time, exactly
//! as in the other kernels (so the set of touching contacts, and the history resets of the
//! separating ones, are theirs); for each touching contact it keeps, compacted in list order,
//! the centre difference d = x_j - x_i, |d|^2 and the gap (r_i + r_j)^2 - |d|^2, all three
//! computed in double precision and then rounded to single. Their forces are evaluated in
//! single precision, eight at a time (one contact per [`crate::lanes8`] lane): the overlap is
//! gap / (r_i + r_j + |d|), which has no cancellation (the subtraction r_i + r_j - |d| would
//! lose log2(r/delta) bits in single precision). The results are widened and added to the
//! particles' forces and torques in double precision one contact at a time in list order, as
//! the other kernels add them: the results are the same bits for any number of threads, and
//! the error against the double-precision kernels is bounded in docs/dem.md ("The
//! single-precision pair kernel").

use crate::contact::{LaneGeometry8, SingleCoefficients, SingleLaneLaw};
use crate::forces::ForceStats;
use crate::history::HistoryWord;
use crate::lanes::{gather, gather3, norm2_3, not, sub3, LANES};
use crate::lanes8::*;
use crate::pair_lanes::{ChunkInput, ChunkSlots, ContactResult, ListSums};
use crate::vec3::*;

/// Contacts per block: evaluated together, then reduced in list order.
const BLOCK: usize = 64;

/// Block arrays are padded by one lane group so that whole groups are stored.
const PAD: usize = BLOCK + LANES8;

/// One particle's state in single precision: velocity (m/s), angular velocity (rad/s), radius
/// (m), mass (kg).
type Packed = [f32; 8];

thread_local! {
    /// The packed states of the particles a chunk reads (one buffer per worker thread, kept
    /// between force passes).
    static PACKED: std::cell::RefCell<Vec<Packed>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// One block of contacts: list places, then the touching contacts compacted in list order
/// with what the overlap pass keeps of them, and their single-precision results.
struct BlockOut8 {
    /// Owner i of each contact of the block.
    owner: [u32; PAD],
    /// Partner j of each contact of the block.
    partner: [u32; PAD],
    /// Block places of the touching contacts, in list order.
    place: [u32; PAD],
    /// Owner of each touching contact.
    c_owner: [u32; PAD],
    /// Partner of each touching contact.
    c_partner: [u32; PAD],
    /// d = x_j - x_i, m (component-major), per touching contact.
    d: [[f32; PAD]; 3],
    /// |d|^2, m^2, per touching contact.
    dist2: [f32; PAD],
    /// (r_i + r_j)^2 - |d|^2, m^2, per touching contact (positive).
    gap: [f32; PAD],
    /// Force on i, N (component-major), per touching contact.
    force: [[f32; PAD]; 3],
    /// arm_i (n x f_t): torque on i, N m, per touching contact.
    torque_i: [[f32; PAD]; 3],
    /// arm_j (n x f_t): torque on j, N m, per touching contact.
    torque_j: [[f32; PAD]; 3],
    /// Elastic energy, J, per touching contact.
    energy: [f32; PAD],
    /// Overlap over the smaller radius, per touching contact.
    ratio: [f32; PAD],
}

impl BlockOut8 {
    fn new() -> Self {
        BlockOut8 {
            owner: [0; PAD],
            partner: [0; PAD],
            place: [0; PAD],
            c_owner: [0; PAD],
            c_partner: [0; PAD],
            d: [[0.0; PAD]; 3],
            dist2: [0.0; PAD],
            gap: [0.0; PAD],
            force: [[0.0; PAD]; 3],
            torque_i: [[0.0; PAD]; 3],
            torque_j: [[0.0; PAD]; 3],
            energy: [0.0; PAD],
            ratio: [0.0; PAD],
        }
    }
}

/// The single-precision kernel over particles [inp.i0, inp.i1): same contract as the scalar
/// `pair_chunk` (forces and torques added into `slots`, histories updated, the chunk's sums
/// returned), with single-precision contact arithmetic. Chooses the AVX2 build of the same
/// code when the processor has AVX2 (the same IEEE operations: the same bits).
pub(crate) fn pair_chunk_lanes8<L: SingleLaneLaw, H: HistoryWord>(
    law: L,
    inp: &ChunkInput,
    coef: &SingleCoefficients,
    slots: ChunkSlots<H>,
) -> ForceStats {
    PACKED.with_borrow_mut(|packed| {
        pack(inp, slots.f.len(), packed);
        let _flush = FlushDenormals::new();
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the processor supports AVX2 (checked just above).
                return unsafe { pair_chunk_avx2(law, inp, coef, packed, slots) };
            }
        }
        pair_chunk_generic::<L, H, false>(law, inp, coef, packed, slots)
    })
}

/// Flushes subnormal single-precision inputs and results to zero while it lives (x86's
/// MXCSR flush-to-zero and denormals-are-zero bits, restored on drop). Products of small
/// tangential components (a history of 1e-20 m squared) fall below f32's smallest normal
/// number, 1.2e-38, and every subnormal operand or result costs a microcode assist: 18 % of
/// the kernel's time on the dense bed. Flushing them changes nothing above 1.2e-38 (SI
/// units). The double-precision work of the kernel is unchanged: the sums of widened f32
/// results are zero or above 1e-54, and the positions' differences and squares could reach
/// f64's subnormal range (2.2e-308) only for two particles at the same place. On other
/// architectures nothing is set and subnormals are kept.
struct FlushDenormals {
    /// The control word to restore.
    #[cfg(target_arch = "x86_64")]
    saved: u32,
}

impl FlushDenormals {
    #[inline]
    fn new() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            // SAFETY: reading and writing MXCSR of this thread; SSE is part of x86_64.
            #[allow(deprecated)]
            let saved = unsafe { std::arch::x86_64::_mm_getcsr() };
            // FTZ (bit 15) and DAZ (bit 6)
            #[allow(deprecated)]
            unsafe {
                std::arch::x86_64::_mm_setcsr(saved | 0x8040)
            };
            FlushDenormals { saved }
        }
        #[cfg(not(target_arch = "x86_64"))]
        FlushDenormals {}
    }
}

impl Drop for FlushDenormals {
    #[inline]
    fn drop(&mut self) {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: restores the control word read in `new`.
        #[allow(deprecated)]
        unsafe {
            std::arch::x86_64::_mm_setcsr(self.saved)
        };
    }
}

/// Rounds the state of the `len` particles from `inp.i0` on into `packed`.
fn pack(inp: &ChunkInput, len: usize, packed: &mut Vec<Packed>) {
    let k = inp.kin;
    let r = inp.i0..inp.i0 + len;
    packed.clear();
    packed.extend(
        k.v[r.clone()]
            .iter()
            .zip(&k.w[r.clone()])
            .zip(k.r[r.clone()].iter().zip(&k.m[r]))
            .map(|((v, w), (&ri, &mi))| {
                [
                    v[0] as f32,
                    v[1] as f32,
                    v[2] as f32,
                    w[0] as f32,
                    w[1] as f32,
                    w[2] as f32,
                    ri as f32,
                    mi as f32,
                ]
            }),
    );
}

/// [`pair_chunk_generic`] compiled with AVX2 (eight f32 lanes per instruction, the packed
/// states transposed with AVX shuffles). No fused multiply-add is enabled and Rust never
/// contracts, so the arithmetic is the same IEEE operations as the generic build.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn pair_chunk_avx2<L: SingleLaneLaw, H: HistoryWord>(
    law: L,
    inp: &ChunkInput,
    coef: &SingleCoefficients,
    packed: &[Packed],
    slots: ChunkSlots<H>,
) -> ForceStats {
    pair_chunk_generic::<L, H, true>(law, inp, coef, packed, slots)
}

/// Blocks of contacts: overlap test in f64 lanes with the touching contacts compacted, their
/// forces in f32 lanes, then the reduction in list order in f64. `AVX2`: the caller is
/// compiled with AVX2 (the transposes use its shuffles; the values are the same).
#[inline(always)]
fn pair_chunk_generic<L: SingleLaneLaw, H: HistoryWord, const AVX2: bool>(
    law: L,
    inp: &ChunkInput,
    coef: &SingleCoefficients,
    packed: &[Packed],
    slots: ChunkSlots<H>,
) -> ForceStats {
    let ChunkSlots { f, t, mut hist } = slots;
    let (i0, i1) = (inp.i0, inp.i1);
    let mut st = ForceStats::empty(inp.nwall);
    let offsets = inp.offsets;
    let (e_begin, e_end) = (offsets[i0] as usize, offsets[i1] as usize);
    let mut out = BlockOut8::new();
    // Owner of the next contact to list; the per-particle sums in list order.
    let mut owner = i0;
    let mut sums = ListSums::new(i0);
    let mut b0 = e_begin;
    while b0 < e_end {
        let nb = BLOCK.min(e_end - b0);
        for q in 0..nb {
            // the next owner without a branch; particles without entries (rare) in the loop
            owner += usize::from(b0 + q >= offsets[owner + 1] as usize);
            while b0 + q >= offsets[owner + 1] as usize {
                owner += 1;
            }
            out.owner[q] = owner as u32;
            out.partner[q] = inp.partners[b0 + q];
        }
        let mut h = hist
            .as_deref_mut()
            .map(|hs| &mut hs[b0 - e_begin..b0 - e_begin + nb]);
        let mut nt = 0;
        let mut g = 0;
        while g < nb {
            nt = overlap_group::<L, H>(inp, &mut out, g, nb, nt, h.as_deref_mut());
            g += LANES;
        }
        let mut g = 0;
        while g < nt {
            force_group8::<L, H, AVX2>(law, inp, coef, packed, &mut out, g, nt, h.as_deref_mut());
            g += LANES8;
        }
        for k in 0..nt {
            let wide =
                |a: &[[f32; PAD]; 3]| -> Vec3 { std::array::from_fn(|c| f64::from(a[c][k])) };
            let (i, j) = (out.c_owner[k] as usize, out.c_partner[k] as usize);
            let c = ContactResult {
                force: wide(&out.force),
                torque_i: wide(&out.torque_i),
                torque_j: wide(&out.torque_j),
                energy: f64::from(out.energy[k]),
                ratio: f64::from(out.ratio[k]),
            };
            sums.add(inp, f, t, &mut st, i, j, &c);
        }
        b0 += nb;
    }
    sums.finish(i1, f, t);
    st
}

/// Overlap test of the contacts at block places g..g+4 (those below `nb`) in double
/// precision, as in the other kernels; the touching ones are appended, in list order, to the
/// compacted arrays of `out` (which hold `nt` contacts so far) with d, |d|^2 and the gap
/// rounded to single precision. Returns the new count. The physical law forgets the history
/// of a pair that does not touch.
#[inline(always)]
fn overlap_group<L: SingleLaneLaw, H: HistoryWord>(
    inp: &ChunkInput,
    out: &mut BlockOut8,
    g: usize,
    nb: usize,
    mut nt: usize,
    hist: Option<&mut [H]>,
) -> usize {
    let k = inp.kin;
    let qs: [usize; LANES] = std::array::from_fn(|l| (g + l).min(nb - 1));
    let ii: [usize; LANES] = qs.map(|q| out.owner[q] as usize);
    let jj: [usize; LANES] = qs.map(|q| out.partner[q] as usize);
    let d = sub3(gather3(k.x, &jj), gather3(k.x, &ii));
    let dist2 = norm2_3(d);
    let rsum = gather(k.r, &ii) + gather(k.r, &jj);
    let rsum2 = rsum * rsum;
    let gap = rsum2 - dist2;
    let m = LANES.min(nb - g);
    // the other kernels' test (not touching: dist2 >= rsum^2), in lanes below `m` only
    let overlaps = not(dist2.ge(rsum2));
    let touch: [bool; LANES] = std::array::from_fn(|l| l < m && overlaps[l]);
    // written at the next free place whether it touches or not, kept only if it does
    for l in 0..LANES {
        for (a, da) in d.iter().enumerate() {
            out.d[a][nt] = da.0[l] as f32;
        }
        out.dist2[nt] = dist2.0[l] as f32;
        out.gap[nt] = gap.0[l] as f32;
        out.place[nt] = qs[l] as u32;
        out.c_owner[nt] = ii[l] as u32;
        out.c_partner[nt] = jj[l] as u32;
        nt += usize::from(touch[l]);
    }
    if let (Some(hs), false) = (hist, L::PAIR_HISTORY_UNTIL_REBUILD) {
        // a selection, not a branch: whether an entry touches is not predictable
        for l in 0..m {
            let keep = hs[g + l];
            hs[g + l] = [H::ZERO, keep][usize::from(touch[l])];
        }
    }
    nt
}

/// The packed states of eight particles, transposed: field c of lane l is `rows[l][c]`.
#[inline(always)]
fn transpose<const AVX2: bool>(rows: [&Packed; LANES8]) -> [F8; 8] {
    #[cfg(target_arch = "x86_64")]
    {
        if AVX2 {
            // SAFETY: AVX2 is true only in the build of the kernel compiled with AVX2, which
            // runs only on a processor that has it.
            return unsafe { transpose_avx(rows) };
        }
    }
    std::array::from_fn(|c| F8::from_fn(|l| rows[l][c]))
}

/// [`transpose`] with AVX shuffles (24 shuffles for each 8 x 8 floats).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn transpose_avx(rows: [&Packed; LANES8]) -> [F8; 8] {
    use std::arch::x86_64::*;
    let mut cols = [F8::splat(0.0); 8];
    for h in 0..LANES8 / 8 {
        let r: [__m256; 8] = std::array::from_fn(|l| _mm256_loadu_ps(rows[8 * h + l].as_ptr()));
        let t0 = _mm256_unpacklo_ps(r[0], r[1]);
        let t1 = _mm256_unpackhi_ps(r[0], r[1]);
        let t2 = _mm256_unpacklo_ps(r[2], r[3]);
        let t3 = _mm256_unpackhi_ps(r[2], r[3]);
        let t4 = _mm256_unpacklo_ps(r[4], r[5]);
        let t5 = _mm256_unpackhi_ps(r[4], r[5]);
        let t6 = _mm256_unpacklo_ps(r[6], r[7]);
        let t7 = _mm256_unpackhi_ps(r[6], r[7]);
        let u0 = _mm256_shuffle_ps::<0x44>(t0, t2);
        let u1 = _mm256_shuffle_ps::<0xEE>(t0, t2);
        let u2 = _mm256_shuffle_ps::<0x44>(t1, t3);
        let u3 = _mm256_shuffle_ps::<0xEE>(t1, t3);
        let u4 = _mm256_shuffle_ps::<0x44>(t4, t6);
        let u5 = _mm256_shuffle_ps::<0xEE>(t4, t6);
        let u6 = _mm256_shuffle_ps::<0x44>(t5, t7);
        let u7 = _mm256_shuffle_ps::<0xEE>(t5, t7);
        let c = [
            _mm256_permute2f128_ps::<0x20>(u0, u4),
            _mm256_permute2f128_ps::<0x20>(u1, u5),
            _mm256_permute2f128_ps::<0x20>(u2, u6),
            _mm256_permute2f128_ps::<0x20>(u3, u7),
            _mm256_permute2f128_ps::<0x31>(u0, u4),
            _mm256_permute2f128_ps::<0x31>(u1, u5),
            _mm256_permute2f128_ps::<0x31>(u2, u6),
            _mm256_permute2f128_ps::<0x31>(u3, u7),
        ];
        for (col, v) in cols.iter_mut().zip(c) {
            _mm256_storeu_ps(col.0[8 * h..].as_mut_ptr(), v);
        }
    }
    cols
}

/// Forces of the touching contacts g..g+8 of the compacted list (those below `nt`) in single
/// precision, into `out` at their compacted places. `hist` starts at the block's first
/// contact. Unused lanes hold whatever the compacted arrays hold past `nt` (the last lane
/// group of the overlap pass, or an earlier block's); their results are stored past `nt` and
/// never read, and their histories are not written.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn force_group8<L: SingleLaneLaw, H: HistoryWord, const AVX2: bool>(
    law: L,
    inp: &ChunkInput,
    coef: &SingleCoefficients,
    packed: &[Packed],
    out: &mut BlockOut8,
    g: usize,
    nt: usize,
    hist: Option<&mut [H]>,
) {
    let m = LANES8.min(nt - g);
    let lanes = g..g + LANES8;
    let load = |a: &[f32; PAD]| F8(a[lanes.clone()].try_into().unwrap());
    let d: V8 = std::array::from_fn(|a| load(&out.d[a]));
    let dist2 = load(&out.dist2);
    let gap = load(&out.gap);
    // unused lanes repeat the last touching contact (valid particle indices)
    let last = nt - 1;
    let ii: [usize; LANES8] =
        std::array::from_fn(|l| out.c_owner[(g + l).min(last)] as usize - inp.i0);
    let jj: [usize; LANES8] =
        std::array::from_fn(|l| out.c_partner[(g + l).min(last)] as usize - inp.i0);
    let si = transpose::<AVX2>(ii.map(|i| &packed[i]));
    let sj = transpose::<AVX2>(jj.map(|j| &packed[j]));
    let (ri, rj) = (si[6], sj[6]);
    let dist = dist2.sqrt();
    let overlap = gap / (ri + rj + dist);
    let nrm = scale3_8(d, F8::splat(1.0) / dist);
    let arm_i = law.lever_arm8(ri, overlap);
    let arm_j = law.lever_arm8(rj, overlap);
    let spin = add3_8(
        scale3_8([si[3], si[4], si[5]], arm_i),
        scale3_8([sj[3], sj[4], sj[5]], arm_j),
    );
    let dv = [si[0] - sj[0], si[1] - sj[1], si[2] - sj[2]];
    let vrel = add3_8(dv, cross3_8(spin, nrm));
    let sqrt_m_eff = match inp.mono {
        Some((_, root)) => F8::splat(root as f32),
        None => (si[7] * sj[7] / (si[7] + sj[7])).sqrt(),
    };
    let geom = LaneGeometry8 {
        normal: nrm,
        overlap,
        relative_velocity: vrel,
        sqrt_effective_mass: sqrt_m_eff,
    };
    let cf = match hist {
        Some(hs) => {
            let qs: [usize; LANES8] =
                std::array::from_fn(|l| out.place[(g + l).min(last)] as usize);
            let old: [[f32; 3]; LANES8] = std::array::from_fn(|l| hs[qs[l]].load_single());
            let mut s = from_lanes3_8(&old);
            let cf = law.force_lanes8(&geom, coef, Some(&mut s));
            for l in 0..m {
                hs[qs[l]] = H::store_single(lane3_8(&s, l));
            }
            cf
        }
        None => law.force_lanes8(&geom, coef, None),
    };
    let c = cross3_8(nrm, cf.tangential);
    let ratio = overlap / ri.min(rj);
    for (a, &ca) in c.iter().enumerate() {
        out.force[a][lanes.clone()].copy_from_slice(&cf.force[a].0);
        out.torque_i[a][lanes.clone()].copy_from_slice(&(arm_i * ca).0);
        out.torque_j[a][lanes.clone()].copy_from_slice(&(arm_j * ca).0);
    }
    out.energy[lanes.clone()].copy_from_slice(&cf.elastic_energy.0);
    out.ratio[lanes].copy_from_slice(&ratio.0);
}
