//! The jet bed's beads and their contact model, one set for every test suite (the root's
//! tests/support, and the dem and scene crates' tests/common by path): the paper's Table 2
//! and Sec. 3.4, as in reference/jetbed.toml `[particles]` (tests/repository.rs checks that
//! they agree).
#![allow(dead_code)]

/// Gravity (m/s^2), as the scenes.
pub const G: f64 = 9.81;
/// Bead diameter (m).
pub const D_P: f64 = 0.001231;
/// Bead density (kg/m^3).
pub const RHO_P: f64 = 2615.0;
/// Normal spring constant of the linear spring-dashpot (N/m).
pub const K_N: f64 = 5.0e5;
/// Coefficient of restitution, bead-bead and bead-wall.
pub const RESTITUTION: f64 = 0.9165;
/// Coefficient of friction, bead-bead and bead-wall.
pub const FRICTION: f64 = 0.2173;

/// The `[contact]` table of these beads as scene text (the linear spring-dashpot of the
/// constants above, as the scenes write it), for the tests' scene strings.
pub const CONTACT_TOML: &str = "[contact]\nlaw = \"spring_dashpot\"\nspring_constant = 5.0e5\nrestitution = 0.9165\nfriction = 0.2173\n";
