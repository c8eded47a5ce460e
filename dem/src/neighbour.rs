//! Neighbour search: a cell list sorts particles by cell (for memory locality), then a half
//! Verlet list (partners j > i within r_i + r_j + skin) and a particle-wall candidate list are
//! built. Lists are rebuilt only when some particle moved more than half the skin since the last
//! build. Tangential histories are carried across rebuilds by particle id; with
//! `only_touching` (the LIGGGHTS law, whose pair histories outlive the contact) a pair's history
//! is carried only if the pair overlaps at the rebuild, as LIGGGHTS's granular list build does.
//!
//! The list also fixes the chunk length used by the force pass: chunks of `chunk_len`
//! consecutive particles such that every partner of a particle in chunk c lies in chunk c or
//! c + 1. The chunk length depends only on the particle arrangement, never on the thread
//! count, which is what makes the force sums bitwise identical for any number of threads.

use crate::build_positions::BuildPositions;
use crate::frozen::is_frozen;
use crate::history::{HistoryPrecision, HistoryWord, PairHistory};
use crate::particles::Particles;
use crate::vec3::*;
use crate::wall::Wall;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Particles per block in the parallel list build (a fixed number: results do not depend on it).
const BUILD_BLOCK: usize = 4096;
/// Smallest chunk of the force pass (keeps per-task overhead low for small scenes).
const MIN_CHUNK: usize = 2048;

/// The half Verlet list with its per-contact tangential histories, and the wall candidates.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct NeighbourList {
    /// Verlet skin, m.
    pub skin: f64,
    /// CSR offsets into `partners` (length N + 1).
    pub offsets: Vec<u32>,
    /// Partner indices j > i.
    pub partners: Vec<u32>,
    /// Tangential displacement per entry (empty when particle-particle contacts are
    /// frictionless), m, in the precision of the run's law ([`crate::history`]).
    pub history: PairHistory,
    /// CSR offsets into `wall_ids` (length N + 1).
    pub wall_offsets: Vec<u32>,
    /// Wall index per candidate.
    pub wall_ids: Vec<u16>,
    /// Tangential displacement per wall candidate (empty when walls are frictionless), m.
    pub wall_history: Vec<Vec3>,
    /// Positions at the last build, m, in the precision of the run's law
    /// ([`crate::build_positions`]).
    pub position_at_build: BuildPositions,
    /// Chunk length of the force pass (see module doc).
    pub chunk_len: usize,
    /// Number of builds so far.
    pub builds: u64,
    /// The particles' common mass when all are equal (monodisperse), kg.
    pub uniform_mass: Option<f64>,
}

/// The cell grid of one build.
struct CellGrid {
    lo: Vec3,
    inv_h: f64,
    /// Cell counts along the axes in the order (fast, mid, slow).
    dims: [usize; 3],
    /// Spatial axis for (fast, mid, slow).
    axes: [usize; 3],
}

impl CellGrid {
    fn new(p: &Particles, cutoff: f64) -> CellGrid {
        let n = p.len();
        let (lo, hi) = bounding_box(&p.position);
        let ext = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
        // Slowest axis = longest extent: the slabs of the cell order are then as small as
        // possible, which keeps the chunk length (partner index span) short.
        let mut axes = [0usize, 1, 2];
        axes.sort_by(|&a, &b| ext[a].partial_cmp(&ext[b]).unwrap().then(a.cmp(&b)));
        let max_cells = 2 * n + 64;
        let mut h = cutoff.max(1e-300);
        loop {
            let dims = axes.map(|a| (ext[a] / h).floor() as usize + 1);
            let total = dims[0] as f64 * dims[1] as f64 * dims[2] as f64;
            if total <= max_cells as f64 {
                return CellGrid {
                    lo,
                    inv_h: 1.0 / h,
                    dims,
                    axes,
                };
            }
            h *= (total / max_cells as f64).cbrt() * 1.01;
        }
    }

    fn count(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    #[inline]
    fn coords(&self, x: Vec3) -> [usize; 3] {
        std::array::from_fn(|k| {
            let a = self.axes[k];
            let f = ((x[a] - self.lo[a]) * self.inv_h).floor();
            (f.max(0.0) as usize).min(self.dims[k] - 1)
        })
    }

    #[inline]
    fn index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }
}

/// Whether particles `i` and `j` overlap (the contact test of the force pass).
#[inline]
fn touching(p: &Particles, i: usize, j: u32) -> bool {
    let j = j as usize;
    let rsum = p.radius[i] + p.radius[j];
    norm2(sub(p.position[j], p.position[i])) < rsum * rsum
}

/// Sorts the particles by cell of `grid` (a stable counting sort, then [`Particles::permute`]):
/// returns `perm[new] = old` and the first particle of every cell (length cells + 1).
fn sort_by_cell(p: &mut Particles, grid: &CellGrid) -> (Vec<u32>, Vec<u32>) {
    let n = p.len();
    let cell_of: Vec<u32> = p
        .position
        .par_iter()
        .map(|&x| grid.index(grid.coords(x)) as u32)
        .collect();
    let ncell = grid.count();
    let mut cell_start = vec![0u32; ncell + 1];
    for &c in &cell_of {
        cell_start[c as usize + 1] += 1;
    }
    for c in 0..ncell {
        cell_start[c + 1] += cell_start[c];
    }
    let mut fill = cell_start.clone();
    let mut perm = vec![0u32; n];
    for (old, &c) in cell_of.iter().enumerate() {
        let slot = &mut fill[c as usize];
        perm[*slot as usize] = old as u32;
        *slot += 1;
    }
    drop(fill);
    drop(cell_of);
    p.permute(&perm);
    (perm, cell_start)
}

/// The half list of particles sorted by cell (`cell_start` from [`sort_by_cell`]): for every
/// i, the partners j > i in the 27 surrounding cells within r_i + r_j + `skin` (m), ascending,
/// as CSR (offsets, partners).
fn half_list(
    p: &Particles,
    grid: &CellGrid,
    cell_start: &[u32],
    skin: f64,
) -> (Vec<u32>, Vec<u32>) {
    let n = p.len();
    let blocks: Vec<(Vec<u32>, Vec<u32>)> = (0..n.div_ceil(BUILD_BLOCK))
        .into_par_iter()
        .map(|b| {
            let start = b * BUILD_BLOCK;
            let end = (start + BUILD_BLOCK).min(n);
            let mut counts = Vec::with_capacity(end - start);
            let mut list = Vec::with_capacity((end - start) * 8);
            let mut local = Vec::with_capacity(32);
            for i in start..end {
                local.clear();
                let xi = p.position[i];
                let ri = p.radius[i];
                let c = grid.coords(xi);
                // two frozen beads never meet (crate::frozen): their pair is left out
                let frozen_i = is_frozen(&p.frozen, i);
                for dz in -1i64..=1 {
                    let cz = c[2] as i64 + dz;
                    if cz < 0 || cz >= grid.dims[2] as i64 {
                        continue;
                    }
                    for dy in -1i64..=1 {
                        let cy = c[1] as i64 + dy;
                        if cy < 0 || cy >= grid.dims[1] as i64 {
                            continue;
                        }
                        let row = grid.index([0, cy as usize, cz as usize]);
                        let x0 = c[0].saturating_sub(1);
                        let x1 = (c[0] + 1).min(grid.dims[0] - 1);
                        let s = cell_start[row + x0] as usize;
                        let e = cell_start[row + x1 + 1] as usize;
                        for j in s.max(i + 1)..e {
                            if frozen_i && p.frozen[j] {
                                continue;
                            }
                            let cut = ri + p.radius[j] + skin;
                            if norm2(sub(p.position[j], xi)) < cut * cut {
                                local.push(j as u32);
                            }
                        }
                    }
                }
                local.sort_unstable();
                counts.push(local.len() as u32);
                list.extend_from_slice(&local);
            }
            // The block lists live together until they are joined: trimmed, they hold no more
            // than the joined list.
            list.shrink_to_fit();
            (counts, list)
        })
        .collect();
    let mut offsets = Vec::with_capacity(n + 1);
    offsets.push(0u32);
    let total: usize = blocks.iter().map(|b| b.1.len()).sum();
    let mut partners = Vec::with_capacity(total);
    for (counts, list) in blocks {
        push_counts(&mut offsets, &counts);
        partners.extend_from_slice(&list);
    }
    (offsets, partners)
}

/// Appends one block's per-particle entry counts to CSR `offsets`.
fn push_counts(offsets: &mut Vec<u32>, counts: &[u32]) {
    for &c in counts {
        let last = *offsets.last().unwrap();
        offsets.push(last + c);
    }
}

/// The force pass's chunk length: the largest partner index span j - i + 1 of the half list
/// (CSR `offsets`, `partners`), at least [`MIN_CHUNK`].
fn chunk_len(offsets: &[u32], partners: &[u32]) -> usize {
    let n = offsets.len() - 1;
    let span = (0..n)
        .into_par_iter()
        .map(|i| {
            let (s, e) = (offsets[i] as usize, offsets[i + 1] as usize);
            if e > s {
                partners[e - 1] as usize - i
            } else {
                0
            }
        })
        .max()
        .unwrap_or(0);
    (span + 1).max(MIN_CHUNK)
}

impl NeighbourList {
    /// An empty list with the given skin (m); the first call to [`NeighbourList::rebuild`] fills it.
    pub fn new(skin: f64) -> Self {
        NeighbourList {
            skin,
            ..Default::default()
        }
    }

    /// Squared displacement since the last build beyond which the list must be rebuilt
    /// (half the skin, squared), m^2.
    /// The stored positions' rounding is taken off the half skin, so a rebuild is never late.
    pub fn rebuild_displacement2(&self) -> f64 {
        (0.5 * self.skin - self.position_at_build.rounding())
            .max(0.0)
            .powi(2)
    }

    /// Sorts the particles by cell and rebuilds both lists, carrying tangential histories by id.
    /// `pp_history` / `pw_history` say whether particle-particle / particle-wall contacts have
    /// friction (only then are histories kept), `precision` how the pair histories are stored.
    /// `only_touching`: a particle-particle history is carried only when the pair overlaps
    /// now (|x_j - x_i|^2 < (r_i + r_j)^2), otherwise it starts at zero; used by laws whose
    /// histories survive separation ([`crate::contact::ContactLaw::PAIR_HISTORY_UNTIL_REBUILD`]).
    pub fn rebuild(
        &mut self,
        p: &mut Particles,
        walls: &[Wall],
        pp_history: bool,
        pw_history: bool,
        only_touching: bool,
        precision: HistoryPrecision,
    ) {
        let cutoff = 2.0 * p.max_radius() + self.skin;
        let grid = CellGrid::new(p, cutoff);
        let (perm, cell_start) = sort_by_cell(p, &grid);
        let (offsets, partners) = half_list(p, &grid, &cell_start, self.skin);
        drop(cell_start);
        self.set_history_precision(precision);
        let history = if pp_history {
            match &self.history {
                PairHistory::Double(old) => PairHistory::Double(self.carried_history(
                    old,
                    &perm,
                    &offsets,
                    &partners,
                    p,
                    only_touching,
                )),
                PairHistory::Single(old) => PairHistory::Single(self.carried_history(
                    old,
                    &perm,
                    &offsets,
                    &partners,
                    p,
                    only_touching,
                )),
            }
        } else {
            PairHistory::zeros(precision, 0)
        };
        // The old pair list has given its histories: free it before the wall lists are made.
        self.offsets = offsets;
        self.partners = partners;
        self.history = history;
        let (wall_offsets, wall_ids, wall_history) =
            self.wall_candidates(p, walls, &perm, pw_history);
        self.chunk_len = chunk_len(&self.offsets, &self.partners);
        self.wall_offsets = wall_offsets;
        self.wall_ids = wall_ids;
        self.wall_history = wall_history;
        // in place: no second copy of the positions
        self.position_at_build.record(&p.position, precision);
        self.builds += 1;
        let m0 = p.mass.first().copied().unwrap_or(0.0);
        self.uniform_mass = p.mass.par_iter().all(|&m| m == m0).then_some(m0);
    }

    /// The particle-particle histories of the new list (entries `offsets`, `partners` over the
    /// particles `now`, sorted by `perm[new] = old`): an old pair (a, b), a < b, stored under
    /// a, keeps its history (sign flipped when the order of the two turned), zero otherwise.
    #[allow(clippy::too_many_arguments)]
    fn carried_history<H: HistoryWord>(
        &self,
        old_hist: &[H],
        perm: &[u32],
        offsets: &[u32],
        partners: &[u32],
        now: &Particles,
        only_touching: bool,
    ) -> Vec<H> {
        if old_hist.is_empty() {
            return vec![H::ZERO; partners.len()];
        }
        let (old_off, old_partners) = (&self.offsets, &self.partners);
        // Filled in place, block by block: the new histories are allocated once, at their
        // length (a collect of unknown length would hold them twice while joining).
        let mut history = vec![H::ZERO; partners.len()];
        let n = now.len();
        let mut slices = Vec::with_capacity(n.div_ceil(BUILD_BLOCK));
        let mut rest: &mut [H] = &mut history;
        for b in 0..n.div_ceil(BUILD_BLOCK) {
            let (s, e) = (b * BUILD_BLOCK, ((b + 1) * BUILD_BLOCK).min(n));
            let (head, tail) = rest.split_at_mut((offsets[e] - offsets[s]) as usize);
            slices.push((s, e, head));
            rest = tail;
        }
        slices.into_par_iter().for_each(|(start, end, out)| {
            let base = offsets[start] as usize;
            for i in start..end {
                let oi = perm[i];
                for e in offsets[i] as usize..offsets[i + 1] as usize {
                    let oj = perm[partners[e] as usize];
                    let (a, b, sign) = if oi < oj {
                        (oi, oj, 1.0)
                    } else {
                        (oj, oi, -1.0)
                    };
                    let (s, t) = (
                        old_off[a as usize] as usize,
                        old_off[a as usize + 1] as usize,
                    );
                    if let Ok(k) = old_partners[s..t].binary_search(&b) {
                        if !only_touching || touching(now, i, partners[e]) {
                            let h = old_hist[s + k];
                            out[e - base] = if sign > 0.0 {
                                h
                            } else {
                                H::store(scale(h.load(), -1.0))
                            };
                        }
                    }
                }
            }
        });
        history
    }

    /// The wall candidates (walls within r + skin) of every particle of `p`, sorted by
    /// `perm[new] = old`: (CSR offsets, wall indices, histories carried from the old list when
    /// `pw_history`, otherwise none).
    fn wall_candidates(
        &self,
        p: &Particles,
        walls: &[Wall],
        perm: &[u32],
        pw_history: bool,
    ) -> (Vec<u32>, Vec<u16>, Vec<Vec3>) {
        let n = p.len();
        let skin = self.skin;
        let wall_blocks: Vec<(Vec<u32>, Vec<u16>, Vec<Vec3>)> = (0..n.div_ceil(BUILD_BLOCK))
            .into_par_iter()
            .map(|b| {
                let start = b * BUILD_BLOCK;
                let end = (start + BUILD_BLOCK).min(n);
                let mut counts = Vec::with_capacity(end - start);
                let mut ids = Vec::new();
                let mut hist = Vec::new();
                for (i, &old_i) in perm.iter().enumerate().take(end).skip(start) {
                    let mut c = 0;
                    let reach = p.radius[i] + skin;
                    // a frozen bead has no wall contacts (crate::frozen)
                    let held = is_frozen(&p.frozen, i);
                    for (w, wall) in walls.iter().enumerate().filter(|_| !held) {
                        let (phi, _) = wall.level_set(p.position[i], reach);
                        if phi < reach {
                            ids.push(w as u16);
                            c += 1;
                            if pw_history {
                                hist.push(self.old_wall_history(old_i as usize, w as u16));
                            }
                        }
                    }
                    counts.push(c);
                }
                (counts, ids, hist)
            })
            .collect();
        let mut wall_offsets = Vec::with_capacity(n + 1);
        wall_offsets.push(0u32);
        let mut wall_ids = Vec::new();
        let mut wall_history = Vec::new();
        for (counts, ids, hist) in wall_blocks {
            push_counts(&mut wall_offsets, &counts);
            wall_ids.extend_from_slice(&ids);
            wall_history.extend_from_slice(&hist);
        }
        (wall_offsets, wall_ids, wall_history)
    }

    fn old_wall_history(&self, old_i: usize, wall: u16) -> Vec3 {
        if self.wall_history.is_empty() || old_i + 1 >= self.wall_offsets.len() {
            return [0.0; 3];
        }
        let (s, e) = (
            self.wall_offsets[old_i] as usize,
            self.wall_offsets[old_i + 1] as usize,
        );
        (s..e)
            .find(|&k| self.wall_ids[k] == wall)
            .map(|k| self.wall_history[k])
            .unwrap_or([0.0; 3])
    }

    /// Stores the pair histories and the build positions in `precision` from now on (a no-op
    /// when they already are).
    pub fn set_history_precision(&mut self, precision: HistoryPrecision) {
        if self.history.precision() != precision {
            self.history = std::mem::take(&mut self.history).into_precision(precision);
        }
        if self.position_at_build.precision() != precision {
            self.position_at_build =
                std::mem::take(&mut self.position_at_build).into_precision(precision);
        }
    }

    /// Releases the lists' spare capacity (see [`Particles::shrink_to_fit`]).
    pub fn shrink_to_fit(&mut self) {
        for v in [
            &mut self.offsets,
            &mut self.partners,
            &mut self.wall_offsets,
        ] {
            v.shrink_to_fit();
        }
        self.wall_ids.shrink_to_fit();
        self.history.shrink_to_fit();
        self.wall_history.shrink_to_fit();
        self.position_at_build.shrink_to_fit();
    }

    /// Bytes held by the lists (capacity).
    pub fn heap_bytes(&self) -> usize {
        (self.offsets.capacity() + self.partners.capacity() + self.wall_offsets.capacity()) * 4
            + self.wall_ids.capacity() * 2
            + self.history.heap_bytes()
            + self.position_at_build.heap_bytes()
            + self.wall_history.capacity() * 24
    }
}
