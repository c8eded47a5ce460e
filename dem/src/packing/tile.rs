//! Copies of a periodic block laid side by side over the bed's region and clipped by its walls:
//! the copies join without seams because the block is periodic in x and z.

use super::periodic::PeriodicBlock;
use super::spec::BedSpec;
use crate::vec3::*;
use crate::{DemError, Result};
use rayon::prelude::*;

/// Centres of the `spec.count` lowest beads of the tiled block that lie inside every wall up to
/// an overlap of `tolerance` diameters (the block's floor y = 0 put on the scene's floor), m.
/// The block is at the softened spring's overlaps, so its bottom beads overlap the floor by about
/// that much: `tolerance` must keep them; the unload pushes every bead out of the walls.
///
/// # Errors
/// When the tiled block holds fewer fitting beads than the count (block too low or walls too
/// tight), naming the count.
pub fn tile_and_clip(block: &PeriodicBlock, spec: &BedSpec, tolerance: f64) -> Result<Vec<Vec3>> {
    let y0 = spec.floor_y();
    let (lx, lz) = (block.lx, block.lz);
    let ix0 = (spec.lo[0] / lx).floor() as i64;
    let ix1 = (spec.hi[0] / lx).ceil() as i64;
    let iz0 = (spec.lo[2] / lz).floor() as i64;
    let iz1 = (spec.hi[2] / lz).ceil() as i64;
    let tiles: Vec<(i64, i64)> = (ix0..ix1)
        .flat_map(|i| (iz0..iz1).map(move |k| (i, k)))
        .collect();
    let mut kept: Vec<Vec3> = tiles
        .par_iter()
        .flat_map_iter(|&(i, k)| {
            block.positions.iter().filter_map(move |p| {
                let x = [p[0] + i as f64 * lx, p[1] + y0, p[2] + k as f64 * lz];
                let in_region = (0..3).all(|a| x[a] >= spec.lo[a] && x[a] <= spec.hi[a]);
                (in_region && spec.fits(x, -tolerance * spec.diameter)).then_some(x)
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
        kept.select_nth_unstable_by(spec.count, |a, b| a[1].total_cmp(&b[1]));
        kept.truncate(spec.count);
    }
    // A fixed order (by height, then x, z) so the bed does not depend on the thread count.
    kept.sort_by(|a, b| {
        a[1].total_cmp(&b[1])
            .then(a[0].total_cmp(&b[0]))
            .then(a[2].total_cmp(&b[2]))
    });
    Ok(kept)
}
