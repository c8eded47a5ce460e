//! Redistribution of the excess of overfull cells. A cell whose deposited solid volume exceeds
//! `max_solid_fraction` times its fluid volume hands the excess, with the matching share of
//! its beta and beta u_p sums, to the nearest fluid cells with room: breadth-first over the
//! 26-connected fluid cells of the (2R+1)^3 block around it (R = [`REDISTRIBUTION_REACH`]),
//! each cell filled to the limit before the next. The overfull cells are taken in the grid's
//! index order, each seeing the sums the earlier ones left; no cell becomes overfull by
//! receiving, so the set of overfull cells is the one before the redistribution.
//!
//! The same search serves the whole grid ([`redistribute_grid`], one process) and a
//! [`Region`] of it: the cells within R of every overfull cell, gathered from the ranks that
//! own them ([`Region::cells_near`], [`Region::merge`], [`Region::split`]). The search reads
//! and writes only cells of the block around the cell it empties, so on a region its result
//! is bitwise the whole grid's there, however the cells are owned.

use crate::error::{CouplingError, Result};
use crate::grid::CouplingGrid;
use crate::window::CellBox;
use crate::{DepositionReport, DEM_COMPONENTS};
use std::collections::VecDeque;

/// How far (cells, in each direction: a (2R+1)^3 block) the redistribution searches for room
/// for one cell's excess before it gives up with [`CouplingError::OverpackedRegion`]. A settled or
/// fluidized bed places its excess within one or two cells; a bed packed above the limit
/// everywhere would need a search through the whole bed per cell (quadratic in the cells).
pub const REDISTRIBUTION_REACH: usize = 10;

/// Cells along each side of the searched block.
const SIDE: usize = 2 * REDISTRIBUTION_REACH + 1;

/// The raw sums a search moves, of `n = vol.len()` storage slots: solid volume (m^3),
/// `sum w V_p beta_p` (kg/s) and `sum w V_p beta_p u_p` (N, three blocks of `n`).
struct Sums<'a> {
    vol: &'a mut [f64],
    vbeta: &'a mut [f64],
    vbu: &'a mut [f64],
}

impl<'a> Sums<'a> {
    /// The sums of a block in protocol layout (five blocks of `n` cells; the eps_g block
    /// holding the solid volume).
    fn of(data: &'a mut [f64]) -> Self {
        let n = data.len() / DEM_COMPONENTS;
        let (vol, rest) = data.split_at_mut(n);
        let (vbeta, vbu) = rest.split_at_mut(n);
        Sums { vol, vbeta, vbu }
    }

    /// Moves the fraction `share` of the beta sums `b0`, `bu0` of an overfull cell (and the
    /// volume `dv`) onto slot `s`.
    fn add(&mut self, s: usize, dv: f64, share: f64, b0: f64, bu0: [f64; 3]) {
        let n = self.vol.len();
        self.vol[s] += dv;
        self.vbeta[s] += share * b0;
        self.vbu[s] += share * bu0[0];
        self.vbu[n + s] += share * bu0[1];
        self.vbu[2 * n + s] += share * bu0[2];
    }
}

/// What the search for one overfull cell's room ended with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Found {
    /// The excess is placed.
    Placed,
    /// The search reached a cell whose sums are not held (a [`Region`] too narrow).
    Outside,
}

/// Scratch of the breadth-first search: a stamp per cell of the block, the queue.
#[derive(Debug, Clone)]
pub(crate) struct Search {
    stamp: Vec<u32>,
    epoch: u32,
    queue: VecDeque<usize>,
}

impl Default for Search {
    fn default() -> Self {
        Search {
            stamp: vec![0; SIDE * SIDE * SIDE],
            epoch: 0,
            queue: VecDeque::new(),
        }
    }
}

/// The counts the refusal of an overpacked region names.
#[derive(Debug, Clone, Copy)]
struct Counts {
    overfull_cells: usize,
    fluid_cells: usize,
}

impl Search {
    /// Index in the block around `centre` of the cell `q` (within the block).
    fn local(centre: [usize; 3], q: [usize; 3]) -> usize {
        let r = REDISTRIBUTION_REACH;
        let o: [usize; 3] = std::array::from_fn(|a| q[a] + r - centre[a]);
        (o[2] * SIDE + o[1]) * SIDE + o[0]
    }

    /// Places the excess of the overfull cell `c` (its sums in slot `sc`) into the fluid
    /// cells of its block with room, breadth-first; `slot` says where a cell's sums are held.
    /// On [`Found::Outside`] the sums are left part-way and must be discarded.
    fn spread(
        &mut self,
        grid: &CouplingGrid,
        smax: f64,
        (c, sc): (usize, usize),
        slot: &dyn Fn(usize) -> Option<usize>,
        s: &mut Sums<'_>,
        counts: Counts,
    ) -> Result<Found> {
        let n = s.vol.len();
        let cap = |m: usize| smax * grid.fluid_volume(m);
        let excess = s.vol[sc] - cap(c);
        let share_total = excess / s.vol[sc];
        let (b0, bu0) = (s.vbeta[sc], [s.vbu[sc], s.vbu[n + sc], s.vbu[2 * n + sc]]);
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            self.stamp.fill(0);
            self.epoch = 1;
        }
        let centre = grid.ijk(c);
        let r = REDISTRIBUTION_REACH;
        let dims = grid.counts();
        let lo: [usize; 3] = std::array::from_fn(|a| centre[a].saturating_sub(r));
        let hi: [usize; 3] = std::array::from_fn(|a| (centre[a] + r + 1).min(dims[a]));
        self.queue.clear();
        self.stamp[Self::local(centre, centre)] = self.epoch;
        self.queue.push_back(c);
        let mut left = excess;
        while left > 0.0 {
            let Some(m) = self.queue.pop_front() else {
                return Err(CouplingError::OverpackedRegion {
                    cell: centre,
                    max_solid_fraction: smax,
                    reach: r,
                    overfull_cells: counts.overfull_cells,
                    fluid_cells: counts.fluid_cells,
                });
            };
            if m != c {
                let Some(sm) = slot(m) else {
                    return Ok(Found::Outside);
                };
                let room = cap(m) - s.vol[sm];
                if room > 0.0 {
                    let dv = room.min(left);
                    s.add(sm, dv, dv / excess * share_total, b0, bu0);
                    left -= dv;
                    if left <= 0.0 {
                        break;
                    }
                }
            }
            let [i, j, k] = grid.ijk(m);
            for kk in k.saturating_sub(1).max(lo[2])..(k + 2).min(hi[2]) {
                for jj in j.saturating_sub(1).max(lo[1])..(j + 2).min(hi[1]) {
                    for ii in i.saturating_sub(1).max(lo[0])..(i + 2).min(hi[0]) {
                        let at = Self::local(centre, [ii, jj, kk]);
                        let q = grid.index(ii, jj, kk);
                        if self.stamp[at] != self.epoch && grid.is_fluid(q) {
                            self.stamp[at] = self.epoch;
                            self.queue.push_back(q);
                        }
                    }
                }
            }
        }
        s.vol[sc] -= excess;
        s.vbeta[sc] -= share_total * b0;
        s.vbu[sc] -= share_total * bu0[0];
        s.vbu[n + sc] -= share_total * bu0[1];
        s.vbu[2 * n + sc] -= share_total * bu0[2];
        Ok(Found::Placed)
    }
}

/// What a grid's (or an owner's) raw sums hold before the redistribution.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OverfullScan {
    /// The overfull cells, ascending (cell indices of the scanned grid).
    pub overfull: Vec<usize>,
    /// Largest solid fraction of a fluid cell (dimensionless).
    pub peak_solid_fraction: f64,
    /// Cells with fluid volume.
    pub fluid_cells: usize,
    /// Solid volume of all cells (m^3, compensated sum).
    pub solid_volume: f64,
    /// Solid volume the fluid cells hold at the limit (m^3).
    pub capacity: f64,
}

/// Scans the raw sums `data` (protocol layout, the eps_g block holding the solid volume) of
/// `grid` at the limit `smax`.
pub fn scan(grid: &CouplingGrid, smax: f64, data: &[f64]) -> OverfullScan {
    let n = grid.n_cells();
    let mut out = OverfullScan {
        capacity: smax * grid.total_fluid_volume(),
        ..OverfullScan::default()
    };
    let mut total = crate::deposit::Neumaier::default();
    for (c, &v) in data[..n].iter().enumerate() {
        total.add(v);
        let vf = grid.fluid_volume(c);
        if vf > 0.0 {
            out.fluid_cells += 1;
            out.peak_solid_fraction = out.peak_solid_fraction.max(v / vf);
        }
        if v > smax * vf {
            out.overfull.push(c);
        }
    }
    out.solid_volume = total.sum();
    out
}

/// Redistributes the excess of every overfull cell of the raw sums `data` (protocol layout)
/// of the whole grid `grid`, filling the report's peak solid fraction, overfull cells and
/// redistributed volume.
///
/// # Errors
/// [`CouplingError::InsufficientCapacity`] when the solid exceeds the fluid cells' capacity,
/// [`CouplingError::OverpackedRegion`] when a cell's block has no room for its excess.
pub(crate) fn redistribute_grid(
    search: &mut Search,
    grid: &CouplingGrid,
    smax: f64,
    data: &mut [f64],
    report: &mut DepositionReport,
) -> Result<()> {
    let found = scan(grid, smax, data);
    report.peak_solid_fraction = report.peak_solid_fraction.max(found.peak_solid_fraction);
    if found.overfull.is_empty() {
        return Ok(());
    }
    if found.solid_volume > found.capacity {
        return Err(CouplingError::InsufficientCapacity {
            solid_volume: found.solid_volume,
            capacity: found.capacity,
        });
    }
    let counts = Counts {
        overfull_cells: found.overfull.len(),
        fluid_cells: found.fluid_cells,
    };
    let mut sums = Sums::of(data);
    for &c in &found.overfull {
        report.overfull_cells += 1;
        report.redistributed_volume += sums.vol[c] - smax * grid.fluid_volume(c);
        // every cell's sums are held: the search cannot leave them
        search.spread(grid, smax, (c, c), &Some, &mut sums, counts)?;
    }
    Ok(())
}

/// Cells of a grid (ascending indices) with their raw deposition sums (five blocks of
/// `cells.len()` values, in protocol order): the part of the grid a redistribution reads and
/// writes when its cells are owned by several ranks.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Region {
    /// Cell indices of the whole grid, ascending.
    pub cells: Vec<usize>,
    /// Their raw sums, five blocks.
    pub sums: Vec<f64>,
    /// Where each cell came from in [`Region::merge`]: (part, index in it).
    origin: Vec<(u32, u32)>,
    /// The cells of each part merged.
    sizes: Vec<usize>,
}

/// What a redistribution on a [`Region`] ended with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RegionOutcome {
    /// Every excess is placed; the region's sums are the whole grid's redistributed sums.
    Placed,
    /// A search reached a cell outside the region: its sums are left part-way; gather a
    /// region with a wider halo (one of [`REDISTRIBUTION_REACH`] always suffices).
    TooNarrow,
}

impl Region {
    /// The cells of the box `owned` of a grid of `counts` cells that lie within `halo` cells
    /// (along every axis) of one of the cells `overfull` (indices of that grid, any order),
    /// ascending: an owner's part of the region of a halo.
    pub fn cells_near(
        owned: &CellBox,
        counts: [usize; 3],
        overfull: &[usize],
        halo: usize,
    ) -> Vec<usize> {
        if owned.is_empty() || overfull.is_empty() {
            return Vec::new();
        }
        // marks on the owned box grown by the halo, dilated one axis at a time
        let grown = CellBox {
            lo: std::array::from_fn(|a| owned.lo[a].saturating_sub(halo)),
            hi: std::array::from_fn(|a| (owned.hi[a] + halo).min(counts[a])),
        };
        let d = grown.dims();
        let at = |p: [usize; 3]| (p[2] * d[1] + p[1]) * d[0] + p[0];
        let mut mark = vec![false; grown.n_cells()];
        for &o in overfull {
            let q = [
                o % counts[0],
                (o / counts[0]) % counts[1],
                o / (counts[0] * counts[1]),
            ];
            if (0..3).all(|a| q[a] >= grown.lo[a] && q[a] < grown.hi[a]) {
                mark[at(std::array::from_fn(|a| q[a] - grown.lo[a]))] = true;
            }
        }
        for axis in 0..3 {
            dilate(&mut mark, d, axis, halo);
        }
        let mut out = Vec::new();
        for k in owned.lo[2]..owned.hi[2] {
            for j in owned.lo[1]..owned.hi[1] {
                for i in owned.lo[0]..owned.hi[0] {
                    let p = [i - grown.lo[0], j - grown.lo[1], k - grown.lo[2]];
                    if mark[at(p)] {
                        out.push((k * counts[1] + j) * counts[0] + i);
                    }
                }
            }
        }
        out.sort_unstable();
        out
    }

    /// The region of the owners' parts: each its cells (disjoint from the others') and
    /// their sums (five blocks of its cells), as [`Region::cells_near`] and the owner's
    /// fields give them.
    pub fn merge(parts: &[(Vec<usize>, Vec<f64>)]) -> Region {
        let mut at: Vec<(usize, u32, u32)> = parts
            .iter()
            .enumerate()
            .flat_map(|(p, (cells, _))| {
                cells
                    .iter()
                    .enumerate()
                    .map(move |(i, &c)| (c, p as u32, i as u32))
            })
            .collect();
        at.sort_unstable_by_key(|t| t.0);
        let m = at.len();
        let mut sums = vec![0.0; DEM_COMPONENTS * m];
        for (slot, &(_, p, i)) in at.iter().enumerate() {
            let (cells, values) = &parts[p as usize];
            let k = cells.len();
            for b in 0..DEM_COMPONENTS {
                sums[b * m + slot] = values[b * k + i as usize];
            }
        }
        Region {
            cells: at.iter().map(|t| t.0).collect(),
            sums,
            origin: at.iter().map(|t| (t.1, t.2)).collect(),
            sizes: parts.iter().map(|p| p.0.len()).collect(),
        }
    }

    /// The region's sums handed back to the parts [`Region::merge`] took: each part's cells
    /// in its order, five blocks, as the part was laid out (empty for a region not merged).
    pub fn split(&self) -> Vec<Vec<f64>> {
        let m = self.cells.len();
        let mut out: Vec<Vec<f64>> = self
            .sizes
            .iter()
            .map(|&k| vec![0.0; DEM_COMPONENTS * k])
            .collect();
        for (slot, &(p, i)) in self.origin.iter().enumerate() {
            let k = self.sizes[p as usize];
            for b in 0..DEM_COMPONENTS {
                out[p as usize][b * k + i as usize] = self.sums[b * m + slot];
            }
        }
        out
    }

    /// Redistributes the excess of the region's overfull cells on the whole grid `grid` at
    /// the limit `smax` (the whole grid's `overfull_cells` and `fluid_cells` for a refusal),
    /// adding the overfull cells and their excess to `report`. Bitwise the whole grid's
    /// redistribution on these cells when it returns [`RegionOutcome::Placed`].
    ///
    /// # Errors
    /// [`CouplingError::OverpackedRegion`] when a cell's block has no room for its excess.
    pub fn redistribute(
        &mut self,
        grid: &CouplingGrid,
        smax: f64,
        (overfull_cells, fluid_cells): (usize, usize),
        report: &mut DepositionReport,
    ) -> Result<RegionOutcome> {
        let counts = Counts {
            overfull_cells,
            fluid_cells,
        };
        let cells = &self.cells;
        let slot = |m: usize| cells.binary_search(&m).ok();
        let mut sums = Sums::of(&mut self.sums);
        let mut search = Search::default();
        let (mut over, mut moved) = (0usize, 0.0);
        for (sc, &c) in cells.iter().enumerate() {
            let excess = sums.vol[sc] - smax * grid.fluid_volume(c);
            if excess <= 0.0 {
                continue;
            }
            over += 1;
            moved += excess;
            if search.spread(grid, smax, (c, sc), &slot, &mut sums, counts)? == Found::Outside {
                return Ok(RegionOutcome::TooNarrow);
            }
        }
        report.overfull_cells += over;
        report.redistributed_volume += moved;
        Ok(RegionOutcome::Placed)
    }
}

/// Marks every cell of `mark` (a box of `d` cells, x fastest) within `halo` cells along
/// `axis` of a marked one.
fn dilate(mark: &mut [bool], d: [usize; 3], axis: usize, halo: usize) {
    if halo == 0 {
        return;
    }
    let stride = [1, d[0], d[0] * d[1]][axis];
    let len = d[axis];
    let lines = mark.len() / len;
    let mut line = vec![false; len];
    for l in 0..lines {
        // the first cell of line l: the other two axes' index
        let start = match axis {
            0 => l * d[0],
            1 => (l / d[0]) * d[0] * d[1] + l % d[0],
            _ => l,
        };
        let mut last: Option<usize> = None;
        for (t, v) in line.iter_mut().enumerate() {
            *v = mark[start + t * stride];
        }
        // distance to the nearest mark, forward then backward
        let mut out = vec![false; len];
        for t in 0..len {
            if line[t] {
                last = Some(t);
            }
            out[t] = last.is_some_and(|s| t - s <= halo);
        }
        last = None;
        for t in (0..len).rev() {
            if line[t] {
                last = Some(t);
            }
            out[t] |= last.is_some_and(|s| s - t <= halo);
        }
        for (t, v) in out.iter().enumerate() {
            mark[start + t * stride] = *v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::window::{grid_of, owner_boxes};

    const COUNTS: [usize; 3] = [24, 10, 20];
    const SMAX: f64 = 0.7;

    /// A pseudo-random number in [0, 1) from `i` (a 64-bit LCG step, hashed).
    fn rnd(i: u64) -> f64 {
        let x = i
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((x ^ (x >> 29)) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A grid of cut cells (fractions 0.2-1) and a few covered ones (fraction 0), 2 mm cells.
    fn grid() -> CouplingGrid {
        let n: usize = COUNTS.iter().product();
        let fractions = (0..n)
            .map(|c| match rnd(c as u64 + 7) {
                f if f < 0.05 => 0.0,
                f if f < 0.25 => 0.2 + f,
                _ => 1.0,
            })
            .collect();
        CouplingGrid::new([0.0; 3], 0.002, COUNTS, fractions).unwrap()
    }

    /// Raw sums of `grid`: solid at 0.3-0.62 of the limit in most fluid cells, overfull
    /// (1.05-1.4 of it) in one cell of 60 and at 1.6 of it in a cluster of 5 x 10 x 5 cells
    /// across the middle of x and z, where the owners below are cut (its excess needs two
    /// rings of cells around it); beta and beta u sums of either sign.
    fn sums(grid: &CouplingGrid) -> Vec<f64> {
        let n = grid.n_cells();
        let mut data = vec![0.0; DEM_COMPONENTS * n];
        for c in 0..n {
            let cap = SMAX * grid.fluid_volume(c);
            let [i, _, k] = grid.ijk(c);
            let near_cut = (10..15).contains(&i) && (8..13).contains(&k);
            let f = match rnd(c as u64 + 1001) {
                _ if near_cut => 1.6,
                f if f < 1.0 / 60.0 => 1.05 + 20.0 * f,
                f => 0.3 + 0.32 * f,
            };
            data[c] = f * cap;
            for b in 1..DEM_COMPONENTS {
                data[b * n + c] = (rnd((b * n + c) as u64) - 0.3) * 1e-3;
            }
        }
        data
    }

    /// The whole grid's redistribution, done by owners of boxes as the ranks do it: each
    /// owner scans its own cells, sends the cells within `halo` of every overfull cell with
    /// their sums, the merged region is redistributed on the whole grid, and each owner gets
    /// its cells back; `None` when the region was too narrow.
    fn by_owners(
        grid: &CouplingGrid,
        data: &[f64],
        owners: &[CellBox],
        halo: usize,
    ) -> Option<(Vec<f64>, DepositionReport)> {
        let n = grid.n_cells();
        let index = |b: &CellBox, l: usize| {
            let d = b.dims();
            let q = [l % d[0], (l / d[0]) % d[1], l / (d[0] * d[1])];
            grid.index(b.lo[0] + q[0], b.lo[1] + q[1], b.lo[2] + q[2])
        };
        let mut overfull = Vec::new();
        let mut fluid_cells = 0;
        for b in owners {
            let mut own = Vec::new();
            b.extract(COUNTS, data, &mut own);
            let found = scan(&grid_of(grid, b).unwrap(), SMAX, &own);
            overfull.extend(found.overfull.iter().map(|&l| index(b, l)));
            fluid_cells += found.fluid_cells;
        }
        let parts: Vec<(Vec<usize>, Vec<f64>)> = owners
            .iter()
            .map(|b| {
                let cells = Region::cells_near(b, COUNTS, &overfull, halo);
                let vals = (0..DEM_COMPONENTS)
                    .flat_map(|k| cells.iter().map(move |&c| data[k * n + c]))
                    .collect();
                (cells, vals)
            })
            .collect();
        let mut region = Region::merge(&parts);
        let mut report = DepositionReport::default();
        let counts = (overfull.len(), fluid_cells);
        match region
            .redistribute(grid, SMAX, counts, &mut report)
            .unwrap()
        {
            RegionOutcome::TooNarrow => return None,
            RegionOutcome::Placed => {}
        }
        let mut out = data.to_vec();
        for ((cells, _), back) in parts.iter().zip(region.split()) {
            for (i, &c) in cells.iter().enumerate() {
                for k in 0..DEM_COMPONENTS {
                    out[k * n + c] = back[k * cells.len() + i];
                }
            }
        }
        Some((out, report))
    }

    /// Owners on slabs along x and on a 2 x 1 x 2 grid of boxes (cut through the overfull
    /// cluster) give bitwise the whole grid's redistribution from a region of halo R; a halo
    /// of one cell is too narrow for this packing (the cluster's excess travels further) and
    /// says so instead of giving other sums.
    #[test]
    fn owners_give_the_whole_grids_redistribution_bitwise() {
        let g = grid();
        let raw = sums(&g);
        let mut whole = raw.clone();
        let mut report = DepositionReport::default();
        redistribute_grid(&mut Search::default(), &g, SMAX, &mut whole, &mut report).unwrap();
        assert!(report.overfull_cells > 280, "{report:?}");
        for shape in [[3, 1, 1], [2, 1, 2], [1, 1, 1]] {
            let owners = owner_boxes(COUNTS, shape);
            let (got, rep) = by_owners(&g, &raw, &owners, REDISTRIBUTION_REACH).unwrap();
            assert_eq!(rep.overfull_cells, report.overfull_cells, "{shape:?}");
            assert_eq!(
                rep.redistributed_volume.to_bits(),
                report.redistributed_volume.to_bits()
            );
            let same = got
                .iter()
                .zip(&whole)
                .all(|(a, b)| a.to_bits() == b.to_bits());
            assert!(same, "owners {shape:?} differ from the whole grid");
            assert!(
                by_owners(&g, &raw, &owners, 1).is_none(),
                "a one-cell halo holds the cluster's search ({shape:?})"
            );
        }
    }

    /// The cells near a set of cells are those within the halo along every axis (the
    /// Chebyshev distance), against a direct count, on an inner box of the grid.
    #[test]
    fn cells_near_are_those_within_the_halo_along_every_axis() {
        let g = grid();
        let owned = CellBox {
            lo: [5, 2, 3],
            hi: [17, 9, 12],
        };
        let seeds = [g.index(0, 0, 0), g.index(20, 5, 15), g.index(10, 9, 7)];
        for halo in [0, 2, 5] {
            let got = Region::cells_near(&owned, COUNTS, &seeds, halo);
            let want: Vec<usize> = (0..g.n_cells())
                .filter(|&c| {
                    let q = g.ijk(c);
                    (0..3).all(|a| q[a] >= owned.lo[a] && q[a] < owned.hi[a])
                        && seeds.iter().any(|&s| {
                            let p = g.ijk(s);
                            (0..3).all(|a| q[a].abs_diff(p[a]) <= halo)
                        })
                })
                .collect();
            assert_eq!(got, want, "halo {halo}");
        }
    }

    /// A block with no room within R of an overfull cell is refused by name, on the whole
    /// grid and on a region: every fluid cell at the limit but one above it.
    #[test]
    fn a_cell_whose_block_is_full_is_refused() {
        let g = CouplingGrid::all_fluid([0.0; 3], 0.002, [30, 4, 30]).unwrap();
        let n = g.n_cells();
        let mut data = vec![0.0; DEM_COMPONENTS * n];
        for (c, v) in data[..n].iter_mut().enumerate() {
            *v = SMAX * g.fluid_volume(c);
        }
        let c = g.index(15, 2, 15);
        data[c] *= 1.5;
        // room far away: the corner cell is empty, outside the block
        data[0] = 0.0;
        let err = redistribute_grid(
            &mut Search::default(),
            &g,
            SMAX,
            &mut data.clone(),
            &mut DepositionReport::default(),
        )
        .unwrap_err();
        assert!(matches!(
            err,
            CouplingError::OverpackedRegion {
                cell: [15, 2, 15],
                ..
            }
        ));
        let all: Vec<usize> = (0..n).collect();
        let vals = data.clone();
        let mut region = Region::merge(&[(all, vals)]);
        let err = region
            .redistribute(&g, SMAX, (1, n), &mut DepositionReport::default())
            .unwrap_err();
        assert!(
            err.to_string().contains("coupling.max_solid_fraction"),
            "{err}"
        );
    }
}
