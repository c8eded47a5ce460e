//! Level-set walls. Every wall is a signed distance phi(x) (m), positive inside the region the
//! particles may occupy, with unit normal grad phi pointing into that region. A particle of
//! radius r touches a wall when phi < r, with overlap r - phi and contact normal -grad phi.

mod ellipse;

pub use ellipse::EllipseCylinderY;

use crate::vec3::*;
use serde::{Deserialize, Serialize};

/// One wall surface. Composite scene walls (a box container, the jet bed) expand into several
/// of these so that a particle in a corner gets one contact per face.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum WallShape {
    /// Infinite plane through `point` with unit `normal` pointing into the particle region.
    Plane {
        /// A point on the plane, m.
        point: Vec3,
        /// Unit normal into the particle region.
        normal: Vec3,
    },
    /// Inside of an infinite circular cylinder.
    Cylinder {
        /// A point on the axis, m.
        center: Vec3,
        /// Unit axis direction.
        axis: Vec3,
        /// Radius, m.
        radius: f64,
    },
    /// Inside of an elliptic cylinder whose axis is parallel to y (the jet bed's wall).
    EllipseY(EllipseCylinderY),
    /// Outside of an axis-aligned box (an obstacle such as a jet duct).
    BoxObstacle {
        /// Lower corner, m.
        lo: Vec3,
        /// Upper corner, m.
        hi: Vec3,
    },
}

/// A named wall surface.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Wall {
    /// Name used in the CSV columns of wall forces (e.g. `floor`, `box.ymin`, `bed.ellipse`).
    pub name: String,
    /// The level set.
    pub shape: WallShape,
}

impl Wall {
    /// Signed distance phi (m) and unit normal into the particle region at `x`.
    ///
    /// Far from the wall (beyond `near`, m) the returned phi may be a lower bound of the true
    /// distance (the ellipse uses a cheap bound there); within `near` it is exact.
    #[inline]
    pub fn level_set(&self, x: Vec3, near: f64) -> (f64, Vec3) {
        match &self.shape {
            WallShape::Plane { point, normal } => (dot(sub(x, *point), *normal), *normal),
            WallShape::Cylinder {
                center,
                axis,
                radius,
            } => {
                let d = sub(x, *center);
                let radial = add_scaled(d, *axis, -dot(d, *axis));
                let r = norm(radial);
                let inward = if r > 0.0 {
                    scale(radial, -1.0 / r)
                } else {
                    perpendicular(*axis)
                };
                (radius - r, inward)
            }
            WallShape::EllipseY(e) => e.level_set(x, near),
            WallShape::BoxObstacle { lo, hi } => box_exterior_distance(x, *lo, *hi),
        }
    }

    /// Checks the wall's parameters, naming the scene field on error.
    pub fn validate(&self, field: &str) -> crate::Result<()> {
        use crate::DemError;
        let unit = |v: Vec3, f: &str| -> crate::Result<()> {
            if !is_finite(v) || (norm(v) - 1.0).abs() > 1e-9 {
                return Err(DemError::field(
                    format!("{field}.{f}"),
                    format!("{v:?}"),
                    "a finite non-zero vector (normalised when read)",
                ));
            }
            Ok(())
        };
        match &self.shape {
            WallShape::Plane { normal, .. } => unit(*normal, "normal"),
            WallShape::Cylinder { axis, radius, .. } => {
                unit(*axis, "axis")?;
                if !(*radius > 0.0 && radius.is_finite()) {
                    return Err(DemError::field(format!("{field}.radius"), radius, "> 0 m"));
                }
                Ok(())
            }
            WallShape::EllipseY(e) => {
                if !(e.a > 0.0 && e.b > 0.0 && e.a.is_finite() && e.b.is_finite()) {
                    return Err(DemError::field(
                        format!("{field}.width/max_depth"),
                        format!("{} / {}", 2.0 * e.a, e.b),
                        "both > 0 m",
                    ));
                }
                Ok(())
            }
            WallShape::BoxObstacle { lo, hi } => crate::scene::ordered_corners(field, *lo, *hi),
        }
    }
}

/// Some unit vector perpendicular to unit vector `a`.
fn perpendicular(a: Vec3) -> Vec3 {
    let t = if a[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    normalized(cross(a, t)).unwrap_or([0.0, 0.0, 1.0])
}

/// Signed distance to the outside of the box [lo, hi] (positive outside) and its gradient.
fn box_exterior_distance(x: Vec3, lo: Vec3, hi: Vec3) -> (f64, Vec3) {
    let mut q = [0.0; 3];
    let mut sign = [0.0; 3];
    for k in 0..3 {
        let c = 0.5 * (lo[k] + hi[k]);
        let h = 0.5 * (hi[k] - lo[k]);
        let d = x[k] - c;
        sign[k] = if d >= 0.0 { 1.0 } else { -1.0 };
        q[k] = d.abs() - h;
    }
    let outside = [q[0].max(0.0), q[1].max(0.0), q[2].max(0.0)];
    let out_len = norm(outside);
    if out_len > 0.0 {
        let g = [
            sign[0] * outside[0] / out_len,
            sign[1] * outside[1] / out_len,
            sign[2] * outside[2] / out_len,
        ];
        (out_len, g)
    } else {
        // Inside the box: distance to the nearest face, negative.
        let k = if q[0] >= q[1] && q[0] >= q[2] {
            0
        } else if q[1] >= q[2] {
            1
        } else {
            2
        };
        let mut g = [0.0; 3];
        g[k] = sign[k];
        (q[k], g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_obstacle_distance_matches_geometry() {
        let w = Wall {
            name: "b".into(),
            shape: WallShape::BoxObstacle {
                lo: [0.0, 0.0, 0.0],
                hi: [1.0, 2.0, 3.0],
            },
        };
        let (phi, g) = w.level_set([1.5, 1.0, 1.0], 1.0);
        assert!(approx::abs_diff_eq!(phi, 0.5, epsilon = 1e-15) && g == [1.0, 0.0, 0.0]);
        let (phi, _) = w.level_set([2.0, 3.0, 1.0], 1.0);
        assert!(approx::abs_diff_eq!(phi, 2f64.sqrt(), epsilon = 1e-15));
        let (phi, g) = w.level_set([0.5, 1.9, 1.5], 1.0);
        assert!((phi + 0.1).abs() < 1e-12 && g == [0.0, 1.0, 0.0]);
    }

    #[test]
    fn cylinder_distance_is_radius_minus_axis_distance() {
        let w = Wall {
            name: "c".into(),
            shape: WallShape::Cylinder {
                center: [0.0; 3],
                axis: [0.0, 0.0, 1.0],
                radius: 2.0,
            },
        };
        let (phi, g) = w.level_set([1.5, 0.0, 7.0], 1.0);
        assert!(approx::abs_diff_eq!(phi, 0.5, epsilon = 1e-15));
        assert!((g[0] + 1.0).abs() < 1e-15);
    }
}
