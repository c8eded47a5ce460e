//! Per-particle fluid force: drag plus pressure-gradient force, with the drag split so either
//! side can treat it semi-implicitly.
//!
//! `F_d = V_p beta_p (u_g - u_p) = beta_vp u_g - beta_vp u_p` with `beta_vp = V_p beta_p` (kg/s).
//! A DEM integrator that treats drag implicitly in `u_p` uses `drag_explicit = beta_vp u_g` as a
//! known force and `beta_vp` as the coefficient of `-u_p`, which stays stable for particle
//! response times shorter than the step. The pressure force is `F_p = -V_p grad p` (Model A).

use super::{beta, DragInput, DragLaw};
use std::f64::consts::PI;

/// Gas and particle state at one particle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FluidForceInput {
    /// Particle diameter d_p (m).
    pub d_p: f64,
    /// Particle velocity u_p (m/s).
    pub u_p: [f64; 3],
    /// Gas velocity at the particle u_g (m/s).
    pub u_g: [f64; 3],
    /// Pressure gradient at the particle (Pa/m).
    pub grad_p: [f64; 3],
    /// Gas volume fraction at the particle (dimensionless, in (0, 1]).
    pub eps_g: f64,
    /// Gas density (kg/m^3).
    pub rho_g: f64,
    /// Gas viscosity (Pa s).
    pub mu_g: f64,
}

/// Fluid force on one particle.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FluidForce {
    /// beta_p of the drag law (kg/(m^3 s)); this is what deposition spreads onto the grid.
    pub beta_p: f64,
    /// `V_p beta_p`, the coefficient of `-u_p` in the drag (kg/s).
    pub beta_vp: f64,
    /// Explicit part of the drag, `V_p beta_p u_g` (N).
    pub drag_explicit: [f64; 3],
    /// Full drag at the current `u_p`, `V_p beta_p (u_g - u_p)` (N).
    pub drag: [f64; 3],
    /// Pressure-gradient force `-V_p grad p` (N).
    pub pressure: [f64; 3],
}

/// Fluid force on a coarse-grained parcel that stands for `beads` real beads (alpha^3 for a
/// parcel of diameter alpha d_p): the drag law is evaluated for one real bead (`input.d_p` is
/// the real bead's diameter, so Re and C_D are the bead's), and the bead's drag and pressure
/// forces are multiplied by `beads`. `beta_p` (per unit solid volume) is the bead's, so a
/// deposition of the parcel's volume `beads V_p` with it carries `beads V_p beta_p`, the drag of
/// all the beads. With `beads = 1` this is [`fluid_force`].
#[inline]
pub fn parcel_fluid_force(input: &FluidForceInput, law: &DragLaw, beads: f64) -> FluidForce {
    let f = fluid_force(input, law);
    let s = |v: [f64; 3]| [beads * v[0], beads * v[1], beads * v[2]];
    FluidForce {
        beta_p: f.beta_p,
        beta_vp: beads * f.beta_vp,
        drag_explicit: s(f.drag_explicit),
        drag: s(f.drag),
        pressure: s(f.pressure),
    }
}

/// Drag and pressure force on one particle under `law`.
#[inline]
pub fn fluid_force(input: &FluidForceInput, law: &DragLaw) -> FluidForce {
    let rel = [
        input.u_g[0] - input.u_p[0],
        input.u_g[1] - input.u_p[1],
        input.u_g[2] - input.u_p[2],
    ];
    let slip = (rel[0] * rel[0] + rel[1] * rel[1] + rel[2] * rel[2]).sqrt();
    let beta_p = beta(
        &DragInput {
            d_p: input.d_p,
            eps_g: input.eps_g,
            rho_g: input.rho_g,
            mu_g: input.mu_g,
            slip,
        },
        law,
    );
    let vp = PI * input.d_p * input.d_p * input.d_p / 6.0;
    let bv = vp * beta_p;
    FluidForce {
        beta_p,
        beta_vp: bv,
        drag_explicit: [bv * input.u_g[0], bv * input.u_g[1], bv * input.u_g[2]],
        drag: [bv * rel[0], bv * rel[1], bv * rel[2]],
        pressure: [
            -vp * input.grad_p[0],
            -vp * input.grad_p[1],
            -vp * input.grad_p[2],
        ],
    }
}
