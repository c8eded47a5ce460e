//! Shared pieces of the scene tests' TOML: a DEM head, the spring-dashpot contact, a closed box
//! and a random pour. Each piece ends in the table it opens, so lines appended right after it
//! belong to that table.
#![allow(dead_code)]

#[path = "../../../tests/support/beads.rs"]
mod beads;
/// The jet bed's beads: diameter (m), density (kg/m^3), spring constant (N/m).
#[allow(unused_imports)]
pub use beads::{CONTACT_TOML, D_P as D, K_N as KN, RHO_P as RHO};

/// `name` and a `[simulation]` of `duration` (s) at dt = tau / 20.
pub fn head(name: &str, duration: f64) -> String {
    format!("name = \"{name}\"\n[simulation]\nduration = {duration:?}\ndt_over_tau = 0.05\n")
}

/// A `[contact]` of the linear spring-dashpot: k_n (N/m), restitution e, friction mu.
pub fn spring_dashpot(kn: f64, e: f64, mu: f64) -> String {
    format!(
        "[contact]\nlaw = \"spring_dashpot\"\nspring_constant = {kn:?}\nrestitution = {e:?}\n\
         friction = {mu:?}\n"
    )
}

/// The walls of the closed box from the origin to `hi` (m).
pub fn closed_box(hi: [f64; 3]) -> String {
    format!("[[walls]]\ntype = \"box\"\nlo = [0.0, 0.0, 0.0]\nhi = {hi:?}\n")
}

/// `count` beads of diameter `d` (m) and density `rho` (kg/m^3) poured at random into the box
/// from the origin to `hi` (m).
pub fn random_pour(d: f64, rho: f64, count: usize, hi: [f64; 3]) -> String {
    format!(
        "[[insert]]\ntype = \"random\"\ndiameter = {d:?}\ndensity = {rho:?}\ncount = {count}\n\
         lo = [0.0, 0.0, 0.0]\nhi = {hi:?}\n"
    )
}
