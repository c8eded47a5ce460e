//! Domain decomposition on a grid of ranks: the cuts along each axis are planes across the
//! whole domain (a tensor-product grid of Px x Py x Pz boxes, one per rank; rank r = ix + Px
//! (iy + Py iz)). A slab decomposition is the grid with ranks along one axis only. The first
//! and last box along an axis are open-ended. Cuts along each axis are placed by a bisection
//! over all ranks so that each layer of boxes holds an equal share of the work (particles
//! weighted by their neighbour-list entries and contacts, [`work_weights`]).
//!
//! Ghosts and migrants travel along one axis at a time, x then y then z, between the two
//! neighbours along it (the ghosts received along an earlier axis are passed on along the
//! later ones, so that the boxes across an edge or a corner get theirs too, as LAMMPS's
//! staged exchange does; [`crate::rank`]).

use crate::comm::Comm;
use dem::neighbour::NeighbourList;
use dem::particles::Particles;
use dem::vec3::{norm2, sub, Vec3};
pub use rank_set::decomp::{axis_name, parse_shape, Decomp};

/// Iterations of the cut bisection: halves the bracket 60 times, far below any particle
/// spacing for a bed of a few metres.
const BISECTIONS: usize = 60;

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

/// Cuts into `parts` layers that give every layer an equal share of the total weight of the
/// particles whose coordinates along the axis are `local` with weights `weight` (this rank's
/// owned particles; the sums run over all ranks). Cut k is the smallest coordinate (to the
/// bisection's resolution) with at least k W / parts of the weight W below it. Collective
/// (every rank calls it with the same `parts`).
pub fn balanced_cuts(comm: &Comm, local: &[f64], weight: &[f64], parts: usize) -> Vec<f64> {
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
    let r = parts;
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

/// Moves the cuts of every cut axis of `decomp` to equal weight ([`balanced_cuts`]) over the
/// particles at `x` (m) weighing `w`: this rank's share; the sums run over all ranks.
/// Collective.
pub fn balance(decomp: &mut Decomp, comm: &Comm, x: &[Vec3], w: &[f64]) {
    let axes: Vec<usize> = decomp.cut_axes().collect();
    for a in axes {
        let along: Vec<f64> = x.iter().map(|p| p[a]).collect();
        decomp.cuts[a] = balanced_cuts(comm, &along, w, decomp.shape[a]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
