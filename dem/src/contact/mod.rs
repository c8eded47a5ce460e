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
use crate::lanes8::{add3_8, norm2_3_8, scale3_8, F8, V8, ZERO3_8};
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

/// [`ContactGeometry`] of eight contacts in single precision, one per lane (the input of the
/// single-precision pair kernel, [`crate::forces::PairKernel::LanesF32`]).
#[derive(Clone, Copy, Debug)]
pub struct LaneGeometry8 {
    /// Unit normals from `i` towards the partner.
    pub normal: V8,
    /// Overlaps, m.
    pub overlap: F8,
    /// Contact-point velocities of `i` relative to the partner, m/s.
    pub relative_velocity: V8,
    /// Square roots of the effective masses, kg^0.5.
    pub sqrt_effective_mass: F8,
}

/// [`ContactForce`] of eight contacts in single precision, one per lane.
#[derive(Clone, Copy, Debug)]
pub struct LaneForce8 {
    /// Total forces on `i`, N.
    pub force: V8,
    /// Tangential parts of the forces on `i`, N.
    pub tangential: V8,
    /// Elastic energies, J.
    pub elastic_energy: F8,
}

impl LaneForce8 {
    /// [`ContactForce::normal`] of eight contacts in single precision.
    #[inline(always)]
    pub fn normal(n: V8, fn_mag: F8, half_kn: f32, overlap: F8) -> LaneForce8 {
        LaneForce8 {
            force: scale3_8(n, -fn_mag),
            tangential: ZERO3_8,
            elastic_energy: F8::splat(half_kn) * overlap * overlap,
        }
    }

    /// [`ContactForce::add_tangential`] of eight contacts in single precision.
    #[inline(always)]
    pub fn add_tangential(&mut self, ft: V8, s: V8, half_kt: f32) {
        self.elastic_energy = self.elastic_energy + F8::splat(half_kt) * norm2_3_8(s);
        self.force = add3_8(self.force, ft);
        self.tangential = ft;
    }
}

/// The coefficients of one pair type rounded to single precision, with the derived constants
/// the single-precision kernel uses (computed once per force pass in double precision, then
/// rounded).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SingleCoefficients {
    /// k_n, N/m.
    pub kn: f32,
    /// k_t, N/m.
    pub kt: f32,
    /// k_n / 2, N/m.
    pub half_kn: f32,
    /// k_t / 2, N/m.
    pub half_kt: f32,
    /// -1 / k_t, m/N.
    pub neg_inv_kt: f32,
    /// Coulomb coefficient mu.
    pub friction: f32,
    /// The law's normal damping coefficient times sqrt(k_n) (units of the law's
    /// `normal_damping` times (N/m)^0.5).
    pub normal_damping_root_kn: f32,
    /// The law's tangential damping coefficient.
    pub tangential_damping: f32,
    /// Time step, s.
    pub dt: f32,
}

impl SingleCoefficients {
    /// `c` and the time step `dt` (s) in single precision.
    pub fn new(c: &PairCoefficients, dt: f64) -> Self {
        SingleCoefficients {
            kn: c.kn as f32,
            kt: c.kt as f32,
            half_kn: (0.5 * c.kn) as f32,
            half_kt: (0.5 * c.kt) as f32,
            neg_inv_kt: (-1.0 / c.kt) as f32,
            friction: c.friction as f32,
            normal_damping_root_kn: (c.normal_damping * c.kn.sqrt()) as f32,
            tangential_damping: c.tangential_damping as f32,
            dt: dt as f32,
        }
    }
}

/// A contact law that also has a single-precision form for eight contacts at once (the
/// kernel [`crate::forces::PairKernel::LanesF32`]; only the default law has one, the
/// LIGGGHTS-exact law stays in double precision).
pub trait SingleLaneLaw: ContactLaw {
    /// Evaluates eight contacts in single precision: the same law as [`ContactLaw::force`],
    /// its round-off that of f32 (the bound is in docs/dem.md, "The single-precision pair
    /// kernel"). `history` holds the lanes' old histories and receives the updated ones.
    fn force_lanes8(
        &self,
        geom: &LaneGeometry8,
        coef: &SingleCoefficients,
        history: Option<&mut V8>,
    ) -> LaneForce8;

    /// [`ContactLaw::lever_arm`] of eight contacts, m.
    fn lever_arm8(&self, radius: F8, overlap: F8) -> F8;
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
