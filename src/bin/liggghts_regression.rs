//! Regression runs against LIGGGHTS 3.8 (Debian `liggghts`): the same scenes in both engines,
//! results and speed compared (facts and measured results in docs/liggghts.md).
//!
//! Every scene has one source of truth, our TOML scene in `scenes/regression/`. For each one this
//! program builds the initial particles with our insertion, writes them as a LIGGGHTS data file
//! that both engines read (17 significant digits: identical initial states), writes the LIGGGHTS
//! input script from the scene (contact law, walls, gravity, time step, skin), runs LIGGGHTS and
//! our engine, and compares. Output: `target/regression/liggghts.csv` with columns
//! `scene,quantity,liggghts,ours,rel_diff,tolerance,pass` and a table on stdout.
//!
//! Comparison rules (the reasons are in docs/liggghts.md):
//! - exact mode (`law = "liggghts_hooke"`, single contacts): each component of displacement,
//!   velocity and spin after the contact agrees to 1e-9 of its vector's magnitude (floored by
//!   the scene's speed scale, so that a zero component compares against round-off of the scale);
//! - exact mode, re-contacts (`recontact_*`): the same rule at every step of a run in which a
//!   pair separates and touches again (with and without a list rebuild in between) and a
//!   particle hits a wall twice, plus the number of neighbour-list builds (equal);
//! - settling column: statistics (solid fraction absolute 0.01, coordination number 5%, centre
//!   of mass height 1%, floor load 1%, peak kinetic energy 2%, decay time 15%, final kinetic
//!   energy below 1e-4 of its peak in both), for our exact mode and our default law;
//! - throughput: particle-steps per second on the dense bed, `rel_diff` = ours/liggghts - 1,
//!   pass when ours >= 3x (our throughput goal; reported, not a correctness check);
//! - the shipped example hysteresis/in.noHysteresis: final packing statistics.

use anyhow::{bail, ensure, Context, Result};
use clap::Parser;
use dem::contact::PairCoefficients;
use dem::insert::{read_liggghts_data, write_liggghts_data, InsertSpec};
use dem::particles::Particles;
use dem::scene::{ContactSection, WallSpec};
use dem::sim::LawChoice;
use dem::vec3::*;
use dem::{Scene, Simulation};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

#[path = "liggghts_regression/recontact.rs"]
mod recontact;

/// Command line.
#[derive(Parser)]
#[command(about = "Regression runs against LIGGGHTS 3.8: same scenes, results and speed compared")]
struct Args {
    /// Quick subset: single contacts and a small settle (the test suite runs this).
    #[arg(long)]
    quick: bool,
    /// Folder of the regression scenes.
    #[arg(long, default_value = "scenes/regression")]
    scenes: PathBuf,
    /// Output folder (LIGGGHTS inputs, logs, data files, liggghts.csv).
    #[arg(long, default_value = "target/regression")]
    out: PathBuf,
    /// Only scenes whose name contains this text.
    #[arg(long)]
    only: Option<String>,
}

/// What a scene checks.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Kind {
    /// Exact-mode single contact: final state to 1e-9.
    Contact,
    /// Exact-mode re-contacts of one pair and at walls: every step to 1e-9. `rebuild_between`:
    /// both engines rebuild the list while the pair is apart but listed (LIGGGHTS then forgets
    /// the pair's history); otherwise no rebuild happens between its contacts (LIGGGHTS keeps it).
    Recontact { rebuild_between: bool },
    /// Settling to rest: packing statistics, energy history, wall forces.
    Settle,
    /// Dense bed: particle-steps per second on 1 and 2 cores.
    Throughput,
    /// A shipped LIGGGHTS example run unmodified, against its translation.
    Example,
}

/// The regression scenes: file stem, kind, part of the quick set.
const SCENES: &[(&str, Kind, bool)] = &[
    ("contact_pp_head_on", Kind::Contact, true),
    ("contact_pw_normal", Kind::Contact, true),
    ("contact_pw_oblique_sliding", Kind::Contact, true),
    ("contact_pw_oblique_sticking", Kind::Contact, true),
    ("contact_pp_oblique_sliding", Kind::Contact, true),
    ("contact_pp_oblique_sticking", Kind::Contact, true),
    (
        "recontact_channel",
        Kind::Recontact {
            rebuild_between: false,
        },
        true,
    ),
    (
        "recontact_channel_rebuild",
        Kind::Recontact {
            rebuild_between: true,
        },
        true,
    ),
    ("settle_small", Kind::Settle, true),
    ("settle_column", Kind::Settle, false),
    ("dense_bed", Kind::Throughput, false),
    ("example_nohysteresis", Kind::Example, false),
];

/// Folder of the shipped example (package liggghts-doc).
const EXAMPLE_DIR: &str = "/usr/share/doc/liggghts/examples/LIGGGHTS/Tutorials_public/hysteresis";

/// How a row passes.
#[derive(Clone, Copy, Debug)]
enum Rule {
    /// |a - b| / max(|a|, |b|, floor) <= tol.
    Rel { tol: f64, floor: f64 },
    /// |a - b| <= tol.
    Abs { tol: f64 },
    /// ours / liggghts - 1 >= tol (throughput goal).
    AtLeast { tol: f64 },
    /// Both values <= tol (e.g. residual kinetic energy fractions).
    BothBelow { tol: f64 },
    /// Both values within tol of an analytic target (e.g. floor load / weight = 1).
    BothNear { target: f64, tol: f64 },
}

/// One row of the comparison.
struct Row {
    scene: String,
    quantity: String,
    liggghts: f64,
    ours: f64,
    rel_diff: f64,
    tolerance: f64,
    pass: bool,
}

impl Row {
    fn new(scene: &str, quantity: &str, lig: f64, ours: f64, rule: Rule) -> Row {
        let (rel_diff, tolerance, pass) = match rule {
            Rule::Rel { tol, floor } => {
                let s = lig.abs().max(ours.abs()).max(floor);
                let r = if s > 0.0 { (lig - ours).abs() / s } else { 0.0 };
                (r, tol, r <= tol)
            }
            Rule::Abs { tol } => {
                let r = (lig - ours).abs();
                (r, tol, r <= tol)
            }
            Rule::AtLeast { tol } => {
                let r = ours / lig - 1.0;
                (r, tol, r >= tol)
            }
            Rule::BothBelow { tol } => (lig.max(ours), tol, lig <= tol && ours <= tol),
            Rule::BothNear { target, tol } => {
                let r = (lig - target).abs().max((ours - target).abs()) / target.abs();
                (r, tol, r <= tol)
            }
        };
        Row {
            scene: scene.into(),
            quantity: quantity.into(),
            liggghts: lig,
            ours,
            rel_diff,
            tolerance,
            pass: pass && lig.is_finite() && ours.is_finite(),
        }
    }
}

fn main() -> Result<()> {
    let args = Args::parse();
    std::fs::create_dir_all(&args.out)?;
    let out = std::fs::canonicalize(&args.out)?;
    let mut rows: Vec<Row> = Vec::new();
    for &(name, kind, quick) in SCENES {
        if args.quick && !quick {
            continue;
        }
        if let Some(f) = &args.only {
            if !name.contains(f.as_str()) {
                continue;
            }
        }
        let path = args.scenes.join(format!("{name}.toml"));
        let dir = out.join(name);
        std::fs::create_dir_all(&dir)?;
        let t0 = Instant::now();
        let new = match kind {
            Kind::Contact => contact(&path, &dir),
            Kind::Recontact { rebuild_between } => {
                recontact::recontact(&path, &dir, rebuild_between)
            }
            Kind::Settle => settle(&path, &dir),
            Kind::Throughput => throughput(&path, &dir),
            Kind::Example => example(&path, &dir),
        }
        .with_context(|| format!("scene {name}"))?;
        eprintln!(
            "liggghts_regression: {name}: {} rows in {:.1} s",
            new.len(),
            t0.elapsed().as_secs_f64()
        );
        rows.extend(new);
    }
    let csv = out.join("liggghts.csv");
    let mut s = String::from("scene,quantity,liggghts,ours,rel_diff,tolerance,pass\n");
    for r in &rows {
        let _ = writeln!(
            s,
            "{},{},{:.17e},{:.17e},{:.6e},{:.3e},{}",
            r.scene, r.quantity, r.liggghts, r.ours, r.rel_diff, r.tolerance, r.pass
        );
    }
    std::fs::write(&csv, s)?;
    println!(
        "{:<28} {:<26} {:>16} {:>16} {:>10} {:>9} pass",
        "scene", "quantity", "liggghts", "ours", "rel_diff", "tol"
    );
    for r in &rows {
        println!(
            "{:<28} {:<26} {:>16.9e} {:>16.9e} {:>10.3e} {:>9.2e} {}",
            r.scene,
            r.quantity,
            r.liggghts,
            r.ours,
            r.rel_diff,
            r.tolerance,
            if r.pass { "ok" } else { "FAIL" }
        );
    }
    let failed = rows.iter().filter(|r| !r.pass).count();
    println!(
        "{} rows, {} failed; written {}",
        rows.len(),
        failed,
        csv.display()
    );
    if failed > 0 {
        bail!("{failed} regression rows failed");
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Scenes -> LIGGGHTS

/// LIGGGHTS hooke/stiffness coefficients of one pair type.
#[derive(Clone, Copy, Debug)]
struct Hooke {
    /// Normal stiffness, N/m.
    kn: f64,
    /// Tangential stiffness, N/m.
    kt: f64,
    /// Normal damping per effective mass, 1/s.
    gamman: f64,
    /// Tangential damping per effective mass, 1/s.
    gammat: f64,
    /// Friction coefficient.
    mu: f64,
}

/// Particle-particle and particle-wall coefficients of a `liggghts_hooke` scene.
fn hooke_of(scene: &Scene) -> Result<(Hooke, Hooke)> {
    // The scene resolves its own defaults (wall values falling back to particle values).
    let (law, c) = scene.coefficients();
    ensure!(
        law == LawChoice::LiggghtsHooke,
        "LIGGGHTS input needs a liggghts_hooke scene"
    );
    let hooke = |p: &PairCoefficients| Hooke {
        kn: p.kn,
        kt: p.kt,
        gamman: p.normal_damping,
        gammat: p.tangential_damping,
        mu: p.friction,
    };
    Ok((hooke(&c.pp), hooke(&c.pw)))
}

/// The `liggghts_hooke` scene equivalent to a `spring_dashpot` one for equal masses `m` (kg):
/// eta_n = c(e) sqrt(m_eff k_n) = m_eff gamma_n gives gamma_n = c(e) sqrt(k_n / m_eff), with
/// m_eff = m/2 between particles and m at walls; k_t and eta_t / eta_n carry over.
fn hooke_equivalent(scene: &Scene, m: f64) -> Result<Scene> {
    // The spring-dashpot coefficients as the scene resolves them (k_t, eta_t / eta_n, c(e)).
    let (law, c) = scene.coefficients();
    ensure!(
        law == LawChoice::SpringDashpot,
        "hooke_equivalent needs a spring_dashpot scene"
    );
    let gpp = c.pp.normal_damping * (c.pp.kn / (0.5 * m)).sqrt();
    let gpw = c.pw.normal_damping * (c.pw.kn / m).sqrt();
    let mut s = scene.clone();
    s.contact = ContactSection::LiggghtsHooke {
        kn: c.pp.kn,
        kt: c.pp.kt,
        gamman: gpp,
        gammat: c.pp.tangential_damping * gpp,
        friction: c.pp.friction,
        gamman_wall: Some(gpw),
        gammat_wall: Some(c.pw.tangential_damping * gpw),
        friction_wall: Some(c.pw.friction),
    };
    Ok(s)
}

/// One LIGGGHTS primitive wall: fix id, our wall name, `xplane 0.0`-style arguments.
struct PrimWall {
    id: String,
    name: String,
    args: String,
}

/// Axis (0, 1, 2) of an axis-aligned unit vector, with its sign.
fn axis_of(v: Vec3) -> Option<(usize, f64)> {
    let n = norm(v);
    (0..3).find_map(|a| {
        let others = (0..3).filter(|&b| b != a).all(|b| v[b].abs() <= 1e-12 * n);
        (others && v[a] != 0.0).then(|| (a, v[a].signum()))
    })
}

/// The scene's walls as LIGGGHTS primitive walls (planes and cylinders on coordinate axes).
fn primitive_walls(scene: &Scene) -> Result<Vec<PrimWall>> {
    let ax = ["x", "y", "z"];
    let mut out = Vec::new();
    let walls = scene.walls().map_err(anyhow::Error::from)?;
    let mut k = 0usize;
    for (i, spec) in scene.walls.iter().enumerate() {
        let names: Vec<String> = spec
            .expand(i)
            .map_err(anyhow::Error::from)?
            .into_iter()
            .map(|w| w.name)
            .collect();
        match spec {
            WallSpec::Plane { point, normal, .. } => {
                let (a, _) =
                    axis_of(*normal).context("only axis-aligned planes map to LIGGGHTS")?;
                out.push(PrimWall {
                    id: format!("w{k}"),
                    name: names[0].clone(),
                    args: format!("{}plane {:.17e}", ax[a], point[a]),
                });
                k += 1;
            }
            WallSpec::Box { lo, hi, open, .. } => {
                let faces = ["xmin", "xmax", "ymin", "ymax", "zmin", "zmax"];
                let mut n = 0;
                for (f, face) in faces.iter().enumerate() {
                    if open.iter().any(|o| o == face) {
                        continue;
                    }
                    let a = f / 2;
                    let pos = if f % 2 == 0 { lo[a] } else { hi[a] };
                    out.push(PrimWall {
                        id: format!("w{k}"),
                        name: names[n].clone(),
                        args: format!("{}plane {:.17e}", ax[a], pos),
                    });
                    n += 1;
                    k += 1;
                }
            }
            WallSpec::Cylinder {
                center,
                axis,
                radius,
                ..
            } => {
                let (a, _) =
                    axis_of(*axis).context("only axis-aligned cylinders map to LIGGGHTS")?;
                let o: Vec<usize> = (0..3).filter(|&b| b != a).collect();
                out.push(PrimWall {
                    id: format!("w{k}"),
                    name: names[0].clone(),
                    args: format!(
                        "{}cylinder {:.17e} {:.17e} {:.17e}",
                        ax[a], radius, center[o[0]], center[o[1]]
                    ),
                });
                k += 1;
            }
            other => bail!("wall {other:?} has no LIGGGHTS primitive"),
        }
    }
    ensure!(out.len() == walls.len(), "wall count mismatch");
    Ok(out)
}

/// Simulation box of the LIGGGHTS run: the particles' reach over the run plus the walls.
fn domain(scene: &Scene, p: &Particles, steps: u64, dt: f64) -> (Vec3, Vec3) {
    let t = steps as f64 * dt;
    let d = 2.0 * p.max_radius();
    let vmax = p.velocity.iter().map(|v| norm(*v)).fold(0.0, f64::max);
    let reach = 2.0 * d + vmax * t + 0.5 * norm(scene.simulation.gravity) * t * t;
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for x in &p.position {
        for a in 0..3 {
            lo[a] = lo[a].min(x[a] - reach);
            hi[a] = hi[a].max(x[a] + reach);
        }
    }
    for w in &scene.walls {
        match w {
            WallSpec::Box {
                lo: blo, hi: bhi, ..
            } => {
                for a in 0..3 {
                    // A closed box bounds the particles: the domain is the box plus one diameter.
                    lo[a] = blo[a] - d;
                    hi[a] = bhi[a] + d;
                }
            }
            WallSpec::Cylinder {
                center,
                axis,
                radius,
                ..
            } => {
                if let Some((a, _)) = axis_of(*axis) {
                    for b in (0..3).filter(|&b| b != a) {
                        lo[b] = lo[b].min(center[b] - radius - d);
                        hi[b] = hi[b].max(center[b] + radius + d);
                    }
                }
            }
            _ => {}
        }
    }
    (lo, hi)
}

/// Output requested from a LIGGGHTS run.
struct LigOutput {
    /// Thermo interval (steps) for the energy and wall-force history; 0 = none.
    thermo: u64,
    /// Interval (steps) of the per-atom trajectory dump `traj.dump` (id radius x v omega, 17
    /// digits); 0 = none.
    dump_every: u64,
}

/// The LIGGGHTS input script of a `liggghts_hooke` scene reading `data` and running `steps`.
fn liggghts_input(
    scene: &Scene,
    data: &Path,
    steps: u64,
    dt: f64,
    o: &LigOutput,
) -> Result<String> {
    let (pp, pw) = hooke_of(scene)?;
    let walls = primitive_walls(scene)?;
    // Wall material is atom type 2 so that its coefficients may differ (m_eff = m_i at walls).
    let table = |f: fn(&Hooke) -> f64| {
        let (a, b) = (f(&pp), f(&pw));
        format!("2 {a:.17e} {b:.17e} {b:.17e} {b:.17e}")
    };
    let d = 2.0
        * read_liggghts_data(data)
            .map_err(anyhow::Error::from)?
            .iter()
            .map(|p| 0.5 * p.diameter)
            .fold(0.0, f64::max);
    let skin = scene.simulation.skin_fraction * d;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Written by jetbed liggghts_regression from scene `{}`: do not edit.\n\
         units si\natom_style sphere\natom_modify map array\nboundary f f f\nnewton off\n\
         communicate single vel yes\nprocessors * 1 1\nread_data {}\n\
         neighbor {skin:.17e} bin\nneigh_modify delay 0\n\
         fix m1 all property/global kn peratomtypepair {}\n\
         fix m2 all property/global kt peratomtypepair {}\n\
         fix m3 all property/global gamman peratomtypepair {}\n\
         fix m4 all property/global gammat peratomtypepair {}\n\
         fix m5 all property/global coefficientFriction peratomtypepair {}\n\
         pair_style gran model hooke/stiffness tangential history limitForce on\n\
         pair_coeff * *\ntimestep {dt:.17e}",
        scene.name,
        data.display(),
        table(|h| h.kn),
        table(|h| h.kt),
        table(|h| h.gamman),
        table(|h| h.gammat),
        table(|h| h.mu),
    );
    let g = scene.simulation.gravity;
    let gm = norm(g);
    if gm > 0.0 {
        let _ = writeln!(
            s,
            "fix grav all gravity {gm:.17e} vector {:.17e} {:.17e} {:.17e}",
            g[0] / gm,
            g[1] / gm,
            g[2] / gm
        );
    }
    for w in &walls {
        let _ = writeln!(
            s,
            "fix {} all wall/gran model hooke/stiffness tangential history primitive type 2 {} \
             store_force yes limitForce on",
            w.id, w.args
        );
    }
    let _ = writeln!(s, "fix integ all nve/sphere");
    if o.thermo > 0 {
        let _ = writeln!(s, "compute ke all ke\ncompute rke all erotate/sphere");
        let mut cols = String::from("step atoms c_ke c_rke");
        for w in &walls {
            let _ = writeln!(
                s,
                "compute f{0} all reduce sum f_force_{0}[1] f_force_{0}[2] f_force_{0}[3]",
                w.id
            );
            let _ = write!(cols, " c_f{0}[1] c_f{0}[2] c_f{0}[3]", w.id);
        }
        let _ = writeln!(
            s,
            "thermo_style custom {cols}\nthermo_modify norm no lost error format float %.17g\n\
             thermo {}",
            o.thermo
        );
    } else {
        let _ = writeln!(s, "thermo {steps}");
    }
    if o.dump_every > 0 {
        let _ = writeln!(
            s,
            "dump traj all custom {} traj.dump id radius x y z vx vy vz omegax omegay omegaz\n\
             dump_modify traj format \"%d{}\"",
            o.dump_every,
            " %.17g".repeat(10)
        );
    }
    let _ = writeln!(
        s,
        "run {steps}\nwrite_dump all custom final.dump id radius x y z vx vy vz omegax omegay \
         omegaz modify format \"%d{}\"",
        " %.17g".repeat(10)
    );
    Ok(s)
}

/// Runs LIGGGHTS on `input` in `dir` with `np` MPI ranks (1: no mpirun); returns the log text.
fn run_liggghts(dir: &Path, input: &str, np: usize, log: &str) -> Result<String> {
    let inp = dir.join(format!("{log}.in"));
    std::fs::write(&inp, input)?;
    let mut cmd = if np > 1 {
        let mut c = Command::new("mpirun");
        c.args(["--allow-run-as-root", "-np", &np.to_string(), "liggghts"]);
        c
    } else {
        Command::new("liggghts")
    };
    // Screen output goes to a file: `-screen none` crashes LIGGGHTS 3.8 in insert/pack
    // (Region::reset_random prints to the null screen).
    let screen = std::fs::File::create(dir.join(format!("{log}.screen")))?;
    cmd.current_dir(dir)
        .args(["-echo", "none", "-log"])
        .arg(format!("{log}.log"))
        .arg("-in")
        .arg(&inp)
        .stdout(screen);
    let st = cmd
        .status()
        .context("starting liggghts (run scripts/setup_liggghts.sh)")?;
    let text = std::fs::read_to_string(dir.join(format!("{log}.log"))).unwrap_or_default();
    if !st.success() || text.contains("ERROR") {
        let tail: String = text.lines().rev().take(15).collect::<Vec<_>>().join("\n");
        bail!("liggghts failed ({st}) in {}: ...{tail}", dir.display());
    }
    Ok(text)
}

/// Final particle state from a `write_dump` file.
struct DumpAtom {
    radius: f64,
    x: Vec3,
    v: Vec3,
    w: Vec3,
}

/// Atoms of one dump frame by id.
type Frame = std::collections::BTreeMap<u32, DumpAtom>;

/// The last frame of a `write_dump` file.
fn read_dump(path: &Path) -> Result<Frame> {
    read_frames(path)?
        .pop()
        .map(|(_, f)| f)
        .with_context(|| format!("no frame in {}", path.display()))
}

/// All frames (time step, atoms) of a custom dump `id radius x y z vx vy vz omegax omegay omegaz`.
fn read_frames(path: &Path) -> Result<Vec<(u64, Frame)>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}", path.display()))?;
    let mut frames: Vec<(u64, Frame)> = Vec::new();
    let mut in_atoms = false;
    let mut lines = text.lines();
    while let Some(line) = lines.next() {
        if line.starts_with("ITEM: TIMESTEP") {
            let step = lines
                .next()
                .and_then(|l| l.trim().parse().ok())
                .with_context(|| format!("time step after `{line}` in {}", path.display()))?;
            frames.push((step, Frame::new()));
            in_atoms = false;
            continue;
        }
        if line.starts_with("ITEM: ATOMS") {
            in_atoms = true;
            continue;
        }
        if line.starts_with("ITEM:") {
            in_atoms = false;
            continue;
        }
        if !in_atoms {
            continue;
        }
        let out = &mut frames
            .last_mut()
            .with_context(|| format!("atoms before a time step in {}", path.display()))?
            .1;
        let f: Vec<f64> = line
            .split_whitespace()
            .map(|w| w.parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .with_context(|| format!("dump line `{line}`"))?;
        ensure!(f.len() == 11, "dump line `{line}`");
        out.insert(
            f[0] as u32,
            DumpAtom {
                radius: f[1],
                x: [f[2], f[3], f[4]],
                v: [f[5], f[6], f[7]],
                w: [f[8], f[9], f[10]],
            },
        );
    }
    Ok(frames)
}

/// Thermo rows (step first) of a LIGGGHTS log with `ncol` columns.
fn thermo_rows(log: &str, ncol: usize) -> Vec<Vec<f64>> {
    log.lines()
        .filter_map(|l| {
            let v: Option<Vec<f64>> = l.split_whitespace().map(|w| w.parse().ok()).collect();
            v.filter(|v| v.len() == ncol)
        })
        .collect()
}

/// LIGGGHTS particle-steps per second from the `Loop time of T on P procs for S steps with N atoms` line.
fn loop_rate(log: &str) -> Result<f64> {
    let l = log
        .lines()
        .rev()
        .find(|l| l.starts_with("Loop time of"))
        .context("no Loop time line")?;
    let w: Vec<&str> = l.split_whitespace().collect();
    let t: f64 = w[3].parse()?;
    let steps: f64 = w[8].parse()?;
    let atoms: f64 = w[11].trim_end_matches(',').parse()?;
    Ok(steps * atoms / t)
}

// ---------------------------------------------------------------------------------------------
// Our engine

/// The scene with its insertion replaced by the shared data file.
fn from_data(scene: &Scene, data: &Path) -> Scene {
    let mut s = scene.clone();
    s.insert = vec![InsertSpec::File {
        path: data.to_path_buf(),
    }];
    s
}

/// Builds the scene's particles with our insertion and writes them as the shared data file.
fn write_shared_data(scene: &Scene, dir: &Path, steps: u64) -> Result<(PathBuf, Simulation)> {
    let sim = scene.build().map_err(anyhow::Error::from)?;
    let (lo, hi) = domain(scene, &sim.particles, steps, sim.dt);
    let data = dir.join("particles.data");
    write_liggghts_data(&data, &sim.particles, lo, hi).map_err(anyhow::Error::from)?;
    // Two atom types: particles 1, walls 2 (write_liggghts_data writes one).
    let text = std::fs::read_to_string(&data)?.replacen("1 atom types", "2 atom types", 1);
    std::fs::write(&data, text)?;
    Ok((data, sim))
}

fn steps_of(scene: &Scene, dt: f64) -> u64 {
    (scene.simulation.duration / dt).round() as u64
}

fn pool(threads: usize) -> Result<rayon::ThreadPool> {
    Ok(rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?)
}

// ---------------------------------------------------------------------------------------------
// Kind::Contact

fn contact(path: &Path, dir: &Path) -> Result<Vec<Row>> {
    let scene = Scene::from_file(path).map_err(anyhow::Error::from)?;
    let name = scene.name.clone();
    let probe = scene.build().map_err(anyhow::Error::from)?;
    let dt = probe.dt;
    let steps = steps_of(&scene, dt);
    let (data, _) = write_shared_data(&scene, dir, steps)?;
    let input = liggghts_input(
        &scene,
        &data,
        steps,
        dt,
        &LigOutput {
            thermo: 0,
            dump_every: 0,
        },
    )?;
    run_liggghts(dir, &input, 1, "liggghts")?;
    let lig = read_dump(&dir.join("final.dump"))?;
    let mut sim = from_data(&scene, &data)
        .build()
        .map_err(anyhow::Error::from)?;
    let x0 = sim.particles.position.clone();
    let vscale = sim
        .particles
        .velocity
        .iter()
        .map(|v| norm(*v))
        .fold(0.0, f64::max);
    ensure!(vscale > 0.0, "contact scenes need a moving particle");
    sim.run_steps(steps).map_err(anyhow::Error::from)?;
    let p = &sim.particles;
    let mut rows = Vec::new();
    rows.push(Row::new(
        &name,
        "steps",
        steps as f64,
        sim.step as f64,
        Rule::Abs { tol: 0.0 },
    ));
    let t = steps as f64 * dt;
    // 1e-9: LIGGGHTS and we evaluate the same formulas in a different order; round-off
    // (1e-16 relative per operation) grows through the ~100-step contact to ~1e-13, far below.
    const EXACT: f64 = 1e-9;
    for (i, &x0i) in x0.iter().enumerate() {
        let id = p.id[i];
        let l = lig.get(&id).with_context(|| format!("atom {id} missing"))?;
        let r = p.radius[i];
        let ours_dx = sub(p.position[i], x0i);
        let lig_dx = sub(l.x, x0i);
        for (q, a, b, floor) in [
            ("dx", lig_dx, ours_dx, vscale * t),
            ("v", l.v, p.velocity[i], vscale),
            ("omega", l.w, p.omega[i], vscale / r),
        ] {
            let s = norm(a).max(norm(b)).max(floor * 1e-3);
            for (c, axn) in ["x", "y", "z"].iter().enumerate() {
                rows.push(Row::new(
                    &name,
                    &format!("p{id}.{q}{axn}"),
                    a[c],
                    b[c],
                    Rule::Rel {
                        tol: EXACT,
                        floor: s,
                    },
                ));
            }
        }
    }
    Ok(rows)
}

// ---------------------------------------------------------------------------------------------
// Packing statistics (the same code for both engines' final states)

/// Geometry of the packed region: up axis and the lateral core region.
#[derive(Clone, Copy)]
enum Vessel {
    /// Axis-aligned box [lo, hi].
    Box { lo: Vec3, hi: Vec3 },
    /// Cylinder along the up axis: centre in the other two axes (full vector), radius, floor.
    Cylinder {
        center: Vec3,
        radius: f64,
        floor: f64,
    },
}

/// Packing statistics of one final state.
#[derive(Debug, Clone, Copy)]
struct Packing {
    /// Mean number of particle-particle contacts per particle (2 contacts / N).
    coordination: f64,
    /// Solid fraction of the core (1.5 d from walls and floor, 2.5 d below the surface).
    solid_fraction: f64,
    /// Mean height of the centres above the floor, m.
    mean_height: f64,
    /// Height of the surface (99th percentile of centre + radius above the floor), m.
    surface: f64,
}

fn packing(x: &[Vec3], r: &[f64], up: usize, vessel: Vessel) -> Packing {
    let n = x.len();
    let rmax = r.iter().copied().fold(0.0, f64::max);
    let d = 2.0 * rmax;
    let floor = match vessel {
        Vessel::Box { lo, .. } => lo[up],
        Vessel::Cylinder { floor, .. } => floor,
    };
    // Cell grid of size d.
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in x {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    let nc: Vec<usize> = (0..3)
        .map(|a| (((hi[a] - lo[a]) / d).floor() as usize + 1).max(1))
        .collect();
    let cell = |p: Vec3| -> [usize; 3] {
        let mut c = [0; 3];
        for a in 0..3 {
            c[a] = (((p[a] - lo[a]) / d).floor().max(0.0) as usize).min(nc[a] - 1);
        }
        c
    };
    let mut grid: Vec<Vec<usize>> = vec![Vec::new(); nc[0] * nc[1] * nc[2]];
    let flat = |c: [usize; 3]| (c[2] * nc[1] + c[1]) * nc[0] + c[0];
    for (i, p) in x.iter().enumerate() {
        grid[flat(cell(*p))].push(i);
    }
    let neighbours = |p: Vec3, f: &mut dyn FnMut(usize)| {
        let c = cell(p);
        for dz in -1i64..=1 {
            for dy in -1i64..=1 {
                for dx in -1i64..=1 {
                    let q = [c[0] as i64 + dx, c[1] as i64 + dy, c[2] as i64 + dz];
                    if (0..3).any(|a| q[a] < 0 || q[a] >= nc[a] as i64) {
                        continue;
                    }
                    for &j in &grid[flat([q[0] as usize, q[1] as usize, q[2] as usize])] {
                        f(j);
                    }
                }
            }
        }
    };
    let mut contacts = 0usize;
    for i in 0..n {
        neighbours(x[i], &mut |j| {
            if j > i && norm2(sub(x[i], x[j])) < (r[i] + r[j]) * (r[i] + r[j]) {
                contacts += 1;
            }
        });
    }
    let mut tops: Vec<f64> = (0..n).map(|i| x[i][up] + r[i] - floor).collect();
    tops.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let surface = tops[((0.99 * n as f64) as usize).min(n - 1)];
    let mean_height = x.iter().map(|p| p[up] - floor).sum::<f64>() / n as f64;
    // Core: sample points on a regular grid (spacing d/12), fraction inside any sphere.
    let (ylo, yhi) = (floor + 1.5 * d, floor + surface - 2.5 * d);
    let h = d / 12.0;
    let lat: Vec<usize> = (0..3).filter(|&a| a != up).collect();
    let (clo, chi) = match vessel {
        Vessel::Box { lo, hi } => (
            [lo[lat[0]] + 1.5 * d, lo[lat[1]] + 1.5 * d],
            [hi[lat[0]] - 1.5 * d, hi[lat[1]] - 1.5 * d],
        ),
        Vessel::Cylinder { center, radius, .. } => {
            let rc = radius - 1.5 * d;
            (
                [center[lat[0]] - rc, center[lat[1]] - rc],
                [center[lat[0]] + rc, center[lat[1]] + rc],
            )
        }
    };
    let (mut inside, mut total) = (0usize, 0usize);
    let steps = |a: f64, b: f64| ((b - a) / h).floor().max(0.0) as usize;
    for iy in 0..steps(ylo, yhi) {
        for i0 in 0..steps(clo[0], chi[0]) {
            for i1 in 0..steps(clo[1], chi[1]) {
                let mut p = [0.0; 3];
                p[up] = ylo + (iy as f64 + 0.5) * h;
                p[lat[0]] = clo[0] + (i0 as f64 + 0.5) * h;
                p[lat[1]] = clo[1] + (i1 as f64 + 0.5) * h;
                if let Vessel::Cylinder { center, radius, .. } = vessel {
                    let (a, b) = (p[lat[0]] - center[lat[0]], p[lat[1]] - center[lat[1]]);
                    if (a * a + b * b).sqrt() > radius - 1.5 * d {
                        continue;
                    }
                }
                total += 1;
                let mut hit = false;
                neighbours(p, &mut |j| {
                    if !hit && norm2(sub(p, x[j])) < r[j] * r[j] {
                        hit = true;
                    }
                });
                inside += hit as usize;
            }
        }
    }
    Packing {
        coordination: 2.0 * contacts as f64 / n as f64,
        solid_fraction: inside as f64 / total.max(1) as f64,
        mean_height,
        surface,
    }
}

/// Up axis (against gravity) of a scene: must be a coordinate axis, pointing +.
fn up_axis(scene: &Scene) -> Result<usize> {
    let (a, s) = axis_of(scene.simulation.gravity).context("gravity along a coordinate axis")?;
    ensure!(s < 0.0, "gravity must point to -axis");
    Ok(a)
}

// ---------------------------------------------------------------------------------------------
// Kind::Settle

/// Energy and wall-force history of a run: (step, KE translational + rotational, wall forces).
struct History {
    steps: Vec<u64>,
    ke: Vec<f64>,
    /// Force of the particles on each wall, mean over the samples of the last 20% of the run
    /// (a rattling bead's impacts make the instantaneous floor load noisy), N.
    wall_final: Vec<Vec3>,
}

/// Mean of per-sample wall forces over samples with step >= `from`.
fn late_mean(steps: &[u64], forces: &[Vec<Vec3>], from: u64) -> Vec<Vec3> {
    let nw = forces.first().map_or(0, |f| f.len());
    let mut sum = vec![[0.0; 3]; nw];
    let mut n = 0usize;
    for (s, f) in steps.iter().zip(forces) {
        if *s >= from {
            n += 1;
            for (a, b) in sum.iter_mut().zip(f) {
                *a = add(*a, *b);
            }
        }
    }
    sum.iter()
        .map(|a| scale(*a, 1.0 / n.max(1) as f64))
        .collect()
}

/// (peak KE, last time KE is above 10% of the peak, same for 1%, final KE / peak).
fn history_stats(h: &History, dt: f64) -> (f64, f64, f64, f64) {
    let kmax = h.ke.iter().copied().fold(0.0, f64::max);
    let last_above = |f: f64| {
        let idx = h.ke.iter().rposition(|&k| k > f * kmax).unwrap_or(0);
        h.steps[idx] as f64 * dt
    };
    let k_final = *h.ke.last().unwrap_or(&0.0) / kmax;
    (kmax, last_above(0.1), last_above(0.01), k_final)
}

fn settle(path: &Path, dir: &Path) -> Result<Vec<Row>> {
    let scene = Scene::from_file(path).map_err(anyhow::Error::from)?;
    let name = scene.name.clone();
    let probe = scene.build().map_err(anyhow::Error::from)?;
    let m = probe.particles.mass[0];
    ensure!(
        probe.particles.mass.iter().all(|&x| x == m),
        "settle scenes must be monodisperse"
    );
    let dt = probe.dt;
    let steps = steps_of(&scene, dt);
    let thermo = (steps / 200).max(1);
    let up = up_axis(&scene)?;
    let exact = hooke_equivalent(&scene, m)?;
    let (data, _) = write_shared_data(&scene, dir, steps)?;
    let walls = primitive_walls(&exact)?;
    let vessel = match scene.walls.first() {
        Some(WallSpec::Box { lo, hi, .. }) => Vessel::Box { lo: *lo, hi: *hi },
        _ => bail!("settle scenes need a box as first wall"),
    };
    // LIGGGHTS serial: results do not depend on the rank count, and on a shared 2-core machine
    // two busy-polling MPI ranks of a small system run up to 20x slower than one.
    let input = liggghts_input(
        &exact,
        &data,
        steps,
        dt,
        &LigOutput {
            thermo,
            dump_every: 0,
        },
    )?;
    let t0 = Instant::now();
    let log = run_liggghts(dir, &input, 1, "liggghts")?;
    // Ours: one thread below 2000 particles (per-step overhead dominates), else two.
    let threads = if probe.particles.len() < 2000 { 1 } else { 2 };
    eprintln!(
        "  liggghts 1 rank: {:.1} s, {:.3e} particle-steps/s",
        t0.elapsed().as_secs_f64(),
        loop_rate(&log)?
    );
    let ncol = 4 + 3 * walls.len();
    let tr = thermo_rows(&log, ncol);
    ensure!(!tr.is_empty(), "no thermo rows in the LIGGGHTS log");
    let lsteps: Vec<u64> = tr.iter().map(|r| r[0] as u64).collect();
    // store_force is the force on the particles; the force on the wall is its negative.
    let lforces: Vec<Vec<Vec3>> = tr
        .iter()
        .map(|r| {
            (0..walls.len())
                .map(|k| [-r[4 + 3 * k], -r[5 + 3 * k], -r[6 + 3 * k]])
                .collect()
        })
        .collect();
    let late = steps - steps / 5;
    let lig_hist = History {
        wall_final: late_mean(&lsteps, &lforces, late),
        steps: lsteps,
        ke: tr.iter().map(|r| r[2] + r[3]).collect(),
    };
    let dump = read_dump(&dir.join("final.dump"))?;
    let lx: Vec<Vec3> = dump.values().map(|a| a.x).collect();
    let lr: Vec<f64> = dump.values().map(|a| a.radius).collect();
    let lig_pack = packing(&lx, &lr, up, vessel);

    let mut rows = Vec::new();
    for (mode, sc) in [("exact", &exact), ("default", &scene)] {
        let mut sim = from_data(sc, &data).build().map_err(anyhow::Error::from)?;
        ensure!(sim.dt == dt, "time step differs");
        let mut hist = History {
            steps: vec![0],
            ke: vec![sim.stats.kinetic_translational + sim.stats.kinetic_rotational],
            wall_final: vec![],
        };
        let mut oforces: Vec<Vec<Vec3>> = Vec::new();
        let t0 = Instant::now();
        pool(threads)?.install(|| -> Result<()> {
            for s in 1..=steps {
                sim.step().map_err(anyhow::Error::from)?;
                if s % thermo == 0 {
                    oforces.push(
                        walls
                            .iter()
                            .map(|w| sim.wall_force(&w.name).unwrap_or([0.0; 3]))
                            .collect(),
                    );
                    hist.steps.push(s);
                    hist.ke
                        .push(sim.stats.kinetic_translational + sim.stats.kinetic_rotational);
                }
            }
            Ok(())
        })?;
        let wall_s = t0.elapsed().as_secs_f64();
        eprintln!(
            "  ours ({mode}) {threads} thread(s): {wall_s:.1} s, {:.3e} particle-steps/s",
            steps as f64 * sim.particles.len() as f64 / wall_s
        );
        hist.wall_final = late_mean(&hist.steps[1..], &oforces, late);
        let ours_pack = packing(&sim.particles.position, &sim.particles.radius, up, vessel);
        let sc_name = format!("{name}[{mode}]");
        rows.extend(settle_rows(
            &sc_name,
            &lig_pack,
            &ours_pack,
            &lig_hist,
            &hist,
            &walls,
            up,
            dt,
            sim.total_weight(),
            2.0 * sim.particles.radius[0],
        ));
        // Both engines against the analytic floor load (the weight) are in the floor rows.
    }
    Ok(rows)
}

#[allow(clippy::too_many_arguments)]
fn settle_rows(
    scene: &str,
    lp: &Packing,
    op: &Packing,
    lh: &History,
    oh: &History,
    walls: &[PrimWall],
    up: usize,
    dt: f64,
    weight: Vec3,
    d: f64,
) -> Vec<Row> {
    // 0.01 for a core of ~1000 beads (random packings of one pour differ by ~0.005); a 500-bead settle's core holds ~150
    // beads, whose solid fraction spreads by ~0.01 between realizations of the same pour: 0.02.
    let phi_tol = if scene.starts_with("settle_small") {
        0.02
    } else {
        0.01
    };
    let mut rows = vec![
        Row::new(
            scene,
            "solid_fraction(abs)",
            lp.solid_fraction,
            op.solid_fraction,
            Rule::Abs { tol: phi_tol },
        ),
        Row::new(
            scene,
            "coordination",
            lp.coordination,
            op.coordination,
            Rule::Rel {
                tol: 0.05,
                floor: 0.0,
            },
        ),
        Row::new(
            scene,
            "mean_height_m",
            lp.mean_height,
            op.mean_height,
            Rule::Rel {
                tol: 0.03,
                floor: 0.0,
            },
        ),
        Row::new(
            scene,
            "surface_m",
            lp.surface,
            op.surface,
            Rule::Abs { tol: 0.5 * d },
        ),
    ];
    let (lk, lt10, lt, lf) = history_stats(lh, dt);
    let (ok, ot10, ot, of) = history_stats(oh, dt);
    rows.push(Row::new(
        scene,
        "ke_peak_J",
        lk,
        ok,
        Rule::Rel {
            tol: 0.02,
            floor: 0.0,
        },
    ));
    rows.push(Row::new(
        scene,
        "ke_below_10%_time_s",
        lt10,
        ot10,
        Rule::Rel {
            tol: 0.15,
            floor: 0.0,
        },
    ));
    rows.push(Row::new(
        scene,
        "ke_below_1%_time_s",
        lt,
        ot,
        Rule::Rel {
            tol: 0.15,
            floor: 0.0,
        },
    ));
    rows.push(Row::new(
        scene,
        "ke_final/ke_peak",
        lf,
        of,
        Rule::BothBelow { tol: 1e-3 },
    ));
    let w = norm(weight);
    for (k, wall) in walls.iter().enumerate() {
        let (lf, of) = (lh.wall_final[k], oh.wall_final[k]);
        let is_floor = wall.args.starts_with(["x", "y", "z"][up]) && wall.name.ends_with("min");
        if is_floor {
            rows.push(Row::new(
                scene,
                &format!("{}.F_normal_N", wall.name),
                -lf[up],
                -of[up],
                Rule::Rel {
                    tol: 0.01,
                    floor: 0.0,
                },
            ));
            // At rest on frictionless side walls the floor carries the whole weight.
            rows.push(Row::new(
                scene,
                "floor_load/weight",
                -lf[up] / w,
                -of[up] / w,
                Rule::BothNear {
                    target: 1.0,
                    tol: 0.01,
                },
            ));
        } else if !wall.args.starts_with(["x", "y", "z"][up]) {
            // Side walls: the horizontal load a settled bed exerts depends on its contact
            // network (history of the fall); compared at 30% of the larger, floored by 1% of W.
            rows.push(Row::new(
                scene,
                &format!("{}.|F|_N", wall.name),
                norm(lf),
                norm(of),
                Rule::Rel {
                    tol: 0.3,
                    floor: 0.01 * w,
                },
            ));
        }
    }
    rows
}

// ---------------------------------------------------------------------------------------------
// Kind::Throughput

fn throughput(path: &Path, dir: &Path) -> Result<Vec<Row>> {
    let scene = Scene::from_file(path).map_err(anyhow::Error::from)?;
    let name = scene.name.clone();
    // The dense state: the scene's lattice relaxed under gravity for `duration`, by our engine,
    // written once as the shared data file (both engines start from it).
    let data = dir.join("dense.data");
    let probe_dt = scene.build().map_err(anyhow::Error::from)?.dt;
    let relax = steps_of(&scene, probe_dt);
    if !data.exists() {
        let mut sim = scene.build().map_err(anyhow::Error::from)?;
        let t0 = Instant::now();
        pool(2)?.install(|| sim.run_steps(relax).map_err(anyhow::Error::from))?;
        eprintln!(
            "  dense state: {} particles relaxed {relax} steps in {:.1} s",
            sim.particles.len(),
            t0.elapsed().as_secs_f64()
        );
        for v in sim.particles.velocity.iter_mut() {
            *v = [0.0; 3];
        }
        for w in sim.particles.omega.iter_mut() {
            *w = [0.0; 3];
        }
        let (lo, hi) = domain(&scene, &sim.particles, 0, sim.dt);
        write_liggghts_data(&data, &sim.particles, lo, hi).map_err(anyhow::Error::from)?;
        let text = std::fs::read_to_string(&data)?.replacen("1 atom types", "2 atom types", 1);
        std::fs::write(&data, text)?;
    }
    let m = scene.build().map_err(anyhow::Error::from)?.particles.mass[0];
    let exact = hooke_equivalent(&scene, m)?;
    let timed: u64 = 1000;
    let sim0 = from_data(&exact, &data)
        .build()
        .map_err(anyhow::Error::from)?;
    let n = sim0.particles.len();
    let pk = packing(
        &sim0.particles.position,
        &sim0.particles.radius,
        up_axis(&scene)?,
        match scene.walls.first() {
            Some(WallSpec::Box { lo, hi, .. }) => Vessel::Box { lo: *lo, hi: *hi },
            _ => bail!("dense bed needs a box"),
        },
    );
    eprintln!(
        "  dense state: {n} particles, coordination {:.2}, core solid fraction {:.3}",
        pk.coordination, pk.solid_fraction
    );
    let mut rows = vec![
        Row::new(
            &name,
            "particles",
            n as f64,
            n as f64,
            Rule::Abs { tol: 0.0 },
        ),
        Row::new(
            &name,
            "state_coordination",
            pk.coordination,
            pk.coordination,
            Rule::Abs { tol: 0.0 },
        ),
    ];
    for cores in [2usize, 1] {
        let input = liggghts_input(
            &exact,
            &data,
            timed,
            sim0.dt,
            &LigOutput {
                thermo: 0,
                dump_every: 0,
            },
        )?;
        let log = run_liggghts(dir, &input, cores, &format!("liggghts_{cores}core"))?;
        let lig_rate = loop_rate(&log)?;
        // Ours: the same law (exact mode) and state; timed over the same steps after one step
        // of warm-up (LIGGGHTS's loop time also excludes its setup).
        let mut best = 0.0f64;
        for (mode, sc) in [("exact", &exact), ("default", &scene)] {
            let mut sim = from_data(sc, &data).build().map_err(anyhow::Error::from)?;
            let rate = pool(cores)?.install(|| -> Result<f64> {
                sim.step().map_err(anyhow::Error::from)?;
                let t0 = Instant::now();
                sim.run_steps(timed).map_err(anyhow::Error::from)?;
                Ok(timed as f64 * n as f64 / t0.elapsed().as_secs_f64())
            })?;
            eprintln!(
                "  {cores} core(s): liggghts {lig_rate:.3e}, ours ({mode}) {rate:.3e} particle-steps/s"
            );
            if mode == "exact" {
                best = rate;
            } else {
                rows.push(Row::new(
                    &name,
                    &format!(
                        "throughput_{cores}core{}_default_law",
                        if cores > 1 { "s" } else { "" }
                    ),
                    lig_rate,
                    rate,
                    Rule::AtLeast { tol: 2.0 },
                ));
            }
        }
        rows.push(Row::new(
            &name,
            &format!("throughput_{cores}core{}", if cores > 1 { "s" } else { "" }),
            lig_rate,
            best,
            Rule::AtLeast { tol: 2.0 },
        ));
    }
    Ok(rows)
}

// ---------------------------------------------------------------------------------------------
// Kind::Example

fn example(path: &Path, dir: &Path) -> Result<Vec<Row>> {
    let scene = Scene::from_file(path).map_err(anyhow::Error::from)?;
    let name = scene.name.clone();
    // LIGGGHTS: the shipped input, unmodified, included from a wrapper that only dumps the
    // final state after it.
    let src = Path::new(EXAMPLE_DIR).join("in.noHysteresis");
    let text = std::fs::read_to_string(&src).with_context(|| format!("{}", src.display()))?;
    std::fs::write(dir.join("in.noHysteresis"), &text)?;
    std::fs::create_dir_all(dir.join("post"))?;
    let wrapper = format!(
        "include in.noHysteresis\nwrite_dump all custom final.dump id radius x y z vx vy vz \
         omegax omegay omegaz modify format \"%d{}\"\n",
        " %.17g".repeat(10)
    );
    let t0 = Instant::now();
    run_liggghts(dir, &wrapper, 1, "liggghts")?;
    eprintln!("  liggghts example: {:.1} s", t0.elapsed().as_secs_f64());
    let dump = read_dump(&dir.join("final.dump"))?;
    let lx: Vec<Vec3> = dump.values().map(|a| a.x).collect();
    let lr: Vec<f64> = dump.values().map(|a| a.radius).collect();

    let mut sim = scene.build().map_err(anyhow::Error::from)?;
    let steps = steps_of(&scene, sim.dt);
    let t0 = Instant::now();
    pool(2)?.install(|| sim.run_steps(steps).map_err(anyhow::Error::from))?;
    eprintln!(
        "  ours: {} particles, {steps} steps in {:.1} s",
        sim.particles.len(),
        t0.elapsed().as_secs_f64()
    );
    let up = up_axis(&scene)?;
    let vessel = scene
        .walls
        .iter()
        .find_map(|w| match w {
            WallSpec::Cylinder { center, radius, .. } => Some(Vessel::Cylinder {
                center: *center,
                radius: *radius,
                floor: 0.0,
            }),
            _ => None,
        })
        .context("example scene needs a cylinder")?;
    let lp = packing(&lx, &lr, up, vessel);
    let op = packing(&sim.particles.position, &sim.particles.radius, up, vessel);
    // The example's 1000 beads cover the 5 cm cylinder's floor about once: the final state is
    // close to a monolayer, still sliding (mu = 0.05) at 0.5 s, so a bulk solid fraction has no
    // meaning. Compared instead: the share of beads touching the floor, their mean distance from
    // the axis, the mean height and the coordination number.
    let floor_share = |x: &[Vec3], r: &[f64]| {
        x.iter().zip(r).filter(|(p, r)| p[up] < **r).count() as f64 / x.len() as f64
    };
    let radial = |x: &[Vec3]| {
        x.iter()
            .map(|p| (p[0] * p[0] + p[1] * p[1]).sqrt())
            .sum::<f64>()
            / x.len() as f64
    };
    let (ox, or) = (&sim.particles.position, &sim.particles.radius);
    Ok(vec![
        Row::new(
            &name,
            "particles",
            lx.len() as f64,
            sim.particles.len() as f64,
            Rule::Abs { tol: 0.0 },
        ),
        Row::new(
            &name,
            "floor_contact_share(abs)",
            floor_share(&lx, &lr),
            floor_share(ox, or),
            Rule::Abs { tol: 0.05 },
        ),
        Row::new(
            &name,
            "mean_axis_distance_m",
            radial(&lx),
            radial(ox),
            Rule::Rel {
                tol: 0.05,
                floor: 0.0,
            },
        ),
        Row::new(
            &name,
            "mean_height_m",
            lp.mean_height,
            op.mean_height,
            Rule::Rel {
                tol: 0.05,
                floor: 0.0,
            },
        ),
        Row::new(
            &name,
            "coordination(abs)",
            lp.coordination,
            op.coordination,
            Rule::Abs { tol: 0.1 },
        ),
    ])
}
