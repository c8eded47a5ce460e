//! The SIMD pair kernel (`PairKernel::Lanes`) against the scalar reference kernel
//! (`PairKernel::Scalar`, one contact at a time): after hundreds of steps of a dense, agitated
//! bed the whole state (particles, neighbour list with tangential histories, step statistics)
//! must be bitwise equal, for both contact laws, mono- and polydisperse, on 1 and 2 threads.
//! Bitwise, not to a tolerance: the lanes kernel promises the same IEEE operations in the same
//! order, and any reordering would show up as a difference after a few steps of this chaotic
//! bed.

use crate::common::*;
use dem::forces::PairKernel;

fn run(scene: &str, kernel: PairKernel, threads: usize, steps: u64) -> dem::Simulation {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut sim = build(scene);
        sim.pair_kernel = kernel;
        sim.run_steps(steps).unwrap();
        sim
    })
}

fn lanes_equal_scalar(law: &str, poly: bool) {
    let scene = dense_bed_scene(law, 0.02, poly);
    let steps = 400;
    let reference = run(&scene, PairKernel::Scalar, 1, steps);
    let n = reference.particles.len();
    assert!(
        reference.neighbours.chunk_len < n / 2,
        "test must span several chunks"
    );
    // Thousands of simultaneous contacts (sticking and sliding, opening and closing), so that
    // every branch of both laws runs in many lane groups; the bed has expanded into the gaps at
    // the walls by then, so not every bead touches.
    assert!(
        reference.stats.pair_contacts > 1000,
        "bed must be dense: {} contacts for {n} beads",
        reference.stats.pair_contacts
    );
    assert!(
        reference.neighbours.builds > 1,
        "the run must cross a neighbour-list rebuild"
    );
    assert_eq!(
        reference.neighbours.uniform_mass.is_some(),
        !poly,
        "the monodisperse fast path must be on exactly for the monodisperse bed"
    );
    for threads in [1, 2] {
        let fast = run(&scene, PairKernel::Lanes, threads, steps);
        let what = format!("{law}, poly {poly}, {threads} threads");
        assert_eq!(
            reference.particles, fast.particles,
            "particles differ: {what}"
        );
        assert_eq!(
            reference.neighbours, fast.neighbours,
            "lists differ: {what}"
        );
        assert_eq!(reference.stats, fast.stats, "statistics differ: {what}");
    }
}

#[test]
fn lanes_kernel_is_bitwise_the_scalar_kernel_spring_dashpot() {
    lanes_equal_scalar("spring_dashpot", false);
}

#[test]
fn lanes_kernel_is_bitwise_the_scalar_kernel_liggghts_hooke() {
    lanes_equal_scalar("liggghts_hooke", false);
}

#[test]
fn lanes_kernel_is_bitwise_the_scalar_kernel_polydisperse() {
    lanes_equal_scalar("spring_dashpot", true);
    lanes_equal_scalar("liggghts_hooke", true);
}
