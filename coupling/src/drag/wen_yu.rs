//! Wen & Yu drag.
//!
//! Reference: C. Y. Wen, Y. H. Yu, "Mechanics of fluidization", Chem. Eng. Prog. Symp. Ser. 62
//! (1966) 100-111; per-particle form as in Gidaspow, "Multiphase Flow and Fluidization" (1994).
//!
//! With the drag diameter `d = psi d_p` (the sphericity calibration of docs/design.md, "Drag"):
//!
//! * `Re = eps_g rho_g d |u_g - u_p| / mu_g`
//! * `C_D = 24/Re (1 + 0.15 Re^0.687)` for `Re < 1000`, else `0.44`
//! * `beta_p = (3/4) C_D eps_g rho_g |u_g - u_p| eps_g^(-2.65) / d`
//!
//! Since `C_D eps_g rho_g |u| / d = (C_D Re) mu_g / d^2`, this is evaluated as
//! `beta_p = (3/4) (C_D Re) mu_g eps_g^(-2.65) / d^2`, finite at zero slip.
//! The law jumps by 0.3 % at Re = 1000 (the two C_D branches do not meet exactly).

use super::DragInput;

/// Reynolds number at which C_D switches to the Newton value 0.44.
pub const RE_NEWTON: f64 = 1000.0;

/// `C_D Re` of the Schiller-Naumann-type curve used by Wen-Yu (dimensionless).
#[inline]
pub fn cd_re(re: f64) -> f64 {
    if re < RE_NEWTON {
        24.0 * (1.0 + 0.15 * re.powf(0.687))
    } else {
        0.44 * re
    }
}

/// beta_p (kg/(m^3 s)) with drag diameter `sphericity * d_p`.
#[inline]
pub fn beta(input: &DragInput, sphericity: f64) -> f64 {
    let d = sphericity * input.d_p;
    let re = input.eps_g * input.rho_g * d * input.slip / input.mu_g;
    0.75 * cd_re(re) * input.mu_g * input.eps_g.powf(-2.65) / (d * d)
}
