//! Slab decomposition along one axis: rank r owns the particles with cut[r-1] <= x_axis <
//! cut[r] (the first and last slabs are open-ended). Cuts are placed by a bisection over all
//! ranks so that each slab holds an equal share of the work (particles weighted by their
//! neighbour-list entries and contacts, [`work_weights`]).

use crate::comm::Comm;
use anyhow::{bail, Result};
use dem::neighbour::NeighbourList;
use dem::particles::Particles;
use dem::vec3::{norm2, sub};

/// Iterations of the cut bisection: halves the bracket 60 times, far below any particle
/// spacing for a bed of a few metres.
const BISECTIONS: usize = 60;

/// The slabs of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct Slabs {
    /// Axis normal to the cuts (0 = x, 1 = y, 2 = z).
    pub axis: usize,
    /// The R - 1 cut positions along the axis, ascending, m.
    pub cuts: Vec<f64>,
}

impl Slabs {
    /// Number of slabs (ranks).
    pub fn count(&self) -> usize {
        self.cuts.len() + 1
    }

    /// The rank owning a particle at coordinate `x` along the axis (m).
    pub fn owner(&self, x: f64) -> usize {
        self.cuts.partition_point(|&c| c <= x)
    }

    /// Lower and upper bound of slab `r` along the axis, m (infinite at the ends).
    pub fn bounds(&self, r: usize) -> (f64, f64) {
        let lo = if r == 0 {
            f64::NEG_INFINITY
        } else {
            self.cuts[r - 1]
        };
        let hi = self.cuts.get(r).copied().unwrap_or(f64::INFINITY);
        (lo, hi)
    }

    /// Checks that the cuts ascend and that every inner slab is at least `ghost_width` (m)
    /// thick, so that ghosts come only from the two neighbour slabs.
    ///
    /// # Errors
    /// Names the slab, its thickness and the allowed range.
    pub fn check(&self, ghost_width: f64) -> Result<()> {
        for r in 1..self.cuts.len() {
            let w = self.cuts[r] - self.cuts[r - 1];
            if w.is_nan() || w < ghost_width {
                bail!(
                    "slab thickness of rank {r} along axis {} is {w:.6e} m; allowed: >= the \
                     neighbour cutoff 2 r_max + skin = {ghost_width:.6e} m (use fewer ranks)",
                    axis_name(self.axis)
                );
            }
        }
        Ok(())
    }
}

/// The letter of an axis index.
pub fn axis_name(axis: usize) -> char {
    ['x', 'y', 'z'][axis]
}

/// The axis of the longest extent of the bounding box of `positions` over all ranks (lowest
/// index on ties).
pub fn longest_axis(comm: &Comm, positions: &[[f64; 3]]) -> usize {
    let ext: Vec<f64> = (0..3)
        .map(|a| {
            let lo = positions.iter().map(|x| x[a]).fold(f64::INFINITY, f64::min);
            let hi = positions
                .iter()
                .map(|x| x[a])
                .fold(f64::NEG_INFINITY, f64::max);
            comm.max(hi) - comm.min(lo)
        })
        .collect();
    let mut best = 0;
    for a in 1..3 {
        if ext[a] > ext[best] {
            best = a;
        }
    }
    best
}

/// Work weights of the particles of `p` for the cuts (dimensionless, in units of one
/// particle's integration): 1, plus half the cost of each neighbour-list pair it is in, a pair
/// costing 0.5 (its distance test) and 2 more when it touches (the contact law), so that slabs
/// of equal weight cost about the same force pass; `nl` is the list of the last build.
pub fn work_weights(p: &Particles, nl: &NeighbourList) -> Vec<f64> {
    let mut w = vec![1.0; p.len()];
    if nl.offsets.len() != p.len() + 1 {
        return w;
    }
    for i in 0..p.len() {
        for e in nl.offsets[i] as usize..nl.offsets[i + 1] as usize {
            let j = nl.partners[e] as usize;
            let rs = p.radius[i] + p.radius[j];
            let add = if norm2(sub(p.position[j], p.position[i])) < rs * rs {
                0.25 + 1.0
            } else {
                0.25
            };
            w[i] += add;
            w[j] += add;
        }
    }
    w
}

/// Cuts that give every rank an equal share of the total weight of the particles whose axis
/// coordinates are `local` with weights `weight` (this rank's owned particles; the sums run
/// over all ranks). Cut k is the smallest coordinate (to the bisection's resolution) with at
/// least k W / R of the weight W below it.
pub fn balanced_cuts(comm: &Comm, local: &[f64], weight: &[f64]) -> Vec<f64> {
    let mut sorted: Vec<(f64, f64)> = local.iter().copied().zip(weight.iter().copied()).collect();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut prefix = Vec::with_capacity(sorted.len() + 1);
    prefix.push(0.0);
    for &(_, w) in &sorted {
        prefix.push(prefix.last().unwrap() + w);
    }
    let lo = comm.min(sorted.first().map_or(f64::INFINITY, |x| x.0));
    let hi = comm.max(sorted.last().map_or(f64::NEG_INFINITY, |x| x.0));
    let total = comm.sum(&[*prefix.last().unwrap()])[0];
    let r = comm.size;
    let target: Vec<f64> = (1..r).map(|k| k as f64 * total / r as f64).collect();
    let mut bracket: Vec<(f64, f64)> = vec![(lo, hi); r - 1];
    for _ in 0..BISECTIONS {
        let mids: Vec<f64> = bracket.iter().map(|&(a, b)| 0.5 * (a + b)).collect();
        let below: Vec<f64> = mids
            .iter()
            .map(|&c| prefix[sorted.partition_point(|x| x.0 < c)])
            .collect();
        let below = comm.sum(&below);
        for k in 0..r - 1 {
            if below[k] >= target[k] {
                bracket[k].1 = mids[k];
            } else {
                bracket[k].0 = mids[k];
            }
        }
    }
    bracket.into_iter().map(|(_, b)| b).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_particle_on_a_cut_belongs_to_the_slab_above() {
        let s = Slabs {
            axis: 0,
            cuts: vec![1.0, 2.0],
        };
        assert_eq!(s.owner(0.999), 0);
        assert_eq!(s.owner(1.0), 1);
        assert_eq!(s.owner(2.5), 2);
        assert_eq!(s.bounds(0), (f64::NEG_INFINITY, 1.0));
        assert_eq!(s.bounds(2), (2.0, f64::INFINITY));
    }

    #[test]
    fn an_inner_slab_thinner_than_the_cutoff_is_named_with_the_allowed_range() {
        let s = Slabs {
            axis: 1,
            cuts: vec![0.0, 1.0e-3],
        };
        assert!(s.check(1.0e-3).is_ok());
        let e = s.check(1.5e-3).unwrap_err().to_string();
        assert!(
            e.contains("rank 1") && e.contains("axis y") && e.contains(">= the neighbour cutoff")
        );
    }

    #[test]
    fn a_touching_pair_weighs_its_list_entry_and_its_contact_at_both_ends() {
        let mut p = Particles::default();
        for (id, x) in [(1, 0.0), (2, 0.9e-3), (3, 5.0e-3)] {
            p.push(&dem::particles::ParticleInit {
                id,
                position: [x, 0.0, 0.0],
                velocity: [0.0; 3],
                omega: [0.0; 3],
                diameter: 1.0e-3,
                density: 2500.0,
            });
        }
        let mut nl = NeighbourList::new(1.0e-4);
        nl.rebuild(
            &mut p,
            &[],
            true,
            false,
            false,
            dem::history::HistoryPrecision::Double,
        );
        let w = work_weights(&p, &nl);
        let of = |id: u32| w[p.id.iter().position(|&k| k == id).unwrap()];
        // 1 + 0.25 (half of the entry's 0.5) + 1 (half of the contact's 2) at each end.
        assert_eq!((of(1), of(2), of(3)), (2.25, 2.25, 1.0));
    }
}
