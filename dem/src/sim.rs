//! One DEM run's state and its time step: velocity Verlet with a neighbour-list rebuild when
//! needed, the force pass, and the stability guard after every step.
//!
//! Integrator: velocity Verlet (kick-drift-force-kick), as LIGGGHTS `fix nve/sphere`. It is
//! symplectic and second order for the conservative spring, needs one force evaluation per step,
//! and lets regression runs match LIGGGHTS to round-off. Velocity-dependent (damping) forces are
//! evaluated with the half-step velocity, which makes the dashpot first order in dt: the
//! measured restitution error against dt/tau is tabulated in docs/dem.md.

use crate::contact::{ContactLaw, LiggghtsHooke, SpringDashpot};
use crate::forces::{
    compute_forces, compute_forces_single, ContactCoefficients, ForceStats, OverlapSite, PairKernel,
};
use crate::frozen::{is_frozen, FrozenSpec};
use crate::guard::{Guard, GuardSettings};
use crate::history::HistoryPrecision;
use crate::neighbour::NeighbourList;
use crate::particles::Particles;
use crate::vec3::*;
use crate::wall::Wall;
use crate::Result;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Partial sums of one block of the second kick: ((KE_t, KE_r, PE, first non-finite), work).
type KickPartial = ((f64, f64, f64, Option<usize>), f64);

/// Particles per block of the per-particle reductions (fixed: reproducible sums).
const REDUCE_BLOCK: usize = 4096;

/// Which contact law a run uses (one `match` per force pass picks the monomorphised kernel).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LawChoice {
    /// Linear spring-dashpot with rotated history (docs/design.md, "Contacts"): the default.
    SpringDashpot,
    /// LIGGGHTS 3.8 hooke/stiffness, tangential history, limitForce on (regression mode).
    LiggghtsHooke,
}

impl LawChoice {
    /// Whether the law's particle-particle histories outlive the contact until a neighbour-list
    /// rebuild ([`crate::contact::ContactLaw::PAIR_HISTORY_UNTIL_REBUILD`]).
    pub fn pair_history_until_rebuild(self) -> bool {
        match self {
            LawChoice::SpringDashpot => SpringDashpot::PAIR_HISTORY_UNTIL_REBUILD,
            LawChoice::LiggghtsHooke => LiggghtsHooke::PAIR_HISTORY_UNTIL_REBUILD,
        }
    }

    /// How the law's pair histories are stored ([`crate::history`]): double precision for the
    /// LIGGGHTS law (its regression rows agree with LIGGGHTS to round-off), single for the
    /// default law.
    pub fn history_precision(self) -> HistoryPrecision {
        match self {
            LawChoice::SpringDashpot => HistoryPrecision::Single,
            LawChoice::LiggghtsHooke => HistoryPrecision::Double,
        }
    }
}

/// Energies and counts after a step.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct StepStats {
    /// Translational kinetic energy, J.
    pub kinetic_translational: f64,
    /// Rotational kinetic energy, J.
    pub kinetic_rotational: f64,
    /// Gravitational potential energy -sum m g . x, J.
    pub potential: f64,
    /// Elastic energy in contact springs, J.
    pub elastic: f64,
    /// Particle-particle contacts.
    pub pair_contacts: u64,
    /// Of those, contacts between an owned particle and a ghost (a distributed run's local
    /// statistics only, where each is counted on two ranks; 0 otherwise; not in checkpoints).
    #[serde(skip)]
    pub ghost_pair_contacts: u64,
    /// Particle-wall contacts.
    pub wall_contacts: u64,
    /// Largest overlap / radius.
    pub max_overlap_ratio: f64,
    /// Largest particle-particle overlap / the smaller radius of the pair (recomputed every
    /// step; not in checkpoints).
    #[serde(skip)]
    pub max_pair_overlap_ratio: f64,
    /// Largest particle-wall overlap / the particle's radius (recomputed every step; not in
    /// checkpoints).
    #[serde(skip)]
    pub max_wall_overlap_ratio: f64,
    /// Force of the particles on each wall, N.
    pub wall_force: Vec<Vec3>,
    /// Cumulative work of external forces, J.
    pub external_work: f64,
}

impl StepStats {
    /// Total mechanical energy (kinetic + potential + elastic), J.
    pub fn mechanical_energy(&self) -> f64 {
        self.kinetic_translational + self.kinetic_rotational + self.potential + self.elastic
    }
}

/// Wall-clock seconds spent in each stage (for benchmarks).
#[derive(Clone, Copy, Debug, Default)]
pub struct StageTimes {
    /// Neighbour-list checks and rebuilds, s.
    pub neighbour: f64,
    /// Particle-particle contacts, s.
    pub contacts: f64,
    /// Particle-wall contacts, s.
    pub walls: f64,
    /// Integration (both kicks and the drift) and reductions, s.
    pub integrate: f64,
}

/// The complete state of a DEM run. Serialising it is a checkpoint: a resumed run continues
/// bitwise identically.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Simulation {
    /// All particles.
    pub particles: Particles,
    /// Wall surfaces.
    pub walls: Vec<Wall>,
    /// The contact law.
    pub law: LawChoice,
    /// Its coefficients.
    pub coefficients: ContactCoefficients,
    /// Gravitational acceleration, m/s^2.
    pub gravity: Vec3,
    /// Time step, s.
    pub dt: f64,
    /// Neighbour list with tangential histories.
    pub neighbours: NeighbourList,
    /// Steps taken.
    pub step: u64,
    /// Simulated time, s.
    pub time: f64,
    /// Stability guard.
    pub guard: Guard,
    /// Statistics of the last step.
    pub stats: StepStats,
    /// Collision time of the stiffest pair type, s (for messages).
    pub collision_time: f64,
    /// Stage timers (not part of the physical state).
    #[serde(skip)]
    pub times: StageTimes,
    /// Ghost mask of a distributed run (the `dem_mpi` crate): `ghost[i]` marks a copy of a
    /// particle owned by another rank, which the integrator leaves alone, whose force is
    /// discarded and which the step's sums count only through its contacts with owned
    /// particles (half of each). Empty (the default): every particle is owned.
    #[serde(skip)]
    pub ghost: Vec<bool>,
    /// Particle-particle kernel (not part of the state: `Lanes` and `Scalar` give the same
    /// bits; `LanesF32`, opt-in, gives the default law's contacts to f32 round-off).
    #[serde(skip)]
    pub pair_kernel: PairKernel,
    /// Frozen regions not applied yet ([`crate::frozen`]): each freezes the beads in its box
    /// at its time, at the start of the first step that reaches it.
    pub freeze_pending: Vec<FrozenSpec>,
}

impl Simulation {
    /// Builds a run and evaluates the initial forces.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        particles: Particles,
        walls: Vec<Wall>,
        law: LawChoice,
        coefficients: ContactCoefficients,
        gravity: Vec3,
        dt: f64,
        skin: f64,
        collision_time: f64,
        guard: GuardSettings,
    ) -> Result<Self> {
        let mut sim = Simulation {
            particles,
            walls,
            law,
            coefficients,
            gravity,
            dt,
            neighbours: NeighbourList::new(skin),
            step: 0,
            time: 0.0,
            guard: Guard::new(guard),
            stats: StepStats::default(),
            collision_time,
            times: StageTimes::default(),
            ghost: Vec::new(),
            pair_kernel: PairKernel::default(),
            freeze_pending: Vec::new(),
        };
        sim.rebuild();
        let fs = sim.forces();
        sim.finish_stats(fs);
        let (ke_t, ke_r, pe, _) = sim.kinetic_and_potential();
        sim.stats.kinetic_translational = ke_t;
        sim.stats.kinetic_rotational = ke_r;
        sim.stats.potential = pe;
        sim.guard.start(&sim.stats, sim.potential_scale());
        Ok(sim)
    }

    /// Makes this state the start of a new run: step 0 at t = 0, no external work yet, and the
    /// guard's energy references taken from the state as it is (a run that continues the beads
    /// of an earlier one, such as a start-up stage; see [`Guard::restart`]). Particles,
    /// contacts and their histories are kept.
    pub fn restart_clock(&mut self) {
        self.step = 0;
        self.time = 0.0;
        self.stats.external_work = 0.0;
        let scale = self.potential_scale();
        self.guard.restart(&self.stats, scale);
    }

    /// Rebuilds the neighbour lists now (sorting the particles by cell); a distributed run
    /// calls it at its own rebuild steps.
    pub fn rebuild(&mut self) {
        let pp = self.coefficients.pp.friction > 0.0;
        let pw = self.coefficients.pw.friction > 0.0 && !self.walls.is_empty();
        let only_touching = self.law.pair_history_until_rebuild();
        let precision = self.law.history_precision();
        self.neighbours.rebuild(
            &mut self.particles,
            &self.walls,
            pp,
            pw,
            only_touching,
            precision,
        );
    }

    fn forces(&mut self) -> ForceStats {
        let ghost = &self.ghost;
        let s = match self.law {
            LawChoice::SpringDashpot => compute_forces_single(
                SpringDashpot,
                self.pair_kernel,
                &self.coefficients,
                &mut self.particles,
                &mut self.neighbours,
                &self.walls,
                self.dt,
                ghost,
            ),
            LawChoice::LiggghtsHooke => compute_forces(
                LiggghtsHooke,
                self.pair_kernel,
                &self.coefficients,
                &mut self.particles,
                &mut self.neighbours,
                &self.walls,
                self.dt,
                ghost,
            ),
        };
        self.times.contacts += s.pair_seconds;
        self.times.walls += s.wall_seconds;
        s
    }

    /// The force pass of a step: contact forces into the particles, the step's contact
    /// statistics into [`Simulation::stats`]; returns where the largest overlap is.
    pub fn force_stage(&mut self) -> OverlapSite {
        let fs = self.forces();
        self.finish_stats(fs)
    }

    fn finish_stats(&mut self, fs: ForceStats) -> OverlapSite {
        self.stats.elastic = fs.elastic_energy;
        self.stats.pair_contacts = fs.pair_contacts;
        self.stats.ghost_pair_contacts = fs.ghost_pair_contacts;
        self.stats.wall_contacts = fs.wall_contacts;
        self.stats.max_overlap_ratio = fs.max_overlap_ratio;
        self.stats.max_pair_overlap_ratio = fs.max_pair_overlap_ratio;
        self.stats.max_wall_overlap_ratio = fs.max_wall_overlap_ratio;
        self.stats.wall_force = fs.wall_force;
        fs.max_overlap_site
    }

    /// Scale of the round-off in the potential energy sum (owned particles), J.
    pub fn potential_scale(&self) -> f64 {
        let g = self.gravity;
        let ghost = &self.ghost;
        self.particles
            .position
            .par_chunks(REDUCE_BLOCK)
            .zip(self.particles.mass.par_chunks(REDUCE_BLOCK))
            .enumerate()
            .map(|(b, (x, m))| {
                x.iter()
                    .zip(m)
                    .enumerate()
                    .filter(|(k, _)| !is_ghost(ghost, b * REDUCE_BLOCK + k))
                    .map(|(_, (x, m))| (m * dot(g, *x)).abs())
                    .sum::<f64>()
            })
            .collect::<Vec<f64>>()
            .iter()
            .sum()
    }

    /// Momentum of the owned particles, sum of m v (kg m/s), in blocks of [`REDUCE_BLOCK`]
    /// added in order (the same sum whatever the thread count).
    pub fn momentum(&self) -> Vec3 {
        let p = &self.particles;
        let parts: Vec<Vec3> = p
            .velocity
            .par_chunks(REDUCE_BLOCK)
            .zip(p.mass.par_chunks(REDUCE_BLOCK))
            .enumerate()
            .map(|(b, (v, m))| {
                let mut acc = [0.0; 3];
                for (k, (v, m)) in v.iter().zip(m).enumerate() {
                    if !is_ghost(&self.ghost, b * REDUCE_BLOCK + k) {
                        acc = add_scaled(acc, *v, *m);
                    }
                }
                acc
            })
            .collect();
        parts.iter().fold([0.0; 3], |a, b| add(a, *b))
    }

    /// (translational KE, rotational KE, potential energy, first non-finite particle index)
    /// of the owned particles.
    pub fn kinetic_and_potential(&self) -> (f64, f64, f64, Option<usize>) {
        let p = &self.particles;
        let g = self.gravity;
        let parts: Vec<(f64, f64, f64, Option<usize>)> = (0..p.len().div_ceil(REDUCE_BLOCK))
            .into_par_iter()
            .map(|b| {
                let (s, e) = (b * REDUCE_BLOCK, ((b + 1) * REDUCE_BLOCK).min(p.len()));
                let mut acc = (0.0, 0.0, 0.0, None);
                for i in s..e {
                    if is_ghost(&self.ghost, i) {
                        continue;
                    }
                    acc.0 += 0.5 * p.mass[i] * norm2(p.velocity[i]);
                    acc.1 += 0.5 * p.inertia(i) * norm2(p.omega[i]);
                    acc.2 -= p.mass[i] * dot(g, p.position[i]);
                    if acc.3.is_none()
                        && !(is_finite(p.position[i])
                            && is_finite(p.velocity[i])
                            && is_finite(p.omega[i]))
                    {
                        acc.3 = Some(i);
                    }
                }
                acc
            })
            .collect();
        parts.into_iter().fold((0.0, 0.0, 0.0, None), |a, b| {
            (a.0 + b.0, a.1 + b.1, a.2 + b.2, a.3.or(b.3))
        })
    }

    /// First half kick and drift, fused (drag, when present, implicit in v): v += dt/2 (F/m + g + F_ext/m), omega += dt/2 T/I,
    /// x += dt v, for the owned particles. Returns (work of external forces and drag in this
    /// half kick in J, largest squared displacement since the last neighbour build in m^2).
    pub fn kick_drift(&mut self) -> (f64, f64) {
        let (half, dt, g) = (0.5 * self.dt, self.dt, self.gravity);
        let ghost = &self.ghost;
        let x_build = &self.neighbours.position_at_build;
        let p = &mut self.particles;
        let (force, torque, mass, radius) = (&p.force, &p.torque, &p.mass, &p.radius);
        let frozen = &p.frozen;
        let ext = p.external_force.as_deref();
        let drag = p.drag.as_ref();
        let parts: Vec<(f64, f64)> = p
            .velocity
            .par_chunks_mut(REDUCE_BLOCK)
            .zip(p.omega.par_chunks_mut(REDUCE_BLOCK))
            .zip(p.position.par_chunks_mut(REDUCE_BLOCK))
            .enumerate()
            .map(|(b, ((v, w), x))| {
                let mut work = 0.0;
                let mut disp2: f64 = 0.0;
                for k in 0..v.len() {
                    let i = b * REDUCE_BLOCK + k;
                    if is_ghost(ghost, i) || is_frozen(frozen, i) {
                        continue;
                    }
                    let inv_m = 1.0 / mass[i];
                    let mut a = add_scaled(g, force[i], inv_m);
                    if let Some(e) = ext {
                        a = add_scaled(a, e[i], inv_m);
                    }
                    let v_old = v[k];
                    v[k] = half_kick(
                        v_old,
                        a,
                        drag.map(|d| (d.coefficient[i], d.target_velocity[i])),
                        inv_m,
                        half,
                    );
                    if ext.is_some() || drag.is_some() {
                        work += external_work(v_old, v[k], g, force[i], inv_m, half);
                    }
                    let inv_i = 1.0 / (0.4 * mass[i] * radius[i] * radius[i]);
                    w[k] = add_scaled(w[k], torque[i], half * inv_i);
                    x[k] = add_scaled(x[k], v[k], dt);
                    disp2 = disp2.max(x_build.displacement2(i, x[k]));
                }
                (work, disp2)
            })
            .collect();
        parts
            .into_iter()
            .fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1.max(b.1)))
    }

    /// Second half kick fused with the energy sums and the finiteness check, for the owned
    /// particles. Returns (translational KE, rotational KE, potential energy, first non-finite
    /// particle index, work of external forces and drag in this half kick in J).
    pub fn kick_and_energies(&mut self) -> (f64, f64, f64, Option<usize>, f64) {
        let (half, g) = (0.5 * self.dt, self.gravity);
        let ghost = &self.ghost;
        let p = &mut self.particles;
        let (force, torque, mass, radius, position) =
            (&p.force, &p.torque, &p.mass, &p.radius, &p.position);
        let frozen = &p.frozen;
        let ext = p.external_force.as_deref();
        let drag = p.drag.as_ref();
        let parts: Vec<KickPartial> = p
            .velocity
            .par_chunks_mut(REDUCE_BLOCK)
            .zip(p.omega.par_chunks_mut(REDUCE_BLOCK))
            .enumerate()
            .map(|(b, (v, w))| {
                let mut acc = (0.0, 0.0, 0.0, None);
                let mut work = 0.0;
                for k in 0..v.len() {
                    let i = b * REDUCE_BLOCK + k;
                    if is_ghost(ghost, i) {
                        continue;
                    }
                    let m = mass[i];
                    if is_frozen(frozen, i) {
                        // held: no kick, no kinetic energy; its potential energy stays in the sum
                        acc.2 -= m * dot(g, position[i]);
                        continue;
                    }
                    let inv_m = 1.0 / m;
                    let mut a = add_scaled(g, force[i], inv_m);
                    if let Some(e) = ext {
                        a = add_scaled(a, e[i], inv_m);
                    }
                    let v_old = v[k];
                    v[k] = half_kick(
                        v_old,
                        a,
                        drag.map(|d| (d.coefficient[i], d.target_velocity[i])),
                        inv_m,
                        half,
                    );
                    if ext.is_some() || drag.is_some() {
                        work += external_work(v_old, v[k], g, force[i], inv_m, half);
                    }
                    let inertia = 0.4 * m * radius[i] * radius[i];
                    w[k] = add_scaled(w[k], torque[i], half / inertia);
                    acc.0 += 0.5 * m * norm2(v[k]);
                    acc.1 += 0.5 * inertia * norm2(w[k]);
                    acc.2 -= m * dot(g, position[i]);
                    if acc.3.is_none()
                        && !(is_finite(position[i]) && is_finite(v[k]) && is_finite(w[k]))
                    {
                        acc.3 = Some(i);
                    }
                }
                (acc, work)
            })
            .collect();
        parts
            .into_iter()
            .fold((0.0, 0.0, 0.0, None, 0.0), |a, (b, w)| {
                (a.0 + b.0, a.1 + b.1, a.2 + b.2, a.3.or(b.3), a.4 + w)
            })
    }

    /// Advances one time step and runs the stability guard.
    ///
    /// # Errors
    /// [`crate::DemError::Unstable`] with a diagnosis when the step produced non-finite values,
    /// an overlap above the guard's limit, or energy growth without input.
    pub fn step(&mut self) -> Result<()> {
        let froze = !self.freeze_pending.is_empty() && self.apply_due_freezes();
        let t0 = std::time::Instant::now();
        let before = self.stats.clone();
        let (work, disp2) = self.kick_drift();
        let t1 = std::time::Instant::now();
        if disp2 > self.neighbours.rebuild_displacement2() {
            self.rebuild();
        }
        let t2 = std::time::Instant::now();
        let fs = self.forces();
        let site = self.finish_stats(fs);
        let t3 = std::time::Instant::now();
        let (ke_t, ke_r, pe, bad, work2) = self.kick_and_energies();
        self.stats.kinetic_translational = ke_t;
        self.stats.kinetic_rotational = ke_r;
        self.stats.potential = pe;
        self.stats.external_work = before.external_work + work + work2;
        self.step += 1;
        self.time += self.dt;
        self.times.neighbour += (t2 - t1).as_secs_f64();
        self.times.integrate += (t1 - t0).as_secs_f64() + t3.elapsed().as_secs_f64();
        let mut guard = self.guard.clone();
        let scale = guard.potential_scale;
        let verdict = guard.check(self, &before, bad, site, scale);
        self.guard = guard;
        if froze {
            // the frozen beads' kinetic energy and their pairs' springs left the sums: the
            // energy reference starts again from this step
            let scale = self.potential_scale();
            self.guard.restart(&self.stats, scale);
        }
        verdict
    }

    /// Advances `n` steps (stops at the first error).
    pub fn run_steps(&mut self, n: u64) -> Result<()> {
        for _ in 0..n {
            self.step()?;
        }
        Ok(())
    }

    /// Force exerted by the particles on the wall called `name`, N.
    pub fn wall_force(&self, name: &str) -> Option<Vec3> {
        self.walls
            .iter()
            .position(|w| w.name == name)
            .map(|k| self.stats.wall_force[k])
    }

    /// Total weight of the particles, m g (vector), N.
    pub fn total_weight(&self) -> Vec3 {
        let m: f64 = self.particles.mass.iter().sum();
        scale(self.gravity, m)
    }

    /// Index of particle with identifier `id`.
    pub fn index_of(&self, id: u32) -> Option<usize> {
        self.particles.id.iter().position(|&k| k == id)
    }

    /// Makes a deserialised state ready to run: the pair histories in the law's precision (a
    /// state is stored in double precision) and no spare capacity (the arrays grew by doubling
    /// while they were read).
    pub fn after_load(&mut self) {
        self.neighbours
            .set_history_precision(self.law.history_precision());
        self.particles.shrink_to_fit();
        self.neighbours.shrink_to_fit();
    }

    /// Bytes held by the particle arrays and lists.
    pub fn heap_bytes(&self) -> usize {
        self.particles.heap_bytes() + self.neighbours.heap_bytes()
    }
}

/// Whether particle `i` is a ghost copy under the mask `ghost` (empty: none is).
#[inline(always)]
pub fn is_ghost(ghost: &[bool], i: usize) -> bool {
    !ghost.is_empty() && ghost[i]
}

/// Half kick of one particle over h = dt/2 with acceleration `a` and, if present, the linear
/// drag c (u - v) integrated exactly (exponential integrator for constant a, c, u):
/// v_new = v + k (u - v) + a h k / r with r = c h / m, k = 1 - exp(-r). Unconditionally stable
/// and exact for a stiff drag; reduces to v + h a when c = 0.
#[inline(always)]
fn half_kick(v: Vec3, a: Vec3, drag: Option<(f64, Vec3)>, inv_m: f64, h: f64) -> Vec3 {
    match drag {
        Some((c, u)) if c > 0.0 => {
            let r = h * c * inv_m;
            let (k, k_over_r) = relaxation_factors(r);
            add_scaled(add_scaled(v, sub(u, v), k), a, h * k_over_r)
        }
        _ => add_scaled(v, a, h),
    }
}

/// Below this r the factors of [`relaxation_factors`] come from their Taylor series: its
/// first omitted term, r^5 / 720 relative, is below 2e-18, under half an ulp of 1.
const SERIES_LIMIT: f64 = 1e-3;

/// k = 1 - exp(-r) and k / r for r = c h / m > 0 (dimensionless). A half kick's r is small in
/// every coupled run (h ~ 1e-7..1e-5 s against a particle relaxation time m / c of 1e-4..1 s),
/// where the series 1 - r/2 + r^2/6 - r^3/24 + r^4/120 of k / r replaces the exponential and
/// the division (together a few percent of a coupled DEM step); above `SERIES_LIMIT` the
/// exponential is evaluated (`exp_m1`, accurate for any r).
#[inline(always)]
pub fn relaxation_factors(r: f64) -> (f64, f64) {
    if r < SERIES_LIMIT {
        let k_over_r =
            1.0 + r * (-1.0 / 2.0 + r * (1.0 / 6.0 + r * (-1.0 / 24.0 + r * (1.0 / 120.0))));
        (r * k_over_r, k_over_r)
    } else {
        let k = -(-r).exp_m1();
        (k, k / r)
    }
}

/// Work (J) done by the external force and drag during a half kick from `v_old` to `v_new`: the
/// kinetic energy change m dv . (v_old + v_new) / 2 of the part of dv not due to gravity and
/// contacts (h (g + F / m)). Exact bookkeeping of the kinetic energy, so the energy guard sees
/// no spurious growth however stiff the drag.
#[inline(always)]
fn external_work(v_old: Vec3, v_new: Vec3, g: Vec3, f: Vec3, inv_m: f64, h: f64) -> f64 {
    let dv_ext = sub(sub(v_new, v_old), scale(add_scaled(g, f, inv_m), h));
    dot(dv_ext, scale(add(v_old, v_new), 0.5)) / inv_m
}
