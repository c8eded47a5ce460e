//! [`Link`]: what the protocol ([`crate::Session`]) needs from whatever carries its messages.
//! Two links exist: the iceoryx2 shared-memory [`crate::transport::Channel`] between two
//! processes, and the in-process [`crate::local::LocalLink`] between two threads. The session's
//! handshake, step order, checks and errors are the same code over both.

use crate::error::Result;
use crate::message::{Loan, Received};
use crate::transport::{Channel, Side};

/// One side's end of a two-way message link.
pub trait Link {
    /// This end's side.
    fn side(&self) -> Side;
    /// Records the last step both sides completed (named when the peer is lost).
    fn set_last_completed_step(&self, step: Option<u64>);
    /// Loans a message of `len` words to write in place.
    ///
    /// # Errors
    /// [`crate::CouplingError::Transport`] if the link cannot provide it.
    fn loan(&self, len: usize) -> Result<Loan<'_>>;
    /// Waits for the peer's next message; gives up after the link's peer timeout.
    ///
    /// # Errors
    /// [`crate::CouplingError::PeerLost`] naming the peer and the last completed step;
    /// [`crate::CouplingError::Transport`] for failures of the link.
    fn receive(&self) -> Result<Received>;
    /// Sends `data` (one copy).
    ///
    /// # Errors
    /// As [`Link::loan`] and [`Loan::send`].
    fn send_slice(&self, data: &[f64]) -> Result<()> {
        let mut l = self.loan(data.len())?;
        l.append(data)?;
        l.send()
    }
}

impl Link for Channel {
    fn side(&self) -> Side {
        Channel::side(self)
    }
    fn set_last_completed_step(&self, step: Option<u64>) {
        Channel::set_last_completed_step(self, step)
    }
    fn loan(&self, len: usize) -> Result<Loan<'_>> {
        Channel::loan(self, len)
    }
    fn receive(&self) -> Result<Received> {
        Channel::receive(self)
    }
}
