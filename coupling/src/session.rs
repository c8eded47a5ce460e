//! The two sides' step API over a [`Channel`]: handshake, per-step messages, shutdown and
//! errors, as PROTOCOL.md describes. The fluid side leads.

use crate::copy::first_non_finite;
use crate::error::{CouplingError, Result};
use crate::fields::{DemFields, FluidFieldsView, DEM_COMPONENTS, FLUID_COMPONENTS};
use crate::grid::CouplingGrid;
use crate::link::Link;
use crate::message::{Loan, Received};
use crate::protocol::{
    encode_text, error_from_message, Description, ErrorCode, Header, Kind, DESCRIPTION_LEN,
    HEADER_LEN, MAX_ERROR_TEXT, PROTOCOL_VERSION, WORD_CHECKED,
};
use crate::transport::{Channel, ChannelConfig, Side};
use std::sync::Arc;
use std::time::Duration;

/// Grid geometry as one side knows it before the handshake (no fluid fractions).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridSpec {
    /// Lower corner (m).
    pub origin: [f64; 3],
    /// Cell edge (m).
    pub dx: f64,
    /// Cells along x, y, z.
    pub counts: [usize; 3],
}

/// A non-finite value in the DEM fields of a STEP message (`e`, a [`CouplingError::NonFinite`]
/// at a message word) as an error that names the field and the cell of `n`; other errors as
/// they are.
fn named_non_finite(e: CouplingError, n: usize, step: u64) -> CouplingError {
    match e {
        CouplingError::NonFinite { word, value } => {
            let i = word - HEADER_LEN;
            let name = ["eps_g", "beta", "beta_up x", "beta_up y", "beta_up z"][i / n];
            CouplingError::Protocol(format!(
                "dem: deposited {name} of cell {} is {value} at step {step}; not sent",
                i % n
            ))
        }
        other => other,
    }
}

/// Settings of a session.
#[derive(Debug, Clone)]
pub struct SessionConfig {
    /// Run name shared by both sides (letters, digits, `_`, `-`).
    pub run: String,
    /// Longest silence from the peer before giving up (default 3 s, so a dead peer is reported
    /// within 5 s).
    pub peer_timeout: Duration,
    /// Longest wait for the peer at start (default 60 s).
    pub connect_timeout: Duration,
    /// Protocol version to announce (tests set another to check the mismatch path).
    pub version: u32,
}

impl SessionConfig {
    /// Defaults for run `run`.
    pub fn new(run: &str) -> Self {
        Self {
            run: run.to_string(),
            peer_timeout: Duration::from_secs(3),
            connect_timeout: Duration::from_secs(60),
            version: PROTOCOL_VERSION,
        }
    }
}

/// A received STEP, read in place from shared memory until dropped.
pub struct StepMessage {
    /// Decoded header (step, t, dt_f).
    pub header: Header,
    msg: Received,
}

impl StepMessage {
    /// The field blocks (component-major, `n_comp * n_cells` words).
    pub fn payload(&self) -> &[f64] {
        &self.msg.data()[HEADER_LEN..]
    }
    /// The fluid fields of a fluid STEP.
    ///
    /// # Errors
    /// [`CouplingError::LengthMismatch`] if the payload is not 6 n words.
    pub fn fluid_fields(&self) -> Result<FluidFieldsView<'_>> {
        FluidFieldsView::new(self.header.n_cells as usize, self.payload())
    }
}

/// What `receive` returns.
pub enum Incoming {
    /// Fields of step `header.step`.
    Step(StepMessage),
    /// The peer ends the run after step `step`.
    Shutdown {
        /// Last completed step.
        step: u64,
    },
}

/// One side of a coupled run over link `L` (by default the shared-memory channel between two
/// processes; [`crate::local::LocalLink`] between two threads).
pub struct Session<L: Link = Channel> {
    side: Side,
    ch: L,
    /// Shared with the DEM side's coupler ([`Session::shared_grid`]): one copy per process.
    grid: Arc<CouplingGrid>,
    ours: Description,
    last_step: std::cell::Cell<Option<u64>>,
}

impl<L: Link> std::fmt::Debug for Session<L> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Session")
            .field("side", &self.side)
            .field("last_step", &self.last_step.get())
            .finish()
    }
}

/// Bytes of /dev/shm the channels of a run with `cells` coupling-grid cells map (both
/// directions), what each side checks before it creates anything; a launcher checks it before
/// it starts either side.
pub fn shm_bytes_for_cells(cells: usize) -> u64 {
    crate::transport::shm_needed_bytes(max_len(Side::Fluid, cells), max_len(Side::Dem, cells))
}

fn max_len(side: Side, n: usize) -> usize {
    let fields = match side {
        Side::Dem => DEM_COMPONENTS * n,
        Side::Fluid => FLUID_COMPONENTS * n,
    };
    // HELLO of the fluid carries n fractions; ERROR carries text.
    HEADER_LEN
        + (DESCRIPTION_LEN + MAX_ERROR_TEXT)
            .max(fields)
            .max(DESCRIPTION_LEN + n)
}

/// A link's end must be the side that uses it.
fn expect_side(ch: &impl Link, side: Side) -> Result<()> {
    if ch.side() != side {
        return Err(CouplingError::Protocol(format!(
            "the {} side was given the {} end of the link",
            side.name(),
            ch.side().name()
        )));
    }
    Ok(())
}

impl Session<Channel> {
    /// Fluid side: connects, sends HELLO with `grid`'s fluid fractions, checks the DEM's reply.
    ///
    /// # Errors
    /// Transport and liveness errors of [`Channel::open`]; [`CouplingError::HandshakeMismatch`]
    /// if the DEM side disagrees (it is told with an ERROR message); the DEM's own error.
    pub fn connect_fluid(cfg: &SessionConfig, grid: &CouplingGrid) -> Result<Self> {
        let n = grid.n_cells();
        let ch = Channel::open(&ChannelConfig {
            run: cfg.run.clone(),
            side: Side::Fluid,
            max_send_len: max_len(Side::Fluid, n),
            max_recv_len: max_len(Side::Dem, n),
            peer_timeout: cfg.peer_timeout,
            connect_timeout: cfg.connect_timeout,
        })?;
        Session::handshake_fluid(ch, cfg.version, grid)
    }

    /// DEM side: connects, receives the fluid's HELLO, checks it against `spec`, replies.
    /// The fluid fractions of the returned session's grid come from the fluid side.
    ///
    /// # Errors
    /// As [`Session::connect_fluid`]; [`CouplingError::OutOfRange`] if the received fractions
    /// are invalid.
    pub fn connect_dem(cfg: &SessionConfig, spec: &GridSpec) -> Result<Self> {
        let n: usize = spec.counts.iter().product();
        let ch = Channel::open(&ChannelConfig {
            run: cfg.run.clone(),
            side: Side::Dem,
            max_send_len: max_len(Side::Dem, n),
            max_recv_len: max_len(Side::Fluid, n),
            peer_timeout: cfg.peer_timeout,
            connect_timeout: cfg.connect_timeout,
        })?;
        Session::handshake_dem(ch, cfg.version, spec)
    }
}

impl<L: Link> Session<L> {
    /// Fluid side over an open link: sends HELLO (protocol `version`) with `grid`'s fluid
    /// fractions and checks the DEM's reply.
    ///
    /// # Errors
    /// As [`Session::connect_fluid`] after the link is open.
    pub fn handshake_fluid(ch: L, version: u32, grid: &CouplingGrid) -> Result<Self> {
        expect_side(&ch, Side::Fluid)?;
        let n = grid.n_cells();
        let mut ours = Description::ours(Side::Fluid, grid.origin(), grid.dx(), grid.counts());
        ours.version = version;
        let mut s = Self {
            side: Side::Fluid,
            ch,
            grid: Arc::new(grid.clone()),
            ours,
            last_step: std::cell::Cell::new(None),
        };
        let hdr = s.header(Kind::Hello, 0, 0.0, 0.0, 1);
        let mut l = s.ch.loan(HEADER_LEN + DESCRIPTION_LEN + n)?;
        l.append(&hdr.encode())?;
        l.append(&s.ours.encode())?;
        l.append(grid.fluid_fraction())?;
        l.send()?;
        let reply = s.ch.receive()?;
        let h = Header::decode(reply.data())?;
        match h.kind {
            Kind::Hello => {
                let peer = Description::decode(&reply.data()[HEADER_LEN..])?;
                s.check(&peer)?;
            }
            Kind::Error => return Err(error_from_message(s.side, &s.ours, &h, reply.data())),
            k => {
                return Err(CouplingError::Protocol(format!(
                    "expected HELLO from dem, got {k:?}"
                )))
            }
        }
        Ok(s)
    }

    /// DEM side over an open link: receives the fluid's HELLO, checks it against `spec`
    /// (protocol `version`), replies. The fluid fractions of the returned session's grid come
    /// from the fluid side.
    ///
    /// # Errors
    /// As [`Session::connect_dem`] after the link is open.
    pub fn handshake_dem(ch: L, version: u32, spec: &GridSpec) -> Result<Self> {
        expect_side(&ch, Side::Dem)?;
        let n: usize = spec.counts.iter().product();
        let mut ours = Description::ours(Side::Dem, spec.origin, spec.dx, spec.counts);
        ours.version = version;
        let hello = ch.receive()?;
        let h = Header::decode(hello.data())?;
        if h.kind == Kind::Error {
            return Err(error_from_message(Side::Dem, &ours, &h, hello.data()));
        }
        if h.kind != Kind::Hello {
            return Err(CouplingError::Protocol(format!(
                "expected HELLO from fluid, got {:?}",
                h.kind
            )));
        }
        let peer = Description::decode(&hello.data()[HEADER_LEN..])?;
        // A temporary all-fluid grid lets `check` and `send_error` run before the fractions
        // are known to be usable.
        let placeholder = CouplingGrid::all_fluid(spec.origin, spec.dx, spec.counts)?;
        let mut s = Self {
            side: Side::Dem,
            ch,
            grid: Arc::new(placeholder),
            ours,
            last_step: std::cell::Cell::new(None),
        };
        s.check(&peer)?;
        let fr = &hello.data()[HEADER_LEN + DESCRIPTION_LEN..];
        if fr.len() != n {
            let e = CouplingError::LengthMismatch {
                field: "fluid fractions in HELLO",
                got: fr.len(),
                expected: n,
            };
            s.send_error(ErrorCode::Grid, &e.to_string());
            return Err(e);
        }
        match CouplingGrid::new(spec.origin, spec.dx, spec.counts, fr.to_vec()) {
            Ok(g) => s.grid = Arc::new(g),
            Err(e) => {
                s.send_error(ErrorCode::Grid, &e.to_string());
                return Err(e);
            }
        }
        drop(hello);
        let hdr = s.header(Kind::Hello, 0, 0.0, 0.0, 0);
        let mut l = s.ch.loan(HEADER_LEN + DESCRIPTION_LEN)?;
        l.append(&hdr.encode())?;
        l.append(&s.ours.encode())?;
        l.send()?;
        Ok(s)
    }

    fn check(&mut self, peer: &Description) -> Result<()> {
        if let Err((code, e)) = self.ours.check_peer(self.side, peer) {
            self.send_error(code, &e.to_string());
            return Err(e);
        }
        Ok(())
    }

    fn header(&self, kind: Kind, step: u64, t: f64, dt_f: f64, n_comp: u32) -> Header {
        Header {
            version: self.ours.version,
            kind,
            sender: self.side,
            step,
            t,
            dt_f,
            status: 0,
            n_cells: self.grid.n_cells() as u64,
            n_comp,
            checked: false,
        }
    }

    /// The coupling grid (on the DEM side with the fluid's fractions).
    pub fn grid(&self) -> &CouplingGrid {
        &self.grid
    }

    /// The coupling grid, shared (a grid of 7M cells holds 12 bytes per cell: the DEM side's
    /// coupler uses this one instead of a copy).
    pub fn shared_grid(&self) -> Arc<CouplingGrid> {
        Arc::clone(&self.grid)
    }

    /// This side.
    pub fn side(&self) -> Side {
        self.side
    }

    /// Last step this side completed (sent its STEP for).
    pub fn last_step(&self) -> Option<u64> {
        self.last_step.get()
    }

    /// Sends ERROR with `code` and `text` (best effort: failures to send are ignored, since the
    /// caller is stopping anyway).
    pub fn send_error(&mut self, code: ErrorCode, text: &str) {
        let words = encode_text(text);
        let mut hdr = self.header(Kind::Error, self.last_step.get().unwrap_or(0), 0.0, 0.0, 0);
        hdr.status = code as u32;
        if let Ok(mut l) = self.ch.loan(HEADER_LEN + DESCRIPTION_LEN + words.len()) {
            let ok = l.append(&hdr.encode()).is_ok()
                && l.append(&self.ours.encode()).is_ok()
                && l.append(&words).is_ok();
            if ok {
                let _ = l.send();
            }
        }
    }

    /// Loans a STEP message for `step` with its header written; append the field blocks
    /// (fluid: u_g x,y,z then grad p x,y,z; DEM: eps_g, beta, beta*u_p x,y,z) then call
    /// [`Session::send_step`].
    ///
    /// # Errors
    /// [`CouplingError::Transport`] if the loan fails.
    pub fn loan_step(&self, step: u64, t: f64, dt_f: f64) -> Result<Loan<'_>> {
        let comps = match self.side {
            Side::Dem => DEM_COMPONENTS,
            Side::Fluid => FLUID_COMPONENTS,
        };
        let n = self.grid.n_cells();
        let mut l = self.ch.loan(HEADER_LEN + comps * n)?;
        l.append(
            &self
                .header(Kind::Step, step, t, dt_f, comps as u32)
                .encode(),
        )?;
        Ok(l)
    }

    /// Sends a loan from [`Session::loan_step`] and records `step` as completed.
    ///
    /// # Errors
    /// As [`Loan::send`].
    pub fn send_step(&self, mut loan: Loan<'_>, step: u64) -> Result<()> {
        let flag = if loan.all_checked() { 1.0 } else { 0.0 };
        loan.set_word(WORD_CHECKED, flag)?;
        loan.send()?;
        self.last_step.set(Some(step));
        self.ch.set_last_completed_step(Some(step));
        Ok(())
    }

    /// As [`Session::send_step`] for a loan written through [`Loan::as_mut_ptr`] (C ABI).
    ///
    /// # Safety
    /// Every word of the loan must have been written.
    ///
    /// # Errors
    /// As [`Loan::send_assume_init`].
    pub unsafe fn send_step_assume_init(&self, loan: Loan<'_>, step: u64) -> Result<()> {
        loan.send_assume_init()?;
        self.last_step.set(Some(step));
        self.ch.set_last_completed_step(Some(step));
        Ok(())
    }

    /// DEM side convenience: sends the deposited fields (one copy into shared memory).
    ///
    /// # Errors
    /// [`CouplingError::LengthMismatch`] for fields of another grid; transport errors.
    pub fn send_dem_fields(&mut self, step: u64, t: f64, dt_f: f64, f: &DemFields) -> Result<()> {
        if f.n_cells() != self.grid.n_cells() {
            return Err(CouplingError::LengthMismatch {
                field: "DemFields cells",
                got: f.n_cells(),
                expected: self.grid.n_cells(),
            });
        }
        let mut l = self.loan_step(step, t, dt_f)?;
        l.append(f.as_slice())
            .map_err(|e| named_non_finite(e, self.grid.n_cells(), step))?;
        self.send_step(l, step)
    }

    /// DEM side: sends the fields that `write` produces straight into the loaned message (the
    /// block of `5 n` values in protocol layout, given zeroed: eps_g, beta, beta u_p x, y, z),
    /// so the DEM side need not hold them itself. Nothing is sent when `write` fails.
    ///
    /// # Errors
    /// `write`'s error; [`CouplingError::Protocol`] naming the field and cell of a non-finite
    /// value (not sent); transport errors.
    pub fn send_dem_fields_in_place<R>(
        &self,
        step: u64,
        t: f64,
        dt_f: f64,
        write: impl FnOnce(&mut [f64]) -> Result<R>,
    ) -> Result<R> {
        let n = self.grid.n_cells();
        let mut l = self.loan_step(step, t, dt_f)?;
        let r = l
            .write_in_place(DEM_COMPONENTS * n, write)
            .map_err(|e| named_non_finite(e, n, step))?;
        self.send_step(l, step)?;
        Ok(r)
    }

    /// Waits for the peer's next message. A STEP is checked: expected component count, all
    /// values finite; an ERROR from the peer becomes this side's error.
    ///
    /// # Errors
    /// [`CouplingError::PeerLost`] (dead or silent peer), [`CouplingError::Protocol`] for the
    /// peer's ERROR or a malformed/non-finite message (the peer is then sent ERROR too).
    pub fn receive(&mut self) -> Result<Incoming> {
        let msg = self.ch.receive()?;
        let h = Header::decode(msg.data())?;
        match h.kind {
            Kind::Step => {
                let comps = match self.side {
                    Side::Dem => FLUID_COMPONENTS,
                    Side::Fluid => DEM_COMPONENTS,
                };
                let n = self.grid.n_cells();
                let expect = HEADER_LEN + comps * n;
                if msg.data().len() != expect || h.n_cells as usize != n {
                    let e = CouplingError::LengthMismatch {
                        field: "STEP message words",
                        got: msg.data().len(),
                        expected: expect,
                    };
                    drop(msg);
                    self.send_error(ErrorCode::Other, &e.to_string());
                    return Err(e);
                }
                // A writer that checked while copying (Loan::append) says so in the header;
                // otherwise (e.g. the C ABI, which writes through a pointer) scan here.
                let bad = if h.checked {
                    None
                } else {
                    first_non_finite(&msg.data()[HEADER_LEN..])
                };
                if let Some(bad) = bad {
                    let text = format!(
                        "step {}: non-finite value {} from {} in field block {} cell {}",
                        h.step,
                        msg.data()[HEADER_LEN + bad],
                        self.side.peer().name(),
                        bad / n,
                        bad % n
                    );
                    drop(msg);
                    self.send_error(ErrorCode::NonFinite, &text);
                    return Err(CouplingError::Protocol(text));
                }
                // DEM: the fluid's step k follows the last one the DEM answered.
                // Fluid: the DEM answers the step the fluid last sent.
                let expect_step = match self.side {
                    Side::Dem => self.last_step.get().map_or(h.step, |s| s + 1),
                    Side::Fluid => self.last_step.get().unwrap_or(h.step),
                };
                if h.step != expect_step {
                    let text = format!(
                        "{} sent step {} but {} expected {expect_step}",
                        self.side.peer().name(),
                        h.step,
                        self.side.name()
                    );
                    drop(msg);
                    self.send_error(ErrorCode::StepOrder, &text);
                    return Err(CouplingError::Protocol(text));
                }
                Ok(Incoming::Step(StepMessage { header: h, msg }))
            }
            Kind::Shutdown => Ok(Incoming::Shutdown { step: h.step }),
            Kind::Error => Err(error_from_message(self.side, &self.ours, &h, msg.data())),
            Kind::Hello => Err(CouplingError::Protocol(format!(
                "unexpected HELLO from {} after the handshake",
                self.side.peer().name()
            ))),
        }
    }

    /// Sends SHUTDOWN after the last completed step. The leader (fluid) then waits for the
    /// DEM's SHUTDOWN; the DEM sends it in answer to the fluid's.
    ///
    /// # Errors
    /// Transport errors; on the fluid side also [`CouplingError::PeerLost`] or the DEM's error
    /// if it does not answer with SHUTDOWN.
    pub fn shutdown(&mut self) -> Result<()> {
        let hdr = self.header(
            Kind::Shutdown,
            self.last_step.get().unwrap_or(0),
            0.0,
            0.0,
            0,
        );
        self.ch.send_slice(&hdr.encode())?;
        if self.side == Side::Fluid {
            match self.receive()? {
                Incoming::Shutdown { .. } => {}
                Incoming::Step(m) => {
                    return Err(CouplingError::Protocol(format!(
                        "expected SHUTDOWN from dem, got STEP {}",
                        m.header.step
                    )))
                }
            }
        }
        Ok(())
    }
}
