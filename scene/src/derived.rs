//! Values derived from `[fluid]`, computed here once for both fluid sides: the domain, the bed
//! centre, the jets snapped to the grid, the pressure-tap elevation, the output cadence.

use crate::error::{field, Result};
use crate::fluid::*;
use serde::Serialize;

/// Steps between a standalone native run's checkpoints when `fluid.native.checkpoint_every` is
/// absent.
pub const DEFAULT_NATIVE_CHECKPOINT_EVERY: u64 = 1000;

/// A jet snapped to the grid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct JetLayout {
    /// -1 left wall (duct to x = origin), +1 right wall.
    pub side: i32,
    /// Inflow window along y, m.
    pub window_y: (f64, f64),
    /// Inflow window along z, m.
    pub window_z: (f64, f64),
    /// Duct extent along y, m.
    pub duct_y: (f64, f64),
    /// Duct extent along z, m.
    pub duct_z: (f64, f64),
    /// The snapped jet axis (y, z), m: the window's centre.
    pub axis: (f64, f64),
    /// Window edge in cells n = max(1, round(sqrt(pi/4) D_j / dx)).
    pub window_cells: i64,
    /// Duct edge in cells m = max(round(duct_edge / dx), n + 1).
    pub duct_cells: i64,
}

impl FluidCase {
    /// |g|, m/s^2.
    pub fn gravity_magnitude(&self) -> f64 {
        self.gravity.iter().map(|x| x * x).sum::<f64>().sqrt()
    }

    /// Domain lengths along x, y, z, m.
    pub fn domain_length(&self) -> [f64; 3] {
        let g = &self.grid;
        [0, 1, 2].map(|a| g.dx * g.cells[a] as f64)
    }

    /// x of the jet bed's ellipse centre (the middle of the domain), m.
    pub fn bed_centre_x(&self) -> f64 {
        self.grid.origin[0] + 0.5 * self.domain_length()[0]
    }

    /// Field output interval, s: `write_interval`, or `end_time` when absent.
    pub fn write_interval(&self) -> f64 {
        self.write_interval.unwrap_or(self.end_time)
    }

    /// The pressure tap's elevation y_DP, m: `fluid.monitors.pressure_tap_elevation`, or the
    /// middle of the domain's height when `[fluid.monitors]` is absent.
    pub fn tap_elevation(&self) -> f64 {
        self.monitors
            .as_ref()
            .map_or(self.grid.origin[1] + 0.5 * self.domain_length()[1], |m| {
                m.pressure_tap_elevation
            })
    }

    /// Steps between a standalone native run's checkpoints.
    pub fn native_checkpoint_every(&self) -> u64 {
        self.native
            .as_ref()
            .and_then(|n| n.checkpoint_every)
            .unwrap_or(DEFAULT_NATIVE_CHECKPOINT_EVERY)
    }

    /// The jets in use: `[fluid.jets]` of a jet bed with a model other than `none`.
    pub fn active_jets(&self) -> Option<&JetCase> {
        self.jets
            .as_ref()
            .filter(|j| j.model != JetModel::None && self.geometry.kind == GeometryKind::JetBed)
    }

    /// The jets snapped to the grid (left, then right), or `None` without active jets.
    ///
    /// # Errors
    /// As [`layout_jets`].
    pub fn jet_layout(&self) -> Result<Option<Vec<JetLayout>>> {
        let Some(j) = self.active_jets() else {
            return Ok(None);
        };
        let depth = self.geometry.max_depth.unwrap_or(0.0);
        layout_jets(
            j,
            self.grid.origin,
            self.grid.dx,
            self.domain_length(),
            depth,
        )
        .map(Some)
    }
}

/// Snaps the jets to the grid: an n x n window (n = round(sqrt(pi/4) D_j / dx)) centred on a
/// node (n even: the nearest, ties away from zero) or a cell centre (n odd: the nearest, a tie
/// to the lower one), a duct of m = max(round(duct_edge/dx), n + 1) cells on grid planes
/// containing it. `origin`, `dx`, `len` (m) are the grid's; `depth` is the bed's D_mx, m.
///
/// # Errors
/// [`crate::SceneError::Field`] for a duct that would touch the front plane, reach past half
/// the bed depth, or leave the domain in y.
pub fn layout_jets(
    j: &JetCase,
    origin: [f64; 3],
    dx: f64,
    len: [f64; 3],
    depth: f64,
) -> Result<Vec<JetLayout>> {
    let n = ((std::f64::consts::PI / 4.0).sqrt() * j.diameter / dx)
        .round()
        .max(1.0) as i64;
    let m = ((j.duct_edge.unwrap_or(DEFAULT_DUCT_EDGE) / dx + 1e-9).round() as i64).max(n + 1);
    let snap = |v: f64, o0: f64| {
        let u = (v - o0) / dx;
        let centre = if n % 2 == 0 {
            u.round()
        } else {
            (u - 1e-9).ceil() - 0.5
        };
        let w0 = o0 + (centre - n as f64 / 2.0) * dx;
        let d0 = w0 - ((m - n) / 2) as f64 * dx;
        (
            o0 + centre * dx,
            (w0, w0 + n as f64 * dx),
            (d0, d0 + m as f64 * dx),
        )
    };
    let mut out = vec![];
    for (side, elev, key) in [
        (-1, j.left_elevation, "fluid.jets.left_elevation (m)"),
        (1, j.right_elevation, "fluid.jets.right_elevation (m)"),
    ] {
        let (ay, wy, dy) = snap(elev, origin[1]);
        let (az, wz, dz) = snap(j.depth, origin[2]);
        if dz.0 < dx {
            return Err(field(
                "fluid.jets.depth (m)",
                j.depth,
                format!(
                    ">= {} (the duct of {m} cells must not touch the front plane)",
                    (m as f64 / 2.0 + 1.0) * dx
                ),
            ));
        }
        if dz.1 > 0.5 * depth {
            return Err(field(
                "fluid.jets.depth (m)",
                j.depth,
                format!("<= half the bed depth ({}) with its duct", 0.5 * depth),
            ));
        }
        if !(origin[1] + 2.0 * dx <= dy.0 && dy.1 <= origin[1] + len[1] - 2.0 * dx) {
            return Err(field(
                key,
                elev,
                "inside the domain with its duct, 2 dx from its ends",
            ));
        }
        out.push(JetLayout {
            side,
            window_y: wy,
            window_z: wz,
            duct_y: dy,
            duct_z: dz,
            axis: (ay, az),
            window_cells: n,
            duct_cells: m,
        });
    }
    Ok(out)
}
