//! Eight f32 lanes for the single-precision pair kernel ([`crate::forces::PairKernel::LanesF32`]):
//! one contact per lane.
//!
//! Every operation is the per-lane IEEE single-precision operation (correctly rounded, no
//! fused multiply-add, no reassociation), so a lane's result depends only on its inputs: the
//! same bits whatever the instruction set the loops are compiled for (eight lanes of AVX, or
//! two packed SSE operations each) and whatever the other lanes hold.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Number of contacts evaluated together.
pub const LANES8: usize = 8;

/// Eight f32 values, one per contact of a lane group (units of the quantity held).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(32))]
pub struct F8(pub [f32; LANES8]);

/// A per-lane boolean (the outcome of a comparison in each lane).
pub type M8 = [bool; LANES8];

/// A 3-vector per lane, stored component-major (x of all lanes, then y, then z).
pub type V8 = [F8; 3];

impl F8 {
    /// The same value in every lane.
    #[inline(always)]
    pub fn splat(x: f32) -> F8 {
        F8([x; LANES8])
    }

    /// Lane l is `f(l)`.
    #[inline(always)]
    pub fn from_fn(f: impl FnMut(usize) -> f32) -> F8 {
        F8(std::array::from_fn(f))
    }

    /// Per-lane `f(self, o)`.
    #[inline(always)]
    fn zip(self, o: F8, f: impl Fn(f32, f32) -> f32) -> F8 {
        F8(std::array::from_fn(|l| f(self.0[l], o.0[l])))
    }

    /// Per-lane square root.
    #[inline(always)]
    pub fn sqrt(self) -> F8 {
        F8(self.0.map(f32::sqrt))
    }

    /// Per-lane absolute value.
    #[inline(always)]
    pub fn abs(self) -> F8 {
        F8(self.0.map(f32::abs))
    }

    /// Per-lane minimum (the smaller of two numbers).
    #[inline(always)]
    pub fn min(self, o: F8) -> F8 {
        self.zip(o, |a, b| if a < b { a } else { b })
    }

    /// Per-lane `self > o`.
    #[inline(always)]
    pub fn gt(self, o: F8) -> M8 {
        std::array::from_fn(|l| self.0[l] > o.0[l])
    }
}

impl Add for F8 {
    type Output = F8;
    #[inline(always)]
    fn add(self, o: F8) -> F8 {
        self.zip(o, |a, b| a + b)
    }
}

impl Sub for F8 {
    type Output = F8;
    #[inline(always)]
    fn sub(self, o: F8) -> F8 {
        self.zip(o, |a, b| a - b)
    }
}

impl Mul for F8 {
    type Output = F8;
    #[inline(always)]
    fn mul(self, o: F8) -> F8 {
        self.zip(o, |a, b| a * b)
    }
}

impl Div for F8 {
    type Output = F8;
    #[inline(always)]
    fn div(self, o: F8) -> F8 {
        self.zip(o, |a, b| a / b)
    }
}

impl Neg for F8 {
    type Output = F8;
    #[inline(always)]
    fn neg(self) -> F8 {
        F8(self.0.map(|a| -a))
    }
}

/// Per lane: `a` where `m`, else `b`.
#[inline(always)]
pub fn select8(m: M8, a: F8, b: F8) -> F8 {
    F8(std::array::from_fn(|l| if m[l] { a.0[l] } else { b.0[l] }))
}

/// Per lane: `a` where `m`, else `b`, for 3-vectors.
#[inline(always)]
pub fn select3_8(m: M8, a: V8, b: V8) -> V8 {
    [
        select8(m, a[0], b[0]),
        select8(m, a[1], b[1]),
        select8(m, a[2], b[2]),
    ]
}

/// Whether any lane is set.
#[inline(always)]
pub fn any8(m: M8) -> bool {
    m.iter().fold(false, |a, &b| a | b)
}

/// The zero 3-vector in every lane.
pub const ZERO3_8: V8 = [F8([0.0; LANES8]); 3];

/// a + b per lane.
#[inline(always)]
pub fn add3_8(a: V8, b: V8) -> V8 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// a * s per lane.
#[inline(always)]
pub fn scale3_8(a: V8, s: F8) -> V8 {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// a + s * b per lane.
#[inline(always)]
pub fn add_scaled3_8(a: V8, b: V8, s: F8) -> V8 {
    [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]]
}

/// a . b per lane.
#[inline(always)]
pub fn dot3_8(a: V8, b: V8) -> F8 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// |a|^2 per lane.
#[inline(always)]
pub fn norm2_3_8(a: V8) -> F8 {
    dot3_8(a, a)
}

/// a x b per lane.
#[inline(always)]
pub fn cross3_8(a: V8, b: V8) -> V8 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Lane l of a per-lane 3-vector.
#[inline(always)]
pub fn lane3_8(a: &V8, l: usize) -> [f32; 3] {
    [a[0].0[l], a[1].0[l], a[2].0[l]]
}

/// A per-lane 3-vector from one 3-vector per lane.
#[inline(always)]
pub fn from_lanes3_8(v: &[[f32; 3]; LANES8]) -> V8 {
    [
        F8::from_fn(|l| v[l][0]),
        F8::from_fn(|l| v[l][1]),
        F8::from_fn(|l| v[l][2]),
    ]
}
