//! Settled packed beds of equal beads at any size, in any walls, cached.
//!
//! Pipeline ([`settled_bed`]): a block periodic in x and z is settled under gravity on a floor
//! with a softened spring and a small friction ([`periodic`], in the [`settler`]). By the
//! default route ([`spec::Route::UnloadBed`]) copies of it are laid side by side over the
//! bed's region and clipped by the walls ([`tile`]), and the whole bed, in the scene's walls,
//! is brought to rest and unloaded to the real spring's overlaps by lowering gravity, still at
//! the small friction ([`unload`]). By the unloaded-block route ([`spec::Route::UnloadBlock`],
//! not yet usable: its beds flow in the real law) the block, cut to the bed's height, is
//! unloaded alone and periodic, tiled with its contacts, and only the beads next to the side
//! walls are settled again with the interior held ([`wall_layer`]). Either way the beads are
//! then relaxed as a run with the scene's own contact law, walls and time step until they are
//! at rest and the floor carries their weight ([`relax`]); the result is measured
//! ([`measure`]) and cached under `target/beds/<key>.bin` ([`cache`], key from [`spec`]).
//! docs/packing.md gives the method, its reasons and measured beds.

pub mod cache;
pub mod measure;
pub mod periodic;
pub mod relax;
pub mod resume;
pub mod settler;
pub mod spec;
pub mod tile;
pub mod unload;
pub mod wall_layer;

pub use measure::BedMetrics;
pub use relax::RelaxLimits;
pub use spec::{BedSpec, Route};

use crate::run::Progress;
use crate::sim::Simulation;
use crate::vec3;
use crate::Result;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Overlap of the softened spring at the bottom of the bed, in diameters.
const SOFT_OVERLAP: f64 = 0.005;

/// Estimated solid fraction of the bed when sizing the block (below the settled ~0.63, so the
/// block is tall enough).
const SIZING_FRACTION: f64 = 0.58;

/// Layers kept above the bed's height when the block is cut before its unload, in diameters:
/// the cut surface settles, and the copies are chosen again from the unloaded block.
const CUT_MARGIN: f64 = 0.5;

/// Overlap with the walls up to which a copy of the unloaded block is kept, in diameters (the
/// real spring's overlaps are ~1e-5 d; the wall layer starts from the soft centres, whose
/// bottom beads overlap the floor by ~0.005 d, and pushes every bead out of the walls).
const CLIP_OVERLAP: f64 = 1e-3;

/// Wall time between the checkpoints of a running generation when none is given
/// ([`BedOptions::checkpoint_every`]).
pub const DEFAULT_CHECKPOINT_EVERY: Duration = Duration::from_secs(600);

/// Receives the name of each stage as it starts.
pub type StageCallback = Arc<dyn Fn(&str) + Send + Sync>;

/// How [`settled_bed`] runs and reports.
#[derive(Clone, Default)]
pub struct BedOptions {
    /// Cache folder (default [`cache::DEFAULT_DIR`]); `None` with `no_cache` set: no cache.
    pub cache_dir: Option<PathBuf>,
    /// Neither read nor write the cache.
    pub no_cache: bool,
    /// Make the bed again even if it is cached (and overwrite the cache).
    pub force: bool,
    /// When the relaxation stops (default [`RelaxLimits::default`]).
    pub relax: Option<RelaxLimits>,
    /// Steps of each stage (step, stage's planned steps, simulated time of the relaxation).
    pub progress: Option<Arc<dyn Progress>>,
    /// Stage names as they start ("settle", "unload", "tile", "wall layer", "relax").
    pub stage: Option<StageCallback>,
    /// Raised by the caller to stop ([`crate::DemError::Stopped`]): with the cache, the
    /// generation's state is written next to it ([`resume`]) and the next call goes on from it.
    pub stop: Option<Arc<AtomicBool>>,
    /// Wall time between checkpoints of the unload and the relaxation (default
    /// [`DEFAULT_CHECKPOINT_EVERY`]; written with the cache only).
    pub checkpoint_every: Option<Duration>,
}

/// Wall seconds and work (beads times steps) of each part of a generation (summed over the
/// calls of a resumed one).
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct BedTimings {
    /// Settling the periodic block, s.
    pub block_s: f64,
    /// Tiling and clipping, s.
    pub tile_s: f64,
    /// Unloading to the real spring (at the settler's friction): the whole tiled bed after its
    /// settle (default route) or the cut block (unloaded-block route), s.
    pub unload_s: f64,
    /// Settling the side walls' layer (unloaded-block route), s.
    pub wall_layer_s: f64,
    /// Relaxation with the real law, s.
    pub relax_s: f64,
    /// Beads in the block.
    pub block_beads: usize,
    /// Beads unloaded.
    pub unload_beads: usize,
    /// Free and held beads of the wall layer's settle.
    pub wall_layer_beads: usize,
    /// Relaxation steps taken.
    pub relax_steps: u64,
    /// Beads times settler steps of the block's settle.
    pub block_bead_steps: u64,
    /// Beads times settler steps of the unload.
    pub unload_bead_steps: u64,
    /// Beads times settler steps of the wall layer's settle.
    pub wall_layer_bead_steps: u64,
    /// Beads times engine steps of the relaxation.
    pub relax_bead_steps: u64,
}

/// A generated (or loaded) bed.
pub struct Bed {
    /// The bed as a run state (the scene's law, walls, gravity and dt), at rest.
    pub sim: Simulation,
    /// Its figures.
    pub metrics: BedMetrics,
    /// The cache key.
    pub key: String,
    /// The cache file (none without cache).
    pub path: Option<PathBuf>,
    /// Whether it was loaded from the cache.
    pub from_cache: bool,
    /// Where the time went (zero when loaded).
    pub timings: BedTimings,
}

/// The settled bed of `spec`, from the cache when it holds one (see the module doc).
/// `scene_text` is stored with it.
///
/// # Errors
/// A bed that does not fit the walls and region, an unstable relaxation, I/O errors of the
/// cache, and [`crate::DemError::Stopped`].
pub fn settled_bed(spec: &BedSpec, scene_text: &str, opts: &BedOptions) -> Result<Bed> {
    let key = spec.key();
    let path = (!opts.no_cache).then(|| {
        let dir = opts
            .cache_dir
            .clone()
            .unwrap_or_else(|| PathBuf::from(cache::DEFAULT_DIR));
        cache::path_of(&dir, &key)
    });
    if let (Some(p), false) = (&path, opts.force) {
        if let Some(sim) = cache::load(p) {
            let metrics = measure::measure(&sim, spec);
            return Ok(Bed {
                sim,
                metrics,
                key,
                path: path.clone(),
                from_cache: true,
                timings: BedTimings::default(),
            });
        }
    }
    let dir = path.as_ref().and_then(|p| p.parent());
    let (sim, timings) = generate(spec, &key, scene_text, dir, opts)?;
    if let Some(p) = &path {
        cache::save(p, &sim, scene_text)?;
    }
    if let Some(dir) = dir {
        resume::remove(dir, &key);
    }
    let metrics = measure::measure(&sim, spec);
    Ok(Bed {
        sim,
        metrics,
        key,
        path,
        from_cache: false,
        timings,
    })
}

/// Where a generation writes its checkpoints: the cache folder, the key, the wall time between
/// them and the scene's text.
struct Checkpoints<'a> {
    dir: &'a std::path::Path,
    key: &'a str,
    every: Duration,
    scene_text: &'a str,
}

impl Checkpoints<'_> {
    /// Whether a checkpoint is due: always when stopping, else once `every` has passed since
    /// `last` (which is then reset).
    fn due(&self, last: &mut Instant, stopping: bool) -> bool {
        let due = stopping || last.elapsed() >= self.every;
        if due {
            *last = Instant::now();
        }
        due
    }
}

fn generate(
    spec: &BedSpec,
    key: &str,
    scene_text: &str,
    dir: Option<&std::path::Path>,
    opts: &BedOptions,
) -> Result<(Simulation, BedTimings)> {
    let stage = |s: &str| {
        if let Some(f) = &opts.stage {
            f(s)
        }
    };
    let stop = opts.stop.as_deref();
    let d = spec.diameter;
    let t0 = Instant::now();
    let bead_volume = std::f64::consts::PI / 6.0 * d.powi(3);
    let height =
        spec.count as f64 * bead_volume / (SIZING_FRACTION * spec.cross_section()) + 4.0 * d;
    let layers = height / d;
    let pp = &spec.coefficients.pp;
    // Bottom contact force ~ m g layers / 3 (about three contacts below each bead).
    let ks = (spec.mass() * spec.gravity * layers / (3.0 * SOFT_OVERLAP * d)).min(pp.kn);
    let last = std::sync::Mutex::new(String::new());
    let report = |name: &str, k: u64, total: u64| {
        let mut l = last.lock().expect("stage name lock");
        if *l != name {
            *l = name.to_string();
            stage(name);
        }
        if let Some(p) = &opts.progress {
            p.update(k, total, 0.0);
        }
    };
    let ck = dir.map(|dir| Checkpoints {
        dir,
        key,
        every: opts.checkpoint_every.unwrap_or(DEFAULT_CHECKPOINT_EVERY),
        scene_text,
    });
    let saved = match (&ck, opts.force) {
        (Some(c), false) => resume::load(c.dir, key),
        (Some(c), true) => {
            resume::remove(c.dir, key);
            None
        }
        (None, _) => None,
    };
    if let (Some(c), Some(sv)) = (&ck, &saved) {
        let part = match sv {
            resume::Saved::Unload { .. } => "unload",
            resume::Saved::Relax { .. } => "relax",
        };
        let path = resume::header_path(c.dir, key);
        stage(&format!("resuming the {part} from {}", path.display()));
    }
    let run = Run {
        spec,
        ks,
        layers,
        report: &report,
        stop,
    };
    let (mut sim, t, from) = match saved {
        Some(resume::Saved::Relax {
            sim,
            taken,
            timings,
        }) => (*sim, timings, taken),
        saved => {
            let (bed, t) = match saved {
                Some(resume::Saved::Unload {
                    settler,
                    at,
                    soft,
                    timings,
                }) => {
                    let mut s = unload::settler(spec, Vec::new(), ks, None, spec.walls.clone());
                    s.restore(*settler);
                    unload_bed(&run, s, at, soft, timings, ck.as_ref())?
                }
                _ => {
                    let block_spec = periodic::BlockSpec {
                        lx: spec.block_diameters * d,
                        lz: spec.block_diameters * d,
                        height,
                        diameter: d,
                        mass: spec.mass(),
                        ks,
                        kt_ratio: pp.kt / pp.kn,
                        tangential_damping: pp.tangential_damping,
                        gravity: spec.gravity,
                        seed: spec.seed,
                    };
                    let block = periodic::settle_block(block_spec, &report, stop)?;
                    let mut t = BedTimings {
                        block_beads: block.positions.len(),
                        block_bead_steps: block.bead_steps,
                        block_s: t0.elapsed().as_secs_f64(),
                        ..Default::default()
                    };
                    match spec.route {
                        Route::UnloadBlock => (from_unloaded_block(&run, block, &mut t)?, t),
                        Route::UnloadBed => from_tiled_bed(&run, block, t, ck.as_ref())?,
                    }
                }
            };
            let mut sim = relax::bed_simulation(spec, &bed.x)?;
            relax::set_pair_history(&mut sim, &bed.pairs, &bed.history);
            drop(bed);
            if let Some(c) = ck.as_ref().filter(|c| t0.elapsed() >= c.every) {
                // The unload's result is worth keeping before the relaxation starts.
                resume::save_relax(c.dir, key, &t, &sim, 0, scene_text)?;
            }
            (sim, t, 0)
        }
    };
    stage("relax");
    let t = relax_bed(&mut sim, spec, t, from, ck.as_ref(), opts)?;
    if let Some(p) = &opts.progress {
        p.finish(true);
    }
    Ok((sim, t))
}

/// The bed's run `sim`, `from` relaxation steps done, relaxed in the real law
/// ([`relax::relax`]) with checkpoints to `ck`; `t` holds the figures so far. Returns them with
/// the relaxation's.
fn relax_bed(
    sim: &mut Simulation,
    spec: &BedSpec,
    mut t: BedTimings,
    from: u64,
    ck: Option<&Checkpoints>,
    opts: &BedOptions,
) -> Result<BedTimings> {
    let t2 = Instant::now();
    let relax_s0 = t.relax_s;
    let limits = opts.relax.unwrap_or_default();
    let mut last_save = Instant::now();
    let mut save = |sim: &Simulation, taken: u64, stopping: bool| -> Result<()> {
        let Some(c) = ck else { return Ok(()) };
        if !c.due(&mut last_save, stopping) {
            return Ok(());
        }
        let mut tt = t;
        tt.relax_s = relax_s0 + t2.elapsed().as_secs_f64();
        tt.relax_steps = taken;
        tt.relax_bead_steps = taken * spec.count as u64;
        resume::save_relax(c.dir, c.key, &tt, sim, taken, c.scene_text)
    };
    let progress = opts.progress.as_deref();
    let stop = opts.stop.as_deref();
    t.relax_steps = relax::relax(sim, spec, limits, progress, stop, from, Some(&mut save))?;
    t.relax_bead_steps = t.relax_steps * spec.count as u64;
    t.relax_s = relax_s0 + t2.elapsed().as_secs_f64();
    Ok(t)
}

/// What the stages after the block's settle share: the spec, the softened spring and the sized
/// bed height it follows from, the progress report and the stop flag.
struct Run<'a> {
    spec: &'a BedSpec,
    /// k_s, N/m.
    ks: f64,
    /// Sized bed height, diameters.
    layers: f64,
    report: periodic::StageReport<'a>,
    stop: Option<&'a AtomicBool>,
}

/// The default route: the soft block tiled and clipped, the whole bed settled and unloaded
/// ([`unload_bed`]). `t` holds the block's figures.
fn from_tiled_bed(
    run: &Run,
    block: periodic::PeriodicBlock,
    mut t: BedTimings,
    ck: Option<&Checkpoints>,
) -> Result<(unload::Unloaded, BedTimings)> {
    let spec = run.spec;
    (run.report)("tile", 0, 1);
    let t1 = Instant::now();
    let x = tile::tile_and_clip(&block, spec, 2.0 * SOFT_OVERLAP)?;
    drop(block);
    t.tile_s = t1.elapsed().as_secs_f64();
    t.unload_beads = x.len();
    let s = unload::settler(spec, x, run.ks, None, spec.walls.clone());
    unload_bed(run, s, unload::UnloadAt::Settle(0), None, t, ck)
}

/// The tiled bed in the settler `s` unloaded from `at` (with the centres at rest under g,
/// `soft`, when past the settle), writing checkpoints to `ck` every `ck.every` and on a stop;
/// `t` holds the figures so far (of earlier calls too, when resumed).
fn unload_bed(
    run: &Run,
    s: settler::Settler,
    at: unload::UnloadAt,
    soft: Option<Vec<vec3::Vec3>>,
    mut t: BedTimings,
    ck: Option<&Checkpoints>,
) -> Result<(unload::Unloaded, BedTimings)> {
    let t3 = Instant::now();
    let unload_s0 = t.unload_s;
    let mut last_save = Instant::now();
    let beads = s.x.len() as u64;
    let mut save = |s: &settler::Settler,
                    at: unload::UnloadAt,
                    soft: Option<&[vec3::Vec3]>,
                    stopping: bool|
     -> Result<()> {
        let Some(c) = ck else { return Ok(()) };
        if !c.due(&mut last_save, stopping) {
            return Ok(());
        }
        let mut tt = t;
        tt.unload_s = unload_s0 + t3.elapsed().as_secs_f64();
        tt.unload_bead_steps = s.steps * beads;
        resume::save_unload(c.dir, c.key, &tt, s.state(), at, soft)
    };
    let ctl = unload::Control {
        from: at,
        soft,
        save: Some(&mut save),
        ..unload::Control::fresh("unload", run.report, run.stop)
    };
    let bed = unload::unload(s, run.spec, run.layers, ctl)?;
    t.unload_bead_steps = bed.bead_steps;
    t.unload_s = unload_s0 + t3.elapsed().as_secs_f64();
    Ok((bed, t))
}

/// The unloaded-block route: the soft block is cut to the height the bed needs (the
/// `count`-th lowest copy over the region, plus [`CUT_MARGIN`]) and unloaded alone; the copies
/// the bed keeps are chosen from the unloaded block (which moved: the cut surface settles) and
/// placed with its contacts, and the side walls' layer is settled.
fn from_unloaded_block(
    run: &Run,
    block: periodic::PeriodicBlock,
    t: &mut BedTimings,
) -> Result<unload::Unloaded> {
    let (spec, report, stop) = (run.spec, run.report, run.stop);
    let d = spec.diameter;
    let soft_tiling = tile::select(&block, spec, 2.0 * SOFT_OVERLAP)?;
    let top = soft_tiling
        .copies
        .iter()
        .map(|c| block.positions[c.2 as usize][1])
        .fold(0.0, f64::max);
    let cut: Vec<vec3::Vec3> = block
        .positions
        .iter()
        .copied()
        .filter(|p| p[1] <= top + CUT_MARGIN * d)
        .collect();
    let t3 = Instant::now();
    t.unload_beads = cut.len();
    let (lx, lz) = (block.lx, block.lz);
    let floor = vec![periodic::block_floor()];
    let s = unload::settler(spec, cut, run.ks, Some((lx, lz)), floor);
    let un = unload::unload(
        s,
        spec,
        run.layers,
        unload::Control::fresh("unload", report, stop),
    )?;
    t.unload_bead_steps = un.bead_steps;
    t.unload_s = t3.elapsed().as_secs_f64();
    report("tile", 0, 1);
    let t1 = Instant::now();
    // The unload wraps centres into the period: the soft centres are taken at the image
    // nearest to the unloaded ones.
    let soft_x: Vec<vec3::Vec3> =
        un.x.iter()
            .zip(&un.soft)
            .map(|(a, b)| {
                let mut dd = vec3::sub(*b, *a);
                dd[0] -= lx * (dd[0] / lx).round();
                dd[2] -= lz * (dd[2] / lz).round();
                vec3::add(*a, dd)
            })
            .collect();
    let unloaded = periodic::PeriodicBlock {
        positions: un.x,
        bead_steps: 0,
        ..block
    };
    let tiling = tile::select(&unloaded, spec, CLIP_OVERLAP)?;
    let mut x = tiling.place(&unloaded.positions);
    let soft_x = tiling.place(&soft_x);
    let (mut pairs, mut history) = tiling.pairs(&unloaded.positions, &un.pairs, &un.history);
    t.tile_s = t1.elapsed().as_secs_f64();
    let t4 = Instant::now();
    let w = wall_layer::settle_wall_layer(
        spec,
        &mut x,
        &soft_x,
        &mut pairs,
        &mut history,
        run.ks,
        run.layers,
        report,
        stop,
    )?;
    t.wall_layer_beads = w.free + w.held;
    t.wall_layer_bead_steps = w.bead_steps;
    t.wall_layer_s = t4.elapsed().as_secs_f64();
    Ok(unload::Unloaded {
        x,
        pairs,
        history,
        bead_steps: un.bead_steps,
        soft: soft_x,
    })
}
