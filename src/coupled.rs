//! The DEM side of a coupled run: connects to the fluid side through the coupling session,
//! and every fluid step interpolates the gas to the particles, sets each particle's drag
//! (V_p beta_p toward u_g, integrated exactly by the DEM kicks) and pressure force (-V_p grad p),
//! subcycles ceil(dt_f / dt_p) DEM steps, deposits eps_g, beta and beta u_p, and sends them.

use anyhow::{bail, Context, Result};
use coupling::{
    fluid_force, DemFields, DepositOptions, Depositor, FluidForceInput, GasAtParticle, GridSpec,
    Incoming, Interpolator, Session, SessionConfig,
};
use dem::particles::LinearDrag;
use dem::{Scene, Simulation};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

/// Summary of the DEM side of a coupled run.
pub struct CoupledSummary {
    /// Fluid step this call started at (0, or K of a resumed run).
    pub first_step: u64,
    /// Fluid steps completed at the end (the step index of the next step).
    pub fluid_steps: u64,
    /// DEM steps taken.
    pub dem_steps: u64,
    /// Particles at the end.
    pub particles: usize,
    /// Wall time of the DEM substeps alone (s).
    pub dem_s: f64,
    /// Wall time, s.
    pub wall_s: f64,
    /// Fraction of the wall time spent in the exchange (waiting for and reading/writing the
    /// channels, interpolation and deposition included).
    pub exchange_fraction: f64,
    /// Output folder.
    pub output_dir: PathBuf,
}

/// The DEM part, the gas and the coupling of a coupled scene.
fn coupled_parts(
    scene: &scene::Scene,
) -> Result<(&Scene, &scene::FluidCase, &scene::CouplingSection)> {
    let dem = scene.dem()?;
    let gas = scene.fluid.as_ref().context(
        "the scene has no [fluid] section: it is a DEM-only scene, run it without --couple",
    )?;
    Ok((dem, gas, scene.coupling()?))
}

/// Where a resumed coupled run starts: the fluid step K both sides restart from and the time
/// t_K (s) at its start, as recorded next to the DEM checkpoint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResumePoint {
    /// Fluid steps completed before the checkpoint (the first step of the resumed run is K).
    pub fluid_step: u64,
    /// Fluid time at the checkpoint, s (t + dt_f of step K - 1).
    pub t: f64,
}

/// Reads the metadata file of DEM checkpoint `cp` (`cp` with extension `txt`: lines
/// `fluid_step K` and `t T`).
///
/// # Errors
/// A missing or malformed file, named.
pub fn read_resume_point(cp: &Path) -> Result<ResumePoint> {
    let meta = cp.with_extension("txt");
    let text = std::fs::read_to_string(&meta).with_context(|| {
        format!(
            "reading {} (the fluid step and time of checkpoint {})",
            meta.display(),
            cp.display()
        )
    })?;
    let (mut k, mut t) = (None, None);
    for line in text.lines() {
        let mut w = line.split_whitespace();
        match (w.next(), w.next()) {
            (Some("fluid_step"), Some(v)) => k = v.parse::<u64>().ok(),
            (Some("t"), Some(v)) => t = v.parse::<f64>().ok(),
            _ => {}
        }
    }
    match (k, t) {
        (Some(fluid_step), Some(t)) if t.is_finite() => Ok(ResumePoint { fluid_step, t }),
        _ => bail!(
            "{}: expected lines `fluid_step K` and `t T`, got {text:?}",
            meta.display()
        ),
    }
}

/// Runs the DEM side of coupled run `run` for `scene_path`, writing outputs under `out`; with
/// `resume` (a DEM checkpoint of this scene written by a coupled run), continues from the
/// fluid step K recorded with it: the fluid side must restart from the same step and time,
/// `coupling.csv` keeps its rows of steps < K and is appended to.
pub fn run_dem_side(
    scene_path: &Path,
    run: &str,
    out: &Path,
    progress: bool,
    resume: Option<&Path>,
) -> Result<CoupledSummary> {
    // the text with its bases merged in: what a checkpoint records and a resume compares
    let scene_text = scene::base::merged_text(scene_path)
        .with_context(|| format!("reading {}", scene_path.display()))?;
    let whole = scene::Scene::from_file(scene_path)?;
    let (scene, gas, cs) = coupled_parts(&whole)?;
    let fresh = scene.build()?;
    // The scene's DEM step bound; a checkpoint's sim.dt is the last subcycle's dt instead.
    let dt_p_max = fresh.dt;
    let (mut sim, start) = match resume {
        None => (fresh, None),
        Some(cp_path) => {
            let cp = dem::checkpoint::load(cp_path)?;
            check_checkpoint_scene(cp_path, &cp, &scene_text, scene, scene_path)?;
            if cp.sim.particles.len() != fresh.particles.len() {
                bail!(
                    "checkpoint {} holds {} particles, scene {} inserts {}",
                    cp_path.display(),
                    cp.sim.particles.len(),
                    scene_path.display(),
                    fresh.particles.len()
                );
            }
            let rp = read_resume_point(cp_path)?;
            (cp.sim, Some(rp))
        }
    };
    let n = sim.particles.len();
    if sim.particles.external_force.is_none() {
        sim.particles.external_force = Some(vec![[0.0; 3]; n]);
    }
    if sim.particles.drag.is_none() {
        sim.particles.drag = Some(LinearDrag {
            coefficient: vec![0.0; n],
            target_velocity: vec![[0.0; 3]; n],
        });
    }
    std::fs::create_dir_all(out)?;
    let mut front = match cs.front_record {
        Some(spec) => Some(crate::front_dump::FrontDump::open(
            scene,
            scene_path,
            spec,
            out,
            start.map(|r| r.t),
        )?),
        None => None,
    };
    let spec = GridSpec {
        origin: gas.grid.origin,
        dx: gas.grid.dx,
        counts: gas.grid.cells,
    };
    // The DEM side only listens between fluid steps; its subcycles can take a second or two,
    // so it allows 2 s of silence (not the default 3 s) to report a dead fluid side within 5 s.
    let mut cfg = SessionConfig::new(run);
    cfg.peer_timeout = std::time::Duration::from_secs(2);
    let mut session = Session::connect_dem(&cfg, &spec).map_err(|e| {
        anyhow::anyhow!("DEM side: connecting to the fluid side of run `{run}`: {e}")
    })?;
    let grid = session.grid().clone();
    let opts = DepositOptions {
        kernel: cs.kernel,
        max_solid_fraction: cs.max_solid_fraction,
    };
    let mut depositor = Depositor::new(&grid);
    let mut interp = Interpolator::new(cs.kernel);
    let mut fields = DemFields::new(grid.n_cells());
    let mut gas_at = vec![GasAtParticle::default(); n];
    let mut beta = vec![0.0; n];
    // Initial voidage so the first interpolation sees the bed.
    deposit(&mut depositor, &grid, &sim, &beta, &opts, &mut fields)?;

    let csv_path = out.join("coupling.csv");
    let mut csv = open_coupling_csv(&csv_path, start.map(|r| r.fluid_step))?;
    let ctx = CheckpointCtx {
        out,
        scene_text: &scene_text,
        every: cs.checkpoint_every,
    };
    let stop = crate::progress::ctrl_c_flag();
    let bar = progress.then(|| {
        let b = indicatif::ProgressBar::new_spinner();
        b.set_style(indicatif::ProgressStyle::with_template("{spinner} {msg}").unwrap());
        b
    });
    let t0 = std::time::Instant::now();
    let first_step = start.map_or(0, |r| r.fluid_step);
    let (mut exchange_s, mut fluid_steps, mut dem_steps) = (0.0, first_step, 0u64);
    let mut dem_total_s = 0.0;
    // Fluid time at the end of the last completed step (the checkpoint's time on resume).
    let mut t_done = start.map_or(0.0, |r| r.t);
    loop {
        let tx = std::time::Instant::now();
        let msg = match session.receive() {
            Ok(Incoming::Step(m)) => m,
            Ok(Incoming::Shutdown { step }) => {
                let _ = session.shutdown();
                if let Some(b) = &bar {
                    b.finish_and_clear();
                }
                eprintln!("DEM side: fluid side ended the run after step {step}");
                break;
            }
            Err(e) => {
                ctx.save(&sim, fluid_steps, t_done, true)?;
                bail!(
                    "DEM side: {e}\nDEM checkpoint at fluid step {fluid_steps}: {}",
                    out.join("checkpoint.bin").display()
                );
            }
        };
        // waiting for the fluid side's step: its solve plus the channel latency
        let wait_s = tx.elapsed().as_secs_f64();
        let (k, t, dt_f) = (msg.header.step, msg.header.t, msg.header.dt_f);
        if k == first_step && fluid_steps == first_step {
            if let Some(rp) = start {
                // The session accepts any first step; a resumed run must see exactly K, t_K.
                if (t - rp.t).abs() > 1e-9 * rp.t.abs().max(dt_f.abs()) {
                    let text = format!(
                        "DEM side resumed at fluid step {} t = {:?} s, but the fluid side sent step {k} at t = {t:?} s: both sides must restart from the same checkpoint",
                        rp.fluid_step, rp.t
                    );
                    session.send_error(coupling::protocol::ErrorCode::StepOrder, &text);
                    bail!(text);
                }
            }
        }
        if fluid_steps == first_step && k != first_step {
            let text = format!(
                "DEM side {} fluid step {first_step}, but the fluid side sent step {k} (t = {t:?} s): both sides must restart from the same fluid step",
                if start.is_some() { "resumed at" } else { "starts at" }
            );
            session.send_error(coupling::protocol::ErrorCode::StepOrder, &text);
            bail!(text);
        }
        let p = &sim.particles;
        interp.interpolate(
            &grid,
            &msg.fluid_fields()?,
            Some(fields.eps_g()),
            &p.position,
            &p.radius,
            &mut gas_at,
        )?;
        drop(msg);
        {
            // independent per particle: over rayon's pool (the same arithmetic per particle
            // whatever the thread count, so the results are too)
            use rayon::prelude::*;
            let p = &mut sim.particles;
            let (ext, drag) = (p.external_force.as_mut().unwrap(), p.drag.as_mut().unwrap());
            let (radius, velocity) = (&p.radius, &p.velocity);
            beta.par_iter_mut()
                .zip(drag.coefficient.par_iter_mut())
                .zip(drag.target_velocity.par_iter_mut())
                .zip(ext.par_iter_mut())
                .enumerate()
                .for_each(|(i, (((b, c), target), e))| {
                    let f = fluid_force(
                        &FluidForceInput {
                            d_p: 2.0 * radius[i],
                            u_p: velocity[i],
                            u_g: gas_at[i].u_g,
                            grad_p: gas_at[i].grad_p,
                            eps_g: gas_at[i].eps_g,
                            rho_g: gas.density,
                            mu_g: gas.viscosity,
                        },
                        &cs.drag,
                    );
                    *b = f.beta_p;
                    *c = f.beta_vp;
                    *target = gas_at[i].u_g;
                    *e = f.pressure;
                });
        }
        let received_s = tx.elapsed().as_secs_f64();
        // interpolation of the gas fields to the particles and the drag law
        let interp_s = received_s - wait_s;
        exchange_s += received_s;
        let td = std::time::Instant::now();
        if !(dt_f.is_finite() && dt_f > 0.0) {
            bail!("DEM side: fluid step {k} announced dt_f = {dt_f} s");
        }
        let sub = (dt_f / dt_p_max).ceil().max(1.0) as u64;
        sim.dt = dt_f / sub as f64;
        // beta and the drag targets follow the particles through neighbour-list reorderings
        // inside the subcycles; beta is per particle for deposition, so carry it by id.
        let ids_before = sim.particles.id.clone();
        // vertical force of the particles on all walls, averaged over the substeps (N): what
        // the walls carry of the bed's weight, for the fluidized bed's momentum balance
        let mut wall_force_y = 0.0;
        for _ in 0..sub {
            let stepped = sim.step();
            wall_force_y += sim.stats.wall_force.iter().map(|f| f[1]).sum::<f64>() / sub as f64;
            if let Err(e) = stepped {
                // A state inside the subcycles is no step boundary: not a resume point.
                ctx.save(&sim, fluid_steps, t_done, false)?;
                session.send_error(
                    coupling::protocol::ErrorCode::Other,
                    &format!("DEM side: {e}"),
                );
                bail!("DEM side unstable during fluid step {k}: {e}");
            }
        }
        dem_steps += sub;
        if sim.particles.id != ids_before {
            beta = carry_by_id(&ids_before, &beta, &sim.particles.id);
        }
        let dem_s = td.elapsed().as_secs_f64();
        dem_total_s += dem_s;
        let tx = std::time::Instant::now();
        let report = deposit(&mut depositor, &grid, &sim, &beta, &opts, &mut fields)?;
        session
            .send_dem_fields(k, t + dt_f, dt_f, &fields)
            .map_err(|e| anyhow::anyhow!("DEM side: sending step {k}: {e}"))?;
        let ex = tx.elapsed().as_secs_f64();
        exchange_s += ex;
        fluid_steps += 1;
        t_done = t + dt_f;
        if let Some(f) = front.as_mut() {
            f.after_step(t_done, &sim)?;
        }
        writeln!(
            csv,
            "{k},{:.9e},{dt_f:.6e},{sub},{:.6e},{:.6},{ex:.6e},{dem_s:.6e},{wall_force_y:.6e},{wait_s:.6e},{interp_s:.6e}",
            t + dt_f,
            report.redistributed_volume,
            report.peak_solid_fraction
        )?;
        if fluid_steps % cs.checkpoint_every == 0 {
            // The coupling.csv rows (and front-record frames) of the steps before the
            // checkpoint must be on disk.
            csv.flush()?;
            if let Some(f) = front.as_mut() {
                f.flush()?;
            }
            ctx.save(&sim, fluid_steps, t_done, true)?;
        }
        if let Some(b) = &bar {
            b.set_message(format!(
                "DEM side: fluid step {k}, t = {:.5} s, {sub} DEM substeps",
                t + dt_f
            ));
            b.tick();
        }
        if stop.load(Ordering::SeqCst) {
            csv.flush()?;
            ctx.save(&sim, fluid_steps, t_done, true)?;
            let _ = session.shutdown();
            eprintln!("DEM side: interrupted; checkpoint at fluid step {fluid_steps}");
            break;
        }
    }
    csv.flush()?;
    if let Some(f) = front {
        f.finish()?;
    }
    ctx.save(&sim, fluid_steps, t_done, true)?;
    dem::output::write_vtk(&out.join("particles_final.vtk"), &sim)?;
    let wall_s = t0.elapsed().as_secs_f64();
    Ok(CoupledSummary {
        first_step,
        fluid_steps,
        dem_steps,
        particles: sim.particles.len(),
        dem_s: dem_total_s,
        wall_s,
        exchange_fraction: exchange_s / wall_s.max(1e-12),
        output_dir: out.to_path_buf(),
    })
}

fn deposit(
    depositor: &mut Depositor,
    grid: &coupling::CouplingGrid,
    sim: &Simulation,
    beta: &[f64],
    opts: &DepositOptions,
    fields: &mut DemFields,
) -> Result<coupling::DepositionReport> {
    let p = &sim.particles;
    Ok(depositor.deposit(
        grid,
        &coupling::Particles {
            positions: &p.position,
            radii: &p.radius,
            velocities: &p.velocity,
            beta,
        },
        opts,
        fields,
    )?)
}

/// `values[i]` belongs to the particle with id `before[i]`; returns them in the order of
/// `after` (the same ids, reordered by the neighbour search). A dense table indexed by id where
/// the ids are compact (insertion numbers them 1..N), a hash map otherwise.
fn carry_by_id(before: &[u32], values: &[f64], after: &[u32]) -> Vec<f64> {
    let max_id = before.iter().copied().max().unwrap_or(0) as usize;
    if max_id <= 4 * before.len() + 16 {
        let mut slot = vec![u32::MAX; max_id + 1];
        for (i, &id) in before.iter().enumerate() {
            slot[id as usize] = i as u32;
        }
        after
            .iter()
            .map(|&id| values[slot[id as usize] as usize])
            .collect()
    } else {
        let by_id: std::collections::HashMap<u32, f64> =
            before.iter().copied().zip(values.iter().copied()).collect();
        after.iter().map(|id| by_id[id]).collect()
    }
}

/// Opens `coupling.csv`: created with its header for a fresh run; for a run resumed at fluid
/// step `k`, the header and the rows of steps < k are kept (later ones, written after the
/// checkpoint by the interrupted run, and a torn last line are dropped) and rows are appended.
fn open_coupling_csv(
    path: &Path,
    resume_at: Option<u64>,
) -> Result<std::io::BufWriter<std::fs::File>> {
    const HEADER: &str =
        "step,t,dt_f,substeps,redistributed_volume,peak_solid_fraction,exchange_s,dem_s,wall_force_y,wait_s,interp_s";
    let mut keep = format!("{HEADER}\n");
    if let Some(k) = resume_at {
        let old = std::fs::read_to_string(path).unwrap_or_default();
        let n_cols = HEADER.split(',').count();
        let mut expect = 0u64;
        for line in old.lines().skip(1) {
            let cols: Vec<&str> = line.split(',').collect();
            let Some(step) = cols.first().and_then(|v| v.parse::<u64>().ok()) else {
                continue;
            };
            if cols.len() != n_cols || step >= k {
                continue;
            }
            if step != expect {
                bail!(
                    "{}: row of step {step} where step {expect} was expected; cannot resume at step {k} with a broken series (use --force to start over)",
                    path.display()
                );
            }
            expect += 1;
            keep.push_str(line);
            keep.push('\n');
        }
        if expect != k {
            bail!(
                "{} holds rows up to step {} only; cannot resume at step {k} (use --force to start over)",
                path.display(),
                expect as i64 - 1
            );
        }
    }
    std::fs::write(path, &keep).with_context(|| format!("writing {}", path.display()))?;
    let f = std::fs::OpenOptions::new()
        .append(true)
        .open(path)
        .with_context(|| format!("opening {}", path.display()))?;
    Ok(std::io::BufWriter::new(f))
}

/// A resumed run's checkpoint must come from this scene: same name, same text.
fn check_checkpoint_scene(
    cp_path: &Path,
    cp: &dem::checkpoint::Checkpoint,
    scene_text: &str,
    scene: &Scene,
    scene_path: &Path,
) -> Result<()> {
    if cp.scene_text.is_empty() {
        bail!(
            "checkpoint {} records no scene (written by an older build): cannot check it belongs to {}; start over with --force",
            cp_path.display(),
            scene_path.display()
        );
    }
    let theirs = scene::Scene::from_str(&cp.scene_text, &cp_path.display().to_string())
        .ok()
        .and_then(|s| s.name)
        .unwrap_or_else(|| "<unreadable>".into());
    if theirs != scene.name {
        bail!(
            "checkpoint {} is of scene `{theirs}`, not of `{}` ({})",
            cp_path.display(),
            scene.name,
            scene_path.display()
        );
    }
    if cp.scene_text != scene_text {
        bail!(
            "checkpoint {} was written with a different text of scene `{}` than {} has now: a resumed run must use the scene it started with (use --force to start over)",
            cp_path.display(),
            scene.name,
            scene_path.display()
        );
    }
    Ok(())
}

/// Where and how the DEM side writes its checkpoints.
struct CheckpointCtx<'a> {
    out: &'a Path,
    scene_text: &'a str,
    every: u64,
}

impl CheckpointCtx<'_> {
    /// Writes `checkpoint.bin` (+ `checkpoint_fluid_step.txt`, `checkpoint.txt`): the latest
    /// state; and, when `resumable` (a state at a fluid-step boundary), also
    /// `checkpoints/step_K.bin` + `.txt`, keeping the two latest multiples of `every` and the
    /// newest one, so that a step both sides have survives a kill between their writes.
    fn save(&self, sim: &Simulation, fluid_step: u64, t: f64, resumable: bool) -> Result<()> {
        let cp = dem::checkpoint::CheckpointRef {
            format_version: dem::checkpoint::FORMAT_VERSION,
            scene_text: self.scene_text,
            csv_len: 0,
            next_vtk: 0,
            sim,
        };
        let meta = format!("fluid_step {fluid_step}\nt {t:?}\n");
        let latest = self.out.join("checkpoint.bin");
        dem::checkpoint::save(&latest, &cp)?;
        write_atomic(&latest.with_extension("txt"), &meta)?;
        write_atomic(
            &self.out.join("checkpoint_fluid_step.txt"),
            &format!("{fluid_step}\n"),
        )?;
        if !resumable || fluid_step == 0 {
            return Ok(());
        }
        let dir = self.out.join("checkpoints");
        std::fs::create_dir_all(&dir)?;
        let bin = dir.join(format!("step_{fluid_step:09}.bin"));
        dem::checkpoint::save(&bin, &cp)?;
        // The metadata last: the launch script counts a step only when its .txt exists.
        write_atomic(&bin.with_extension("txt"), &meta)?;
        prune_checkpoints(&dir, self.every, fluid_step)
    }
}

/// Writes `text` to `path` through `path` with extension `.part` and a rename, so that a
/// reader never sees a half-written file.
pub(crate) fn write_atomic(path: &Path, text: &str) -> Result<()> {
    let tmp = path.with_extension("part");
    std::fs::write(&tmp, text).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("renaming to {}", path.display()))?;
    Ok(())
}

/// Keeps in `dir` the checkpoints `step_K.{bin,txt}` of the two largest K that are multiples of
/// `every`, and of `newest`; removes the others.
fn prune_checkpoints(dir: &Path, every: u64, newest: u64) -> Result<()> {
    let mut steps: Vec<u64> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let name = e.file_name().into_string().ok()?;
            name.strip_prefix("step_")?
                .strip_suffix(".txt")?
                .parse::<u64>()
                .ok()
        })
        .collect();
    steps.sort_unstable();
    let multiples: Vec<u64> = steps.iter().copied().filter(|k| k % every == 0).collect();
    let keep: Vec<u64> = multiples
        .iter()
        .rev()
        .take(2)
        .copied()
        .chain([newest])
        .collect();
    for k in steps {
        if !keep.contains(&k) {
            for ext in ["txt", "bin"] {
                let _ = std::fs::remove_file(dir.join(format!("step_{k:09}.{ext}")));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::carry_by_id;

    #[test]
    fn values_follow_their_particles_through_a_reordering() {
        let before = [3u32, 1, 2, 5, 4];
        let values = [30.0, 10.0, 20.0, 50.0, 40.0];
        let after = [1u32, 2, 3, 4, 5];
        assert_eq!(
            carry_by_id(&before, &values, &after),
            vec![10.0, 20.0, 30.0, 40.0, 50.0]
        );
        // sparse ids take the hash-map path
        let before = [7_000_000u32, 9, 1];
        let after = [1u32, 7_000_000, 9];
        assert_eq!(
            carry_by_id(&before, &[1.0, 2.0, 3.0], &after),
            vec![3.0, 1.0, 2.0]
        );
    }
}
