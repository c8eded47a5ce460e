//! Mesh checks of the semicircular jet bed with real OpenFOAM (Debian's v1912 snappyHexMesh).
//!
//! Each check generates the case from `scenes/fluid_only/jetbed_paper.toml` with
//! `openfoam_case/generate_case.py`, meshes it with `scripts/openfoam_mesh.sh` (blockMesh,
//! snappyHexMesh, topoSet, createPatch, checkMesh) and measures it with our utility
//! `jetbedMeshReport`. The references are computed here from the paper's Table 1 and Sec. 3.3
//! (transcribed in reference/jetbed.toml), independently of the generator:
//!
//! * bed cross-section A = pi a b / 2 (half ellipse, a = W/2, b = D_mx), within 1 % (the
//!   paper's own acceptance; the first meshes measured 0.02 %). Checked on the inlet patch (the
//!   monitor's A_bed) and on every interior y layer away from the jets (layer volume / dx).
//! * fluid volume = A Ly (+ the EB ducts inside the domain), within 1 %.
//! * cell count against V / dx^3: cut cells count as one cell while holding 0.15-1.7 dx^3, and
//!   they are about perimeter / dx = 135 of the 2908 cells of a layer at 3.42 mm (4.6 %) and
//!   270 of 11600 at 1.71 mm (2.3 %), so the count may differ from V / dx^3 by up to that share:
//!   tolerance 5 %. All cells must be hexahedra (mergePatchFaces false, nSolveIter 0).
//! * EB inflow patch (a window of n x n faces, n = round(sqrt(pi/4) D_j / dx), at the duct's far
//!   end on the flat domain side) against pi D_j^2 / 4: those faces are exact grid faces, so the
//!   only difference is n dx against sqrt(pi/4) D_j (0.05 % at 1.71 and 3.42 mm). Tolerance 1 %.
//! * flow-jet patch (whole bed-wall faces at the jet position, normal within 45 deg of x)
//!   against n^2 dx^2 (= 4 dx^2 = pi D_j^2 / 4 at the paper's 1.71 mm): the face count must be
//!   n^2; the area comes in steps of whole snapped faces, and a face next to a castellation
//!   step of the curved wall is shrunk or stretched by snapping (measured: one face of
//!   0.73 dx^2 at 3.42 mm). Tolerance 30 % on the x-projected area; the boundary condition
//!   imposes the volumetric flow, so the jet's mass flow is exact whatever the area, and
//!   only its velocity carries this error.
//!
//! Every measured quantity is appended to `target/validation/results.csv`
//! (`case,quantity,reference,value,rel_error,wall_s`).
//!
//! The 3.42 mm meshes (885k background -> 558k cells, about 1-2 min of snappyHexMesh each on
//! one core) run in the normal `cargo test --release --test fluid_sides openfoam_mesh::`. The paper's
//! 1.71 mm mesh (7.08M -> ~4.47M cells, ~5 min with 2 MPI ranks, ~7 GiB) is ignored by default:
//!
//! ```text
//! CARGO_TARGET_DIR=target/openfoam-helper cargo test --release --test fluid_sides openfoam_mesh:: -- --ignored --nocapture
//! ```
//!
//! Needs root or sudo the first time (scripts/setup_openfoam.sh installs `openfoam` via apt).

use std::collections::HashMap;
use std::f64::consts::PI;

use crate::support::{record, root};
use std::path::PathBuf;
use std::process::Command;
use std::sync::Mutex;
use std::time::Instant;

/// Bed width W (m), paper Table 1.
const BED_WIDTH: f64 = 0.2858;
/// Bed maximum depth D_mx (m), paper Table 1.
const BED_MAX_DEPTH: f64 = 0.15169;
/// Jet diameter D_j (m), paper Table 1.
const JET_DIAMETER: f64 = 0.00386;
/// Domain height Ly (m), paper Sec. 3.3 (4 Lz, Lz = 16.416 cm).
const DOMAIN_HEIGHT: f64 = 0.65664;
/// Domain width Lx (m), paper Sec. 3.3 (2 Lz); the bed is centred at Lx / 2.
const DOMAIN_WIDTH: f64 = 0.32832;

/// Serialises the tests: meshing is memory- and CPU-heavy, and the machine is shared.
pub(crate) static SERIAL: Mutex<()> = Mutex::new(());

pub(crate) fn run(cmd: &mut Command, what: &str) -> String {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("{what}: could not start: {e}"));
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    if !out.status.success() {
        panic!("{what} failed ({}):\n{stdout}\n{stderr}", out.status);
    }
    print!("{stdout}");
    stdout
}

pub(crate) fn setup() {
    run(
        &mut Command::new(root().join("scripts/setup_openfoam.sh")),
        "scripts/setup_openfoam.sh",
    );
}

/// Parses `key = value` lines (numbers only) of jetbedMeshReport and mesh_stats.txt.
fn parse_kv(text: &str) -> HashMap<String, f64> {
    text.lines()
        .filter_map(|l| {
            let (k, v) = l.split_once(" = ")?;
            Some((k.trim().to_string(), v.trim().parse::<f64>().ok()?))
        })
        .collect()
}

struct Mesh {
    report: HashMap<String, f64>,
    stats: HashMap<String, f64>,
    wall_s: f64,
    case: PathBuf,
}

impl Mesh {
    fn get(&self, key: &str) -> f64 {
        *self
            .report
            .get(key)
            .unwrap_or_else(|| panic!("jetbedMeshReport of {} has no `{key}`", self.case.display()))
    }
}

fn mesh(dx: f64, jets: &str, np: usize) -> Mesh {
    let name = format!("test_mesh_{:.2}mm_{jets}", dx * 1e3).replace('.', "p");
    let case = root().join("target/openfoam/cases").join(name);
    run(
        Command::new("python3")
            .arg(root().join("openfoam_case/generate_case.py"))
            .arg(root().join("scenes/fluid_only/jetbed_paper.toml"))
            .arg(&case)
            .args([
                "--dx",
                &format!("{dx}"),
                "--jets",
                jets,
                "--np",
                &np.to_string(),
            ]),
        "generate_case.py",
    );
    let t0 = Instant::now();
    run(
        Command::new(root().join("scripts/openfoam_mesh.sh"))
            .arg(&case)
            .arg(np.to_string()),
        "scripts/openfoam_mesh.sh",
    );
    let wall_s = t0.elapsed().as_secs_f64();
    let report = parse_kv(&run(
        Command::new(root().join("scripts/openfoam_run.sh"))
            .arg("jetbedMeshReport")
            .arg("-case")
            .arg(&case),
        "jetbedMeshReport",
    ));
    let stats =
        parse_kv(&std::fs::read_to_string(case.join("mesh_stats.txt")).expect("mesh_stats.txt"));
    Mesh {
        report,
        stats,
        wall_s,
        case,
    }
}

/// The failures of one mesh's checks, each quantity printed and recorded as it is compared.
struct Checks<'a> {
    m: &'a Mesh,
    label: String,
    fails: Vec<String>,
}

impl Checks<'_> {
    /// Compares `value` with `reference` to the relative tolerance `tol`.
    fn cmp(&mut self, q: &str, reference: f64, value: f64, tol: f64) {
        let label = &self.label;
        let rel = (value - reference) / reference;
        println!("{label}: {q}: value {value:.6e}, reference {reference:.6e}, rel. error {rel:+.3e} (tolerance {tol:.1e})");
        record(label, q, reference, value, self.m.wall_s);
        if rel.abs() > tol || rel.is_nan() {
            self.fails.push(format!(
                "{q}: {value:.6e} vs {reference:.6e} (rel {rel:+.3e} > {tol:.1e})"
            ));
        }
    }

    /// Records `value` of quantity `q` against `reference` without a verdict.
    fn record(&self, q: &str, reference: f64, value: f64) {
        record(&self.label, q, reference, value, self.m.wall_s);
    }
}

/// Checks one mesh; returns the failures (all quantities are printed and recorded first).
fn check(dx: f64, jets: &str, np: usize) -> Vec<String> {
    let m = mesh(dx, jets, np);
    let mut c = Checks {
        m: &m,
        label: format!("openfoam_mesh_jetbed_{:.2}mm_{jets}_np{np}", dx * 1e3),
        fails: Vec::new(),
    };
    let n = ((PI / 4.0).sqrt() * JET_DIAMETER / dx).round().max(1.0);
    check_bed(&mut c, dx, jets, n);
    check_map_and_tap(&mut c);
    check_jets(&mut c, dx, jets, n);
    record_cost(&c);
    c.fails
}

/// The bed's cross-section (inlet, outlet, interior layers), its fluid volume and cells; the
/// jets are `n` x `n` cells of `dx` (m).
fn check_bed(c: &mut Checks, dx: f64, jets: &str, n: f64) {
    let m = c.m;
    let a = BED_WIDTH / 2.0;
    let b = BED_MAX_DEPTH;
    let area = PI * a * b / 2.0;
    c.cmp("bed_area_inlet_m2", area, m.get("patch.inlet.area"), 0.01);
    c.cmp("bed_area_outlet_m2", area, m.get("patch.outlet.area"), 0.01);
    // Interior layers: the jets' layers carry the duct's area as well, so for EB the extremes are
    // checked against the layer-mean of the plain bed only via min (never below the bed).
    c.cmp("bed_area_layer_min_m2", area, m.get("layer_area.min"), 0.01);
    if jets != "EB" {
        c.cmp("bed_area_layer_max_m2", area, m.get("layer_area.max"), 0.01);
    }
    // Volume: the bed prism, plus for EB the ducts from the domain side to the wall.
    let mut volume = area * DOMAIN_HEIGHT;
    if jets == "EB" {
        let m_duct = ((3.0 * 0.00171 / dx).round()).max(n + 1.0);
        // duct z range as laid out by the generator: window around the nearest node/centre of
        // z = 10 dx_paper, extended by (m - n) cells on the +z side; the duct runs from the domain
        // side to the wall, whose x varies by < 0.1 dx across it; use the duct's mid-depth.
        let z_axis = 0.0171;
        let u = z_axis / dx;
        let centre = if (n as i64) % 2 == 0 {
            u.round()
        } else {
            (u - 1e-9).ceil() - 0.5
        };
        let z0 = (centre - n / 2.0) * dx;
        let zmid = z0 + m_duct * dx / 2.0;
        let x_wall_from_side = DOMAIN_WIDTH / 2.0 - a * (1.0 - (zmid / b).powi(2)).sqrt();
        volume += 2.0 * (m_duct * dx).powi(2) * x_wall_from_side;
    }
    c.cmp("fluid_volume_m3", volume, m.get("volume.total"), 0.01);
    let cells = m.get("cells");
    c.cmp("cells_vs_volume_over_dx3", volume / dx.powi(3), cells, 0.05);
    if m.get("hex_cells") != cells {
        c.fails.push(format!(
            "{} of {cells} cells are not hexahedra",
            cells - m.get("hex_cells")
        ));
    }
}

/// The centroid map onto the coupling grid (recorded) and the pressure-tap zone (must hold
/// cells).
fn check_map_and_tap(c: &mut Checks) {
    let (m, label) = (c.m, &c.label);
    println!(
        "{label}: {} cells, volume {:.3}-{:.3} dx^3, centroid map: largest shift {:.3} dx, {} grid cells with several mesh cells",
        m.get("cells"),
        m.get("min_cell_volume_dx3"),
        m.get("max_cell_volume_dx3"),
        m.get("map.max_shift_dx"),
        m.get("map.grid_cells_with_several")
    );
    c.record(
        "map_grid_cells_with_several",
        0.0,
        m.get("map.grid_cells_with_several"),
    );
    c.record("map_max_centroid_shift_dx", 0.5, m.get("map.max_shift_dx"));
    let tap = m.get("zone.pressureTap.cells");
    println!(
        "{}: pressure tap zone: {tap} cells, {:.3e} m^3",
        c.label,
        m.get("zone.pressureTap.volume")
    );
    if tap < 1.0 {
        c.fails.push("pressure tap cellZone is empty".into());
    }
}

/// The jets: `n` x `n` faces of `dx` (m) each, and their inflow area.
fn check_jets(c: &mut Checks, dx: f64, jets: &str, n: f64) {
    let m = c.m;
    let jet_area = PI * JET_DIAMETER.powi(2) / 4.0;
    for side in ["jetLeft", "jetRight"] {
        let faces = m.get(&format!("patch.{side}.faces"));
        if faces != n * n {
            c.fails
                .push(format!("{side}: {faces} faces, expected {}", n * n));
        }
        match jets {
            "EB" => c.cmp(
                &format!("{side}_inflow_area_m2"),
                jet_area,
                m.get(&format!("patch.{side}.area")),
                0.01,
            ),
            "flow" => {
                c.cmp(
                    &format!("{side}_area_x_vs_n2dx2_m2"),
                    n * n * dx * dx,
                    m.get(&format!("patch.{side}.area_x")),
                    0.30,
                );
                c.record(
                    &format!("{side}_area_vs_jet_area_m2"),
                    jet_area,
                    m.get(&format!("patch.{side}.area")),
                );
            }
            _ => {}
        }
    }
}

/// The meshing cost: snappyHexMesh's wall time and peak memory (recorded).
fn record_cost(c: &Checks) {
    let m = c.m;
    let snappy = m
        .stats
        .get("snappyHexMesh_wall_s")
        .copied()
        .unwrap_or(f64::NAN);
    let mem = m
        .stats
        .get("snappyHexMesh_peak_rss_mib")
        .copied()
        .unwrap_or(f64::NAN);
    println!("{}: snappyHexMesh {snappy:.1} s, peak RSS {mem:.0} MiB (one process); whole meshing {:.1} s", c.label, m.wall_s);
    c.record("snappyHexMesh_wall_s", f64::NAN, snappy);
    c.record("snappyHexMesh_peak_rss_mib", f64::NAN, mem);
}

fn assert_ok(fails: Vec<String>) {
    assert!(
        fails.is_empty(),
        "mesh check failed:\n  {}",
        fails.join("\n  ")
    );
}

#[test]
fn jetbed_mesh_3p42mm_eb_jets() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    setup();
    assert_ok(check(0.00342, "EB", 1));
}

#[test]
fn jetbed_mesh_3p42mm_flow_jets() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    setup();
    assert_ok(check(0.00342, "flow", 1));
}

/// The paper's resolution, dx = 1.71 mm (192 x 384 x 96 background), 2 MPI ranks.
#[test]
#[ignore = "1.71 mm: ~5 min per jet model on an idle machine with 2 ranks (12-32 min measured under load), 7.4 GiB; run with -- --ignored"]
fn jetbed_mesh_1p71mm_paper() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    setup();
    let mut fails = check(0.00171, "EB", 2);
    fails.extend(check(0.00171, "flow", 2));
    assert_ok(fails);
}
