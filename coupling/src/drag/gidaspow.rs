//! Gidaspow drag: Ergun in the dense regime, Wen-Yu in the dilute one.
//!
//! Reference: D. Gidaspow, "Multiphase Flow and Fluidization", Academic Press (1994); S. Ergun,
//! "Fluid flow through packed columns", Chem. Eng. Prog. 48 (1952) 89.
//!
//! * `eps_g < 0.8` (Ergun): `beta_p = 150 eps_s mu_g / (eps_g d_p^2) + 1.75 rho_g |u_g - u_p| / d_p`
//!   (the two-fluid `150 eps_s^2 mu_g/(eps_g d^2) + 1.75 eps_s rho_g |u|/d` divided by eps_s).
//! * `eps_g >= 0.8`: Wen-Yu with the plain diameter ([`super::wen_yu::beta`], sphericity 1).
//!
//! As published the law is discontinuous at eps_g = 0.8 (tens of percent, depending on Re);
//! that is kept, not smoothed, because the Ergun packed-bed check relies on the dense branch
//! being exactly Ergun.

use super::{wen_yu, DragInput};

/// Voidage at which the law switches from Ergun to Wen-Yu.
pub const EPS_SWITCH: f64 = 0.8;

/// beta_p (kg/(m^3 s)).
#[inline]
pub fn beta(input: &DragInput) -> f64 {
    if input.eps_g < EPS_SWITCH {
        let d = input.d_p;
        let eps_s = 1.0 - input.eps_g;
        150.0 * eps_s * input.mu_g / (input.eps_g * d * d) + 1.75 * input.rho_g * input.slip / d
    } else {
        wen_yu::beta(input, 1.0)
    }
}
