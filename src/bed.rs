//! `jetbed bed SCENE`: the scene's beads as a settled packed bed (dem::packing), made once and
//! cached under target/beds/, with the figures it is accepted by.

use crate::progress;
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Options of `jetbed bed`.
pub struct BedArgs {
    /// The scene whose beads, walls and law the bed is made for.
    pub scene: PathBuf,
    /// Also write the bed (checkpoint format) here.
    pub out: Option<PathBuf>,
    /// Make it again even if cached.
    pub force: bool,
    /// Seed of the settled block.
    pub seed: u64,
    /// Period of the settled block, in bead diameters.
    pub block: f64,
    /// No progress display.
    pub quiet: bool,
    /// Minutes between checkpoints of a running generation (None: the library's default).
    pub checkpoint_minutes: Option<f64>,
}

/// Seed of the settled block when none is given.
pub const DEFAULT_SEED: u64 = 1;
/// Period of the settled block when none is given, bead diameters.
pub const DEFAULT_BLOCK: f64 = 10.0;

/// The settled bed of the scene at `path` (DEM-only or coupled), from the cache under
/// target/beds/ or made and cached now; the one way `jetbed bed` and `bench dem --bed` get it.
/// `force` makes it again; `progress` shows the relaxation's steps; `stages` names each stage
/// on stderr; `checkpoint_every` is the wall time between checkpoints. Ctrl-C stops it: the
/// generation's state is written next to the cache and the same call goes on from it
/// (dem::packing::resume).
pub fn settled(
    path: &Path,
    seed: u64,
    block: f64,
    force: bool,
    progress: Option<Arc<dyn dem::run::Progress>>,
    stages: bool,
    checkpoint_every: Option<std::time::Duration>,
) -> Result<dem::packing::Bed> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading scene {}", path.display()))?;
    // The scene crate reads DEM-only and coupled scenes ([fluid], [coupling]) alike.
    let full = scene::Scene::from_file(path)?;
    let spec = dem::packing::BedSpec::from_scene(full.dem()?, seed, block)?;
    let opts = dem::packing::BedOptions {
        force,
        progress,
        stage: stages
            .then(|| Arc::new(|s: &str| eprintln!("bed: {s}")) as dem::packing::StageCallback),
        stop: Some(progress::ctrl_c_flag()),
        checkpoint_every,
        ..Default::default()
    };
    match dem::packing::settled_bed(&spec, &text, &opts) {
        Ok(bed) => Ok(bed),
        Err(dem::DemError::Stopped) => {
            let saved = dem::packing::resume::header_path(
                Path::new(dem::packing::cache::DEFAULT_DIR),
                &spec.key(),
            );
            anyhow::bail!(
                "bed generation stopped on request; its state is kept in {} and the same \
                 command goes on from it",
                saved.display()
            )
        }
        Err(e) => Err(anyhow::Error::from(e).context("bed generation failed")),
    }
}

/// The wall time between checkpoints from `--checkpoint-minutes` (positive and finite).
pub fn checkpoint_every(minutes: Option<f64>) -> Result<Option<std::time::Duration>> {
    minutes
        .map(|m| {
            anyhow::ensure!(
                m.is_finite() && m > 0.0,
                "--checkpoint-minutes must be a positive number of minutes, got {m}"
            );
            Ok(std::time::Duration::from_secs_f64(60.0 * m))
        })
        .transpose()
}

/// Makes (or loads) the bed and prints its figures.
pub fn run(a: &BedArgs) -> Result<()> {
    let bar = (!a.quiet).then(|| Arc::new(progress::StepBar::new()));
    let t0 = std::time::Instant::now();
    let bed = settled(
        &a.scene,
        a.seed,
        a.block,
        a.force,
        bar.clone().map(|b| b as Arc<dyn dem::run::Progress>),
        !a.quiet,
        checkpoint_every(a.checkpoint_minutes)?,
    )?;
    let m = &bed.metrics;
    let t = &bed.timings;
    println!("key: {}", bed.key);
    if let Some(p) = &bed.path {
        println!(
            "state: {}{}",
            p.display(),
            if bed.from_cache { " (cached)" } else { "" }
        );
    }
    println!("beads: {}", m.count);
    println!("wall_s: {:.2}", t0.elapsed().as_secs_f64());
    if !bed.from_cache {
        println!(
            "block_beads: {}  block_s: {:.2}  tile_s: {:.2}  unload_s: {:.2}  relax_steps: {}  relax_s: {:.2}",
            t.block_beads, t.block_s, t.tile_s, t.unload_s, t.relax_steps, t.relax_s
        );
    }
    println!(
        "bulk_beads: {} (2 d from walls, floor and surface)",
        m.bulk_count
    );
    println!("bulk_coordination: {:.3}", m.bulk_coordination);
    println!("coordination: {:.3}", m.coordination);
    println!("max_pair_overlap_d: {:.3e}", m.max_pair_overlap);
    println!("max_wall_overlap_d: {:.3e}", m.max_wall_overlap);
    println!("floor_load_over_weight: {:.5}", m.floor_load_ratio);
    println!("surface_height_m: {:.5}", m.surface_height);
    println!("core_solid_fraction: {:.4}", m.core_solid_fraction);
    println!("bed_solid_fraction: {:.4}", m.bed_solid_fraction);
    println!("kinetic_per_bead_mgd: {:.3e}", m.kinetic_per_bead);
    if let (Some(out), Some(p)) = (&a.out, &bed.path) {
        copy(p, out)?;
        println!("written: {}", out.display());
    }
    Ok(())
}

fn copy(from: &Path, to: &Path) -> Result<()> {
    std::fs::copy(from, to)
        .with_context(|| format!("copying {} to {}", from.display(), to.display()))?;
    Ok(())
}
