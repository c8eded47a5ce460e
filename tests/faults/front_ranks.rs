//! The front-face record (`[coupling.front_record]`) of a coupled run on DEM ranks: rank 0
//! gathers every rank's owned particles within the record's depth and writes each frame
//! (dem_mpi::front). Reference: the one-process DEM side's record of the same run. The scene:
//! the small jet bed of the extreme cases (scenes/validation/jet_extreme.toml: the paper's
//! beads, jets and grid, its semicircular `jet_bed` walls, which the record's bed coordinates
//! need) with its lattice loosened to a centre distance of 1.25 d (solid fraction 0.38, below
//! the coupling's max_solid_fraction: no cell overfull, so no owner redistributes an excess
//! among its own cells and the runs are one realisation up to reassociated sums, docs/mpi.md),
//! K = 30 fluid steps of the native side (3.2e-5 s) with frames at 400 kHz, the record 10 d_p deep
//! (most of the 1.8 cm deep bed). On 2 slabs and on a 2 x 1 x 2 grid the record must hold the
//! same frames at the same times (1e-12 s: sums of step lengths) with the same particles:
//! sorted, every record within one f32 rounding of the one-process record (positions 1e-8 m:
//! f32 steps are 1.9e-9 m below 3 cm; velocities 2e-6 m/s: f32 steps are 4.8e-7 m/s below 8
//! m/s), the runs' own difference being ~1e-14 m.

use crate::support::resume::run_script;
use crate::support::root;
use metrics::front::{Frame, RecordReader};
use std::path::PathBuf;

const K: u64 = 30;

/// target/validation/scenes/NAME.toml: the loosened jet bed with its front record.
fn scene(name: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("scenes/validation/jet_extreme.toml")).unwrap();
    let mut t: toml::Table = text.parse().unwrap();
    t.insert("name".into(), toml::Value::String(name.into()));
    let insert = t["insert"].as_array_mut().unwrap()[0]
        .as_table_mut()
        .unwrap();
    insert.insert("spacing".into(), toml::Value::Float(1.25));
    let mut front = toml::Table::new();
    front.insert("rate_hz".into(), toml::Value::Float(4.0e5));
    front.insert("depth".into(), toml::Value::Float(10.0));
    t["coupling"]
        .as_table_mut()
        .unwrap()
        .insert("front_record".into(), toml::Value::Table(front));
    let dir = root().join("target/validation/scenes");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, toml::to_string(&t).unwrap()).unwrap();
    p
}

/// The frames of the run of scene `name` for K steps with the DEM options `ranks`.
fn frames(name: &str, ranks: &[&str]) -> Vec<Frame> {
    let k = K.to_string();
    let mut args = vec!["--force", "--steps", &k];
    args.extend(ranks);
    let out = run_script(&scene(name), &args);
    assert!(out.status.success(), "{name} {args:?} failed");
    let path = root().join(format!("target/runs/{name}_steps{K}/dem/front.bin"));
    let mut r = RecordReader::open(&path).unwrap();
    let frames: Vec<Frame> = r.by_ref().map(Result::unwrap).collect();
    assert_eq!(
        r.header().frame_count,
        Some(frames.len() as u64),
        "{name}: finished"
    );
    frames
}

#[test]
fn dem_ranks_write_the_one_process_front_record() {
    let _serial = crate::serial();
    let one = frames("front_ranks_one", &[]);
    assert!(one.len() >= 5, "{} frames", one.len());
    assert!(
        one.iter().all(|f| f.particles.len() > 500),
        "the front layer holds beads"
    );
    let by_position = |f: &Frame| {
        let mut p = f.particles.clone();
        p.sort_by(|a, b| (a.y, a.x, a.z).partial_cmp(&(b.y, b.x, b.z)).unwrap());
        p
    };
    for (name, ranks) in [
        ("front_ranks_slabs", &["--ranks", "2"][..]),
        ("front_ranks_grid", &["--ranks", "4", "--grid", "2x1x2"][..]),
    ] {
        let many = frames(name, ranks);
        assert_eq!(many.len(), one.len(), "{ranks:?}: frames");
        let (mut dx, mut dv) = (0.0f64, 0.0f64);
        for (a, b) in one.iter().zip(&many) {
            assert!(
                (a.t - b.t).abs() < 1e-12,
                "{ranks:?}: frame at {} and {}",
                a.t,
                b.t
            );
            assert_eq!(
                a.particles.len(),
                b.particles.len(),
                "{ranks:?}: beads in the frame at {}",
                a.t
            );
            for (p, q) in by_position(a).iter().zip(&by_position(b)) {
                for (u, w) in [(p.x, q.x), (p.y, q.y), (p.z, q.z)] {
                    dx = dx.max(f64::from((u - w).abs()));
                }
                for (u, w) in [(p.vx, q.vx), (p.vy, q.vy), (p.vz, q.vz)] {
                    dv = dv.max(f64::from((u - w).abs()));
                }
            }
        }
        println!(
            "{ranks:?}: {} frames of {}..{} beads; largest difference from one process {dx:e} m, {dv:e} m/s",
            many.len(),
            many.iter().map(|f| f.particles.len()).min().unwrap(),
            many.iter().map(|f| f.particles.len()).max().unwrap()
        );
        assert!(dx <= 1e-8, "{ranks:?}: positions differ by {dx:e} m");
        assert!(dv <= 2e-6, "{ranks:?}: velocities differ by {dv:e} m/s");
    }
}
