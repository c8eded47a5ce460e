//! Syamlal & O'Brien drag.
//!
//! Reference: M. Syamlal, T. J. O'Brien, "Fluid dynamic simulation of O3 decomposition in a
//! bubbling fluidized bed", AIChE J. 49 (2003) 2793; M. Syamlal, W. Rogers, T. J. O'Brien, MFIX
//! Documentation Theory Guide, DOE/METC-94/1004 (1993); terminal-velocity correlation of
//! Garside & Al-Dibouni (1977) and the C_D of Dalla Valle (1948).
//!
//! * `Re = rho_g d_p |u_g - u_p| / mu_g`
//! * `A = eps_g^4.14`, `B = c1 eps_g^1.28` if `eps_g <= 0.85`, else `eps_g^d1`
//! * `V_r = 0.5 (A - 0.06 Re + sqrt((0.06 Re)^2 + 0.12 Re (2B - A) + A^2))`
//! * `C_D = (0.63 + 4.8 sqrt(V_r / Re))^2`
//! * `beta_p = (3/4) eps_g rho_g |u_g - u_p| C_D / (V_r^2 d_p)`
//!
//! Evaluated as `beta_p = (3/4) eps_g mu_g (C_D Re) / (V_r^2 d_p^2)` with
//! `C_D Re = (0.63 sqrt(Re) + 4.8 sqrt(V_r))^2`, finite at zero slip (where `V_r = A`).
//! The original constants are c1 = 0.8, d1 = 2.65.

use super::DragInput;

/// Voidage at which B switches branch.
pub const EPS_SWITCH: f64 = 0.85;

/// The d1 that makes B continuous at eps_g = 0.85: `1.28 + ln c1 / ln 0.85`.
#[inline]
pub fn default_d1(c1: f64) -> f64 {
    1.28 + c1.ln() / EPS_SWITCH.ln()
}

/// Terminal-velocity ratio V_r (dimensionless).
#[inline]
pub fn v_r(eps_g: f64, re: f64, c1: f64, d1: f64) -> f64 {
    let a = eps_g.powf(4.14);
    let b = if eps_g <= EPS_SWITCH {
        c1 * eps_g.powf(1.28)
    } else {
        eps_g.powf(d1)
    };
    let x = 0.06 * re;
    0.5 * (a - x + (x * x + 0.12 * re * (2.0 * b - a) + a * a).sqrt())
}

/// beta_p (kg/(m^3 s)).
#[inline]
pub fn beta(input: &DragInput, c1: f64, d1: f64) -> f64 {
    let d = input.d_p;
    let re = input.rho_g * d * input.slip / input.mu_g;
    let vr = v_r(input.eps_g, re, c1, d1);
    let s = 0.63 * re.sqrt() + 4.8 * vr.sqrt();
    0.75 * input.eps_g * input.mu_g * s * s / (vr * vr * d * d)
}
