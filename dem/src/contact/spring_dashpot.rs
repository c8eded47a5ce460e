//! The default law: linear spring-dashpot as in MFIX-Exa (docs/design.md, "Contacts").
//!
//! Normal: F_n,i = -(k_n delta + eta_n v_n) n, eta_n = 2 sqrt(m_eff k_n) |ln e| / sqrt(pi^2 + ln^2 e)
//! (Cundall & Strack 1979; the damping that gives restitution e for the linear oscillator).
//! Tangential: history s rotated onto the current tangent plane (magnitude kept), s += v_t dt,
//! F_t = -k_t s - eta_t v_t with k_t = 2/7 k_n and eta_t = 0.5 eta_n by default; if
//! |F_t| > mu |F_n| the force is scaled to mu |F_n| and s reset to the consistent value
//! s = -(F_t + eta_t v_t) / k_t. The normal force is not clamped: the damped linear oscillator's
//! restitution then equals e exactly for the continuous equations.

use super::{
    ContactForce, ContactGeometry, ContactLaw, LaneForce, LaneForce8, LaneGeometry, LaneGeometry8,
    PairCoefficients, SingleCoefficients, SingleLaneLaw,
};
use crate::lanes::*;
use crate::lanes8::*;
use crate::vec3::*;

/// Linear spring-dashpot with rotated tangential history (our default law).
#[derive(Clone, Copy, Debug, Default)]
pub struct SpringDashpot;

impl ContactLaw for SpringDashpot {
    #[inline(always)]
    fn force(
        &self,
        g: &ContactGeometry,
        c: &PairCoefficients,
        history: Option<&mut Vec3>,
    ) -> ContactForce {
        let n = g.normal;
        let eta_n = c.normal_damping * g.sqrt_effective_mass * c.kn.sqrt();
        let vn = dot(g.relative_velocity, n);
        let fn_mag = c.kn * g.overlap + eta_n * vn;
        let mut out = ContactForce::normal(n, fn_mag, c.kn, g.overlap);
        if let Some(s_ref) = history {
            let vt = add_scaled(g.relative_velocity, n, -vn);
            let eta_t = c.tangential_damping * eta_n;
            // Rotate the old displacement onto the current tangent plane, keeping its length.
            let mut s = *s_ref;
            let s_len2 = norm2(s);
            if s_len2 > 0.0 {
                let proj = add_scaled(s, n, -dot(s, n));
                let p_len2 = norm2(proj);
                s = if p_len2 > 0.0 {
                    scale(proj, (s_len2 / p_len2).sqrt())
                } else {
                    [0.0; 3]
                };
            }
            s = add_scaled(s, vt, g.dt);
            let mut ft = add_scaled(scale(s, -c.kt), vt, -eta_t);
            let f_max = c.friction * fn_mag.abs();
            let ft2 = norm2(ft);
            if ft2 > f_max * f_max {
                ft = scale(ft, f_max / ft2.sqrt());
                s = scale(add_scaled(ft, vt, eta_t), -1.0 / c.kt);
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
        let eta_n = F4::splat(c.normal_damping) * g.sqrt_effective_mass * F4::splat(c.kn.sqrt());
        let vn = dot3(g.relative_velocity, n);
        let fn_mag = F4::splat(c.kn) * g.overlap + eta_n * vn;
        let mut out = LaneForce::normal(n, fn_mag, c.kn, g.overlap);
        if let Some(s_ref) = history {
            let vt = add_scaled3(g.relative_velocity, n, -vn);
            let eta_t = F4::splat(c.tangential_damping) * eta_n;
            let s0 = *s_ref;
            let s_len2 = norm2_3(s0);
            let zero = F4::splat(0.0);
            let proj = add_scaled3(s0, n, -dot3(s0, n));
            let p_len2 = norm2_3(proj);
            let rotated = select3(
                p_len2.gt(zero),
                scale3(proj, (s_len2 / p_len2).sqrt()),
                ZERO3,
            );
            let mut s = select3(s_len2.gt(zero), rotated, s0);
            s = add_scaled3(s, vt, F4::splat(g.dt));
            let mut ft = add_scaled3(scale3(s, F4::splat(-c.kt)), vt, -eta_t);
            let f_max = F4::splat(c.friction) * fn_mag.abs();
            let ft2 = norm2_3(ft);
            let slide = ft2.gt(f_max * f_max);
            if any(slide) {
                let ft_s = scale3(ft, f_max / ft2.sqrt());
                let s_s = scale3(add_scaled3(ft_s, vt, eta_t), F4::splat(-1.0 / c.kt));
                ft = select3(slide, ft_s, ft);
                s = select3(slide, s_s, s);
            }
            *s_ref = s;
            out.add_tangential(ft, s, c.kt);
        }
        out
    }

    #[inline(always)]
    fn lever_arm(&self, radius: f64, _overlap: f64) -> f64 {
        radius
    }
}

impl SingleLaneLaw for SpringDashpot {
    /// The steps of [`ContactLaw::force`] in f32 lanes; branches become per-lane selections,
    /// and the Coulomb rescale (a root and a division) runs only when a lane of the group
    /// slides.
    #[inline(always)]
    fn force_lanes8(
        &self,
        g: &LaneGeometry8,
        c: &SingleCoefficients,
        history: Option<&mut V8>,
    ) -> LaneForce8 {
        let n = g.normal;
        let eta_n = F8::splat(c.normal_damping_root_kn) * g.sqrt_effective_mass;
        let vn = dot3_8(g.relative_velocity, n);
        let fn_mag = F8::splat(c.kn) * g.overlap + eta_n * vn;
        let mut out = LaneForce8::normal(n, fn_mag, c.half_kn, g.overlap);
        if let Some(s_ref) = history {
            let vt = add_scaled3_8(g.relative_velocity, n, -vn);
            let eta_t = F8::splat(c.tangential_damping) * eta_n;
            let s0 = *s_ref;
            let s_len2 = norm2_3_8(s0);
            let zero = F8::splat(0.0);
            let proj = add_scaled3_8(s0, n, -dot3_8(s0, n));
            let p_len2 = norm2_3_8(proj);
            // |s| / |proj| (1 where there is nothing to rotate: the selections below drop it)
            let has_p = p_len2.gt(zero);
            let ratio =
                select8(has_p, s_len2, F8::splat(1.0)) / select8(has_p, p_len2, F8::splat(1.0));
            let rotated = select3_8(has_p, scale3_8(proj, ratio.sqrt()), ZERO3_8);
            let mut s = select3_8(s_len2.gt(zero), rotated, s0);
            s = add_scaled3_8(s, vt, F8::splat(c.dt));
            let mut ft = add_scaled3_8(scale3_8(s, F8::splat(-c.kt)), vt, -eta_t);
            let f_max = F8::splat(c.friction) * fn_mag.abs();
            let ft2 = norm2_3_8(ft);
            let slide = ft2.gt(f_max * f_max);
            if any8(slide) {
                // ft2 > f_max^2 >= 0 in a sliding lane; elsewhere the divisor is 1, dropped
                let root = select8(slide, ft2, F8::splat(1.0)).sqrt();
                let ft_s = scale3_8(ft, f_max / root);
                let s_s = scale3_8(add_scaled3_8(ft_s, vt, eta_t), F8::splat(c.neg_inv_kt));
                ft = select3_8(slide, ft_s, ft);
                s = select3_8(slide, s_s, s);
            }
            *s_ref = s;
            out.add_tangential(ft, s, c.half_kt);
        }
        out
    }

    #[inline(always)]
    fn lever_arm8(&self, radius: F8, _overlap: F8) -> F8 {
        radius
    }
}
