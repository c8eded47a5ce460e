//! VTK snapshots of a run on ranks (`dem_mpi --vtk-dir DIR`): one legacy VTK file of the whole
//! bed per snapshot, written by rank 0 from every rank's owned particles (dem_mpi::snapshot).
//! The colliding blocks on 2 ranks and on a 2 x 2 x 1 grid, with snapshots every 1000 of the
//! 4000 steps: five files (steps 0, 1000, ..., 4000), each holding every particle once; the
//! first the scene's insertion (the one-rank engine's initial state, by id), the last exactly
//! the run's final state (`--state`, by id: the same f64 values, positions, velocities and
//! angular velocities), and the diameters the scene's.

use crate::common::*;
use std::path::Path;

const SCENE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../scenes/mpi/colliding_blocks.toml"
);

/// The arrays of a snapshot: ids, positions, diameters, velocities, angular velocities.
struct Snapshot {
    id: Vec<i32>,
    position: Vec<[f64; 3]>,
    diameter: Vec<f64>,
    velocity: Vec<[f64; 3]>,
    omega: Vec<[f64; 3]>,
}

/// The values after the first `marker` in `bytes`: `count` big-endian items of `size` bytes.
fn after<'a>(bytes: &'a [u8], marker: &str, count: usize, size: usize) -> &'a [u8] {
    let m = marker.as_bytes();
    let at = bytes
        .windows(m.len())
        .position(|w| w == m)
        .unwrap_or_else(|| panic!("no {marker:?} in the snapshot"))
        + m.len();
    &bytes[at..at + count * size]
}

fn read(path: &Path, n: usize) -> Snapshot {
    let b = std::fs::read(path).unwrap();
    assert!(b.starts_with(b"# vtk DataFile Version 3.0\n"));
    let f64s = |s: &[u8]| -> Vec<f64> {
        s.chunks_exact(8)
            .map(|c| f64::from_be_bytes(c.try_into().unwrap()))
            .collect()
    };
    let vec3 = |s: &[u8]| -> Vec<[f64; 3]> {
        f64s(s)
            .chunks_exact(3)
            .map(|v| [v[0], v[1], v[2]])
            .collect()
    };
    Snapshot {
        position: vec3(after(&b, &format!("POINTS {n} double\n"), 3 * n, 8)),
        id: after(&b, &format!("id 1 {n} int\n"), n, 4)
            .chunks_exact(4)
            .map(|c| i32::from_be_bytes(c.try_into().unwrap()))
            .collect(),
        diameter: f64s(after(&b, &format!("diameter 1 {n} double\n"), n, 8)),
        velocity: vec3(after(&b, &format!("velocity 3 {n} double\n"), 3 * n, 8)),
        omega: vec3(after(&b, &format!("omega 3 {n} double\n"), 3 * n, 8)),
    }
}

/// The indices of `s` in the order of its ids (each id once).
fn by_id(s: &Snapshot) -> Vec<usize> {
    let mut k: Vec<usize> = (0..s.id.len()).collect();
    k.sort_by_key(|&i| s.id[i]);
    k
}

#[test]
fn snapshots_of_the_ranks_hold_the_whole_bed() {
    let text = std::fs::read_to_string(SCENE)
        .unwrap()
        .replace("vtk_interval = 0.0", "vtk_interval = 2.5e-4");
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("blocks.toml");
    std::fs::write(&scene, &text).unwrap();
    let (start, _) = one_rank(&text, 0);
    let n = start.particles.len();
    for (np, decomposition) in [(2, &[][..]), (4, &["--grid", "2x2x1"][..])] {
        let out = dir.path().join(format!("vtk_{np}"));
        let state = dir.path().join(format!("final_{np}.bin"));
        let mut args = vec![
            scene.to_str().unwrap(),
            "--steps",
            "4000",
            "--vtk-dir",
            out.to_str().unwrap(),
            "--state",
            state.to_str().unwrap(),
        ];
        args.extend(decomposition);
        mpirun_ok(np, &args);
        let mut files: Vec<String> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
            .collect();
        files.sort();
        let want: Vec<String> = (0..=4)
            .map(|k| format!("particles_step_{:09}.vtk", 1000 * k))
            .collect();
        assert_eq!(files, want, "-np {np}: the snapshots");
        // the first: the insertion, every particle once
        let first = read(&out.join(&want[0]), n);
        let order = by_id(&first);
        let ids: Vec<i32> = order.iter().map(|&i| first.id[i]).collect();
        let want_ids: Vec<i32> = (1..=n as i32).collect();
        assert_eq!(ids, want_ids, "-np {np}: every particle once");
        let p = &start.particles;
        let mut start_order: Vec<usize> = (0..n).collect();
        start_order.sort_by_key(|&i| p.id[i]);
        for (&i, &j) in order.iter().zip(&start_order) {
            assert_eq!(
                first.position[i], p.position[j],
                "-np {np}: start of {}",
                p.id[j]
            );
            assert_eq!(first.diameter[i], 2.0 * p.radius[j]);
        }
        // the last: the final state, bit for bit
        let last = read(&out.join(&want[4]), n);
        let rows = read_state(&state);
        for (&i, r) in by_id(&last).iter().zip(&rows) {
            assert_eq!(last.id[i] as u32, r.id);
            assert_eq!(last.position[i], r.position, "-np {np}: particle {}", r.id);
            assert_eq!(last.velocity[i], r.velocity);
            assert_eq!(last.omega[i], r.omega);
        }
    }
}
