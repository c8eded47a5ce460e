//! The single-precision pair kernel (`PairKernel::LanesF32`, the default law only) against the
//! double-precision scalar reference (`PairKernel::Scalar`): one force evaluation of the same
//! agitated dense bed (sticking and sliding contacts, histories from hundreds of steps) with
//! each, the per-particle force and torque differences bounded by the f32 rounding bound of
//! docs/dem.md ("The single-precision pair kernel"); and impacts against the analytic
//! restitution with the f32 kernel.
//!
//! The bound, per contact c of particles i and j (u = 2^-24, f32's unit round-off):
//! |dF_c| <= 64 u S_c with
//! S_c = k_n delta + k_t |s| + (eta_n + eta_t + k_t dt) U + mu (k_n delta + eta_n U),
//! U = |v_i| + |v_j| + r_i |w_i| + r_j |w_j|, s the stored history; the torque on
//! particle p from c is bounded by r_p times the same. The derivation (docs/dem.md) counts the
//! roundings of each step of the law to first order in u (47 u for the largest chain, the
//! tangential dashpot) and rounds up to 64; the particle's bound is the sum over its contacts
//! (the double-precision reduction adds a relative 2^-52 per addition, far below).

use crate::common::*;
use dem::forces::PairKernel;
use dem::vec3::*;

/// The f32 unit round-off.
const U: f64 = 1.0 / (1u64 << 24) as f64;

/// The constant of the per-contact bound (derived in docs/dem.md).
const K_BOUND: f64 = 64.0;

/// The agitated dense bed after `steps` steps of the scalar kernel (the reference's state).
fn agitated_bed(poly: bool, steps: u64) -> dem::Simulation {
    let mut sim = build(&dense_bed_scene("spring_dashpot", 0.02, poly));
    sim.pair_kernel = PairKernel::Scalar;
    sim.run_steps(steps).unwrap();
    sim
}

/// Per particle: the sum of the contact scales S_c of its touching pair contacts (N), and the
/// number of sliding contacts (|k_t s| past mu F_n) among them all.
fn contact_scales(sim: &dem::Simulation) -> (Vec<f64>, usize) {
    let p = &sim.particles;
    let nl = &sim.neighbours;
    let c = &sim.coefficients.pp;
    let mut scale = vec![0.0; p.len()];
    let mut sliding = 0;
    for i in 0..p.len() {
        for e in nl.offsets[i] as usize..nl.offsets[i + 1] as usize {
            let j = nl.partners[e] as usize;
            let (ri, rj) = (p.radius[i], p.radius[j]);
            let delta = ri + rj - norm(sub(p.position[j], p.position[i]));
            if delta <= 0.0 {
                continue;
            }
            let (mi, mj) = (p.mass[i], p.mass[j]);
            let eta_n = c.normal_damping * (mi * mj / (mi + mj)).sqrt() * c.kn.sqrt();
            let eta_t = c.tangential_damping * eta_n;
            let u = norm(p.velocity[i])
                + norm(p.velocity[j])
                + ri * norm(p.omega[i])
                + rj * norm(p.omega[j]);
            let s = norm(nl.history.get(e));
            let normal = c.kn * delta + eta_n * u;
            sliding += usize::from(c.kt * s >= 0.99 * c.friction * c.kn * delta);
            let sc = normal + c.kt * s + (eta_n + eta_t + c.kt * sim.dt) * u + c.friction * normal;
            scale[i] += sc;
            scale[j] += sc;
        }
    }
    (scale, sliding)
}

fn f32_kernel_within_bound(poly: bool) {
    let sim = agitated_bed(poly, 300);
    let (scale, sliding) = contact_scales(&sim);
    let mut reference = sim.clone();
    reference.pair_kernel = PairKernel::Scalar;
    reference.force_stage();
    let mut single = sim.clone();
    single.pair_kernel = PairKernel::LanesF32;
    single.force_stage();
    assert_eq!(
        reference.stats.pair_contacts, single.stats.pair_contacts,
        "the overlap test is the double-precision one in both kernels"
    );
    assert!(
        reference.stats.pair_contacts > 1000 && sliding > 10,
        "the bed must be dense and have sliding contacts: {} contacts, {sliding} sliding",
        reference.stats.pair_contacts
    );
    let (pr, ps) = (&reference.particles, &single.particles);
    let (mut worst_f, mut worst_t, mut largest) = (0.0f64, 0.0f64, 0.0f64);
    for (i, &sc) in scale.iter().enumerate() {
        let bound = K_BOUND * U * sc;
        let df = norm(sub(pr.force[i], ps.force[i]));
        let dt = norm(sub(pr.torque[i], ps.torque[i]));
        assert!(
            df <= bound,
            "force of particle {i}: |dF| = {df:.3e} N above the bound {bound:.3e} N (poly {poly})"
        );
        assert!(
            dt <= pr.radius[i] * bound,
            "torque of particle {i}: |dT| = {dt:.3e} N m above the bound {:.3e} N m (poly {poly})",
            pr.radius[i] * bound
        );
        if sc > 0.0 {
            worst_f = worst_f.max(df / bound);
            worst_t = worst_t.max(dt / (pr.radius[i] * bound));
            largest = largest.max(df / (U * sc));
        }
    }
    // the energy in the springs: a sum of per-contact energies, each within a few u
    let (er, es) = (reference.stats.elastic, single.stats.elastic);
    assert!(
        (er - es).abs() <= 16.0 * U * er,
        "elastic energy {es:e} J against {er:e} J"
    );
    println!(
        "poly {poly}: {} contacts ({sliding} sliding): largest |dF| / (u sum S_c) = {largest:.2}; \
         force at {worst_f:.3} of its bound, torque at {worst_t:.3}; elastic energy rel. diff {:.2e}",
        reference.stats.pair_contacts,
        (er - es).abs() / er
    );
}

#[test]
fn f32_kernel_forces_within_the_rounding_bound_monodisperse() {
    f32_kernel_within_bound(false);
}

#[test]
fn f32_kernel_forces_within_the_rounding_bound_polydisperse() {
    f32_kernel_within_bound(true);
}

#[test]
fn f32_kernel_is_the_same_for_1_and_2_threads() {
    let scene = dense_bed_scene("spring_dashpot", 0.02, true);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut sim = build(&scene);
            sim.pair_kernel = PairKernel::LanesF32;
            sim.run_steps(300).unwrap();
            sim
        })
    };
    let (one, two) = (run(1), run(2));
    assert!(one.neighbours.chunk_len < one.particles.len() / 2);
    assert_eq!(one.particles, two.particles);
    assert_eq!(one.neighbours, two.neighbours);
    assert_eq!(one.stats, two.stats);
}

#[test]
fn f32_kernel_restitution_matches_the_analytic_coefficient() {
    // head-on impacts at dt = tau/20, the tolerance of physics_restitution (e within 0.5 %,
    // tau within 2 %: the time-stepping error, not the kernel's); and the f32 kernel within
    // 1e-5 of the double-precision kernel's e (its rounding, ~1e-7 per step over the ~20
    // steps of a contact, far below the time-stepping error).
    for e in [0.9165, 0.6, 0.99] {
        let (e32, d32) =
            crate::physics_restitution::measure_pair_with(e, 0.05, PairKernel::LanesF32);
        let (e64, _) = crate::physics_restitution::measure_pair_with(e, 0.05, PairKernel::Scalar);
        let tau = analytic_tau(0.5 * bead_mass(), KN, e);
        println!("e = {e}: f32 kernel {e32:.7}, f64 {e64:.7}, duration {d32:.4e} vs {tau:.4e}");
        if e > 0.8 {
            assert!(rel(e32, e) < 0.005, "restitution {e32} vs {e}");
            assert!(rel(d32, tau) < 0.02, "duration {d32} vs {tau}");
        }
        assert!(rel(e32, e64) < 1e-5, "f32 {e32} against f64 {e64}");
    }
}
