//! Stiff and extreme cases, coupled: the EB jets at 200 and 400 m/s into a small packed bed of
//! the paper's beads (scenes/validation/jet_extreme.toml: 2,000 beads in an hcp lattice at
//! contact, k_n = 5e5 N/m, the paper's grid and ducts, 1 ms of jet), each fluid side, through
//! `scripts/run_coupled.sh` as a user runs it. Rows with their wall times go to
//! target/validation/results.csv.
//!
//! Overlaps: the scene's guard stops a run at an overlap of 2 % of the radius (1 % of d), so
//! the run either
//! * completes: every bead state (the final DEM checkpoint) and every written gas field
//!   finite, and the peak overlaps **measured** by the DEM side (`max_overlap_pp`,
//!   `max_overlap_pw` of dem/coupling.csv, fractions of d, the largest over every substep)
//!   below 1 % of d; or
//! * stops with the guard's diagnosis, which must name the particle (`particle id`), its place
//!   (`at [x, y, z]`) and what to change (`raise the spring constant`, the guard key).
//!
//! The void-fraction floor: the lattice's solid fraction (0.74) is above the coupling's
//! max_solid_fraction 0.7, so every step redistributes volume. Checked: a non-zero
//! `redistributed_volume` in every row of dem/coupling.csv; no cell of the gas fields the
//! fluid side holds at the end (the last eps_g it received) below the floor 1 - 0.7, to
//! rounding (1e-12), and cells at the floor (the deposition fills an overfull cell exactly to
//! its cap). Native side, from the final beads (the DEM checkpoint) deposited here on the
//! native grid: (a) without a cap (max_solid_fraction 0.999999, which no cell reaches: peak
//! ~0.86), the excess over 0.7 summed over the cells equals the last row's
//! `redistributed_volume` (printed to 7 digits: 1e-6 relative); (b) with the cap, the solid
//! volume on the grid equals the beads' volume (1e-12 relative) and the field equals the
//! native side's last eps_g (VTK) to 1e-12. The OpenFOAM side's grid fractions come from its
//! snappyHexMesh mesh (not rebuilt here), so (a) and (b) are checked on the native side only.
//!
//! The guard's branch is exercised on its own (`a_guard_stop_...`): the 200 m/s native case
//! with the guard at 0.1 % of d must stop with that diagnosis, naming a bead that is at the
//! named place, past the limit, in the failed state the DEM side saved.
//!
//! Command: `cargo test --release --test extreme jets:: -- --nocapture --test-threads 1`
//! (measured 77 s for the four jet cases and 10 s for the guard stop, on 2 shared cores).

use crate::support::{foam, launch, read_vtk, record, root, series_xy, Fluid};
use coupling::{DemFields, DepositOptions, Depositor, DragWeights, Kernel, Particles};
use fluid::case::CaseSolver;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// One coupled run at a time (2 cores).
static LOCK: Mutex<()> = Mutex::new(());

/// The coupling's max_solid_fraction (the scene leaves the default).
const SMAX: f64 = 0.7;
/// The overlap limit the issue asks for, as a fraction of d.
const OVERLAP_LIMIT: f64 = 0.01;

/// The scene at jet speed `v` (m/s) for `fluid`, written as target/validation/scenes/NAME.toml.
fn scene(v: f64, fluid: Fluid) -> (String, PathBuf) {
    let name = format!("val_jet_extreme_v{v:.0}_{}", fluid.arg());
    let path = scene_with(
        &name,
        &[("\nvelocity = 200.0\n", &format!("\nvelocity = {v:.1}\n"))],
    );
    (name, path)
}

/// jet_extreme.toml named `name` with the text replacements `edits`, written as
/// target/validation/scenes/NAME.toml.
fn scene_with(name: &str, edits: &[(&str, &str)]) -> PathBuf {
    let mut text =
        std::fs::read_to_string(root().join("scenes/validation/jet_extreme.toml")).unwrap();
    for (old, new) in [(
        "name = \"val_jet_extreme\"",
        &format!("name = \"{name}\"")[..],
    )]
    .iter()
    .chain(edits)
    {
        assert!(text.contains(old), "jet_extreme.toml lacks `{old}`");
        text = text.replace(old, new);
    }
    let dir = root().join("target/validation/scenes");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// Column `col` of dem/coupling.csv.
fn column(run: &Path, col: &str) -> Vec<f64> {
    series_xy(&run.join("dem/coupling.csv"), None, col)
        .into_iter()
        .map(|p| p.1)
        .collect()
}

/// The last gas fields the fluid side wrote: (eps_g, U components), per cell.
fn last_fields(run: &Path, fluid: Fluid) -> (Vec<f64>, Vec<f64>) {
    match fluid {
        Fluid::Native => {
            let mut p: Vec<PathBuf> = std::fs::read_dir(run.join("fluid/vtk"))
                .unwrap()
                .map(|e| e.unwrap().path())
                .collect();
            p.sort();
            let v = read_vtk(p.last().expect("a fluid VTK file"));
            (v.eps_g, v.u.iter().flatten().copied().collect())
        }
        Fluid::OpenFoam => {
            let (_, eps, u) = foam::last_cell_fields(&run.join("fluid"));
            (eps, u)
        }
    }
}

/// The final beads (the DEM side's checkpoint at the end of the run, or of the failed state).
fn final_beads(run: &Path) -> dem::Simulation {
    dem::checkpoint::load(&run.join("dem/checkpoint.bin"))
        .expect("final DEM checkpoint")
        .sim
}

/// The native side's deposition checks (a) and (b) of the module doc; returns the excess
/// computed here (m^3).
fn check_deposition_native(scene_path: &Path, run: &Path, eps_fluid: &[f64], redist: f64) -> f64 {
    let whole = scene::Scene::from_file(scene_path).unwrap();
    let solver = whole.fluid().unwrap().build().unwrap();
    let grid = fluid::run::coupling_grid(&solver).unwrap();
    let sim = final_beads(run);
    let p = &sim.particles;
    let beta = vec![0.0; p.len()];
    let parts = Particles {
        positions: &p.position,
        radii: &p.radius,
        velocities: &p.velocity,
        beta: DragWeights::Beta(&beta),
    };
    let deposit = |smax: f64| {
        let mut out = DemFields::new(grid.n_cells());
        let rep = Depositor::new(&grid)
            .deposit(
                &grid,
                &parts,
                &DepositOptions {
                    kernel: Kernel::Trilinear,
                    max_solid_fraction: smax,
                },
                &mut out,
            )
            .unwrap();
        (out.eps_g().to_vec(), rep)
    };
    let (raw, raw_rep) = deposit(0.999999);
    assert_eq!(raw_rep.overfull_cells, 0, "uncapped deposit redistributed");
    let excess: f64 = (0..grid.n_cells())
        .map(|c| ((1.0 - raw[c]) * grid.fluid_volume(c) - SMAX * grid.fluid_volume(c)).max(0.0))
        .sum();
    assert!(
        approx::abs_diff_eq!(redist, excess, epsilon = 1e-6 * excess),
        "coupling.csv redistributed_volume {redist:e} vs the excess {excess:e}"
    );
    let (capped, rep) = deposit(SMAX);
    let solid: f64 = (0..grid.n_cells())
        .map(|c| (1.0 - capped[c]) * grid.fluid_volume(c))
        .sum();
    assert!(
        approx::abs_diff_eq!(
            solid,
            rep.particle_volume,
            epsilon = 1e-12 * rep.particle_volume
        ),
        "solid on the grid {solid:e} vs the beads' {:e}",
        rep.particle_volume
    );
    let worst = capped
        .iter()
        .zip(eps_fluid)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        worst <= 1e-12,
        "the native side's eps_g differs by {worst:e}"
    );
    excess
}

fn jet_case(v: f64, fluid: Fluid) {
    let _g = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let (name, path) = scene(v, fluid);
    let case = format!("coupled_jet_extreme_v{v:.0}_{}", fluid.arg());
    let l = launch(&path, fluid, &[]);
    let run = root().join("target/runs").join(&name);
    let (pp, pw) = (
        column(&run, "max_overlap_pp"),
        column(&run, "max_overlap_pw"),
    );
    let peak = |x: &[f64]| x.iter().copied().fold(0.0, f64::max);
    let (pp_max, pw_max) = (peak(&pp), peak(&pw));
    println!(
        "{case}: {} fluid steps recorded, peak overlap {:.4}% of d (pairs), {:.4}% (walls), \
         {:.1} s",
        pp.len(),
        100.0 * pp_max,
        100.0 * pw_max,
        l.wall_s
    );
    record(
        &case,
        "max_overlap_pp_over_d",
        OVERLAP_LIMIT,
        pp_max,
        l.wall_s,
    );
    record(
        &case,
        "max_overlap_pw_over_d",
        OVERLAP_LIMIT,
        pw_max,
        l.wall_s,
    );
    if !l.ok {
        // the guard's stop: particle, place, what to change
        for m in [
            "particle id",
            " at [",
            "raise the spring constant",
            "guard.max_overlap_fraction",
        ] {
            assert!(
                l.text.contains(m),
                "{case}: the failure lacks `{m}`:\n{}",
                l.text
            );
        }
        record(&case, "guard_stop", 1.0, 1.0, l.wall_s);
        return;
    }
    assert!(
        pp_max < OVERLAP_LIMIT && pw_max < OVERLAP_LIMIT,
        "{case}: overlaps"
    );
    let sim = final_beads(&run);
    let p = &sim.particles;
    assert_eq!(p.len(), 2000);
    let speed = (0..p.len())
        .map(|i| {
            for a in 0..3 {
                assert!(
                    p.position[i][a].is_finite() && p.velocity[i][a].is_finite(),
                    "{case}: bead {} not finite",
                    p.id[i]
                );
            }
            dem::vec3::norm(p.velocity[i])
        })
        .fold(0.0, f64::max);
    let (eps, u) = last_fields(&run, fluid);
    assert!(u.iter().all(|x| x.is_finite()), "{case}: U not finite");
    assert!(
        eps.iter().all(|x| x.is_finite()),
        "{case}: eps_g not finite"
    );
    let u_max = u
        .chunks(3)
        .map(|c| (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt())
        .fold(0.0, f64::max);
    let eps_min = eps.iter().copied().fold(1.0, f64::min);
    let at_floor = eps
        .iter()
        .filter(|&&e| (e - (1.0 - SMAX)).abs() < 1e-9)
        .count();
    let redist = column(&run, "redistributed_volume");
    println!(
        "{case}: fastest bead {speed:.2} m/s, fastest gas {u_max:.1} m/s, smallest eps_g \
         {eps_min:.12} ({at_floor} cells at the floor 0.3), redistributed volume {:.4e} - \
         {:.4e} m^3 per step",
        redist.iter().copied().fold(f64::INFINITY, f64::min),
        peak(&redist)
    );
    record(&case, "eps_g_min", 1.0 - SMAX, eps_min, l.wall_s);
    record(&case, "bead_speed_max_m_s", 0.0, speed, l.wall_s);
    assert!(
        eps_min >= 1.0 - SMAX - 1e-12,
        "{case}: eps_g {eps_min} below the floor"
    );
    assert!(at_floor > 0, "{case}: no cell at the floor");
    assert!(
        redist.iter().all(|&r| r > 0.0),
        "{case}: a step without redistribution"
    );
    if fluid == Fluid::Native {
        let last = *redist.last().unwrap();
        let excess = check_deposition_native(&path, &run, &eps, last);
        record(&case, "redistributed_volume_m3", excess, last, l.wall_s);
    }
}

#[test]
fn jets_at_200_m_s_native() {
    jet_case(200.0, Fluid::Native);
}

#[test]
fn jets_at_400_m_s_native() {
    jet_case(400.0, Fluid::Native);
}

#[test]
fn jets_at_200_m_s_openfoam() {
    jet_case(200.0, Fluid::OpenFoam);
}

#[test]
fn jets_at_400_m_s_openfoam() {
    jet_case(400.0, Fluid::OpenFoam);
}

/// The numbers after `marker` in `text`: `[x, y, z]` (m).
fn position_after(text: &str, marker: &str) -> [f64; 3] {
    let at = text
        .find(marker)
        .unwrap_or_else(|| panic!("no `{marker}` in:\n{text}"));
    let rest = &text[at + marker.len()..];
    let inner = &rest[..rest.find(']').expect("a closing ]")];
    let v: Vec<f64> = inner
        .split(',')
        .map(|x| x.trim().parse().unwrap())
        .collect();
    [v[0], v[1], v[2]]
}

/// The guard's stop inside a coupled run: the 200 m/s native case with the guard at 0.2 % of
/// the radius (0.1 % of d, below the 0.16-0.20 % of d that run reaches). The launcher must
/// fail, passing on the DEM side's diagnosis (particle, place, what to change); the particle
/// it names must be at that place in the failed state the DEM side saved (dem/checkpoint.bin,
/// marked not resumable), overlapping a wall or bead by more than the limit; and every
/// completed step's measured overlaps in dem/coupling.csv must be within the limit (else the
/// guard would have stopped there).
#[test]
fn a_guard_stop_names_the_particle_its_place_and_the_remedy() {
    let _g = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let name = "val_jet_extreme_guard_native";
    let limit = 0.002;
    let path = scene_with(
        name,
        &[(
            "max_overlap_fraction = 0.02\n",
            "max_overlap_fraction = 0.002\n",
        )],
    );
    let l = launch(&path, Fluid::Native, &[]);
    assert!(!l.ok, "the run should have stopped at the guard");
    for m in [
        "DEM side unstable",
        "particle id",
        " at [",
        "guard.max_overlap_fraction",
        "raise the spring constant",
    ] {
        assert!(l.text.contains(m), "the failure lacks `{m}`:\n{}", l.text);
    }
    let at = l.text.find("particle id ").unwrap() + "particle id ".len();
    let id: u32 = l.text[at..].split(' ').next().unwrap().parse().unwrap();
    let place = position_after(&l.text[at..], " at [");
    let run = root().join("target/runs").join(name);
    let sim = final_beads(&run);
    let i = sim.index_of(id).expect("the named particle");
    // printed with `{:?}`: the shortest text that reads back to the same double
    assert_eq!(sim.particles.position[i], place, "named place");
    let r = sim.particles.radius[i];
    let wall = sim
        .walls
        .iter()
        .map(|w| (r - w.level_set(place, 1.0).0) / r)
        .fold(0.0, f64::max);
    let pair = (0..sim.particles.len())
        .filter(|&j| j != i)
        .map(|j| (2.0 * r - dem::vec3::norm(dem::vec3::sub(sim.particles.position[j], place))) / r)
        .fold(0.0, f64::max);
    assert!(
        wall.max(pair) > limit,
        "the named bead overlaps by {:.4}% of r only",
        100.0 * wall.max(pair)
    );
    let recorded = column(&run, "max_overlap_pp")
        .into_iter()
        .chain(column(&run, "max_overlap_pw"))
        .fold(0.0, f64::max);
    assert!(
        recorded <= 0.5 * limit,
        "recorded {recorded} of d past the limit"
    );
    println!(
        "guard stop after {:.1} s: particle {id} at {place:?}, overlap {:.3}% of r; recorded \
         steps' peak {:.4}% of d",
        l.wall_s,
        100.0 * wall.max(pair),
        100.0 * recorded
    );
    record(
        "coupled_jet_extreme_guard_stop_native",
        "named_bead_overlap_over_r",
        limit,
        wall.max(pair),
        l.wall_s,
    );
}
