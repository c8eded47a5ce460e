//! Contact laws: pure functions from one contact's geometry (passed by value) and its tangential
//! history to the force on particle `i`.
//!
//! Sign conventions used by every law: `n` is the unit normal from particle `i` towards its
//! partner (particle `j` or the wall), `delta > 0` the overlap, `v_rel` the velocity of `i`'s
//! contact point relative to the partner's, so `v_n = v_rel . n > 0` means approach. The
//! tangential history `s` is the accumulated tangential displacement of `i` relative to the
//! partner. The force on `j` is the negative of the force on `i`.

pub mod liggghts_hooke;
pub mod spring_dashpot;

pub use liggghts_hooke::LiggghtsHooke;
pub use spring_dashpot::SpringDashpot;

use crate::lanes::{add3, norm2_3, scale3, F4, V4, ZERO3};
use crate::vec3::{add, norm2, scale, Vec3};

/// Geometry and kinematics of one contact, as seen from particle `i`.
#[derive(Clone, Copy, Debug)]
pub struct ContactGeometry {
    /// Unit normal from `i` towards the partner.
    pub normal: Vec3,
    /// Overlap, m (positive in contact).
    pub overlap: f64,
    /// Contact-point velocity of `i` relative to the partner, m/s.
    pub relative_velocity: Vec3,
    /// Effective mass m_i m_j / (m_i + m_j), or m_i for a wall, kg.
    pub effective_mass: f64,
    /// sqrt(effective_mass), kg^0.5 (precomputed: constant in monodisperse runs).
    pub sqrt_effective_mass: f64,
    /// Time step, s.
    pub dt: f64,
}

/// Result of one contact evaluation.
#[derive(Clone, Copy, Debug, Default)]
pub struct ContactForce {
    /// Total force on `i`, N.
    pub force: Vec3,
    /// Tangential part of the force on `i`, N (its torque on `i` is r_i n x f_t).
    pub tangential: Vec3,
    /// Elastic energy stored in the contact's springs, J.
    pub elastic_energy: f64,
}

impl ContactForce {
    /// The normal part of a contact: the force -f_n n on `i` (f_n in N, approach positive) and
    /// the energy k_n delta^2 / 2 of the normal spring (k_n in N/m, overlap delta in m); no
    /// tangential force yet.
    #[inline(always)]
    pub fn normal(n: Vec3, fn_mag: f64, kn: f64, overlap: f64) -> ContactForce {
        ContactForce {
            force: scale(n, -fn_mag),
            tangential: [0.0; 3],
            elastic_energy: 0.5 * kn * overlap * overlap,
        }
    }

    /// Adds the tangential force `ft` (N) and the energy k_t |s|^2 / 2 of the tangential spring
    /// (k_t in N/m) stretched by the history `s` (m).
    #[inline(always)]
    pub fn add_tangential(&mut self, ft: Vec3, s: Vec3, kt: f64) {
        self.elastic_energy += 0.5 * kt * norm2(s);
        self.force = add(self.force, ft);
        self.tangential = ft;
    }
}

/// [`ContactGeometry`] of four contacts, one per lane (the vectorised pair kernel's input).
#[derive(Clone, Copy, Debug)]
pub struct LaneGeometry {
    /// Unit normals from `i` towards the partner.
    pub normal: V4,
    /// Overlaps, m.
    pub overlap: F4,
    /// Contact-point velocities of `i` relative to the partner, m/s.
    pub relative_velocity: V4,
    /// Effective masses, kg.
    pub effective_mass: F4,
    /// Their square roots, kg^0.5.
    pub sqrt_effective_mass: F4,
    /// Time step, s.
    pub dt: f64,
}

/// [`ContactForce`] of four contacts, one per lane.
#[derive(Clone, Copy, Debug)]
pub struct LaneForce {
    /// Total forces on `i`, N.
    pub force: V4,
    /// Tangential parts of the forces on `i`, N.
    pub tangential: V4,
    /// Elastic energies, J.
    pub elastic_energy: F4,
}

impl LaneForce {
    /// [`ContactForce::normal`] of four contacts, with the same operations lane by lane.
    #[inline(always)]
    pub fn normal(n: V4, fn_mag: F4, kn: f64, overlap: F4) -> LaneForce {
        LaneForce {
            force: scale3(n, -fn_mag),
            tangential: ZERO3,
            elastic_energy: F4::splat(0.5 * kn) * overlap * overlap,
        }
    }

    /// [`ContactForce::add_tangential`] of four contacts, with the same operations lane by lane.
    #[inline(always)]
    pub fn add_tangential(&mut self, ft: V4, s: V4, kt: f64) {
        self.elastic_energy = self.elastic_energy + F4::splat(0.5 * kt) * norm2_3(s);
        self.force = add3(self.force, ft);
        self.tangential = ft;
    }
}

/// Coefficients of one pair type (particle-particle or particle-wall) of a law.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PairCoefficients {
    /// Normal spring stiffness k_n, N/m.
    pub kn: f64,
    /// Tangential spring stiffness k_t, N/m.
    pub kt: f64,
    /// Coulomb friction coefficient mu (0 = frictionless: no tangential force, no history).
    pub friction: f64,
    /// Normal damping: for [`SpringDashpot`] the dimensionless factor
    /// c = 2 |ln e| / sqrt(pi^2 + ln^2 e) with eta_n = c sqrt(m_eff k_n) (kg/s);
    /// for [`LiggghtsHooke`] gamma_n in 1/s with eta_n = m_eff gamma_n.
    pub normal_damping: f64,
    /// Tangential damping: for [`SpringDashpot`] the ratio eta_t / eta_n;
    /// for [`LiggghtsHooke`] gamma_t in 1/s with eta_t = m_eff gamma_t.
    pub tangential_damping: f64,
}

/// A contact law: a pure function of the geometry, the coefficients and the history.
/// Implementations are zero-sized or small `Copy` types so the force loop is monomorphised
/// (static dispatch chosen once per run by one `match`).
pub trait ContactLaw: Copy + Send + Sync + 'static {
    /// Whether a particle-particle tangential history outlives the contact: `false` clears it
    /// the first step the pair no longer overlaps (the physical reset); `true` keeps it while
    /// the pair stays in the neighbour list and clears it only at a list rebuild at which the
    /// pair does not overlap (what LIGGGHTS 3.8 does, docs/liggghts.md). Particle-wall
    /// histories are cleared on separation by every law. A constant, so the force loop of a
    /// law pays nothing for the choice.
    const PAIR_HISTORY_UNTIL_REBUILD: bool = false;

    /// Evaluates one contact. `history` is `Some` exactly when the pair type has friction.
    fn force(
        &self,
        geom: &ContactGeometry,
        coef: &PairCoefficients,
        history: Option<&mut Vec3>,
    ) -> ContactForce;

    /// Evaluates four contacts at once, lane by lane with the same IEEE operations in the same
    /// order as [`ContactLaw::force`], so each lane is bitwise what `force` gives for that
    /// contact. `history` holds the lanes' old histories and receives the updated ones (the
    /// caller decides which lanes keep them). Branches become per-lane selections; a branch's
    /// work is skipped when no lane takes it.
    fn force_lanes(
        &self,
        geom: &LaneGeometry,
        coef: &PairCoefficients,
        history: Option<&mut V4>,
    ) -> LaneForce;

    /// Radius of `i` used for its contact point (lever arm) given its radius and the overlap, m.
    fn lever_arm(&self, radius: f64, overlap: f64) -> f64;
}

/// Damping factor c(e) = 2 |ln e| / sqrt(pi^2 + ln^2 e) of the linear spring-dashpot
/// (eta_n = c sqrt(m_eff k_n) gives restitution e; e = 0 would be infinite damping).
pub fn damping_factor_from_restitution(e: f64) -> f64 {
    let l = e.ln().abs();
    2.0 * l / (std::f64::consts::PI.powi(2) + l * l).sqrt()
}

/// Collision time tau = pi / sqrt(k/m - (eta/2m)^2) of the damped linear spring, s,
/// for effective mass `m_eff` (kg), stiffness `kn` (N/m) and damping `eta` (kg/s).
pub fn collision_time(m_eff: f64, kn: f64, eta: f64) -> f64 {
    let w2 = kn / m_eff - (eta / (2.0 * m_eff)).powi(2);
    std::f64::consts::PI / w2.sqrt()
}
