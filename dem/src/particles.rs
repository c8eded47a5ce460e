//! Particle storage as structure-of-arrays: one `Vec` per field, all SI, f64.

use crate::vec3::Vec3;
use serde::{Deserialize, Serialize};

/// All particles of a run. Index `i` addresses the same particle in every array; the order changes
/// when the neighbour search sorts particles by cell, `id` stays with the particle.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Particles {
    /// Stable particle identifier (1-based, as in LIGGGHTS data files).
    pub id: Vec<u32>,
    /// Centre position, m.
    pub position: Vec<Vec3>,
    /// Translational velocity, m/s.
    pub velocity: Vec<Vec3>,
    /// Angular velocity, rad/s.
    pub omega: Vec<Vec3>,
    /// Total contact force of the last force evaluation, N (gravity and external forces excluded).
    pub force: Vec<Vec3>,
    /// Total contact torque of the last force evaluation, N m.
    pub torque: Vec<Vec3>,
    /// Radius, m.
    pub radius: Vec<f64>,
    /// Mass, kg.
    pub mass: Vec<f64>,
    /// External force per particle (gas drag and pressure force from the coupling), N.
    /// `None` for scenes without gas: nothing is allocated.
    pub external_force: Option<Vec<Vec3>>,
    /// Linear drag toward a velocity field, F = c (u - v), integrated implicitly in v so that
    /// stiff drag (c dt / m >> 1) stays stable. `None` without gas.
    pub drag: Option<LinearDrag>,
    /// Frozen beads (crate::frozen): `frozen[i]` is held in place and left out of the pair
    /// list with other frozen beads, the wall lists and the integration. Empty (the default):
    /// none is, and nothing is allocated.
    #[serde(default)]
    pub frozen: Vec<bool>,
}

/// Per-particle linear drag F = coefficient (target_velocity - v) (the gas drag of a coupled
/// run: coefficient V_p beta_p, target the gas velocity at the particle).
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct LinearDrag {
    /// Drag coefficient c, kg/s.
    pub coefficient: Vec<f64>,
    /// Velocity the drag pulls towards, m/s.
    pub target_velocity: Vec<Vec3>,
}

/// One particle's initial data, used by insertion and file readers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParticleInit {
    /// Identifier (1-based).
    pub id: u32,
    /// Centre position, m.
    pub position: Vec3,
    /// Velocity, m/s.
    pub velocity: Vec3,
    /// Angular velocity, rad/s.
    pub omega: Vec3,
    /// Diameter, m.
    pub diameter: f64,
    /// Material density, kg/m^3.
    pub density: f64,
}

impl Particles {
    /// The highest centre's y coordinate (m), 0 when there are none or all lie below y = 0.
    pub fn top_centre_y(&self) -> f64 {
        self.position.iter().map(|x| x[1]).fold(0.0, f64::max)
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.id.len()
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    /// Appends one particle; force and torque start at zero.
    pub fn push(&mut self, p: &ParticleInit) {
        let r = 0.5 * p.diameter;
        self.id.push(p.id);
        self.position.push(p.position);
        self.velocity.push(p.velocity);
        self.omega.push(p.omega);
        self.force.push([0.0; 3]);
        self.torque.push([0.0; 3]);
        self.radius.push(r);
        self.mass.push(p.density * sphere_volume(r));
    }

    /// Moment of inertia of particle `i` (solid sphere, 2/5 m r^2), kg m^2.
    #[inline(always)]
    pub fn inertia(&self, i: usize) -> f64 {
        0.4 * self.mass[i] * self.radius[i] * self.radius[i]
    }

    /// Material density of particle `i`, kg/m^3.
    pub fn density(&self, i: usize) -> f64 {
        self.mass[i] / sphere_volume(self.radius[i])
    }

    /// Largest radius, m (0 for no particles).
    pub fn max_radius(&self) -> f64 {
        self.radius.iter().copied().fold(0.0, f64::max)
    }

    /// Smallest mass, kg (infinite for no particles).
    pub fn min_mass(&self) -> f64 {
        self.mass.iter().copied().fold(f64::INFINITY, f64::min)
    }

    /// The five per-particle vector arrays (position, velocity, omega, force, torque).
    fn vector_fields(&mut self) -> [&mut Vec<Vec3>; 5] {
        [
            &mut self.position,
            &mut self.velocity,
            &mut self.omega,
            &mut self.force,
            &mut self.torque,
        ]
    }

    /// Reserves room for `n` more particles in every array (fluid forces where present), so
    /// that pushing them does not regrow the arrays by doubling.
    pub fn reserve(&mut self, n: usize) {
        self.id.reserve_exact(n);
        for v in self.vector_fields() {
            v.reserve_exact(n);
        }
        self.radius.reserve_exact(n);
        self.mass.reserve_exact(n);
        if let Some(f) = self.external_force.as_mut() {
            f.reserve_exact(n);
        }
        if let Some(d) = self.drag.as_mut() {
            d.coefficient.reserve_exact(n);
            d.target_velocity.reserve_exact(n);
        }
    }

    /// Reorders every array so that new index `k` holds old particle `perm[k]`.
    pub fn permute(&mut self, perm: &[u32]) {
        permute_vec(&mut self.id, perm);
        permute_vec(&mut self.position, perm);
        permute_vec(&mut self.velocity, perm);
        permute_vec(&mut self.omega, perm);
        permute_vec(&mut self.force, perm);
        permute_vec(&mut self.torque, perm);
        permute_vec(&mut self.radius, perm);
        permute_vec(&mut self.mass, perm);
        if let Some(f) = self.external_force.as_mut() {
            permute_vec(f, perm);
        }
        if let Some(d) = self.drag.as_mut() {
            permute_vec(&mut d.coefficient, perm);
            permute_vec(&mut d.target_velocity, perm);
        }
        if !self.frozen.is_empty() {
            permute_vec(&mut self.frozen, perm);
        }
    }

    /// Releases the arrays' spare capacity (a deserialised state grows its arrays by doubling:
    /// up to 1.75 times their length).
    pub fn shrink_to_fit(&mut self) {
        self.id.shrink_to_fit();
        for v in self.vector_fields() {
            v.shrink_to_fit();
        }
        self.radius.shrink_to_fit();
        self.mass.shrink_to_fit();
        if let Some(f) = self.external_force.as_mut() {
            f.shrink_to_fit();
        }
        if let Some(d) = self.drag.as_mut() {
            d.coefficient.shrink_to_fit();
            d.target_velocity.shrink_to_fit();
        }
        self.frozen.shrink_to_fit();
    }

    /// Bytes held by the particle arrays (capacity, not just length).
    pub fn heap_bytes(&self) -> usize {
        self.id.capacity() * 4
            + (self.position.capacity()
                + self.velocity.capacity()
                + self.omega.capacity()
                + self.force.capacity()
                + self.torque.capacity())
                * 24
            + (self.radius.capacity() + self.mass.capacity()) * 8
            + self
                .external_force
                .as_ref()
                .map_or(0, |f| f.capacity() * 24)
            + self.frozen.capacity()
    }
}

/// Volume of a sphere of radius `r`, m^3.
#[inline]
pub fn sphere_volume(r: f64) -> f64 {
    4.0 / 3.0 * std::f64::consts::PI * r * r * r
}

/// Reorders `v` in place so that `v_new[k] = v_old[perm[k]]`, using one scratch copy.
pub fn permute_vec<T: Copy + Send + Sync>(v: &mut Vec<T>, perm: &[u32]) {
    use rayon::prelude::*;
    let old = std::mem::take(v);
    *v = perm.par_iter().map(|&p| old[p as usize]).collect();
}
