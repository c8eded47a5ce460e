//! Tangential histories keyed by particle ids, so that they survive a change of the particle
//! set (migration, new ghosts) across a neighbour-list rebuild.

use dem::neighbour::NeighbourList;
use dem::particles::Particles;
use dem::sim::is_ghost;
use dem::vec3::{norm2, scale, sub, Vec3};
use std::collections::HashMap;

/// The histories of one rank: pair histories under (lower id, higher id), as seen from the
/// particle with the lower id; wall histories under (particle id, wall index). Units m.
#[derive(Clone, Debug, Default)]
pub struct HistoryMap {
    /// Particle-particle histories.
    pub pairs: HashMap<(u32, u32), Vec3>,
    /// Particle-wall histories.
    pub walls: HashMap<(u32, u16), Vec3>,
}

/// The key of pair (a, b) and the sign that turns a history stored under a into the key's.
fn key(a: u32, b: u32) -> ((u32, u32), f64) {
    if a < b {
        ((a, b), 1.0)
    } else {
        ((b, a), -1.0)
    }
}

/// Collects the nonzero histories of the list `nl` over `p` for the contacts with at least one
/// owned particle (`ghost` as in [`dem::Simulation::ghost`]). A zero history is left out:
/// [`apply`] starts every entry the map lacks at zero, so the map holds the contacts that carry
/// a tangential displacement, not every pair of the list (at 7.4M beads on a contact-free
/// lattice, 17-20 s and gigabytes of hash map per rank for nothing).
pub fn collect(p: &Particles, nl: &NeighbourList, ghost: &[bool]) -> HistoryMap {
    let mut map = HistoryMap::default();
    let zero = |h: &Vec3| h.iter().all(|c| *c == 0.0);
    if !nl.history.is_empty() {
        for i in 0..p.len() {
            for e in nl.offsets[i] as usize..nl.offsets[i + 1] as usize {
                let j = nl.partners[e] as usize;
                let h = nl.history.get(e);
                if zero(&h) || (is_ghost(ghost, i) && is_ghost(ghost, j)) {
                    continue;
                }
                let (k, s) = key(p.id[i], p.id[j]);
                map.pairs.insert(k, scale(h, s));
            }
        }
    }
    if !nl.wall_history.is_empty() {
        for i in 0..p.len() {
            if is_ghost(ghost, i) {
                continue;
            }
            for e in nl.wall_offsets[i] as usize..nl.wall_offsets[i + 1] as usize {
                if !zero(&nl.wall_history[e]) {
                    map.walls
                        .insert((p.id[i], nl.wall_ids[e]), nl.wall_history[e]);
                }
            }
        }
    }
    map
}

/// Fills the histories of a freshly built list from `map` (entries it lacks start at zero).
/// `only_touching`: a pair history is carried only when the pair overlaps now, as the `dem`
/// rebuild does for laws whose histories outlive the contact.
pub fn apply(p: &Particles, nl: &mut NeighbourList, map: &HistoryMap, only_touching: bool) {
    if !nl.history.is_empty() {
        for i in 0..p.len() {
            for e in nl.offsets[i] as usize..nl.offsets[i + 1] as usize {
                let j = nl.partners[e] as usize;
                let (k, s) = key(p.id[i], p.id[j]);
                let rs = p.radius[i] + p.radius[j];
                let touching = norm2(sub(p.position[j], p.position[i])) < rs * rs;
                let h = match map.pairs.get(&k) {
                    Some(h) if !only_touching || touching => scale(*h, s),
                    _ => [0.0; 3],
                };
                nl.history.set(e, h);
            }
        }
    }
    if !nl.wall_history.is_empty() {
        for i in 0..p.len() {
            for e in nl.wall_offsets[i] as usize..nl.wall_offsets[i + 1] as usize {
                nl.wall_history[e] = map
                    .walls
                    .get(&(p.id[i], nl.wall_ids[e]))
                    .copied()
                    .unwrap_or([0.0; 3]);
            }
        }
    }
}

/// The entries of `map` that involve the particles `ids` (sorted), for migrants.
pub fn entries_of(map: &HistoryMap, ids: &[u32]) -> crate::wire::Migrants {
    let has = |id: &u32| ids.binary_search(id).is_ok();
    crate::wire::Migrants {
        particles: Vec::new(),
        pairs: map
            .pairs
            .iter()
            .filter(|((a, b), _)| has(a) || has(b))
            .map(|(k, v)| (*k, *v))
            .collect(),
        walls: map
            .walls
            .iter()
            .filter(|((a, _), _)| has(a))
            .map(|(k, v)| (*k, *v))
            .collect(),
    }
}
