//! The vector kernels of the pressure solver's stencil loops: unit-stride loops over equal-length
//! slices, each compiled twice (plain, and with AVX where the processor has it, chosen at run
//! time). Each does per element the IEEE operations of the scalar code it replaces, in the same
//! order: packed multiply, add, divide and compare are exact per lane, and no fused
//! multiply-add is formed (Rust does not contract `a * b + c`), so the results are bitwise the
//! same with or without AVX.
#![allow(clippy::needless_range_loop)] // indexed loops over equal-length slices vectorise

use super::real::Real;

/// Whether the AVX kernels may run on this processor.
#[inline(always)]
fn avx() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Defines `$name` running the inline body `$body` with AVX where the processor has it (the
/// same IEEE operations either way: packed mul, add, div and compare are exact per lane).
macro_rules! with_avx {
    ($(#[$doc:meta])* fn $name:ident / $avx:ident / $body:ident ($($a:ident: $t:ty),*)) => {
        $(#[$doc])*
        #[inline(always)]
        pub(super) fn $name<T: Real>($($a: $t),*) {
            #[cfg(target_arch = "x86_64")]
            if avx() {
                // SAFETY: the processor supports AVX (checked just above).
                return unsafe { $avx($($a),*) };
            }
            $body($($a),*)
        }
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx")]
        unsafe fn $avx<T: Real>($($a: $t),*) {
            $body($($a),*)
        }
    };
}

with_avx!(
    /// `out[t] = sum_a w[a][t] x[a][t]`, the six terms added in order (the interior stencil).
    fn interior_sums / interior_sums_avx / interior_sums_body (w: [&[T]; 6], x: [&[T]; 6], out: &mut [T])
);
with_avx!(
    /// `out[t] += w[t] x[t]` (one term of the general path).
    fn add_products / add_products_avx / add_products_body (out: &mut [T], w: &[T], x: &[T])
);
with_avx!(
    /// The Gauss-Seidel update `x = (b + s) / d` (0 where `d` is not > 0).
    fn update / update_avx / update_body (x: &mut [T], b: &[T], w: [&[T]; 6], s: &[T])
);
with_avx!(
    /// The first update from zero, `x = (b + 0) / d` (0 where `d` is not > 0).
    fn update_from_zero / update_from_zero_avx / update_from_zero_body (x: &mut [T], b: &[T], w: [&[T]; 6])
);
with_avx!(
    /// The residual `r = b - (d x - s)`.
    fn residual / residual_avx / residual_body (r: &mut [T], x: &[T], b: &[T], w: [&[T]; 6], s: &[T])
);

#[inline(always)]
fn interior_sums_body<T: Real>(w: [&[T]; 6], x: [&[T]; 6], out: &mut [T]) {
    let l = out.len();
    let [w0, w1, w2, w3, w4, w5] = w.map(|v| &v[..l]);
    let [x0, x1, x2, x3, x4, x5] = x.map(|v| &v[..l]);
    for t in 0..l {
        out[t] = w0[t] * x0[t]
            + w1[t] * x1[t]
            + w2[t] * x2[t]
            + w3[t] * x3[t]
            + w4[t] * x4[t]
            + w5[t] * x5[t];
    }
}

#[inline(always)]
fn add_products_body<T: Real>(out: &mut [T], w: &[T], x: &[T]) {
    let l = out.len();
    let (w, x) = (&w[..l], &x[..l]);
    for t in 0..l {
        out[t] += w[t] * x[t];
    }
}

/// The diagonal of split cell `t` from its face coefficients `w`, added in
/// `Level::build_diag`'s order (so bitwise the stored diagonal).
#[inline(always)]
fn diagonal<T: Real>(w: [&[T]; 6], t: usize) -> T {
    w[0][t] + w[1][t] + w[2][t] + w[3][t] + w[4][t] + w[5][t]
}

#[inline(always)]
fn update_body<T: Real>(x: &mut [T], b: &[T], w: [&[T]; 6], s: &[T]) {
    let l = x.len();
    let (b, s, w) = (&b[..l], &s[..l], w.map(|v| &v[..l]));
    for t in 0..l {
        let d = diagonal(w, t);
        x[t] = if d > T::ZERO {
            (b[t] + s[t]) / d
        } else {
            T::ZERO
        };
    }
}

#[inline(always)]
fn update_from_zero_body<T: Real>(x: &mut [T], b: &[T], w: [&[T]; 6]) {
    let l = x.len();
    let (b, w) = (&b[..l], w.map(|v| &v[..l]));
    for t in 0..l {
        let d = diagonal(w, t);
        x[t] = if d > T::ZERO {
            (b[t] + T::ZERO) / d
        } else {
            T::ZERO
        };
    }
}

#[inline(always)]
fn residual_body<T: Real>(r: &mut [T], x: &[T], b: &[T], w: [&[T]; 6], s: &[T]) {
    let l = r.len();
    let (x, b, s, w) = (&x[..l], &b[..l], &s[..l], w.map(|v| &v[..l]));
    for t in 0..l {
        r[t] = b[t] - (diagonal(w, t) * x[t] - s[t]);
    }
}
with_avx!(
    /// `y = d x - s`, `s` the interior stencil's six terms `w[a] xn[a]` added in order
    /// (`Level::offdiag`'s interior branch): the operator on interior cells, natural order.
    fn apply_interior / apply_interior_avx / apply_interior_body (y: &mut [T], d: &[T], x: &[T], w: [&[T]; 6], xn: [&[T]; 6])
);

#[inline(always)]
fn apply_interior_body<T: Real>(y: &mut [T], d: &[T], x: &[T], w: [&[T]; 6], xn: [&[T]; 6]) {
    let l = y.len();
    let (d, x) = (&d[..l], &x[..l]);
    let [w0, w1, w2, w3, w4, w5] = w.map(|v| &v[..l]);
    let [x0, x1, x2, x3, x4, x5] = xn.map(|v| &v[..l]);
    for t in 0..l {
        y[t] = d[t] * x[t]
            - (w0[t] * x0[t]
                + w1[t] * x1[t]
                + w2[t] * x2[t]
                + w3[t] * x3[t]
                + w4[t] * x4[t]
                + w5[t] * x5[t]);
    }
}
