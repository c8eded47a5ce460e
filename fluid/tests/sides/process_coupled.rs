//! The fluid process as the fluid side of a coupled run: this test plays the DEM side with the
//! coupling crate's own Session (as the DEM process does), sends a fixed bed's fields (eps_g =
//! 0.4, beta = 5000 kg/(m^3 s), u_p = 0) every step, and checks what the fluid process sends back
//! against the analytic fixed-bed state (u_g = U/eps, dp/dy = -(beta U/eps^2 + rho g); derivation
//! in physics_fixed_bed.rs), to 1e-9 relative. Then liveness (the DEM side vanishing is noticed
//! within 5 s) and checkpoint resume (bit-identical to an uninterrupted run).

use coupling::{DemFields, GridSpec, Incoming, Session, SessionConfig};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const CASE: &str = r#"
[fluid]
superficial_velocity = 0.5
end_time = 10.0
dt = 1.0e-3
max_courant = 0.5
[fluid.grid]
origin = [0.0, 0.0, 0.0]
dx = 0.002
cells = [4, 50, 4]
[fluid.geometry]
kind = "box"
side_walls = "slip"
[fluid.monitors]
pressure_tap_elevation = 0.05
"#;

fn setup(tag: &str) -> (PathBuf, PathBuf, String) {
    let dir = std::env::temp_dir().join(format!("fluid_test_{tag}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let case = dir.join("case.toml");
    std::fs::write(&case, CASE).unwrap();
    (
        dir.clone(),
        case,
        format!("fluidtest_{tag}_{}", std::process::id()),
    )
}

fn spec() -> GridSpec {
    GridSpec {
        origin: [0.0; 3],
        dx: 0.002,
        counts: [4, 50, 4],
    }
}

fn fixed_bed_fields(n: usize) -> DemFields {
    let mut f = DemFields::new(n);
    let d = f.as_mut_slice();
    d[..n].iter_mut().for_each(|v| *v = 0.4);
    d[n..2 * n].iter_mut().for_each(|v| *v = 5000.0);
    f
}

#[test]
fn coupled_fixed_bed_against_analytic() {
    let (dir, case, run) = setup("coupled");
    let child = Command::new(env!("CARGO_BIN_EXE_fluid_native"))
        .args([
            case.to_str().unwrap(),
            "--out",
            dir.join("out").to_str().unwrap(),
        ])
        .args(["--run", &run, "--steps", "25"])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut s = Session::connect_dem(&SessionConfig::new(&run), &spec()).unwrap();
    let n = s.grid().n_cells();
    assert!(s.grid().fluid_fraction().iter().all(|&f| f == 1.0));
    let fields = fixed_bed_fields(n);
    let (mut last_u, mut last_g) = (0.0, 0.0);
    let mut steps = 0;
    loop {
        match s.receive().unwrap() {
            Incoming::Step(m) => {
                let k = m.header.step;
                let (t, dt) = (m.header.t, m.header.dt_f);
                assert!(dt > 0.0 && dt <= 1e-3);
                let v = m.fluid_fields().unwrap();
                last_u = v.u_g(1)[n / 2];
                last_g = v.grad_p(1)[n / 2];
                drop(m);
                s.send_dem_fields(k, t + dt, dt, &fields).unwrap();
                steps += 1;
            }
            Incoming::Shutdown { .. } => {
                s.shutdown().unwrap();
                break;
            }
        }
    }
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(steps, 25);
    let (u, eps, beta, rho) = (0.5, 0.4, 5000.0, 1.2);
    let want_g = -(beta * u / (eps * eps) + rho * 9.81);
    // u_g, grad p of step 24 are the state after 24 steps
    assert!(
        approx::abs_diff_eq!(last_u, u / eps, epsilon = 1e-9 * u / eps),
        "u_g {last_u}"
    );
    assert!(
        approx::abs_diff_eq!(last_g, want_g, epsilon = 1e-9 * want_g.abs()),
        "grad p {last_g} vs {want_g}"
    );
    println!("coupled fixed bed: u_g = {last_u} m/s, grad p = {last_g} Pa/m (analytic {want_g})");
}

#[test]
fn dem_side_vanishing_is_noticed_within_5_s() {
    let (dir, case, run) = setup("liveness");
    let mut child = Command::new(env!("CARGO_BIN_EXE_fluid_native"))
        .args([
            case.to_str().unwrap(),
            "--out",
            dir.join("out").to_str().unwrap(),
        ])
        .args(["--run", &run])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut s = Session::connect_dem(&SessionConfig::new(&run), &spec()).unwrap();
    let n = s.grid().n_cells();
    let fields = fixed_bed_fields(n);
    for _ in 0..2 {
        if let Incoming::Step(m) = s.receive().unwrap() {
            let (k, t, dt) = (m.header.step, m.header.t, m.header.dt_f);
            drop(m);
            s.send_dem_fields(k, t + dt, dt, &fields).unwrap();
        }
    }
    // The DEM side goes silent: its session (and heartbeat) ends without a SHUTDOWN.
    drop(s);
    let t0 = Instant::now();
    let status = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break st;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(10),
            "fluid still running after 10 s"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    let waited = t0.elapsed().as_secs_f64();
    let mut err = String::new();
    use std::io::Read;
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    println!("fluid exited {status} after {waited:.2} s: {}", err.trim());
    assert!(!status.success());
    assert!(waited < 5.0, "noticed after {waited} s");
    assert!(
        err.contains("dem") && err.contains("last checkpoint"),
        "{err}"
    );
}

#[test]
fn checkpoint_resume_is_bit_identical() {
    use fluid::run::{run, RunOptions};
    let (dir, case, _) = setup("resume");
    let text = CASE.replace(
        "[fluid.monitors]",
        "[fluid.fixed_bed]\neps_g = 0.45\nbeta = 3000.0\nu_p = [0.0, 0.01, 0.0]\n[fluid.monitors]",
    );
    std::fs::write(&case, text).unwrap();
    let opts = |out: &str, steps: u64, resume: Option<PathBuf>| RunOptions {
        case: case.clone(),
        out: dir.join(out),
        run: None,
        resume,
        max_steps: Some(steps),
        peer_timeout: Duration::from_secs(3),
        paired_ranks: 1,
        paired_grid: None,
    };
    run(&opts("a", 20, None)).unwrap();
    run(&opts("b", 10, None)).unwrap();
    let ck = dir.join("b").join("checkpoint").join("latest.bin");
    let ck10 = dir.join("b10.bin");
    std::fs::copy(&ck, &ck10).unwrap();
    run(&opts("b", 10, Some(ck10))).unwrap();
    let a = std::fs::read(dir.join("a").join("checkpoint").join("latest.bin")).unwrap();
    let b = std::fs::read(&ck).unwrap();
    assert_eq!(a, b, "resumed state differs from the uninterrupted run");
    let ma = std::fs::read_to_string(dir.join("a/monitors/inletPressure.csv")).unwrap();
    let mb = std::fs::read_to_string(dir.join("b/monitors/inletPressure.csv")).unwrap();
    assert_eq!(ma, mb, "monitor rows differ after resume");
}
