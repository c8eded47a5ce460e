//! Validation 3 (issues 5/6) and the cross-check of the two fluid sides (issue 6): the bubbling
//! bed of scenes/validation/fluidized.toml (2,000 jet-bed beads in a 20 x 100 x 10 mm column at
//! U = 0.8 m/s, above U_mf), coupled through `scripts/run_coupled.sh --fluid native|openfoam`.
//!
//! Plateau: a fluidized bed carries its buoyant weight, dp = N V_p (rho_p - rho_g) g / A
//! (independent of both codes). Measured: inlet-plane minus outlet-plane pressure less the gas
//! column's own weight rho_g g H, time-averaged over the window after the poured bed has
//! expanded. Tolerance 3 % (the issue's): wall friction on the DEM side (mu = 0.2173) and the
//! bubbling's fluctuations are what can move it.
//!
//! Cross-check: the same scene run with both fluid sides must give time-averaged pressure drops
//! within 2 % of each other and the same bubbling frequency within 10 % (the issue's): the
//! dominant frequency of the pressure-drop fluctuations (Welch spectrum, tests/coupled_common/
//! spectrum.rs). The bed is chaotic, so the two runs are different realisations of the same
//! statistics: the window is long enough for several bubble cycles per spectral segment.

use super::spectrum::welch;
use super::*;

const RHO_G: f64 = 1.2;
/// Averaging window (s): from when the poured bed has expanded to the end of the run.
pub const WINDOW: (f64, f64) = (0.15, 1.0);
/// Welch segment length (s) and resampling step (s).
const SEGMENT: (f64, f64) = (0.34, 1.0e-3);
/// Band searched for the bubbling peak (Hz): above the window's slow drift, below the
/// single-bubble passage times of a 20 mm column.
pub const BAND: (f64, f64) = (2.0, 60.0);

/// Statistics of one fluidized run.
#[derive(Debug, Clone, Copy)]
pub struct Stats {
    /// Time-averaged bed pressure drop less the gas column's weight (Pa).
    pub dp: f64,
    /// Its reference, the buoyant weight per area (Pa).
    pub reference: f64,
    /// Means over the two halves of the window (Pa): is it stationary?
    pub halves: (f64, f64),
    /// Standard deviation of the pressure drop over the window (Pa).
    pub sd: f64,
    /// Dominant frequency of the fluctuations (Hz).
    pub frequency: f64,
    /// Power-weighted mean frequency over the band (Hz).
    pub centroid: f64,
    /// Wall time of the run (s).
    pub wall: f64,
}

/// Runs the scene with fluid side `fluid` (extra launch arguments `extra`), asserts the plateau
/// and returns the statistics.
pub fn check(fluid: Fluid, extra: &[&str]) -> Stats {
    let (run, wall) = run_scene_with("fluidized", fluid, extra);
    let dp = bed_pressure_drop(&run);
    let (n, area, h) = (2000.0, 0.02 * 0.01, 0.1);
    let v_p = std::f64::consts::PI / 6.0 * D_P.powi(3);
    let reference = n * v_p * (RHO_P - RHO_G) * G / area;
    let head = RHO_G * G * h;
    let (t0, t1) = WINDOW;
    let t_end = dp.last().unwrap().0;
    assert!(
        (t_end - t1).abs() < 1e-9,
        "run ended at t = {t_end}, not {t1}"
    );
    let value = mean_between(&dp, t0, t1) - head;
    let mid = 0.5 * (t0 + t1);
    let halves = (
        mean_between(&dp, t0, mid) - head,
        mean_between(&dp, mid, t1) - head,
    );
    let window: Vec<f64> = dp
        .iter()
        .filter(|(t, _)| *t >= t0 && *t <= t1)
        .map(|p| p.1 - head)
        .collect();
    let sd = (window.iter().map(|p| (p - value).powi(2)).sum::<f64>() / window.len() as f64).sqrt();
    let spec = welch(&dp, t0, t1, SEGMENT.1, SEGMENT.0);
    let stats = Stats {
        dp: value,
        reference,
        halves,
        sd,
        frequency: spec.peak(BAND.0, BAND.1),
        centroid: spec.centroid(BAND.0, BAND.1),
        wall,
    };
    let rel = (value - reference) / reference;
    println!(
        "{}: time-averaged dp {value:.3} Pa (halves {:.3}, {:.3}; sd {sd:.2}), buoyant weight / \
         area {reference:.3} Pa, {:+.2} %; bubbling peak {:.2} Hz (centroid {:.2} Hz, {} \
         segments); wall {wall:.1} s",
        fluid.arg(),
        halves.0,
        halves.1,
        100.0 * rel,
        stats.frequency,
        stats.centroid,
        spec.segments
    );
    record(
        &format!("{}_fluidized", fluid.case_prefix()),
        "bed_pressure_drop_Pa",
        reference,
        value,
        wall,
    );
    assert!(
        rel.abs() < 0.03,
        "{}: {value} Pa vs {reference} Pa",
        fluid.arg()
    );
    stats
}
