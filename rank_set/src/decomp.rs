//! The boxes of a run on a grid of MPI ranks (no MPI needed to name them): a tensor-product
//! grid of Px x Py x Pz boxes, one per rank (rank r = ix + Px (iy + Py iz)); each axis with
//! more than one rank is cut by planes across the whole domain, the first and last box along
//! it open-ended. A slab decomposition is the grid with ranks along one axis only. Where the
//! cuts go (equal work) is the MPI engine's business (`dem_mpi::decomp`).

use anyhow::{bail, Result};
use serde::{Deserialize, Serialize};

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

/// Parses a rank grid `PxxPyxPz` (for example `2x2x1`): [`coupling::window::parse_shape`].
///
/// # Errors
/// Names the option, the text and the allowed form.
pub fn parse_shape(text: &str) -> Result<[usize; 3]> {
    coupling::window::parse_shape(text).map_err(anyhow::Error::msg)
}

/// The letter of an axis index.
pub fn axis_name(axis: usize) -> char {
    ['x', 'y', 'z'][axis]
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
}
