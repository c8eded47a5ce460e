//! The DEM side of a coupled run: connects to the fluid side through the coupling session,
//! and every fluid step interpolates the gas to the particles, sets each particle's drag
//! (V_p beta_p toward u_g, integrated exactly by the DEM kicks) and pressure force (-V_p grad p),
//! subcycles ceil(dt_f / dt_p) DEM steps, deposits eps_g, beta and beta u_p, and sends them.

use anyhow::{bail, Context, Result};
use coupling::{
    fluid_force, DemFields, DepositOptions, Depositor, DragLaw, FluidForceInput, GasAtParticle,
    GridSpec, Incoming, Interpolator, Kernel, Session, SessionConfig,
};
use dem::particles::LinearDrag;
use dem::{Scene, Simulation};
use serde::Deserialize;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

/// `[coupling]` of a coupled scene.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouplingSection {
    /// Drag law, e.g. `drag = { WenYu = { sphericity = 1.167 } }`.
    pub drag: DragLaw,
    /// Deposition and interpolation kernel (default trilinear).
    #[serde(default = "default_kernel")]
    pub kernel: Kernel,
    /// Largest solid fraction per cell before redistribution (default 0.7).
    #[serde(default = "default_max_solid")]
    pub max_solid_fraction: f64,
    /// Fluid steps between DEM checkpoints (default 100).
    #[serde(default = "default_cp")]
    pub checkpoint_every: u64,
}

fn default_kernel() -> Kernel {
    Kernel::Trilinear
}
fn default_max_solid() -> f64 {
    0.7
}
fn default_cp() -> u64 {
    100
}

/// The parts of `[fluid]` the DEM side needs (the fluid side validates the rest).
#[derive(Debug, Clone, Deserialize)]
struct FluidGas {
    density: f64,
    viscosity: f64,
    grid: FluidGrid,
}

#[derive(Debug, Clone, Deserialize)]
struct FluidGrid {
    origin: [f64; 3],
    dx: f64,
    cells: [usize; 3],
}

/// Summary of the DEM side of a coupled run.
pub struct CoupledSummary {
    /// Fluid steps exchanged.
    pub fluid_steps: u64,
    /// DEM steps taken.
    pub dem_steps: u64,
    /// Wall time, s.
    pub wall_s: f64,
    /// Fraction of the wall time spent in the exchange (waiting for and reading/writing the
    /// channels, interpolation and deposition included).
    pub exchange_fraction: f64,
    /// Output folder.
    pub output_dir: PathBuf,
}

fn gas_of(scene: &Scene) -> Result<(FluidGas, CouplingSection)> {
    let fluid = scene.fluid.clone().context(
        "the scene has no [fluid] section: it is a DEM-only scene, run it without --couple",
    )?;
    let gas: FluidGas = toml::Value::Table(fluid)
        .try_into()
        .context("[fluid]: density, viscosity and [fluid.grid] origin/dx/cells are required")?;
    let c = scene
        .coupling
        .clone()
        .context("a coupled scene needs a [coupling] section with the drag law")?;
    let cs: CouplingSection = toml::Value::Table(c).try_into().context("[coupling]")?;
    cs.drag
        .validate()
        .map_err(|e| anyhow::anyhow!("coupling.drag: {e}"))?;
    if !(cs.max_solid_fraction > 0.0 && cs.max_solid_fraction < 1.0) {
        bail!(
            "invalid value for `coupling.max_solid_fraction`: {} (allowed: (0, 1))",
            cs.max_solid_fraction
        );
    }
    for (f, v) in [
        ("fluid.density", gas.density),
        ("fluid.viscosity", gas.viscosity),
        ("fluid.grid.dx", gas.grid.dx),
    ] {
        if !(v.is_finite() && v > 0.0) {
            bail!("invalid value for `{f}`: {v} (allowed: > 0)");
        }
    }
    Ok((gas, cs))
}

/// Runs the DEM side of coupled run `run` for `scene_path`, writing outputs under `out`.
pub fn run_dem_side(
    scene_path: &Path,
    run: &str,
    out: &Path,
    progress: bool,
) -> Result<CoupledSummary> {
    let scene = Scene::from_file(scene_path)?;
    let (gas, cs) = gas_of(&scene)?;
    let mut sim = scene.build()?;
    let dt_p_max = sim.dt;
    let n = sim.particles.len();
    sim.particles.external_force = Some(vec![[0.0; 3]; n]);
    sim.particles.drag = Some(LinearDrag {
        coefficient: vec![0.0; n],
        target_velocity: vec![[0.0; 3]; n],
    });
    std::fs::create_dir_all(out)?;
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
    let mut csv = std::io::BufWriter::new(std::fs::File::create(&csv_path)?);
    writeln!(
        csv,
        "step,t,dt_f,substeps,redistributed_volume,peak_solid_fraction,exchange_s,dem_s"
    )?;
    let stop = dem::run::stop_flag();
    let bar = progress.then(|| {
        let b = indicatif::ProgressBar::new_spinner();
        b.set_style(indicatif::ProgressStyle::with_template("{spinner} {msg}").unwrap());
        b
    });
    let t0 = std::time::Instant::now();
    let (mut exchange_s, mut fluid_steps, mut dem_steps) = (0.0, 0u64, 0u64);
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
                save_checkpoint(out, &sim, fluid_steps)?;
                bail!(
                    "DEM side: {e}\nDEM checkpoint at fluid step {fluid_steps}: {}",
                    out.join("checkpoint.bin").display()
                );
            }
        };
        let (k, t, dt_f) = (msg.header.step, msg.header.t, msg.header.dt_f);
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
            let p = &mut sim.particles;
            let (ext, drag) = (p.external_force.as_mut().unwrap(), p.drag.as_mut().unwrap());
            for i in 0..n {
                let f = fluid_force(
                    &FluidForceInput {
                        d_p: 2.0 * p.radius[i],
                        u_p: p.velocity[i],
                        u_g: gas_at[i].u_g,
                        grad_p: gas_at[i].grad_p,
                        eps_g: gas_at[i].eps_g,
                        rho_g: gas.density,
                        mu_g: gas.viscosity,
                    },
                    &cs.drag,
                );
                beta[i] = f.beta_p;
                drag.coefficient[i] = f.beta_vp;
                drag.target_velocity[i] = gas_at[i].u_g;
                ext[i] = f.pressure;
            }
        }
        exchange_s += tx.elapsed().as_secs_f64();
        let td = std::time::Instant::now();
        if !(dt_f.is_finite() && dt_f > 0.0) {
            bail!("DEM side: fluid step {k} announced dt_f = {dt_f} s");
        }
        let sub = (dt_f / dt_p_max).ceil().max(1.0) as u64;
        sim.dt = dt_f / sub as f64;
        // beta and the drag targets follow the particles through neighbour-list reorderings
        // inside the subcycles; beta is per particle for deposition, so carry it by id.
        let ids_before = sim.particles.id.clone();
        for _ in 0..sub {
            if let Err(e) = sim.step() {
                save_checkpoint(out, &sim, fluid_steps)?;
                session.send_error(
                    coupling::protocol::ErrorCode::Other,
                    &format!("DEM side: {e}"),
                );
                bail!("DEM side unstable during fluid step {k}: {e}");
            }
        }
        dem_steps += sub;
        if sim.particles.id != ids_before {
            let mut by_id = std::collections::HashMap::with_capacity(n);
            for (i, &id) in ids_before.iter().enumerate() {
                by_id.insert(id, beta[i]);
            }
            beta = sim.particles.id.iter().map(|id| by_id[id]).collect();
        }
        let dem_s = td.elapsed().as_secs_f64();
        let tx = std::time::Instant::now();
        let report = deposit(&mut depositor, &grid, &sim, &beta, &opts, &mut fields)?;
        session
            .send_dem_fields(k, t + dt_f, dt_f, &fields)
            .map_err(|e| anyhow::anyhow!("DEM side: sending step {k}: {e}"))?;
        let ex = tx.elapsed().as_secs_f64();
        exchange_s += ex;
        fluid_steps += 1;
        writeln!(
            csv,
            "{k},{:.9e},{dt_f:.6e},{sub},{:.6e},{:.6},{ex:.6e},{dem_s:.6e}",
            t + dt_f,
            report.redistributed_volume,
            report.peak_solid_fraction
        )?;
        if fluid_steps % cs.checkpoint_every == 0 {
            save_checkpoint(out, &sim, fluid_steps)?;
        }
        if let Some(b) = &bar {
            b.set_message(format!(
                "DEM side: fluid step {k}, t = {:.5} s, {sub} DEM substeps",
                t + dt_f
            ));
            b.tick();
        }
        if stop.load(Ordering::SeqCst) {
            save_checkpoint(out, &sim, fluid_steps)?;
            let _ = session.shutdown();
            eprintln!("DEM side: interrupted; checkpoint at fluid step {fluid_steps}");
            break;
        }
    }
    csv.flush()?;
    save_checkpoint(out, &sim, fluid_steps)?;
    dem::output::write_vtk(&out.join("particles_final.vtk"), &sim)?;
    let wall_s = t0.elapsed().as_secs_f64();
    Ok(CoupledSummary {
        fluid_steps,
        dem_steps,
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

fn save_checkpoint(out: &Path, sim: &Simulation, fluid_step: u64) -> Result<()> {
    dem::checkpoint::save(
        &out.join("checkpoint.bin"),
        &dem::checkpoint::Checkpoint {
            format_version: dem::checkpoint::FORMAT_VERSION,
            scene_text: String::new(),
            csv_len: 0,
            next_vtk: 0,
            sim: sim.clone(),
        },
    )?;
    std::fs::write(
        out.join("checkpoint_fluid_step.txt"),
        format!("{fluid_step}\n"),
    )?;
    Ok(())
}
