//! The tiled and clipped bed, still at the softened spring k_s, brought to the overlaps of the
//! real spring k without leaving rest: in the settler with the scene's walls and the scene's
//! bead-bead friction, the beads first come to rest under the full gravity g (the beads next to
//! the walls, whose neighbours were clipped, find their walls), then gravity is lowered
//! stepwise from g to g k_s / k, each time the bed is back at rest, with a global viscous damping near critical
//! for the bed's slowest mode. For linear springs the static state depends on g / k alone, so the
//! positions at rest under (k_s, g k_s / k) carry the real overlaps of (k, g): the real law then
//! starts in equilibrium. Friction makes the packing hyperstatic, so the quasi-static unload
//! converges (a frictionless packing at its jamming point does not, docs/packing.md).

use super::periodic::{
    slowest_mode, StageReport, DT_OMEGA, REST_KINETIC, REST_PERIODS, SETTLE_RESTITUTION,
};
use super::settler::{Settler, SettlerParams};
use super::spec::BedSpec;
use crate::vec3::*;
use crate::{DemError, Result};
use std::sync::atomic::{AtomicBool, Ordering};

/// Periods of the slowest mode per e-fold of gravity the unload may take at most.
const RAMP_PERIODS: f64 = 40.0;
/// While gravity is lowered, the walls carry the weight within this share.
const RAMP_LOAD: f64 = 0.05;
/// At g k_s / k the bed is at rest when the walls carry its weight within this share (a faster
/// ramp, 0.2, ends with beads lifted off by the lag of the expansion: at that gravity they take
/// sqrt(k / k_s) times longer to fall back than under g)...
const REST_LOAD: f64 = 0.002;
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

/// The bed at rest under the real spring (see the module doc). `ks` is the
/// softened spring the block was settled with, `layers` the bed's height in diameters.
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
    s.friction = std::env::var("DEM_BED_UNLOAD_MU")
        .ok()
        .map_or(pp.friction, |v| v.parse().unwrap());
    let trace = |s: &Settler, what: &str, gk: f64| {
        if std::env::var("DEM_BED_TRACE").is_ok() {
            let (z, nb) = super::measure::bulk_coordination_of(&s.x, spec);
            let load = s.wall_load / (s.x.len() as f64 * spec.mass() * gk);
            eprintln!("trace {what}: g {gk:.3e} bulk Z {z:.3} ({nb}) load {load:.4}");
        }
    };
    trace(&s, "tiled", spec.gravity);
    let omega1 = slowest_mode(ks, spec.mass(), layers);
    let period_steps = 2.0 * std::f64::consts::PI / omega1 / s.dt;
    let g = spec.gravity;
    let ratio = (ks / pp.kn).min(1.0);
    let efolds = -ratio.ln();
    let settle = (REST_PERIODS * period_steps).ceil() as u64;
    let ramp = (RAMP_PERIODS * efolds * period_steps).ceil() as u64;
    let total = settle + ramp;
    let stopped = || stop.is_some_and(|f| f.load(Ordering::Relaxed));
    s.settle(g, omega1, REST_KINETIC, settle, |k| {
        report("unload", k, total);
        match stopped() {
            true => Err(DemError::Stopped),
            false => Ok(()),
        }
    })?;
    trace(&s, "settled", g);
    // Gravity is lowered continuously, at a rate that keeps the floor load within RAMP_LOAD
    // of the weight (a lag of the elastic expansion shows as load above the weight; a bed
    // launched off its floor as load below), down to g k_s / k, where it must come to rest
    // (load within REST_LOAD, kinetic energy below REST_KINETIC m g d).
    let (m, n) = (spec.mass(), s.x.len() as f64);
    let gf = g * ratio;
    let mut gk = g;
    // Rate of ln g per step: start at one e-fold per period of the estimated slowest mode.
    let mut rate = 1.0 / period_steps;
    let mut k = 0;
    loop {
        if k >= ramp {
            return Err(DemError::field(
                "packing unload",
                format!("g at {:.3e} of {:.3e} m/s^2 after {k} steps", gk, gf),
                "the bed did not unload to the real spring's overlaps in time",
            ));
        }
        s.step(gk, omega1);
        k += 1;
        if k % CHECK_EVERY == 0 {
            report("unload", settle + k, total);
            if stopped() {
                return Err(DemError::Stopped);
            }
            let load = s.wall_load / (n * m * gk);
            if gk > gf {
                if (load - 1.0).abs() > RAMP_LOAD {
                    rate *= 0.7;
                } else if (load - 1.0).abs() < 0.5 * RAMP_LOAD {
                    rate = (rate * 1.2).min(4.0 / period_steps);
                }
                let before = gk;
                gk = (gk * (-rate * CHECK_EVERY as f64).exp()).max(gf);
                if (before / g).ln().floor() != (gk / g).ln().floor() {
                    trace(&s, &format!("ramp step {k}"), gk);
                }
            } else if (load - 1.0).abs() < REST_LOAD
                && s.kinetic_per_bead() < REST_KINETIC * m * gk * spec.diameter
            {
                break;
            }
        }
    }
    trace(&s, "unloaded", gk);
    let (pairs, history) = s.contacts();
    Ok(Unloaded {
        x: s.x,
        pairs,
        history,
    })
}
