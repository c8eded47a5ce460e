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
use crate::wall::Wall;
use crate::{DemError, Result};
use serde::{Deserialize, Serialize};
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
    /// Beads times settler steps of the unload.
    pub bead_steps: u64,
    /// Bead centres at rest under the full gravity before gravity was lowered (at the softened
    /// spring's overlaps), m.
    pub soft: Vec<Vec3>,
}

/// Beads held in place ([`Settler::frozen`]) that follow the elastic unloading of the bed they
/// belong to: for linear springs a bed at rest moves linearly with the load, so at gravity g_k
/// they stand at `soft` + (`real` - `soft`) (g - g_k) / (g - g k_s / k).
pub struct Held {
    /// The held beads, indices into the settler's beads.
    pub index: Vec<u32>,
    /// Their centres at rest under g, m.
    pub soft: Vec<Vec3>,
    /// Their centres at rest under g k_s / k, m.
    pub real: Vec<Vec3>,
}

impl Held {
    /// Puts the held beads of `s` at the share `f` (0: soft, 1: real) of their path.
    fn place(&self, s: &mut Settler, f: f64) {
        for ((&i, a), b) in self.index.iter().zip(&self.soft).zip(&self.real) {
            s.x[i as usize] = add_scaled(*a, sub(*b, *a), f);
        }
    }
}

/// The settler of the bed `spec`'s beads at `x` (m) with the softened spring `ks` (N/m), the
/// settler's friction, and the walls and periods `period` (m) of the caller.
pub fn settler(
    spec: &BedSpec,
    x: Vec<Vec3>,
    ks: f64,
    period: Option<(f64, f64)>,
    walls: Vec<Wall>,
) -> Settler {
    let pp = &spec.coefficients.pp;
    let params = SettlerParams {
        diameter: spec.diameter,
        mass: spec.mass(),
        ks,
        kt_ratio: pp.kt / pp.kn,
        tangential_damping: pp.tangential_damping,
        restitution: SETTLE_RESTITUTION,
        period,
        walls,
    };
    let mut s = Settler::new(params, x, DT_OMEGA);
    s.friction = pp.friction.min(SETTLE_FRICTION);
    s
}

/// Where an unload stands ([`lower`]): its part and the next step of that part to take.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum UnloadAt {
    /// Coming to rest under the full gravity.
    Settle(u64),
    /// Gravity being lowered.
    Ramp(u64),
    /// Coming to rest at g k_s / k.
    Rest(u64),
}

/// Called at the unload's checks with the settler, where it stands (the step it would go on
/// from), the centres at rest under the full gravity once known, and whether a stop was asked:
/// it writes a checkpoint when one is due (always when stopping).
pub type UnloadSave<'a> =
    &'a mut dyn FnMut(&Settler, UnloadAt, Option<&[Vec3]>, bool) -> Result<()>;

/// How an unload reports and where it starts: the stage's name and report, the stop flag, the
/// point it goes on from (a fresh unload: `UnloadAt::Settle(0)`) with the centres at rest under
/// the full gravity when that point is past the settle, and the checkpoint writer.
pub struct Control<'a> {
    /// The stage reported.
    pub name: &'a str,
    /// Progress of the stage.
    pub report: StageReport<'a>,
    /// Raised by the caller to stop ([`DemError::Stopped`]).
    pub stop: Option<&'a AtomicBool>,
    /// Where the unload goes on from.
    pub from: UnloadAt,
    /// The centres at rest under the full gravity, m, when `from` is past the settle.
    pub soft: Option<Vec<Vec3>>,
    /// Writes the checkpoints (none: no checkpoint).
    pub save: Option<UnloadSave<'a>>,
}

impl<'a> Control<'a> {
    /// A fresh unload reported as `name`, without checkpoints.
    pub fn fresh(name: &'a str, report: StageReport<'a>, stop: Option<&'a AtomicBool>) -> Self {
        Control {
            name,
            report,
            stop,
            from: UnloadAt::Settle(0),
            soft: None,
            save: None,
        }
    }

    /// At a check: reports step `step` of `total`, lets the writer checkpoint the state that
    /// goes on from `next`, and stops when asked.
    fn check(
        &mut self,
        s: &Settler,
        step: u64,
        total: u64,
        next: UnloadAt,
        soft: Option<&[Vec3]>,
    ) -> Result<()> {
        (self.report)(self.name, step, total);
        let stopping = self.stop.is_some_and(|f| f.load(Ordering::Relaxed));
        if let Some(save) = self.save.as_mut() {
            save(s, next, soft, stopping)?;
        }
        match stopping {
            true => Err(DemError::Stopped),
            false => Ok(()),
        }
    }
}

/// The beads of `s` ([`settler`]: the tiled bed in the scene's walls, or the periodic block on
/// its floor), still at the softened spring, brought to rest and unloaded to the real spring's
/// overlaps ([`lower`]); `layers` is the bed's height in diameters.
///
/// # Errors
/// A stop request ([`DemError::Stopped`]), or the checkpoint writer's error.
pub fn unload(mut s: Settler, spec: &BedSpec, layers: f64, ctl: Control) -> Result<Unloaded> {
    let soft = lower(&mut s, spec, layers, None, ctl)?;
    let (pairs, history) = s.contacts();
    Ok(Unloaded {
        soft,
        bead_steps: s.steps * s.x.len() as u64,
        x: s.x,
        pairs,
        history,
    })
}

/// The beads of `s` (at the softened spring of a bed `layers` diameters high) brought to rest
/// under the full gravity (at most [`REST_PERIODS`] periods of the slowest mode), then unloaded
/// to the real spring's overlaps: gravity lowered to g k_s / k, one e-fold per [`RAMP_PERIODS`]
/// periods, and at rest there. Beads held in `s.frozen` move along `held`'s path (or stay);
/// the rest tests then leave the load out (the held beads carry part of it). `ctl` names the
/// stage, says where to go on from and writes checkpoints. Returns the centres at rest under
/// the full gravity, m.
///
/// # Errors
/// A stop request ([`DemError::Stopped`]), or the checkpoint writer's error.
pub fn lower(
    s: &mut Settler,
    spec: &BedSpec,
    layers: f64,
    held: Option<&Held>,
    mut ctl: Control,
) -> Result<Vec<Vec3>> {
    let pp = &spec.coefficients.pp;
    let ks = s.p.ks;
    let omega1 = slowest_mode(ks, spec.mass(), layers);
    let period_steps = 2.0 * std::f64::consts::PI / omega1 / s.dt;
    let g = spec.gravity;
    let ratio = (ks / pp.kn).min(1.0);
    let efolds = -ratio.ln();
    let settle = (REST_PERIODS * period_steps).ceil() as u64;
    let ramp = (RAMP_PERIODS * efolds * period_steps).ceil() as u64;
    let rest_steps = (FINAL_PERIODS * period_steps).ceil() as u64;
    let total = settle + ramp + rest_steps;
    let from = ctl.from;
    let (ramp_from, rest_from) = match from {
        UnloadAt::Settle(k) => {
            s.settle(g, omega1, REST_KINETIC, k, settle, |s, k| {
                ctl.check(s, k, total, UnloadAt::Settle(k + 1), None)
            })?;
            (0, 0)
        }
        UnloadAt::Ramp(k) => (k, 0),
        UnloadAt::Rest(k) => (ramp, k),
    };
    // Past the settle the centres at rest under g come with the checkpoint (the resume file
    // always holds them there, `super::resume`).
    let soft = match (from, ctl.soft.take()) {
        (UnloadAt::Settle(_), _) | (_, None) => s.x.clone(),
        (_, Some(soft)) => soft,
    };
    // Gravity lowered as g exp(-k / (RAMP_PERIODS period_steps)) down to g k_s / k.
    let gf = g * ratio;
    for k in ramp_from..ramp {
        let gk = (g * (-(k as f64) / (RAMP_PERIODS * period_steps)).exp()).max(gf);
        if let Some(h) = held {
            h.place(s, (g - gk) / (g - gf).max(f64::MIN_POSITIVE));
        }
        s.step(gk, RAMP_DAMPING * omega1);
        if k % CHECK_EVERY == 0 {
            ctl.check(s, settle + k, total, UnloadAt::Ramp(k + 1), Some(&soft))?;
        }
    }
    if let Some(h) = held {
        h.place(s, 1.0);
    }
    rest(s, spec, layers, rest_from, &mut |s, k| {
        ctl.check(
            s,
            settle + ramp + k,
            total,
            UnloadAt::Rest(k + 1),
            Some(&soft),
        )
    })?;
    Ok(soft)
}

/// The beads of `s` at g k_s / k (the real spring's overlaps) brought to rest under
/// near-critical damping of the slowest mode of a bed `layers` diameters high, from step
/// `from` of this part: the free beads' weight carried within [`REST_LOAD`] and their kinetic
/// energy per bead below [`REST_KINETIC`] m g k_s / k d, or [`FINAL_PERIODS`] periods. `each`
/// sees the settler and the step at every [`CHECK_EVERY`] steps that does not end it, and may
/// stop the run.
///
/// # Errors
/// What `each` returns.
pub fn rest(
    s: &mut Settler,
    spec: &BedSpec,
    layers: f64,
    from: u64,
    each: &mut dyn FnMut(&Settler, u64) -> Result<()>,
) -> Result<()> {
    let m = spec.mass();
    let omega1 = slowest_mode(s.p.ks, m, layers);
    let steps = (FINAL_PERIODS * 2.0 * std::f64::consts::PI / omega1 / s.dt).ceil() as u64;
    let gf = spec.gravity * (s.p.ks / spec.coefficients.pp.kn).min(1.0);
    for k in from..steps {
        s.step(gf, omega1);
        if k % CHECK_EVERY == 0 {
            if (s.support - 1.0).abs() < REST_LOAD
                && s.kinetic_per_bead() < REST_KINETIC * m * gf * spec.diameter
            {
                break;
            }
            each(s, k)?;
        }
    }
    Ok(())
}
