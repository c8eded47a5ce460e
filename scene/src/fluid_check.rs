//! The allowed ranges of `[fluid]`, checked once for both fluid sides. Where the two sides'
//! readers used to differ, the stricter, physically meaningful limit is kept (docs/architecture.md,
//! "The scene").

use crate::error::{field, finite3, nonneg, positive, within, Result};
use crate::fluid::*;

impl FluidCase {
    /// Checks every value of the table against its allowed range, and the keys that depend on
    /// each other (geometry kind, periodic ends, jets, tap, Taylor-Green field).
    ///
    /// # Errors
    /// [`crate::SceneError::Field`] naming the first offending key, its value and the range.
    pub fn validate(&self) -> Result<()> {
        positive("fluid.density (kg/m^3)", self.density)?;
        positive("fluid.viscosity (Pa s)", self.viscosity)?;
        nonneg(
            "fluid.superficial_velocity (m/s)",
            self.superficial_velocity,
        )?;
        finite3("fluid.gravity (m/s^2)", self.gravity)?;
        positive("fluid.end_time (s)", self.end_time)?;
        positive("fluid.dt (s)", self.dt)?;
        if !(self.max_courant > 0.0 && self.max_courant <= 1.0) {
            return Err(field(
                "fluid.max_courant",
                self.max_courant,
                "(0, 1] (fraction of the explicit advection limit)",
            ));
        }
        if let Some(w) = self.write_interval {
            positive("fluid.write_interval (s)", w)?;
        }
        for (key, v, hi) in [
            ("fluid.n_outer_correctors", self.n_outer_correctors, 50),
            ("fluid.n_correctors", self.n_correctors, 10),
            ("fluid.n_procs", self.n_procs, 256),
        ] {
            if let Some(v) = v {
                if !(1..=hi).contains(&v) {
                    return Err(field(key, v, format!("1..={hi}")));
                }
            }
        }
        self.check_grid()?;
        self.check_tables()?;
        match self.geometry.kind {
            GeometryKind::Box => self.check_box()?,
            GeometryKind::JetBed => self.check_jet_bed()?,
        }
        Ok(())
    }

    fn check_grid(&self) -> Result<()> {
        let g = &self.grid;
        finite3("fluid.grid.origin (m)", g.origin)?;
        positive("fluid.grid.dx (m)", g.dx)?;
        for (a, &c) in g.cells.iter().enumerate() {
            if c < 1 {
                return Err(field(format!("fluid.grid.cells[{a}]"), c, ">= 1"));
            }
        }
        Ok(())
    }

    fn check_tables(&self) -> Result<()> {
        if let Some(r) = &self.inlet_ramp {
            r.validate()?;
        }
        if let Some(f) = &self.fixed_bed {
            within("fluid.fixed_bed.eps_g", f.eps_g, 0.2, 1.0)?;
            nonneg("fluid.fixed_bed.beta (kg/(m^3 s))", f.beta)?;
            finite3("fluid.fixed_bed.u_p (m/s)", f.u_p)?;
            if let Some(r) = f.eps_rate {
                within("fluid.fixed_bed.eps_rate (1/s)", r, -10.0, 10.0)?;
            }
        }
        if let Some(n) = &self.native {
            if n.checkpoint_every == Some(0) {
                return Err(field("fluid.native.checkpoint_every", 0, ">= 1"));
            }
            if let Some(t) = n.pressure_tolerance {
                if !(t > 0.0 && t < 1.0) {
                    return Err(field("fluid.native.pressure_tolerance", t, "(0, 1)"));
                }
            }
            if n.limiter.is_some() && n.advection == Some(AdvectionScheme::Upwind) {
                return Err(field(
                    "fluid.native.limiter",
                    format!("{:?}", n.limiter.unwrap_or_default()),
                    "only with fluid.native.advection = \"tvd\"",
                ));
            }
            // courant_number: its range is the scheme's positivity limit, checked by the solver
        }
        if let Some(tg) = &self.taylor_green {
            tg.validate(self)?;
        }
        Ok(())
    }

    fn check_box(&self) -> Result<()> {
        let g = &self.geometry;
        for (key, v) in [
            ("fluid.geometry.width", g.width),
            ("fluid.geometry.max_depth", g.max_depth),
        ] {
            if let Some(v) = v {
                return Err(field(key, v, "only with fluid.geometry.kind = \"jet_bed\""));
            }
        }
        if self.jets.is_some() {
            return Err(field(
                "fluid.jets",
                "a table",
                "only with fluid.geometry.kind = \"jet_bed\"",
            ));
        }
        if g.y_ends == Some(YEnds::Periodic) {
            let why =
                "0 with fluid.geometry.y_ends = \"periodic\" (no inflow, no hydrostatic head)";
            if self.superficial_velocity != 0.0 {
                return Err(field(
                    "fluid.superficial_velocity (m/s)",
                    self.superficial_velocity,
                    why,
                ));
            }
            if self.gravity[1] != 0.0 {
                return Err(field("fluid.gravity[1] (m/s^2)", self.gravity[1], why));
            }
            if self.inlet_ramp.is_some() {
                return Err(field(
                    "fluid.inlet_ramp",
                    "a table",
                    "absent with fluid.geometry.y_ends = \"periodic\"",
                ));
            }
        }
        self.check_tap()
    }

    fn check_jet_bed(&self) -> Result<()> {
        let g = &self.geometry;
        let o = self.grid.origin;
        let len = self.domain_length();
        if g.side_walls.is_some() || g.y_ends.is_some() {
            return Err(field(
                "fluid.geometry.side_walls / y_ends",
                "set",
                "only with fluid.geometry.kind = \"box\"",
            ));
        }
        let w = g
            .width
            .ok_or_else(|| field("fluid.geometry.width (m)", "absent", "required for jet_bed"))?;
        let b = g.max_depth.ok_or_else(|| {
            field(
                "fluid.geometry.max_depth (m)",
                "absent",
                "required for jet_bed",
            )
        })?;
        if !(w > 0.0 && w < len[0]) {
            return Err(field(
                "fluid.geometry.width (m)",
                w,
                format!(
                    "(0, {}) (the domain width Lx: the wall inside the domain)",
                    len[0]
                ),
            ));
        }
        if o[2] != 0.0 {
            return Err(field(
                "fluid.grid.origin[2] (m)",
                o[2],
                "0 (the bed's front plane is z = 0)",
            ));
        }
        if !(b > 0.0 && b < len[2]) {
            return Err(field(
                "fluid.geometry.max_depth (m)",
                b,
                format!(
                    "(0, {}) (the domain depth Lz: the wall inside the domain)",
                    len[2]
                ),
            ));
        }
        if let Some(j) = &self.jets {
            positive("fluid.jets.diameter (m)", j.diameter)?;
            nonneg("fluid.jets.velocity (m/s)", j.velocity)?;
            if let Some(e) = j.duct_edge {
                positive("fluid.jets.duct_edge (m)", e)?;
            }
            for (key, v) in [
                ("fluid.jets.left_elevation (m)", j.left_elevation),
                ("fluid.jets.right_elevation (m)", j.right_elevation),
                ("fluid.jets.depth (m)", j.depth),
            ] {
                if !v.is_finite() {
                    return Err(field(key, v, "finite"));
                }
            }
        }
        self.jet_layout()?;
        self.check_tap()
    }

    /// The tap inside the domain; in a jet bed 2 dx from its ends (OpenFOAM's tap is a box of
    /// cells around it at the back wall).
    fn check_tap(&self) -> Result<()> {
        let Some(m) = &self.monitors else {
            return Ok(());
        };
        let margin = match self.geometry.kind {
            GeometryKind::JetBed => 2.0 * self.grid.dx,
            GeometryKind::Box => 0.0,
        };
        let (lo, hi) = (
            self.grid.origin[1] + margin,
            self.grid.origin[1] + self.domain_length()[1] - margin,
        );
        let y = m.pressure_tap_elevation;
        if !(y > lo && y < hi) {
            return Err(field(
                "fluid.monitors.pressure_tap_elevation (m)",
                y,
                format!("({lo}, {hi}): inside the domain (a jet bed: 2 dx from its ends)"),
            ));
        }
        Ok(())
    }
}

impl InletRampCase {
    /// Checks the table: equal non-empty lengths, times finite, >= 0 and strictly increasing,
    /// velocities finite and >= 0.
    ///
    /// # Errors
    /// [`crate::SceneError::Field`] naming the key.
    pub fn validate(&self) -> Result<()> {
        if self.times.is_empty() || self.times.len() != self.velocities.len() {
            return Err(field(
                "fluid.inlet_ramp.times (length)",
                self.times.len(),
                format!(
                    "at least 1 and equal to the length of fluid.inlet_ramp.velocities ({})",
                    self.velocities.len()
                ),
            ));
        }
        for (i, &t) in self.times.iter().enumerate() {
            if !(t.is_finite() && t >= 0.0 && (i == 0 || t > self.times[i - 1])) {
                return Err(field(
                    format!("fluid.inlet_ramp.times[{i}] (s)"),
                    t,
                    "finite, >= 0 and strictly increasing",
                ));
            }
        }
        for (i, &v) in self.velocities.iter().enumerate() {
            nonneg(&format!("fluid.inlet_ramp.velocities[{i}] (m/s)"), v)?;
        }
        Ok(())
    }
}

impl TaylorGreenCase {
    /// Checks the keys against the scene: positive finite amplitude and wavelength, a box
    /// column, and x and z lengths that are whole multiples of half the wavelength.
    ///
    /// # Errors
    /// [`crate::SceneError::Field`] naming the key and the allowed range.
    pub fn validate(&self, case: &FluidCase) -> Result<()> {
        positive("fluid.taylor_green.amplitude (m/s)", self.amplitude)?;
        positive("fluid.taylor_green.wavelength (m)", self.wavelength)?;
        if case.geometry.kind != GeometryKind::Box {
            return Err(field(
                "fluid.taylor_green (fluid.geometry.kind)",
                "jet_bed",
                "fluid.geometry.kind = \"box\" only",
            ));
        }
        let g = &case.grid;
        for (axis, name) in [(0, "x"), (2, "z")] {
            let halves = g.dx * g.cells[axis] as f64 / (0.5 * self.wavelength);
            if (halves - halves.round()).abs() > 1e-6 * halves.max(1.0) || halves.round() < 1.0 {
                return Err(field(
                    "fluid.taylor_green.wavelength (m)",
                    self.wavelength,
                    format!(
                        "2 L / m for a whole m >= 1, L = {} m the domain's {name} length (the side walls must lie on the vortex cells' edges)",
                        g.dx * g.cells[axis] as f64
                    ),
                ));
            }
        }
        Ok(())
    }
}
