//! Beetstra, van der Hoef & Kuipers drag (monodisperse form).
//!
//! Reference: R. Beetstra, M. A. van der Hoef, J. A. M. Kuipers, "Drag force of intermediate
//! Reynolds number flow past mono- and bidisperse arrays of spheres", AIChE J. 53 (2007) 489-501,
//! eq. (16).
//!
//! With `phi = eps_s = 1 - eps_g` and the superficial-slip Reynolds number
//! `Re = eps_g rho_g d_p |u_g - u_p| / mu_g`, the normalised drag `F = F_d / (3 pi mu_g d_p eps_g |u|)`
//! is
//!
//! `F = 10 phi / eps_g^2 + eps_g^2 (1 + 1.5 sqrt(phi))
//!      + 0.413 Re / (24 eps_g^2) * (1/eps_g + 3 phi eps_g + 8.4 Re^-0.343)
//!                                / (1 + 10^(3 phi) Re^(-(1 + 4 phi)/2))`
//!
//! and `F_d = V_p beta_p |u|` gives `beta_p = 18 mu_g eps_g F / d_p^2`. At `phi = 0, Re -> 0`,
//! `F = 1` and beta_p is Stokes' `18 mu_g / d_p^2`. At zero slip the last term vanishes
//! (its numerator is `Re` times a bounded factor: `Re * Re^-0.343 / (1 + c Re^-(1+4phi)/2) -> 0`).

use super::DragInput;

/// Normalised drag F(phi, Re) of eq. (16) (dimensionless).
#[inline]
pub fn normalised_drag(eps_g: f64, re: f64) -> f64 {
    let phi = 1.0 - eps_g;
    let e2 = eps_g * eps_g;
    let low = 10.0 * phi / e2 + e2 * (1.0 + 1.5 * phi.sqrt());
    if re <= 0.0 {
        return low;
    }
    let num = 1.0 / eps_g + 3.0 * phi * eps_g + 8.4 * re.powf(-0.343);
    let den = 1.0 + 10f64.powf(3.0 * phi) * re.powf(-(1.0 + 4.0 * phi) / 2.0);
    low + 0.413 * re / (24.0 * e2) * num / den
}

/// beta_p (kg/(m^3 s)).
#[inline]
pub fn beta(input: &DragInput) -> f64 {
    let d = input.d_p;
    let re = input.eps_g * input.rho_g * d * input.slip / input.mu_g;
    18.0 * input.mu_g * input.eps_g * normalised_drag(input.eps_g, re) / (d * d)
}
