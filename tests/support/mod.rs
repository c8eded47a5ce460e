//! Shared helpers of the coupled validations (tests/validation/native_*.rs with the Rust-native
//! fluid side, tests/validation/openfoam_*.rs with the OpenFOAM side): run a scene through
//! `scripts/run_coupled.sh --fluid SIDE --force`, read the fluid side's monitors and fields
//! (native VTK or OpenFOAM time folders), append to target/validation/results.csv. The checks
//! themselves live in the submodules, one per validation, so both fluid sides run the same
//! check against the same reference.
#![allow(dead_code)]

pub mod beads;
pub mod ergun;
pub mod fluidized;
pub mod foam;
pub mod in_process;
pub mod network;
pub mod resume;
pub mod settling;
pub mod spectrum;
pub mod standalone;
pub mod umf;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

pub use beads::{D_P, G, RHO_P};

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Which fluid side a coupled run uses (`run_coupled.sh --fluid`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fluid {
    /// The Rust-native solver (fluid/).
    Native,
    /// Our OpenFOAM solver jetbedFoam (openfoam_case/).
    OpenFoam,
}

impl Fluid {
    /// The `--fluid` argument.
    pub fn arg(self) -> &'static str {
        match self {
            Fluid::Native => "native",
            Fluid::OpenFoam => "openfoam",
        }
    }

    /// Prefix of the results.csv case names.
    pub fn case_prefix(self) -> &'static str {
        match self {
            Fluid::Native => "coupled_native",
            Fluid::OpenFoam => "coupled_openfoam",
        }
    }
}

/// Runs `scenes/validation/SCENE.toml` through the launch script under the run name
/// `val_SCENE_SIDE` (a renamed copy of the scene in target/validation/scenes, so the two fluid
/// sides' runs do not overwrite each other); returns the run folder and the wall time (s).
/// Panics with the script's output if it fails. With `JETBED_REUSE_RUNS` set, a finished run
/// of that name is checked again without running it (wall time NaN).
pub fn run_scene(scene: &str, fluid: Fluid) -> (PathBuf, f64) {
    run_scene_with(scene, fluid, &[])
}

/// A copy of `scenes/validation/SCENE.toml` (named `val_SCENE`) renamed to `name`, written as
/// target/validation/scenes/NAME.toml; returns its path.
pub fn renamed_scene(scene: &str, name: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join(format!("scenes/validation/{scene}.toml")))
        .expect("validation scene");
    let dir = root().join("target/validation/scenes");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, renamed(&text, &format!("val_{scene}"), name)).unwrap();
    path
}

/// Scene `text`, named `old`, renamed `name` through the toml crate (panics on another name).
pub fn renamed(text: &str, old: &str, name: &str) -> String {
    let mut t: toml::Table = text.parse().expect("scene TOML");
    assert_eq!(
        t.get("name").and_then(toml::Value::as_str),
        Some(old),
        "the scene is not named {old}"
    );
    t.insert("name".into(), toml::Value::String(name.into()));
    toml::to_string(&t).expect("TOML text")
}

/// As [`run_scene`] with extra launch-script arguments (e.g. `--np 2`).
pub fn run_scene_with(scene: &str, fluid: Fluid, extra: &[&str]) -> (PathBuf, f64) {
    let name = format!("val_{scene}_{}", fluid.arg());
    let path = renamed_scene(scene, &name);
    run_named(&path, &name, fluid, extra)
}

/// Runs the scene file `path`, named `name`, with fluid side `fluid` and the launch arguments
/// `extra`, asserting it succeeded; returns its run folder and wall time (s).
pub fn run_named(path: &Path, name: &str, fluid: Fluid, extra: &[&str]) -> (PathBuf, f64) {
    let run = root().join("target/runs").join(name);
    if std::env::var_os("JETBED_REUSE_RUNS").is_some() && run.join("summary.txt").exists() {
        // development aid: re-check a finished run's outputs without running it again
        println!(
            "JETBED_REUSE_RUNS: reusing the finished run {}",
            run.display()
        );
        return (run, f64::NAN);
    }
    let l = launch(path, fluid, extra);
    assert!(l.ok, "run_coupled.sh failed:\n{}", l.text);
    (run, l.wall_s)
}

/// How `scripts/run_coupled.sh` ended.
pub struct Launch {
    /// Whether it exited with status 0.
    pub ok: bool,
    /// Its stdout and stderr.
    pub text: String,
    /// Wall time, s.
    pub wall_s: f64,
}

/// Runs the scene file `path` through `scripts/run_coupled.sh --fluid SIDE --force` (and
/// `extra`), printing its output; a failed run is returned, not a panic.
pub fn launch(path: &Path, fluid: Fluid, extra: &[&str]) -> Launch {
    let t0 = Instant::now();
    let out = Command::new("bash")
        .current_dir(root())
        .arg("scripts/run_coupled.sh")
        .arg(path)
        .args(["--fluid", fluid.arg(), "--force"])
        .args(extra)
        .output()
        .expect("bash scripts/run_coupled.sh");
    let wall_s = t0.elapsed().as_secs_f64();
    let text = format!(
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    println!("{text}");
    Launch {
        ok: out.status.success(),
        text,
        wall_s,
    }
}

/// (time, value) pairs of column `col` of a monitor CSV (time: the first column).
pub fn series(path: &Path, col: &str) -> Vec<(f64, f64)> {
    series_xy(path, None, col)
}

/// (x, y) pairs of columns `x` (the first column if `None`) and `y` of a numeric CSV.
pub fn series_xy(path: &Path, x: Option<&str>, y: &str) -> Vec<(f64, f64)> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let column = |name: &str| head.iter().position(|h| *h == name).expect(name);
    let (i, k) = (x.map_or(0, column), column(y));
    lines
        .filter(|l| !l.is_empty())
        .map(|l| {
            let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (f[i], f[k])
        })
        .collect()
}

/// Inlet-plane minus outlet-plane pressure (Pa) per monitor time.
pub fn bed_pressure_drop(run: &Path) -> Vec<(f64, f64)> {
    let m = run.join("fluid/monitors");
    let pin = series(&m.join("inletPressure.csv"), "areaAverage(p)");
    let pout = series(&m.join("outletPressure.csv"), "areaAverage(p)");
    assert_eq!(pin.len(), pout.len());
    pin.iter()
        .zip(&pout)
        .map(|(a, b)| {
            assert_eq!(a.0, b.0);
            (a.0, a.1 - b.1)
        })
        .collect()
}

/// Mean of the values with t0 <= t <= t1 (panics if none).
pub fn mean_between(s: &[(f64, f64)], t0: f64, t1: f64) -> f64 {
    let v: Vec<f64> = s
        .iter()
        .filter(|(t, _)| *t >= t0 - 1e-12 && *t <= t1 + 1e-12)
        .map(|p| p.1)
        .collect();
    assert!(!v.is_empty(), "no samples in [{t0}, {t1}]");
    v.iter().sum::<f64>() / v.len() as f64
}

/// A fluid VTK file (legacy binary STRUCTURED_POINTS written by fluid/src/output.rs).
pub struct Vtk {
    pub t: f64,
    pub counts: [usize; 3],
    pub dx: f64,
    pub eps_g: Vec<f64>,
    pub u: Vec<[f64; 3]>,
}

/// Offset of the first `needle` in `hay` at or after `from`.
pub fn position(hay: &[u8], needle: &[u8], from: usize) -> Option<usize> {
    hay[from..]
        .windows(needle.len())
        .position(|w| w == needle)
        .map(|p| p + from)
}

fn find(hay: &[u8], needle: &[u8]) -> usize {
    position(hay, needle, 0)
        .unwrap_or_else(|| panic!("{} not in VTK", String::from_utf8_lossy(needle)))
}

/// The text after `key` in a VTK header, up to the end of its line.
fn header_value<'a>(head: &'a str, key: &str) -> &'a str {
    head.split(key)
        .nth(1)
        .unwrap_or_else(|| panic!("{key} not in the VTK header"))
        .lines()
        .next()
        .unwrap()
}

pub fn read_vtk(path: &Path) -> Vtk {
    let b = std::fs::read(path).unwrap();
    let head = String::from_utf8_lossy(&b[..find(&b, b"CELL_DATA")]).to_string();
    let first = |key: &str| -> f64 {
        header_value(&head, key)
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    let t = first("t = ");
    let dims: Vec<usize> = header_value(&head, "DIMENSIONS ")
        .split(' ')
        .map(|x| x.parse::<usize>().unwrap() - 1)
        .collect();
    let dx = first("SPACING ");
    let n = dims.iter().product::<usize>();
    let f64s = |tag: &[u8], m: usize| -> Vec<f64> {
        let s = find(&b, tag) + tag.len();
        (0..n * m)
            .map(|i| f64::from_be_bytes(b[s + 8 * i..s + 8 * i + 8].try_into().unwrap()))
            .collect()
    };
    let eps_g = f64s(b"SCALARS eps_g double 1\nLOOKUP_TABLE default\n", 1);
    let uu = f64s(b"VECTORS U double\n", 3);
    Vtk {
        t,
        counts: [dims[0], dims[1], dims[2]],
        dx,
        eps_g,
        u: uu.chunks(3).map(|c| [c[0], c[1], c[2]]).collect(),
    }
}

/// All fluid VTK files of a run, in time order.
pub fn vtk_files(run: &Path) -> Vec<Vtk> {
    let mut p: Vec<PathBuf> = std::fs::read_dir(run.join("fluid/vtk"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    p.sort();
    p.iter().map(|x| read_vtk(x)).collect()
}

/// The fluid fields a run wrote, in time order, from either side (native VTK files or
/// OpenFOAM time folders; box cases only, where the OpenFOAM cells are the grid cells in the
/// same x-fastest order).
pub fn field_files(run: &Path, fluid: Fluid) -> Vec<Vtk> {
    match fluid {
        Fluid::Native => vtk_files(run),
        Fluid::OpenFoam => foam::time_fields(&run.join("fluid")),
    }
}

/// The written fields at time `t` (s); panics if none.
pub fn field_at(fields: &[Vtk], t: f64) -> &Vtk {
    fields
        .iter()
        .find(|v| (v.t - t).abs() < 1e-6)
        .unwrap_or_else(|| panic!("no fluid fields written at t = {t}"))
}

/// Horizontal (x-z) mean of eps_g per y layer (box geometry: every cell is fluid).
pub fn layer_voidage(v: &Vtk) -> Vec<f64> {
    let [nx, ny, nz] = v.counts;
    (0..ny)
        .map(|j| {
            let mut s = 0.0;
            for k in 0..nz {
                for i in 0..nx {
                    s += v.eps_g[i + nx * (j + ny * k)];
                }
            }
            s / (nx * nz) as f64
        })
        .collect()
}

/// Wen & Yu (1966) drag coefficient of Model A (kg/m^3/s) for gas density `rho_g` (kg/m^3),
/// viscosity `mu_g` (Pa s), voidage `eps` and slip speed `slip` (m/s), sphericity 1, written out
/// from the published formula (not taken from the coupling crate):
/// Re = eps rho_g d |u| / mu_g, C_D = 24/Re (1 + 0.15 Re^0.687) (Re < 1000, else 0.44),
/// beta_p = 3/4 C_D eps rho_g |u| eps^-2.65 / d.
pub fn wen_yu_beta(rho_g: f64, mu_g: f64, eps: f64, slip: f64) -> f64 {
    wen_yu_beta_d(D_P, rho_g, mu_g, eps, slip)
}

/// As [`wen_yu_beta`] with the drag diameter `d` (m) in place of d_p (a calibrated sphericity
/// psi gives d = psi d_p).
pub fn wen_yu_beta_d(d: f64, rho_g: f64, mu_g: f64, eps: f64, slip: f64) -> f64 {
    let re = eps * rho_g * d * slip / mu_g;
    let cd = if re < 1000.0 {
        24.0 / re * (1.0 + 0.15 * re.powf(0.687))
    } else {
        0.44
    };
    0.75 * cd * eps * rho_g * slip * eps.powf(-2.65) / d
}

/// Bisection for the root of a function increasing in x on [lo, hi].
pub fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    assert!(f(lo) < 0.0 && f(hi) > 0.0, "root not bracketed");
    for _ in 0..200 {
        let m = 0.5 * (lo + hi);
        if f(m) > 0.0 {
            hi = m;
        } else {
            lo = m;
        }
    }
    0.5 * (lo + hi)
}

/// Appends `case,quantity,reference,value,rel_error,wall_s` to target/validation/results.csv
/// (header written if the file is new); one write per line, O_APPEND, so concurrent writers
/// do not interleave.
pub fn record(case: &str, quantity: &str, reference: f64, value: f64, wall_s: f64) {
    let dir = root().join("target/validation");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("results.csv");
    if let Ok(mut f) = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&path)
    {
        f.write_all(b"case,quantity,reference,value,rel_error,wall_s\n")
            .unwrap();
    }
    let rel = if reference != 0.0 {
        (value - reference) / reference
    } else {
        f64::NAN
    };
    let line = format!("{case},{quantity},{reference:.6e},{value:.6e},{rel:.4e},{wall_s:.1}\n");
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(&path)
        .unwrap();
    f.write_all(line.as_bytes()).unwrap();
}
