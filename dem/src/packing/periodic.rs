//! A block of equal beads settled under gravity (-y) on a floor at y = 0, periodic in x and z,
//! with a frictionless linear spring-dashpot. The block is what the bed generator tiles: being
//! periodic, its copies join without seams.
//!
//! Two stages, both with a softened spring k_s (dt grows as 1 / sqrt(k_s)):
//! 1. settle: a fall from a jittered loose lattice to rest (strongly damped contacts, e = 0.1);
//! 2. unload: gravity ramped down from g to g k_s / k, then held, with a global viscous damping
//!    tuned to the block's slowest (acoustic) mode. For frictionless linear springs the static
//!    overlaps are m g / k times a number set by the geometry alone, so the block at rest under
//!    (k_s, g k_s / k) has the overlaps of the real spring k under the real g: switching to the
//!    real law afterwards starts in equilibrium, with no elastic rebound.

use crate::vec3::*;
use crate::Result;
use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

/// Restitution of the settling contacts (strongly dissipative: the pour comes to rest fast).
const SETTLE_RESTITUTION: f64 = 0.1;
/// Time step times sqrt(k_s / m): inside symplectic Euler's limit for ~12 damped contacts
/// (12 dashpots of e = 0.1 give eta dt / m ~ 1 < 2).
const DT_OMEGA: f64 = 0.1;
/// Largest net force on a bead at the end of the block's minimisation, in units of its weight.
/// Loose on purpose: the elastic energy of such an imbalance, (20 m g)^2 / 2k, is ~1e-6 of
/// m g d for the study's beads, so the real-law relaxation that follows starts at rest; what
/// the minimisation must remove is the softened spring's overlaps (forces ~1e4 m g).
const FIRE_TOLERANCE: f64 = 20.0;
/// Target overlap of the softened spring at the block's bottom, in diameters.
const SOFT_OVERLAP: f64 = 0.01;

/// The settled periodic block.
#[derive(Clone, Debug, PartialEq)]
pub struct PeriodicBlock {
    /// Period along x, m.
    pub lx: f64,
    /// Period along z, m.
    pub lz: f64,
    /// Bead radius, m.
    pub radius: f64,
    /// Bead centres, x in [0, lx), z in [0, lz), y above the floor y = 0, m.
    pub positions: Vec<Vec3>,
}

/// What the block is made of and how long each stage may take.
#[derive(Clone, Copy, Debug)]
pub struct BlockSpec {
    /// Period along x, m (at least 3 diameters).
    pub lx: f64,
    /// Period along z, m (at least 3 diameters).
    pub lz: f64,
    /// Height of the settled block, m (sets the bead count at ~0.64 packing).
    pub height: f64,
    /// Bead diameter, m.
    pub diameter: f64,
    /// Bead mass, kg.
    pub mass: f64,
    /// The real normal spring constant k, N/m.
    pub kn: f64,
    /// |g|, m/s^2.
    pub gravity: f64,
    /// Seed of the initial jitter.
    pub seed: u64,
}

/// Reports a stage's progress: (stage name, step, planned steps of the stage).
pub type StageReport<'a> = &'a (dyn Fn(&str, u64, u64) + Sync);

/// The working state of the settler (positions, velocities, cell list).
struct Settler {
    spec: BlockSpec,
    ks: f64,
    dt: f64,
    x: Vec<Vec3>,
    v: Vec<Vec3>,
    cells: Cells,
}

/// Cell list periodic in x and z (cells at least one diameter wide), open in y.
struct Cells {
    nx: usize,
    nz: usize,
    ny: usize,
    h: [f64; 3],
    start: Vec<u32>,
    order: Vec<u32>,
}

impl Cells {
    fn new(spec: &BlockSpec) -> Cells {
        let d = spec.diameter;
        let nx = (spec.lx / d).floor() as usize;
        let nz = (spec.lz / d).floor() as usize;
        Cells {
            nx,
            nz,
            ny: 1,
            h: [spec.lx / nx as f64, d, spec.lz / nz as f64],
            start: Vec::new(),
            order: Vec::new(),
        }
    }

    #[inline]
    fn coords(&self, p: Vec3) -> [usize; 3] {
        let c = |k: usize, n: usize| ((p[k] / self.h[k]).floor().max(0.0) as usize).min(n - 1);
        [c(0, self.nx), c(1, self.ny), c(2, self.nz)]
    }

    #[inline]
    fn index(&self, c: [usize; 3]) -> usize {
        (c[1] * self.nz + c[2]) * self.nx + c[0]
    }

    /// Counting sort of the beads by cell.
    fn build(&mut self, x: &[Vec3]) {
        let ymax = x.iter().map(|p| p[1]).fold(0.0, f64::max);
        self.ny = (ymax / self.h[1]).floor() as usize + 1;
        let n = self.nx * self.ny * self.nz;
        self.start.clear();
        self.start.resize(n + 1, 0);
        let cell: Vec<u32> = x
            .iter()
            .map(|&p| self.index(self.coords(p)) as u32)
            .collect();
        for &c in &cell {
            self.start[c as usize + 1] += 1;
        }
        for c in 0..n {
            self.start[c + 1] += self.start[c];
        }
        let mut fill = self.start.clone();
        self.order.clear();
        self.order.resize(x.len(), 0);
        for (i, &c) in cell.iter().enumerate() {
            self.order[fill[c as usize] as usize] = i as u32;
            fill[c as usize] += 1;
        }
    }
}

impl Settler {
    fn new(spec: BlockSpec) -> Result<Settler> {
        let d = spec.diameter;
        let layers = (spec.height / d).max(1.0);
        // Bottom contact force ~ m g layers / 3 (three contacts below each bead).
        let ks = (spec.mass * spec.gravity * layers / (3.0 * SOFT_OVERLAP * d)).min(spec.kn);
        let dt = DT_OMEGA * (spec.mass / ks).sqrt();
        let x = initial_lattice(&spec);
        let v = vec![[0.0; 3]; x.len()];
        Ok(Settler {
            cells: Cells::new(&spec),
            spec,
            ks,
            dt,
            x,
            v,
        })
    }

    /// One symplectic Euler step under gravity `g` (m/s^2, along -y) with global damping `c` (1/s).
    fn step(&mut self, g: f64, c: f64) {
        let force = self.forces(g, c, true);
        let (dt, m, lx, lz) = (self.dt, self.spec.mass, self.spec.lx, self.spec.lz);
        self.v
            .par_iter_mut()
            .zip(self.x.par_iter_mut())
            .zip(force.par_iter())
            .for_each(|((v, x), f)| {
                *v = add_scaled(*v, *f, dt / m);
                *x = add_scaled(*x, *v, dt);
                x[0] = x[0].rem_euclid(lx);
                x[2] = x[2].rem_euclid(lz);
            });
    }

    /// Net force on every bead (contacts, floor, gravity `g` along -y, global damping `c`),
    /// with the contact dashpots when `damped`, N.
    fn forces(&mut self, g: f64, c: f64, damped: bool) -> Vec<Vec3> {
        self.cells.build(&self.x);
        let (ks, m, r) = (self.ks, self.spec.mass, 0.5 * self.spec.diameter);
        let ln_e = SETTLE_RESTITUTION.ln();
        let zeta = -ln_e / (std::f64::consts::PI.powi(2) + ln_e * ln_e).sqrt();
        // Dashpot eta = 2 zeta sqrt(m_eff k) for pairs (m_eff = m / 2) and walls (m_eff = m).
        let on = if damped { 1.0 } else { 0.0 };
        let eta_pair = on * 2.0 * zeta * (0.5 * m * ks).sqrt();
        let eta_wall = on * 2.0 * zeta * (m * ks).sqrt();
        let (lx, lz) = (self.spec.lx, self.spec.lz);
        let (x, v, cells) = (&self.x, &self.v, &self.cells);
        (0..x.len())
            .into_par_iter()
            .map(|i| {
                let mut f = [0.0, -m * g, 0.0];
                f = add_scaled(f, v[i], -c * m);
                if x[i][1] < r {
                    f[1] += ks * (r - x[i][1]) - eta_wall * v[i][1];
                }
                let ci = cells.coords(x[i]);
                for dy in -1i64..=1 {
                    let cy = ci[1] as i64 + dy;
                    if cy < 0 || cy >= cells.ny as i64 {
                        continue;
                    }
                    for dz in -1i64..=1 {
                        let cz = (ci[2] as i64 + dz).rem_euclid(cells.nz as i64) as usize;
                        for dx in -1i64..=1 {
                            let cx = (ci[0] as i64 + dx).rem_euclid(cells.nx as i64) as usize;
                            let k = cells.index([cx, cy as usize, cz]);
                            for &j in
                                &cells.order[cells.start[k] as usize..cells.start[k + 1] as usize]
                            {
                                let j = j as usize;
                                if j == i {
                                    continue;
                                }
                                let mut dd = sub(x[j], x[i]);
                                dd[0] -= lx * (dd[0] / lx).round();
                                dd[2] -= lz * (dd[2] / lz).round();
                                let dist2 = norm2(dd);
                                if dist2 >= 4.0 * r * r {
                                    continue;
                                }
                                let dist = dist2.sqrt();
                                let n = scale(dd, 1.0 / dist);
                                let vn = dot(sub(v[i], v[j]), n);
                                f = add_scaled(f, n, -ks * (2.0 * r - dist) - eta_pair * vn);
                            }
                        }
                    }
                }
                f
            })
            .collect()
    }

    /// FIRE minimisation (Bitzek et al., Phys. Rev. Lett. 97, 170201, 2006) of the
    /// frictionless spring + gravity energy at the spring `self.ks`, from rest: stops when the
    /// largest net force is below `tol` m g or after `max_iter` iterations. Returns the iterations.
    fn fire(
        &mut self,
        g: f64,
        tol: f64,
        max_iter: u64,
        report: StageReport,
        stop: Option<&AtomicBool>,
    ) -> Result<u64> {
        let m = self.spec.mass;
        let (lx, lz) = (self.spec.lx, self.spec.lz);
        let omega0 = (self.ks / m).sqrt();
        let (mut dt, dt_max) = (0.1 / omega0, 0.4 / omega0);
        let (mut alpha, mut since_neg) = (0.1, 0u64);
        self.v.iter_mut().for_each(|v| *v = [0.0; 3]);
        for k in 0..max_iter {
            let f = self.forces(g, 0.0, false);
            let fmax = f
                .par_iter()
                .map(|f| norm2(*f))
                .reduce(|| 0.0, f64::max)
                .sqrt();
            if k % 100 == 0 {
                report("relax block", k, max_iter);
                if stop.is_some_and(|f| f.load(Ordering::Relaxed)) {
                    return Err(crate::DemError::Stopped);
                }
            }
            if fmax < tol * m * g {
                return Ok(k);
            }
            let power: f64 = self.v.par_iter().zip(&f).map(|(v, f)| dot(*v, *f)).sum();
            let vn = self.v.par_iter().map(|v| norm2(*v)).sum::<f64>().sqrt();
            let fnorm = f.par_iter().map(|f| norm2(*f)).sum::<f64>().sqrt();
            if power > 0.0 {
                since_neg += 1;
                if since_neg > 5 {
                    dt = (dt * 1.1).min(dt_max);
                    alpha *= 0.99;
                }
            } else {
                since_neg = 0;
                dt *= 0.5;
                alpha = 0.1;
                self.v.iter_mut().for_each(|v| *v = [0.0; 3]);
            }
            let mix = if fnorm > 0.0 { alpha * vn / fnorm } else { 0.0 };
            self.v
                .par_iter_mut()
                .zip(self.x.par_iter_mut())
                .zip(f.par_iter())
                .for_each(|((v, x), f)| {
                    *v = add_scaled(scale(*v, 1.0 - alpha), *f, mix);
                    *v = add_scaled(*v, *f, dt / m);
                    *x = add_scaled(*x, *v, dt);
                    x[0] = x[0].rem_euclid(lx);
                    x[2] = x[2].rem_euclid(lz);
                });
        }
        Ok(max_iter)
    }
}

/// Jittered simple cubic lattice at 1.15 d (solid fraction 0.34), high enough to settle to `height`.
fn initial_lattice(spec: &BlockSpec) -> Vec<Vec3> {
    let d = spec.diameter;
    let (nx, nz) = (
        (spec.lx / (1.15 * d)).floor() as usize,
        (spec.lz / (1.15 * d)).floor() as usize,
    );
    let (hx, hz) = (spec.lx / nx as f64, spec.lz / nz as f64);
    let hy = 1.15 * d;
    // Beads for `height` at 0.64 packing.
    let bead_volume = std::f64::consts::PI / 6.0 * d.powi(3);
    let n = (0.64 * spec.lx * spec.lz * spec.height / bead_volume).ceil() as usize;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(spec.seed);
    let jitter = 0.5 * (hx.min(hz).min(hy) - d) * 0.99;
    (0..n)
        .map(|k| {
            let (ix, rest) = (k % nx, k / nx);
            let (iz, iy) = (rest % nz, rest / nz);
            let mut j = || rng.gen_range(-jitter..=jitter);
            [
                ((ix as f64 + 0.5) * hx + j()).rem_euclid(spec.lx),
                (iy as f64 + 0.5) * hy + 0.5 * d + j().abs(),
                ((iz as f64 + 0.5) * hz + j()).rem_euclid(spec.lz),
            ]
        })
        .collect()
}

/// Settles the block (see the module doc). `report` is called every 100 steps; a raised `stop`
/// ends the work with [`crate::DemError::Stopped`].
///
/// # Errors
/// A period below 3 diameters, and a stop request.
pub fn settle_block(
    spec: BlockSpec,
    report: StageReport,
    stop: Option<&AtomicBool>,
) -> Result<PeriodicBlock> {
    let d = spec.diameter;
    for (name, l) in [("lx", spec.lx), ("lz", spec.lz)] {
        if l.is_nan() || l < 3.0 * d {
            return Err(crate::DemError::field(
                format!("packing block {name}"),
                l,
                format!(">= 3 diameters ({:.4e} m)", 3.0 * d),
            ));
        }
    }
    let mut s = Settler::new(spec)?;
    let g = spec.gravity;
    let omega0 = (s.ks / spec.mass).sqrt();
    let layers = (spec.height / d).max(1.0);
    // Fall: free fall from the top of the lattice (~2 heights) plus time to come to rest.
    let fall_time = 3.0 * (2.0 * 2.0 * spec.height / g).sqrt();
    let settle_steps = (fall_time / s.dt).ceil() as u64 + 500;
    // Slowest acoustic mode of a column of `layers` beads: omega_1 ~ (pi / 2) omega0 / layers.
    let omega1 = 0.5 * std::f64::consts::PI * omega0 / layers;
    let period1 = (2.0 * std::f64::consts::PI / omega1 / s.dt).ceil() as u64;
    let stopped = || stop.is_some_and(|f| f.load(Ordering::Relaxed));
    let mean_y = |s: &Settler| s.x.iter().map(|p| p[1]).sum::<f64>() / s.x.len() as f64;
    let mut last_mean = f64::INFINITY;
    for k in 0..settle_steps {
        s.step(g, 0.05 * omega1);
        if k % 100 == 0 {
            report("settle", k, settle_steps);
            if stopped() {
                return Err(crate::DemError::Stopped);
            }
        }
        // At rest when the mean height moved less than 1e-4 d in the last 500 steps.
        if k % 500 == 0 {
            let y = mean_y(&s);
            if (y - last_mean).abs() < 1e-4 * d {
                break;
            }
            last_mean = y;
        }
    }
    s.ks = spec.kn;
    s.fire(g, FIRE_TOLERANCE, 20 * period1 + 20_000, report, stop)?;
    Ok(PeriodicBlock {
        lx: spec.lx,
        lz: spec.lz,
        radius: 0.5 * d,
        positions: s.x,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lattice_start_has_no_overlap() {
        let spec = BlockSpec {
            lx: 5.3e-3,
            lz: 4.1e-3,
            height: 6e-3,
            diameter: 1e-3,
            mass: 1e-6,
            kn: 1e5,
            gravity: 9.81,
            seed: 1,
        };
        let x = initial_lattice(&spec);
        for i in 0..x.len() {
            for j in i + 1..x.len() {
                let mut dd = sub(x[j], x[i]);
                dd[0] -= spec.lx * (dd[0] / spec.lx).round();
                dd[2] -= spec.lz * (dd[2] / spec.lz).round();
                assert!(norm(dd) >= 1e-3, "beads {i} and {j} overlap at the start");
            }
        }
    }
}
