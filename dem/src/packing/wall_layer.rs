//! The layer of a tiled bed next to its side walls, settled with the interior held: the tiled
//! copies of an unloaded block are at rest at the real spring's overlaps everywhere except
//! where the side walls clipped them, whose beads lost neighbours. The beads whose centres lie
//! within [`LAYER`] diameters (beyond their radius) of a side wall (every wall but the floor)
//! are settled again as the older route settles the whole bed ([`unload::lower`]): at rest at
//! the softened spring k_s under the full gravity, where a bead left over a gap falls into it
//! in a few hundred settler steps, then unloaded to the real spring's overlaps by lowering
//! gravity to g k_s / k. The next [`SHELL`] diameters of beads are held in place (frozen) at the
//! real overlaps; the rest of the bed is not stepped.
//!
//! Why not settle the layer at g k_s / k directly (the static state of the real law): a bead
//! falls across a gap in sqrt(d k / (g m)) / 0.2 ~ 25k settler steps at that gravity for the
//! study's beads, whatever k_s, and the falls' energy, large against the contacts' (~1e-5
//! m g d each), rattled the layer: its coordination fell from 5.0 to 3.5 in 99k steps without
//! coming to rest (3000-bead jet bed).

use super::periodic::StageReport;
use super::spec::BedSpec;
use super::unload::{self, Held};
use crate::vec3::*;
use crate::Result;
use rayon::prelude::*;
use std::sync::atomic::AtomicBool;

/// Free layer next to the side walls: centres within this many diameters of a side wall beyond
/// the bead radius.
pub const LAYER: f64 = 2.0;
/// Held beads beyond the free layer, diameters (more than the pair cutoff, d + skin, plus the
/// free beads' motion).
pub const SHELL: f64 = 1.5;
/// What the wall layer's settle did.
#[derive(Clone, Copy, Debug, Default)]
pub struct WallLayerStats {
    /// Free beads.
    pub free: usize,
    /// Held beads stepped with them.
    pub held: usize,
    /// Settler steps.
    pub steps: u64,
    /// Beads (free and held) times steps.
    pub bead_steps: u64,
}

/// Distance of each centre `x` (m) to the nearest side wall (every wall but the floor), m.
fn side_clearance(spec: &BedSpec, x: &[Vec3]) -> Vec<f64> {
    let near = (0.5 + LAYER + SHELL + 1.0) * spec.diameter;
    x.par_iter()
        .map(|&p| {
            spec.walls
                .iter()
                .enumerate()
                .filter(|(k, _)| *k != spec.floor)
                .map(|(_, w)| w.level_set(p, near).0)
                .fold(f64::INFINITY, f64::min)
        })
        .collect()
}

/// Settles the side-wall layer of the bed at `x` (m, at the real spring's overlaps) whose
/// touching `pairs` (i < j, sorted) carry the tangential displacements `history` (m), all
/// updated in place (see the module doc); `soft` (m) are the same beads at rest under the full
/// gravity at the softened spring `ks`; `layers` is the bed's height in diameters.
///
/// # Errors
/// A stop request ([`crate::DemError::Stopped`]).
#[allow(clippy::too_many_arguments)]
pub fn settle_wall_layer(
    spec: &BedSpec,
    x: &mut [Vec3],
    soft: &[Vec3],
    pairs: &mut Vec<[u32; 2]>,
    history: &mut Vec<Vec3>,
    ks: f64,
    layers: f64,
    report: StageReport,
    stop: Option<&AtomicBool>,
) -> Result<WallLayerStats> {
    let d = spec.diameter;
    let phi = side_clearance(spec, x);
    let free_at = (0.5 + LAYER) * d;
    let held_at = free_at + SHELL * d;
    let sel: Vec<usize> = (0..x.len()).filter(|&i| phi[i] < held_at).collect();
    let mut local = vec![u32::MAX; x.len()];
    for (l, &i) in sel.iter().enumerate() {
        local[i] = l as u32;
    }
    let frozen: Vec<bool> = sel.iter().map(|&i| phi[i] >= free_at).collect();
    let free = frozen.iter().filter(|f| !**f).count();
    let mut stats = WallLayerStats {
        free,
        held: sel.len() - free,
        ..Default::default()
    };
    if free == 0 {
        return Ok(stats);
    }
    // The mapping is monotone, so the local pairs stay sorted.
    let (lp, lh): (Vec<[u32; 2]>, Vec<Vec3>) = pairs
        .iter()
        .zip(history.iter())
        .filter(|(p, _)| local[p[0] as usize] != u32::MAX && local[p[1] as usize] != u32::MAX)
        .map(|(p, h)| ([local[p[0] as usize], local[p[1] as usize]], *h))
        .unzip();
    let start = sel.iter().map(|&i| soft[i]).collect();
    let mut s = unload::settler(spec, start, ks, None, spec.walls.clone());
    // Under (k_s, g) the tangential displacements are k / k_s times those of (k_s, g k_s / k).
    let up = (spec.coefficients.pp.kn / ks).max(1.0);
    s.set_contacts(lp, lh.iter().map(|h| scale(*h, up)).collect());
    let held: Vec<u32> = (0..sel.len() as u32)
        .filter(|&l| frozen[l as usize])
        .collect();
    let held = Held {
        soft: held.iter().map(|&l| soft[sel[l as usize]]).collect(),
        real: held.iter().map(|&l| x[sel[l as usize]]).collect(),
        index: held,
    };
    s.frozen = frozen;
    let ctl = unload::Control::fresh("wall layer", report, stop);
    unload::lower(&mut s, spec, layers, Some(&held), ctl)?;
    stats.steps = s.steps;
    stats.bead_steps = s.steps * s.x.len() as u64;
    for (l, &i) in sel.iter().enumerate() {
        x[i] = s.x[l];
    }
    // The bed's pairs: those of the settle that hold a free bead, the others as they were.
    let is_free = |g: u32| local[g as usize] != u32::MAX && !s.frozen[local[g as usize] as usize];
    let (sp, sh) = s.contacts();
    let mut all: Vec<([u32; 2], Vec3)> = pairs
        .iter()
        .zip(history.iter())
        .filter(|(p, _)| !is_free(p[0]) && !is_free(p[1]))
        .map(|(p, h)| (*p, *h))
        .chain(sp.iter().zip(&sh).filter_map(|(p, h)| {
            let (a, b) = (sel[p[0] as usize] as u32, sel[p[1] as usize] as u32);
            (is_free(a) || is_free(b)).then_some(([a, b], *h))
        }))
        .collect();
    all.par_sort_unstable_by(|a, b| a.0.cmp(&b.0));
    (*pairs, *history) = all.into_iter().unzip();
    Ok(stats)
}
