//! An interrupted OpenFOAM run moved to another processor count or to other DEM ranks' boxes:
//! the fields of the resume time, decomposed for the processors that wrote them, are joined
//! (`reconstructPar -time T`), the processor folders removed, and the case's decomposition
//! (system/couplingGrid with the ranks' boxes, decomposeParDict, the Allrun) written for the
//! new command (`generate_case.py --redecompose`); the Allrun's resume then decomposes time T
//! anew (jetbedDecompose where the ranks pair with the processors, decomposePar). The mesh
//! and the other time folders' monitors stay as they are.

use super::sides::{generate_case, prepare};
use super::CoupleArgs;
use anyhow::{Context, Result};
use std::path::Path;
use std::process::Command;

/// Decomposes the case of run `name` in `run_dir`, written by `old_np` processors, for the
/// processors and ranks of `a`, resuming at OpenFOAM time folder `time`.
///
/// # Errors
/// A failed reconstructPar or case generation (its log named), an unreadable scene.
pub fn redecompose(
    a: &CoupleArgs,
    run_dir: &Path,
    name: &str,
    time: &str,
    old_np: u32,
) -> Result<()> {
    let case = run_dir.join("fluid");
    println!(
        "== moving the OpenFOAM case from {old_np} to {} processor(s) at time {time}",
        a.fluid_procs()
    );
    if old_np > 1 {
        prepare(
            "reconstructPar",
            Command::new("scripts/openfoam_run.sh")
                .args(["reconstructPar", "-time", time, "-case"])
                .arg(&case),
            &run_dir.join("move_reconstruct.log"),
        )?;
    }
    for e in std::fs::read_dir(&case)
        .with_context(|| format!("reading {}", case.display()))?
        .flatten()
    {
        if e.file_name().to_string_lossy().starts_with("processor") {
            std::fs::remove_dir_all(e.path())
                .with_context(|| format!("removing {}", e.path().display()))?;
        }
    }
    let whole = scene::Scene::from_file(&a.scene)
        .with_context(|| format!("reading {}", a.scene.display()))?;
    let mut generate = generate_case(a, &whole, &case, name)?;
    generate.arg("--redecompose");
    prepare(
        "generate_case.py --redecompose",
        &mut generate,
        &run_dir.join("move_case.log"),
    )
}
