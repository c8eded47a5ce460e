//! The `[contact]` section: one typed parameter struct per contact law, chosen by `law`, each
//! checking its own ranges and resolving its own [`ContactCoefficients`].

use super::{in_range, nonneg, positive};
use crate::contact::{damping_factor_from_restitution, PairCoefficients};
use crate::forces::ContactCoefficients;
use crate::sim::LawChoice;
use crate::Result;
use serde::{Deserialize, Serialize};

/// `[contact]`: the law, chosen by `law`, and its parameters.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(tag = "law", rename_all = "snake_case")]
pub enum ContactSection {
    /// Linear spring-dashpot (docs/design.md, "Contacts").
    SpringDashpot(SpringDashpotParams),
    /// LIGGGHTS hooke/stiffness, tangential history, limitForce on.
    LiggghtsHooke(LiggghtsHookeParams),
}

/// `law = "spring_dashpot"`: stiffness, restitution and friction of the linear spring-dashpot.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SpringDashpotParams {
    /// Normal stiffness k_n, N/m (> 0).
    pub spring_constant: f64,
    /// Particle-particle restitution e (0 < e <= 1).
    pub restitution: f64,
    /// Particle-particle friction mu (>= 0; 0 keeps no tangential history).
    pub friction: f64,
    /// Particle-wall restitution (default: `restitution`).
    pub restitution_wall: Option<f64>,
    /// Particle-wall friction (default: `friction`).
    pub friction_wall: Option<f64>,
    /// k_t / k_n (> 0, default 2/7).
    pub tangential_stiffness_ratio: Option<f64>,
    /// eta_t / eta_n (>= 0, default 0.5).
    pub tangential_damping_ratio: Option<f64>,
}

/// `law = "liggghts_hooke"`: the coefficients of LIGGGHTS's hooke/stiffness model as its input
/// script gives them.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LiggghtsHookeParams {
    /// k_n, N/m (> 0).
    pub kn: f64,
    /// k_t, N/m (> 0).
    pub kt: f64,
    /// gamma_n, 1/s (>= 0; eta_n = m_eff gamma_n).
    pub gamman: f64,
    /// gamma_t, 1/s (>= 0).
    pub gammat: f64,
    /// Friction coefficient (>= 0).
    pub friction: f64,
    /// Wall gamma_n (default `gamman`), 1/s.
    pub gamman_wall: Option<f64>,
    /// Wall gamma_t (default `gammat`), 1/s.
    pub gammat_wall: Option<f64>,
    /// Wall friction (default `friction`).
    pub friction_wall: Option<f64>,
}

impl ContactSection {
    /// Checks every parameter of the chosen law against its allowed range.
    pub fn validate(&self) -> Result<()> {
        match self {
            ContactSection::SpringDashpot(p) => p.validate(),
            ContactSection::LiggghtsHooke(p) => p.validate(),
        }
    }

    /// The law and its particle-particle and particle-wall coefficients.
    pub fn coefficients(&self) -> (LawChoice, ContactCoefficients) {
        match self {
            ContactSection::SpringDashpot(p) => (LawChoice::SpringDashpot, p.coefficients()),
            ContactSection::LiggghtsHooke(p) => (LawChoice::LiggghtsHooke, p.coefficients()),
        }
    }
}

/// Checks the optional `v` with `check` when it is given.
fn optional(field: &str, v: Option<f64>, check: impl Fn(&str, f64) -> Result<()>) -> Result<()> {
    v.map_or(Ok(()), |v| check(field, v))
}

/// A restitution: 0 < e <= 1.
fn restitution(field: &str, e: f64) -> Result<()> {
    in_range(field, e, 0.0, false, 1.0)
}

impl SpringDashpotParams {
    /// Checks every parameter against its allowed range (the message names `contact.<field>`).
    pub fn validate(&self) -> Result<()> {
        positive("contact.spring_constant", self.spring_constant)?;
        restitution("contact.restitution", self.restitution)?;
        nonneg("contact.friction", self.friction)?;
        optional(
            "contact.restitution_wall",
            self.restitution_wall,
            restitution,
        )?;
        optional("contact.friction_wall", self.friction_wall, nonneg)?;
        optional(
            "contact.tangential_stiffness_ratio",
            self.tangential_stiffness_ratio,
            positive,
        )?;
        optional(
            "contact.tangential_damping_ratio",
            self.tangential_damping_ratio,
            nonneg,
        )
    }

    /// The coefficients: k_t = ratio k_n, the damping factors c(e) of the restitutions, wall
    /// values defaulting to the particle-particle ones.
    pub fn coefficients(&self) -> ContactCoefficients {
        let kt = self.spring_constant * self.tangential_stiffness_ratio.unwrap_or(2.0 / 7.0);
        let td = self.tangential_damping_ratio.unwrap_or(0.5);
        let pp = PairCoefficients {
            kn: self.spring_constant,
            kt,
            friction: self.friction,
            normal_damping: damping_factor_from_restitution(self.restitution),
            tangential_damping: td,
        };
        let pw = PairCoefficients {
            friction: self.friction_wall.unwrap_or(self.friction),
            normal_damping: damping_factor_from_restitution(
                self.restitution_wall.unwrap_or(self.restitution),
            ),
            ..pp
        };
        ContactCoefficients { pp, pw }
    }
}

impl LiggghtsHookeParams {
    /// Checks every parameter against its allowed range (the message names `contact.<field>`).
    pub fn validate(&self) -> Result<()> {
        positive("contact.kn", self.kn)?;
        positive("contact.kt", self.kt)?;
        nonneg("contact.gamman", self.gamman)?;
        nonneg("contact.gammat", self.gammat)?;
        nonneg("contact.friction", self.friction)?;
        optional("contact.gamman_wall", self.gamman_wall, nonneg)?;
        optional("contact.gammat_wall", self.gammat_wall, nonneg)?;
        optional("contact.friction_wall", self.friction_wall, nonneg)
    }

    /// The coefficients as given, wall values defaulting to the particle-particle ones.
    pub fn coefficients(&self) -> ContactCoefficients {
        let pp = PairCoefficients {
            kn: self.kn,
            kt: self.kt,
            friction: self.friction,
            normal_damping: self.gamman,
            tangential_damping: self.gammat,
        };
        let pw = PairCoefficients {
            friction: self.friction_wall.unwrap_or(self.friction),
            normal_damping: self.gamman_wall.unwrap_or(self.gamman),
            tangential_damping: self.gammat_wall.unwrap_or(self.gammat),
            ..pp
        };
        ContactCoefficients { pp, pw }
    }
}
