//! The resolved case: every value a fluid side needs from `[fluid]` (and the coupled cadence of
//! `[coupling]`), defaults filled in and derived values computed (jet layout, tap elevation,
//! OpenFOAM's inlet table), written as JSON for openfoam_case/generate_case.py, which reads it
//! instead of the scene and checks and derives nothing itself.

use crate::derived::JetLayout;
use crate::error::{field, positive, Result};
use crate::fluid::*;
use crate::Scene;
use serde::Serialize;

/// What the command line may change before resolving (`jetbed scene resolve --dx --jets --np`).
#[derive(Debug, Clone, Copy, Default)]
pub struct Overrides {
    /// Grid spacing, m: the domain is kept, the counts must come out whole.
    pub dx: Option<f64>,
    /// Jet model in place of `fluid.jets.model`.
    pub jets: Option<JetModel>,
    /// MPI ranks of OpenFOAM in place of `fluid.n_procs`.
    pub n_procs: Option<u32>,
}

/// One jet of the resolved case.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ResolvedJet {
    /// OpenFOAM patch name: `jetLeft` or `jetRight`.
    pub name: &'static str,
    /// -1 left wall, +1 right wall.
    pub side: i32,
    /// Nominal axis elevation from the scene, m.
    pub elevation: f64,
    /// Nominal axis depth from the scene, m.
    pub depth: f64,
    /// The layout on the grid (windows, ducts, snapped axis), m.
    #[serde(flatten)]
    pub layout: JetLayout,
}

/// The resolved case (SI units; field names as generate_case.py's `Case`).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ResolvedCase {
    /// `box` or `jet_bed`.
    pub kind: GeometryKind,
    /// Grid origin, m.
    pub origin: [f64; 3],
    /// Cell edge, m.
    pub dx: f64,
    /// Cells along x, y, z.
    pub cells: [usize; 3],
    /// Gas density, kg/m^3.
    pub rho: f64,
    /// Gas viscosity, Pa s.
    pub mu: f64,
    /// Superficial inflow velocity, m/s.
    pub inlet_velocity: f64,
    /// Gravity, m/s^2.
    pub gravity: [f64; 3],
    /// End time, s.
    pub end_time: f64,
    /// Largest time step, s.
    pub dt: f64,
    /// Courant number (OpenFOAM's maxCo).
    pub max_co: f64,
    /// Field output interval, s.
    pub write_interval: f64,
    /// Box side walls (`noSlip` / `slip`).
    pub side_walls: SideWalls,
    /// Box ends along y.
    pub y_ends: YEnds,
    /// Bed width W, m (0 for a box).
    pub width: f64,
    /// Bed depth D_mx, m (0 for a box).
    pub max_depth: f64,
    /// x of the bed's ellipse centre, m.
    pub bed_centre_x: f64,
    /// Jet model (`none` without jets).
    pub jet_model: JetModel,
    /// Jet diameter, m (0 without jets).
    pub jet_diameter: f64,
    /// Jet velocity, m/s (0 without jets).
    pub jet_velocity: f64,
    /// EB duct edge, m (0 without jets).
    pub duct_edge: f64,
    /// The jets on the grid (empty without jets).
    pub jets: Vec<ResolvedJet>,
    /// Window edge in cells (0 without jets).
    pub window_cells: i64,
    /// Duct edge in cells (0 without jets).
    pub duct_cells: i64,
    /// Pressure tap elevation y_DP, m (jet bed only).
    pub tap_elevation: Option<f64>,
    /// Fixed particle phase: eps_g (1 without `[fluid.fixed_bed]`).
    pub eps_g: f64,
    /// Fixed particle phase: beta, kg/(m^3 s).
    pub beta: f64,
    /// Fixed particle phase: u_p, m/s.
    pub u_p: [f64; 3],
    /// Imposed d(eps_g)/dt, 1/s.
    pub eps_rate: f64,
    /// OpenFOAM ranks.
    pub n_procs: u32,
    /// PIMPLE outer correctors.
    pub n_outer: u32,
    /// Pressure correctors.
    pub n_corr: u32,
    /// d(eps_g)/dt kept in continuity.
    pub voidage_rate: bool,
    /// OpenFOAM's inlet table (t s, U_s m/s), strictly increasing in t (empty: constant inflow).
    pub inlet_ramp: Vec<(f64, f64)>,
    /// Taylor-Green field (amplitude m/s, wavelength m), if any.
    pub taylor_green: Option<(f64, f64)>,
    /// Fluid steps between checkpoints of a coupled run.
    pub checkpoint_every: u64,
}

/// Applies `o` to the gas of a scene and checks the result again.
///
/// # Errors
/// [`crate::SceneError::Field`] for a spacing that does not divide the domain, and the checks of
/// [`FluidCase::validate`].
pub fn apply_overrides(case: &FluidCase, o: &Overrides) -> Result<FluidCase> {
    let mut c = case.clone();
    if let Some(dx) = o.dx {
        positive("--dx (m)", dx)?;
        for a in 0..3 {
            let n = c.grid.cells[a] as f64 * c.grid.dx / dx;
            if (n - n.round()).abs() > 1e-6 * n || n.round() < 1.0 {
                return Err(field(
                    "--dx (m)",
                    dx,
                    format!(
                        "a divisor of the domain length {} m along axis {a} ({n:.4} cells)",
                        c.grid.cells[a] as f64 * c.grid.dx
                    ),
                ));
            }
            c.grid.cells[a] = n.round() as usize;
        }
        c.grid.dx = dx;
    }
    if let Some(m) = o.jets {
        match &mut c.jets {
            Some(j) => j.model = m,
            None if m == JetModel::None => {}
            None => {
                return Err(field(
                    "--jets",
                    format!("{m:?}"),
                    "none: the scene has no [fluid.jets]",
                ))
            }
        }
    }
    if let Some(n) = o.n_procs {
        c.n_procs = Some(n);
    }
    c.validate()?;
    Ok(c)
}

/// OpenFOAM's inlet table of `[fluid.inlet_ramp]`: the scene's points, preceded (when the ramp
/// starts after t = 0) by (0, U_s) and, where the velocity jumps at t0, by (t0 (1 - 1e-9), U_s),
/// since the table needs strictly increasing times.
fn inlet_table(c: &FluidCase) -> Vec<(f64, f64)> {
    let Some(r) = &c.inlet_ramp else {
        return vec![];
    };
    let pts: Vec<(f64, f64)> = r
        .times
        .iter()
        .copied()
        .zip(r.velocities.iter().copied())
        .collect();
    let (t0, v0) = pts[0];
    let u = c.superficial_velocity;
    if t0 > 0.0 {
        let mut out = vec![(0.0, u)];
        if v0 != u {
            out.push((t0 * (1.0 - 1e-9), u));
        }
        out.extend(pts);
        out
    } else {
        pts
    }
}

/// OpenFOAM's mesh of a jet bed needs two background cells between the bed wall and the
/// domain's sides and back (snappyHexMesh cuts the wall into whole cells and keeps the cells
/// outside it); the native cut-cell grid needs only the wall inside the domain.
fn check_mesh_margins(c: &FluidCase) -> Result<()> {
    let (len, dx) = (c.domain_length(), c.grid.dx);
    let w = c.geometry.width.unwrap_or(0.0);
    let b = c.geometry.max_depth.unwrap_or(0.0);
    if w / 2.0 + 2.0 * dx > len[0] / 2.0 {
        return Err(field(
            "fluid.geometry.width (m)",
            w,
            format!(
                "(0, Lx - 4 dx] = (0, {}] for the OpenFOAM mesh (2 cells beside the wall)",
                len[0] - 4.0 * dx
            ),
        ));
    }
    if b + 2.0 * dx > len[2] {
        return Err(field(
            "fluid.geometry.max_depth (m)",
            b,
            format!(
                "(0, Lz - 2 dx] = (0, {}] for the OpenFOAM mesh (2 cells behind the wall)",
                len[2] - 2.0 * dx
            ),
        ));
    }
    Ok(())
}

/// The resolved case of `scene`'s gas with `o` applied.
///
/// # Errors
/// A scene without `[fluid]`, and the errors of [`apply_overrides`].
pub fn resolve(scene: &Scene, o: &Overrides) -> Result<ResolvedCase> {
    let c = apply_overrides(scene.fluid()?, o)?;
    let bed = c.geometry.kind == GeometryKind::JetBed;
    if bed {
        check_mesh_margins(&c)?;
    }
    let active = c.active_jets().cloned();
    let layout = c.jet_layout()?.unwrap_or_default();
    let jets: Vec<ResolvedJet> = match &active {
        Some(j) => layout
            .iter()
            .map(|l| ResolvedJet {
                name: if l.side < 0 { "jetLeft" } else { "jetRight" },
                side: l.side,
                elevation: if l.side < 0 {
                    j.left_elevation
                } else {
                    j.right_elevation
                },
                depth: j.depth,
                layout: *l,
            })
            .collect(),
        None => vec![],
    };
    let fb = c.fixed_bed.clone();
    Ok(ResolvedCase {
        kind: c.geometry.kind,
        origin: c.grid.origin,
        dx: c.grid.dx,
        cells: c.grid.cells,
        rho: c.density,
        mu: c.viscosity,
        inlet_velocity: c.superficial_velocity,
        gravity: c.gravity,
        end_time: c.end_time,
        dt: c.dt,
        max_co: c.max_courant,
        write_interval: c.write_interval(),
        side_walls: c.geometry.side_walls.unwrap_or_default(),
        y_ends: c.geometry.y_ends.unwrap_or_default(),
        width: c.geometry.width.unwrap_or(0.0),
        max_depth: c.geometry.max_depth.unwrap_or(0.0),
        bed_centre_x: c.bed_centre_x(),
        jet_model: c
            .jets
            .as_ref()
            .filter(|_| bed)
            .map_or(JetModel::None, |j| j.model),
        jet_diameter: active.as_ref().map_or(0.0, |j| j.diameter),
        jet_velocity: active.as_ref().map_or(0.0, |j| j.velocity),
        duct_edge: active
            .as_ref()
            .map_or(0.0, |j| j.duct_edge.unwrap_or(DEFAULT_DUCT_EDGE)),
        window_cells: layout.first().map_or(0, |l| l.window_cells),
        duct_cells: layout.first().map_or(0, |l| l.duct_cells),
        jets,
        tap_elevation: bed.then(|| c.tap_elevation()),
        eps_g: fb.as_ref().map_or(1.0, |f| f.eps_g),
        beta: fb.as_ref().map_or(0.0, |f| f.beta),
        u_p: fb.as_ref().map_or([0.0; 3], |f| f.u_p),
        eps_rate: fb.as_ref().and_then(|f| f.eps_rate).unwrap_or(0.0),
        n_procs: c.n_procs.unwrap_or(1),
        n_outer: c.n_outer_correctors.unwrap_or(1),
        n_corr: c.n_correctors.unwrap_or(2),
        voidage_rate: c
            .openfoam
            .as_ref()
            .and_then(|o| o.voidage_rate_in_continuity)
            .unwrap_or(true),
        inlet_ramp: inlet_table(&c),
        taylor_green: c.taylor_green.map(|t| (t.amplitude, t.wavelength)),
        checkpoint_every: scene.coupled_checkpoint_every(),
    })
}
