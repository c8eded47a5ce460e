//! Sliding contacts that cross the slab face x = 0 in their middle: (1) the pair straddles the
//! face and its first sphere migrates to the rank of the second (the receiving rank already
//! evaluates the pair on its ghost copy); (2) the pair sits side by side along the face and both
//! spheres migrate at the same rebuild to a rank that saw them only as ghosts (it keeps no
//! history between two ghosts): there the tangential history arrives only with the migrants.
//!
//! Reference (Walton 1993, as dem/tests/engine/physics_friction.rs for a wall): when Coulomb friction
//! is active throughout a contact, the tangential impulse is mu times the normal impulse
//! J_n = m_eff (1 + e) v_n, so each sphere of mass m (m_eff = m / 2) changes its tangential
//! velocity by mu (1 + e) v_n / 2. A history lost at the migration would restart the spring at
//! zero and the sphere would no longer slide at the Coulomb limit for part of the contact. The
//! pair has one contact, so the two ranks sum the same single force: the run must also equal
//! the one-rank engine bitwise.

use crate::common::*;

const D: f64 = 1.231e-3;
const VN: f64 = 1.0;
const VT: f64 = 3.0;
/// Common drift along x, m/s: the pair crosses the cut x = 0 while in contact and the lists
/// rebuild every skin / 2 / U = 1.2 us (a quarter of the contact time).
const U: f64 = 50.0;
const MU: f64 = 0.2173;
const E: f64 = 0.9165;
/// 15 us: the contact (5 us) ends at about 8 us.
const STEPS: u64 = 300;

/// The scene: normal in the x-y plane at `theta` (degrees) to x, approach speed VN along it,
/// sliding speed VT along z, both spheres drifting at U along x and `w` along z; placed so that
/// the first sphere crosses x = 0 at mid-contact and that the spheres' z offset vanishes there
/// (with a drift along z, their common z crosses 0 just after, by 5 um / w) (the normal's tilt by the sliding, +-VT tc / 2 / d
/// = 0.6 %, then reverses at mid-contact and the normal force's z impulse cancels to first
/// order).
fn scene(theta: f64, w: f64) -> String {
    let gap = 2.0e-6;
    let m = 2615.0 * std::f64::consts::PI / 6.0 * D.powi(3);
    let tc = std::f64::consts::PI / (5.0e5 / (0.5 * m)).sqrt();
    let t_mid = gap / VN + 0.5 * tc;
    let n = [theta.to_radians().cos(), theta.to_radians().sin()];
    let half = 0.5 * (D + gap);
    let cx = half * n[0] - (U + 0.5 * VN * n[0]) * t_mid + 1.0e-5;
    let dz = 0.5 * VT * t_mid;
    let z0 = if w == 0.0 { 0.0 } else { -w * t_mid - 5.0e-6 };
    let a = [cx - half * n[0], -half * n[1], z0 - dz];
    let b = [cx + half * n[0], half * n[1], z0 + dz];
    let (va, vb) = (
        [U + 0.5 * VN * n[0], 0.5 * VN * n[1], w + 0.5 * VT],
        [U - 0.5 * VN * n[0], -0.5 * VN * n[1], w - 0.5 * VT],
    );
    assert!(
        a[0] < 0.0 && a[0] <= b[0],
        "the first sphere starts below the cut"
    );
    let sphere = |x: [f64; 3], v: [f64; 3]| {
        format!(
            "[[insert]]\ntype = \"particle\"\nposition = {x:?}\nvelocity = {v:?}\n\
             diameter = {D}\ndensity = 2615.0\n"
        )
    };
    format!(
        r#"
name = "slide_across"
[simulation]
duration = 1.5e-5
dt = 5.0e-8
gravity = [0.0, 0.0, 0.0]
[contact]
law = "spring_dashpot"
spring_constant = 5.0e5
restitution = {E}
friction = {MU}
{}{}[output]
vtk_interval = 0.0
"#,
        sphere(a, va),
        sphere(b, vb)
    )
}

#[test]
fn a_straddling_pair_whose_sphere_migrates_mid_contact_slides_at_the_coulomb_limit() {
    // 60 degrees: the second sphere starts above the cut, the first crosses at mid-contact.
    crossing(60.0, 1);
}

#[test]
fn a_pair_migrating_together_mid_contact_keeps_its_history_and_the_coulomb_limit() {
    // 90 degrees: both spheres at the same x, both cross at the same rebuild.
    crossing(90.0, 2);
}

#[test]
fn a_pair_crossing_an_edge_of_a_rank_grid_together_mid_contact_keeps_its_history() {
    // 90 degrees with a drift of 25 m/s along z, on a 2 x 1 x 2 grid cut at x = 0 and z = 0:
    // the two spheres, side by side, cross x = 0 and z = 0 together in mid-contact, so they
    // move to the box across the edge, which saw them only as ghosts passed on from x's
    // exchange to z's, in two steps (x's migration, then z's) that must each carry the
    // history: 4 migrant sends, the pair's history in 2 of the messages.
    let s = run_crossing(90.0, 25.0, &["--grid", "2x1x2", "--cuts", "0,0"], 4);
    assert_eq!(s["migrant_active_histories"], "2", "{s:?}");
}

fn crossing(theta: f64, migrants: u64) {
    let s = run_crossing(theta, 0.0, &["--axis", "x", "--cuts", "0"], migrants);
    // The spheres left rank 0 while their contact had a non-zero history (sent once).
    assert_eq!(s["migrant_active_histories"], "1", "{s:?}");
}

/// Runs the scene at `theta` with drift `w` along z on the ranks `decomposition` (with fixed
/// cuts) asks for; checks
/// the migrant count, the one-rank engine's state bitwise and the Coulomb limit; returns the
/// summary.
fn run_crossing(
    theta: f64,
    w: f64,
    decomposition: &[&str],
    migrants: u64,
) -> std::collections::HashMap<String, String> {
    let dir = tempfile::tempdir().unwrap();
    let text = scene(theta, w);
    let path = dir.path().join("slide.toml");
    std::fs::write(&path, &text).unwrap();
    let out = dir.path().join("state.bin");
    let steps = STEPS.to_string();
    let mut args = vec![path.to_str().unwrap(), "--no-rebalance", "--steps", &steps];
    args.extend_from_slice(&["--state", out.to_str().unwrap()]);
    args.extend_from_slice(decomposition);
    let np = match decomposition.iter().position(|a| *a == "--grid") {
        Some(k) => dem_mpi::decomp::parse_shape(decomposition[k + 1])
            .unwrap()
            .iter()
            .product(),
        None => 2,
    };
    let s = mpirun_ok(np, &args);
    assert_eq!(s["migrants"], migrants.to_string(), "{s:?}");
    let two = read_state(&out);
    let (_, one) = one_rank(&text, STEPS);
    assert_eq!(
        two, one,
        "{decomposition:?} vs the one-rank engine, bitwise"
    );
    let expect = MU * (1.0 + E) * VN / 2.0;
    for (row, v0) in two.iter().zip([0.5 * VT, -0.5 * VT]) {
        let dvt = (v0 + w - row.velocity[2]).abs();
        // 1 %: as the wall test, the damped normal force turns slightly attractive at the end of
        // the contact where Coulomb uses |F_n| (~0.2 % extra impulse for e = 0.9165); the normal
        // force's z impulse cancels only to first order (the damped force peaks before
        // mid-contact, by ~3 % of t_c: VT 0.03 t_c / d / mu ~ 0.2 % more); time discretisation.
        // A history lost at the migration costs more: the spring restarts at zero and grows by
        // k_t VT dt a step back to the limit mu F_n (dropping the migrants' histories on
        // purpose gave dv_t 2.6 % low in the side-by-side case, and no bitwise match).
        assert!(
            approx::abs_diff_eq!(dvt, expect, epsilon = 0.01 * expect),
            "particle {}: dv_t = {dvt:.6e}, mu (1 + e) v_n / 2 = {expect:.6e}",
            row.id
        );
    }
    s
}
