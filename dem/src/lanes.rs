//! Four f64 lanes for the vectorised pair kernel: one contact per lane.
//!
//! Every operation is the per-lane IEEE operation of the scalar code (no fused multiply-add,
//! no reassociation), so a lane computes bit for bit what [`crate::vec3`] computes for one
//! contact. The loops over lanes are written so that the compiler turns them into packed
//! instructions (four lanes of AVX, or two packed SSE2 operations each).

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Number of contacts evaluated together.
pub const LANES: usize = 4;

/// Four f64 values, one per contact of a lane group (units of the quantity held).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(32))]
pub struct F4(pub [f64; LANES]);

/// A per-lane boolean (the outcome of a comparison in each lane).
pub type M4 = [bool; LANES];

/// A 3-vector per lane, stored component-major (x of all lanes, then y, then z).
pub type V4 = [F4; 3];

impl F4 {
    /// The same value in every lane.
    #[inline(always)]
    pub fn splat(x: f64) -> F4 {
        F4([x; LANES])
    }

    /// Lane l is `f(l)`.
    #[inline(always)]
    pub fn from_fn(f: impl FnMut(usize) -> f64) -> F4 {
        F4(std::array::from_fn(f))
    }

    /// Per-lane `f(self, o)`.
    #[inline(always)]
    fn zip(self, o: F4, f: impl Fn(f64, f64) -> f64) -> F4 {
        F4(std::array::from_fn(|l| f(self.0[l], o.0[l])))
    }

    /// Per-lane square root.
    #[inline(always)]
    pub fn sqrt(self) -> F4 {
        F4(self.0.map(f64::sqrt))
    }

    /// Per-lane absolute value.
    #[inline(always)]
    pub fn abs(self) -> F4 {
        F4(self.0.map(f64::abs))
    }

    /// Per-lane `f64::max`.
    #[inline(always)]
    pub fn max(self, o: F4) -> F4 {
        self.zip(o, f64::max)
    }

    /// Per-lane `f64::min`.
    #[inline(always)]
    pub fn min(self, o: F4) -> F4 {
        self.zip(o, f64::min)
    }

    /// Per-lane `self > o`.
    #[inline(always)]
    pub fn gt(self, o: F4) -> M4 {
        std::array::from_fn(|l| self.0[l] > o.0[l])
    }

    /// Per-lane `self >= o`.
    #[inline(always)]
    pub fn ge(self, o: F4) -> M4 {
        std::array::from_fn(|l| self.0[l] >= o.0[l])
    }
}

impl Add for F4 {
    type Output = F4;
    #[inline(always)]
    fn add(self, o: F4) -> F4 {
        self.zip(o, |a, b| a + b)
    }
}

impl Sub for F4 {
    type Output = F4;
    #[inline(always)]
    fn sub(self, o: F4) -> F4 {
        self.zip(o, |a, b| a - b)
    }
}

impl Mul for F4 {
    type Output = F4;
    #[inline(always)]
    fn mul(self, o: F4) -> F4 {
        self.zip(o, |a, b| a * b)
    }
}

impl Div for F4 {
    type Output = F4;
    #[inline(always)]
    fn div(self, o: F4) -> F4 {
        self.zip(o, |a, b| a / b)
    }
}

impl Neg for F4 {
    type Output = F4;
    #[inline(always)]
    fn neg(self) -> F4 {
        F4(self.0.map(|a| -a))
    }
}

/// Per lane: `a` where `m`, else `b`.
#[inline(always)]
pub fn select(m: M4, a: F4, b: F4) -> F4 {
    F4(std::array::from_fn(|l| if m[l] { a.0[l] } else { b.0[l] }))
}

/// Per lane: `a` where `m`, else `b`, for 3-vectors.
#[inline(always)]
pub fn select3(m: M4, a: V4, b: V4) -> V4 {
    [
        select(m, a[0], b[0]),
        select(m, a[1], b[1]),
        select(m, a[2], b[2]),
    ]
}

/// Whether any lane is set.
#[inline(always)]
pub fn any(m: M4) -> bool {
    m.iter().any(|&b| b)
}

/// Per-lane `m & o`.
#[inline(always)]
pub fn and(m: M4, o: M4) -> M4 {
    std::array::from_fn(|l| m[l] && o[l])
}

/// Per-lane `!m`.
#[inline(always)]
pub fn not(m: M4) -> M4 {
    m.map(|b| !b)
}

/// The zero 3-vector in every lane.
pub const ZERO3: V4 = [F4([0.0; LANES]); 3];

/// a + b, as [`crate::vec3::add`].
#[inline(always)]
pub fn add3(a: V4, b: V4) -> V4 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// a - b, as [`crate::vec3::sub`].
#[inline(always)]
pub fn sub3(a: V4, b: V4) -> V4 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// a * s, as [`crate::vec3::scale`].
#[inline(always)]
pub fn scale3(a: V4, s: F4) -> V4 {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// a + s * b, as [`crate::vec3::add_scaled`].
#[inline(always)]
pub fn add_scaled3(a: V4, b: V4, s: F4) -> V4 {
    [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]]
}

/// a . b, as [`crate::vec3::dot`].
#[inline(always)]
pub fn dot3(a: V4, b: V4) -> F4 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// |a|^2, as [`crate::vec3::norm2`].
#[inline(always)]
pub fn norm2_3(a: V4) -> F4 {
    dot3(a, a)
}

/// a x b, as [`crate::vec3::cross`].
#[inline(always)]
pub fn cross3(a: V4, b: V4) -> V4 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Gathers a 3-vector per lane: lane l is `src[idx[l]]`.
#[inline(always)]
pub fn gather3(src: &[[f64; 3]], idx: &[usize; LANES]) -> V4 {
    let v: [[f64; 3]; LANES] = std::array::from_fn(|l| src[idx[l]]);
    [
        F4::from_fn(|l| v[l][0]),
        F4::from_fn(|l| v[l][1]),
        F4::from_fn(|l| v[l][2]),
    ]
}

/// Gathers a scalar per lane: lane l is `src[idx[l]]`.
#[inline(always)]
pub fn gather(src: &[f64], idx: &[usize; LANES]) -> F4 {
    F4::from_fn(|l| src[idx[l]])
}

/// Lane l of a per-lane 3-vector.
#[inline(always)]
pub fn lane3(a: &V4, l: usize) -> [f64; 3] {
    [a[0].0[l], a[1].0[l], a[2].0[l]]
}
