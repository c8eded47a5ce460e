//! Message layout and handshake checks of the exchange protocol (PROTOCOL.md, version 1).

use crate::error::{CouplingError, Result};
use crate::transport::Side;

/// Protocol version spoken by this build.
pub const PROTOCOL_VERSION: u32 = 1;
/// Header word 0: "JBCP" as a big-endian u32.
pub const MAGIC: f64 = 1_246_905_168.0;
/// Header length (f64 words).
pub const HEADER_LEN: usize = 16;
/// Description block length in HELLO and ERROR (f64 words).
pub const DESCRIPTION_LEN: usize = 18;
/// Field-id slots in the description block.
pub const FIELD_SLOTS: usize = 8;
/// Longest error text carried by an ERROR message (bytes).
pub const MAX_ERROR_TEXT: usize = 1024;

/// Field ids DEM sends: eps_g, beta, beta*u_p x, y, z.
pub const DEM_FIELD_IDS: [u32; 5] = [1, 2, 3, 4, 5];
/// Field ids the fluid sends: u_g x, y, z, grad p x, y, z.
pub const FLUID_FIELD_IDS: [u32; 6] = [11, 12, 13, 14, 15, 16];

/// Message kinds (header word 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Handshake.
    Hello = 1,
    /// Per-fluid-step fields.
    Step = 2,
    /// Clean end of the run.
    Shutdown = 3,
    /// Failure; the peer stops.
    Error = 4,
}

/// Error codes of an ERROR message (header word 7).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorCode {
    /// Protocol versions differ.
    Version = 1,
    /// Grid origin, dx or counts differ.
    Grid = 2,
    /// Field lists differ.
    Fields = 3,
    /// Sides disagree on who leads.
    Leader = 4,
    /// A received value was not finite.
    NonFinite = 5,
    /// Step index or time out of order.
    StepOrder = 6,
    /// Anything else.
    Other = 7,
}

impl ErrorCode {
    fn from_word(w: f64) -> Self {
        match w as u32 {
            1 => Self::Version,
            2 => Self::Grid,
            3 => Self::Fields,
            4 => Self::Leader,
            5 => Self::NonFinite,
            6 => Self::StepOrder,
            _ => Self::Other,
        }
    }
}

/// Decoded header.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Header {
    /// Protocol version of the sender.
    pub version: u32,
    /// Message kind.
    pub kind: Kind,
    /// Sender.
    pub sender: Side,
    /// Step index k.
    pub step: u64,
    /// Time (s): of the fields for fluid STEP, end of the DEM subcycle for DEM STEP.
    pub t: f64,
    /// Fluid step (s).
    pub dt_f: f64,
    /// Status word (error code in ERROR).
    pub status: u32,
    /// Number of grid cells.
    pub n_cells: u64,
    /// Number of n-cell field blocks in the payload.
    pub n_comp: u32,
    /// The sender checked every payload value finite while writing it (header word 10).
    pub checked: bool,
}

/// Header word holding the CHECKED flag.
pub const WORD_CHECKED: usize = 10;

impl Header {
    /// Writes the 16 header words.
    pub fn encode(&self) -> [f64; HEADER_LEN] {
        let mut h = [0.0; HEADER_LEN];
        h[0] = MAGIC;
        h[1] = self.version as f64;
        h[2] = self.kind as u32 as f64;
        h[3] = self.sender.code();
        h[4] = self.step as f64;
        h[5] = self.t;
        h[6] = self.dt_f;
        h[7] = self.status as f64;
        h[8] = self.n_cells as f64;
        h[9] = self.n_comp as f64;
        h[WORD_CHECKED] = if self.checked { 1.0 } else { 0.0 };
        h
    }

    /// Reads the header of `msg`.
    ///
    /// # Errors
    /// [`CouplingError::Protocol`] for a short message, a wrong MAGIC, or unknown kind/sender.
    pub fn decode(msg: &[f64]) -> Result<Self> {
        if msg.len() < HEADER_LEN {
            return Err(CouplingError::Protocol(format!(
                "message of {} words is shorter than the {HEADER_LEN}-word header",
                msg.len()
            )));
        }
        if msg[0] != MAGIC {
            return Err(CouplingError::Protocol(format!(
                "message MAGIC is {} but must be {MAGIC}: the peer does not speak this protocol",
                msg[0]
            )));
        }
        let kind = match msg[2] as u32 {
            1 => Kind::Hello,
            2 => Kind::Step,
            3 => Kind::Shutdown,
            4 => Kind::Error,
            k => {
                return Err(CouplingError::Protocol(format!(
                    "unknown message kind {k} (allowed 1-4)"
                )))
            }
        };
        let sender = match msg[3] as u32 {
            1 => Side::Dem,
            2 => Side::Fluid,
            s => {
                return Err(CouplingError::Protocol(format!(
                    "unknown sender {s} (allowed 1 dem, 2 fluid)"
                )))
            }
        };
        Ok(Self {
            version: msg[1] as u32,
            kind,
            sender,
            step: msg[4] as u64,
            t: msg[5],
            dt_f: msg[6],
            status: msg[7] as u32,
            n_cells: msg[8] as u64,
            n_comp: msg[9] as u32,
            checked: msg[WORD_CHECKED] == 1.0,
        })
    }
}

/// What a side says about itself in HELLO (and repeats in ERROR).
#[derive(Debug, Clone, PartialEq)]
pub struct Description {
    /// Protocol version.
    pub version: u32,
    /// Grid origin (m).
    pub origin: [f64; 3],
    /// Grid spacing (m).
    pub dx: f64,
    /// Grid counts.
    pub counts: [u64; 3],
    /// Side that sends the first STEP.
    pub leader: Side,
    /// Field ids this side sends per STEP.
    pub fields: Vec<u32>,
}

impl Description {
    /// The description of `side` in this build for a grid.
    pub fn ours(side: Side, origin: [f64; 3], dx: f64, counts: [usize; 3]) -> Self {
        Self {
            version: PROTOCOL_VERSION,
            origin,
            dx,
            counts: counts.map(|c| c as u64),
            leader: Side::Fluid,
            fields: match side {
                Side::Dem => DEM_FIELD_IDS.to_vec(),
                Side::Fluid => FLUID_FIELD_IDS.to_vec(),
            },
        }
    }

    /// The 18 words.
    pub fn encode(&self) -> [f64; DESCRIPTION_LEN] {
        let mut w = [0.0; DESCRIPTION_LEN];
        w[0] = self.version as f64;
        w[1..4].copy_from_slice(&self.origin);
        w[4] = self.dx;
        for a in 0..3 {
            w[5 + a] = self.counts[a] as f64;
        }
        w[8] = self.leader.code();
        w[9] = self.fields.len().min(FIELD_SLOTS) as f64;
        for (i, f) in self.fields.iter().take(FIELD_SLOTS).enumerate() {
            w[10 + i] = *f as f64;
        }
        w
    }

    /// Reads a description block.
    ///
    /// # Errors
    /// [`CouplingError::Protocol`] if `w` is short or malformed.
    pub fn decode(w: &[f64]) -> Result<Self> {
        if w.len() < DESCRIPTION_LEN {
            return Err(CouplingError::Protocol(format!(
                "description block of {} words, need {DESCRIPTION_LEN}",
                w.len()
            )));
        }
        let nf = (w[9] as usize).min(FIELD_SLOTS);
        Ok(Self {
            version: w[0] as u32,
            origin: [w[1], w[2], w[3]],
            dx: w[4],
            counts: [w[5] as u64, w[6] as u64, w[7] as u64],
            leader: if w[8] as u32 == 1 {
                Side::Dem
            } else {
                Side::Fluid
            },
            fields: w[10..10 + nf].iter().map(|v| *v as u32).collect(),
        })
    }

    /// Compares the peer's description with ours (the peer's field list against what we
    /// expect that side to send).
    ///
    /// # Errors
    /// [`CouplingError::HandshakeMismatch`] for the first item that differs, with both values.
    pub fn check_peer(
        &self,
        me: Side,
        peer: &Description,
    ) -> std::result::Result<(), (ErrorCode, CouplingError)> {
        let mm = |code, what, ours: String, theirs: String| {
            Err((
                code,
                CouplingError::HandshakeMismatch {
                    what,
                    this_side: me.name(),
                    ours,
                    peer_side: me.peer().name(),
                    theirs,
                },
            ))
        };
        if self.version != peer.version {
            return mm(
                ErrorCode::Version,
                "protocol version",
                self.version.to_string(),
                peer.version.to_string(),
            );
        }
        if self.counts != peer.counts {
            return mm(
                ErrorCode::Grid,
                "grid counts",
                format!("{:?}", self.counts),
                format!("{:?}", peer.counts),
            );
        }
        let close = |a: f64, b: f64, scale: f64| (a - b).abs() <= 1e-12 * scale;
        let scale = self.dx.abs() * (1 + self.counts.iter().max().copied().unwrap_or(1)) as f64;
        if !close(self.dx, peer.dx, self.dx.abs())
            || !(0..3).all(|a| close(self.origin[a], peer.origin[a], scale + self.origin[a].abs()))
        {
            return mm(
                ErrorCode::Grid,
                "grid origin/dx",
                format!("origin {:?} dx {}", self.origin, self.dx),
                format!("origin {:?} dx {}", peer.origin, peer.dx),
            );
        }
        if self.leader != peer.leader {
            return mm(
                ErrorCode::Leader,
                "leader",
                self.leader.name().into(),
                peer.leader.name().into(),
            );
        }
        let expect: Vec<u32> = match me.peer() {
            Side::Dem => DEM_FIELD_IDS.to_vec(),
            Side::Fluid => FLUID_FIELD_IDS.to_vec(),
        };
        if peer.fields != expect {
            return mm(
                ErrorCode::Fields,
                "field list of the peer",
                format!("expects {expect:?}"),
                format!("sends {:?}", peer.fields),
            );
        }
        Ok(())
    }
}

/// Encodes an error text, one byte per word (truncated to [`MAX_ERROR_TEXT`]).
pub fn encode_text(text: &str) -> Vec<f64> {
    text.bytes()
        .take(MAX_ERROR_TEXT)
        .map(|b| b as f64)
        .collect()
}

/// Decodes an error text.
pub fn decode_text(words: &[f64]) -> String {
    let bytes: Vec<u8> = words.iter().map(|w| *w as u8).collect();
    String::from_utf8_lossy(&bytes).into_owned()
}

/// Turns a received ERROR message into the error this side reports: the peer's text plus both
/// descriptions.
pub fn error_from_message(
    me: Side,
    ours: &Description,
    header: &Header,
    msg: &[f64],
) -> CouplingError {
    let payload = &msg[HEADER_LEN..];
    let peer = Description::decode(payload).ok();
    let text = if payload.len() > DESCRIPTION_LEN {
        decode_text(&payload[DESCRIPTION_LEN..])
    } else {
        String::new()
    };
    CouplingError::Protocol(format!(
        "{peer_name} side stopped with error code {code:?}: {text}\n  {me_name} (this side): {ours:?}\n  {peer_name} (peer): {peer:?}",
        peer_name = me.peer().name(),
        me_name = me.name(),
        code = ErrorCode::from_word(header.status as f64),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_round_trip() {
        let h = Header {
            version: PROTOCOL_VERSION,
            kind: Kind::Step,
            sender: Side::Fluid,
            step: 123_456_789,
            t: 0.125,
            dt_f: 2.5e-4,
            status: 0,
            n_cells: 7_077_888,
            n_comp: 6,
            checked: true,
        };
        let w = h.encode();
        assert_eq!(w[0], MAGIC);
        assert_eq!(Header::decode(&w).unwrap(), h);
        let mut bad = w;
        bad[0] = 1.0;
        assert!(Header::decode(&bad)
            .unwrap_err()
            .to_string()
            .contains("MAGIC"));
        assert!(Header::decode(&w[..5]).is_err());
    }

    #[test]
    fn description_round_trip_and_checks() {
        let d = Description::ours(Side::Dem, [0.1, -0.2, 0.0], 1.71e-3, [192, 384, 96]);
        assert_eq!(Description::decode(&d.encode()).unwrap(), d);
        let f = Description::ours(Side::Fluid, [0.1, -0.2, 0.0], 1.71e-3, [192, 384, 96]);
        assert!(d.check_peer(Side::Dem, &f).is_ok());
        assert!(f.check_peer(Side::Fluid, &d).is_ok());
        let mut g = f.clone();
        g.counts[2] = 95;
        let (code, e) = d.check_peer(Side::Dem, &g).unwrap_err();
        assert_eq!(code, ErrorCode::Grid);
        let m = e.to_string();
        assert!(
            m.contains("[192, 384, 96]") && m.contains("[192, 384, 95]"),
            "{m}"
        );
        let mut g = f.clone();
        g.dx *= 1.0 + 1e-9;
        assert_eq!(d.check_peer(Side::Dem, &g).unwrap_err().0, ErrorCode::Grid);
        let mut g = f.clone();
        g.leader = Side::Dem;
        assert_eq!(
            d.check_peer(Side::Dem, &g).unwrap_err().0,
            ErrorCode::Leader
        );
        let mut g = f.clone();
        g.fields.pop();
        assert_eq!(
            d.check_peer(Side::Dem, &g).unwrap_err().0,
            ErrorCode::Fields
        );
    }

    #[test]
    fn error_text_round_trip() {
        let t = "grid counts differ: [1, 2, 3] vs [1, 2, 4]";
        assert_eq!(decode_text(&encode_text(t)), t);
        assert_eq!(encode_text(&"x".repeat(5000)).len(), MAX_ERROR_TEXT);
    }
}
