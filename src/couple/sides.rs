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
pub(super) fn prepare(what: &str, cmd: &mut Command, log: &Path) -> Result<()> {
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

/// The commands of both sides of run `name` of the scene `whole` (read from `a.scene`) in
/// `run_dir`, resuming at `resume` when given; a fresh run of a scene with a start-up stage
/// starts the DEM side from `start_from`.
/// For OpenFOAM a fresh run first runs the set-up, writes the case and meshes it (before the
/// DEM side starts, so that meshing does not count against the handshake's timeout).
pub fn commands(
    a: &CoupleArgs,
    whole: &scene::Scene,
    name: &str,
    run_dir: &Path,
    resume: Option<&ResumePoint>,
    start_from: Option<&Path>,
) -> Result<SideCommands> {
    // several machines: each side's hostfile in the run folder
    let hostfiles = match &a.launch.hostfile {
        Some(_) => Some(write_hostfiles(a, whole, run_dir)?),
        None => None,
    };
    let mut fluid = match a.launch.fluid {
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
            if a.launch.ranks > 1 {
                // every DEM rank exchanges its own box of cells (dem_mpi_coupled --paired)
                c.args(["--paired-ranks", &a.launch.ranks.to_string()]);
            }
            if let (true, Some(g)) = (a.launch.ranks > 1, a.launch.grid) {
                c.args(["--paired-grid", &shape_text(g)]);
            }
            c
        }
        FluidSide::Openfoam => openfoam(a, whole, name, run_dir, resume)?,
    };
    if let Some((_, f)) = &hostfiles {
        // the solver's mpirun in the case's Allrun (OpenMPI's parameters by environment)
        fluid
            .env("OMPI_MCA_orte_default_hostfile", f)
            .env("OMPI_MCA_rmaps_base_mapping_policy", "slot");
    }
    if a.launch.ranks > 1 {
        let hosts = hostfiles.as_ref().map(|(d, _)| d.as_path());
        let counts = coupled_dem::run::grid_spec(whole)?.counts;
        let dem = dem_ranks(a, counts, name, run_dir, resume, start_from, hosts)?;
        return Ok(SideCommands { dem, fluid });
    }
    let mut dem = Command::new(std::env::current_exe()?);
    dem.arg("run")
        .arg(&a.scene)
        .args(["--couple", name, "--quiet", "--output"])
        .arg(run_dir.join("dem"));
    if let Some(t) = a.launch.threads {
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

/// The DEM side on `a.launch.ranks` MPI ranks: `mpirun --oversubscribe -np R dem_mpi_coupled`
/// (`--paired` where each rank exchanges its own cells, [`CoupleArgs::paired`]; allowed as
/// root; RAYON_NUM_THREADS per rank from --threads, default the cores over R, at
/// least 1), resuming at `resume` from the ranks' set of step K (its marker
/// `dem/checkpoints/step_K.txt`) or starting a fresh run from the start-up stage's final state
/// `start_from` (written by one process; every rank reads it and takes its box). mpirun ends every rank when one dies, and exits itself: the
/// launcher watches it as the DEM side, and its log names the rank.
fn dem_ranks(
    a: &CoupleArgs,
    counts: [usize; 3],
    name: &str,
    run_dir: &Path,
    resume: Option<&ResumePoint>,
    start_from: Option<&Path>,
    hostfile: Option<&Path>,
) -> Result<Command> {
    let exe = sibling(
        "dem_mpi_coupled",
        "scripts/setup_mpi.sh && cargo build --release -p dem_mpi --bin dem_mpi_coupled",
    )?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = a
        .launch
        .threads
        .unwrap_or((cores / a.launch.ranks as usize).max(1));
    let mut c = Command::new("mpirun");
    c.args(["--oversubscribe", "-np", &a.launch.ranks.to_string()]);
    if let Some(f) = hostfile {
        // rank i on the i-th slot of the DEM side's hostfile
        c.arg("--hostfile").arg(f).args(["--map-by", "slot"]);
    }
    c.args(["-x", "RAYON_NUM_THREADS"])
        .env("RAYON_NUM_THREADS", threads.to_string())
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .arg(exe)
        .arg(&a.scene)
        .args(["--couple", name, "--output"])
        .arg(run_dir.join("dem"));
    if let Some(g) = a.launch.grid {
        c.args(["--grid", &shape_text(g)]);
    }
    if a.paired() {
        // each rank exchanges its own cells: with the native side (fluid_native
        // --paired-ranks) or with OpenFOAM processor r, or the processors' boxes; else
        // (--np 1) rank 0 exchanges the whole grid with the one OpenFOAM process
        c.arg("--paired");
        let (ranks, fluid) = owner_shapes(a, counts)?;
        if fluid != ranks {
            c.args(["--paired-boxes", &shape_text(fluid)]);
        }
    }
    if let Some(r) = resume {
        c.arg("--resume")
            .arg(run_dir.join(format!("dem/checkpoints/step_{:09}.txt", r.step)));
    } else if let Some(cp) = start_from {
        c.arg("--start-from").arg(cp);
    }
    Ok(c)
}

/// The OpenFOAM side: set-up (idempotent: libcoupling_c and jetbedFoam), then for a fresh run
/// the case from the scene's `[fluid]` with `exchange coupled` and its mesh; Allrun runs the
/// solver (decomposePar and mpirun for --np > 1), forwards TERM to it and converts the
/// monitors to fluid/monitors/*.csv.
fn openfoam(
    a: &CoupleArgs,
    whole: &scene::Scene,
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
        // The case, mesh and decomposition of the interrupted run; start at step K's time, run
        // to the scene's end (later than the case's when the run is extended).
        set_end_time(&case.join("system/controlDict"), whole.fluid()?.end_time)?;
        allrun.arg("--resume").arg(&r.fluid_ref);
        return Ok(allrun);
    }
    let mut generate = generate_case(a, whole, &case, name)?;
    generate.args(["--max-steps", &a.steps.unwrap_or(0).to_string()]);
    prepare(
        "openfoam_case/generate_case.py",
        &mut generate,
        &run_dir.join("case.log"),
    )?;
    let mut mesh = Command::new(scripts.join("openfoam_mesh.sh"));
    mesh.arg(&case).arg(a.fluid_procs().to_string());
    prepare("meshing", &mut mesh, &run_dir.join("mesh.log"))?;
    Ok(allrun)
}

/// `generate_case.py` on the scene of `a` (`whole`) for the case folder `case` of run `name`:
/// its processors, and the DEM ranks' boxes where they pair with them.
pub(super) fn generate_case(
    a: &CoupleArgs,
    whole: &scene::Scene,
    case: &Path,
    name: &str,
) -> Result<Command> {
    let mut generate = Command::new("python3");
    generate
        // The generator reads the case this program resolves (`jetbed scene resolve`).
        .env("JETBED", std::env::current_exe()?)
        .arg("openfoam_case/generate_case.py")
        .arg(&a.scene)
        .arg(case)
        .args(["--np", &a.fluid_procs().to_string(), "--coupled", name]);
    if a.paired() {
        generate.args(["--blocks", &paired_blocks(a, whole)?]);
    }
    Ok(generate)
}

/// The boxes of cells of the DEM ranks' owners (slabs along the cut axis, or `--grid`) and
/// of the fluid side's processors (the same with as many processors, else `--fluid-grid` or
/// N slabs along the cut axis) on a grid of `counts` cells.
pub(super) fn owner_shapes(a: &CoupleArgs, counts: [usize; 3]) -> Result<([usize; 3], [usize; 3])> {
    use coupling::window::owner_shape;
    let (r, n) = (a.launch.ranks as usize, a.paired_boxes() as usize);
    let ranks = owner_shape(counts, r, a.launch.grid)?;
    let fluid = match (a.fluid_grid, n == r) {
        (Some(g), _) => g,
        (None, true) => ranks,
        (None, false) => owner_shape(counts, n, None)?,
    };
    Ok((ranks, fluid))
}

/// Where each side's processes run with `--hostfile` (its hosts, the DEM ranks' hosts, the
/// OpenFOAM processors' hosts): the ranks fill the slots in order, every processor goes to
/// the host of the DEM rank that exchanges its cells (`coupling::window::grid_box_owners` of
/// the processors' boxes and the ranks'; `whole` is the scene of `a`).
pub(super) fn placement(
    a: &CoupleArgs,
    whole: &scene::Scene,
) -> Result<(Vec<super::hosts::HostSlots>, Vec<usize>, Vec<usize>)> {
    use coupling::window::grid_box_owners;
    let file = a
        .launch
        .hostfile
        .as_deref()
        .context("placement without --hostfile")?;
    let hosts = super::hosts::read_hostfile(file)?;
    let counts = coupled_dem::run::grid_spec(whole)?.counts;
    let (ranks_shape, fluid_shape) = owner_shapes(a, counts)?;
    let rank_host = super::hosts::place_ranks(&hosts, a.launch.ranks as usize)?;
    let owners = grid_box_owners(fluid_shape, ranks_shape);
    let fluid_host = super::hosts::place_processors(&rank_host, &owners)?;
    Ok((hosts, rank_host, fluid_host))
}

/// Writes the DEM side's and the fluid side's hostfiles of `--hostfile`'s placement into
/// `run_dir` (`hosts_dem.txt`, `hosts_fluid.txt`) and returns their paths.
fn write_hostfiles(
    a: &CoupleArgs,
    whole: &scene::Scene,
    run_dir: &Path,
) -> Result<(PathBuf, PathBuf)> {
    let (hosts, dem, fluid) = placement(a, whole)?;
    std::fs::create_dir_all(run_dir)?;
    let write = |file: &str, placed: &[usize]| -> Result<PathBuf> {
        let path = std::path::absolute(run_dir.join(file))?;
        std::fs::write(&path, super::hosts::hostfile_text(&hosts, placed))
            .with_context(|| format!("writing {}", path.display()))?;
        Ok(path)
    };
    Ok((
        write("hosts_dem.txt", &dem)?,
        write("hosts_fluid.txt", &fluid)?,
    ))
}

/// A grid of boxes as the `--grid` options take it (`PxxPyxPz`).
fn shape_text(g: [usize; 3]) -> String {
    format!("{}x{}x{}", g[0], g[1], g[2])
}

/// The boxes of coupling-grid cells of the DEM ranks that each exchange their own cells, as
/// `generate_case.py --blocks` takes them (`AXIS:L0,...,LP[;AXIS:...]`, the layer bounds of
/// each axis that is cut): the cut the DEM ranks make (`coupling::window::owner_cuts` of
/// `owner_shape`: slabs along `cut_axis`, or `--grid`), so that OpenFOAM processor r holds
/// the cells DEM rank r owns; with another processor count N than DEM ranks, N slabs along
/// `cut_axis` or `--fluid-grid` ([`owner_shapes`]; `whole` is the scene of `a`).
pub(super) fn paired_blocks(a: &CoupleArgs, whole: &scene::Scene) -> Result<String> {
    use coupling::window::owner_cuts;
    let counts = coupled_dem::run::grid_spec(whole)?.counts;
    // the processors' boxes: the DEM ranks' (slabs or --grid), or N slabs (or --fluid-grid)
    let shape = owner_shapes(a, counts)?.1;
    let mut axes = Vec::new();
    for (axis, cuts) in owner_cuts(counts, shape).iter().enumerate() {
        let name = ["x", "y", "z"][axis];
        if cuts.windows(2).any(|w| w[0] == w[1]) {
            bail!(
                "--ranks {} with --np {}: the grid has {} cell layers along {name}, fewer than the {} boxes along it; allowed: at most {} boxes along {name} (one per OpenFOAM processor)",
                a.launch.ranks,
                a.fluid_procs(),
                counts[axis],
                shape[axis],
                counts[axis]
            );
        }
        if shape[axis] > 1 {
            let layers: Vec<String> = cuts.iter().map(|c| c.to_string()).collect();
            axes.push(format!("{name}:{}", layers.join(",")));
        }
    }
    if axes.is_empty() {
        // one box (a single rank's whole grid): the grid along x
        axes.push(format!("x:0,{}", counts[0]));
    }
    Ok(axes.join(";"))
}

/// Sets the `endTime` entry of the generated `controlDict` at `path` to `end` (s).
fn set_end_time(path: &Path, end: f64) -> Result<()> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading {} to resume the case", path.display()))?;
    let mut found = false;
    let mut out = String::with_capacity(text.len() + 16);
    for line in text.lines() {
        if line.split_whitespace().next() == Some("endTime") {
            out.push_str(&format!("endTime         {end:e};"));
            found = true;
        } else {
            out.push_str(line);
        }
        out.push('\n');
    }
    if !found {
        bail!(
            "{} has no endTime entry: not a case of generate_case.py",
            path.display()
        );
    }
    if out != text {
        std::fs::write(path, out).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::set_end_time;

    #[test]
    fn an_extended_openfoam_case_runs_to_the_new_end() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("controlDict");
        let head = "FoamFile\n{\n    object      controlDict;\n}\nstopAt          endTime;\n";
        std::fs::write(
            &p,
            format!("{head}endTime         0.006;\ndeltaT          2e-4;\n"),
        )
        .unwrap();
        set_end_time(&p, 0.012).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        let entry = text.lines().find(|l| l.starts_with("endTime")).unwrap();
        let value: f64 = entry["endTime".len()..]
            .trim()
            .trim_end_matches(';')
            .parse()
            .unwrap();
        assert_eq!(value, 0.012);
        assert!(text.starts_with(head) && text.contains("deltaT          2e-4;"));
        std::fs::write(&p, head).unwrap();
        let e = set_end_time(&p, 1.0).unwrap_err().to_string();
        assert!(e.contains("no endTime entry"), "{e}");
    }
}
