//! Packing and kinetic-energy statistics of a settled bed, computed alike for both engines.

use super::*;
use dem::packing::measure::{
    covered, touching_per_bead, Grid, BULK_MARGIN, CORE_SURFACE_MARGIN, CORE_WALL_MARGIN,
};

/// Geometry of the packed region: up axis and the lateral core region.
#[derive(Clone, Copy)]
pub(crate) enum Vessel {
    /// Axis-aligned box [lo, hi].
    Box { lo: Vec3, hi: Vec3 },
    /// Cylinder along the up axis: centre in the other two axes (full vector), radius, floor.
    Cylinder {
        center: Vec3,
        radius: f64,
        floor: f64,
    },
}

/// Packing statistics of one final state.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Packing {
    /// Mean number of particle-particle contacts per particle (2 contacts / N).
    pub(crate) coordination: f64,
    /// The same over the bulk: beads whose centres are at least `BULK_MARGIN` d from the
    /// floor and the side walls and below the surface (the measure of `dem::packing`'s beds).
    pub(crate) bulk_coordination: f64,
    /// Solid fraction of the core (1.5 d from walls and floor, 2.5 d below the surface).
    pub(crate) solid_fraction: f64,
    /// Mean height of the centres above the floor, m.
    pub(crate) mean_height: f64,
    /// Height of the surface (99th percentile of centre + radius above the floor), m.
    pub(crate) surface: f64,
}

pub(crate) fn packing(x: &[Vec3], r: &[f64], up: usize, vessel: Vessel) -> Packing {
    let n = x.len();
    let rmax = r.iter().copied().fold(0.0, f64::max);
    let d = 2.0 * rmax;
    let floor = match vessel {
        Vessel::Box { lo, .. } => lo[up],
        Vessel::Cylinder { floor, .. } => floor,
    };
    let grid = Grid::new(x, d, None);
    let per_bead = touching_per_bead(&grid, x, r);
    let contacts = per_bead.iter().map(|&c| c as usize).sum::<usize>() / 2;
    let mut tops: Vec<f64> = (0..n).map(|i| x[i][up] + r[i] - floor).collect();
    tops.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let surface = tops[((0.99 * n as f64) as usize).min(n - 1)];
    let mean_height = x.iter().map(|p| p[up] - floor).sum::<f64>() / n as f64;
    // Core: sample points on a regular grid (spacing d/12), fraction inside any sphere.
    let (ylo, yhi) = (
        floor + CORE_WALL_MARGIN * d,
        floor + surface - CORE_SURFACE_MARGIN * d,
    );
    let h = d / 12.0;
    let lat: Vec<usize> = (0..3).filter(|&a| a != up).collect();
    let (clo, chi) = match vessel {
        Vessel::Box { lo, hi } => (
            [
                lo[lat[0]] + CORE_WALL_MARGIN * d,
                lo[lat[1]] + CORE_WALL_MARGIN * d,
            ],
            [
                hi[lat[0]] - CORE_WALL_MARGIN * d,
                hi[lat[1]] - CORE_WALL_MARGIN * d,
            ],
        ),
        Vessel::Cylinder { center, radius, .. } => {
            let rc = radius - CORE_WALL_MARGIN * d;
            (
                [center[lat[0]] - rc, center[lat[1]] - rc],
                [center[lat[0]] + rc, center[lat[1]] + rc],
            )
        }
    };
    let (mut inside, mut total) = (0usize, 0usize);
    let steps = |a: f64, b: f64| ((b - a) / h).floor().max(0.0) as usize;
    for iy in 0..steps(ylo, yhi) {
        for i0 in 0..steps(clo[0], chi[0]) {
            for i1 in 0..steps(clo[1], chi[1]) {
                let mut p = [0.0; 3];
                p[up] = ylo + (iy as f64 + 0.5) * h;
                p[lat[0]] = clo[0] + (i0 as f64 + 0.5) * h;
                p[lat[1]] = clo[1] + (i1 as f64 + 0.5) * h;
                if let Vessel::Cylinder { center, radius, .. } = vessel {
                    let (a, b) = (p[lat[0]] - center[lat[0]], p[lat[1]] - center[lat[1]]);
                    if (a * a + b * b).sqrt() > radius - CORE_WALL_MARGIN * d {
                        continue;
                    }
                }
                total += 1;
                inside += covered(&grid, x, p, |j| r[j]) as usize;
            }
        }
    }
    let margin = BULK_MARGIN * d;
    let in_bulk = |p: Vec3| {
        let lateral = match vessel {
            Vessel::Box { lo, hi } => lat
                .iter()
                .all(|&a| p[a] - lo[a] >= margin && hi[a] - p[a] >= margin),
            Vessel::Cylinder { center, radius, .. } => {
                let (a, b) = (p[lat[0]] - center[lat[0]], p[lat[1]] - center[lat[1]]);
                radius - (a * a + b * b).sqrt() >= margin
            }
        };
        lateral && p[up] - floor >= margin && p[up] - floor <= surface - margin
    };
    let bulk: Vec<usize> = (0..n).filter(|&i| in_bulk(x[i])).collect();
    let bulk_coordination =
        bulk.iter().map(|&i| per_bead[i] as f64).sum::<f64>() / bulk.len().max(1) as f64;
    Packing {
        coordination: 2.0 * contacts as f64 / n as f64,
        bulk_coordination,
        solid_fraction: inside as f64 / total.max(1) as f64,
        mean_height,
        surface,
    }
}

/// Up axis (against gravity) of a scene: must be a coordinate axis, pointing +.
pub(crate) fn up_axis(scene: &Scene) -> Result<usize> {
    let (a, s) = axis_of(scene.simulation.gravity).context("gravity along a coordinate axis")?;
    ensure!(s < 0.0, "gravity must point to -axis");
    Ok(a)
}

// ---------------------------------------------------------------------------------------------
// Kind::Settle

/// Energy and wall-force history of a run: (step, KE translational + rotational, wall forces).
pub(crate) struct History {
    pub(crate) steps: Vec<u64>,
    pub(crate) ke: Vec<f64>,
    /// Force of the particles on each wall, mean over the samples of the last 20% of the run
    /// (a rattling bead's impacts make the instantaneous floor load noisy), N.
    pub(crate) wall_final: Vec<Vec3>,
}

/// Mean of per-sample wall forces over samples with step >= `from`.
pub(crate) fn late_mean(steps: &[u64], forces: &[Vec<Vec3>], from: u64) -> Vec<Vec3> {
    let nw = forces.first().map_or(0, |f| f.len());
    let mut sum = vec![[0.0; 3]; nw];
    let mut n = 0usize;
    for (s, f) in steps.iter().zip(forces) {
        if *s >= from {
            n += 1;
            for (a, b) in sum.iter_mut().zip(f) {
                *a = add(*a, *b);
            }
        }
    }
    sum.iter()
        .map(|a| scale(*a, 1.0 / n.max(1) as f64))
        .collect()
}

/// (peak KE, last time KE is above 10% of the peak, same for 1%, final KE / peak).
pub(crate) fn history_stats(h: &History, dt: f64) -> (f64, f64, f64, f64) {
    let kmax = h.ke.iter().copied().fold(0.0, f64::max);
    let last_above = |f: f64| {
        let idx = h.ke.iter().rposition(|&k| k > f * kmax).unwrap_or(0);
        h.steps[idx] as f64 * dt
    };
    let k_final = *h.ke.last().unwrap_or(&0.0) / kmax;
    (kmax, last_above(0.1), last_above(0.01), k_final)
}
