//! Drag laws (Model A: the pressure-gradient force `-V_p grad p` is separate, see [`force`]).
//!
//! Every law returns the per-particle coefficient `beta_p` of `F_d = V_p beta_p (u_g - u_p)`
//! (kg/(m^3 s)), a pure function of [`DragInput`]. The usual two-fluid momentum-exchange
//! coefficient (per unit mixture volume) is `eps_s beta_p`. Each law's file carries its formula
//! and reference; each is tested against values computed independently from the published
//! formula (`tests/fixtures/drag_laws.json`, made by `tests/fixtures/drag_laws.py`).
//!
//! All laws are written in terms of `C_D Re`, which stays finite as the slip goes to 0, so
//! `beta_p` is well defined (the Stokes-like limit) for a particle at rest relative to the gas.

pub mod beetstra;
pub mod force;
pub mod gidaspow;
pub mod syamlal_obrien;
pub mod wen_yu;

use crate::error::{CouplingError, Result};
use serde::{Deserialize, Serialize};

pub use force::{fluid_force, parcel_fluid_force, FluidForce, FluidForceInput};

/// Inputs of a drag law for one particle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DragInput {
    /// Particle diameter d_p (m).
    pub d_p: f64,
    /// Gas volume fraction eps_g at the particle (dimensionless, in (0, 1]).
    pub eps_g: f64,
    /// Gas density rho_g (kg/m^3).
    pub rho_g: f64,
    /// Gas dynamic viscosity mu_g (Pa s).
    pub mu_g: f64,
    /// Slip speed |u_g - u_p| (m/s).
    pub slip: f64,
}

impl DragInput {
    /// Checks every input is finite and in range.
    ///
    /// # Errors
    /// [`CouplingError::OutOfRange`] naming the first bad field.
    pub fn validate(&self) -> Result<()> {
        let checks: [(&'static str, f64, bool, &'static str); 5] = [
            ("d_p (m)", self.d_p, self.d_p > 0.0, "finite and > 0"),
            (
                "eps_g",
                self.eps_g,
                self.eps_g > 0.0 && self.eps_g <= 1.0,
                "(0, 1]",
            ),
            (
                "rho_g (kg/m^3)",
                self.rho_g,
                self.rho_g > 0.0,
                "finite and > 0",
            ),
            ("mu_g (Pa s)", self.mu_g, self.mu_g > 0.0, "finite and > 0"),
            ("slip (m/s)", self.slip, self.slip >= 0.0, "finite and >= 0"),
        ];
        for (field, value, ok, allowed) in checks {
            if !(ok && value.is_finite()) {
                return Err(CouplingError::OutOfRange {
                    field,
                    value,
                    allowed,
                });
            }
        }
        Ok(())
    }
}

/// The drag law of a run (chosen in the scene file; this enum is the only list of names).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum DragLaw {
    /// Wen & Yu (1966) with the drag diameter `sphericity * d_p` (paper's calibration 1.167).
    WenYu {
        /// Multiplier psi on the particle diameter used inside the law (dimensionless, > 0).
        sphericity: f64,
    },
    /// Syamlal & O'Brien (1988/1993); paper's calibration c1 = 0.4757.
    SyamlalOBrien {
        /// Coefficient c1 of the dense branch `B = c1 eps_g^1.28` (dimensionless, in (0, 1)).
        c1: f64,
        /// Exponent d1 of the dilute branch `B = eps_g^d1`; `None` gives
        /// `1.28 + ln c1 / ln 0.85`, which makes B continuous at eps_g = 0.85.
        d1: Option<f64>,
    },
    /// Gidaspow (1994): Ergun for eps_g < 0.8, Wen-Yu above.
    Gidaspow,
    /// Beetstra, van der Hoef & Kuipers (2007) lattice-Boltzmann correlation.
    Beetstra,
}

impl DragLaw {
    /// Checks the law's parameters.
    ///
    /// # Errors
    /// [`CouplingError::OutOfRange`] naming the bad parameter.
    pub fn validate(&self) -> Result<()> {
        match *self {
            DragLaw::WenYu { sphericity } => {
                if !(sphericity.is_finite() && sphericity > 0.0) {
                    return Err(CouplingError::OutOfRange {
                        field: "WenYu sphericity",
                        value: sphericity,
                        allowed: "finite and > 0",
                    });
                }
            }
            DragLaw::SyamlalOBrien { c1, d1 } => {
                if !(c1.is_finite() && c1 > 0.0 && c1 < 1.0) {
                    return Err(CouplingError::OutOfRange {
                        field: "SyamlalOBrien c1",
                        value: c1,
                        allowed: "(0, 1)",
                    });
                }
                if let Some(d1) = d1 {
                    if !(d1.is_finite() && d1 > 0.0) {
                        return Err(CouplingError::OutOfRange {
                            field: "SyamlalOBrien d1",
                            value: d1,
                            allowed: "finite and > 0",
                        });
                    }
                }
            }
            DragLaw::Gidaspow | DragLaw::Beetstra => {}
        }
        Ok(())
    }
}

/// Per-particle drag coefficient beta_p (kg/(m^3 s)) of `law` for `input`.
///
/// Inputs are assumed valid ([`DragInput::validate`], [`DragLaw::validate`], done once when the
/// run is built); invalid inputs give NaN or infinity, never a panic.
#[inline]
pub fn beta(input: &DragInput, law: &DragLaw) -> f64 {
    match *law {
        DragLaw::WenYu { sphericity } => wen_yu::beta(input, sphericity),
        DragLaw::SyamlalOBrien { c1, d1 } => syamlal_obrien::beta(
            input,
            c1,
            d1.unwrap_or_else(|| syamlal_obrien::default_d1(c1)),
        ),
        DragLaw::Gidaspow => gidaspow::beta(input),
        DragLaw::Beetstra => beetstra::beta(input),
    }
}
