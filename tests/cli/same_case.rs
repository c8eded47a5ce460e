//! Both fluid sides build the same case from a scene: for every scene of the repository with
//! jets, the native solver's jet inflow windows, bed and tap position against what
//! openfoam_case/generate_case.py writes into the OpenFOAM case (topoSetDict's jet and tap
//! boxes, case.json's bed). Run at dx = 3.42 mm (twice the paper's spacing: a native build of
//! ~0.9M cells, an OpenFOAM case with the 2-cell margins its mesh needs), or at the scene's own
//! finer dx where its grid is small already (the mini jet bed, too narrow for 3.42 mm cells).
//! Tolerances: windows and tap 1e-10 m (the case files print 12 significant digits of values
//! below 0.7 m); the native tap box centre x and the bed's depth at the mid-plane 0.05 dx (the
//! cut-cell volume fraction of the column at the ellipse's vertex, where the wall is flat to
//! within its curvature, (dx)^2 / (2 R) ~ 0.01 dx); the inlet area 1e-3 relative against
//! pi W D_mx / 4 from case.json (the cut faces are exact for the piecewise-linear wall, the
//! chord error ~(dx/R)^2/12 ~ 5e-5). Flow-on-wall jets (the study's `*_flow_*` scenes) have no
//! window on the native side but inflow cells on the bed wall: each must lie inside one of the
//! OpenFOAM jet boxes (0.25 dx margin, the snapped faces' tolerance), and each box must hold one.

use super::root;
use fluid::case::CaseSolver;
use std::path::PathBuf;
use std::process::Command;

const DX: f64 = 0.00342;
/// Scenes with at most this many cells, of at most DX, are built at their own dx.
const SMALL_GRID: usize = 1_000_000;

fn jet_scenes() -> Vec<PathBuf> {
    let all = scene::files_under(&root().join("scenes")).unwrap();
    all.into_iter()
        .filter(|p| {
            scene::Scene::from_file(p)
                .ok()
                .and_then(|s| s.fluid)
                .is_some_and(|f| f.active_jets().is_some())
        })
        .collect()
}

/// The numbers of every `box (a b c) (d e f)` in `text`, in order.
fn boxes(text: &str) -> Vec<[f64; 6]> {
    text.split("box (")
        .skip(1)
        .map(|rest| {
            let end = rest.find(';').unwrap();
            let v: Vec<f64> = rest[..end]
                .replace(['(', ')'], " ")
                .split_whitespace()
                .map(|x| x.parse().unwrap())
                .collect();
            [v[0], v[1], v[2], v[3], v[4], v[5]]
        })
        .collect()
}

#[test]
fn native_and_openfoam_cases_agree_for_every_jet_scene() {
    let scenes = jet_scenes();
    // scenes/jetbed_marginal_eb.toml and the two fluid_only jet beds at least
    assert!(scenes.len() >= 3, "jet scenes: {scenes:?}");
    let out = root().join("target/test_same_case");
    for path in &scenes {
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        let s = scene::Scene::from_file(path).unwrap();
        let grid = &s.fluid().unwrap().grid;
        let small = grid.cells.iter().product::<usize>() <= SMALL_GRID && grid.dx <= DX;
        let dx = if small { grid.dx } else { DX };
        let o = scene::resolved::Overrides {
            dx: (!small).then_some(DX),
            ..Default::default()
        };
        let case = scene::resolved::apply_overrides(s.fluid().unwrap(), &o).unwrap();
        let native = case.build().unwrap();
        let dir = out.join(&name);
        let st = Command::new("python3")
            .arg(root().join("openfoam_case/generate_case.py"))
            .arg(path)
            .arg(&dir)
            .args(["--dx", &dx.to_string()])
            .env("JETBED", env!("CARGO_BIN_EXE_jetbed"))
            .status()
            .unwrap();
        assert!(st.success(), "generate_case.py {}", path.display());
        let topo = std::fs::read_to_string(dir.join("system/topoSetDict")).unwrap();
        let b = boxes(&topo);
        let eps = 0.25 * dx;
        let inflows = &native.boundaries.wall_inflows;
        if !inflows.is_empty() {
            // flow-on-wall jets: the tap box, then one box per jet selecting the bed-wall faces;
            // every native inflow cell's centre lies in a jet box (in y and z), and every box
            // holds at least one of them
            assert_eq!(b.len(), 3, "{name}: tap and two jet boxes, got {b:?}");
            let g = &native.geom;
            let centre = |cell: usize, axis: usize| {
                let (nx, ny) = (g.counts[0], g.counts[1]);
                let ijk = [cell % nx, (cell / nx) % ny, cell / (nx * ny)];
                g.origin[axis] + (ijk[axis] as f64 + 0.5) * g.dx
            };
            let inside = |f: &[f64; 6], cell: usize| {
                (1..3).all(|a| centre(cell, a) > f[a] - eps && centre(cell, a) < f[a + 3] + eps)
            };
            for w in inflows {
                assert!(
                    b[1..].iter().any(|f| inside(f, w.cell)),
                    "{name}: native inflow cell {} outside the OpenFOAM jet boxes {:?}",
                    w.cell,
                    &b[1..]
                );
            }
            for f in &b[1..] {
                assert!(
                    inflows.iter().any(|w| inside(f, w.cell)),
                    "{name}: OpenFOAM jet box {f:?} holds no native inflow cell"
                );
            }
        } else {
            // EB ducts: the tap box first, then one box per jet (left, right)
            assert_eq!(
                b.len(),
                1 + native.boundaries.patches.len(),
                "{name}: {b:?}"
            );
        }
        for (k, p) in native.boundaries.patches.iter().enumerate() {
            let f = b[1 + k];
            let foam = [f[1] - eps, f[2] - eps, f[4] + eps, f[5] + eps];
            let ours = [p.lo[0], p.lo[1], p.hi[0], p.hi[1]];
            for (a, c) in foam.iter().zip(ours) {
                assert!(
                    approx::abs_diff_eq!(*a, c, epsilon = 1e-10),
                    "{name} jet {k}: OpenFOAM window {foam:?}, native {ours:?}"
                );
            }
        }
        // the tap: box centred on (cx, y_DP), at the back wall
        let tap = b[0];
        let (tx, ty) = (0.5 * (tap[0] + tap[3]), 0.5 * (tap[1] + tap[4]));
        let g = &native.geom;
        let cx = g.origin[0] + 0.5 * g.counts[0] as f64 * g.dx;
        assert!(
            approx::abs_diff_eq!(tx, cx, epsilon = 0.05 * dx),
            "{name}: tap x {tx} vs native bed centre {cx}"
        );
        assert!(
            approx::abs_diff_eq!(ty, case.tap_elevation(), epsilon = 1e-10),
            "{name}: tap y {ty}"
        );
        // the bed: case.json's W and D_mx against the native cut cells
        let info: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("case.json")).unwrap()).unwrap();
        let (w, d) = (
            info["bed_width"].as_f64().unwrap(),
            info["bed_max_depth"].as_f64().unwrap(),
        );
        let [nx, ny, nz] = g.counts;
        let (i, j) = (nx / 2, ny / 2);
        let mut depth = 0.0;
        for k in 0..nz {
            let c = i + nx * (j + ny * k);
            if g.kappa[c] > 0.0 {
                depth = (k as f64 + g.kappa[c]) * g.dx;
            }
        }
        // i = nx/2 is the cell right of x = cx: its centre is dx/2 off the vertex
        let a = 0.5 * w;
        let xc = g.origin[0] + (i as f64 + 0.5) * g.dx - cx;
        let want = d * (1.0 - (xc / a).powi(2)).sqrt();
        assert!(
            approx::abs_diff_eq!(depth, want, epsilon = 0.05 * dx),
            "{name}: native depth {depth} vs {want}"
        );
        let area = native.geom.bottom_area();
        let exact = std::f64::consts::PI * a * d / 2.0;
        // Tolerance: 1e-3, or on a bed resolved by few cells the bound of the cut cells'
        // straight chords, whichever is larger. A chord of length h across a curve of radius
        // rho misses a segment of area h^3 / (12 rho); along the curved wall's length L that is
        // h^2 L / (12 rho) in all, bounded with the smallest radius of the ellipse,
        // rho_min = min(a^2 / d, d^2 / a). The paper's bed: 2.5e-5, so 1e-3 holds. Added after
        // scenes/validation/jet_extreme.toml (a 2.05 cm bed, 12 cells across) read 3.8e-3
        // against 1e-3; its bound is 6.6e-3.
        let (h, pi) = (g.dx, std::f64::consts::PI);
        // half the ellipse's perimeter (Ramanujan's first approximation)
        let half_perimeter = 0.5 * pi * (3.0 * (a + d) - ((3.0 * a + d) * (a + 3.0 * d)).sqrt());
        let rho_min = (a * a / d).min(d * d / a);
        let chords = h * h * half_perimeter / (12.0 * rho_min * exact);
        let tolerance = chords.max(1e-3);
        assert!(
            (area - exact).abs() / exact < tolerance,
            "{name}: inlet area {area} vs {exact} (tolerance {tolerance:.2e})"
        );
        println!("{name}: windows, tap and bed agree (depth {depth:.6} m, area {area:.6e} m^2)");
    }
}
