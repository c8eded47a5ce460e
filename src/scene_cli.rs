//! `jetbed scene`: what the scene crate reads from a scene file, for the tools that are not
//! Rust (the OpenFOAM case generator reads the resolved case instead of the TOML).

use anyhow::{Context, Result};
use clap::Subcommand;
use std::path::PathBuf;

/// `jetbed scene ...`
#[derive(Subcommand, Debug)]
pub enum SceneCommand {
    /// Check a scene and write its gas as a resolved case (JSON: defaults filled in, jet layout,
    /// tap elevation, inlet table), the input of openfoam_case/generate_case.py.
    Resolve {
        /// Scene file (TOML).
        scene: PathBuf,
        /// Where to write the JSON (default: standard output).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Grid spacing, m, in place of the scene's (the domain is kept: the counts must come
        /// out whole).
        #[arg(long)]
        dx: Option<f64>,
        /// Jet model in place of fluid.jets.model.
        #[arg(long, value_enum)]
        jets: Option<scene::JetModel>,
        /// OpenFOAM's MPI ranks in place of fluid.n_procs.
        #[arg(long)]
        np: Option<u32>,
    },
    /// Check a scene: prints its parts (with `[fidelity]`, every block's real bead and parcel
    /// and the expected peak overlap), or the first error (naming the key, the value and the
    /// allowed range).
    Check {
        /// Scene file (TOML).
        scene: PathBuf,
    },
}

/// Runs `jetbed scene ...`.
///
/// # Errors
/// The scene's first error; an unwritable output.
pub fn run(c: &SceneCommand) -> Result<()> {
    match c {
        SceneCommand::Resolve {
            scene: path,
            out,
            dx,
            jets,
            np,
        } => {
            let s = scene::Scene::from_file(path)?;
            let o = scene::resolved::Overrides {
                dx: *dx,
                jets: *jets,
                n_procs: *np,
            };
            let r = scene::resolved::resolve(&s, &o)?;
            let mut text = serde_json::to_string_pretty(&r)?;
            text.push('\n');
            match out {
                Some(p) => {
                    std::fs::write(p, text).with_context(|| format!("writing {}", p.display()))?
                }
                None => print!("{text}"),
            }
            Ok(())
        }
        SceneCommand::Check { scene: path } => {
            let s = scene::Scene::from_file(path)?;
            println!(
                "{}: name {}, DEM {}, gas {}, coupling {}",
                path.display(),
                s.name.as_deref().unwrap_or("-"),
                s.dem.is_some(),
                s.fluid.is_some(),
                s.coupling.is_some()
            );
            if let Some(f) = &s.fidelity {
                // the real beads, the parcels that stand for them, the expected overlap
                println!("fidelity: {}", serde_json::to_string_pretty(f)?);
                for w in &f.warnings {
                    eprintln!("warning: {w}");
                }
            }
            Ok(())
        }
    }
}
