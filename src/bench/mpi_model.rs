//! The stated model of `jetbed bench mpi`'s projection: time per simulated second of a bed of N
//! beads on P ranks, from a measured per-rank compute rate and a measured cost per ghost,
//! scaled by the surface over the volume of the subdomains, and an assumed network.
//!
//! Per step and rank (the ranks step in lock step; no overlap of messages and compute):
//! * compute: (N/P + G/2) / r, with r the measured particle-steps/s of one rank on one core and
//!   G the ghosts of the rank (a pair with a ghost is evaluated on both of its ranks: half a
//!   bead's work per ghost);
//! * ghosts: G = n ((L + 2w)^3 - L^3) for cubic subdomains of edge L = (V/P)^(1/3) (every face,
//!   edge and corner neighbour: an interior rank, the largest count), or G = 2 n A w for slabs
//!   of cross-section A (an inner slab), n the beads per m^3, w the ghost width;
//! * bytes: G times the measured bytes sent per ghost and step;
//! * messages: 6 ghost messages (the staged exchange of a 3-D decomposition; 2 for slabs) and 4
//!   small all-reductions of ceil(log2 P) rounds each (recursive doubling), alpha seconds each;
//! * time per step: compute + messages x alpha + bytes / beta.

/// A bed to project.
#[derive(Clone, Copy, Debug)]
pub(super) struct Bed {
    /// Beads.
    pub(super) particles: f64,
    /// Volume the beads fill, m^3 (their own volume over the solid fraction).
    pub(super) volume_m3: f64,
    /// Height of the bed along the slab axis, m (slab decomposition).
    pub(super) height_m: f64,
    /// Width of the ghost layers, m (2 r_max + skin).
    pub(super) ghost_width_m: f64,
    /// Time step, s.
    pub(super) dt_s: f64,
}

/// The measured inputs and the assumed network.
#[derive(Clone, Copy, Debug)]
pub(super) struct Costs {
    /// Particle-steps per second of one rank on one core.
    pub(super) rate: f64,
    /// Bytes sent per ghost and step (position, velocity, angular velocity between rebuilds).
    pub(super) bytes_per_ghost: f64,
    /// Assumed latency of one message, s.
    pub(super) latency_s: f64,
    /// Assumed bandwidth of one rank's messages, bytes/s.
    pub(super) bandwidth: f64,
}

/// Subdomain shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Shape {
    /// Slabs along the bed's height (dem_mpi's default, and what the coupled side takes).
    Slabs,
    /// Cubes of the bed's volume over P (dem_mpi `--grid`, with its boxes taken as equal
    /// cubes; an interior box with all 26 neighbours).
    Cubes,
}

/// One projection.
#[derive(Clone, Copy, Debug)]
pub(super) struct Projection {
    /// Beads owned per rank.
    pub(super) owned: f64,
    /// Ghosts per rank.
    pub(super) ghosts: f64,
    /// Subdomain thickness (slabs) or edge (cubes), m.
    pub(super) size_m: f64,
    /// Compute per step, s.
    pub(super) compute_s: f64,
    /// Message latency per step, s.
    pub(super) latency_s: f64,
    /// Transfer time per step, s.
    pub(super) transfer_s: f64,
    /// Bytes sent per rank and step.
    pub(super) bytes: f64,
}

impl Projection {
    /// Wall time per step, s.
    pub(super) fn step_s(&self) -> f64 {
        self.compute_s + self.latency_s + self.transfer_s
    }

    /// Wall seconds per simulated second for the bed's time step `dt` (s).
    pub(super) fn per_simulated_s(&self, dt: f64) -> f64 {
        self.step_s() / dt
    }
}

/// Projects `bed` on `ranks` ranks of `shape`; `None` for slabs thinner than the ghost width
/// (dem_mpi refuses them: a rank's ghosts must come from its two neighbours only).
pub(super) fn project(bed: &Bed, c: &Costs, ranks: usize, shape: Shape) -> Option<Projection> {
    let p = ranks as f64;
    let n = bed.particles / bed.volume_m3;
    let w = bed.ghost_width_m;
    let (size, ghosts, face_messages) = match shape {
        Shape::Slabs => {
            let h = bed.height_m / p;
            if ranks > 1 && h < w {
                return None;
            }
            let area = bed.volume_m3 / bed.height_m;
            let faces = if ranks > 1 { 2.0 } else { 0.0 };
            (h, faces * n * area * w, faces)
        }
        Shape::Cubes => {
            let l = (bed.volume_m3 / p).cbrt();
            let g = if ranks > 1 {
                n * ((l + 2.0 * w).powi(3) - l.powi(3))
            } else {
                0.0
            };
            (l, g, if ranks > 1 { 6.0 } else { 0.0 })
        }
    };
    let owned = bed.particles / p;
    let reductions = if ranks > 1 {
        4.0 * p.log2().ceil()
    } else {
        0.0
    };
    let bytes = ghosts * c.bytes_per_ghost;
    Some(Projection {
        owned,
        ghosts,
        size_m: size,
        compute_s: (owned + 0.5 * ghosts) / c.rate,
        latency_s: (face_messages + reductions) * c.latency_s,
        transfer_s: bytes / c.bandwidth,
        bytes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit cube of 1e6 beads, ghost width 0.01 m, 1e6 particle-steps/s, 100 B a ghost.
    fn cube() -> (Bed, Costs) {
        (
            Bed {
                particles: 1e6,
                volume_m3: 1.0,
                height_m: 1.0,
                ghost_width_m: 0.01,
                dt_s: 1e-6,
            },
            Costs {
                rate: 1e6,
                bytes_per_ghost: 100.0,
                latency_s: 1e-6,
                bandwidth: 1e9,
            },
        )
    }

    /// Eight cubes of edge 0.5 m: each rank's ghost shell is (0.52^3 - 0.5^3) m^3 at 1e6 beads
    /// per m^3 (hand arithmetic: 15,608 ghosts), 6 + 4 x 3 messages.
    #[test]
    fn eight_cubes_by_hand() {
        let (bed, c) = cube();
        let p = project(&bed, &c, 8, Shape::Cubes).unwrap();
        let ghosts = 1e6 * (0.52f64.powi(3) - 0.125);
        assert!((p.ghosts - ghosts).abs() < 1e-6 * ghosts, "{}", p.ghosts);
        assert!((ghosts - 15_608.0).abs() < 0.5);
        assert!((p.compute_s - (125_000.0 + 0.5 * ghosts) / 1e6).abs() < 1e-12);
        assert!((p.latency_s - 18e-6).abs() < 1e-15);
        assert!((p.transfer_s - ghosts * 100.0 / 1e9).abs() < 1e-15);
        assert!((p.per_simulated_s(bed.dt_s) - p.step_s() * 1e6).abs() < 1e-6);
    }

    /// Slabs: two faces of the cross-section (1 m^2) each, and none thinner than the ghosts.
    #[test]
    fn slabs_by_hand_and_their_limit() {
        let (bed, c) = cube();
        let p = project(&bed, &c, 10, Shape::Slabs).unwrap();
        assert!((p.ghosts - 2.0 * 1e6 * 0.01).abs() < 1e-6);
        assert!((p.size_m - 0.1).abs() < 1e-15);
        assert!(project(&bed, &c, 100, Shape::Slabs).is_some());
        assert!(project(&bed, &c, 101, Shape::Slabs).is_none());
        let one = project(&bed, &c, 1, Shape::Slabs).unwrap();
        assert_eq!((one.ghosts, one.latency_s, one.transfer_s), (0.0, 0.0, 0.0));
    }
}
