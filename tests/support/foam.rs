//! Reader of the OpenFOAM side's written fields (eps_g, U) for the coupled validations: the
//! time folders of a (reconstructed) case in binary or ascii format, box cases only (the mesh is
//! the blockMesh grid of case.json, cells x-fastest as the native VTK).

use super::{position, Vtk};
use std::path::Path;

/// Grid counts and spacing from the case.json generate_case.py wrote.
fn grid(case: &Path) -> ([usize; 3], f64) {
    let text = std::fs::read_to_string(case.join("case.json")).expect("case.json");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["kind"], "box", "field reader is for box cases");
    let c = v["cells"].as_array().unwrap();
    let n = |i: usize| c[i].as_u64().unwrap() as usize;
    ([n(0), n(1), n(2)], v["dx"].as_f64().unwrap())
}

/// The internal field of an OpenFOAM field file as `n * width` doubles.
fn internal_field(path: &Path, n: usize, width: usize) -> Vec<f64> {
    internal_values(path, Some(n), width)
}

/// The internal field of an OpenFOAM field file as `count * width` doubles, the cell count
/// `n` checked where given (a uniform field gives `n` copies, or one without `n`).
fn internal_values(path: &Path, n: Option<usize>, width: usize) -> Vec<f64> {
    let b = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let binary = position(&b, b"format      binary;", 0).is_some()
        || position(&b, b"format binary;", 0).is_some();
    let at = position(&b, b"internalField", 0).expect("internalField") + "internalField".len();
    let rest = String::from_utf8_lossy(&b[at..at + 200.min(b.len() - at)]).to_string();
    let word = rest.split_whitespace().next().unwrap();
    if word == "uniform" {
        let value: Vec<f64> = rest
            .split_once("uniform")
            .unwrap()
            .1
            .split(';')
            .next()
            .unwrap()
            .replace(['(', ')'], " ")
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect();
        assert_eq!(value.len(), width, "{}", path.display());
        return (0..n.unwrap_or(1)).flat_map(|_| value.clone()).collect();
    }
    assert_eq!(word, "nonuniform", "{}", path.display());
    let open = position(&b, b"(", at).unwrap();
    let count: usize = String::from_utf8_lossy(&b[at..open])
        .split_whitespace()
        .last()
        .unwrap()
        .parse()
        .unwrap();
    if let Some(n) = n {
        assert_eq!(count, n, "{}: {count} cells, grid has {n}", path.display());
    }
    let data = &b[open + 1..];
    if binary {
        (0..count * width)
            .map(|i| f64::from_le_bytes(data[8 * i..8 * i + 8].try_into().unwrap()))
            .collect()
    } else {
        let close = position(data, b"\n)", 0).unwrap();
        String::from_utf8_lossy(&data[..close])
            .replace(['(', ')'], " ")
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect()
    }
}

/// The time folders of `case` that hold eps_g and U (time > 0), in time order.
fn field_times(case: &Path) -> Vec<(f64, std::path::PathBuf)> {
    let mut times: Vec<(f64, std::path::PathBuf)> = std::fs::read_dir(case)
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            let t: f64 = p.file_name()?.to_str()?.parse().ok()?;
            (t > 0.0 && p.join("eps_g").exists() && p.join("U").exists()).then_some((t, p))
        })
        .collect();
    times.sort_by(|a, b| a.0.total_cmp(&b.0));
    times
}

/// The last written time of `case` (any mesh, cut cells included): (time s, eps_g per
/// OpenFOAM cell, U per cell m/s as 3 doubles each).
pub fn last_cell_fields(case: &Path) -> (f64, Vec<f64>, Vec<f64>) {
    let (t, p) = field_times(case)
        .pop()
        .unwrap_or_else(|| panic!("{}: no time folder with eps_g and U", case.display()));
    (
        t,
        internal_values(&p.join("eps_g"), None, 1),
        internal_values(&p.join("U"), None, 3),
    )
}

/// Every time folder of `case` that holds eps_g and U (time > 0), in time order.
pub fn time_fields(case: &Path) -> Vec<Vtk> {
    let (counts, dx) = grid(case);
    let n = counts.iter().product::<usize>();
    field_times(case)
        .into_iter()
        .map(|(t, p)| {
            let eps_g = internal_field(&p.join("eps_g"), n, 1);
            let u = internal_field(&p.join("U"), n, 3);
            Vtk {
                t,
                counts,
                dx,
                eps_g,
                u: u.chunks(3).map(|c| [c[0], c[1], c[2]]).collect(),
            }
        })
        .collect()
}

/// Runs `cmd` to the end and returns its stdout; panics with `what`, the exit status and both
/// outputs if it cannot start or fails.
pub fn run_command(cmd: &mut std::process::Command, what: &str) -> String {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("{what}: could not start: {e}"));
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{what} failed ({}):\n{stdout}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

/// A standalone (no DEM side) OpenFOAM case of `scene` in `case` for `np` ranks:
/// openfoam_case/generate_case.py, then scripts/openfoam_mesh.sh.
pub fn generate_and_mesh(root: &Path, scene: &Path, case: &Path, np: usize) {
    run_command(
        std::process::Command::new("python3")
            .arg(root.join("openfoam_case/generate_case.py"))
            .arg(scene)
            .arg(case)
            .args(["--np", &np.to_string()]),
        "generate_case.py",
    );
    run_command(
        std::process::Command::new(root.join("scripts/openfoam_mesh.sh")).arg(case),
        "openfoam_mesh.sh",
    );
}

/// `decomposePar -force` of `case` (for `np` > 1 ranks; nothing for 1).
pub fn decompose(root: &Path, case: &Path, np: usize) {
    if np > 1 {
        run_command(
            std::process::Command::new(root.join("scripts/openfoam_run.sh"))
                .args(["decomposePar", "-force", "-case"])
                .arg(case),
            "decomposePar",
        );
    }
}

/// Runs jetbedFoam on `case`, serial or `mpirun -np np ... -parallel`, and returns its log;
/// panics unless it finished (the log's `End`).
pub fn run_jetbedfoam(root: &Path, case: &Path, np: usize) -> String {
    let of = root.join("scripts/openfoam_run.sh");
    let log = if np > 1 {
        run_command(
            std::process::Command::new(&of)
                .args([
                    "mpirun",
                    "-np",
                    &np.to_string(),
                    "jetbedFoam",
                    "-parallel",
                    "-case",
                ])
                .arg(case),
            "mpirun jetbedFoam",
        )
    } else {
        run_command(
            std::process::Command::new(&of)
                .args(["jetbedFoam", "-case"])
                .arg(case),
            "jetbedFoam",
        )
    };
    assert!(log.contains("End"), "jetbedFoam did not finish:\n{log}");
    log
}
