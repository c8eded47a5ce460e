//! `jetbed report front` and `jetbed export front` as a user drives them: synthetic front-face
//! records with analytic answers against the study's scene (its bed width and d_p), and bad
//! input refused with a message naming what is wrong and nothing overwritten.

use approx::assert_relative_eq;
use metrics::front::{Frame, ParticleRecord, RecordHeader, RecordWriter};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The study's scene: W = 0.2858 m (its jet_bed wall), d_p = 0.001231 m (parsed only).
fn study_scene() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/jetbed_marginal_eb.toml")
}
const W: f64 = 0.2858;
const DP: f64 = 0.001231;

/// sqrt(g d_p), m/s, g = 9.81: the velocity of Fr = 1.
fn fr_unit() -> f64 {
    (9.81 * DP).sqrt()
}

/// Particles at z = d_p, three per half-window cell (W/80) along each axis placed symmetrically
/// in it, over x and y in 0..W; the vertical velocity `v(x)`.
fn frame(t: f64, v: impl Fn(f64) -> f64) -> Frame {
    let n = 240;
    let s = W / n as f64;
    let particles = (0..n * n)
        .map(|k| {
            let (x, y) = (((k % n) as f64 + 0.5) * s, ((k / n) as f64 + 0.5) * s);
            ParticleRecord {
                x: x as f32,
                y: y as f32,
                z: DP as f32,
                vx: 0.0,
                vy: v(x) as f32,
                vz: 0.0,
            }
        })
        .collect();
    Frame { t, particles }
}

/// Fr = 0.6 (1 - x / 0.1) from the left wall up to 10 cm, mirrored from the right, 0 between.
fn linear_jets(x: f64) -> f64 {
    let from_wall = x.min(W - x);
    0.6 * (1.0 - from_wall / 0.1).max(0.0) * fr_unit()
}

fn write_bin(path: &Path, width: f64, frames: &[Frame]) {
    let mut w =
        RecordWriter::create(path, RecordHeader::new(DP, width, 10.0 * DP).unwrap()).unwrap();
    for f in frames {
        w.append(f).unwrap();
    }
    w.finish().unwrap();
}

fn jetbed(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_jetbed"))
        .args(args)
        .output()
        .expect("jetbed runs")
}

/// The value of the `name: value` line of stdout.
fn value(out: &Output, name: &str) -> String {
    let text = String::from_utf8_lossy(&out.stdout);
    text.lines()
        .find_map(|l| l.strip_prefix(&format!("{name}: ")))
        .unwrap_or_else(|| panic!("no `{name}:` line in {text}"))
        .to_string()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `jetbed report front INPUT --scene SCENE --out OUT`, which must succeed.
fn report_front_ok(input: &Path, scene: &Path, out: &Path) -> Output {
    let o = jetbed(&[
        "report",
        "front",
        s(input),
        "--scene",
        s(scene),
        "--out",
        s(out),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

#[test]
fn report_front_reads_the_penetration_of_linear_jets_from_a_run_folder() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run1");
    std::fs::create_dir_all(run.join("dem")).unwrap();
    let frames = [frame(2.0, linear_jets), frame(2.001, linear_jets)];
    write_bin(&run.join("dem/front.bin"), W, &frames);
    let out = jetbed(&["report", "front", s(&run), "--scene", s(&study_scene())]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Fr = 0.15 where 0.6 (1 - x/0.1) = 0.15: 7.5 cm from each wall. The profile is linear over
    // every window near the crossing (they end 2 cm short of the kink at 10 cm) and each
    // window's particles are symmetric about its centre, so window means and the interpolation
    // are exact; 1e-7 m covers the f32 rounding of the velocities (relative 6e-8 of Fr, at
    // dFr/dx = 6 /m).
    let left: f64 = value(&out, "penetration_left").parse().unwrap();
    let right: f64 = value(&out, "penetration_right").parse().unwrap();
    assert!(
        approx::abs_diff_eq!(left, 0.075, epsilon = 1e-7),
        "P_jL = {left}"
    );
    assert!(
        approx::abs_diff_eq!(right, 0.075, epsilon = 1e-7),
        "P_jR = {right}"
    );
    assert_eq!(value(&out, "frames"), "2");
    // Default output: <input stem>_front beside the run folder.
    let maps = dir.path().join("run1_front");
    let csv = std::fs::read_to_string(maps.join("froude_map.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("x,y,fr"));
    assert_eq!(lines.count(), 79 * 79);
    let png = std::fs::read(maps.join("froude_map.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}

#[test]
fn report_front_of_a_uniform_field_from_binary_and_exported_csv() {
    let dir = tempfile::tempdir().unwrap();
    let bin = dir.path().join("uniform.bin");
    let v = 0.4 * fr_unit();
    write_bin(&bin, W, &[frame(0.0, |_| v), frame(0.001, |_| v)]);
    let csv = dir.path().join("uniform.csv");
    let exp = jetbed(&["export", "front", s(&bin), "--csv", s(&csv)]);
    assert!(
        exp.status.success(),
        "{}",
        String::from_utf8_lossy(&exp.stderr)
    );
    assert_eq!(value(&exp, "rows"), (2 * 240 * 240).to_string());
    for input in [&bin, &csv] {
        let out_dir = dir.path().join(format!(
            "maps_{}",
            input.extension().unwrap().to_str().unwrap()
        ));
        let out = report_front_ok(input, &study_scene(), &out_dir);
        // Fr = 0.4 everywhere: the mean is 0.4; 1e-6 covers the f32 rounding of v (6e-8) and
        // the printed shortest-round-trip digits.
        let fr: f64 = value(&out, "fr_mean").parse().unwrap();
        assert_relative_eq!(fr, 0.4, max_relative = 1e-6);
        // Fr >= 0.15 across the row at 8 cm: the jets have merged, printed as nan.
        assert_eq!(value(&out, "penetration_left"), "nan");
        assert_eq!(value(&out, "penetration_right"), "nan");
        assert!(out_dir.join("froude_map.png").is_file());
    }
}

#[test]
fn report_front_of_coarse_grained_parcels_gives_the_real_beads_froude_number() {
    // The study's scene with parcels of alpha = 1.2 real beads' diameters (1.4772 mm, within
    // the fluid cell's limit at dx = 1.71 mm): the record holds parcels, its header states
    // their diameter, and the uniform field v = 0.4 sqrt(g d_p) must read Fr = 0.4 of the real
    // beads (d_p = 1.231 mm), not 0.4 / sqrt(1.2) = 0.365 of the parcels. (`impact_speed` is
    // required with jets; the report runs no DEM, so its value does not matter here.)
    let dir = tempfile::tempdir().unwrap();
    let alpha = 1.2;
    let scene = dir.path().join("coarse.toml");
    std::fs::write(
        &scene,
        format!(
            "base = {:?}\nname = \"coarse_front\"\n[fidelity]\ncoarse_grain = {alpha}\nimpact_speed = 1.0\n",
            study_scene().display().to_string()
        ),
    )
    .unwrap();
    let bin = dir.path().join("parcels.bin");
    let v = 0.4 * fr_unit();
    let header = RecordHeader::new(alpha * DP, W, 10.0 * alpha * DP).unwrap();
    let mut w = RecordWriter::create(&bin, header).unwrap();
    for f in [frame(0.0, |_| v), frame(0.001, |_| v)] {
        w.append(&f).unwrap();
    }
    w.finish().unwrap();
    let out_dir = dir.path().join("maps");
    let out = report_front_ok(&bin, &scene, &out_dir);
    // as the resolved uniform field above: f32 rounding and printed digits
    let fr: f64 = value(&out, "fr_mean").parse().unwrap();
    assert_relative_eq!(fr, 0.4, max_relative = 1e-6);
}

/// An output folder holding a previous result, to check a failed report leaves it alone.
fn previous_result(dir: &Path) -> PathBuf {
    let out = dir.join("maps");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("froude_map.csv"), "previous").unwrap();
    out
}

fn refused(args: &[&str], out: &Path, expect: &[&str]) {
    let o = jetbed(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "should fail: {args:?}");
    for e in expect {
        assert!(err.contains(e), "`{e}` not in: {err}");
    }
    assert_eq!(
        std::fs::read_to_string(out.join("froude_map.csv")).unwrap(),
        "previous"
    );
    assert!(!out.join("froude_map.png").exists());
    let left: Vec<_> = std::fs::read_dir(out).unwrap().collect();
    assert_eq!(left.len(), 1, "no temporary file left behind");
}

#[test]
fn bad_input_is_refused_by_name_and_overwrites_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = previous_result(dir.path());
    let bin = dir.path().join("ok.bin");
    write_bin(&bin, W, &[frame(0.0, linear_jets)]);

    // A scene without a jet bed (a box): no bed width.
    let boxed = dir.path().join("box.toml");
    std::fs::write(
        &boxed,
        r#"
name = "box"
[simulation]
duration = 0.01
[contact]
law = "spring_dashpot"
spring_constant = 5.0e5
restitution = 0.9
friction = 0.2
[[walls]]
type = "box"
lo = [0.0, 0.0, 0.0]
hi = [0.01, 0.01, 0.01]
[[insert]]
type = "particle"
position = [0.005, 0.005, 0.005]
diameter = 0.001231
density = 2615.0
"#,
    )
    .unwrap();
    refused(
        &[
            "report",
            "front",
            s(&bin),
            "--scene",
            s(&boxed),
            "--out",
            s(&out),
        ],
        &out,
        &["no jet bed", "jet_bed"],
    );

    // A record of another bed: its header's width is not the scene's.
    let wide = dir.path().join("wide.bin");
    write_bin(&wide, 0.35, &[frame(0.0, linear_jets)]);
    let scene = study_scene();
    refused(
        &[
            "report",
            "front",
            s(&wide),
            "--scene",
            s(&scene),
            "--out",
            s(&out),
        ],
        &out,
        &["bed_width", "0.35", "0.2858"],
    );

    // A CSV (no header geometry) with a particle beyond the scene's bed width.
    let csv = dir.path().join("beyond.csv");
    std::fs::write(
        &csv,
        "t,x,y,z,vx,vy,vz\n0,0.1,0.1,0.001,0,0,0\n0,0.3,0.1,0.001,0,0,0\n",
    )
    .unwrap();
    refused(
        &[
            "report",
            "front",
            s(&csv),
            "--scene",
            s(&scene),
            "--out",
            s(&out),
        ],
        &out,
        &["x = 0.3", "0.2858", "does not match"],
    );

    // CSV: wrong header, NaN, time going back.
    let cases = [
        (
            "t,x,y,z,u,v,w\n0,0.1,0.1,0,0,0,0\n",
            vec!["line 1", "t,x,y,z,vx,vy,vz"],
        ),
        (
            "t,x,y,z,vx,vy,vz\n0,0.1,0.1,0,nan,0,0\n",
            vec!["line 2", "column vx", "not finite"],
        ),
        (
            "t,x,y,z,vx,vy,vz\n0.01,0.1,0.1,0,0,0,0\n0.005,0.1,0.1,0,0,0,0\n",
            vec!["line 3", "column t", "0.005"],
        ),
    ];
    for (k, (text, expect)) in cases.iter().enumerate() {
        let p = dir.path().join(format!("bad{k}.csv"));
        std::fs::write(&p, text).unwrap();
        refused(
            &[
                "report",
                "front",
                s(&p),
                "--scene",
                s(&scene),
                "--out",
                s(&out),
            ],
            &out,
            expect,
        );
    }

    // A depth filter deeper than the record holds, and a negative one.
    refused(
        &[
            "report",
            "front",
            s(&bin),
            "--scene",
            s(&scene),
            "--out",
            s(&out),
            "--depth",
            "12",
        ],
        &out,
        &["depth", "12"],
    );
    refused(
        &[
            "report",
            "front",
            s(&bin),
            "--scene",
            s(&scene),
            "--out",
            s(&out),
            "--depth=-1",
        ],
        &out,
        &["depth", "-1"],
    );
}

#[test]
fn export_of_a_corrupt_record_leaves_no_csv() {
    let dir = tempfile::tempdir().unwrap();
    let bin = dir.path().join("bad.bin");
    std::fs::write(
        &bin,
        b"not a record at all, just some bytes long enough for a header",
    )
    .unwrap();
    let csv = dir.path().join("out.csv");
    std::fs::write(&csv, "previous").unwrap();
    let o = jetbed(&["export", "front", s(&bin), "--csv", s(&csv)]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a front-face record"));
    assert_eq!(std::fs::read_to_string(&csv).unwrap(), "previous");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
}
