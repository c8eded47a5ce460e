//! The tiled and clipped bed, still at the softened spring k_s, brought to the overlaps of the
//! real spring k: in the settler with the scene's walls and the settler's small bead-bead
//! friction ([`SETTLE_FRICTION`]), the beads first settle under the full gravity g (the beads
//! next to the walls, whose neighbours were clipped, find their walls), then gravity is lowered
//! at a fixed rate, one e-fold per [`RAMP_PERIODS`] periods of the bed's estimated slowest mode,
//! from g to g k_s / k under a light global damping, and the bed comes to rest there. For linear
//! springs the static state depends on g / k alone, so the positions at rest under
//! (k_s, g k_s / k) carry the real overlaps of (k, g): the real law then starts in equilibrium.
//!
//! Why the small friction and not the scene's: a bed at rest whose tangential forces lie inside
//! the Coulomb cone of the small friction lies inside the wider cone of any larger friction, so
//! it is at rest under the scene's law as well; but the unload with the scene's friction
//! (0.2173) opens the contacts (bulk coordination 5.8 before, 4.7-4.8 after), with 0.05 it
//! keeps them (5.5, docs/packing.md).

use super::periodic::{
    slowest_mode, StageReport, DT_OMEGA, REST_KINETIC, REST_PERIODS, SETTLE_FRICTION,
    SETTLE_RESTITUTION,
};
use super::settler::{Settler, SettlerParams};
use super::spec::BedSpec;
use crate::vec3::*;
use crate::{DemError, Result};
use std::sync::atomic::{AtomicBool, Ordering};

/// Periods of the estimated slowest mode per e-fold of gravity (1 launches the bed off its
/// floor: floor load 0.95 at the end and a creeping bed in the real law; 2 keeps the floor load
/// within 6 % of the weight throughout, docs/packing.md).
pub const RAMP_PERIODS: f64 = 2.0;
/// Global damping while gravity is lowered, in units of the slowest mode's angular frequency:
/// light, so that its drag on the expanding bed stays a few per cent of the weight (at 1 the
/// drag alone held the rate at ~12 periods per e-fold).
pub const RAMP_DAMPING: f64 = 0.1;
/// At g k_s / k the bed is at rest when the walls carry its weight within this share and its
/// kinetic energy per bead is below [`REST_KINETIC`] m g k_s / k d...
const REST_LOAD: f64 = 0.002;
/// ...or after this many periods of the slowest mode (what is left is the real law's work in
/// [`super::relax`]).
const FINAL_PERIODS: f64 = 10.0;
/// Steps between checks of the unload.
const CHECK_EVERY: u64 = 50;

/// The unloaded bed: centres and the touching pairs with their tangential displacements.
pub struct Unloaded {
    /// Bead centres, m.
    pub x: Vec<Vec3>,
    /// Touching pairs (indices into `x`, i < j, sorted).
    pub pairs: Vec<[u32; 2]>,
    /// Tangential displacement of each pair, m: for linear springs the same under (k_s, g k_s / k)
    /// as under (k, g), so it is the real law's history.
    pub history: Vec<Vec3>,
}

/// The bed unloaded to the real spring's overlaps (see the module doc). `ks` is the softened
/// spring the block was settled with, `layers` the bed's height in diameters.
///
/// # Errors
/// A stop request ([`DemError::Stopped`]).
pub fn unload(
    spec: &BedSpec,
    x: Vec<Vec3>,
    ks: f64,
    layers: f64,
    report: StageReport,
    stop: Option<&AtomicBool>,
) -> Result<Unloaded> {
    let pp = &spec.coefficients.pp;
    let params = SettlerParams {
        diameter: spec.diameter,
        mass: spec.mass(),
        ks,
        kt_ratio: pp.kt / pp.kn,
        tangential_damping: pp.tangential_damping,
        restitution: SETTLE_RESTITUTION,
        period: None,
        walls: spec.walls.clone(),
    };
    let mut s = Settler::new(params, x, DT_OMEGA);
    s.friction = pp.friction.min(SETTLE_FRICTION);
    let omega1 = slowest_mode(ks, spec.mass(), layers);
    let period_steps = 2.0 * std::f64::consts::PI / omega1 / s.dt;
    let g = spec.gravity;
    let ratio = (ks / pp.kn).min(1.0);
    let efolds = -ratio.ln();
    let settle = (REST_PERIODS * period_steps).ceil() as u64;
    let ramp = (RAMP_PERIODS * efolds * period_steps).ceil() as u64;
    let rest = (FINAL_PERIODS * period_steps).ceil() as u64;
    let total = settle + ramp + rest;
    let stopped = || stop.is_some_and(|f| f.load(Ordering::Relaxed));
    let each = |k: u64| {
        report("unload", k, total);
        match stopped() {
            true => Err(DemError::Stopped),
            false => Ok(()),
        }
    };
    s.settle(g, omega1, REST_KINETIC, settle, each)?;
    // Gravity lowered as g exp(-k / (RAMP_PERIODS period_steps)) down to g k_s / k.
    let gf = g * ratio;
    for k in 0..ramp {
        let gk = (g * (-(k as f64) / (RAMP_PERIODS * period_steps)).exp()).max(gf);
        s.step(gk, RAMP_DAMPING * omega1);
        if k % CHECK_EVERY == 0 {
            each(settle + k)?;
        }
    }
    // At rest at g k_s / k (near-critical damping of the slowest mode).
    let (m, n) = (spec.mass(), s.x.len() as f64);
    for k in 0..rest {
        s.step(gf, omega1);
        if k % CHECK_EVERY == 0 {
            each(settle + ramp + k)?;
            let load = s.wall_load / (n * m * gf);
            if (load - 1.0).abs() < REST_LOAD
                && s.kinetic_per_bead() < REST_KINETIC * m * gf * spec.diameter
            {
                break;
            }
        }
    }
    let (pairs, history) = s.contacts();
    Ok(Unloaded {
        x: s.x,
        pairs,
        history,
    })
}
