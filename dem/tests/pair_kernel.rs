//! The SIMD pair kernel (`PairKernel::Lanes`) against the scalar reference kernel
//! (`PairKernel::Scalar`, one contact at a time): after hundreds of steps of a dense, agitated
//! bed the whole state (particles, neighbour list with tangential histories, step statistics)
//! must be bitwise equal, for both contact laws, mono- and polydisperse, on 1 and 2 threads.
//! Bitwise, not to a tolerance: the lanes kernel promises the same IEEE operations in the same
//! order, and any reordering would show up as a difference after a few steps of this chaotic
//! bed.

mod common;
use common::*;
use dem::forces::PairKernel;

/// Contact block of each law, with the same physical stiffness, restitution and friction.
fn contact(law: &str) -> &'static str {
    match law {
        "liggghts_hooke" => {
            "law = \"liggghts_hooke\"\nkn = 5.0e5\nkt = 142857.14285714287\n\
             gamman = 34719.49137961703\ngammat = 17359.745689808515\nfriction = 0.2173\n\
             gamman_wall = 24550.38779387508\ngammat_wall = 12275.19389693754"
        }
        _ => "law = \"spring_dashpot\"\nspring_constant = 5.0e5\nrestitution = 0.9165\nfriction = 0.2173",
    }
}

/// A closed box filled with hcp lattices compressed by 0.5% of a diameter (the dense bed of
/// the determinism tests); `poly` puts beads of 0.8 d in the upper half, so that effective
/// masses and radius sums differ between pairs.
fn dense_bed(law: &str, edge: f64, poly: bool) -> String {
    let (mid, d2) = if poly {
        (0.5 * edge, 0.8 * D)
    } else {
        (edge, D)
    };
    let upper = if poly {
        format!(
            r#"
[[insert]]
type = "lattice"
lattice = "hcp"
diameter = {d2}
density = {RHO}
spacing = 0.995
lo = [0.0, {mid}, 0.0]
hi = [{edge}, {edge}, {edge}]
velocity = [-0.02, 0.0, 0.01]
"#
        )
    } else {
        String::new()
    };
    format!(
        r#"
name = "dense"
[simulation]
duration = 1.0
gravity = [0.0, -9.81, 0.0]
[contact]
{contact}
[[walls]]
type = "box"
lo = [0.0, 0.0, 0.0]
hi = [{edge}, {edge}, {edge}]
[[insert]]
type = "lattice"
lattice = "hcp"
diameter = {D}
density = {RHO}
spacing = 0.995
lo = [0.0, 0.0, 0.0]
hi = [{edge}, {mid}, {edge}]
velocity = [0.01, 0.0, -0.02]
{upper}"#,
        contact = contact(law)
    )
}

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
    let scene = dense_bed(law, 0.02, poly);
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
        assert_eq!(reference.particles, fast.particles, "particles differ: {what}");
        assert_eq!(reference.neighbours, fast.neighbours, "lists differ: {what}");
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
