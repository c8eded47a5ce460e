//! `jetbed`: the command-line program of the CFD-DEM system (run scenes, benchmarks, reports).

mod bed;
mod bench;
mod calibrate;
mod couple;
mod export;
mod ladder;
mod progress;
mod report;
mod scene_cli;
mod triad;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "jetbed",
    version,
    about = "CFD-DEM co-simulation of dense gas-particle flows"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene (DEM alone when the scene has no gas), or resume a checkpoint.
    Run {
        /// Scene file (TOML).
        scene: Option<PathBuf>,
        /// Resume from this checkpoint instead (bitwise identical to an uninterrupted run).
        /// With --couple: a DEM checkpoint of this scene from a coupled run
        /// (dem/checkpoints/step_K.bin); the fluid side must restart from the same step K.
        #[arg(long)]
        resume: Option<PathBuf>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Output folder (default: target/runs/<scene name>).
        #[arg(long)]
        output: Option<PathBuf>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Run as the DEM side of coupled run NAME (the scene's [fluid] and [coupling] sections
        /// are used; `jetbed couple` starts both sides).
        #[arg(long, value_name = "NAME")]
        couple: Option<String>,
        /// With --couple and a scene with a `[start] stage`: the stage run's final DEM
        /// checkpoint (its dem/checkpoint.bin), whose beads a fresh run starts from.
        #[arg(long, value_name = "CHECKPOINT", requires = "couple")]
        start_from: Option<PathBuf>,
    },
    /// Run a coupled scene: the DEM side and a fluid side joined by the coupling channels, one
    /// progress display, resume of an interrupted run, the report and its figure.
    Couple(couple::CoupleArgs),
    /// Calibrate a drag law's tuning parameter to the measured U_mf: one coupled velocity-ramp
    /// run per value (resumable, reused), U_mf per run, a least-squares line, the calibrated
    /// value beside the paper's, its scene part and figure (target/runs/NAME_cal_LAW/).
    Calibrate(calibrate::CalibrateArgs),
    /// The study's runs: `jetbed study ladder SCENE --vary KEY=v1,v2,...` runs each variant
    /// (resumable, reused) and writes its errors against the reference beside its cost
    /// (ladder.csv, ladder.png).
    Study {
        /// Which study command.
        #[command(subcommand)]
        what: ladder::StudyCommand,
    },
    /// The scene's beads as a settled packed bed in its walls (made once, cached under
    /// target/beds/<key>.bin; docs/packing.md).
    Bed {
        /// Scene file (TOML): its one insert block gives the beads and count, its walls the
        /// container (with a floor), its [contact] the law of the final relaxation.
        scene: PathBuf,
        /// Also write the bed (checkpoint format; `jetbed run --resume` reads it) here.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Make it again even if cached.
        #[arg(long)]
        force: bool,
        /// Seed of the settled periodic block.
        #[arg(long, default_value_t = bed::DEFAULT_SEED)]
        seed: u64,
        /// Period of the settled block, bead diameters (>= 3).
        #[arg(long, default_value_t = bed::DEFAULT_BLOCK)]
        block: f64,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// No progress display.
        #[arg(long)]
        quiet: bool,
        /// Minutes between checkpoints of a running generation (default 10; Ctrl-C writes
        /// one too, and the same command goes on from it).
        #[arg(long)]
        checkpoint_minutes: Option<f64>,
    },
    /// Benchmarks (print named figures; not tests).
    Bench {
        #[command(subcommand)]
        what: bench::BenchCommand,
    },
    /// Reports from records: statistics, tables and figures (not simulations).
    Report {
        #[command(subcommand)]
        what: report::ReportCommand,
    },
    /// A run's binary records in portable formats.
    Export {
        #[command(subcommand)]
        what: export::ExportCommand,
    },
    /// Scene files: check one, or write its resolved case for the OpenFOAM case generator.
    Scene {
        #[command(subcommand)]
        what: scene_cli::SceneCommand,
    },
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    match dispatch(cli) {
        Ok(()) => Ok(()),
        // a launcher's exit code (a chunk's wall limit, an interruption) reaches the shell
        // through the commands that start coupled runs (study ladder, calibrate)
        Err(e) => match e.downcast_ref::<couple::Exit>() {
            Some(couple::Exit(code, _)) => {
                eprintln!("Error: {e:#}");
                std::process::exit(*code)
            }
            None => Err(e),
        },
    }
}

/// Runs the chosen command.
fn dispatch(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run {
            scene,
            resume,
            threads,
            output,
            quiet,
            couple,
            start_from,
        } => {
            let pool = thread_pool(threads)?;
            if let Some(run) = couple {
                let scene = scene.context("--couple needs a scene file")?;
                let out =
                    output.unwrap_or_else(|| PathBuf::from("target/runs").join(&run).join("dem"));
                let stop = progress::ctrl_c_flag();
                let opts = coupled_dem::RunOptions {
                    scene: &scene,
                    out: &out,
                    resume: resume.as_deref(),
                    start_from: start_from.as_deref(),
                    stop: &stop,
                };
                let bar = (!quiet).then(progress::Spinner::new);
                let mut show = |p: &coupled_dem::Progress| {
                    if let Some(b) = &bar {
                        b.say(&format!(
                            "DEM side: fluid step {}, t = {:.5} s, {} DEM substeps",
                            p.step, p.t, p.substeps
                        ));
                    }
                };
                let s = pool.install(|| {
                    coupled_dem::run(&opts, coupled_dem::connect_shared_memory(&run), &mut show)
                })?;
                drop(bar);
                println!(
                    "DEM side done: fluid steps {}..{} ({} steps), {} DEM steps in {:.2} s; exchange fraction {:.3}",
                    s.first_step,
                    s.fluid_steps,
                    s.fluid_steps - s.first_step,
                    s.dem_steps,
                    s.wall_s,
                    s.exchange_fraction
                );
                println!(
                    "DEM side figures: particles {}, frozen {}, particle_steps_per_s {:.4e} (DEM substeps only), peak_rss_bytes_per_particle {:.0}",
                    s.particles,
                    s.frozen,
                    s.particles as f64 * s.dem_steps as f64 / s.dem_s.max(1e-12),
                    coupled_dem::memory::peak_rss_bytes() as f64 / s.particles.max(1) as f64
                );
                println!("outputs: {}", s.output_dir.display());
                return Ok(());
            }
            let mut resolved = None;
            if let Some(path) = scene.as_deref() {
                let sc = scene::Scene::from_file(path)?;
                anyhow::ensure!(
                    sc.fluid.is_none(),
                    "{} has gas ([fluid]): start both sides with `jetbed couple {}` (or scripts/run_coupled.sh)",
                    path.display(),
                    path.display()
                );
                if let (Some(f), Some(d)) = (&sc.fidelity, &sc.dem) {
                    for w in &f.warnings {
                        eprintln!("warning: {w}");
                    }
                    // the engine runs the parcels; its checkpoints record their DEM-only text
                    let text = toml::to_string(d).context("writing the resolved scene")?;
                    resolved = Some((d.clone(), text));
                }
            }
            let opts = dem::run::RunOptions {
                progress: (!quiet).then(|| {
                    std::sync::Arc::new(progress::StepBar::new())
                        as std::sync::Arc<dyn dem::run::Progress>
                }),
                stop: Some(progress::ctrl_c_flag()),
                max_steps: None,
                output_dir: output,
            };
            let summary = pool
                .install(|| match &resolved {
                    Some((d, text)) if resume.is_none() => dem::run::run_scene(d, text, &opts),
                    _ => dem::run::run(scene.as_deref(), resume.as_deref(), &opts),
                })
                .map_err(anyhow::Error::from)
                .context("run failed")?;
            let s = &summary.sim;
            println!(
                "{:?} at step {} (t = {:.6e} s): {} particles, {} steps in {:.2} s ({:.3e} particle-steps/s)",
                summary.end,
                s.step,
                s.time,
                s.particles.len(),
                summary.steps,
                summary.wall_s,
                summary.steps as f64 * s.particles.len() as f64 / summary.wall_s.max(1e-9)
            );
            println!("outputs: {}", summary.output_dir.display());
            println!("checkpoint: {}", summary.checkpoint.display());
            Ok(())
        }
        Command::Couple(a) => couple::main(&a),
        Command::Calibrate(a) => calibrate::run(&a),
        Command::Study { what } => ladder::run(what),
        Command::Bed {
            scene,
            out,
            force,
            seed,
            block,
            threads,
            quiet,
            checkpoint_minutes,
        } => {
            let args = bed::BedArgs {
                scene,
                out,
                force,
                seed,
                block,
                quiet,
                checkpoint_minutes,
            };
            thread_pool(threads)?.install(|| bed::run(&args))
        }
        Command::Bench { what } => bench::run(what),
        Command::Report { what } => report::run(what),
        Command::Export { what } => export::run(what),
        Command::Scene { what } => scene_cli::run(&what),
    }
}

/// A rayon pool with `threads` workers (all cores when `None`).
pub fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        anyhow::ensure!(t >= 1, "--threads must be >= 1, got {t}");
        b = b.num_threads(t);
    }
    Ok(b.build()?)
}
