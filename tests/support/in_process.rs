//! Both sides of a coupled run in this process: the DEM side (`coupled_dem::run`) and the
//! native fluid side (`fluid::run::run_with`) as two threads joined by the in-process link
//! (`coupling::LocalLink`), with the same session code as between two processes.

use coupling::protocol::PROTOCOL_VERSION;
use coupling::{LocalLink, Session};
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

/// What the two sides returned, and the wall time of the pair (s).
pub struct Outcome {
    /// The DEM side's summary or error.
    pub dem: anyhow::Result<coupled_dem::CoupledSummary>,
    /// The fluid side's summary or error.
    pub fluid: fluid::Result<fluid::run::RunSummary>,
    /// Wall time from start to both sides' end, s.
    pub wall_s: f64,
}

/// Runs `scene` with outputs under `out/{dem,fluid}`; `on_step` hears of every fluid step the
/// DEM side answered.
pub fn run(scene: &Path, out: &Path, on_step: &mut dyn FnMut(&coupled_dem::Progress)) -> Outcome {
    let (fluid_end, dem_end) = LocalLink::pair(Duration::from_secs(5));
    let fluid_opts = fluid::run::RunOptions {
        case: scene.to_path_buf(),
        out: out.join("fluid"),
        run: None,
        resume: None,
        max_steps: None,
        peer_timeout: Duration::from_secs(5),
        paired_ranks: 1,
        paired_grid: None,
    };
    let t0 = Instant::now();
    let fluid = std::thread::spawn(move || {
        fluid::run::run_with(&fluid_opts, |solver| {
            fluid::run::handshake_in_process(fluid_end, solver)
        })
    });
    let stop = AtomicBool::new(false);
    let dem_out = out.join("dem");
    let opts = coupled_dem::RunOptions {
        scene,
        out: &dem_out,
        resume: None,
        start_from: None,
        stop: &stop,
    };
    let dem = coupled_dem::run(
        &opts,
        |spec| Ok(Session::handshake_dem(dem_end, PROTOCOL_VERSION, spec)?),
        on_step,
    );
    let fluid = fluid.join().expect("fluid thread");
    Outcome {
        dem,
        fluid,
        wall_s: t0.elapsed().as_secs_f64(),
    }
}
