//! C ABI for a fluid side written in C or C++ (our OpenFOAM solver): see `include/coupling.h`.
//!
//! Rules kept by every function: no panic unwinds into C (each body runs under
//! `catch_unwind`; a panic becomes an error return with its message in `cpl_last_error`), no
//! signal handlers are installed (nodes are created with signal handling disabled), and the
//! caller's floating-point environment is saved on entry, traps are held off while Rust runs,
//! and the environment is restored on exit (OpenFOAM enables FP traps that would otherwise fire
//! inside Rust code).

use coupling::grid::CouplingGrid;
use coupling::protocol::{HEADER_LEN, PROTOCOL_VERSION};
use coupling::session::{Incoming, Session, SessionConfig, StepMessage};
use coupling::transport::Loan;
use std::cell::RefCell;
use std::ffi::{c_char, c_int, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::Duration;

/// Storage for the C `fenv_t` (32 bytes on x86_64 glibc; 64 reserved to be safe on others).
#[repr(C, align(16))]
struct FenvBuf([u8; 64]);

extern "C" {
    fn feholdexcept(envp: *mut FenvBuf) -> c_int;
    fn fesetenv(envp: *const FenvBuf) -> c_int;
}

/// Saves the FP environment and switches to non-stop mode; restores it on drop.
struct FpGuard(FenvBuf);

impl FpGuard {
    fn new() -> Self {
        let mut g = FpGuard(FenvBuf([0; 64]));
        // SAFETY: the buffer is large enough and aligned for fenv_t.
        unsafe { feholdexcept(&mut g.0) };
        g
    }
}

impl Drop for FpGuard {
    fn drop(&mut self) {
        // SAFETY: restores the environment saved by feholdexcept.
        unsafe { fesetenv(&self.0) };
    }
}

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

fn set_error(msg: &str) {
    let c = CString::new(msg.replace('\0', " ")).unwrap_or_default();
    LAST_ERROR.with(|e| *e.borrow_mut() = c);
}

/// Runs `f` with the FP guard and panic catching; errors and panics give `fallback`.
fn guarded<T>(fallback: T, f: impl FnOnce() -> Result<T, String>) -> T {
    let _fp = FpGuard::new();
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(v)) => v,
        Ok(Err(msg)) => {
            set_error(&msg);
            fallback
        }
        Err(p) => {
            let msg = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            set_error(&format!(
                "internal error (panic) in coupling library: {msg}"
            ));
            fallback
        }
    }
}

/// Opaque session handle of the C ABI.
pub struct CplSession {
    // Declared first so they drop before the session they borrow from.
    loan: Option<Loan<'static>>,
    loan_step: u64,
    received: Option<StepMessage>,
    session: Box<Session>,
}

/// Protocol version of this library.
#[no_mangle]
pub extern "C" fn cpl_protocol_version() -> u32 {
    PROTOCOL_VERSION
}

/// Message of the last failed call on this thread (empty if none). Valid until the next call.
#[no_mangle]
pub extern "C" fn cpl_last_error() -> *const c_char {
    LAST_ERROR.with(|e| e.borrow().as_ptr())
}

/// Fluid side: connects to the DEM side of run `run` and does the handshake.
///
/// `origin` (3 doubles, m), `dx` (m), `counts` (3 values), `fluid_fraction` (n doubles in
/// [0, 1]). Timeouts in seconds (<= 0 for the defaults 3 s and 60 s).
/// Returns NULL on failure (see `cpl_last_error`).
///
/// # Safety
/// Pointers must be valid for the stated lengths; `run` a NUL-terminated string.
#[no_mangle]
pub unsafe extern "C" fn cpl_fluid_connect(
    run: *const c_char,
    origin: *const f64,
    dx: f64,
    counts: *const u64,
    fluid_fraction: *const f64,
    peer_timeout_s: f64,
    connect_timeout_s: f64,
) -> *mut CplSession {
    guarded(std::ptr::null_mut(), || {
        if run.is_null() || origin.is_null() || counts.is_null() || fluid_fraction.is_null() {
            return Err("cpl_fluid_connect: a pointer argument is NULL".into());
        }
        let run = CStr::from_ptr(run)
            .to_str()
            .map_err(|_| "cpl_fluid_connect: run name is not UTF-8".to_string())?;
        let o = std::slice::from_raw_parts(origin, 3);
        let c = std::slice::from_raw_parts(counts, 3);
        let counts = [c[0] as usize, c[1] as usize, c[2] as usize];
        let n = counts[0]
            .checked_mul(counts[1])
            .and_then(|v| v.checked_mul(counts[2]))
            .ok_or("cpl_fluid_connect: cell count overflows")?;
        let frac = std::slice::from_raw_parts(fluid_fraction, n).to_vec();
        let grid =
            CouplingGrid::new([o[0], o[1], o[2]], dx, counts, frac).map_err(|e| e.to_string())?;
        let mut cfg = SessionConfig::new(run);
        if peer_timeout_s > 0.0 {
            cfg.peer_timeout = Duration::from_secs_f64(peer_timeout_s);
        }
        if connect_timeout_s > 0.0 {
            cfg.connect_timeout = Duration::from_secs_f64(connect_timeout_s);
        }
        let session = Session::connect_fluid(&cfg, &grid).map_err(|e| e.to_string())?;
        Ok(Box::into_raw(Box::new(CplSession {
            loan: None,
            loan_step: 0,
            received: None,
            session: Box::new(session),
        })))
    })
}

/// Number of grid cells n of the session.
///
/// # Safety
/// `s` must come from `cpl_fluid_connect` and not be closed.
#[no_mangle]
pub unsafe extern "C" fn cpl_n_cells(s: *const CplSession) -> u64 {
    guarded(0, || {
        let s = s.as_ref().ok_or("cpl_n_cells: NULL session")?;
        Ok(s.session.grid().n_cells() as u64)
    })
}

/// Loans the STEP message for `step` (t: time of the fields, s; dt_f: the fluid step, s) and
/// returns where to write its 6 n doubles: u_g x, y, z then grad p x, y, z, each n long, cell
/// order i + nx (j + ny k). Every double must be written before `cpl_send_step`.
/// Returns NULL on failure.
///
/// # Safety
/// `s` must be a live session.
#[no_mangle]
pub unsafe extern "C" fn cpl_loan_step(
    s: *mut CplSession,
    step: u64,
    t: f64,
    dt_f: f64,
) -> *mut f64 {
    guarded(std::ptr::null_mut(), || {
        let s = s.as_mut().ok_or("cpl_loan_step: NULL session")?;
        if s.loan.is_some() {
            return Err("cpl_loan_step: a loan is already open; send it first".into());
        }
        let loan = s
            .session
            .loan_step(step, t, dt_f)
            .map_err(|e| e.to_string())?;
        // SAFETY: the loan borrows the boxed session, which outlives it (the loan field drops
        // first and cpl_close drops the loan before the session).
        let mut loan: Loan<'static> = std::mem::transmute::<Loan<'_>, Loan<'static>>(loan);
        let p = loan.as_mut_ptr().add(HEADER_LEN);
        s.loan = Some(loan);
        s.loan_step = step;
        Ok(p)
    })
}

/// Sends the loaned STEP. Returns 0 on success, -1 on failure.
///
/// # Safety
/// `s` must be a live session whose loan was completely written.
#[no_mangle]
pub unsafe extern "C" fn cpl_send_step(s: *mut CplSession) -> c_int {
    guarded(-1, || {
        let s = s.as_mut().ok_or("cpl_send_step: NULL session")?;
        let loan = s
            .loan
            .take()
            .ok_or("cpl_send_step: no loan open (call cpl_loan_step first)")?;
        s.session
            .send_step_assume_init(loan, s.loan_step)
            .map_err(|e| e.to_string())?;
        Ok(0)
    })
}

/// Waits for the DEM's next message. Returns 1 for a STEP (`*step`, `*t`, `*dt_f` set and
/// `*fields` pointing at its 5 n doubles: eps_g, beta, beta*u_p x, y, z; valid until
/// `cpl_release`), 0 for SHUTDOWN, -1 on failure (dead or silent peer, peer error, bad data).
///
/// # Safety
/// `s` must be a live session; out pointers valid or NULL.
#[no_mangle]
pub unsafe extern "C" fn cpl_receive(
    s: *mut CplSession,
    step: *mut u64,
    t: *mut f64,
    dt_f: *mut f64,
    fields: *mut *const f64,
) -> c_int {
    guarded(-1, || {
        let s = s.as_mut().ok_or("cpl_receive: NULL session")?;
        s.received = None;
        match s.session.receive().map_err(|e| e.to_string())? {
            Incoming::Step(m) => {
                if let Some(p) = step.as_mut() {
                    *p = m.header.step;
                }
                if let Some(p) = t.as_mut() {
                    *p = m.header.t;
                }
                if let Some(p) = dt_f.as_mut() {
                    *p = m.header.dt_f;
                }
                if let Some(p) = fields.as_mut() {
                    *p = m.payload().as_ptr();
                }
                s.received = Some(m);
                Ok(1)
            }
            Incoming::Shutdown { .. } => Ok(0),
        }
    })
}

/// Releases the message of the last `cpl_receive` (its memory goes back to the DEM side).
///
/// # Safety
/// `s` must be a live session.
#[no_mangle]
pub unsafe extern "C" fn cpl_release(s: *mut CplSession) {
    guarded((), || {
        let s = s.as_mut().ok_or("cpl_release: NULL session")?;
        s.received = None;
        Ok(())
    })
}

/// Ends the run cleanly: sends SHUTDOWN and waits for the DEM's. Returns 0 or -1.
///
/// # Safety
/// `s` must be a live session.
#[no_mangle]
pub unsafe extern "C" fn cpl_shutdown(s: *mut CplSession) -> c_int {
    guarded(-1, || {
        let s = s.as_mut().ok_or("cpl_shutdown: NULL session")?;
        s.received = None;
        s.loan = None;
        s.session.shutdown().map_err(|e| e.to_string())?;
        Ok(0)
    })
}

/// Closes the session and frees it (NULL is ignored).
///
/// # Safety
/// `s` must come from `cpl_fluid_connect` and not be used afterwards.
#[no_mangle]
pub unsafe extern "C" fn cpl_close(s: *mut CplSession) {
    guarded((), || {
        if !s.is_null() {
            let mut b = Box::from_raw(s);
            b.loan = None;
            b.received = None;
            drop(b);
        }
        Ok(())
    })
}
