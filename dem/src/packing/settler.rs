//! A soft-sphere settler of equal beads for the bed generator: linear spring-dashpot contacts
//! with a softened spring k_s, tangential history and Coulomb friction (the same form as the
//! engine's default law, `contact::spring_dashpot`), bead rotation, frictionless walls given by
//! their level sets, gravity along -y scaled by a factor the caller ramps, and a global viscous
//! damping. Optionally periodic in x and z (the settled block). Deterministic for any thread
//! count: per-pair forces are computed in parallel and summed per bead in the pair order.
//!
//! Why a separate settler: the engine has no periodic boundaries (its force pass's thread
//! independence rests on partners lying in the same or the next chunk, docs/design.md), and the
//! softened spring lets the settle run at a time step ~sqrt(k / k_s) times the real one.

use crate::vec3::*;
use crate::wall::Wall;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Verlet skin of the settler's pair list, in diameters.
const SKIN: f64 = 0.1;

/// What the settler is made of (SI units).
#[derive(Clone, Debug)]
pub struct SettlerParams {
    /// Bead diameter, m.
    pub diameter: f64,
    /// Bead mass, kg.
    pub mass: f64,
    /// Softened normal spring k_s, N/m.
    pub ks: f64,
    /// Tangential over normal spring (k_t / k_n of the scene's law).
    pub kt_ratio: f64,
    /// Tangential over normal dashpot (eta_t / eta_n of the scene's law).
    pub tangential_damping: f64,
    /// Restitution of the settler's contacts (sets the dashpots).
    pub restitution: f64,
    /// Periods along x and z (m), or none (walls only).
    pub period: Option<(f64, f64)>,
    /// Walls (frictionless in the settler).
    pub walls: Vec<Wall>,
}

/// The settler's state.
pub struct Settler {
    /// Parameters.
    pub p: SettlerParams,
    /// Time step, s.
    pub dt: f64,
    /// Bead-bead friction coefficient (the caller may change it between steps).
    pub friction: f64,
    /// Bead centres, m.
    pub x: Vec<Vec3>,
    /// Velocities, m/s.
    pub v: Vec<Vec3>,
    /// Angular velocities, rad/s.
    pub w: Vec<Vec3>,
    /// Vertical force of all walls on the beads at the last step, N.
    pub wall_load: f64,
    /// Share of the weight of the beads not held that is carried at the last step: the walls'
    /// vertical force over the weight, or with beads held ([`Settler::frozen`]), which carry
    /// part of it, one plus the net vertical force on the free beads over their weight (1 at
    /// rest, below 1 while beads fall).
    pub support: f64,
    /// Beads held in place (empty: none): they keep their positions and zero velocities, and
    /// push the free beads as walls of their own shape do.
    pub frozen: Vec<bool>,
    /// Steps taken so far.
    pub steps: u64,
    pairs: Vec<[u32; 2]>,
    history: Vec<Vec3>,
    x_built: Vec<Vec3>,
    eta_pair: f64,
    eta_wall: f64,
    /// Where each bead's pairs as the second bead are listed in `second` (length beads + 1).
    second_start: Vec<u32>,
    /// Indices of the pairs by their second bead, ascending within each bead.
    second: Vec<u32>,
    /// Where each bead's pairs as the first bead start in `pairs` (length beads + 1).
    first_start: Vec<u32>,
    /// The last force pass's force on the first bead of each pair and torque on either, N, N m.
    pair_force: Vec<(Vec3, Vec3)>,
    /// The last step's vertical wall force and vertical force on each bead, N.
    bead_sums: Vec<(f64, f64)>,
    /// The pair list's buffers of the build before (reused by the next build).
    spare_pairs: Vec<[u32; 2]>,
    spare_history: Vec<Vec3>,
}

/// Everything a settler's steps read besides its parameters, borrowed for writing: a settler
/// restored from it ([`Settler::restore`]) takes the same steps bit for bit.
#[derive(Serialize)]
pub struct SettlerStateRef<'a> {
    /// Bead centres, m.
    pub x: &'a [Vec3],
    /// Velocities, m/s.
    pub v: &'a [Vec3],
    /// Angular velocities, rad/s.
    pub w: &'a [Vec3],
    /// Centres at the last pair-list build, m.
    pub x_built: &'a [Vec3],
    /// The pair list (i < j, sorted).
    pub pairs: &'a [[u32; 2]],
    /// Tangential displacement of each pair, m.
    pub history: &'a [Vec3],
    /// Beads held in place.
    pub frozen: &'a [bool],
    /// Bead-bead friction coefficient.
    pub friction: f64,
    /// Steps taken.
    pub steps: u64,
}

/// [`SettlerStateRef`] read back (the same layout, owned).
#[derive(Deserialize)]
pub struct SettlerState {
    /// Bead centres, m.
    pub x: Vec<Vec3>,
    /// Velocities, m/s.
    pub v: Vec<Vec3>,
    /// Angular velocities, rad/s.
    pub w: Vec<Vec3>,
    /// Centres at the last pair-list build, m.
    pub x_built: Vec<Vec3>,
    /// The pair list (i < j, sorted).
    pub pairs: Vec<[u32; 2]>,
    /// Tangential displacement of each pair, m.
    pub history: Vec<Vec3>,
    /// Beads held in place.
    pub frozen: Vec<bool>,
    /// Bead-bead friction coefficient.
    pub friction: f64,
    /// Steps taken.
    pub steps: u64,
}

/// Contact dashpot eta = 2 zeta sqrt(m_eff k) for restitution `e` of the linear oscillator.
fn dashpot(e: f64, m_eff: f64, k: f64) -> f64 {
    let l = e.ln().abs();
    2.0 * l / (std::f64::consts::PI.powi(2) + l * l).sqrt() * (m_eff * k).sqrt()
}

impl Settler {
    /// A settler at `x`, at rest, frictionless until [`Settler::friction`] is set; the time
    /// step is `dt_omega` sqrt(m / k_s).
    pub fn new(p: SettlerParams, x: Vec<Vec3>, dt_omega: f64) -> Settler {
        let n = x.len();
        let dt = dt_omega * (p.mass / p.ks).sqrt();
        Settler {
            eta_pair: dashpot(p.restitution, 0.5 * p.mass, p.ks),
            eta_wall: dashpot(p.restitution, p.mass, p.ks),
            p,
            dt,
            friction: 0.0,
            wall_load: 0.0,
            support: 0.0,
            frozen: Vec::new(),
            steps: 0,
            x,
            v: vec![[0.0; 3]; n],
            w: vec![[0.0; 3]; n],
            pairs: Vec::new(),
            history: Vec::new(),
            x_built: Vec::new(),
            second_start: Vec::new(),
            second: Vec::new(),
            first_start: Vec::new(),
            pair_force: Vec::new(),
            bead_sums: Vec::new(),
            spare_pairs: Vec::new(),
            spare_history: Vec::new(),
        }
    }

    /// The state its next steps continue from ([`Settler::restore`]).
    pub fn state(&self) -> SettlerStateRef<'_> {
        SettlerStateRef {
            x: &self.x,
            v: &self.v,
            w: &self.w,
            x_built: &self.x_built,
            pairs: &self.pairs,
            history: &self.history,
            frozen: &self.frozen,
            friction: self.friction,
            steps: self.steps,
        }
    }

    /// Continues from `state` (taken by [`Settler::state`] of a settler with the same
    /// parameters): the following steps are those the saved settler would have taken.
    pub fn restore(&mut self, state: SettlerState) {
        self.x = state.x;
        self.v = state.v;
        self.w = state.w;
        self.x_built = state.x_built;
        self.pairs = state.pairs;
        self.history = state.history;
        self.frozen = state.frozen;
        self.friction = state.friction;
        self.steps = state.steps;
        self.index_pairs();
    }

    /// Kinetic energy (translational and rotational) per bead not held ([`Settler::frozen`]), J.
    pub fn kinetic_per_bead(&self) -> f64 {
        let m = self.p.mass;
        let inertia = 0.1 * m * self.p.diameter * self.p.diameter;
        let e: f64 = self
            .v
            .par_iter()
            .zip(&self.w)
            .map(|(v, w)| 0.5 * m * norm2(*v) + 0.5 * inertia * norm2(*w))
            .sum();
        let held = self.frozen.iter().filter(|f| **f).count();
        e / (self.x.len() - held).max(1) as f64
    }

    /// Shortest vector from `a` to `b` (the nearest periodic image when periodic).
    #[inline]
    fn delta(&self, a: Vec3, b: Vec3) -> Vec3 {
        let mut d = sub(b, a);
        if let Some((lx, lz)) = self.p.period {
            d[0] -= lx * (d[0] / lx).round();
            d[2] -= lz * (d[2] / lz).round();
        }
        d
    }

    /// The touching pairs (i < j, sorted) and their tangential displacements, m (relative
    /// motion of i against j, as in the engine's pair history).
    pub fn contacts(&self) -> (Vec<[u32; 2]>, Vec<Vec3>) {
        let d2 = self.p.diameter * self.p.diameter;
        self.pairs
            .iter()
            .zip(&self.history)
            .filter(|(&[i, j], _)| norm2(self.delta(self.x[i as usize], self.x[j as usize])) < d2)
            .map(|(p, h)| (*p, *h))
            .unzip()
    }

    /// Starts the pair list from the touching `pairs` (indices into the centres, i < j, sorted)
    /// with their tangential displacements `history` (m): the next step's list keeps them.
    pub fn set_contacts(&mut self, pairs: Vec<[u32; 2]>, history: Vec<Vec3>) {
        self.pairs = pairs;
        self.history = history;
        self.x_built.clear();
        self.index_pairs();
    }

    /// Runs at gravity `g` with damping `c` from step `from` of the stage until at rest
    /// (kinetic energy per bead below `kinetic` m g d, checked every 100 steps, and the walls
    /// carrying the weight within 1 %; with beads held, [`Settler::frozen`], the free beads'
    /// weight: [`Settler::support`]), or `max_steps`; at every check that does not end it,
    /// `each` sees the settler and the step checked, and may stop the run with an error.
    /// Returns the steps taken.
    pub fn settle<E>(
        &mut self,
        g: f64,
        c: f64,
        kinetic: f64,
        from: u64,
        max_steps: u64,
        mut each: impl FnMut(&Settler, u64) -> std::result::Result<(), E>,
    ) -> std::result::Result<u64, E> {
        let (m, d) = (self.p.mass, self.p.diameter);
        for k in from..max_steps {
            self.step(g, c);
            if k % 100 == 0 {
                if self.kinetic_per_bead() < kinetic * m * g * d
                    && (self.support - 1.0).abs() < 0.01
                {
                    return Ok(k);
                }
                each(self, k)?;
            }
        }
        Ok(max_steps)
    }

    /// Whether the pair list must be rebuilt (a bead moved more than half the skin).
    fn stale(&self) -> bool {
        if self.x_built.len() != self.x.len() {
            return true;
        }
        let lim = 0.5 * SKIN * self.p.diameter;
        self.x
            .par_iter()
            .zip(&self.x_built)
            .any(|(a, b)| norm2(self.delta(*b, *a)) > lim * lim)
    }

    /// Rebuilds the half pair list (i < j, sorted) within d + skin, in parallel over chunks of
    /// beads; a pair present before keeps its tangential history (found among the old partners
    /// of its first bead), a new one starts at zero. The list's buffers are kept and reused.
    fn rebuild(&mut self) {
        /// Beads per task of the list build.
        const CHUNK: usize = 4096;
        let n = self.x.len();
        let cut = self.p.diameter * (1.0 + SKIN);
        let grid = Grid::new(&self.x, cut, self.p.period);
        let chunks: Vec<(Vec<u32>, Vec<u32>)> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let (mut partners, mut counts) = (Vec::new(), Vec::with_capacity(CHUNK));
                for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
                    let start = partners.len();
                    grid.for_each_near(self.x[i], |j| {
                        if j > i && norm2(self.delta(self.x[i], self.x[j])) < cut * cut {
                            partners.push(j as u32);
                        }
                    });
                    partners[start..].sort_unstable();
                    counts.push((partners.len() - start) as u32);
                }
                (partners, counts)
            })
            .collect();
        drop(grid);
        // The old list's first-bead index (set_contacts and restore keep it valid).
        let old_first = std::mem::take(&mut self.first_start);
        let mut pairs = std::mem::take(&mut self.spare_pairs);
        pairs.clear();
        let mut i = 0u32;
        for (partners, counts) in &chunks {
            let mut at = 0;
            for &c in counts {
                pairs.extend(partners[at..at + c as usize].iter().map(|&j| [i, j]));
                at += c as usize;
                i += 1;
            }
        }
        drop(chunks);
        let mut history = std::mem::take(&mut self.spare_history);
        history.clear();
        history.resize(pairs.len(), [0.0; 3]);
        let (old_pairs, old_history) = (&self.pairs, &self.history);
        history
            .par_iter_mut()
            .zip(pairs.par_iter())
            .for_each(|(h, &[i, j])| {
                let Some(&[a, b]) = old_first.get(i as usize..i as usize + 2) else {
                    return;
                };
                let old = &old_pairs[a as usize..b as usize];
                if let Ok(k) = old.binary_search_by(|p| p[1].cmp(&j)) {
                    *h = old_history[a as usize + k];
                }
            });
        self.spare_pairs = std::mem::replace(&mut self.pairs, pairs);
        self.spare_history = std::mem::replace(&mut self.history, history);
        self.first_start = old_first;
        self.x_built.clear();
        self.x_built.extend_from_slice(&self.x);
        self.index_pairs();
    }

    /// Indexes the sorted pair list by bead: the pairs where a bead comes first (a contiguous
    /// range) and those where it comes second (ascending), so that each bead can sum its
    /// pairs' forces in pair order by itself.
    fn index_pairs(&mut self) {
        let n = self.x.len();
        let (first, second) = (&mut self.first_start, &mut self.second_start);
        for v in [&mut *first, &mut *second] {
            v.clear();
            v.resize(n + 1, 0);
        }
        for &[i, j] in &self.pairs {
            first[i as usize + 1] += 1;
            second[j as usize + 1] += 1;
        }
        for b in 0..n {
            first[b + 1] += first[b];
            second[b + 1] += second[b];
        }
        let mut fill = second.clone();
        self.second.clear();
        self.second.resize(self.pairs.len(), 0);
        for (k, &[_, j]) in self.pairs.iter().enumerate() {
            self.second[fill[j as usize] as usize] = k as u32;
            fill[j as usize] += 1;
        }
        self.pair_force.clear();
        self.pair_force
            .resize(self.pairs.len(), ([0.0; 3], [0.0; 3]));
    }

    /// The pair pass: each pair's force on its first bead and torque on either (contacts of
    /// the softened spring-dashpot with tangential history and Coulomb cap), into
    /// `pair_force`, its tangential history updated; the pair list rebuilt first when stale.
    fn pair_pass(&mut self) {
        if self.stale() {
            self.rebuild();
        }
        let (ks, d) = (self.p.ks, self.p.diameter);
        let r = 0.5 * d;
        let kt = self.p.kt_ratio * ks;
        let (eta_n, eta_t) = (self.eta_pair, self.eta_pair * self.p.tangential_damping);
        let (mu, dt) = (self.friction, self.dt);
        let (x, v, w) = (&self.x, &self.v, &self.w);
        let delta = |a: Vec3, b: Vec3| {
            let mut dd = sub(b, a);
            if let Some((lx, lz)) = self.p.period {
                dd[0] -= lx * (dd[0] / lx).round();
                dd[2] -= lz * (dd[2] / lz).round();
            }
            dd
        };
        self.pairs
            .par_iter()
            .zip(self.history.par_iter_mut())
            .zip(self.pair_force.par_iter_mut())
            .for_each(|((&[i, j], s_ref), out)| {
                let (i, j) = (i as usize, j as usize);
                let dd = delta(x[i], x[j]);
                let dist2 = norm2(dd);
                if dist2 >= d * d {
                    *s_ref = [0.0; 3];
                    *out = ([0.0; 3], [0.0; 3]);
                    return;
                }
                let dist = dist2.sqrt();
                let n = scale(dd, 1.0 / dist);
                let rel = add(sub(v[i], v[j]), scale(cross(add(w[i], w[j]), n), r));
                let vn = dot(rel, n);
                let fn_mag = ks * (d - dist) + eta_n * vn;
                let mut s = *s_ref;
                let s2 = norm2(s);
                if s2 > 0.0 {
                    let proj = add_scaled(s, n, -dot(s, n));
                    let p2 = norm2(proj);
                    s = if p2 > 0.0 {
                        scale(proj, (s2 / p2).sqrt())
                    } else {
                        [0.0; 3]
                    };
                }
                let vt = add_scaled(rel, n, -vn);
                s = add_scaled(s, vt, dt);
                let mut ft = add_scaled(scale(s, -kt), vt, -eta_t);
                let fmax = mu * fn_mag.abs();
                let ft2 = norm2(ft);
                if ft2 > fmax * fmax {
                    ft = if ft2 > 0.0 {
                        scale(ft, fmax / ft2.sqrt())
                    } else {
                        [0.0; 3]
                    };
                    s = scale(add_scaled(ft, vt, eta_t), -1.0 / kt);
                }
                *s_ref = s;
                *out = (add(scale(n, -fn_mag), ft), scale(cross(n, ft), r));
            });
    }

    /// What the bead pass reads besides each bead's own state.
    fn bead_view(&self) -> BeadView<'_> {
        BeadView {
            pair_force: &self.pair_force,
            second: &self.second,
            second_start: &self.second_start,
            first_start: &self.first_start,
            walls: &self.p.walls,
            ks: self.p.ks,
            eta_wall: self.eta_wall,
            mass: self.p.mass,
            diameter: self.p.diameter,
        }
    }

    /// Force and torque on every bead after a pair pass, under gravity `g` and damping `c`, N
    /// and N m (the step computes them bead by bead without keeping them).
    #[cfg(test)]
    fn forces(&mut self, g: f64, c: f64) -> (Vec<Vec3>, Vec<Vec3>) {
        self.pair_pass();
        let view = self.bead_view();
        (0..self.x.len())
            .map(|i| {
                let (f, t, _) = view.force(i, self.x[i], self.v[i], self.w[i], g, c);
                (f, t)
            })
            .unzip()
    }

    /// One symplectic Euler step under gravity `g` (m/s^2 along -y) with global damping `c`
    /// (1/s): the pair pass, then one pass over the beads that sums each bead's force and
    /// moves it.
    pub fn step(&mut self, g: f64, c: f64) {
        self.pair_pass();
        let (dt, m) = (self.dt, self.p.mass);
        let n = self.x.len();
        let inertia = 0.1 * m * self.p.diameter * self.p.diameter;
        let period = self.p.period;
        let mut sums = std::mem::take(&mut self.bead_sums);
        sums.resize(n, (0.0, 0.0));
        // The moving state out of `self` while the view borrows the rest (moves, no copies).
        let (mut xs, mut vs, mut ws) = (
            std::mem::take(&mut self.x),
            std::mem::take(&mut self.v),
            std::mem::take(&mut self.w),
        );
        let view = self.bead_view();
        let frozen = &self.frozen;
        vs.par_iter_mut()
            .zip(ws.par_iter_mut())
            .zip(xs.par_iter_mut())
            .zip(sums.par_iter_mut())
            .enumerate()
            .for_each(|(i, (((v, w), x), sum))| {
                let (f, t, load) = view.force(i, *x, *v, *w, g, c);
                *sum = (load, f[1]);
                if frozen.get(i) == Some(&true) {
                    return;
                }
                *v = add_scaled(*v, f, dt / m);
                *w = add_scaled(*w, t, dt / inertia);
                *x = add_scaled(*x, *v, dt);
                if let Some((lx, lz)) = period {
                    x[0] = x[0].rem_euclid(lx);
                    x[2] = x[2].rem_euclid(lz);
                }
            });
        (self.x, self.v, self.w) = (xs, vs, ws);
        // Sums in bead order, whatever the threads.
        self.wall_load = sums.iter().map(|s| s.0).sum();
        self.support = match self.frozen.is_empty() {
            true => self.wall_load / (n as f64 * m * g),
            false => {
                let (free, net) = (0..n)
                    .filter(|&i| !self.frozen[i])
                    .fold((0usize, 0.0), |(k, s), i| (k + 1, s + sums[i].1));
                1.0 + net / (free.max(1) as f64 * m * g)
            }
        };
        self.bead_sums = sums;
        self.steps += 1;
    }
}

/// The settler's pair forces, their index by bead and the walls, borrowed for the bead pass.
struct BeadView<'a> {
    pair_force: &'a [(Vec3, Vec3)],
    second: &'a [u32],
    second_start: &'a [u32],
    first_start: &'a [u32],
    walls: &'a [Wall],
    ks: f64,
    eta_wall: f64,
    mass: f64,
    diameter: f64,
}

impl BeadView<'_> {
    /// Force and torque on bead `i` at `x` moving at `v` and spinning at `w`: its pairs' (in
    /// pair order: those where it is the second bead come first, the list being sorted, then
    /// those where it is the first), the walls', gravity `g` along -y and the global damping
    /// `c` (1/s); and the walls' vertical force on it. N, N m, N.
    #[inline]
    fn force(&self, i: usize, x: Vec3, v: Vec3, w: Vec3, g: f64, c: f64) -> (Vec3, Vec3, f64) {
        let (m, d) = (self.mass, self.diameter);
        let r = 0.5 * d;
        let mut f = [0.0, -m * g, 0.0];
        let mut t = [0.0; 3];
        let (s0, s1) = (
            self.second_start[i] as usize,
            self.second_start[i + 1] as usize,
        );
        for &k in &self.second[s0..s1] {
            let (pf, pt) = self.pair_force[k as usize];
            f = sub(f, pf);
            t = add(t, pt);
        }
        let (f0, f1) = (
            self.first_start[i] as usize,
            self.first_start[i + 1] as usize,
        );
        for (pf, pt) in &self.pair_force[f0..f1] {
            f = add(f, *pf);
            t = add(t, *pt);
        }
        let mut load = 0.0;
        for wall in self.walls {
            let (phi, nrm) = wall.level_set(x, d);
            if phi < r {
                let vn = dot(v, nrm);
                let fw = scale(nrm, self.ks * (r - phi) - self.eta_wall * vn);
                f = add(f, fw);
                load += fw[1];
            }
        }
        f = add_scaled(f, v, -c * m);
        t = add_scaled(t, w, -c * 0.1 * m * d * d);
        (f, t, load)
    }
}

/// Beads sorted into cells of at least the cutoff (periodic in x and z when asked; a periodic
/// direction has at least 3 cells, so the 27 neighbour cells are distinct).
pub struct Grid {
    lo: Vec3,
    h: Vec3,
    n: [usize; 3],
    periodic: bool,
    start: Vec<u32>,
    order: Vec<u32>,
}

impl Grid {
    /// Sorts the centres `x` (m) into cells of at least `cut` (m) over their bounding box; with
    /// `period` = (L_x, L_z) (m) periodic in x and z over [0, L_x) x [0, L_z).
    ///
    /// # Panics
    /// When a period holds fewer than 3 cells.
    pub fn new(x: &[Vec3], cut: f64, period: Option<(f64, f64)>) -> Grid {
        let (mut lo, hi) = bounding_box(x);
        let mut n = [0usize; 3];
        let mut h = [cut; 3];
        for a in 0..3 {
            n[a] = ((hi[a] - lo[a]) / cut).floor() as usize + 1;
        }
        if let Some((lx, lz)) = period {
            for (a, l) in [(0, lx), (2, lz)] {
                lo[a] = 0.0;
                n[a] = ((l / cut).floor() as usize).max(1);
                h[a] = l / n[a] as f64;
                assert!(n[a] >= 3, "periodic settler: period below 3 cells");
            }
        }
        let mut g = Grid {
            lo,
            h,
            n,
            periodic: period.is_some(),
            start: vec![0; n[0] * n[1] * n[2] + 1],
            order: vec![0; x.len()],
        };
        let cell: Vec<usize> = x.iter().map(|&p| g.flat(g.coords(p))).collect();
        for &c in &cell {
            g.start[c + 1] += 1;
        }
        for c in 0..g.start.len() - 1 {
            g.start[c + 1] += g.start[c];
        }
        let mut fill = g.start.clone();
        for (i, &c) in cell.iter().enumerate() {
            g.order[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        g
    }

    fn coords(&self, p: Vec3) -> [usize; 3] {
        std::array::from_fn(|a| {
            (((p[a] - self.lo[a]) / self.h[a]).floor().max(0.0) as usize).min(self.n[a] - 1)
        })
    }

    fn flat(&self, c: [usize; 3]) -> usize {
        (c[2] * self.n[1] + c[1]) * self.n[0] + c[0]
    }

    /// Calls `f` with every bead in the 27 cells around `p`.
    pub fn for_each_near(&self, p: Vec3, mut f: impl FnMut(usize)) {
        let c = self.coords(p);
        for dz in -1i64..=1 {
            for dy in -1i64..=1 {
                for dx in -1i64..=1 {
                    let mut q = [c[0] as i64 + dx, c[1] as i64 + dy, c[2] as i64 + dz];
                    if self.periodic {
                        q[0] = q[0].rem_euclid(self.n[0] as i64);
                        q[2] = q[2].rem_euclid(self.n[2] as i64);
                    }
                    if (0..3).any(|a| q[a] < 0 || q[a] >= self.n[a] as i64) {
                        continue;
                    }
                    let k = self.flat([q[0] as usize, q[1] as usize, q[2] as usize]);
                    for &j in &self.order[self.start[k] as usize..self.start[k + 1] as usize] {
                        f(j as usize);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(period: Option<(f64, f64)>) -> SettlerParams {
        SettlerParams {
            diameter: 1e-3,
            mass: 1e-6,
            ks: 100.0,
            kt_ratio: 2.0 / 7.0,
            tangential_damping: 0.5,
            restitution: 0.5,
            period,
            walls: Vec::new(),
        }
    }

    /// Two beads touching across the periodic seam repel along x, equal and opposite
    /// (Newton's third law), with the spring force k_s delta.
    #[test]
    fn a_pair_across_the_seam_repels_with_the_spring_force() {
        let x = vec![[0.1e-3, 0.0, 2e-3], [4.95e-3, 0.0, 2e-3]];
        let mut s = Settler::new(params(Some((5e-3, 5e-3))), x, 0.1);
        let (f, _) = s.forces(0.0, 0.0);
        // Centre distance across the seam 0.15 mm: overlap 0.85 mm.
        let expect = 100.0 * 0.85e-3;
        assert!(
            approx::abs_diff_eq!(f[0][0], expect, epsilon = 1e-12),
            "{:?}",
            f
        );
        assert!((f[1][0] + expect).abs() < 1e-12, "{:?}", f);
    }
}
