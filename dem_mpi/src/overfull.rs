//! The finish of the deposition on the ranks that own the grid's cells, with the
//! redistribution of overfull cells across their boxes. Each owner scans its own cells; when
//! a cell of the grid is overfull, every owner sends rank 0 its cells within a halo of every
//! overfull cell with their raw sums ([`coupling::redistribute::Region`]), rank 0
//! redistributes that region on the whole grid, in the whole grid's order, and hands each
//! owner its cells back; then every owner turns its sums into fields. The fields are so
//! bitwise the one-process deposition's however the cells are owned. A halo of one cell
//! holds the search of a bed that is overfull in scattered cells; a region too narrow for a
//! search is gathered again, wider ([`HALOS`]).

use crate::comm::Comm;
use anyhow::{bail, Result};
use coupling::redistribute::{self, OverfullScan, Region, RegionOutcome, REDISTRIBUTION_REACH};
use coupling::window::CellBox;
use coupling::{CouplingError, CouplingGrid, DemFields, DepositOptions, DepositionReport};
use coupling::{Depositor, DEM_COMPONENTS};

/// Halos (cells) of the regions gathered, narrowest first: the last is the search's reach,
/// which always holds it. At the paper's jet bed's lattice start (13,000 overfull cells) a
/// halo of one cell holds every search.
const HALOS: [usize; 3] = [1, 3, REDISTRIBUTION_REACH];

/// The cells of the grid one rank owns and finishes.
pub struct OwnedCells<'a> {
    /// The whole grid (rank 0, which redistributes; `None` on the others).
    pub whole: Option<&'a CouplingGrid>,
    /// The whole grid's cells along x, y and z.
    pub counts: [usize; 3],
    /// The box of cells this rank owns (empty where it owns none).
    pub owned: CellBox,
    /// The grid of the owned cells with its deposition scratch (`None` where it owns none).
    pub grid: Option<&'a mut (CouplingGrid, Depositor)>,
}

impl OwnedCells<'_> {
    /// Index in the whole grid of the owned box's cell `local`.
    fn global(&self, local: usize) -> usize {
        let (d, lo, n) = (self.owned.dims(), self.owned.lo, self.counts);
        let q = [local % d[0], (local / d[0]) % d[1], local / (d[0] * d[1])];
        ((lo[2] + q[2]) * n[1] + lo[1] + q[1]) * n[0] + lo[0] + q[0]
    }

    /// Index in the owned box of the whole grid's cell `cell` (one of the box).
    fn local(&self, cell: usize) -> usize {
        let (d, lo, n) = (self.owned.dims(), self.owned.lo, self.counts);
        let q = [cell % n[0], (cell / n[0]) % n[1], cell / (n[0] * n[1])];
        ((q[2] - lo[2]) * d[1] + q[1] - lo[1]) * d[0] + q[0] - lo[0]
    }

    /// Turns this rank's raw sums `raw` (blocks of its owned cells, every window's sums
    /// added) into the fields, redistributing the excess of overfull cells across the owners
    /// first; returns this rank's part of the report (peak solid fraction of its cells,
    /// deposited volume; overfull cells and redistributed volume on rank 0). Collective.
    ///
    /// # Errors
    /// Solid beyond the fluid cells' capacity, a block without room for a cell's excess, bad
    /// options: on every rank.
    pub fn finish(
        &mut self,
        comm: &Comm,
        opts: &DepositOptions,
        raw: &mut DemFields,
    ) -> Result<DepositionReport> {
        let smax = opts.max_solid_fraction;
        let found = match &self.grid {
            Some(g) => redistribute::scan(&g.0, smax, raw.as_slice()),
            None => OverfullScan::default(),
        };
        let mine: Vec<u64> = found
            .overfull
            .iter()
            .map(|&l| self.global(l) as u64)
            .collect();
        let totals = comm.sum_u64(&[mine.len() as u64, found.fluid_cells as u64]);
        let mut part = DepositionReport {
            peak_solid_fraction: found.peak_solid_fraction,
            ..DepositionReport::default()
        };
        if totals[0] > 0 {
            let volumes = comm.sum(&[found.solid_volume, found.capacity]);
            if volumes[0] > volumes[1] {
                // the same sums on every rank: every rank stops here
                return Err(CouplingError::InsufficientCapacity {
                    solid_volume: volumes[0],
                    capacity: volumes[1],
                }
                .into());
            }
            let everyone = comm.all_to_all(&vec![mine; comm.size]);
            let overfull: Vec<usize> = everyone.concat().iter().map(|&c| c as usize).collect();
            let counts = (totals[0] as usize, totals[1] as usize);
            self.redistribute(comm, smax, &overfull, counts, raw, &mut part)?;
        }
        let finished = match &mut self.grid {
            Some(g) => {
                let (grid, depositor) = (&g.0, &mut g.1);
                depositor.finish_redistributed(grid, opts, raw, &mut part)
            }
            None => Ok(()),
        };
        crate::coupled::agree(comm, "deposition", finished)?;
        Ok(part)
    }

    /// Redistributes the excess of the cells `overfull` (the whole grid's, `counts` = its
    /// overfull and fluid cells) on the region around them, gathered on rank 0, and writes
    /// this rank's cells of it back into `raw`. Collective.
    fn redistribute(
        &self,
        comm: &Comm,
        smax: f64,
        overfull: &[usize],
        counts: (usize, usize),
        raw: &mut DemFields,
        part: &mut DepositionReport,
    ) -> Result<()> {
        let n = self.owned.n_cells();
        for halo in HALOS {
            let cells = Region::cells_near(&self.owned, self.counts, overfull, halo);
            let data = raw.as_slice();
            let values: Vec<f64> = (0..DEM_COMPONENTS)
                .flat_map(|b| cells.iter().map(move |&c| (b, c)))
                .map(|(b, c)| data[b * n + self.local(c)])
                .collect();
            let index: Vec<u64> = cells.iter().map(|&c| c as u64).collect();
            let (indices, sums) = (comm.gather_to_root(&index), comm.gather_to_root(&values));
            let mut back = vec![Vec::new(); comm.size];
            let placed = match self.whole {
                Some(whole) => {
                    let parts: Vec<(Vec<usize>, Vec<f64>)> = indices
                        .iter()
                        .map(|i| i.iter().map(|&c| c as usize).collect())
                        .zip(sums)
                        .collect();
                    let mut region = Region::merge(&parts);
                    let done = region.redistribute(whole, smax, counts, part);
                    if let Ok(RegionOutcome::Placed) = done {
                        back = region.split();
                    }
                    done.map(|o| o == RegionOutcome::Placed)
                }
                None => Ok(true),
            };
            let placed = crate::coupled::agree(comm, "redistribution of overfull cells", placed)?;
            if comm.min(if placed { 1.0 } else { 0.0 }) == 0.0 {
                continue;
            }
            let mine = comm.all_to_all(&back).swap_remove(0);
            let out = raw.as_mut_slice();
            for (i, &c) in cells.iter().enumerate() {
                let l = self.local(c);
                for b in 0..DEM_COMPONENTS {
                    out[b * n + l] = mine[b * cells.len() + i];
                }
            }
            return Ok(());
        }
        bail!("a region of the search's whole reach did not hold its search")
    }
}
