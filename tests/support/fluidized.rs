//! Validation 3 and the cross-check of the two fluid sides: the bubbling
//! bed of scenes/validation/fluidized.toml (2,000 jet-bed beads in a 20 x 100 x 10 mm column at
//! U = 1.2 m/s, about 1.55 U_mf), coupled through `scripts/run_coupled.sh --fluid native|openfoam`.
//!
//! Plateau: a fluidized bed carries its buoyant weight, dp = N V_p (rho_p - rho_g) g / A
//! (independent of both codes). Measured: inlet-plane minus outlet-plane pressure less the gas
//! column's own weight rho_g g H, time-averaged over the window after the startup slug. In this
//! narrow column (16 x 8 bead diameters) the bed slugs, and each slug's collapse lands on the
//! distributor: the walls and floor carry a few per cent of the weight on average (the DEM side's
//! wall force, `wall_force_y` in dem/coupling.csv, measured 3-4.5 % over 0.3-1 s at 1.2 and
//! 1.8 m/s). So two checks:
//!   * momentum balance of the whole column, gas + particles, time-averaged over the window
//!     [t0, t1]: dp A = N m (1 - rho_g/rho_p) g + F_wall,y + (P_y(t1) - P_y(t0)) / (t1 - t0),
//!     with F_wall,y (< 0) the particles' vertical force on the walls from the DEM side, P_y
//!     the particles' vertical momentum (`momentum_y` in dem/coupling.csv) and dp from the
//!     fluid side: tolerance 1 % of the weight (sampling, the gas's own momentum). The inertia
//!     term was added after a result: without it the OpenFOAM column of commit 5064a9c was off
//!     by -1.29 % of the weight (the previous commit's realisation on the same machine: -0.54
//!     %); a slugging bed's centre of mass moves at ~0.1 m/s, which over a 0.7 s window is up
//!     to ~1.5 % of the weight, so the old balance held only as an average over realisations;
//!   * the plain plateau dp = buoyant weight / A (the 3 % check) holds only where the
//!     walls carry less than that; in this column they carry 3-4.5 %, so its error is written to
//!     results.csv and printed beside the walls' share, and the test asserts instead that the
//!     bed is fluidized (walls carry < 8 % of the weight; a packed bed puts most of it there).
//!     The plain check is asserted on the deeper study bed ([`DEEP`], not in CI), where walls
//!     and floor together carry < 1 % and a 5 s window resolves it.
//!
//! Cross-check: the same scene run with both fluid sides must give time-averaged pressure drops
//! within 2 % of each other and the same bubbling frequency within 10 % (the issue's): the
//! dominant frequency of the pressure-drop fluctuations (Welch spectrum, tests/support/
//! spectrum.rs). The bed is chaotic, so the two runs are different realisations of the same
//! statistics.

use super::spectrum::welch;
use super::*;

const RHO_G: f64 = 1.2;
/// Averaging window (s) of the CI column: after the poured bed's startup slug (0-0.3 s: block
/// means of dp 136-352 Pa against 250 Pa) to the end of the run.
pub const WINDOW: (f64, f64) = (0.3, 1.0);
/// Batch length (s) for the standard error of the mean: about one bubble period (~7 Hz), so
/// the 0.7 s window gives 5 batches.
pub const BATCH: f64 = 0.14;

/// One fluidized-bed validation: its scene (`scenes/validation/SCENE.toml`; bead count, column
/// cross-section and gas column height are read from it) and what the check holds it to.
#[derive(Debug, Clone, Copy)]
pub struct Bed {
    /// Scene name in scenes/validation/ (and the results.csv case suffix).
    pub scene: &'static str,
    /// Averaging window (s); the run must end at its end.
    pub window: (f64, f64),
    /// Batch length (s) of the batch-means standard error.
    pub batch: f64,
    /// Tolerance of the plain plateau, dp against the buoyant weight per area alone, asserted
    /// where given (with the standard error below a third of it, so the window resolves it).
    pub plain_tolerance: Option<f64>,
}

/// The CI column (scenes/validation/fluidized.toml): 2,000 beads, a 25 mm bed, 1 s. Its floor
/// carries ~4 % of the weight (docs/validation.md), so the plain plateau is recorded, not
/// asserted; the momentum balance is.
pub const COLUMN: Bed = Bed {
    scene: "fluidized",
    window: WINDOW,
    batch: BATCH,
    plain_tolerance: None,
};

/// The study bed (scenes/validation/fluidized_deep.toml): 4,000 beads, a 50 mm bed, where the
/// paper's wall friction and the floor's load nearly cancel (0.79 % in a 1 s trial run), over a
/// 5 s window (a 0.7 s window's standard error is ~2.6 %): the plain 3 % check.
/// Batches of 0.25 s: longer than the deeper bed's slug period (~0.2 s).
pub const DEEP: Bed = Bed {
    scene: "fluidized_deep",
    window: (0.5, 5.5),
    batch: 0.25,
    plain_tolerance: Some(0.03),
};

/// The CI column coarse-grained (scenes/validation/fluidized_coarse.toml): the same 2,000
/// beads as 250 parcels of twice the diameter; the same momentum balance (1 %) and
/// fluidization (walls < 8 %) checks as [`COLUMN`] against the real beads' weight, over
/// 0.3-2 s (set when the balance still left out the bed's momentum change over the window,
/// larger for 250 heavy parcels than for 2,000 beads: -1.16 % of the weight over 0.3-1 s).
pub const COARSE: Bed = Bed {
    scene: "fluidized_coarse",
    window: (0.3, 2.0),
    batch: BATCH,
    plain_tolerance: None,
};

/// Welch segment length (s) and resampling step (s); 1 / segment is the spectral resolution.
pub const SEGMENT: (f64, f64) = (0.34, 1.0e-3);
/// Band searched for the bubbling peak (Hz): above the window's slow drift, below the
/// single-bubble passage times of a 20 mm column.
pub const BAND: (f64, f64) = (2.0, 60.0);

/// Bead count (real beads: a coarse-grained scene's parcels times the beads each stands for),
/// column cross-section (m^2, from the box wall's x and z extents) and gas column height (m,
/// the fluid grid's y extent) of a validation scene.
fn bed_geometry(scene: &str) -> (f64, f64, f64) {
    let path = root().join(format!("scenes/validation/{scene}.toml"));
    let s = scene::Scene::from_file(&path).expect("validation scene");
    let d = s.dem().expect("DEM sections");
    assert_eq!(d.insert.len(), 1, "{scene}: one insert block");
    let n = match &d.insert[0] {
        dem::insert::InsertSpec::Lattice {
            count: Some(count), ..
        }
        | dem::insert::InsertSpec::Random { count, .. } => *count as f64 * s.beads_per_parcel(),
        other => panic!("{scene}: a lattice or random insert block, not {other:?}"),
    };
    assert_eq!(d.walls.len(), 1, "{scene}: one box wall");
    let dem::scene::WallSpec::Box { lo, hi, .. } = &d.walls[0] else {
        panic!("{scene}: a box wall");
    };
    let h = s.fluid().expect("[fluid]").domain_length()[1];
    (n, (hi[0] - lo[0]) * (hi[2] - lo[2]), h)
}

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
    /// Standard error of the time-averaged pressure drop (Pa), from the means of
    /// [`BATCH`]-long batches (batch means: the batches are longer than a bubble cycle).
    pub se: f64,
    /// Dominant frequency of the fluctuations (Hz).
    pub frequency: f64,
    /// Power-weighted mean frequency over the band (Hz).
    pub centroid: f64,
    /// Share of the particles' weight N m g the walls carried, time-averaged (-F_wall,y / N m g).
    pub wall_share: f64,
    /// Momentum-balance error: (dp A - N m (1 - rho_g/rho_p) g - F_wall,y - dP_y/dt) / (N m g),
    /// dP_y/dt the particles' vertical momentum change over the window over its length.
    pub balance: f64,
    /// Wall time of the run (s).
    pub wall: f64,
}

/// Time-averaged particle force on the walls (N, y component) over [t0, t1], from the DEM
/// side's dem/coupling.csv.
fn wall_force_y(run: &Path, t0: f64, t1: f64) -> f64 {
    let v: Vec<f64> = series_xy(&run.join("dem/coupling.csv"), Some("t"), "wall_force_y")
        .into_iter()
        .filter(|(t, _)| *t >= t0 - 1e-12 && *t <= t1 + 1e-12)
        .map(|(_, f)| f)
        .collect();
    assert!(!v.is_empty(), "no coupling.csv rows in [{t0}, {t1}]");
    v.iter().sum::<f64>() / v.len() as f64
}

/// The particles' vertical momentum change P_y(t1) - P_y(t0) (kg m/s), from the
/// `momentum_y` of the dem/coupling.csv rows ending nearest t0 and t1.
fn momentum_change(run: &Path, t0: f64, t1: f64) -> f64 {
    let rows = series_xy(&run.join("dem/coupling.csv"), Some("t"), "momentum_y");
    let at = |t: f64| {
        rows.iter()
            .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
            .expect("coupling.csv rows")
            .1
    };
    at(t1) - at(t0)
}

/// Runs the CI column ([`COLUMN`]) with fluid side `fluid` (extra launch arguments `extra`),
/// asserts the momentum balance and returns the statistics.
pub fn check(fluid: Fluid, extra: &[&str]) -> Stats {
    check_bed(&COLUMN, fluid, extra)
}

/// Runs `bed`'s scene with fluid side `fluid`, asserts the momentum balance, that the bed is
/// fluidized and, where `bed` asks for it, the plain plateau; returns the statistics.
pub fn check_bed(bed: &Bed, fluid: Fluid, extra: &[&str]) -> Stats {
    let (run, wall) = run_scene_with(bed.scene, fluid, extra);
    analyse(bed, fluid, &run, wall, "")
}

/// [`check_bed`] with the insertion seed of the scene's one `[[insert]]` block set to `seed`
/// (the run `val_SCENE_FLUID_sSEED`; its rows in results.csv carry the suffix `_sSEED`): the
/// same bed poured differently, for the seed-to-seed spread of its statistics.
pub fn check_bed_seeded(bed: &Bed, fluid: Fluid, seed: u64) -> Stats {
    let name = format!("val_{}_{}_s{seed}", bed.scene, fluid.arg());
    let path = renamed_scene(bed.scene, &name);
    let mut t: toml::Table = std::fs::read_to_string(&path)
        .unwrap()
        .parse()
        .expect("scene TOML");
    let inserts = t
        .get_mut("insert")
        .and_then(toml::Value::as_array_mut)
        .expect("[[insert]]");
    assert_eq!(inserts.len(), 1, "{}: one insert block", bed.scene);
    inserts[0]
        .as_table_mut()
        .expect("an insert table")
        .insert("seed".into(), toml::Value::Integer(seed as i64));
    std::fs::write(&path, toml::to_string(&t).unwrap()).unwrap();
    let (run, wall) = run_named(&path, &name, fluid, &[]);
    analyse(bed, fluid, &run, wall, &format!("_s{seed}"))
}

/// The statistics of `bed`'s finished run `run` (wall time `wall` s) with the checks of
/// [`check_bed`]; `suffix` is appended to the case names of its results.csv rows.
fn analyse(bed: &Bed, fluid: Fluid, run: &Path, wall: f64, suffix: &str) -> Stats {
    let dp = bed_pressure_drop(run);
    let (n, area, h) = bed_geometry(bed.scene);
    let v_p = std::f64::consts::PI / 6.0 * D_P.powi(3);
    let reference = n * v_p * (RHO_P - RHO_G) * G / area;
    let weight = n * v_p * RHO_P * G;
    let head = RHO_G * G * h;
    let (t0, t1) = bed.window;
    let t_end = dp.last().unwrap().0;
    assert!(
        approx::abs_diff_eq!(t_end, t1, epsilon = 1e-9),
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
    let batches = ((t1 - t0) / bed.batch).floor() as usize;
    let means: Vec<f64> = (0..batches)
        .map(|b| {
            let a = t1 - (b + 1) as f64 * bed.batch;
            mean_between(&dp, a, a + bed.batch) - head
        })
        .collect();
    let mb = means.iter().sum::<f64>() / batches as f64;
    let se = (means.iter().map(|m| (m - mb).powi(2)).sum::<f64>()
        / ((batches - 1) * batches) as f64)
        .sqrt();
    let spec = welch(&dp, t0, t1, SEGMENT.1, SEGMENT.0);
    let f_wall = wall_force_y(run, t0, t1);
    let inertia = momentum_change(run, t0, t1) / (t1 - t0);
    let balance = (value * area - reference * area - f_wall - inertia) / weight;
    let stats = Stats {
        dp: value,
        reference,
        halves,
        sd,
        se,
        frequency: spec.peak(BAND.0, BAND.1),
        centroid: spec.centroid(BAND.0, BAND.1),
        wall_share: -f_wall / weight,
        balance,
        wall,
    };
    let rel = (value - reference) / reference;
    println!(
        "{}: time-averaged dp {value:.3} Pa (+-{se:.2} standard error; halves {:.3}, {:.3}; sd {sd:.2}), buoyant weight / \
         area {reference:.3} Pa, {:+.2} %; walls carry {:.2} % of the weight; momentum balance \
         error {:+.3} % of the weight (the bed's momentum change in it: {:+.3} %); bubbling peak {:.2} Hz (centroid {:.2} Hz, {} \
         segments); wall {wall:.1} s",
        fluid.arg(),
        halves.0,
        halves.1,
        100.0 * rel,
        100.0 * stats.wall_share,
        100.0 * balance,
        100.0 * inertia / weight,
        stats.frequency,
        stats.centroid,
        spec.segments
    );
    record(
        &format!("{}_{}{suffix}", fluid.case_prefix(), bed.scene),
        "bed_pressure_drop_Pa",
        reference,
        value,
        wall,
    );
    record(
        &format!("{}_{}{suffix}", fluid.case_prefix(), bed.scene),
        "momentum_balance_dpA_vs_weight_plus_wall_force_N",
        (reference * area + f_wall) / weight,
        value * area / weight,
        wall,
    );
    assert!(
        balance.abs() < 0.01,
        "{}: dp A = {} N against buoyant weight + wall force {} N: the column's momentum \
         balance is off by {:+.3} % of the weight",
        fluid.arg(),
        value * area,
        reference * area + f_wall,
        100.0 * balance
    );
    // fluidized, not resting: a packed or defluidized bed puts most of its weight on the floor
    assert!(
        stats.wall_share < 0.08,
        "{}: the walls carry {:.2} % of the weight: the bed is not fluidized",
        fluid.arg(),
        100.0 * stats.wall_share
    );
    if let Some(tol) = bed.plain_tolerance {
        assert!(
            se / reference < tol / 3.0,
            "{}: the standard error of the mean dp is {:.2} % of the weight: the window does not \
             resolve a {:.0} % plateau check (lengthen it)",
            fluid.arg(),
            100.0 * se / reference,
            100.0 * tol
        );
        assert!(
            rel.abs() < tol,
            "{}: time-averaged dp {value:.3} Pa against the buoyant weight per area \
             {reference:.3} Pa: {:+.2} %, tolerance {:.0} %",
            fluid.arg(),
            100.0 * rel,
            100.0 * tol
        );
    }
    stats
}
