//! The protocol over the in-process link: the same session code as between two processes,
//! with both sides as threads. Checked against the protocol's own rules (coupling/PROTOCOL.md):
//! every word arrives as sent, steps follow in order, a non-finite value is refused with its
//! cell named, a side that is gone is reported at once, and each end serves only its side.

use coupling::protocol::PROTOCOL_VERSION;
use coupling::{
    CouplingError, CouplingGrid, DemFields, GridSpec, Incoming, LocalLink, Session, DEM_COMPONENTS,
    FLUID_COMPONENTS,
};
use std::time::{Duration, Instant};

const COUNTS: [usize; 3] = [3, 4, 2];
const DX: f64 = 0.01;

fn spec() -> GridSpec {
    GridSpec {
        origin: [0.0; 3],
        dx: DX,
        counts: COUNTS,
    }
}

/// A value that differs for every (step, component, cell), so a word out of place shows.
fn word(step: u64, comp: usize, cell: usize) -> f64 {
    step as f64 * 1000.0 + comp as f64 * 100.0 + cell as f64 + 0.25
}

#[test]
fn steps_cross_the_in_process_link_word_for_word() {
    let _serial = crate::serial();
    let (fluid_end, dem_end) = LocalLink::pair(Duration::from_secs(5));
    let grid = CouplingGrid::all_fluid([0.0; 3], DX, COUNTS).unwrap();
    let n = grid.n_cells();
    let dem = std::thread::spawn(move || {
        let mut s = Session::handshake_dem(dem_end, PROTOCOL_VERSION, &spec()).unwrap();
        let mut steps = 0;
        loop {
            match s.receive().unwrap() {
                Incoming::Step(m) => {
                    let k = m.header.step;
                    let f = m.fluid_fields().unwrap();
                    for c in 0..3 {
                        for i in 0..n {
                            assert_eq!(f.u_g(c)[i], word(k, c, i));
                            assert_eq!(f.grad_p(c)[i], word(k, 3 + c, i));
                        }
                    }
                    let mut out = DemFields::new(n);
                    for (j, v) in out.as_mut_slice().iter_mut().enumerate() {
                        *v = word(k, j / n, j % n);
                    }
                    let (t, dt) = (m.header.t, m.header.dt_f);
                    drop(m);
                    s.send_dem_fields(k, t + dt, dt, &out).unwrap();
                    steps += 1;
                }
                Incoming::Shutdown { .. } => {
                    s.shutdown().unwrap();
                    return steps;
                }
            }
        }
    });
    let mut s = Session::handshake_fluid(fluid_end, PROTOCOL_VERSION, &grid).unwrap();
    for k in 0..4u64 {
        let mut l = s.loan_step(k, k as f64 * 1e-3, 1e-3).unwrap();
        for c in 0..FLUID_COMPONENTS {
            let block: Vec<f64> = (0..n).map(|i| word(k, c, i)).collect();
            l.append(&block).unwrap();
        }
        s.send_step(l, k).unwrap();
        match s.receive().unwrap() {
            Incoming::Step(m) => {
                assert_eq!(m.header.step, k);
                assert_eq!(m.payload().len(), DEM_COMPONENTS * n);
                for (j, &v) in m.payload().iter().enumerate() {
                    assert_eq!(v, word(k, j / n, j % n));
                }
            }
            Incoming::Shutdown { .. } => panic!("DEM side shut down at step {k}"),
        }
    }
    s.shutdown().unwrap();
    assert_eq!(dem.join().unwrap(), 4);
}

#[test]
fn a_non_finite_field_is_refused_with_its_cell_named() {
    let _serial = crate::serial();
    let (fluid_end, dem_end) = LocalLink::pair(Duration::from_secs(5));
    let grid = CouplingGrid::all_fluid([0.0; 3], DX, COUNTS).unwrap();
    let n = grid.n_cells();
    let dem = std::thread::spawn(move || {
        let mut s = Session::handshake_dem(dem_end, PROTOCOL_VERSION, &spec()).unwrap();
        let Incoming::Step(m) = s.receive().unwrap() else {
            panic!("expected a STEP");
        };
        let (k, t, dt) = (m.header.step, m.header.t, m.header.dt_f);
        drop(m);
        let mut out = DemFields::new(n);
        out.as_mut_slice()[n + 5] = f64::NAN; // beta of cell 5
        s.send_dem_fields(k, t + dt, dt, &out)
            .unwrap_err()
            .to_string()
    });
    let mut s = Session::handshake_fluid(fluid_end, PROTOCOL_VERSION, &grid).unwrap();
    let mut l = s.loan_step(0, 0.0, 1e-3).unwrap();
    l.append(&vec![0.0; FLUID_COMPONENTS * n]).unwrap();
    s.send_step(l, 0).unwrap();
    let dem_err = dem.join().unwrap();
    assert!(
        dem_err.contains("beta") && dem_err.contains("cell 5"),
        "{dem_err}"
    );
    // The DEM thread has ended: its end is dropped, so the fluid side hears it at once
    // instead of after the 5 s peer timeout.
    let t0 = Instant::now();
    match s.receive() {
        Err(CouplingError::PeerLost { peer, .. }) => assert_eq!(peer, "dem"),
        Err(e) => panic!("expected PeerLost, got {e}"),
        Ok(_) => panic!("expected PeerLost, got a message"),
    }
    assert!(t0.elapsed() < Duration::from_secs(1), "{:?}", t0.elapsed());
}

#[test]
fn each_end_serves_only_its_side() {
    let _serial = crate::serial();
    let grid = CouplingGrid::all_fluid([0.0; 3], DX, COUNTS).unwrap();
    let (_fluid_end, dem_end) = LocalLink::pair(Duration::from_millis(200));
    let e = Session::handshake_fluid(dem_end, PROTOCOL_VERSION, &grid).unwrap_err();
    assert!(e.to_string().contains("dem end"), "{e}");
    let (fluid_end, _dem_end) = LocalLink::pair(Duration::from_millis(200));
    let e = Session::handshake_dem(fluid_end, PROTOCOL_VERSION, &spec()).unwrap_err();
    assert!(e.to_string().contains("fluid end"), "{e}");
}

#[test]
fn a_silent_or_vanished_peer_is_reported() {
    let _serial = crate::serial();
    let grid = CouplingGrid::all_fluid([0.0; 3], DX, COUNTS).unwrap();
    // Silent: the DEM end exists but never answers the HELLO; the fluid side gives up after
    // its 200 ms peer timeout (and well before the 5 s the launcher allows).
    let (fluid_end, _dem_end) = LocalLink::pair(Duration::from_millis(200));
    let t0 = Instant::now();
    let e = Session::handshake_fluid(fluid_end, PROTOCOL_VERSION, &grid).unwrap_err();
    assert!(
        matches!(e, CouplingError::PeerLost { peer: "dem", .. }),
        "{e}"
    );
    let waited = t0.elapsed();
    assert!(
        waited >= Duration::from_millis(200) && waited < Duration::from_secs(2),
        "{waited:?}"
    );
    // Vanished: the DEM end is dropped before the HELLO is sent.
    let (fluid_end, dem_end) = LocalLink::pair(Duration::from_secs(5));
    drop(dem_end);
    let e = Session::handshake_fluid(fluid_end, PROTOCOL_VERSION, &grid).unwrap_err();
    assert!(
        matches!(e, CouplingError::PeerLost { peer: "dem", .. }),
        "{e}"
    );
}
