//! Signed distance to an elliptic cylinder with axis parallel to y: the jet bed's curved wall.

use crate::vec3::*;
use serde::{Deserialize, Serialize};

/// Inside of the elliptic cylinder (x - cx)^2 / a^2 + (z - cz)^2 / b^2 <= 1, any y.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EllipseCylinderY {
    /// Centre x, m.
    pub cx: f64,
    /// Centre z, m.
    pub cz: f64,
    /// Semi-axis along x, m (W/2 for the jet bed).
    pub a: f64,
    /// Semi-axis along z, m (D_mx for the jet bed).
    pub b: f64,
}

impl EllipseCylinderY {
    /// Signed distance (positive inside) and inward unit normal at `x`.
    ///
    /// If the point is farther than `near` from the wall, returns the lower bound
    /// (1 - rho) min(a, b) with rho = sqrt(u^2/a^2 + v^2/b^2): the distance between the confocal-free
    /// homothetic ellipse through the point and the wall is at least that. Otherwise the exact
    /// closest point is found by Newton iteration on the ellipse angle.
    pub fn level_set(&self, x: Vec3, near: f64) -> (f64, Vec3) {
        let u = x[0] - self.cx;
        let v = x[2] - self.cz;
        let (a, b) = (self.a, self.b);
        let rho = ((u / a).powi(2) + (v / b).powi(2)).sqrt();
        let bound = (1.0 - rho) * a.min(b);
        if bound > near {
            let g = normalized([-u / (a * a), 0.0, -v / (b * b)]).unwrap_or([1.0, 0.0, 0.0]);
            return (bound, g);
        }
        // Work in the first quadrant, restore signs at the end.
        let (su, sv) = (u.signum(), v.signum());
        let (p, q) = (u.abs(), v.abs());
        let mut t = (a * q).atan2(b * p);
        for _ in 0..40 {
            let (s, c) = t.sin_cos();
            // f(t) = d/dt of half the squared distance from (p, q) to (a cos t, b sin t)
            let f = (a * a - b * b) * s * c - p * a * s + q * b * c;
            let df = (a * a - b * b) * (c * c - s * s) - p * a * c - q * b * s;
            if df == 0.0 {
                break;
            }
            let step = f / df;
            t = (t - step).clamp(0.0, std::f64::consts::FRAC_PI_2);
            if step.abs() < 1e-15 {
                break;
            }
        }
        let (s, c) = t.sin_cos();
        let (ex, ez) = (a * c, b * s);
        let dist = ((p - ex).powi(2) + (q - ez).powi(2)).sqrt();
        let inside = rho <= 1.0;
        let phi = if inside { dist } else { -dist };
        // Inward normal at the closest point (outward is (cos t / a, sin t / b)).
        let nrm = normalized([-c / a, 0.0, -s / b]).unwrap_or([-1.0, 0.0, 0.0]);
        let g = [
            nrm[0] * if su < 0.0 { -1.0 } else { 1.0 },
            0.0,
            nrm[2] * if sv < 0.0 { -1.0 } else { 1.0 },
        ];
        (phi, g)
    }

    /// Area of the half ellipse z >= cz, m^2.
    pub fn half_area(&self) -> f64 {
        0.5 * std::f64::consts::PI * self.a * self.b
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute-force oracle: minimum distance over a fine sampling of the ellipse.
    fn brute(e: &EllipseCylinderY, u: f64, v: f64) -> f64 {
        let n = 200_000;
        (0..n)
            .map(|k| {
                let t = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
                ((u - e.a * t.cos()).powi(2) + (v - e.b * t.sin()).powi(2)).sqrt()
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn exact_distance_near_wall_matches_brute_force() {
        let e = EllipseCylinderY {
            cx: 0.0,
            cz: 0.0,
            a: 0.1429,
            b: 0.15169,
        };
        for &(u, v) in &[
            (0.14, 0.01),
            (0.1, 0.1),
            (-0.05, 0.14),
            (0.0, 0.15),
            (0.143, 0.0),
            (0.12, 0.09),
        ] {
            let (phi, g) = e.level_set([u, 0.3, v], 1.0);
            let d = brute(&e, u, v);
            // brute force resolves the curve to ~ 2 pi a / 2e5 ~ 5e-6 m spacing: error ~ 1e-11 m
            assert!(
                approx::abs_diff_eq!(phi.abs(), d, epsilon = 1e-9),
                "u={u} v={v} phi={phi} brute={d}"
            );
            assert!(approx::abs_diff_eq!(norm(g), 1.0, epsilon = 1e-12));
        }
    }

    #[test]
    fn far_bound_is_a_lower_bound() {
        let e = EllipseCylinderY {
            cx: 0.0,
            cz: 0.0,
            a: 0.1429,
            b: 0.15169,
        };
        for &(u, v) in &[(0.0, 0.0), (0.05, 0.02), (-0.02, 0.07)] {
            let (phi, _) = e.level_set([u, 0.0, v], 0.0);
            assert!(phi <= brute(&e, u, v) + 1e-12);
        }
    }
}
