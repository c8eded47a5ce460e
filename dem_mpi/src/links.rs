//! The sessions of one DEM rank with the fluid side: none where the rank owns no cells, one
//! for its box of cells, or one for each of the fluid side's boxes its box is made of (the
//! adjacent slabs of several OpenFOAM processors, when the fluid side runs more processors
//! than there are DEM ranks). Each session speaks the coupling protocol on its own box; the
//! rank assembles the gas of its box from them and hands each its part of the box's fields.

use crate::comm::Comm;
use anyhow::{bail, Result};
use coupled_dem::{check_first_step, ResumePoint};
use coupling::protocol::ErrorCode;
use coupling::window::CellBox;
use coupling::{DemFields, Incoming, Session, FLUID_COMPONENTS};

/// What every rank does next, the same on all.
pub enum Order {
    /// Answer fluid step `k` at `t` (s) of `dt_f` (s) with these gas fields (of this rank's
    /// owned cells; empty where it owns none: [`crate::coupled::RanksSide::gather_gas`] hands
    /// out the windows).
    Step {
        /// The fluid step.
        k: u64,
        /// Its start, s.
        t: f64,
        /// Its length, s.
        dt_f: f64,
        /// The gas fields (u_g, grad p: six blocks) of this rank's owned cells.
        gas: Vec<f64>,
    },
    /// The fluid side ended the run.
    End,
}

/// One DEM rank's sessions with the fluid side.
pub struct FluidLinks {
    /// The rank's owned cells (empty where it owns none).
    owned: CellBox,
    /// Each session with the box of the owned cells it exchanges (boxes that tile `owned`).
    parts: Vec<(CellBox, Session)>,
}

/// Copies the blocks `part` (of the cells of box `p`, inside `owned`) onto the same cells of
/// `block` (the blocks of the cells of `owned`), value for value.
fn place(owned: &CellBox, p: &CellBox, part: &[f64], block: &mut [f64]) {
    let (n, m) = (owned.n_cells(), p.n_cells());
    let local = p.from_base(owned.lo);
    for (b, values) in part.chunks_exact(m).enumerate() {
        let mut at = 0;
        for (start, len) in local.runs(owned.dims()) {
            block[b * n + start..b * n + start + len].copy_from_slice(&values[at..at + len]);
            at += len;
        }
    }
}

impl FluidLinks {
    /// The links of a rank owning `owned` through the sessions `parts` (each with its box;
    /// together they tile `owned`).
    pub fn new(owned: CellBox, parts: Vec<(CellBox, Session)>) -> Self {
        FluidLinks { owned, parts }
    }

    /// Whether the rank exchanges nothing with the fluid side.
    pub fn is_empty(&self) -> bool {
        self.parts.is_empty()
    }

    /// The fluid fractions of the owned cells, as the fluid side sent them (empty where the
    /// rank owns none).
    pub fn fractions(&self) -> Vec<f64> {
        let mut out = vec![0.0; self.owned.n_cells()];
        for (p, s) in &self.parts {
            place(&self.owned, p, s.grid().fluid_fraction(), &mut out);
        }
        out
    }

    /// Every owner of cells receives the next message of the fluid side over each of its
    /// sessions (the gas of its box); the ranks agree on the order (rank 0's, which every
    /// other session's must equal). `start`: the resume point the first step of a resumed
    /// run must match. Collective.
    ///
    /// # Errors
    /// A failed session, a step out of order, a payload of another size, sessions that
    /// disagree: on every rank.
    pub fn receive(
        &mut self,
        comm: &Comm,
        start: Option<ResumePoint>,
        fluid_steps: u64,
    ) -> Result<Order> {
        // [kind (0 step, 1 end, 2 failed, 3 no session), k, t, dt_f]
        let mut head = [3.0, 0.0, 0.0, 0.0];
        let mut gas = vec![0.0; FLUID_COMPONENTS * self.owned.n_cells()];
        let mut failure = None;
        for (i, (p, s)) in self.parts.iter_mut().enumerate() {
            let (got, text) = receive_one(s, p, &self.owned, &mut gas, start, fluid_steps);
            if failure.is_none() {
                failure = text;
            }
            if i > 0 && failure.is_none() && got != head {
                failure = Some(format!(
                    "rank {}: the fluid side's boxes sent {head:?} and {got:?} ([kind, step, t, dt_f])",
                    comm.rank
                ));
            }
            head = got;
        }
        let mut order = head;
        comm.broadcast(&mut order);
        if failure.is_none() && head[0] != 3.0 && head != order {
            failure = Some(format!(
                "rank {} received {head:?} from the fluid side, rank 0 {order:?} ([kind, step, t, dt_f])",
                comm.rank
            ));
        }
        if comm.max(if failure.is_some() { 1.0 } else { 0.0 }) > 0.0 {
            bail!(
                "{}",
                failure.unwrap_or_else(|| "another rank lost the fluid side".into())
            );
        }
        if self.is_empty() {
            gas.clear();
        }
        match order[0] as u8 {
            0 => Ok(Order::Step {
                k: order[1] as u64,
                t: order[2],
                dt_f: order[3],
                gas,
            }),
            _ => Ok(Order::End),
        }
    }

    /// Sends every session its part of the fields `fields` of the owned cells, as the
    /// answer to step `k` ending at `t` (s) after `dt_f` (s).
    ///
    /// # Errors
    /// A failed send, naming the step.
    pub fn send_dem_fields(&mut self, k: u64, t: f64, dt_f: f64, fields: &DemFields) -> Result<()> {
        let owned = self.owned;
        for (p, s) in &mut self.parts {
            let sent = match *p == owned {
                true => s.send_dem_fields(k, t, dt_f, fields),
                false => {
                    let mut part = DemFields::new(p.n_cells());
                    let mut values = Vec::new();
                    p.from_base(owned.lo)
                        .extract(owned.dims(), fields.as_slice(), &mut values);
                    part.as_mut_slice().copy_from_slice(&values);
                    s.send_dem_fields(k, t, dt_f, &part)
                }
            };
            sent.map_err(|e| anyhow::anyhow!("DEM side: sending step {k}: {e}"))?;
        }
        Ok(())
    }

    /// Tells every session's fluid side that the DEM side failed.
    pub fn send_error(&mut self, code: ErrorCode, text: &str) {
        for (_, s) in &mut self.parts {
            s.send_error(code, text);
        }
    }
}

/// Receives the next message of session `s` (box `p` of the owned box `owned`), placing a
/// step's gas into `gas`: its [kind, k, t, dt_f] and the failure it found, if any.
fn receive_one(
    s: &mut Session,
    p: &CellBox,
    owned: &CellBox,
    gas: &mut [f64],
    start: Option<ResumePoint>,
    fluid_steps: u64,
) -> ([f64; 4], Option<String>) {
    let n = p.n_cells();
    match s.receive() {
        Ok(Incoming::Step(m)) => {
            let (k, t, dt_f) = (m.header.step, m.header.t, m.header.dt_f);
            match check_first_step(start, fluid_steps, k, t, dt_f) {
                Ok(()) if m.payload().len() == FLUID_COMPONENTS * n => {
                    place(owned, p, m.payload(), gas);
                    ([0.0, k as f64, t, dt_f], None)
                }
                Ok(()) => {
                    let text = format!(
                        "fluid step {k}: {} values, {} expected",
                        m.payload().len(),
                        FLUID_COMPONENTS * n
                    );
                    ([2.0, 0.0, 0.0, 0.0], Some(text))
                }
                Err(text) => {
                    drop(m);
                    s.send_error(ErrorCode::StepOrder, &text);
                    ([2.0, 0.0, 0.0, 0.0], Some(text))
                }
            }
        }
        Ok(Incoming::Shutdown { step }) => {
            let _ = s.shutdown();
            eprintln!("DEM side: the fluid side of box {p:?} ended the run after step {step}");
            ([1.0, 0.0, 0.0, 0.0], None)
        }
        Err(e) => ([2.0, 0.0, 0.0, 0.0], Some(format!("DEM side: {e}"))),
    }
}
