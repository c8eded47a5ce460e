//! A law that reproduces LIGGGHTS 3.8 `pair gran model hooke/stiffness tangential history
//! limitForce on` (with `absolute_damping off`) term by term, for regression runs.
//!
//! Normal: F_n = k_n delta + gamma_n m_eff v_n (approach positive), clamped at 0 (limitForce).
//! Tangential: s += v_t dt, then s projected (not rotated) onto the tangent plane; trial
//! F_t = -k_t s; if k_t |s| > mu F_n it slides: F_t scaled to mu F_n, s = -F_t / k_t, no damping;
//! otherwise F_t = -k_t s - gamma_t m_eff v_t (damping added after the Coulomb check).
//! History lifetime: a particle-particle history survives separation until a neighbour-list
//! rebuild at which the pair does not overlap (LIGGGHTS clears it only then); a particle-wall
//! history is cleared the first step without overlap, as LIGGGHTS's primitive walls do.

use super::{ContactForce, ContactGeometry, ContactLaw, LaneForce, LaneGeometry, PairCoefficients};
use crate::lanes::*;
use crate::vec3::*;

/// LIGGGHTS hooke/stiffness with tangential history and limitForce.
#[derive(Clone, Copy, Debug, Default)]
pub struct LiggghtsHooke;

impl ContactLaw for LiggghtsHooke {
    const PAIR_HISTORY_UNTIL_REBUILD: bool = true;

    #[inline(always)]
    fn force(
        &self,
        g: &ContactGeometry,
        c: &PairCoefficients,
        history: Option<&mut Vec3>,
    ) -> ContactForce {
        let n = g.normal;
        let vn = dot(g.relative_velocity, n);
        let fn_mag = (c.kn * g.overlap + c.normal_damping * g.effective_mass * vn).max(0.0);
        let mut out = ContactForce::normal(n, fn_mag, c.kn, g.overlap);
        if let Some(s_ref) = history {
            let vt = add_scaled(g.relative_velocity, n, -vn);
            // Project the stored displacement onto the current tangent plane, then add v_t dt.
            // Since v_t is tangent to the current normal this equals projecting after the
            // increment up to round-off; this order reproduced LIGGGHTS bit for bit in the
            // sticking particle-particle regression scene (docs/liggghts.md).
            let mut s = add_scaled(*s_ref, n, -dot(*s_ref, n));
            s = add_scaled(s, vt, g.dt);
            let mut ft = scale(s, -c.kt);
            let f_shear = c.kt * norm(s);
            let f_friction = c.friction * fn_mag;
            if f_shear > f_friction {
                if f_shear > 0.0 {
                    ft = scale(ft, f_friction / f_shear);
                    s = scale(ft, -1.0 / c.kt);
                } else {
                    ft = [0.0; 3];
                }
            } else {
                ft = add_scaled(ft, vt, -c.tangential_damping * g.effective_mass);
            }
            *s_ref = s;
            out.add_tangential(ft, s, c.kt);
        }
        out
    }

    #[inline(always)]
    fn force_lanes(
        &self,
        g: &LaneGeometry,
        c: &PairCoefficients,
        history: Option<&mut V4>,
    ) -> LaneForce {
        let n = g.normal;
        let vn = dot3(g.relative_velocity, n);
        let zero = F4::splat(0.0);
        let fn_mag = (F4::splat(c.kn) * g.overlap
            + F4::splat(c.normal_damping) * g.effective_mass * vn)
            .max(zero);
        let mut out = LaneForce::normal(n, fn_mag, c.kn, g.overlap);
        if let Some(s_ref) = history {
            let vt = add_scaled3(g.relative_velocity, n, -vn);
            let s0 = *s_ref;
            let mut s = add_scaled3(s0, n, -dot3(s0, n));
            s = add_scaled3(s, vt, F4::splat(g.dt));
            let mut ft = scale3(s, F4::splat(-c.kt));
            let f_shear = F4::splat(c.kt) * norm2_3(s).sqrt();
            let f_friction = F4::splat(c.friction) * fn_mag;
            let slide = f_shear.gt(f_friction);
            let ft_stick = add_scaled3(ft, vt, F4::splat(-c.tangential_damping) * g.effective_mass);
            if any(slide) {
                let pos = f_shear.gt(zero);
                let ft_s = scale3(ft, f_friction / f_shear);
                let s_s = scale3(ft_s, F4::splat(-1.0 / c.kt));
                s = select3(slide, select3(pos, s_s, s), s);
                ft = select3(slide, select3(pos, ft_s, ZERO3), ft_stick);
            } else {
                ft = ft_stick;
            }
            *s_ref = s;
            out.add_tangential(ft, s, c.kt);
        }
        out
    }

    #[inline(always)]
    fn lever_arm(&self, radius: f64, overlap: f64) -> f64 {
        radius - 0.5 * overlap
    }
}
