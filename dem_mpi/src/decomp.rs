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
use anyhow::{bail, Result};
use dem::neighbour::NeighbourList;
use dem::particles::Particles;
use dem::vec3::{norm2, sub};
use serde::{Deserialize, Serialize};

/// Iterations of the cut bisection: halves the bracket 60 times, far below any particle
/// spacing for a bed of a few metres.
const BISECTIONS: usize = 60;

/// The boxes of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Decomp {
    /// Ranks along x, y and z; their product is the rank count.
    pub shape: [usize; 3],
    /// Per axis, its shape - 1 cut positions, ascending, m.
    pub cuts: [Vec<f64>; 3],
    /// The axis a slab decomposition is cut along (the one axis with more than one rank, or
    /// with one rank the axis the slabs would be cut along); for a grid cut along several
    /// axes, the first of them.
    pub axis: usize,
}

impl Decomp {
    /// Slabs along `axis` with the `cuts` (R - 1 positions, m).
    pub fn slabs(axis: usize, cuts: Vec<f64>) -> Self {
        let mut shape = [1; 3];
        shape[axis] = cuts.len() + 1;
        let mut all: [Vec<f64>; 3] = Default::default();
        all[axis] = cuts;
        Decomp {
            shape,
            cuts: all,
            axis,
        }
    }

    /// Number of boxes (ranks).
    pub fn count(&self) -> usize {
        self.shape.iter().product()
    }

    /// Whether the ranks lie along one axis only ([`Decomp::axis`]): the decomposition the
    /// coupled side's cell windows follow.
    pub fn is_slabs(&self) -> bool {
        (0..3).all(|a| a == self.axis || self.shape[a] == 1)
    }

    /// The cuts along the slabs' axis, m.
    pub fn slab_cuts(&self) -> &[f64] {
        &self.cuts[self.axis]
    }

    /// The axes with more than one rank, in the order the exchanges run (x, y, z).
    pub fn cut_axes(&self) -> impl Iterator<Item = usize> + '_ {
        (0..3).filter(|&a| self.shape[a] > 1)
    }

    /// The grid coordinates of rank `r`.
    pub fn coords(&self, r: usize) -> [usize; 3] {
        let [px, py, _] = self.shape;
        [r % px, (r / px) % py, r / (px * py)]
    }

    /// The rank at grid coordinates `c`.
    pub fn rank_at(&self, c: [usize; 3]) -> usize {
        c[0] + self.shape[0] * (c[1] + self.shape[1] * c[2])
    }

    /// The layer along `axis` that coordinate `x` (m) falls in (a point on a cut belongs to
    /// the layer above).
    pub fn layer(&self, axis: usize, x: f64) -> usize {
        self.cuts[axis].partition_point(|&c| c <= x)
    }

    /// The rank owning a particle at `x` (m).
    pub fn owner(&self, x: [f64; 3]) -> usize {
        self.rank_at(std::array::from_fn(|a| self.layer(a, x[a])))
    }

    /// Lower and upper bound of rank `r`'s box along `axis`, m (infinite at the ends).
    pub fn bounds(&self, r: usize, axis: usize) -> (f64, f64) {
        let k = self.coords(r)[axis];
        let cuts = &self.cuts[axis];
        let lo = if k == 0 {
            f64::NEG_INFINITY
        } else {
            cuts[k - 1]
        };
        let hi = cuts.get(k).copied().unwrap_or(f64::INFINITY);
        (lo, hi)
    }

    /// The neighbours of rank `r` along `axis`, below and above (`None` at the ends).
    pub fn neighbours(&self, r: usize, axis: usize) -> [Option<usize>; 2] {
        let c = self.coords(r);
        let at = |k: usize| {
            let mut d = c;
            d[axis] = k;
            self.rank_at(d)
        };
        [
            (c[axis] > 0).then(|| at(c[axis] - 1)),
            (c[axis] + 1 < self.shape[axis]).then(|| at(c[axis] + 1)),
        ]
    }

    /// Checks that the cuts ascend and that every inner layer along every axis is at least
    /// `ghost_width` (m) thick, so that ghosts come only from the two neighbours along it.
    ///
    /// # Errors
    /// Names the layer, its thickness and the allowed range.
    pub fn check(&self, ghost_width: f64) -> Result<()> {
        for a in 0..3 {
            let cuts = &self.cuts[a];
            if cuts.len() + 1 != self.shape[a] {
                bail!(
                    "{} cuts along axis {} for {} ranks along it; allowed: exactly ranks - 1",
                    cuts.len(),
                    axis_name(a),
                    self.shape[a]
                );
            }
            for k in 1..cuts.len() {
                let w = cuts[k] - cuts[k - 1];
                if w.is_nan() || w < ghost_width {
                    let what = if self.is_slabs() {
                        format!("slab thickness of rank {k}")
                    } else {
                        format!("thickness of layer {k} of the rank grid")
                    };
                    bail!(
                        "{what} along axis {} is {w:.6e} m; allowed: >= the neighbour cutoff \
                         2 r_max + skin = {ghost_width:.6e} m (use fewer ranks)",
                        axis_name(a)
                    );
                }
            }
        }
        Ok(())
    }
}

/// Parses a rank grid `PxxPyxPz` (for example `2x2x1`).
///
/// # Errors
/// Names the option, the text and the allowed form.
pub fn parse_shape(text: &str) -> Result<[usize; 3]> {
    let parts: Vec<Option<usize>> = text
        .split('x')
        .map(|s| s.trim().parse::<usize>().ok().filter(|&n| n > 0))
        .collect();
    match parts[..] {
        [Some(a), Some(b), Some(c)] => Ok([a, b, c]),
        _ => bail!(
            "--grid is {text:?}; allowed: three positive rank counts along x, y and z as PxxPyxPz \
             (for example 2x2x1)"
        ),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_particle_on_a_cut_belongs_to_the_slab_above() {
        let s = Decomp::slabs(0, vec![1.0, 2.0]);
        assert_eq!(s.owner([0.999, 5.0, 5.0]), 0);
        assert_eq!(s.owner([1.0, 0.0, 0.0]), 1);
        assert_eq!(s.owner([2.5, 0.0, 0.0]), 2);
        assert_eq!(s.bounds(0, 0), (f64::NEG_INFINITY, 1.0));
        assert_eq!(s.bounds(2, 0), (2.0, f64::INFINITY));
        assert_eq!(s.bounds(2, 1), (f64::NEG_INFINITY, f64::INFINITY));
        assert_eq!(s.neighbours(1, 0), [Some(0), Some(2)]);
        assert_eq!(s.neighbours(1, 1), [None, None]);
        assert!(s.is_slabs());
    }

    #[test]
    fn a_grid_numbers_its_ranks_x_first_and_finds_the_neighbours_along_each_axis() {
        let mut cuts: [Vec<f64>; 3] = Default::default();
        cuts[0] = vec![1.0, 2.0];
        cuts[2] = vec![0.5];
        let g = Decomp {
            shape: [3, 1, 2],
            cuts,
            axis: 0,
        };
        assert!(!g.is_slabs());
        assert_eq!(g.count(), 6);
        assert_eq!(g.cut_axes().collect::<Vec<_>>(), vec![0, 2]);
        // (ix, iy, iz) = (1, 0, 1) is rank 1 + 3 * (0 + 1 * 1) = 4
        assert_eq!(g.owner([1.5, -3.0, 0.7]), 4);
        assert_eq!(g.coords(4), [1, 0, 1]);
        assert_eq!(g.neighbours(4, 0), [Some(3), Some(5)]);
        assert_eq!(g.neighbours(4, 2), [Some(1), None]);
        assert_eq!(g.neighbours(4, 1), [None, None]);
        assert_eq!(g.bounds(4, 2), (0.5, f64::INFINITY));
        for r in 0..6 {
            assert_eq!(g.rank_at(g.coords(r)), r);
        }
    }

    #[test]
    fn a_grid_is_parsed_from_px_x_py_x_pz_and_a_bad_one_is_named() {
        assert_eq!(parse_shape("2x2x1").unwrap(), [2, 2, 1]);
        for bad in ["2x2", "2x0x1", "axbxc", "2x2x1x1"] {
            let e = parse_shape(bad).unwrap_err().to_string();
            assert!(e.contains("--grid") && e.contains("PxxPyxPz"), "{e}");
        }
    }

    #[test]
    fn an_inner_slab_thinner_than_the_cutoff_is_named_with_the_allowed_range() {
        let s = Decomp::slabs(1, vec![0.0, 1.0e-3]);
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
