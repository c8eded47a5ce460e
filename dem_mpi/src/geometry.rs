//! The coupling grid's geometry on the ranks: the whole grid (fluid fractions and the table
//! of nearest fluid cells, 12 B per cell) is held by rank 0 alone; every rank holds the
//! grid's frame (corner, cell edge, cells) and the window planner's layer tables
//! (2 (nx + ny + nz) values), and receives the geometry of the window its particles need
//! from rank 0, cut there from the whole grid ([`CouplingGrid::window`]) and rebuilt here
//! value for value ([`CouplingGrid::window_from_parts`]). A rank so holds the geometry of
//! its window only, not of the paper's 7.1 million cells (85 MB).

use crate::comm::Comm;
use crate::coupled::agree;
use anyhow::{bail, Result};
use coupling::window::{CellBox, WindowPlanner};
use coupling::{CouplingGrid, GridSpec};

/// The grid's geometry as one rank holds it.
pub struct GridGeometry {
    /// The whole grid's corner (m), cell edge (m) and cells.
    frame: GridSpec,
    /// The whole grid (rank 0 only).
    whole: Option<CouplingGrid>,
    /// Finds the window a rank's particles need (the same on every rank).
    planner: WindowPlanner,
}

impl GridGeometry {
    /// The geometry of the grid `frame` whose cells are owned as `owners` says (one box per
    /// rank), each owner holding the fluid fractions of its box as the fluid side sent them
    /// (`own`, empty where it owns none): rank 0 gathers them into the whole grid, builds the
    /// planner and broadcasts its layers. Collective.
    ///
    /// # Errors
    /// Fractions the grid refuses (on every rank).
    pub fn assemble(
        comm: &Comm,
        frame: &GridSpec,
        owners: &[CellBox],
        own: &[f64],
    ) -> Result<Self> {
        let parts = comm.gather_to_root(own);
        let whole = match comm.rank {
            0 => {
                let mut fractions = vec![0.0; frame.counts.iter().product()];
                for (o, part) in owners.iter().zip(&parts).filter(|(o, _)| !o.is_empty()) {
                    o.add_into(frame.counts, part, &mut fractions);
                }
                drop(parts);
                CouplingGrid::new(frame.origin, frame.dx, frame.counts, fractions).map(Some)
            }
            _ => Ok(None),
        };
        let whole = agree(comm, "the coupling grid", whole)?;
        let mut layers: Vec<f64> = match &whole {
            Some(g) => WindowPlanner::new(g)
                .layers()
                .into_iter()
                .map(|l| l as f64)
                .collect(),
            None => vec![0.0; 2 * frame.counts.iter().sum::<usize>()],
        };
        comm.broadcast(&mut layers);
        let layers: Vec<usize> = layers.into_iter().map(|l| l as usize).collect();
        let planner = agree(
            comm,
            "the window planner",
            WindowPlanner::from_layers(*frame, &layers),
        )?;
        Ok(GridGeometry {
            frame: *frame,
            whole,
            planner,
        })
    }

    /// The whole grid's corner (m), cell edge (m) and cells.
    pub fn frame(&self) -> &GridSpec {
        &self.frame
    }

    /// The whole grid's cells.
    pub fn n_cells(&self) -> usize {
        self.frame.counts.iter().product()
    }

    /// The whole grid, on rank 0 (`None` on the others).
    pub fn whole(&self) -> Option<&CouplingGrid> {
        self.whole.as_ref()
    }

    /// The window of the grid that every stencil of particles centred at `positions` (m)
    /// lies in ([`WindowPlanner::covering`]).
    pub fn covering(&self, positions: &[[f64; 3]]) -> CellBox {
        self.planner.covering(positions)
    }

    /// The grid of the window `wanted` of every rank that wants one (`None`: it keeps its
    /// own), cut by rank 0 from the whole grid and handed over: this rank's, if it wanted
    /// one, with every rank's `wanted` (in rank order). Collective.
    ///
    /// # Errors
    /// A window out of the grid (any rank's, named), or parts this rank refuses: on every
    /// rank.
    pub fn window(
        &self,
        comm: &Comm,
        wanted: Option<CellBox>,
    ) -> Result<(Option<CouplingGrid>, Vec<Option<CellBox>>)> {
        let mine: Vec<u64> = match wanted {
            Some(w) => std::iter::once(1)
                .chain(w.lo.iter().chain(&w.hi).map(|&c| c as u64))
                .collect(),
            None => vec![0; 7],
        };
        let all: Vec<Option<CellBox>> = comm
            .all_gather(&mine)
            .chunks_exact(7)
            .map(|b| {
                (b[0] == 1).then(|| CellBox {
                    lo: std::array::from_fn(|a| b[1 + a] as usize),
                    hi: std::array::from_fn(|a| b[4 + a] as usize),
                })
            })
            .collect();
        // the same boxes on every rank: every rank refuses the same one
        let n = self.frame.counts;
        let out = all
            .iter()
            .enumerate()
            .find_map(|(r, w)| w.filter(|w| !w.fits(n)).map(|w| (r, w)));
        if let Some((r, w)) = out {
            bail!("rank {r}'s window {w:?}: allowed a box of cells inside the grid's {n:?}");
        }
        if all.iter().all(Option::is_none) {
            return Ok((None, all));
        }
        let (fractions, table) = comm.scatter_pairs_from_root(|r| match (&self.whole, all[r]) {
            (Some(g), Some(w)) => {
                let cut = g.window(&w).expect("a box inside the grid");
                (
                    cut.fluid_fraction().to_vec(),
                    cut.nearest_fluid_table().to_vec(),
                )
            }
            _ => (Vec::new(), Vec::new()),
        });
        let built = match wanted {
            Some(w) => CouplingGrid::window_from_parts(&self.frame, &w, fractions, table).map(Some),
            None => Ok(None),
        };
        Ok((
            agree(comm, "the window's geometry from rank 0", built)?,
            all,
        ))
    }
}
