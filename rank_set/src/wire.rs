//! What travels between ranks: particles (whole, for migrants and new ghosts), the moving state
//! of ghosts each step, and tangential histories keyed by particle ids.

use dem::particles::Particles;
use dem::vec3::Vec3;
use serde::{Deserialize, Serialize};

/// One particle's full state (SI): what a migrant or a new ghost carries.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct Record {
    /// Particle id.
    pub id: u32,
    /// Position, m.
    pub position: Vec3,
    /// Velocity, m/s.
    pub velocity: Vec3,
    /// Angular velocity, rad/s.
    pub omega: Vec3,
    /// Contact force of the last force pass, N (the next first half kick uses it).
    pub force: Vec3,
    /// Contact torque of the last force pass, N m.
    pub torque: Vec3,
    /// Radius, m.
    pub radius: f64,
    /// Mass, kg.
    pub mass: f64,
    /// The fluid forces of a coupled run (`None` in a DEM-only run).
    pub gas: Option<GasLoad>,
}

/// One particle's fluid forces in a coupled run, constant over a fluid step's substeps: they
/// travel with a migrant so that its new rank integrates it as its old one would have.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct GasLoad {
    /// Linear drag coefficient V_p beta_p, kg/s.
    pub drag_coefficient: f64,
    /// Velocity the drag pulls towards (the gas velocity at the particle, shifted by the
    /// pressure force over the coefficient), m/s.
    pub target_velocity: Vec3,
}

impl Record {
    /// The record of particle `i` of `p` (with its fluid forces where `p` carries them).
    pub fn of(p: &Particles, i: usize) -> Self {
        let gas = p.drag.as_ref().map(|d| GasLoad {
            drag_coefficient: d.coefficient[i],
            target_velocity: d.target_velocity[i],
        });
        Record {
            id: p.id[i],
            position: p.position[i],
            velocity: p.velocity[i],
            omega: p.omega[i],
            force: p.force[i],
            torque: p.torque[i],
            radius: p.radius[i],
            mass: p.mass[i],
            gas,
        }
    }

    /// Appends this particle to `p` (with its fluid forces where it has them; `p` must then
    /// hold them, see [`empty_like`]).
    pub fn push_to(&self, p: &mut Particles) {
        p.id.push(self.id);
        p.position.push(self.position);
        p.velocity.push(self.velocity);
        p.omega.push(self.omega);
        p.force.push(self.force);
        p.torque.push(self.torque);
        p.radius.push(self.radius);
        p.mass.push(self.mass);
        if let Some(g) = &self.gas {
            let d = p.drag.as_mut().expect("particles with fluid forces");
            d.coefficient.push(g.drag_coefficient);
            d.target_velocity.push(g.target_velocity);
        }
    }
}

/// No particles, with fluid forces where `p` has them.
pub fn empty_like(p: &Particles) -> Particles {
    Particles {
        drag: p.drag.as_ref().map(|_| Default::default()),
        ..Particles::default()
    }
}

/// Particles leaving a rank with the histories of their contacts.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Migrants {
    /// The particles.
    pub particles: Vec<Record>,
    /// Pair histories ((lower id, higher id), displacement as seen from the lower id), m.
    pub pairs: Vec<((u32, u32), Vec3)>,
    /// Wall histories ((particle id, wall index), displacement), m.
    pub walls: Vec<((u32, u16), Vec3)>,
}

/// The moving state of the ghosts sent to one neighbour, in the order of the last rebuild:
/// (position m, velocity m/s, angular velocity rad/s) each.
pub type GhostUpdate = Vec<[Vec3; 3]>;

/// Serialises a message (bincode).
pub fn encode<T: Serialize>(x: &T) -> Vec<u8> {
    bincode::serialize(x).expect("in-memory serialisation cannot fail")
}

/// Reads a message written by [`encode`] on another rank.
pub fn decode<T: for<'de> Deserialize<'de>>(b: &[u8]) -> T {
    bincode::deserialize(b).expect("a message from another rank of the same build")
}

/// The particles `idx` of `p` (fluid forces carried where `p` has them).
pub fn select(p: &Particles, idx: impl Iterator<Item = usize>) -> Particles {
    let mut out = empty_like(p);
    for i in idx {
        Record::of(p, i).push_to(&mut out);
    }
    out
}
