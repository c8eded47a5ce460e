//! Embedded boundaries on the Cartesian coupling grid: level sets and the cut-cell moments
//! (cell volume fractions, face area fractions, wall area, normal and distance) computed from them.
//!
//! Level sets are positive in the fluid. The moments follow the approach of AMReX's EB2
//! (read as reference, not copied): the level set is sampled at the grid nodes, each cell face is
//! clipped by the zero contour of the linear interpolant along its edges (a polygon, so the face
//! area fraction and its centroid are exact for a planar wall), the wall inside a cut cell is taken
//! as the plane patch whose area vector closes the cell's faces (divergence theorem:
//! `A_eb n_eb = sum_a (A_lo,a - A_hi,a) e_a`, `n_eb` pointing out of the fluid), through the mean of
//! the edge crossings, and the fluid volume and its centroid follow from the divergence theorem over
//! the cut cell's faces plus that wall patch. A planar wall is represented exactly; a curved one to
//! second order in dx.
//!
//! Conventions: cells `idx = i + nx (j + ny k)`; x-faces `i + (nx+1) (j + ny k)` with `i` in
//! `0..=nx` (face `i` is the low face of cell `i`), y-faces `i + nx (j + (ny+1) k)`, z-faces
//! `i + nx (j + ny k)` with `k` in `0..=nz`.

use crate::error::{out_of_range, Result};
use rayon::prelude::*;

/// A level set: a function of position that is positive in the fluid, negative in the walls,
/// and zero on the wall surface. Distances are in m (the shapes below are exact signed distances
/// inside and close to them outside; only the zero contour and the sign matter to the moments).
#[derive(Debug, Clone, PartialEq)]
pub enum LevelSet {
    /// Elliptic cylinder along y: fluid where `((x - cx)/a)^2 + ((z - cz)/b)^2 < 1`
    /// (centre `cx`, `cz` in m, semi-axes `a` along x and `b` along z in m). The jet bed is this
    /// with `cx = Lx/2`, `cz = 0` (front plane), `a = W/2`, `b = D_mx`, clipped by the domain.
    EllipticCylinderY {
        /// Centre x (m).
        cx: f64,
        /// Centre z (m).
        cz: f64,
        /// Semi-axis along x (m).
        a: f64,
        /// Semi-axis along z (m).
        b: f64,
    },
    /// Axis-aligned box, fluid inside (corners in m).
    Box {
        /// Lower corner (m).
        lo: [f64; 3],
        /// Upper corner (m).
        hi: [f64; 3],
    },
    /// Half-space: fluid where `(x - point) . normal > 0` (point in m, normal any length).
    HalfSpace {
        /// A point on the plane (m).
        point: [f64; 3],
        /// Normal pointing into the fluid (any non-zero length).
        normal: [f64; 3],
    },
    /// Fluid where any member is fluid (max of the members).
    Union(Vec<LevelSet>),
    /// Fluid where every member is fluid (min of the members).
    Intersection(Vec<LevelSet>),
    /// Everything is fluid (value +1 m).
    All,
}

impl LevelSet {
    /// Value at `x` (m): > 0 in the fluid.
    pub fn value(&self, x: [f64; 3]) -> f64 {
        match self {
            LevelSet::EllipticCylinderY { cx, cz, a, b } => {
                let q = ((x[0] - cx) / a).powi(2) + ((x[2] - cz) / b).powi(2);
                a.min(*b) * (1.0 - q.sqrt())
            }
            LevelSet::Box { lo, hi } => {
                let mut m = f64::INFINITY;
                for d in 0..3 {
                    m = m.min(x[d] - lo[d]).min(hi[d] - x[d]);
                }
                m
            }
            LevelSet::HalfSpace { point, normal } => {
                let nn = (normal[0].powi(2) + normal[1].powi(2) + normal[2].powi(2)).sqrt();
                ((x[0] - point[0]) * normal[0]
                    + (x[1] - point[1]) * normal[1]
                    + (x[2] - point[2]) * normal[2])
                    / nn
            }
            LevelSet::Union(v) => v
                .iter()
                .map(|l| l.value(x))
                .fold(f64::NEG_INFINITY, f64::max),
            LevelSet::Intersection(v) => v.iter().map(|l| l.value(x)).fold(f64::INFINITY, f64::min),
            LevelSet::All => 1.0,
        }
    }
}

/// Wall data of one cut cell (a cell with 0 < volume fraction and a wall patch inside).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CutCell {
    /// Linear cell index.
    pub cell: usize,
    /// Wall patch area inside the cell (m^2).
    pub wall_area: f64,
    /// Unit wall normal pointing into the fluid.
    pub normal: [f64; 3],
    /// Fluid centroid relative to the cell centre (m).
    pub centroid: [f64; 3],
    /// A point on the wall patch relative to the cell centre (m): the mean of the edge crossings.
    pub wall_point: [f64; 3],
    /// Distance from the fluid centroid to the wall plane (m), floored at 1e-3 dx.
    pub wall_distance: f64,
}

/// Cut-cell moments of a level set on a grid.
#[derive(Debug, Clone)]
pub struct Geometry {
    /// Lower corner of the grid (m).
    pub origin: [f64; 3],
    /// Cell edge (m).
    pub dx: f64,
    /// Cells along x, y, z.
    pub counts: [usize; 3],
    /// Fluid volume fraction per cell (dimensionless, 0 covered, 1 full).
    pub kappa: Vec<f64>,
    /// Face area fractions (dimensionless) per axis, indexed as in the module doc. A face is
    /// closed (0) whenever a cell on either side is covered.
    pub aperture: [Vec<f64>; 3],
    /// Cells with a wall patch, in increasing cell order.
    pub cut: Vec<CutCell>,
    /// For each cell, its position in `cut`, or `u32::MAX`.
    pub cut_slot: Vec<u32>,
}

/// Volume fractions below this are treated as covered (their faces closed): such slivers carry
/// no measurable fluid volume and would only add isolated unknowns.
pub const KAPPA_MIN: f64 = 1e-9;

/// Area fraction and centroid (in face coordinates scaled to [-1/2, 1/2]^2) of a unit square face
/// clipped to `phi >= 0`, with `phi` given at the corners in counter-clockwise order
/// `(-,-), (+,-), (+,+), (-,+)`.
fn clip_face(phi: [f64; 4]) -> (f64, [f64; 2]) {
    const C: [[f64; 2]; 4] = [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]];
    if phi.iter().all(|&p| p >= 0.0) {
        return (1.0, [0.0, 0.0]);
    }
    if phi.iter().all(|&p| p < 0.0) {
        return (0.0, [0.0, 0.0]);
    }
    let mut poly: Vec<[f64; 2]> = Vec::with_capacity(8);
    for e in 0..4 {
        let (a, b) = (e, (e + 1) % 4);
        if phi[a] >= 0.0 {
            poly.push(C[a]);
        }
        if (phi[a] >= 0.0) != (phi[b] >= 0.0) {
            let t = phi[a] / (phi[a] - phi[b]);
            poly.push([
                C[a][0] + t * (C[b][0] - C[a][0]),
                C[a][1] + t * (C[b][1] - C[a][1]),
            ]);
        }
    }
    let (mut area2, mut cx, mut cy) = (0.0, 0.0, 0.0);
    for v in 0..poly.len() {
        let p = poly[v];
        let q = poly[(v + 1) % poly.len()];
        let cr = p[0] * q[1] - q[0] * p[1];
        area2 += cr;
        cx += (p[0] + q[0]) * cr;
        cy += (p[1] + q[1]) * cr;
    }
    let area = 0.5 * area2;
    if area <= 0.0 {
        return (0.0, [0.0, 0.0]);
    }
    (area.min(1.0), [cx / (3.0 * area2), cy / (3.0 * area2)])
}

impl Geometry {
    /// Computes the moments of `ls` on the grid `origin`, `dx`, `counts`.
    ///
    /// # Errors
    /// [`crate::FluidError::OutOfRange`] for `dx <= 0` or a zero count, or if no cell holds fluid.
    pub fn new(ls: &LevelSet, origin: [f64; 3], dx: f64, counts: [usize; 3]) -> Result<Self> {
        if !(dx.is_finite() && dx > 0.0) {
            return Err(out_of_range("grid dx (m)", dx, "finite and > 0"));
        }
        for (a, &c) in counts.iter().enumerate() {
            if c == 0 {
                return Err(out_of_range(
                    format!("grid cells along axis {a}"),
                    0.0,
                    ">= 1",
                ));
            }
        }
        let [nx, ny, nz] = counts;
        let nodes = node_values(ls, origin, dx, counts);
        let aperture = face_apertures(&nodes, counts);
        let n = nx * ny * nz;
        // Cell moments.
        let cells: Vec<(f64, Option<CutCell>)> = (0..n)
            .into_par_iter()
            .map(|c| cell_moments(c, &nodes, &aperture, counts, dx))
            .collect();
        let mut kappa: Vec<f64> = cells.iter().map(|c| c.0).collect();
        let mut aperture = aperture;
        // Close faces next to covered cells; cells left with no open face become covered.
        loop {
            close_faces(&kappa, &mut aperture, counts);
            let mut changed = false;
            for c in 0..n {
                if kappa[c] > 0.0 && open_faces(&aperture, counts, c) == 0.0 {
                    kappa[c] = 0.0;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        if kappa.iter().all(|&k| k == 0.0) {
            return Err(out_of_range(
                "fluid volume of the geometry (m^3)",
                0.0,
                "> 0 (the level set covers every cell)",
            ));
        }
        // Wall patches from the final apertures: closing a face next to a covered cell (e.g. a
        // duct wall lying on a grid plane) turns it into wall, so the closure vector is recomputed
        // for every active cell. Cells the level set cut keep their crossing point; whole cells
        // with closed faces take the mean centre of those faces.
        let (cut, cut_slot) = wall_patches(cells, &kappa, &aperture, counts, dx);
        Ok(Self {
            origin,
            dx,
            counts,
            kappa,
            aperture,
            cut,
            cut_slot,
        })
    }

    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        self.kappa.len()
    }

    /// Total fluid volume (m^3).
    pub fn fluid_volume(&self) -> f64 {
        self.kappa.iter().sum::<f64>() * self.dx.powi(3)
    }

    /// Open area of the domain side `y = origin y` (m^2): the bed cross-section at the inlet.
    pub fn bottom_area(&self) -> f64 {
        let [nx, _, nz] = self.counts;
        let mut s = 0.0;
        for k in 0..nz {
            for i in 0..nx {
                s += self.aperture[1][face_index(self.counts, 1, i, 0, k)];
            }
        }
        s * self.dx * self.dx
    }

    /// Index of the face of `axis` with the face-grid indices `(i, j, k)`.
    #[inline]
    pub fn face(&self, axis: usize, i: usize, j: usize, k: usize) -> usize {
        face_index(self.counts, axis, i, j, k)
    }
}

/// The level set at the grid's nodes (`(nx + 1) (ny + 1) (nz + 1)` values, x fastest).
fn node_values(ls: &LevelSet, origin: [f64; 3], dx: f64, counts: [usize; 3]) -> Vec<f64> {
    let [nx, ny, nz] = counts;
    let (px, py) = (nx + 1, ny + 1);
    (0..px * py * (nz + 1))
        .into_par_iter()
        .map(|m| {
            let (i, j, k) = (m % px, (m / px) % py, m / (px * py));
            ls.value([
                origin[0] + i as f64 * dx,
                origin[1] + j as f64 * dx,
                origin[2] + k as f64 * dx,
            ])
        })
        .collect()
}

/// The face apertures per axis from the nodes' level set (face-indexed as [`face_index`]).
fn face_apertures(nodes: &[f64], counts: [usize; 3]) -> [Vec<f64>; 3] {
    let [nx, ny, nz] = counts;
    let (px, py) = (nx + 1, ny + 1);
    let node = |i: usize, j: usize, k: usize| nodes[i + px * (j + py * k)];
    let ax: Vec<f64> = (0..px * ny * nz)
        .into_par_iter()
        .map(|m| {
            let (i, j, k) = (m % px, (m / px) % ny, m / (px * ny));
            // face coordinates (y, z)
            clip_face([
                node(i, j, k),
                node(i, j + 1, k),
                node(i, j + 1, k + 1),
                node(i, j, k + 1),
            ])
            .0
        })
        .collect();
    let ay: Vec<f64> = (0..nx * py * nz)
        .into_par_iter()
        .map(|m| {
            let (i, j, k) = (m % nx, (m / nx) % py, m / (nx * py));
            // face coordinates (x, z)
            clip_face([
                node(i, j, k),
                node(i + 1, j, k),
                node(i + 1, j, k + 1),
                node(i, j, k + 1),
            ])
            .0
        })
        .collect();
    let az: Vec<f64> = (0..nx * ny * (nz + 1))
        .into_par_iter()
        .map(|m| {
            let (i, j, k) = (m % nx, (m / nx) % ny, m / (nx * ny));
            // face coordinates (x, y)
            clip_face([
                node(i, j, k),
                node(i + 1, j, k),
                node(i + 1, j + 1, k),
                node(i, j + 1, k),
            ])
            .0
        })
        .collect();
    [ax, ay, az]
}

/// Volume fraction and, for a cell the level set cuts, its wall patch (cell-centred
/// coordinates), of cell `c` from the nodes' level set and the face apertures; `h` = dx (m).
fn cell_moments(
    c: usize,
    nodes: &[f64],
    aperture: &[Vec<f64>; 3],
    counts: [usize; 3],
    h: f64,
) -> (f64, Option<CutCell>) {
    let [nx, ny, _] = counts;
    let (px, py) = (nx + 1, ny + 1);
    let node = |i: usize, j: usize, k: usize| nodes[i + px * (j + py * k)];
    let [ax, ay, az] = aperture;
    let (i, j, k) = (c % nx, (c / nx) % ny, c / (nx * ny));
    let mut phi = [[[0.0; 2]; 2]; 2];
    let mut any_in = false;
    let mut all_in = true;
    for (di, pi) in phi.iter_mut().enumerate() {
        for (dj, pj) in pi.iter_mut().enumerate() {
            for (dk, v) in pj.iter_mut().enumerate() {
                *v = node(i + di, j + dj, k + dk);
                any_in |= *v >= 0.0;
                all_in &= *v >= 0.0;
            }
        }
    }
    if all_in {
        return (1.0, None);
    }
    if !any_in {
        return (0.0, None);
    }
    let a_lo = [
        ax[i + px * (j + ny * k)],
        ay[i + nx * (j + py * k)],
        az[i + nx * (j + ny * k)],
    ];
    let a_hi = [
        ax[i + 1 + px * (j + ny * k)],
        ay[i + nx * (j + 1 + py * k)],
        az[i + nx * (j + ny * (k + 1))],
    ];
    // Edge crossings (cell-centred coordinates).
    let mut pw = [0.0; 3];
    let mut nc: f64 = 0.0;
    let corner = |d: [usize; 3]| {
        [
            (d[0] as f64 - 0.5) * h,
            (d[1] as f64 - 0.5) * h,
            (d[2] as f64 - 0.5) * h,
        ]
    };
    for axis in 0..3 {
        for u in 0..2 {
            for v in 0..2 {
                let mut d0 = [0usize; 3];
                let (b1, b2) = ((axis + 1) % 3, (axis + 2) % 3);
                d0[b1] = u;
                d0[b2] = v;
                let mut d1 = d0;
                d1[axis] = 1;
                let f0 = phi[d0[0]][d0[1]][d0[2]];
                let f1 = phi[d1[0]][d1[1]][d1[2]];
                if (f0 >= 0.0) != (f1 >= 0.0) {
                    let t = f0 / (f0 - f1);
                    let x0 = corner(d0);
                    let x1 = corner(d1);
                    for a in 0..3 {
                        pw[a] += x0[a] + t * (x1[a] - x0[a]);
                    }
                    nc += 1.0;
                }
            }
        }
    }
    for v in pw.iter_mut() {
        *v /= nc.max(1.0);
    }
    let h2 = h * h;
    let b = [
        (a_lo[0] - a_hi[0]) * h2,
        (a_lo[1] - a_hi[1]) * h2,
        (a_lo[2] - a_hi[2]) * h2,
    ];
    let sum_faces: f64 = (a_lo.iter().sum::<f64>() + a_hi.iter().sum::<f64>()) * h2;
    let vol = (0.5 * h * sum_faces + pw[0] * b[0] + pw[1] * b[1] + pw[2] * b[2]) / 3.0;
    let kappa = (vol / (h2 * h)).clamp(0.0, 1.0);
    if kappa < KAPPA_MIN {
        return (0.0, None);
    }
    let vol = kappa * h2 * h;
    let bn = (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]).sqrt();
    let mut centroid = [0.0; 3];
    for a in 0..3 {
        centroid[a] = ((a_hi[a] - a_lo[a]) * h2 * (0.25 * h2 - pw[a] * pw[a]) / (2.0 * vol))
            .clamp(-0.5 * h, 0.5 * h);
    }
    if bn <= 1e-14 * h2 {
        return (kappa, None);
    }
    let normal = [-b[0] / bn, -b[1] / bn, -b[2] / bn];
    let d = (centroid[0] - pw[0]) * normal[0]
        + (centroid[1] - pw[1]) * normal[1]
        + (centroid[2] - pw[2]) * normal[2];
    (
        kappa,
        Some(CutCell {
            cell: c,
            wall_area: bn,
            normal,
            centroid,
            wall_point: pw,
            wall_distance: d.max(1e-3 * h),
        }),
    )
}

/// The wall patches of the fluid cells from the final apertures (see [`Geometry::new`]):
/// the cut cells and each cell's slot among them (u32::MAX for none); `h` = dx (m).
fn wall_patches(
    cells: Vec<(f64, Option<CutCell>)>,
    kappa: &[f64],
    aperture: &[Vec<f64>; 3],
    counts: [usize; 3],
    h: f64,
) -> (Vec<CutCell>, Vec<u32>) {
    let [nx, ny, nz] = counts;
    let n = nx * ny * nz;
    let mut cut = Vec::new();
    let mut cut_slot = vec![u32::MAX; n];
    let h2 = h * h;
    for (c, (_, cc)) in cells.into_iter().enumerate() {
        if kappa[c] == 0.0 {
            continue;
        }
        let (i, j, k) = (c % nx, (c / nx) % ny, c / (nx * ny));
        let lo = [
            aperture[0][face_index(counts, 0, i, j, k)],
            aperture[1][face_index(counts, 1, i, j, k)],
            aperture[2][face_index(counts, 2, i, j, k)],
        ];
        let hi = [
            aperture[0][face_index(counts, 0, i + 1, j, k)],
            aperture[1][face_index(counts, 1, i, j + 1, k)],
            aperture[2][face_index(counts, 2, i, j, k + 1)],
        ];
        // Domain-boundary faces keep their level-set aperture (their open part is inflow,
        // outlet or wall by the boundary conditions), so the closure is the same formula.
        let b = [
            (lo[0] - hi[0]) * h2,
            (lo[1] - hi[1]) * h2,
            (lo[2] - hi[2]) * h2,
        ];
        let bn = (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]).sqrt();
        if bn <= 1e-12 * h2 {
            continue;
        }
        let normal = [-b[0] / bn, -b[1] / bn, -b[2] / bn];
        let (centroid, wall_point) = match cc {
            Some(cc) => (cc.centroid, cc.wall_point),
            None => {
                let mut p = [0.0; 3];
                let mut m = 0.0;
                for a in 0..3 {
                    if lo[a] == 0.0 {
                        p[a] -= 0.5 * h;
                        m += 1.0;
                    }
                    if hi[a] == 0.0 {
                        p[a] += 0.5 * h;
                        m += 1.0;
                    }
                }
                if m == 0.0 {
                    continue;
                }
                ([0.0; 3], p)
            }
        };
        let d = (centroid[0] - wall_point[0]) * normal[0]
            + (centroid[1] - wall_point[1]) * normal[1]
            + (centroid[2] - wall_point[2]) * normal[2];
        cut_slot[c] = cut.len() as u32;
        cut.push(CutCell {
            cell: c,
            wall_area: bn,
            normal,
            centroid,
            wall_point,
            wall_distance: d.max(1e-3 * h),
        });
    }
    (cut, cut_slot)
}

/// Face index for `axis` in a grid of `counts` cells (see the module doc).
#[inline]
pub fn face_index(counts: [usize; 3], axis: usize, i: usize, j: usize, k: usize) -> usize {
    let [nx, ny, _] = counts;
    match axis {
        0 => i + (nx + 1) * (j + ny * k),
        1 => i + nx * (j + (ny + 1) * k),
        _ => i + nx * (j + ny * k),
    }
}

fn close_faces(kappa: &[f64], ap: &mut [Vec<f64>; 3], counts: [usize; 3]) {
    let [nx, ny, nz] = counts;
    let cell = |i: usize, j: usize, k: usize| i + nx * (j + ny * k);
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..=nx {
                let lo = i > 0 && kappa[cell(i - 1, j, k)] == 0.0;
                let hi = i < nx && kappa[cell(i, j, k)] == 0.0;
                if lo || hi {
                    ap[0][face_index(counts, 0, i, j, k)] = 0.0;
                }
            }
        }
    }
    for k in 0..nz {
        for j in 0..=ny {
            for i in 0..nx {
                let lo = j > 0 && kappa[cell(i, j - 1, k)] == 0.0;
                let hi = j < ny && kappa[cell(i, j, k)] == 0.0;
                if lo || hi {
                    ap[1][face_index(counts, 1, i, j, k)] = 0.0;
                }
            }
        }
    }
    for k in 0..=nz {
        for j in 0..ny {
            for i in 0..nx {
                let lo = k > 0 && kappa[cell(i, j, k - 1)] == 0.0;
                let hi = k < nz && kappa[cell(i, j, k)] == 0.0;
                if lo || hi {
                    ap[2][face_index(counts, 2, i, j, k)] = 0.0;
                }
            }
        }
    }
}

fn open_faces(ap: &[Vec<f64>; 3], counts: [usize; 3], c: usize) -> f64 {
    let [nx, ny, _] = counts;
    let (i, j, k) = (c % nx, (c / nx) % ny, c / (nx * ny));
    ap[0][face_index(counts, 0, i, j, k)]
        + ap[0][face_index(counts, 0, i + 1, j, k)]
        + ap[1][face_index(counts, 1, i, j, k)]
        + ap[1][face_index(counts, 1, i, j + 1, k)]
        + ap[2][face_index(counts, 2, i, j, k)]
        + ap[2][face_index(counts, 2, i, j, k + 1)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planar_wall_is_exact() {
        // Half-space with an oblique normal: fluid volume equals the exact volume of the box
        // below the plane (to rounding), and the wall normal equals the plane normal.
        let n = [0.3, 1.0, 0.2];
        let ls = LevelSet::HalfSpace {
            point: [0.0, 0.55, 0.0],
            normal: [-n[0], -n[1], -n[2]],
        };
        let g = Geometry::new(&ls, [0.0; 3], 0.1, [10, 10, 10]).unwrap();
        // exact volume of {x in [0,1]^3 : n.(x - p) < 0}, by fine sampling of the linear function
        // in y (exact per column since the plane is a graph over x, z)
        let mut exact = 0.0;
        let m = 400;
        for a in 0..m {
            for b in 0..m {
                let x = (a as f64 + 0.5) / m as f64;
                let z = (b as f64 + 0.5) / m as f64;
                let y = 0.55 - (n[0] * x + n[2] * z) / n[1];
                exact += y.clamp(0.0, 1.0) / (m * m) as f64;
            }
        }
        let rel = (g.fluid_volume() - exact).abs() / exact;
        assert!(
            rel < 1e-5,
            "volume {} vs {exact} (rel {rel})",
            g.fluid_volume()
        );
        let nn = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        for c in &g.cut {
            for a in 0..3 {
                assert!((c.normal[a] + n[a] / nn).abs() < 1e-9 || g.kappa[c.cell] < 1e-6);
            }
        }
    }

    #[test]
    fn ellipse_area_converges() {
        // Cross-section of the elliptic cylinder: second order in dx.
        let (a, b) = (0.3, 0.2);
        let ls = LevelSet::EllipticCylinderY {
            cx: 0.4,
            cz: 0.0,
            a,
            b,
        };
        let exact = std::f64::consts::PI * a * b / 2.0;
        let mut errs = vec![];
        for &nc in &[20usize, 40, 80] {
            let dx = 0.8 / nc as f64;
            let g = Geometry::new(&ls, [0.0; 3], dx, [nc, 1, nc / 2]).unwrap();
            let area = g.fluid_volume() / dx;
            errs.push((area - exact).abs() / exact);
            assert!((g.bottom_area() - exact).abs() / exact < 0.02);
        }
        assert!(errs[2] < 1e-3, "{errs:?}");
        assert!(errs[0] / errs[2] > 8.0, "not second order: {errs:?}");
    }
}
