//! The floating-point type of a multigrid level: `f64` for the fine operator that conjugate
//! gradients applies, `f32` for the V-cycle preconditioner, whose sweeps stream the face
//! coefficients and unknowns of every level and so move half the bytes in single precision
//! (the preconditioner only shapes the search directions; the residual, the solution and the
//! convergence test stay in double precision).

use std::iter::Sum;
use std::ops::{Add, AddAssign, Div, Mul, Sub};

/// A floating-point type the multigrid levels are stored and swept in.
pub(super) trait Real:
    Copy
    + Send
    + Sync
    + PartialOrd
    + std::fmt::Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + AddAssign
    + Sum
    + 'static
{
    /// +0.
    const ZERO: Self;
    /// `v` rounded to this type (to nearest).
    fn from_f64(v: f64) -> Self;
    /// This value as `f64` (exact).
    fn to_f64(self) -> f64;
}

impl Real for f64 {
    const ZERO: Self = 0.0;
    #[inline(always)]
    fn from_f64(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
}

impl Real for f32 {
    const ZERO: Self = 0.0;
    #[inline(always)]
    fn from_f64(v: f64) -> Self {
        v as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
}
