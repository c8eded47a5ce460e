//! The front-face pipeline against synthetic records whose answers are known analytically:
//! particles on a regular lattice in the front layer carrying a prescribed velocity field.

use approx::assert_relative_eq;
use metrics::front::csv_io::{CsvReader, CsvWriter};
use metrics::front::isoline::isoline;
use metrics::front::record::Truncation;
use metrics::front::{
    front_map, Frame, FrontError, FroudeSettings, ParticleRecord, Penetration, RecordHeader,
    RecordReader, RecordWriter, TimeAverage,
};

/// The study's bed: W and d_p (m), g (m/s^2).
const W: f64 = 0.2858;
const DP: f64 = 0.001231;
const G: f64 = 9.81;

fn settings() -> FroudeSettings {
    FroudeSettings::study(W, DP)
}

/// sqrt(g d_p), m/s: the velocity of Fr = 1.
fn fr_unit() -> f64 {
    (G * DP).sqrt()
}

/// Lattice spacing: three particles per half-window cell (h/2 = W/80) along each axis, placed
/// symmetrically in the cell, so every window's particles are symmetric about its centre.
/// W/240 = 1.19 mm, about one particle diameter: a dense front layer.
const PER_CELL: usize = 3;

/// One frame of particles at z = d_p (inside the 2 d_p filter) on the lattice over the whole
/// region of interest (x and y in 0..W), with velocity `vel(x, y)` = (u, v).
fn lattice_frame(t: f64, vel: impl Fn(f64, f64) -> (f64, f64)) -> Frame {
    let n = 80 * PER_CELL;
    let s = W / n as f64;
    let mut particles = Vec::with_capacity(n * n);
    for j in 0..n {
        for i in 0..n {
            let (x, y) = ((i as f64 + 0.5) * s, (j as f64 + 0.5) * s);
            let (u, v) = vel(x, y);
            particles.push(ParticleRecord {
                x: x as f32,
                y: y as f32,
                z: DP as f32,
                vx: u as f32,
                vy: v as f32,
                vz: 0.0,
            });
        }
    }
    Frame { t, particles }
}

fn frames_ok(frames: Vec<Frame>) -> impl Iterator<Item = Result<Frame, FrontError>> {
    frames.into_iter().map(Ok)
}

/// Fr(x) = Fr0_L exp(-x / L_L) on the left half, Fr0_R exp(-(W - x) / L_R) on the right half,
/// times y / 0.08 (so the value at the penetration row needs the y interpolation to land on
/// y = 8 cm: a neighbouring window row at 7.86 cm would move the crossing by 0.7 mm).
fn exp_profile(x: f64, y: f64) -> f64 {
    let f = if x < 0.5 * W {
        1.0 * (-x / 0.04).exp()
    } else {
        0.8 * (-(W - x) / 0.05).exp()
    };
    f * y / 0.08
}

#[test]
fn penetration_of_an_exponential_jet_profile_matches_the_analytic_crossing() {
    let frames: Vec<Frame> = (0..3)
        .map(|k| lattice_frame(k as f64 * 1e-3, |x, y| (0.0, exp_profile(x, y) * fr_unit())))
        .collect();
    let map = front_map(frames_ok(frames), settings()).unwrap();
    assert_eq!(map.frames, 3);
    // Analytic crossings of Fr = 0.15 at y = 8 cm: x* = L ln(Fr0 / 0.15).
    let left = 0.04 * (1.0f64 / 0.15).ln();
    let right = 0.05 * (0.8f64 / 0.15).ln();
    // Tolerance 1.5e-4 m (0.12 d_p, 2 % of a window): the window mean of exp over the window's
    // six symmetric lattice columns exceeds exp at the centre by <delta^2>/(2 L^2) = 1.3e-3
    // (L = 4 cm), moving the crossing by L * 1.3e-3 = 5e-5 m; linear interpolation between
    // centres h/2 = 3.6 mm apart overestimates a convex exp by at most (h/2)^2/(8 L^2) = 1e-3,
    // another 4e-5 m. The y direction is linear: exact.
    let pl = map.penetration_left.value().expect("a left crossing");
    let pr = map.penetration_right.value().expect("a right crossing");
    assert!(
        approx::abs_diff_eq!(pl, left, epsilon = 1.5e-4),
        "P_jL {pl} vs analytic {left}"
    );
    assert!(
        approx::abs_diff_eq!(pr, right, epsilon = 1.5e-4),
        "P_jR {pr} vs analytic {right}"
    );
}

#[test]
fn a_bed_narrower_than_the_papers_gets_windows_up_to_the_penetration_elevation() {
    // The mini reference bed's width: 40 windows of W / 40 = 1.28 mm stop at 5.1 cm, below
    // y = 8 cm; the study's settings add rows up to one window above it.
    let w = 0.0513;
    let s = FroudeSettings::study(w, DP);
    let h = w / 40.0;
    let rows = (0.08 / h).ceil() as usize + 1;
    assert_eq!((s.coarse_windows, s.rows_windows), (40, rows));
    // the paper's bed keeps its square 40 x 40 region
    assert_eq!(settings().rows_windows, 40);
    // exponential jets narrower in proportion, read at y = 8 cm
    let (l_left, l_right) = (0.008, 0.010);
    let profile = |x: f64, y: f64| {
        let f = if x < 0.5 * w {
            (-x / l_left).exp()
        } else {
            0.8 * (-(w - x) / l_right).exp()
        };
        f * y / 0.08
    };
    let (nx, ny) = (80 * PER_CELL, 2 * rows * PER_CELL);
    let step = w / nx as f64;
    let mut particles = vec![];
    for j in 0..ny {
        for i in 0..nx {
            let (x, y) = ((i as f64 + 0.5) * step, (j as f64 + 0.5) * step);
            particles.push(ParticleRecord {
                x: x as f32,
                y: y as f32,
                z: DP as f32,
                vx: 0.0,
                vy: (profile(x, y) * fr_unit()) as f32,
                vz: 0.0,
            });
        }
    }
    let map = front_map(frames_ok(vec![Frame { t: 0.0, particles }]), s).unwrap();
    assert_eq!((map.x.len(), map.y.len()), (79, 2 * rows - 1));
    assert!(*map.y.last().unwrap() > 0.08);
    let left = l_left * (1.0f64 / 0.15).ln();
    let right = l_right * (0.8f64 / 0.15).ln();
    // Tolerance 5e-5 m: the window mean of exp over its lattice columns (spread h^2 / 12)
    // exceeds the centre value by h^2 / (24 L^2) = 1.1e-3, moving the crossing by 9e-6 m;
    // linear interpolation between centres h/2 apart, (h/2)^2 / (8 L^2) = 8e-4, another 7e-6
    // m; f32 positions and velocities, ~1e-7 relative. The y direction is linear: exact.
    let pl = map.penetration_left.value().expect("a left crossing");
    let pr = map.penetration_right.value().expect("a right crossing");
    assert!(
        approx::abs_diff_eq!(pl, left, epsilon = 5e-5),
        "P_jL {pl} vs analytic {left}"
    );
    assert!(
        approx::abs_diff_eq!(pr, right, epsilon = 5e-5),
        "P_jR {pr} vs analytic {right}"
    );
}

/// u = 0.375, v = 0.5 m/s (exact in f32): |U| = 0.625 m/s.
fn uniform(_: f64, _: f64) -> (f64, f64) {
    (0.375, 0.5)
}

#[test]
fn a_uniform_field_gives_its_froude_number_everywhere_and_merged_jets() {
    let frames = vec![lattice_frame(0.0, uniform), lattice_frame(0.001, uniform)];
    let map = front_map(frames_ok(frames), settings()).unwrap();
    let fr = 0.625 / fr_unit();
    assert_eq!(map.x.len(), 79);
    assert_eq!(map.y.len(), 79);
    // 1e-12: each window's value is a sum of <= 36 equal f32-exact velocities divided by their
    // count, then a two-frame mean: only double rounding remains (~1e-16 per operation).
    for v in &map.fr {
        assert_relative_eq!(*v, fr, max_relative = 1e-12);
    }
    assert_relative_eq!(map.fr_mean, fr, max_relative = 1e-12);
    // Fr = 5.7 >= 0.15 across the row: the jets are merged, no penetration (the paper's "-").
    assert_eq!(map.penetration_left, Penetration::Merged);
    assert_eq!(map.penetration_right, Penetration::Merged);
}

#[test]
fn a_slow_uniform_field_does_not_reach_the_threshold() {
    let frames = vec![lattice_frame(0.0, |_, _| (0.0, 0.1 * fr_unit()))];
    let map = front_map(frames_ok(frames), settings()).unwrap();
    assert_eq!(map.penetration_left, Penetration::NotReached);
    assert_eq!(map.penetration_right, Penetration::NotReached);
    assert_eq!(map.penetration_left.to_string(), "nan");
}

#[test]
fn the_window_centres_are_the_piv_grid() {
    let map = front_map(frames_ok(vec![lattice_frame(0.0, uniform)]), settings()).unwrap();
    // 79 windows of edge W/40 at 50 % overlap: centres (k + 1) W / 80, the last W - W/80.
    // 1e-15 m: one rounding of the product.
    let h = W / 40.0;
    for (k, c) in map.x.iter().enumerate() {
        assert_relative_eq!(*c, (k + 1) as f64 * h / 2.0, max_relative = 1e-15);
    }
    assert_relative_eq!(map.x[78], W - h / 2.0, max_relative = 1e-15);
}

#[test]
fn particles_deeper_than_the_filter_change_nothing() {
    let base = lattice_frame(0.0, |x, y| (0.0, exp_profile(x, y) * fr_unit()));
    let mut with_deep = base.clone();
    // Fast particles at 3 d_p (behind the 2 d_p filter) and at 2.5 d_p, everywhere.
    for p in base.particles.iter().step_by(7) {
        for depth in [2.5, 3.0, 9.0] {
            with_deep.particles.push(ParticleRecord {
                z: (depth * DP) as f32,
                vx: 40.0,
                vy: -60.0,
                ..*p
            });
        }
    }
    let a = front_map(frames_ok(vec![base]), settings()).unwrap();
    let b = front_map(frames_ok(vec![with_deep]), settings()).unwrap();
    assert_eq!(a.fr, b.fr);
    assert_eq!(a.penetration_left, b.penetration_left);
    assert_eq!(a.fr_mean, b.fr_mean);
    // A deeper filter sees them: the filter is what kept them out.
    let mut deep = settings();
    deep.depth = 10.0;
    let c = front_map(
        frames_ok(vec![lattice_frame(0.0, |x, y| {
            (0.0, exp_profile(x, y) * fr_unit())
        })]),
        deep,
    )
    .unwrap();
    assert_eq!(a.fr, c.fr, "same particles at z = d_p");
}

/// Cells (half-windows) [20, 30) in x and [30, 36) in y emptied.
fn without_block(mut f: Frame) -> Frame {
    let c = W / 80.0;
    f.particles.retain(|p| {
        let (i, j) = (f64::from(p.x) / c, f64::from(p.y) / c);
        !((20.0..30.0).contains(&i) && (30.0..36.0).contains(&j))
    });
    f
}

#[test]
fn windows_that_never_hold_a_particle_are_nan_and_left_out() {
    let frames = vec![without_block(lattice_frame(0.0, uniform))];
    let map = front_map(frames_ok(frames), settings()).unwrap();
    let fr = 0.625 / fr_unit();
    // A window spans cells k and k + 1: it is empty when both are in the emptied block, i.e.
    // k in 20..=28 (9) along x and 30..=34 (5) along y: 45 windows, all others intact.
    let mut nan = 0;
    for j in 0..79 {
        for i in 0..79 {
            let v = map.at(i, j);
            let empty = (20..=28).contains(&i) && (30..=34).contains(&j);
            if empty {
                assert!(v.is_nan(), "window ({i}, {j}) should be NaN, is {v}");
                nan += 1;
            } else {
                // Same 1e-12 as the uniform field: rounding only.
                assert_relative_eq!(v, fr, max_relative = 1e-12);
            }
        }
    }
    assert_eq!(nan, 45);
    // The mean over the occupied windows is still the field's value (NaN left out, not zero).
    assert_relative_eq!(map.fr_mean, fr, max_relative = 1e-12);
}

#[test]
fn a_window_empty_in_one_frame_is_averaged_over_the_frames_it_was_occupied() {
    let v = 0.3 * fr_unit();
    let full = lattice_frame(0.0, |_, _| (0.0, v));
    let mut half = lattice_frame(0.001, |_, _| (0.0, v));
    half.particles.retain(|p| f64::from(p.x) < 0.5 * W);
    let map = front_map(frames_ok(vec![full, half]), settings()).unwrap();
    // Counting the empty frame as zero would halve the right half: Fr 0.15 instead of 0.3.
    // 1e-6: v is rounded to f32 in the record (relative 6e-8).
    for w in &map.fr {
        assert_relative_eq!(*w, 0.3, max_relative = 1e-6);
    }
}

#[test]
fn components_are_averaged_before_the_magnitude_and_the_option_averages_speeds() {
    let v = 0.5 * fr_unit();
    let frames = || {
        (0..4)
            .map(|k| {
                let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
                lattice_frame(k as f64 * 1e-3, move |_, _| (0.0, sign * v))
            })
            .collect::<Vec<_>>()
    };
    // Up and down in turn: the mean velocity vector is zero, the mean speed is v.
    let comp = front_map(frames_ok(frames()), settings()).unwrap();
    // 1e-12 absolute: +v and -v cancel exactly in f64 sums of equal f32 values.
    assert!(comp.fr_mean.abs() < 1e-12, "components: {}", comp.fr_mean);
    let mut s = settings();
    s.time_average = TimeAverage::Magnitude;
    let mag = front_map(frames_ok(frames()), s).unwrap();
    // 1e-6: v is rounded to f32 in the record.
    assert_relative_eq!(mag.fr_mean, 0.5, max_relative = 1e-6);
}

#[test]
fn a_window_pools_its_particles_rather_than_averaging_cell_means() {
    let c = W / 80.0;
    let p = |x: f64, vy: f32| ParticleRecord {
        x: x as f32,
        y: (0.5 * c) as f32,
        z: DP as f32,
        vx: 0.0,
        vy,
        vz: 0.0,
    };
    // Cell 0: one particle at 1 m/s; cell 1: three at rest. Window 0 covers cells 0 and 1.
    let frame = Frame {
        t: 0.0,
        particles: vec![
            p(0.5 * c, 1.0),
            p(1.2 * c, 0.0),
            p(1.5 * c, 0.0),
            p(1.8 * c, 0.0),
        ],
    };
    let map = front_map(frames_ok(vec![frame]), settings()).unwrap();
    // Particle mean 1/4 m/s (the mean of the two cells' means would be 1/2). Window 1 covers
    // cells 1 and 2: the resting three only. 1e-12: rounding of a four-term sum.
    assert_relative_eq!(map.at(0, 0), 0.25 / fr_unit(), max_relative = 1e-12);
    assert_eq!(map.at(1, 0), 0.0);
    assert!(map.at(2, 0).is_nan());
}

#[test]
fn the_isoline_of_a_linear_field_is_the_straight_line_of_its_level() {
    let x: Vec<f64> = (0..20).map(|k| k as f64 * 0.01).collect();
    let y = x.clone();
    let f: Vec<f64> = (0..400)
        .map(|k| 2.0 * x[k % 20] + 0.0 * y[k / 20])
        .collect();
    let segs = isoline(&f, &x, &y, 0.25);
    // Linear along every edge: the crossings are exact, x = 0.125 up to rounding (1e-15).
    assert_eq!(segs.len(), 19, "one segment per row of squares");
    for s in &segs {
        for p in s {
            assert_relative_eq!(p.0, 0.125, max_relative = 1e-14);
        }
    }
}

/// A deterministic mix of values for the format tests (a 64-bit LCG, Knuth's constants).
fn mixed_frames(count: usize) -> Vec<Frame> {
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((state >> 40) as f32 / (1u64 << 24) as f32) * 0.28
    };
    (0..count)
        .map(|k| Frame {
            t: 2.0 + k as f64 * 1e-3,
            particles: (0..(50 + 13 * k))
                .map(|_| {
                    ParticleRecord::from_values([
                        next(),
                        next(),
                        next() * 0.04,
                        next() - 0.14,
                        1e-30,
                        -next(),
                    ])
                })
                .collect(),
        })
        .collect()
}

fn header() -> RecordHeader {
    RecordHeader::new(DP, W, 10.0 * DP).unwrap()
}

fn bits(f: &Frame) -> (u64, Vec<[u32; 6]>) {
    (
        f.t.to_bits(),
        f.particles
            .iter()
            .map(|p| p.values().map(f32::to_bits))
            .collect(),
    )
}

#[test]
fn the_binary_record_round_trips_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("front.bin");
    let frames = mixed_frames(5);
    let mut w = RecordWriter::create(&path, header()).unwrap();
    for f in &frames {
        w.append(f).unwrap();
    }
    assert_eq!(w.finish().unwrap(), 5);
    let r = RecordReader::open(&path).unwrap();
    let h = r.header();
    assert_eq!(h.particle_diameter.to_bits(), DP.to_bits());
    assert_eq!(h.bed_width.to_bits(), W.to_bits());
    assert_eq!(h.frame_count, Some(5));
    let back: Vec<Frame> = r.map(Result::unwrap).collect();
    assert_eq!(back.len(), 5);
    for (a, b) in frames.iter().zip(&back) {
        assert_eq!(bits(a), bits(b));
    }
}

#[test]
fn a_truncated_record_keeps_its_complete_frames_and_reports_the_cut() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("front.bin");
    let frames = mixed_frames(3);
    let mut w = RecordWriter::create(&path, header()).unwrap();
    for f in &frames {
        w.append(f).unwrap();
    }
    w.flush().unwrap();
    drop(w); // a crash: never finished, the header still says "streaming"
    let full = std::fs::metadata(&path).unwrap().len();
    let frame_bytes = |n: usize| 16 + 24 * n as u64;
    // Cut ten bytes off the last frame's records.
    let file = std::fs::OpenOptions::new().write(true).open(&path).unwrap();
    file.set_len(full - 10).unwrap();
    let mut r = RecordReader::open(&path).unwrap();
    assert_eq!(r.header().frame_count, None);
    let back: Vec<Frame> = r.by_ref().map(Result::unwrap).collect();
    assert_eq!(back.len(), 2);
    for (a, b) in frames.iter().zip(&back) {
        assert_eq!(bits(a), bits(b));
    }
    let n2 = frames[2].particles.len();
    let offset =
        48 + frame_bytes(frames[0].particles.len()) + frame_bytes(frames[1].particles.len());
    assert_eq!(
        r.truncation(),
        Some(&Truncation {
            frame: 2,
            offset,
            bytes_present: frame_bytes(n2) - 10,
            bytes_expected: frame_bytes(n2),
        })
    );
    assert!(r.truncation().unwrap().to_string().contains("frame 2"));
    // Cut inside the last frame's head: still the two frames and a report.
    file.set_len(offset + 5).unwrap();
    let mut r = RecordReader::open(&path).unwrap();
    assert_eq!(r.by_ref().count(), 2);
    assert_eq!(r.truncation().unwrap().bytes_present, 5);
    // Cut exactly at a frame boundary: nothing is truncated.
    file.set_len(offset).unwrap();
    let mut r = RecordReader::open(&path).unwrap();
    assert_eq!(r.by_ref().count(), 2);
    assert_eq!(r.truncation(), None);
}

#[test]
fn a_corrupt_frame_or_header_is_an_error_not_a_truncation() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("front.bin");
    let mut w = RecordWriter::create(&path, header()).unwrap();
    for f in &mixed_frames(2) {
        w.append(f).unwrap();
    }
    w.finish().unwrap();
    let mut bytes = std::fs::read(&path).unwrap();
    let second = 48 + 16 + 24 * 50;
    bytes[second] = b'X';
    std::fs::write(&path, &bytes).unwrap();
    let results: Vec<_> = RecordReader::open(&path).unwrap().collect();
    assert_eq!(results.len(), 2);
    assert!(results[0].is_ok());
    let e = results[1].as_ref().unwrap_err().to_string();
    assert!(e.contains("frame 1") && e.contains("marker"), "{e}");
    bytes[0] = b'Q';
    std::fs::write(&path, &bytes).unwrap();
    let e = RecordReader::open(&path).err().unwrap().to_string();
    assert!(e.contains("not a front-face record"), "{e}");
}

#[test]
fn the_csv_export_holds_the_binary_content_exactly() {
    let frames = mixed_frames(4);
    let mut csv = CsvWriter::new(Vec::new()).unwrap();
    for f in &frames {
        assert!(csv.write_frame(f).unwrap());
    }
    let text = csv.finish().unwrap();
    assert!(text.starts_with(b"t,x,y,z,vx,vy,vz\n"));
    let back: Vec<Frame> = CsvReader::new(text.as_slice(), "export")
        .unwrap()
        .map(Result::unwrap)
        .collect();
    assert_eq!(back.len(), frames.len());
    for (a, b) in frames.iter().zip(&back) {
        assert_eq!(bits(a), bits(b));
    }
}

fn csv_error(text: &str) -> String {
    match CsvReader::new(text.as_bytes(), "bad.csv") {
        Err(e) => e.to_string(),
        Ok(r) => r
            .map(|f| f.map(|_| ()))
            .collect::<Result<Vec<()>, _>>()
            .expect_err("the CSV should be refused")
            .to_string(),
    }
}

#[test]
fn bad_csv_input_is_refused_with_its_line_and_column() {
    let e = csv_error("t,x,y,z,vx,vy\n0,0,0,0,0,0\n");
    assert!(
        e.contains("line 1") && e.contains("expected exactly `t,x,y,z,vx,vy,vz`"),
        "{e}"
    );
    let e = csv_error("t,x,y,z,vx,vy,vz\n0,0.1,0.1,0,0,0,0\n0,0.1,0.1,0,0,NaN,0\n");
    assert!(
        e.contains("line 3") && e.contains("column vy") && e.contains("NaN"),
        "{e}"
    );
    let e = csv_error(
        "t,x,y,z,vx,vy,vz\n0.002,0.1,0.1,0,0,0,0\n0.003,0,0,0,0,0,0\n0.001,0,0,0,0,0,0\n",
    );
    assert!(
        e.contains("line 4") && e.contains("column t") && e.contains("line 3"),
        "{e}"
    );
    let e = csv_error("t,x,y,z,vx,vy,vz\n0,abc,0,0,0,0,0\n");
    assert!(
        e.contains("line 2") && e.contains("column x") && e.contains("abc"),
        "{e}"
    );
}

#[test]
fn a_record_wider_than_the_bed_is_refused() {
    let mut f = lattice_frame(0.0, uniform);
    f.particles[10].x = 0.31; // beyond W = 0.2858: another bed's record
    let e = front_map(frames_ok(vec![f]), settings())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("x = 0.31") && e.contains("0.2858") && e.contains("particle 10"),
        "{e}"
    );
}

#[test]
fn a_record_header_for_another_bed_or_a_too_deep_filter_is_refused() {
    let s = settings();
    let other = RecordHeader::new(DP, 0.2, 10.0 * DP).unwrap();
    let e = s.check_record(&other).unwrap_err().to_string();
    assert!(e.contains("bed_width") && e.contains("0.2858"), "{e}");
    let mut deep = s;
    deep.depth = 12.0;
    let e = deep.check_record(&header()).unwrap_err().to_string();
    assert!(e.contains("depth") && e.contains("12"), "{e}");
    assert!(s.check_record(&header()).is_ok());
}

#[test]
fn out_of_range_settings_are_refused_by_name() {
    let mut s = settings();
    s.depth = -1.0;
    let e = front_map(frames_ok(vec![]), s).unwrap_err().to_string();
    assert!(e.contains("depth") && e.contains("-1"), "{e}");
    let mut s = settings();
    s.penetration_elevation = 0.5;
    let e = front_map(frames_ok(vec![]), s).unwrap_err().to_string();
    assert!(e.contains("penetration_elevation"), "{e}");
}

#[test]
fn frames_out_of_time_order_are_refused() {
    let frames = vec![lattice_frame(0.002, uniform), lattice_frame(0.001, uniform)];
    let e = front_map(frames_ok(frames), settings())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("frame 1") && e.contains("0.001") && e.contains("0.002"),
        "{e}"
    );
}

#[test]
fn a_resumed_record_keeps_the_frames_up_to_the_resume_time_and_appends_after_them() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("front.bin");
    let frames = mixed_frames(5); // t = 2.000 .. 2.004 s
    let mut w = RecordWriter::create(&path, header()).unwrap();
    for f in &frames {
        w.append(f).unwrap();
    }
    w.finish().unwrap();
    // Resumed from a checkpoint at t = 2.002 s: frames 0..=2 stay, 3 and 4 are redone.
    let (mut w, kept) = RecordWriter::resume(&path, header(), frames[2].t).unwrap();
    assert_eq!(kept, 3);
    // A frame not after the kept ones is refused, as in a fresh record.
    assert!(w.append(&frames[1]).is_err());
    let redo = mixed_frames(7).pop().unwrap(); // another content, t = 2.006 s
    w.append(&redo).unwrap();
    assert_eq!(w.finish().unwrap(), 4);
    let back: Vec<Frame> = RecordReader::open(&path)
        .unwrap()
        .map(Result::unwrap)
        .collect();
    assert_eq!(back.len(), 4);
    for (a, b) in frames[..3].iter().chain([&redo]).zip(&back) {
        assert_eq!(bits(a), bits(b));
    }
    // Another bed's record is not resumed.
    let other = RecordHeader::new(DP, 0.3, 10.0 * DP).unwrap();
    let e = RecordWriter::resume(&path, other, 2.0)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("bed_width") && e.contains("0.2858"), "{e}");
}
