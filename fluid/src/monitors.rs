//! Monitors, as the OpenFOAM side writes them (docs/openfoam.md, "Monitors"): pressure averaged
//! over the tap volume at the back wall, the inlet-plane pressure with the inlet area (the bed
//! cross-section), the outlet pressure, and the volume flows through inlet, outlet and jets.
//! Each monitor is one CSV file whose first column is `Time` (s), the header named as the
//! OpenFOAM function object's column (`volAverage(p)`, `Area`, `areaAverage(p)`, `sum(phi)`),
//! so `openfoam_case/monitors_to_csv.py`'s output and ours read alike. Pressures in Pa, areas in
//! m^2, flows in m^3/s.

use crate::error::{FluidError, Result};
use crate::solver::{FaceBc, Solver};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The pressure-tap volume: an axis-aligned box (m); cells whose centre lies inside it are
/// averaged with their fluid volume as weight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TapBox {
    /// Lower corner (m).
    pub lo: [f64; 3],
    /// Upper corner (m).
    pub hi: [f64; 3],
}

impl TapBox {
    /// The OpenFOAM side's tap at elevation `y` (m) on the back wall of a bed of depth `depth`
    /// (m) centred at `cx` (m), grid spacing `dx` (m): 5.13 x 5.13 x 3.42 mm (the paper's 3 x 3
    /// cells across, 2 deep at 1.71 mm), never smaller than one cell.
    pub fn back_wall(cx: f64, y: f64, depth: f64, dx: f64) -> Self {
        let h = (1.5 * 0.00171f64).max(0.75 * dx);
        let dz = (2.0 * 0.00171f64).max(1.5 * dx);
        Self {
            lo: [cx - h, y - h, depth - dz],
            hi: [cx + h, y + h, depth + dx],
        }
    }
}

/// Precomputed monitor selections.
#[derive(Debug, Clone)]
pub struct Monitors {
    tap_cells: Vec<(usize, f64)>,
}

impl Monitors {
    /// Selects the tap cells for a tap at elevation `tap_y` (m) on the back wall: the box of
    /// [`TapBox::back_wall`] at the deepest fluid point of the geometry in the mid-plane x = Lx/2.
    pub fn new(s: &Solver, tap_y: f64) -> Self {
        let g = &s.geom;
        let [nx, ny, nz] = g.counts;
        let cx = g.origin[0] + 0.5 * nx as f64 * g.dx;
        // deepest fluid z at the mid-plane, at the tap elevation
        let i = nx / 2;
        let j = (((tap_y - g.origin[1]) / g.dx).floor().max(0.0) as usize).min(ny - 1);
        let mut depth = g.origin[2];
        for k in 0..nz {
            let c = i + nx * (j + ny * k);
            if g.kappa[c] > 0.0 {
                depth = g.origin[2] + (k as f64 + g.kappa[c]) * g.dx;
            }
        }
        Self::with_box(s, TapBox::back_wall(cx, tap_y, depth, g.dx))
    }

    /// Selects the tap cells inside `tap` (at least one: the fluid cell nearest its centre).
    pub fn with_box(s: &Solver, tap: TapBox) -> Self {
        let g = &s.geom;
        let [nx, ny, _] = g.counts;
        let mut tap_cells = vec![];
        let mut best = (f64::INFINITY, 0usize);
        let centre = [
            0.5 * (tap.lo[0] + tap.hi[0]),
            0.5 * (tap.lo[1] + tap.hi[1]),
            0.5 * (tap.lo[2] + tap.hi[2]),
        ];
        for c in 0..g.n_cells() {
            if g.kappa[c] == 0.0 {
                continue;
            }
            let ijk = [c % nx, (c / nx) % ny, c / (nx * ny)];
            let x: Vec<f64> = (0..3)
                .map(|a| g.origin[a] + (ijk[a] as f64 + 0.5) * g.dx)
                .collect();
            if (0..3).all(|a| x[a] > tap.lo[a] && x[a] < tap.hi[a]) {
                tap_cells.push((c, g.kappa[c]));
            }
            let d: f64 = (0..3).map(|a| (x[a] - centre[a]).powi(2)).sum();
            if d < best.0 {
                best = (d, c);
            }
        }
        if tap_cells.is_empty() {
            tap_cells.push((best.1, g.kappa[best.1]));
        }
        Self { tap_cells }
    }

    /// Number of cells in the tap volume.
    pub fn tap_cell_count(&self) -> usize {
        self.tap_cells.len()
    }

    /// Fluid-volume-weighted mean pressure over the tap cells (Pa).
    pub fn tap_pressure(&self, s: &Solver) -> f64 {
        let (mut a, mut w) = (0.0, 0.0);
        for &(c, k) in &self.tap_cells {
            a += k * s.state.p[c];
            w += k;
        }
        a / w
    }

    /// Area-weighted mean pressure over the open faces of the side y = origin y (Pa): the face
    /// value `p_c - (dx/2) dp/dy` of the adjacent cell.
    pub fn inlet_pressure(&self, s: &Solver) -> f64 {
        side_pressure(s, 0).1
    }
}

/// (open area m^2, area-weighted face pressure Pa) of the low (`side` 0) or high (1) y side.
pub fn side_pressure(s: &Solver, side: usize) -> (f64, f64) {
    let g = &s.geom;
    let [nx, ny, nz] = g.counts;
    let gy = s.pressure_gradient(1);
    let j = if side == 0 { 0 } else { ny - 1 };
    let fj = if side == 0 { 0 } else { ny };
    let (mut a, mut pa) = (0.0, 0.0);
    for k in 0..nz {
        for i in 0..nx {
            let f = g.face(1, i, fj, k);
            let ap = g.aperture[1][f];
            if ap == 0.0 {
                continue;
            }
            let c = i + nx * (j + ny * k);
            let pf = if side == 0 {
                s.state.p[c] - 0.5 * g.dx * gy[c]
            } else if matches!(s.boundaries.sides[1][1], FaceBc::Outlet) {
                0.0
            } else {
                s.state.p[c] + 0.5 * g.dx * gy[c]
            };
            a += ap;
            pa += ap * pf;
        }
    }
    let area = a * g.dx * g.dx;
    (area, if a > 0.0 { pa / a } else { 0.0 })
}

/// Volume flow through a whole domain side (m^3/s), positive out of the domain.
pub fn side_flow(s: &Solver, axis: usize, side: usize) -> f64 {
    let g = &s.geom;
    let c = g.counts;
    let (t1, t2) = match axis {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    };
    let mut q = 0.0;
    for v in 0..c[t2] {
        for u in 0..c[t1] {
            let mut ijk = [0usize; 3];
            ijk[t1] = u;
            ijk[t2] = v;
            ijk[axis] = if side == 0 { 0 } else { c[axis] - 1 };
            let cell = ijk[0] + c[0] * (ijk[1] + c[1] * ijk[2]);
            let mut fq = ijk;
            fq[axis] += side;
            let f = g.face(axis, fq[0], fq[1], fq[2]);
            let ap = g.aperture[axis][f];
            let sign = if side == 1 { 1.0 } else { -1.0 };
            q += sign * s.state.eps[cell] * ap * g.dx * g.dx * s.state.uf[axis][f];
        }
    }
    q
}

/// Volume flow out through the top (y high side) (m^3/s).
pub fn outlet_flow(s: &Solver) -> f64 {
    side_flow(s, 1, 1)
}

/// CSV monitor files of a run (appending; a resumed run keeps the rows before its start time
/// and drops later ones, as monitors_to_csv.py does for OpenFOAM restarts).
#[derive(Debug)]
pub struct MonitorFiles {
    dir: PathBuf,
    files: Vec<(std::fs::File, PathBuf)>,
    mon: Monitors,
    jets: bool,
}

const NAMES: [(&str, &str); 5] = [
    ("pressureTap", "Time,volAverage(p)"),
    ("inletPressure", "Time,Area,areaAverage(p)"),
    ("outletPressure", "Time,Area,areaAverage(p)"),
    ("inletFlow", "Time,sum(phi)"),
    ("outletFlow", "Time,sum(phi)"),
];

impl MonitorFiles {
    /// Opens (creates) `dir/monitors/*.csv`. With `resume_t`, rows with Time > resume_t are
    /// dropped from existing files first.
    ///
    /// # Errors
    /// [`FluidError::Io`] if the folder or files cannot be written.
    pub fn open(dir: &Path, mon: Monitors, jets: bool, resume_t: Option<f64>) -> Result<Self> {
        let dir = dir.join("monitors");
        std::fs::create_dir_all(&dir).map_err(|e| io(&dir, e))?;
        let mut names: Vec<(&str, &str)> = NAMES.to_vec();
        if jets {
            names.push(("jetFlow", "Time,sum(phi)"));
        }
        let mut files = vec![];
        for (name, header) in names {
            let path = dir.join(format!("{name}.csv"));
            let mut keep = String::new();
            if let (Some(t0), Ok(old)) = (resume_t, std::fs::read_to_string(&path)) {
                for (ln, line) in old.lines().enumerate() {
                    let t = line.split(',').next().and_then(|v| v.parse::<f64>().ok());
                    if ln == 0 || t.is_some_and(|t| t <= t0 * (1.0 + 1e-12)) {
                        keep.push_str(line);
                        keep.push('\n');
                    }
                }
            } else {
                keep = format!("{header}\n");
            }
            std::fs::write(&path, keep).map_err(|e| io(&path, e))?;
            let f = std::fs::OpenOptions::new()
                .append(true)
                .open(&path)
                .map_err(|e| io(&path, e))?;
            files.push((f, path));
        }
        Ok(Self {
            dir,
            files,
            mon,
            jets,
        })
    }

    /// Folder of the CSV files.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Appends one row per monitor for the current state.
    ///
    /// # Errors
    /// [`FluidError::Io`] on a write failure.
    pub fn write(&mut self, s: &Solver) -> Result<()> {
        let t = s.state.t;
        let (ai, pi) = side_pressure(s, 0);
        let (ao, po) = side_pressure(s, 1);
        let mut rows = vec![
            format!("{t:.9e},{:.9e}", self.mon.tap_pressure(s)),
            format!("{t:.9e},{ai:.9e},{pi:.9e}"),
            format!("{t:.9e},{ao:.9e},{po:.9e}"),
            format!("{t:.9e},{:.9e}", side_flow(s, 1, 0)),
            format!("{t:.9e},{:.9e}", side_flow(s, 1, 1)),
        ];
        if self.jets {
            let q: f64 = s
                .boundaries
                .wall_inflows
                .iter()
                .map(|w| -w.flow)
                .sum::<f64>()
                + side_flow(s, 0, 0)
                + side_flow(s, 0, 1);
            rows.push(format!("{t:.9e},{q:.9e}"));
        }
        for ((f, p), r) in self.files.iter_mut().zip(rows) {
            writeln!(f, "{r}").map_err(|e| io(p, e))?;
        }
        Ok(())
    }
}

fn io(p: &Path, e: std::io::Error) -> FluidError {
    FluidError::Io {
        path: p.display().to_string(),
        source: e,
    }
}
