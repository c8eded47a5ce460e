//! `[fidelity]`: bad values are refused naming the key, the value and the range; a good one is
//! resolved to parcels by the published scaling (k times alpha f, mass alpha^3, restitution and
//! friction kept, the DEM step times alpha / sqrt(f)) with the real bead kept beside the parcel.

use crate::common::*;
use scene::Scene;

/// A coupled column: 2,000 beads in a 20 x 10 mm box, cells of 2.5 mm, trilinear kernel.
fn column(fidelity: &str, count: usize, dx: f64) -> String {
    let cells = [(0.02 / dx).round(), (0.1 / dx).round(), (0.01 / dx).round()];
    head("fid", 0.01)
        + &spring_dashpot(1.0e3, 0.9165, 0.2173)
        + &closed_box([0.02, 0.1, 0.01])
        + &random_pour(0.001231, 2615.0, count, [0.02, 0.03, 0.01])
        + &format!(
            r#"
[coupling]
drag = {{ WenYu = {{ sphericity = 1.0 }} }}
[fluid]
superficial_velocity = 1.2
end_time = 0.01
dt = 2.0e-4
[fluid.grid]
origin = [0.0, 0.0, 0.0]
dx = {dx}
cells = [{}, {}, {}]
[fluid.geometry]
kind = "box"
{fidelity}
"#,
            cells[0], cells[1], cells[2]
        )
}

fn error_of(text: &str) -> String {
    match Scene::from_str(text, "t.toml") {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

fn assert_names(text: &str, parts: &[&str]) {
    let e = error_of(text);
    for p in parts {
        assert!(e.contains(p), "error `{e}` does not name `{p}`");
    }
}

#[test]
fn out_of_range_factors_are_refused_with_their_range() {
    for (body, key, range) in [
        ("coarse_grain = 0.5", "fidelity.coarse_grain", "[1, 10]"),
        ("coarse_grain = 11.0", "fidelity.coarse_grain", "[1, 10]"),
        ("coarse_grain = nan", "fidelity.coarse_grain", "[1, 10]"),
        (
            "spring_softening = 1.5",
            "fidelity.spring_softening",
            "(0, 1]",
        ),
        (
            "spring_softening = 0.0",
            "fidelity.spring_softening",
            "(0, 1]",
        ),
        ("impact_speed = -1.0", "fidelity.impact_speed", "> 0"),
    ] {
        assert_names(
            &column(&format!("[fidelity]\n{body}\n"), 2000, 0.0025),
            &[key, range],
        );
    }
    assert_names(
        &column("[fidelity]\ncoarse = 2.0\n", 2000, 0.0025),
        &["unknown field", "coarse"],
    );
}

#[test]
fn a_count_the_parcels_cannot_carry_is_refused() {
    // 2000 / 27 = 74.07 parcels: rounds to 74, 0.1 % light: accepted
    let s = Scene::from_str(
        &column("[fidelity]\ncoarse_grain = 3.0\n", 2000, 0.005),
        "t",
    )
    .unwrap();
    let f = s.fidelity.unwrap();
    assert_eq!(f.blocks[0].parcels, Some(74));
    // 100 / 8 = 12.5 parcels: 4 % off the bed's mass
    assert_names(
        &column("[fidelity]\ncoarse_grain = 2.0\n", 100, 0.0025),
        &["insert[0].count", "100", "12.5"],
    );
    // fewer beads than one parcel
    assert_names(
        &column("[fidelity]\ncoarse_grain = 5.0\n", 60, 0.01),
        &["insert[0].count", "60"],
    );
}

#[test]
fn a_parcel_too_large_for_the_cell_is_refused() {
    // alpha 3: a 3.69 mm parcel in 2.5 mm cells: pi/6 (3.69 / 2.5)^3 = 1.68 > 0.7
    assert_names(
        &column("[fidelity]\ncoarse_grain = 3.0\n", 2700, 0.0025),
        &["fidelity.coarse_grain", "3", "coupling.max_solid_fraction"],
    );
    // alpha 2 (2.46 mm) fits: pi/6 (2.462 / 2.5)^3 = 0.50
    Scene::from_str(
        &column("[fidelity]\ncoarse_grain = 2.0\n", 2000, 0.0025),
        "t",
    )
    .unwrap();
}

#[test]
fn an_overlap_past_the_guard_is_refused_and_one_past_one_percent_warned() {
    // k = 1e3 softened 100x, at the gas's 1.2 m/s: overlaps ~47 % of the diameter
    assert_names(
        &column("[fidelity]\nspring_softening = 0.01\n", 2000, 0.0025),
        &["fidelity.spring_softening", "0.01", "peak overlap"],
    );
    let s = Scene::from_str(
        &column("[fidelity]\ncoarse_grain = 2.0\n", 2000, 0.0025),
        "t",
    )
    .unwrap();
    let f = s.fidelity.unwrap();
    // delta_max = v sqrt(m_eff / k) exp(-zeta/sqrt(1-zeta^2) atan(sqrt(1-zeta^2)/zeta)) at the
    // wall (m_eff = m), written out here from the damped oscillator
    let m = 8.0 * 2615.0 * std::f64::consts::PI / 6.0 * 0.001231f64.powi(3);
    let (l, pi) = (0.9165f64.ln().abs(), std::f64::consts::PI);
    let z = l / (pi * pi + l * l).sqrt();
    let s1 = (1.0 - z * z).sqrt();
    let want = 1.2 * (m / 2.0e3).sqrt() * (-z / s1 * (s1 / z).atan()).exp();
    assert!(approx::abs_diff_eq!(
        f.overlap.wall_overlap,
        want,
        epsilon = 1e-12 * want
    ));
    assert_eq!(f.overlap.source, "the superficial gas velocity");
    assert_eq!(f.warnings.len(), 1, "{:?}", f.warnings);
}

#[test]
fn resolution_scales_the_contact_the_particles_and_the_step() {
    let text = column(
        "[fidelity]\ncoarse_grain = 2.0\nspring_softening = 0.5\nimpact_speed = 0.5\n",
        2000,
        0.0025,
    )
    .replace("dt_over_tau = 0.05", "dt = 1.0e-5");
    let s = Scene::from_str(&text, "t").unwrap();
    let d = s.dem().unwrap();
    let dem::scene::ContactSection::SpringDashpot(dem::scene::SpringDashpotParams {
        spring_constant,
        restitution,
        friction,
        ..
    }) = d.contact
    else {
        panic!("spring_dashpot");
    };
    assert_eq!(spring_constant, 1.0e3 * 2.0 * 0.5);
    assert_eq!((restitution, friction), (0.9165, 0.2173));
    let dem::insert::InsertSpec::Random {
        diameter, count, ..
    } = &d.insert[0]
    else {
        panic!("random");
    };
    assert_eq!((*diameter, *count), (2.0 * 0.001231, 250));
    let dt = d.simulation.dt.unwrap();
    assert!(approx::abs_diff_eq!(
        dt,
        1.0e-5 * 2.0 / 0.5f64.sqrt(),
        epsilon = 1e-18
    ));
    let f = s.fidelity.as_ref().unwrap();
    assert_eq!(f.blocks[0].bead_diameter, 0.001231);
    assert_eq!(f.blocks[0].beads, Some(2000));
    assert_eq!(s.beads_per_parcel(), 8.0);
}

#[test]
fn files_without_dem_and_jets_without_a_speed_are_refused() {
    let file = column("[fidelity]\ncoarse_grain = 2.0\n", 2000, 0.0025).replace(
        "type = \"random\"\ndiameter = 0.001231\ndensity = 2615.0\ncount = 2000\nlo = [0.0, 0.0, 0.0]\nhi = [0.02, 0.03, 0.01]",
        "type = \"file\"\npath = \"beads.data\"",
    );
    assert_names(&file, &["fidelity.coarse_grain", "file"]);
    let gas_only = r#"
[fluid]
superficial_velocity = 1.0
end_time = 0.01
dt = 1.0e-4
[fluid.grid]
origin = [0.0, 0.0, 0.0]
dx = 0.01
cells = [4, 4, 4]
[fluid.geometry]
kind = "box"
[fidelity]
coarse_grain = 2.0
"#;
    assert_names(gas_only, &["fidelity", "DEM sections"]);
    // a jet bed (the small coupled scene of scene_errors.rs): no default impact speed
    let jets = format!("{JET_BED}\n[fidelity]\nspring_softening = 0.5\n");
    assert_names(&jets, &["fidelity.impact_speed", "absent", "jets"]);
    let stated = format!("{JET_BED}\n[fidelity]\nspring_softening = 0.5\nimpact_speed = 2.0\n");
    Scene::from_str(&stated, "t").unwrap();
}

/// A small coupled jet-bed scene with every section (scene_errors.rs's GOOD).
const JET_BED: &str = include_str!("../fixtures/small_jet_bed.toml");
