//! One rank's part of a scene (`Scene::build_part`, the distributed start of `dem_mpi`): the
//! particles it keeps, in order, with the time step and the neighbour skin of the whole run,
//! which come from the lightest pair and the largest bead of all the inserted particles, not of
//! the part's; kept whole, it is `Scene::build`.

use crate::common::*;

/// Light small beads in the lower half of a box, heavy large ones above them.
fn scene() -> String {
    let block = |d: f64, rho: f64, lo: f64, hi: f64| {
        format!(
            "[[insert]]\ntype = \"lattice\"\nlattice = \"cubic\"\ndiameter = {d:?}\n\
             density = {rho:?}\nspacing = 1.2\nlo = [0.0, {lo:?}, 0.0]\nhi = [0.006, {hi:?}, 0.006]\n"
        )
    };
    head("parts", [0.0, -9.81, 0.0])
        + &spring_dashpot(KN, 0.9, 0.3)
        + &closed_box([0.006, 0.012, 0.006])
        + &block(D, RHO, 0.0, 0.006)
        + &block(2.0 * D, 4.0 * RHO, 0.006, 0.012)
}

#[test]
fn a_part_keeps_its_particles_with_the_whole_runs_step_and_skin() {
    let s = dem::Scene::from_str(&scene(), "parts").unwrap();
    let whole = s.build().unwrap();
    let all = s.inserted().unwrap();
    assert_eq!(all.len(), whole.particles.len());
    // the upper, heavy half alone
    let upper = |q: &dem::particles::ParticleInit| q.position[1] >= 0.006;
    let part = s.build_part(&all, upper).unwrap();
    let want: Vec<u32> = all.iter().filter(|q| upper(q)).map(|q| q.id).collect();
    let mut got = part.particles.id.clone();
    got.sort_unstable();
    assert!(!want.is_empty() && want.len() < all.len());
    assert_eq!(got, want, "the part holds exactly the kept particles");
    assert_eq!(part.dt, whole.dt, "the whole run's time step");
    // the lower, small half: its own largest bead would give half the skin
    let lower = s.build_part(&all, |q| !upper(q)).unwrap();
    assert_eq!(
        lower.neighbours.skin, whole.neighbours.skin,
        "the whole run's skin"
    );
    assert_eq!(
        lower.particles.max_radius(),
        0.5 * D,
        "only the small beads kept"
    );
    assert_eq!(lower.dt, whole.dt);
    // the check can fail: a scene of the heavy beads alone has a longer step
    let heavy_alone = dem::Scene::from_str(
        &(head("parts", [0.0, -9.81, 0.0])
            + &spring_dashpot(KN, 0.9, 0.3)
            + &closed_box([0.006, 0.012, 0.006])
            + &scene()[scene().rfind("[[insert]]").unwrap()..]),
        "heavy",
    )
    .unwrap()
    .build()
    .unwrap();
    assert!(
        heavy_alone.dt > 1.5 * whole.dt,
        "{} vs {}",
        heavy_alone.dt,
        whole.dt
    );
    // kept whole, the part is the build
    let every = s.build_part(&all, |_| true).unwrap();
    assert_eq!(every.particles.id, whole.particles.id);
    assert_eq!(every.particles.position, whole.particles.position);
    assert_eq!(every.particles.mass, whole.particles.mass);
    assert_eq!(every.dt, whole.dt);
}
