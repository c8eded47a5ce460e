//! The OpenFOAM side of `jetbed bench fluid --openfoam`: the benchmark grid's case generated
//! (or reused) and meshed, jetbedFoam run for the native run's steps, and its timing, tap
//! pressure, centreline probes and mesh size read back.

use anyhow::Result;
use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

/// Figures of one jetbedFoam run of the benchmark case.
pub(super) struct OpenFoamRun {
    /// Wall time of the timed steps (s), from the arrival of each step's ExecutionTime line.
    pub(super) wall_s: f64,
    /// The same steps' CPU time of rank 0 (s), from the ExecutionTime values.
    pub(super) cpu_s: f64,
    /// Steps found in the log.
    pub(super) steps_logged: usize,
    /// Timed steps.
    pub(super) steps_timed: usize,
    /// Simulated time of the timed steps (s).
    pub(super) timed_sim_s: f64,
    /// Tap pressure after the last step (Pa).
    pub(super) tap_pressure: Option<f64>,
    /// Probe velocities after the last step (m/s), in probe order.
    pub(super) probes: Vec<Option<[f64; 3]>>,
    /// Cells of the OpenFOAM mesh (checkMesh).
    pub(super) mesh_cells: Option<usize>,
    /// Meshing wall time of this run (s), 0 when the cached mesh was used.
    pub(super) mesh_s: f64,
}

/// Runs a shell command from the repository root, output appended to `log`.
fn sh(root: &Path, log: &Path, cmd: &[&str]) -> Result<()> {
    let f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(log)?;
    let st = Command::new(cmd[0])
        .args(&cmd[1..])
        .current_dir(root)
        .stdout(Stdio::from(f.try_clone()?))
        .stderr(Stdio::from(f))
        .status()?;
    anyhow::ensure!(
        st.success(),
        "{} failed ({st}); see {}",
        cmd.join(" "),
        log.display()
    );
    Ok(())
}

/// The files of one benchmark case and the commands run on them.
struct BenchCase {
    /// The repository root (the scripts' working folder).
    root: PathBuf,
    /// The case folder.
    dir: PathBuf,
    /// The scene the case is generated from.
    scene_path: PathBuf,
    /// The log of the set-up, generation and meshing commands.
    log: PathBuf,
    /// The centreline probe points, one `x y z` line each (m).
    probes_path: PathBuf,
    /// MPI ranks.
    np: usize,
}

impl BenchCase {
    /// `generate_case.py SCENE CASE --np N`, plus `extra` options.
    fn generate(&self, extra: &[&str]) -> Result<()> {
        let (sp, dp, np) = (
            self.scene_path.to_string_lossy(),
            self.dir.to_string_lossy(),
            self.np.to_string(),
        );
        let mut args = vec![
            "python3",
            "openfoam_case/generate_case.py",
            &*sp,
            &*dp,
            "--np",
            &*np,
        ];
        args.extend_from_slice(extra);
        sh(&self.root, &self.log, &args)
    }

    /// Generates and meshes the case unless its mesh was made from the same `scene` minus its
    /// time keys (recorded in `bench_mesh.key`); returns the meshing wall time (s), 0 when the
    /// mesh was reused.
    fn mesh(&self, scene: &str) -> Result<f64> {
        // the mesh depends on the grid, geometry and ranks only: the scene minus its time keys
        let key: String = scene
            .lines()
            .filter(|l| {
                !(l.starts_with("end_time")
                    || l.starts_with("dt ")
                    || l.starts_with("max_courant")
                    || l.starts_with("write_interval"))
            })
            .collect::<Vec<_>>()
            .join("\n");
        let key_path = self.dir.join("bench_mesh.key");
        if std::fs::read_to_string(&key_path).ok().as_deref() == Some(key.as_str()) {
            return Ok(0.0);
        }
        if self.dir.exists() {
            std::fs::remove_dir_all(&self.dir)?;
        }
        eprintln!(
            "openfoam: generating and meshing {} (log {})",
            self.dir.display(),
            self.log.display()
        );
        let t0 = Instant::now();
        self.generate(&[])?;
        let (dp, np) = (self.dir.to_string_lossy(), self.np.to_string());
        sh(
            &self.root,
            &self.log,
            &["scripts/openfoam_mesh.sh", &dp, &np],
        )?;
        let mesh_s = t0.elapsed().as_secs_f64();
        std::fs::write(&key_path, &key)?;
        Ok(mesh_s)
    }

    /// Writes this run's controlDict (the mesh is kept), the centreline probes and: with
    /// `own_dt` false the fixed step `b.dt` (s), monitors evaluated and written every `total`
    /// steps (the last only); with `own_dt` the Courant-limited step (the scene's maxCo)
    /// starting at `b.dt`, the monitors evaluated at `b.t_end` only.
    fn control(&self, b: &fluid::bench::FluidBench, total: usize, own_dt: bool) -> Result<()> {
        let probes_path = &self.probes_path;
        let pts: String = b
            .centreline
            .iter()
            .map(|p| format!("{:.9e} {:.9e} {:.9e}\n", p.point[0], p.point[1], p.point[2]))
            .collect();
        std::fs::write(probes_path, pts)?;
        let (dt_s, every_s, end_s) = (
            format!("{:.12e}", b.dt),
            total.to_string(),
            format!("{:.12e}", b.t_end),
        );
        let pp = probes_path.to_string_lossy().to_string();
        let (step_key, monitor_key, monitor) = if own_dt {
            ("--initial-dt", "--monitor-time", &end_s)
        } else {
            ("--fixed-dt", "--monitor-every", &every_s)
        };
        self.generate(&[
            "--control-only",
            step_key,
            &dt_s,
            monitor_key,
            monitor,
            "--probes",
            &pp,
        ])
    }

    /// Removes earlier results: time folders t > 0, processor folders, postProcessing.
    fn clear_results(&self) -> Result<()> {
        for e in std::fs::read_dir(&self.dir)? {
            let e = e?;
            let name = e.file_name().to_string_lossy().to_string();
            let is_time = name.parse::<f64>().map(|t| t > 0.0).unwrap_or(false);
            if is_time || name.starts_with("processor") || name == "postProcessing" {
                std::fs::remove_dir_all(e.path())?;
            }
        }
        Ok(())
    }

    /// Runs jetbedFoam (decomposed over `np` ranks when np > 1), its output in `log.bench`
    /// (`what`: the run's length, for the message); returns, per logged step, when its
    /// ExecutionTime line arrived, the value it gave (rank 0's CPU time, s) and the step's end
    /// time (its `Time =` line, s).
    fn solve(&self, what: &str) -> Result<Vec<Stamp>> {
        let (dp, np) = (self.dir.to_string_lossy(), self.np.to_string());
        let mut cmd = Command::new(self.root.join("scripts/openfoam_run.sh"));
        if self.np > 1 {
            sh(
                &self.root,
                &self.log,
                &[
                    "scripts/openfoam_run.sh",
                    "decomposePar",
                    "-force",
                    "-case",
                    &dp,
                ],
            )?;
            cmd.args([
                "mpirun",
                "-np",
                &np,
                "jetbedFoam",
                "-parallel",
                "-case",
                &dp,
            ]);
        } else {
            cmd.args(["jetbedFoam", "-case", &dp]);
        }
        eprintln!(
            "openfoam: jetbedFoam, {what} on {} rank(s) (log {}/log.bench)",
            self.np,
            self.dir.display()
        );
        let mut child = cmd
            .current_dir(&self.root)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()?;
        let stderr = child.stderr.take();
        let errt = std::thread::spawn(move || {
            let mut s = String::new();
            if let Some(mut e) = stderr {
                let _ = std::io::Read::read_to_string(&mut e, &mut s);
            }
            s
        });
        let out = child.stdout.take().expect("piped stdout");
        let mut text = String::new();
        let mut stamps: Vec<Stamp> = vec![];
        let mut sim_t = f64::NAN;
        let first_number = |rest: &str| {
            rest.split_whitespace()
                .next()
                .and_then(|v| v.parse::<f64>().ok())
        };
        for line in std::io::BufReader::new(out).lines() {
            let line = line?;
            let l = line.trim_start();
            if let Some(t) = l.strip_prefix("Time = ").and_then(first_number) {
                sim_t = t;
            } else if let Some(v) = l.strip_prefix("ExecutionTime = ").and_then(first_number) {
                stamps.push(Stamp {
                    at: Instant::now(),
                    cpu_s: v,
                    sim_t,
                });
            }
            text += &line;
            text.push('\n');
        }
        let st = child.wait()?;
        let err = errt.join().unwrap_or_default();
        std::fs::write(
            self.dir.join("log.bench"),
            format!("{text}\n--- stderr ---\n{err}"),
        )?;
        anyhow::ensure!(
            st.success(),
            "jetbedFoam failed ({st}); see {}/log.bench",
            self.dir.display()
        );
        Ok(stamps)
    }
}

/// One logged jetbedFoam step.
struct Stamp {
    /// When its ExecutionTime line arrived.
    at: Instant,
    /// Rank 0's CPU time at its end (s).
    cpu_s: f64,
    /// Simulated time at its end (s).
    sim_t: f64,
}

/// The timed steps of a run, as indices `(first, last)` into its stamps: with `own_dt` false
/// steps `warmup` to `warmup + steps - 1` (0-based); with `own_dt` the steps that start at or
/// after `t_warm` (s) except the last step of the run; `None` if fewer steps were logged.
fn timed_span(
    stamps: &[Stamp],
    own_dt: bool,
    warmup: usize,
    steps: usize,
    t_warm: f64,
) -> Option<(usize, usize)> {
    if !own_dt {
        return (warmup >= 1 && stamps.len() >= warmup + steps)
            .then_some((warmup, warmup + steps - 1));
    }
    let last = stamps.len().checked_sub(2)?;
    let first = (1..=last).find(|&k| stamps[k - 1].sim_t >= t_warm * (1.0 - 1e-9))?;
    Some((first, last))
}

/// The last data line of a function-object output, split at white space.
fn last_values(p: PathBuf) -> Option<Vec<String>> {
    let t = std::fs::read_to_string(p).ok()?;
    let l = last_data_line(&t)?;
    Some(l.split_whitespace().map(str::to_string).collect())
}

/// The last line of `t` that is neither a comment nor blank.
fn last_data_line(t: &str) -> Option<&str> {
    t.lines()
        .rev()
        .find(|l| !l.starts_with('#') && !l.trim().is_empty())
}

/// The velocities (m/s) at the last step of the `n` centreline probes of a probes file `U`
/// (header "# Probe i (x y z)" per probe found, data "t (ux uy uz) ..."); none for a probe the
/// file lacks.
fn probe_velocities(dir: &Path, n: usize) -> Vec<Option<[f64; 3]>> {
    let mut probes = vec![None; n];
    let Ok(t) = std::fs::read_to_string(dir.join("postProcessing/jetProbes/0/U")) else {
        return probes;
    };
    let mut ids = vec![];
    for l in t.lines() {
        if let Some(r) = l.strip_prefix("# Probe ") {
            if let Some(i) = r
                .split_whitespace()
                .next()
                .and_then(|v| v.parse::<usize>().ok())
            {
                ids.push(i);
            }
        }
    }
    if let Some(l) = last_data_line(&t) {
        let nums: Vec<f64> = l
            .replace(['(', ')'], " ")
            .split_whitespace()
            .filter_map(|v| v.parse().ok())
            .collect();
        for (q, &i) in ids.iter().enumerate() {
            if i < probes.len() && nums.len() > 3 * (q + 1) {
                probes[i] = Some([nums[1 + 3 * q], nums[2 + 3 * q], nums[3 + 3 * q]]);
            }
        }
    }
    probes
}

/// Cells of the mesh as checkMesh logged them.
fn mesh_cells(dir: &Path) -> Option<usize> {
    std::fs::read_to_string(dir.join("log.checkMesh"))
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.trim_start().starts_with("cells:"))
                .and_then(|l| l.split_whitespace().nth(1).and_then(|v| v.parse().ok()))
        })
}

/// Generates (or reuses) the OpenFOAM case of the benchmark grid, runs jetbedFoam with `np`
/// ranks to the native run's end time `b.t_end` and reads the timing and the probes: with
/// `own_dt` false `total` steps of the native run's fixed dt, timed over the steps after
/// `b.warmup`, the last one untimed; with `own_dt` OpenFOAM's Courant-limited step (the case's
/// maxCo, the first step `b.dt`), timed over the steps that start at or after `b.t_warm`,
/// the last one untimed.
pub(super) fn openfoam_side(
    case: &fluid::case::FluidCase,
    b: &fluid::bench::FluidBench,
    np: usize,
    total: usize,
    own_dt: bool,
) -> Result<OpenFoamRun> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let [nx, ny, nz] = b.counts;
    let base = root.join("target/bench/fluid_openfoam");
    std::fs::create_dir_all(&base)?;
    let name = format!("grid_{nx}x{ny}x{nz}_np{np}");
    let bc = BenchCase {
        dir: base.join(&name),
        scene_path: base.join(format!("{name}.toml")),
        log: base.join(format!("{name}.log")),
        probes_path: base.join(format!("{name}.probes")),
        root,
        np,
    };
    let _ = std::fs::remove_file(&bc.log);
    eprintln!(
        "openfoam: setup (scripts/setup_openfoam.sh, log {})",
        bc.log.display()
    );
    sh(&bc.root, &bc.log, &["scripts/setup_openfoam.sh"])?;
    // with its own step the scene's dt is OpenFOAM's largest step: the case's
    let scene = if own_dt {
        fluid::bench::openfoam_scene(case, case.dt, b.t_end, np)
    } else {
        fluid::bench::openfoam_scene(case, b.dt, b.dt * total as f64, np)
    };
    std::fs::write(&bc.scene_path, &scene)?;
    let mesh_s = bc.mesh(&scene)?;
    bc.control(b, total, own_dt)?;
    bc.clear_results()?;
    let what = if own_dt {
        format!("maxCo {} to t = {:.4e} s", case.max_courant, b.t_end)
    } else {
        format!("{total} steps")
    };
    let stamps = bc.solve(&what)?;
    let dir = &bc.dir;
    let Some((k0, k1)) = timed_span(&stamps, own_dt, b.warmup, b.steps, b.t_warm) else {
        anyhow::bail!(
            "jetbedFoam logged {} steps, too few for the timed span ({what}); see {}/log.bench",
            stamps.len(),
            dir.display()
        );
    };
    let wall_s = stamps[k1]
        .at
        .duration_since(stamps[k0 - 1].at)
        .as_secs_f64();
    let cpu_s = stamps[k1].cpu_s - stamps[k0 - 1].cpu_s;
    let tap_pressure = last_values(dir.join("postProcessing/pressureTap/0/volFieldValue.dat"))
        .and_then(|v| v.get(1).and_then(|x| x.parse().ok()));
    Ok(OpenFoamRun {
        wall_s,
        cpu_s,
        steps_logged: stamps.len(),
        steps_timed: k1 + 1 - k0,
        timed_sim_s: stamps[k1].sim_t - stamps[k0 - 1].sim_t,
        tap_pressure,
        probes: probe_velocities(dir, b.centreline.len()),
        mesh_cells: mesh_cells(dir),
        mesh_s,
    })
}
