//! The two processes of a coupled run: the command line of each side, and the OpenFOAM side's
//! preparation (set-up, case, mesh) before either starts.

use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};
use std::process::Command;

use super::resume::ResumePoint;
use super::{CoupleArgs, FluidSide};

/// What the launcher starts: one command per side.
pub struct SideCommands {
    /// The DEM side (`jetbed run SCENE --couple NAME`).
    pub dem: Command,
    /// The fluid side (fluid_native, or the OpenFOAM case's Allrun).
    pub fluid: Command,
}

/// A program beside this one (target/release/NAME), or an error saying how to build it.
fn sibling(name: &str, build: &str) -> Result<PathBuf> {
    let me = std::env::current_exe().context("locating the jetbed executable")?;
    let p = me.with_file_name(name);
    if !p.is_file() {
        bail!(
            "{} not found beside {}: build it with `{build}` (scripts/run_coupled.sh builds both)",
            p.display(),
            me.display()
        );
    }
    Ok(p)
}

/// Runs a preparation step with its output in `log`; on failure shows the log's tail.
fn prepare(what: &str, cmd: &mut Command, log: &Path) -> Result<()> {
    let file = std::fs::File::create(log).with_context(|| format!("creating {}", log.display()))?;
    let status = cmd
        .stdout(file.try_clone()?)
        .stderr(file)
        .status()
        .with_context(|| format!("starting {what}"))?;
    if !status.success() {
        let text = std::fs::read_to_string(log).unwrap_or_default();
        let tail: Vec<&str> = text.lines().rev().take(20).collect();
        for l in tail.iter().rev() {
            eprintln!("{l}");
        }
        bail!("{what} failed ({status}; log {})", log.display());
    }
    Ok(())
}

/// The commands of both sides of run `name` in `run_dir`, resuming at `resume` when given; a
/// fresh run of a scene with a start-up stage starts the DEM side from `start_from`.
/// For OpenFOAM a fresh run first runs the set-up, writes the case and meshes it (before the
/// DEM side starts, so that meshing does not count against the handshake's timeout).
pub fn commands(
    a: &CoupleArgs,
    name: &str,
    run_dir: &Path,
    resume: Option<&ResumePoint>,
    start_from: Option<&Path>,
) -> Result<SideCommands> {
    let fluid = match a.fluid {
        FluidSide::Native => {
            let mut c = Command::new(sibling(
                "fluid_native",
                "cargo build --release -p fluid --bin fluid_native",
            )?);
            c.arg(&a.scene)
                .arg("--out")
                .arg(run_dir.join("fluid"))
                .args(["--run", name]);
            if let Some(r) = resume {
                c.arg("--resume").arg(&r.fluid_ref);
            }
            if let Some(k) = a.steps {
                c.arg("--steps").arg(k.to_string());
            }
            c
        }
        FluidSide::Openfoam => openfoam(a, name, run_dir, resume)?,
    };
    let mut dem = Command::new(std::env::current_exe()?);
    dem.arg("run")
        .arg(&a.scene)
        .args(["--couple", name, "--quiet", "--output"])
        .arg(run_dir.join("dem"));
    if let Some(t) = a.threads {
        dem.arg("--threads").arg(t.to_string());
    }
    if let Some(r) = resume {
        dem.arg("--resume")
            .arg(run_dir.join(format!("dem/checkpoints/step_{:09}.bin", r.step)));
    } else if let Some(cp) = start_from {
        dem.arg("--start-from").arg(cp);
    }
    Ok(SideCommands { dem, fluid })
}

/// The OpenFOAM side: set-up (idempotent: libcoupling_c and jetbedFoam), then for a fresh run
/// the case from the scene's `[fluid]` with `exchange coupled` and its mesh; Allrun runs the
/// solver (decomposePar and mpirun for --np > 1), forwards TERM to it and converts the
/// monitors to fluid/monitors/*.csv.
fn openfoam(
    a: &CoupleArgs,
    name: &str,
    run_dir: &Path,
    resume: Option<&ResumePoint>,
) -> Result<Command> {
    let scripts = Path::new("scripts");
    if !scripts.join("setup_openfoam.sh").is_file() {
        bail!("--fluid openfoam runs from the repository root (scripts/setup_openfoam.sh not found in the current folder)");
    }
    prepare(
        "scripts/setup_openfoam.sh",
        &mut Command::new(scripts.join("setup_openfoam.sh")),
        &run_dir.join("setup_openfoam.log"),
    )?;
    let case = run_dir.join("fluid");
    let mut allrun = Command::new(case.join("Allrun"));
    if let Some(r) = resume {
        // The case, mesh and decomposition of the interrupted run; start at step K's time.
        allrun.arg("--resume").arg(&r.fluid_ref);
        return Ok(allrun);
    }
    let mut generate = Command::new("python3");
    generate
        // The generator reads the case this program resolves (`jetbed scene resolve`).
        .env("JETBED", std::env::current_exe()?)
        .arg("openfoam_case/generate_case.py")
        .arg(&a.scene)
        .arg(&case)
        .args(["--np", &a.np.to_string(), "--coupled", name])
        .args(["--max-steps", &a.steps.unwrap_or(0).to_string()]);
    prepare(
        "openfoam_case/generate_case.py",
        &mut generate,
        &run_dir.join("case.log"),
    )?;
    let mut mesh = Command::new(scripts.join("openfoam_mesh.sh"));
    mesh.arg(&case).arg(a.np.to_string());
    prepare("meshing", &mut mesh, &run_dir.join("mesh.log"))?;
    Ok(allrun)
}
