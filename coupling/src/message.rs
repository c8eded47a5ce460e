//! The message buffers every link uses: [`Loan`], a message being written in place (in shared
//! memory for the iceoryx2 channel, on the heap for the in-process link), and [`Received`], a
//! message read in place. The protocol's checks (length, finiteness while copying) live here
//! once, whatever carries the words.

use crate::error::{CouplingError, Result};
use crate::transport::{transport_err, Side, EVENT_DATA};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::sample_mut_uninit::SampleMutUninit;
use std::mem::MaybeUninit;
use std::sync::mpsc;

/// A received message: in shared memory (read in place until dropped) or on the heap.
pub enum Received {
    /// An iceoryx2 sample.
    SharedMemory(Sample<ipc::Service, [f64], ()>),
    /// A message of the in-process link.
    Local(Vec<f64>),
}

impl Received {
    /// The message words.
    pub fn data(&self) -> &[f64] {
        match self {
            Received::SharedMemory(s) => s.payload(),
            Received::Local(v) => v,
        }
    }
}

/// Where a loan's words go when it is sent.
enum Target<'a> {
    SharedMemory {
        sample: SampleMutUninit<ipc::Service, [MaybeUninit<f64>], ()>,
        notifier: &'a Notifier<ipc::Service>,
    },
    Local {
        words: Vec<MaybeUninit<f64>>,
        to_peer: &'a mpsc::Sender<Vec<f64>>,
        peer: Side,
    },
}

/// A message being written in place; [`Loan::send`] publishes it.
pub struct Loan<'a> {
    target: Target<'a>,
    filled: usize,
    checked: bool,
}

impl<'a> Loan<'a> {
    /// A loan of an iceoryx2 sample; sending it wakes the peer through `notifier`.
    pub(crate) fn shared_memory(
        sample: SampleMutUninit<ipc::Service, [MaybeUninit<f64>], ()>,
        notifier: &'a Notifier<ipc::Service>,
    ) -> Self {
        Self {
            target: Target::SharedMemory { sample, notifier },
            filled: 0,
            checked: true,
        }
    }

    /// A heap message of `len` words for the in-process link to `peer`.
    pub(crate) fn local(len: usize, to_peer: &'a mpsc::Sender<Vec<f64>>, peer: Side) -> Self {
        let mut words = Vec::with_capacity(len);
        words.resize_with(len, MaybeUninit::uninit);
        Self {
            target: Target::Local {
                words,
                to_peer,
                peer,
            },
            filled: 0,
            checked: true,
        }
    }

    fn words_mut(&mut self) -> &mut [MaybeUninit<f64>] {
        match &mut self.target {
            Target::SharedMemory { sample, .. } => sample.payload_mut(),
            Target::Local { words, .. } => words,
        }
    }

    /// Message length (f64 words).
    pub fn len(&self) -> usize {
        match &self.target {
            Target::SharedMemory { sample, .. } => sample.payload().len(),
            Target::Local { words, .. } => words.len(),
        }
    }
    /// Whether the message has zero length.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Words written so far (a contiguous prefix).
    pub fn filled(&self) -> usize {
        self.filled
    }
    /// Appends `data` after what was written so far, checking in the same pass that every
    /// value is finite ([`crate::copy::copy_checked`]).
    ///
    /// # Errors
    /// [`CouplingError::LengthMismatch`] if it would run past the end;
    /// [`CouplingError::NonFinite`] with the message word of the first non-finite value (the
    /// data is copied all the same).
    pub fn append(&mut self, data: &[f64]) -> Result<()> {
        let end = self.check_room(data.len())?;
        let start = self.filled;
        let bad = crate::copy::copy_checked(data, &mut self.words_mut()[start..end]);
        self.filled = end;
        if let Some(i) = bad {
            self.checked = false;
            return Err(CouplingError::NonFinite {
                word: start + i,
                value: data[i],
            });
        }
        Ok(())
    }
    /// Appends `len` words written in place by `write` (given them zeroed), then checks them
    /// as [`Loan::append`] does: a field block can be produced straight into the message
    /// instead of into an array of its own that is then copied. `write`'s error ends it before
    /// the check (the words stay written).
    ///
    /// # Errors
    /// [`CouplingError::LengthMismatch`] if it would run past the end; `write`'s error;
    /// [`CouplingError::NonFinite`] with the message word of the first non-finite value.
    pub fn write_in_place<R>(
        &mut self,
        len: usize,
        write: impl FnOnce(&mut [f64]) -> Result<R>,
    ) -> Result<R> {
        let end = self.check_room(len)?;
        let start = self.filled;
        let words = &mut self.words_mut()[start..end];
        for w in words.iter_mut() {
            w.write(0.0);
        }
        // SAFETY: every word of `words` was just initialised, and MaybeUninit<f64> has the
        // layout of f64.
        let block: &mut [f64] =
            unsafe { std::slice::from_raw_parts_mut(words.as_mut_ptr() as *mut f64, len) };
        self.filled = end;
        let r = match write(block) {
            Ok(r) => r,
            Err(e) => {
                self.checked = false;
                return Err(e);
            }
        };
        if let Some(i) = crate::copy::first_non_finite(block) {
            self.checked = false;
            return Err(CouplingError::NonFinite {
                word: start + i,
                value: block[i],
            });
        }
        Ok(r)
    }
    /// Whether every word so far was written by [`Loan::append`] and found finite.
    pub fn all_checked(&self) -> bool {
        self.checked
    }
    /// Overwrites word `idx`, which must already be written (used to patch header flags).
    ///
    /// # Errors
    /// [`CouplingError::LengthMismatch`] if `idx` is not yet written.
    pub fn set_word(&mut self, idx: usize, value: f64) -> Result<()> {
        if idx >= self.filled {
            return Err(CouplingError::LengthMismatch {
                field: "loaned message word to patch",
                got: idx,
                expected: self.filled,
            });
        }
        self.words_mut()[idx].write(value);
        Ok(())
    }
    /// Appends `len` words produced by `f(i)`, `i` counting from 0.
    ///
    /// # Errors
    /// As [`Loan::append`].
    pub fn append_with(&mut self, len: usize, mut f: impl FnMut(usize) -> f64) -> Result<()> {
        let end = self.check_room(len)?;
        let start = self.filled;
        for (i, d) in self.words_mut()[start..end].iter_mut().enumerate() {
            d.write(f(i));
        }
        self.filled = end;
        self.checked = false;
        Ok(())
    }
    /// The end of `len` more words, if they fit.
    fn check_room(&self, len: usize) -> Result<usize> {
        let end = self.filled + len;
        if end > self.len() {
            return Err(CouplingError::LengthMismatch {
                field: "loaned message",
                got: end,
                expected: self.len(),
            });
        }
        Ok(end)
    }
    /// Raw pointer to the start of the message (for the C ABI, which writes it directly).
    pub fn as_mut_ptr(&mut self) -> *mut f64 {
        self.checked = false;
        self.words_mut().as_mut_ptr() as *mut f64
    }
    /// Publishes the message and wakes the peer.
    ///
    /// # Errors
    /// [`CouplingError::LengthMismatch`] if not every word was written;
    /// [`CouplingError::Transport`] if the link fails.
    pub fn send(self) -> Result<()> {
        if self.filled != self.len() {
            return Err(CouplingError::LengthMismatch {
                field: "loaned message written words",
                got: self.filled,
                expected: self.len(),
            });
        }
        // SAFETY: every word was written (filled == len).
        unsafe { self.send_assume_init() }
    }
    /// Publishes the message without checking it was written.
    ///
    /// # Safety
    /// Every word of the message must have been written (e.g. through [`Loan::as_mut_ptr`]).
    ///
    /// # Errors
    /// [`CouplingError::Transport`] if the link fails.
    pub unsafe fn send_assume_init(self) -> Result<()> {
        match self.target {
            Target::SharedMemory { sample, notifier } => {
                let sample = sample.assume_init();
                sample.send().map_err(|e| transport_err("send sample", e))?;
                notifier
                    .notify_with_custom_event_id(EventId::new(EVENT_DATA))
                    .map_err(|e| transport_err("notify peer", e))?;
            }
            Target::Local {
                words,
                to_peer,
                peer,
            } => {
                // SAFETY: the caller guarantees every word is initialised.
                let words: Vec<f64> = words.into_iter().map(|w| w.assume_init()).collect();
                to_peer.send(words).map_err(|_| CouplingError::PeerLost {
                    peer: peer.name(),
                    waited_s: 0.0,
                    last_step: "unknown (its end of the in-process link is gone)".into(),
                })?;
            }
        }
        Ok(())
    }
}
