//! [`LocalLink`]: the in-process link, two ends joined by a pair of queues, for running both
//! sides of a coupled run as threads of one process (tests, and a single-binary run). It carries
//! the same messages as the shared-memory channel; a peer that hangs is reported after the same
//! peer timeout, and a peer that is gone (its end dropped) at once.

use crate::error::{CouplingError, Result};
use crate::link::Link;
use crate::message::{Loan, Received};
use crate::transport::Side;
use std::cell::Cell;
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// One end of an in-process link.
pub struct LocalLink {
    side: Side,
    peer_timeout: Duration,
    last_step: Cell<Option<u64>>,
    to_peer: mpsc::Sender<Vec<f64>>,
    from_peer: mpsc::Receiver<Vec<f64>>,
}

impl std::fmt::Debug for LocalLink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LocalLink")
            .field("side", &self.side)
            .field("last_step", &self.last_step.get())
            .finish()
    }
}

impl LocalLink {
    /// The two ends (fluid, DEM) of a new link; each gives up after `peer_timeout` of silence.
    pub fn pair(peer_timeout: Duration) -> (LocalLink, LocalLink) {
        let (to_dem, from_fluid) = mpsc::channel();
        let (to_fluid, from_dem) = mpsc::channel();
        let end = |side, to_peer, from_peer| LocalLink {
            side,
            peer_timeout,
            last_step: Cell::new(None),
            to_peer,
            from_peer,
        };
        (
            end(Side::Fluid, to_dem, from_dem),
            end(Side::Dem, to_fluid, from_fluid),
        )
    }

    fn peer_lost(&self, waited: Duration, why: &str) -> CouplingError {
        CouplingError::PeerLost {
            peer: self.side.peer().name(),
            waited_s: waited.as_secs_f64(),
            last_step: format!(
                "{} ({why})",
                self.last_step
                    .get()
                    .map_or_else(|| "none".to_string(), |s| s.to_string())
            ),
        }
    }
}

impl Link for LocalLink {
    fn side(&self) -> Side {
        self.side
    }
    fn set_last_completed_step(&self, step: Option<u64>) {
        self.last_step.set(step);
    }
    fn loan(&self, len: usize) -> Result<Loan<'_>> {
        Ok(Loan::local(len, &self.to_peer, self.side.peer()))
    }
    fn receive(&self) -> Result<Received> {
        let start = Instant::now();
        match self.from_peer.recv_timeout(self.peer_timeout) {
            Ok(words) => Ok(Received::Local(words)),
            Err(mpsc::RecvTimeoutError::Timeout) => Err(self.peer_lost(start.elapsed(), "silent")),
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                Err(self.peer_lost(start.elapsed(), "its end of the link is gone"))
            }
        }
    }
}
