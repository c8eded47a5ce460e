//! Reproducibility promises: bitwise identical states for 1 and 2 threads, and a checkpoint
//! resumed bitwise identically to a straight run. Plus the neighbour list against a brute-force
//! O(N^2) oracle.

use crate::common::*;
use dem::vec3::*;

/// The dense bed of the shared helpers with the default law.
fn default_law_bed(edge: f64) -> String {
    crate::common::dense_bed_scene("spring_dashpot", edge, false)
}

fn run_with_threads(threads: usize, steps: u64) -> dem::Simulation {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut sim = build(&default_law_bed(0.03));
        sim.run_steps(steps).unwrap();
        sim
    })
}

#[test]
fn one_and_two_threads_give_bitwise_identical_states() {
    let a = run_with_threads(1, 1000);
    let b = run_with_threads(2, 1000);
    assert!(
        a.neighbours.chunk_len < a.particles.len() / 2,
        "test must span several chunks"
    );
    assert!(
        a.stats.pair_contacts > 10_000,
        "bed must be dense: {}",
        a.stats.pair_contacts
    );
    assert_eq!(
        a.particles, b.particles,
        "particle state differs between 1 and 2 threads"
    );
    assert_eq!(a.neighbours.history, b.neighbours.history);
    assert_eq!(a.stats, b.stats);
}

#[test]
fn checkpoint_resume_is_bitwise_identical() {
    let mut straight = build(&default_law_bed(0.02));
    let mut first = straight.clone();
    straight.run_steps(600).unwrap();
    first.run_steps(250).unwrap();
    let mut resumed = through_checkpoint(&first, "cp");
    resumed.run_steps(350).unwrap();
    assert!(
        straight.neighbours.builds > 1,
        "resume must cross a neighbour rebuild"
    );
    assert_eq!(straight.particles, resumed.particles);
    assert_eq!(straight.neighbours, resumed.neighbours);
}

#[test]
fn run_command_resume_matches_straight_run() {
    // Through the run driver: stop after 200 steps (as Ctrl-C would), resume, compare.
    let dir = std::env::temp_dir().join(format!("dem_run_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("scene.toml");
    let text =
        crate::common::with_value(&default_law_bed(0.015), &["simulation", "duration"], 1.2e-4);
    std::fs::write(&scene, text).unwrap();
    let opts = |sub: &str, max| dem::run::RunOptions {
        progress: None,
        stop: None,
        max_steps: max,
        output_dir: Some(dir.join(sub)),
    };
    let straight = dem::run::run(Some(&scene), None, &opts("a", None)).unwrap();
    let part = dem::run::run(Some(&scene), None, &opts("b", Some(200))).unwrap();
    assert!(matches!(part.end, dem::run::RunEnd::Interrupted));
    let resumed = dem::run::run(None, Some(&part.checkpoint), &opts("b", None)).unwrap();
    assert_eq!(straight.sim.step, resumed.sim.step);
    assert_eq!(straight.sim.particles, resumed.sim.particles);
    let csv_a = std::fs::read_to_string(dir.join("a/timeseries.csv")).unwrap();
    let csv_b = std::fs::read_to_string(dir.join("b/timeseries.csv")).unwrap();
    assert_eq!(csv_a, csv_b, "time series of the resumed run differs");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn neighbour_list_finds_every_contact_of_a_brute_force_search() {
    let mut sim = build(&default_law_bed(0.015));
    sim.run_steps(50).unwrap();
    let p = &sim.particles;
    let mut brute = 0u64;
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            if norm(sub(p.position[i], p.position[j])) < p.radius[i] + p.radius[j] {
                brute += 1;
            }
        }
    }
    assert_eq!(sim.stats.pair_contacts, brute);
}
