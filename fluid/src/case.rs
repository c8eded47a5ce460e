//! Building the native solver from a scene's `[fluid]` table. The table, its defaults, its
//! checks and its derived values (jet layout, tap) are the `scene` crate's
//! ([`scene::fluid`], re-exported here); this module maps them onto the solver: geometry (level
//! sets, cut cells), boundary conditions, jets, the scheme choices and the initial field.
//!
//! Keys the native solver does not use: `n_outer_correctors`, `n_correctors` (PIMPLE loop counts
//! of OpenFOAM; the projection here is non-iterative), `n_procs` (the native solver uses the
//! rayon threads it is given) and `[fluid.openfoam]`. `max_courant` is the fraction of the
//! explicit scheme's positivity limit (for the default TVD advection the Courant number
//! `sum_a |u_a| dt / dx` is then at most `max_courant / 2`, see [`crate::solver::Advection`]);
//! `[fluid.native] courant_number` sets the native side's Courant number directly instead (up to
//! the scheme's limit, 0.5 with TVD), e.g. to match OpenFOAM's maxCo.

use crate::error::{out_of_range, Result};
use crate::geometry::{Geometry, LevelSet};
use crate::solver::{
    Advection, Boundaries, FaceBc, FluidParams, InflowPatch, Limiter, Solver, WallInflow,
};
use crate::viscous::ViscousMode;
pub use scene::fluid::*;
pub use scene::{layout_jets, JetLayout};

/// Relative residual tolerance of the pressure solve when `fluid.native.pressure_tolerance` is
/// absent.
pub const DEFAULT_PRESSURE_TOLERANCE: f64 = 1e-9;

/// The solver a `[fluid]` table describes (implemented for [`FluidCase`]).
pub trait CaseSolver {
    /// Solver parameters (gas properties, Courant fraction, largest step, tolerance).
    ///
    /// # Errors
    /// [`crate::FluidError::OutOfRange`] for a `fluid.native.courant_number` beyond the
    /// scheme's positivity limit.
    fn params(&self) -> Result<FluidParams>;
    /// Builds the solver: geometry (level sets, cut cells), boundary conditions, jets, schemes,
    /// initial field.
    ///
    /// # Errors
    /// [`crate::FluidError::OutOfRange`] naming the key for values the native side cannot
    /// take, geometry errors.
    fn build(&self) -> Result<Solver>;
    /// The advection scheme of `[fluid.native]` (the default TVD scheme without the table).
    fn advection(&self) -> Advection;
    /// The viscous treatment of `[fluid.native]` (auto without the table).
    fn viscous(&self) -> ViscousMode;
}

impl CaseSolver for FluidCase {
    fn params(&self) -> Result<FluidParams> {
        let cfl = match self.native.as_ref().and_then(|n| n.courant_number) {
            None => self.max_courant,
            Some(c) => {
                let f = self.advection().courant_factor();
                if !(c > 0.0 && c * f <= 1.0) {
                    return Err(out_of_range(
                        "fluid.native.courant_number",
                        c,
                        format!(
                            "(0, {}] (the positivity limit of the advection scheme)",
                            1.0 / f
                        ),
                    ));
                }
                c * f
            }
        };
        Ok(FluidParams {
            density: self.density,
            viscosity: self.viscosity,
            gravity: self.gravity,
            cfl,
            dt_max: self.dt,
            pressure_tolerance: self
                .native
                .as_ref()
                .and_then(|n| n.pressure_tolerance)
                .unwrap_or(DEFAULT_PRESSURE_TOLERANCE),
        })
    }

    fn build(&self) -> Result<Solver> {
        if let Some(r) = self.fixed_bed.as_ref().and_then(|f| f.eps_rate) {
            if r != 0.0 {
                return Err(out_of_range(
                    "fluid.fixed_bed.eps_rate (1/s)",
                    r,
                    "0 on the native side (an imposed d(eps_g)/dt is OpenFOAM's)",
                ));
            }
        }
        let mut s = match self.geometry.kind {
            GeometryKind::Box => build_box(self)?,
            GeometryKind::JetBed => build_jet_bed(self)?,
        };
        s.advection = self.advection();
        s.viscous = self.viscous();
        if let Some(tg) = &self.taylor_green {
            let eps = self.fixed_bed.as_ref().map_or(1.0, |f| f.eps_g);
            crate::initial::apply_taylor_green(tg, &mut s, self.superficial_velocity / eps);
        }
        Ok(s)
    }

    fn advection(&self) -> Advection {
        let n = self.native.clone().unwrap_or_default();
        match n.advection.unwrap_or_default() {
            AdvectionScheme::Upwind => Advection::Upwind,
            AdvectionScheme::Tvd => Advection::Tvd(match n.limiter.unwrap_or_default() {
                LimiterChoice::VanLeer => Limiter::VanLeer,
                LimiterChoice::Koren => Limiter::Koren,
                LimiterChoice::Minmod => Limiter::Minmod,
            }),
        }
    }

    fn viscous(&self) -> ViscousMode {
        match self
            .native
            .as_ref()
            .and_then(|n| n.viscous)
            .unwrap_or_default()
        {
            ViscousChoice::Auto => ViscousMode::Auto,
            ViscousChoice::Explicit => ViscousMode::Explicit,
            ViscousChoice::Implicit => ViscousMode::Implicit,
        }
    }
}

fn build_box(c: &FluidCase) -> Result<Solver> {
    let g = &c.grid;
    let inflow = FaceBc::Inflow(c.superficial_velocity);
    let wall = match c.geometry.side_walls.unwrap_or_default() {
        SideWalls::NoSlip => FaceBc::Wall,
        SideWalls::Slip => FaceBc::Slip,
    };
    let ends = match c.geometry.y_ends.unwrap_or_default() {
        YEnds::InflowOutlet => [inflow, FaceBc::Outlet],
        YEnds::Periodic => [FaceBc::Periodic; 2],
    };
    let geom = Geometry::new(&LevelSet::All, g.origin, g.dx, g.cells)?;
    Solver::new(
        geom,
        Boundaries {
            sides: [[wall, wall], ends, [wall, wall]],
            patches: vec![],
            wall_inflows: vec![],
        },
        c.params()?,
    )
}

fn build_jet_bed(c: &FluidCase) -> Result<Solver> {
    let g = &c.grid;
    let len = c.domain_length();
    // both present and in range: checked when the scene was read
    let w = c.geometry.width.unwrap_or_default();
    let b = c.geometry.max_depth.unwrap_or_default();
    let cx = c.bed_centre_x();
    let bed = LevelSet::EllipticCylinderY {
        cx,
        cz: 0.0,
        a: 0.5 * w,
        b,
    };
    let layout = c.jet_layout()?;
    let jets = c.active_jets().zip(layout.as_ref());
    let mut members = vec![bed];
    let mut patches = vec![];
    if let Some((j, l)) = jets.filter(|(j, _)| j.model == JetModel::Eb) {
        for jl in l {
            let (x0, x1) = if jl.side < 0 {
                (g.origin[0] - 10.0 * g.dx, cx)
            } else {
                (cx, g.origin[0] + len[0] + 10.0 * g.dx)
            };
            members.push(LevelSet::Box {
                lo: [x0, jl.duct_y.0, jl.duct_z.0],
                hi: [x1, jl.duct_y.1, jl.duct_z.1],
            });
            let area = (jl.window_y.1 - jl.window_y.0) * (jl.window_z.1 - jl.window_z.0);
            patches.push(InflowPatch {
                axis: 0,
                side: if jl.side < 0 { 0 } else { 1 },
                lo: [jl.window_y.0, jl.window_z.0],
                hi: [jl.window_y.1, jl.window_z.1],
                velocity: j.velocity * std::f64::consts::PI * j.diameter.powi(2) / 4.0 / area,
            });
        }
    }
    let ls = if members.len() == 1 {
        members.pop().unwrap()
    } else {
        LevelSet::Union(members)
    };
    let geom = Geometry::new(&ls, g.origin, g.dx, g.cells)?;
    let mut wall_inflows = vec![];
    if let Some((j, l)) = jets.filter(|(j, _)| j.model == JetModel::Flow) {
        for jl in l {
            wall_inflows.extend(flow_jet(&geom, jl, j, cx)?);
        }
    }
    let inflow = FaceBc::Inflow(c.superficial_velocity);
    Solver::new(
        geom,
        Boundaries {
            sides: [
                [FaceBc::Wall, FaceBc::Wall],
                [inflow, FaceBc::Outlet],
                [FaceBc::Wall, FaceBc::Wall],
            ],
            patches,
            wall_inflows,
        },
        c.params()?,
    )
}

/// The `flow` jet: the cut cells on the jet's side whose wall point lies in the window and whose
/// wall normal is within 45 degrees of x; the volume flow U_j pi D_j^2/4 enters through them in
/// proportion to their wall area projected on x, along +-x.
fn flow_jet(geom: &Geometry, jl: &JetLayout, j: &JetCase, cx: f64) -> Result<Vec<WallInflow>> {
    let [nx, ny, _] = geom.counts;
    let mut sel = vec![];
    for cc in &geom.cut {
        let c = cc.cell;
        let ijk = [c % nx, (c / nx) % ny, c / (nx * ny)];
        let x: Vec<f64> = (0..3)
            .map(|a| geom.origin[a] + (ijk[a] as f64 + 0.5) * geom.dx + cc.wall_point[a])
            .collect();
        let on_side = (x[0] - cx) * jl.side as f64 > 0.0;
        let facing = cc.normal[0] * (-jl.side as f64) > std::f64::consts::FRAC_1_SQRT_2;
        if on_side
            && facing
            && x[1] > jl.window_y.0
            && x[1] < jl.window_y.1
            && x[2] > jl.window_z.0
            && x[2] < jl.window_z.1
        {
            sel.push((c, cc.wall_area * cc.normal[0].abs()));
        }
    }
    let ax: f64 = sel.iter().map(|s| s.1).sum();
    if sel.is_empty() || ax <= 0.0 {
        return Err(out_of_range(
            "flow jet: wall cells in the window",
            0.0,
            ">= 1 (window misses the bed wall)",
        ));
    }
    let q = j.velocity * std::f64::consts::PI * j.diameter.powi(2) / 4.0;
    let u = q / ax;
    Ok(sel
        .into_iter()
        .map(|(c, a)| WallInflow {
            cell: c,
            flow: u * a,
            velocity: [-(jl.side as f64) * u, 0.0, 0.0],
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = r#"
[fluid]
superficial_velocity = 0.1
end_time = 1.0
dt = 1e-3
[fluid.grid]
origin = [0.0, 0.0, 0.0]
dx = 0.01
cells = [2, 4, 2]
[fluid.geometry]
kind = "box"
"#;

    #[test]
    fn inlet_ramp_interpolates_piecewise_linearly() {
        let c = FluidCase::from_str(&format!(
            "{BASE}[fluid.inlet_ramp]\ntimes = [0.2, 0.6, 0.8]\nvelocities = [0.0, 0.4, 0.2]\n"
        ))
        .unwrap();
        let r = c.inlet_ramp.clone().unwrap();
        c.build().unwrap();
        for (t, want) in [
            (0.1, 0.1),
            (0.2, 0.0),
            (0.4, 0.2),
            (0.6, 0.4),
            (0.7, 0.3),
            (2.0, 0.2),
        ] {
            let v = r.velocity(t, c.superficial_velocity);
            assert!(
                approx::abs_diff_eq!(v, want, epsilon = 1e-12),
                "t = {t}: {v} != {want}"
            );
        }
    }

    #[test]
    fn bad_inlet_ramps_are_rejected_naming_the_key() {
        for (ramp, key) in [
            ("times = [0.1, 0.1]\nvelocities = [0.0, 1.0]", "times[1]"),
            ("times = [0.1]\nvelocities = [0.0, 1.0]", "times (length)"),
            (
                "times = [0.1, 0.2]\nvelocities = [0.0, -1.0]",
                "velocities[1]",
            ),
            ("times = [-0.1]\nvelocities = [0.0]", "times[0]"),
        ] {
            let e = FluidCase::from_str(&format!("{BASE}[fluid.inlet_ramp]\n{ramp}\n"))
                .expect_err(ramp)
                .to_string();
            assert!(e.contains(key), "{e}");
        }
    }

    #[test]
    fn openfoam_table_is_accepted_and_its_keys_checked() {
        let c = FluidCase::from_str(&format!(
            "{BASE}[fluid.openfoam]\nvoidage_rate_in_continuity = false\n"
        ))
        .unwrap();
        assert_eq!(
            c.openfoam.as_ref().unwrap().voidage_rate_in_continuity,
            Some(false)
        );
        c.build().unwrap();
        let e = FluidCase::from_str(&format!("{BASE}[fluid.openfoam]\nvoidage_rate = false\n"))
            .expect_err("misspelt key")
            .to_string();
        assert!(e.contains("voidage_rate"), "{e}");
    }
}
