//! Copies of a periodic block laid side by side over the bed's region and clipped by its walls:
//! the copies join without seams because the block is periodic in x and z. The copies are kept
//! as (tile, bead) so that the same selection can be placed again from the block's beads after
//! they moved (the unloaded block) and the block's contacts be carried to every copy.

use super::periodic::PeriodicBlock;
use super::spec::BedSpec;
use crate::vec3::*;
use crate::{DemError, Result};
use rayon::prelude::*;

/// The kept copies of a block's beads over a bed's region.
#[derive(Clone, Debug)]
pub struct Tiling {
    /// Periods of the block along x and z, m.
    pub lx: f64,
    /// See `lx`, m.
    pub lz: f64,
    /// Elevation of the bed's floor (the block's y = 0), m.
    pub y0: f64,
    /// First tile along x and z.
    first: [i64; 2],
    /// Tiles along z.
    nz: i64,
    /// Beads of the block.
    block_beads: usize,
    /// Kept copies: (tile along x, tile along z, bead of the block), in the order of the bed.
    pub copies: Vec<(i64, i64, u32)>,
}

impl Tiling {
    /// Centre of one copy from the block's centres `x` (block frame, m).
    fn place_one(&self, x: &[Vec3], (i, k, b): (i64, i64, u32)) -> Vec3 {
        let p = x[b as usize];
        [
            p[0] + i as f64 * self.lx,
            p[1] + self.y0,
            p[2] + k as f64 * self.lz,
        ]
    }

    /// Centres of the kept copies from the block's centres `x` (block frame, m), m.
    pub fn place(&self, x: &[Vec3]) -> Vec<Vec3> {
        self.copies
            .par_iter()
            .map(|&c| self.place_one(x, c))
            .collect()
    }

    /// The block's touching `pairs` (i < j) with their tangential displacements `history` (m,
    /// of i against j) at every pair of kept copies: pair (i, j) of the block at centres `x`
    /// (block frame, m) joins copy i of a tile with the copy of j in the tile of j's nearest
    /// periodic image. Returns the bed's pairs (i < j, sorted) and their displacements.
    pub fn pairs(
        &self,
        x: &[Vec3],
        pairs: &[[u32; 2]],
        history: &[Vec3],
    ) -> (Vec<[u32; 2]>, Vec<Vec3>) {
        let nx = self
            .copies
            .iter()
            .map(|c| c.0 - self.first[0])
            .max()
            .unwrap_or(0)
            + 1;
        let tiles = (nx * self.nz) as usize;
        let nb = self.block_beads;
        let mut index = vec![u32::MAX; tiles * nb];
        let slot = |i: i64, k: i64, b: usize| -> Option<usize> {
            let (a, c) = (i - self.first[0], k - self.first[1]);
            (a >= 0 && a < nx && c >= 0 && c < self.nz).then(|| (a * self.nz + c) as usize * nb + b)
        };
        for (n, &(i, k, b)) in self.copies.iter().enumerate() {
            index[slot(i, k, b as usize).expect("a kept tile")] = n as u32;
        }
        // Tile offset of j's nearest image seen from i.
        let offset: Vec<[i64; 2]> = pairs
            .iter()
            .map(|&[i, j]| {
                let (a, b) = (x[i as usize], x[j as usize]);
                let (dx, dz) = (b[0] - a[0], b[2] - a[2]);
                [
                    -(dx / self.lx).round() as i64,
                    -(dz / self.lz).round() as i64,
                ]
            })
            .collect();
        let mut out: Vec<([u32; 2], Vec3)> = self
            .copies
            .par_iter()
            .enumerate()
            .flat_map_iter(|(n, &(ti, tk, bi))| {
                let lo = pairs.partition_point(|p| p[0] < bi);
                let hi = pairs.partition_point(|p| p[0] <= bi);
                let (index, offset) = (&index, &offset);
                (lo..hi).filter_map(move |e| {
                    let [_, j] = pairs[e];
                    let m = index[slot(ti + offset[e][0], tk + offset[e][1], j as usize)?];
                    (m != u32::MAX).then(|| {
                        let n = n as u32;
                        match n < m {
                            true => ([n, m], history[e]),
                            false => ([m, n], scale(history[e], -1.0)),
                        }
                    })
                })
            })
            .collect();
        out.par_sort_unstable_by(|a, b| a.0.cmp(&b.0));
        out.into_iter().unzip()
    }
}

/// The `spec.count` lowest copies of the block's beads over the bed's region that lie inside
/// every wall up to an overlap of `tolerance` diameters (the block's floor y = 0 put on the
/// scene's floor), ordered by height (then x, z). The block is at the softened spring's
/// overlaps, so its bottom beads overlap the floor by about that much: `tolerance` must keep
/// them; the unload pushes every bead out of the walls.
///
/// # Errors
/// When the tiled block holds fewer fitting beads than the count (block too low or walls too
/// tight), naming the count.
pub fn select(block: &PeriodicBlock, spec: &BedSpec, tolerance: f64) -> Result<Tiling> {
    let (lx, lz) = (block.lx, block.lz);
    let first = [
        (spec.lo[0] / lx).floor() as i64,
        (spec.lo[2] / lz).floor() as i64,
    ];
    let ix1 = (spec.hi[0] / lx).ceil() as i64;
    let iz1 = (spec.hi[2] / lz).ceil() as i64;
    let mut t = Tiling {
        lx,
        lz,
        y0: spec.floor_y(),
        first,
        nz: (iz1 - first[1]).max(1),
        block_beads: block.positions.len(),
        copies: Vec::new(),
    };
    let tiles: Vec<(i64, i64)> = (first[0]..ix1)
        .flat_map(|i| (first[1]..iz1).map(move |k| (i, k)))
        .collect();
    let x = &block.positions;
    let mut kept: Vec<(Vec3, (i64, i64, u32))> = tiles
        .par_iter()
        .flat_map_iter(|&(i, k)| {
            let t = &t;
            (0..x.len() as u32).filter_map(move |b| {
                let p = t.place_one(x, (i, k, b));
                let in_region = (0..3).all(|a| p[a] >= spec.lo[a] && p[a] <= spec.hi[a]);
                (in_region && spec.fits(p, -tolerance * spec.diameter)).then_some((p, (i, k, b)))
            })
        })
        .collect();
    if kept.len() < spec.count {
        return Err(DemError::field(
            "insert.count",
            spec.count,
            format!(
                "at most {} beads: the tiled block holds no more inside the walls and the insert region",
                kept.len()
            ),
        ));
    }
    if kept.len() > spec.count {
        kept.select_nth_unstable_by(spec.count, |a, b| a.0[1].total_cmp(&b.0[1]));
        kept.truncate(spec.count);
    }
    // A fixed order (by height, then x, z) so the bed does not depend on the thread count.
    kept.sort_by(|(a, _), (b, _)| {
        a[1].total_cmp(&b[1])
            .then(a[0].total_cmp(&b[0]))
            .then(a[2].total_cmp(&b[2]))
    });
    t.copies = kept.into_iter().map(|(_, c)| c).collect();
    Ok(t)
}

/// Centres of the copies [`select`] keeps, m.
///
/// # Errors
/// As [`select`].
pub fn tile_and_clip(block: &PeriodicBlock, spec: &BedSpec, tolerance: f64) -> Result<Vec<Vec3>> {
    Ok(select(block, spec, tolerance)?.place(&block.positions))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;
    use rand::{Rng, SeedableRng};

    /// The pairs the tiling carries to the copies are exactly the touching pairs of the
    /// placed copies found by brute force (the periodic block's pairs by their nearest
    /// image), and each keeps its displacement, negated when the copies' order is reversed.
    #[test]
    fn tiled_pairs_are_the_touching_pairs_of_the_copies() {
        // The box scene of the spec's tests with a jet bed 9 d wide and 4 d deep (d = 1 mm).
        let text = crate::packing::spec::tests::SCENE.replace(
            "type = \"box\"\nlo = [0.0, 0.0, 0.0]\nhi = [0.01, 0.05, 0.01]\nopen = [\"ymax\"]",
            "type = \"jet_bed\"\nwidth = 0.009\nmax_depth = 0.004\ncenter_x = 0.0045",
        );
        assert!(text.contains("jet_bed"));
        let sc = Scene::from_str(&text, "t").unwrap();
        let spec = BedSpec::from_scene(&sc, 1, 4.0).unwrap();
        let (l, d) = (4e-3, 1e-3);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        // Random centres in the periodic block (overlaps allowed: only geometry is checked).
        let x: Vec<Vec3> = (0..150)
            .map(|_| {
                [
                    rng.gen_range(0.0..l),
                    rng.gen_range(0.5e-3..4e-3),
                    rng.gen_range(0.0..l),
                ]
            })
            .collect();
        let image = |a: Vec3, b: Vec3| {
            let mut dd = sub(b, a);
            dd[0] -= l * (dd[0] / l).round();
            dd[2] -= l * (dd[2] / l).round();
            dd
        };
        let mut pairs = Vec::new();
        for i in 0..x.len() {
            for j in i + 1..x.len() {
                if norm(image(x[i], x[j])) < d {
                    pairs.push([i as u32, j as u32]);
                }
            }
        }
        let history: Vec<Vec3> = (0..pairs.len()).map(|k| [k as f64, 0.0, 0.0]).collect();
        let block = PeriodicBlock {
            lx: l,
            lz: l,
            radius: 0.5 * d,
            positions: x.clone(),
            bead_steps: 0,
        };
        // Fewer than the copies that fit (~300 of the 3 x 150): the lowest kept.
        let mut spec = spec;
        spec.count = 200;
        let t = select(&block, &spec, 0.5).unwrap();
        let placed = t.place(&x);
        let (tp, th) = t.pairs(&x, &pairs, &history);
        let mut brute = Vec::new();
        for a in 0..placed.len() {
            for b in a + 1..placed.len() {
                if norm(sub(placed[a], placed[b])) < d {
                    brute.push([a as u32, b as u32]);
                }
            }
        }
        assert!(brute.len() > 100, "too few pairs to test: {}", brute.len());
        assert_eq!(tp, brute);
        for (p, h) in tp.iter().zip(&th) {
            let (ca, cb) = (t.copies[p[0] as usize], t.copies[p[1] as usize]);
            let (bi, bj, sign) = match ca.2 < cb.2 {
                true => (ca.2, cb.2, 1.0),
                false => (cb.2, ca.2, -1.0),
            };
            let k = pairs.binary_search(&[bi, bj]).unwrap();
            assert_eq!(h[0], sign * history[k][0], "pair {p:?}");
        }
    }
}
