//! Copy into shared memory and check finiteness in the same pass.
//!
//! A message is read from the writer's arrays exactly once, while it is copied into the loaned
//! sample; testing each value there costs nothing extra (the loop is memory-bound), whereas a
//! separate pass on the reader side costs as much as the copy itself on this class of machine
//! (measured: reading 616 MB ~100 ms, copying it ~115 ms). On x86_64 the copy uses SSE2
//! non-temporal stores, like glibc's memcpy for large sizes, so the destination's cache lines
//! are not read first (a plain store loop measured ~2x slower than memcpy here).

use std::mem::MaybeUninit;

/// Copies `src` into `dst` (same length) and returns the index of the first non-finite value,
/// if any (the copy is complete either way).
///
/// # Panics
/// If the lengths differ.
pub fn copy_checked(src: &[f64], dst: &mut [MaybeUninit<f64>]) -> Option<usize> {
    assert_eq!(src.len(), dst.len(), "copy_checked: length mismatch");
    // Finite x gives x * 0 == 0; infinities and NaN give NaN, which sticks in the sums.
    let mut bad = 0.0f64;
    let n = src.len();
    let mut i = 0;
    // Scalar head until the destination is 16-byte aligned.
    while i < n && !(dst[i..].as_ptr() as usize).is_multiple_of(16) {
        dst[i].write(src[i]);
        bad += src[i] * 0.0;
        i += 1;
    }
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{
            _mm_add_pd, _mm_loadu_pd, _mm_mul_pd, _mm_setzero_pd, _mm_sfence, _mm_storeu_pd,
            _mm_stream_pd,
        };
        let body = (n - i) / 8 * 8;
        if body > 0 {
            let mut lanes = [0.0f64; 8];
            // SAFETY: SSE2 is part of the x86_64 baseline. Reads src[i..i+body] and writes
            // dst[i..i+body], both in bounds; dst + i is 16-byte aligned (loop above), as
            // _mm_stream_pd requires; MaybeUninit<f64> has f64's layout.
            unsafe {
                let z = _mm_setzero_pd();
                let (mut a0, mut a1, mut a2, mut a3) = (z, z, z, z);
                let sp = src.as_ptr().add(i);
                let dp = dst.as_mut_ptr().add(i) as *mut f64;
                let mut k = 0;
                while k < body {
                    let x0 = _mm_loadu_pd(sp.add(k));
                    let x1 = _mm_loadu_pd(sp.add(k + 2));
                    let x2 = _mm_loadu_pd(sp.add(k + 4));
                    let x3 = _mm_loadu_pd(sp.add(k + 6));
                    _mm_stream_pd(dp.add(k), x0);
                    _mm_stream_pd(dp.add(k + 2), x1);
                    _mm_stream_pd(dp.add(k + 4), x2);
                    _mm_stream_pd(dp.add(k + 6), x3);
                    a0 = _mm_add_pd(a0, _mm_mul_pd(x0, z));
                    a1 = _mm_add_pd(a1, _mm_mul_pd(x1, z));
                    a2 = _mm_add_pd(a2, _mm_mul_pd(x2, z));
                    a3 = _mm_add_pd(a3, _mm_mul_pd(x3, z));
                    k += 8;
                }
                // Non-temporal stores are weakly ordered: fence before the sample is published.
                _mm_sfence();
                _mm_storeu_pd(lanes.as_mut_ptr(), a0);
                _mm_storeu_pd(lanes.as_mut_ptr().add(2), a1);
                _mm_storeu_pd(lanes.as_mut_ptr().add(4), a2);
                _mm_storeu_pd(lanes.as_mut_ptr().add(6), a3);
            }
            for l in lanes {
                bad += l;
            }
            i += body;
        }
    }
    while i < n {
        dst[i].write(src[i]);
        bad += src[i] * 0.0;
        i += 1;
    }
    if bad == 0.0 {
        None
    } else {
        src.iter().position(|x| !x.is_finite())
    }
}

/// Index of the first non-finite value of `v` (for messages whose writer did not check).
/// Same lane trick as [`copy_checked`], so it vectorises with plain SSE2.
pub fn first_non_finite(v: &[f64]) -> Option<usize> {
    const BLOCK: usize = 4096;
    for (b, block) in v.chunks(BLOCK).enumerate() {
        let mut lanes = [0.0f64; 8];
        let mut it = block.chunks_exact(8);
        for c in &mut it {
            for j in 0..8 {
                lanes[j] += c[j] * 0.0;
            }
        }
        let tail_bad = it.remainder().iter().any(|x| !x.is_finite());
        if tail_bad || lanes.iter().any(|l| *l != 0.0) {
            return block
                .iter()
                .position(|x| !x.is_finite())
                .map(|i| b * BLOCK + i);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn copy(src: &[f64], offset: usize) -> (Vec<f64>, Option<usize>) {
        // Offset the destination by `offset` words to exercise the unaligned head.
        let mut buf = vec![MaybeUninit::<f64>::uninit(); src.len() + offset];
        let r = copy_checked(src, &mut buf[offset..]);
        // SAFETY: copy_checked wrote every element of buf[offset..].
        let out = buf[offset..]
            .iter()
            .map(|v| unsafe { v.assume_init() })
            .collect();
        (out, r)
    }

    #[test]
    fn copies_exactly_at_any_alignment_and_length() {
        for len in [0, 1, 7, 8, 9, 31, 1000, 4099] {
            let src: Vec<f64> = (0..len).map(|i| i as f64 * 0.37 - 11.0).collect();
            for off in 0..3 {
                let (out, r) = copy(&src, off);
                assert_eq!(out, src);
                assert_eq!(r, None);
            }
        }
    }

    #[test]
    fn finds_the_first_non_finite() {
        let mut src = vec![2.5; 5000];
        src[3001] = f64::INFINITY;
        src[4500] = f64::NAN;
        for off in 0..3 {
            assert_eq!(copy(&src, off).1, Some(3001));
        }
        assert_eq!(first_non_finite(&src), Some(3001));
        src[3001] = f64::NEG_INFINITY;
        assert_eq!(first_non_finite(&src), Some(3001));
        src[3001] = 0.0;
        assert_eq!(copy(&src, 1).1, Some(4500));
        assert_eq!(first_non_finite(&src), Some(4500));
        src[4500] = f64::MAX;
        assert_eq!(first_non_finite(&src), None);
        src[4] = f64::NAN;
        assert_eq!(copy(&src, 0).1, Some(4), "in the scalar head");
    }
}
