//! Malformed scenes: each gives an error that names the offending field (and, for values, the
//! allowed range), never a panic.

use crate::common::CONTACT_TOML;
use dem::Scene;

/// A valid scene, the base of every malformed one.
fn good() -> String {
    format!(
        r#"
name = "good"
[simulation]
duration = 0.001
gravity = [0.0, -9.81, 0.0]
{CONTACT_TOML}
[[walls]]
type = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 1.0, 0.0]
[[insert]]
type = "particle"
position = [0.0, 0.001, 0.0]
diameter = 0.001231
density = 2615.0
"#
    )
}

/// Parses and builds; returns the error message.
fn error_of(text: &str) -> String {
    let r = std::panic::catch_unwind(|| {
        Scene::from_str(text, "t.toml").and_then(|s| s.build().map(|_| ()))
    });
    match r {
        Ok(Ok(())) => panic!("scene was accepted:\n{text}"),
        Ok(Err(e)) => e.to_string(),
        Err(_) => panic!("scene made the program panic:\n{text}"),
    }
}

fn check(edit: impl Fn(&str) -> String, must_contain: &[&str]) {
    let msg = error_of(&edit(&good()));
    for m in must_contain {
        assert!(msg.contains(m), "message `{msg}` lacks `{m}`");
    }
    println!("ok: {msg}");
}

#[test]
fn good_scene_is_accepted() {
    Scene::from_str(&good(), "good").unwrap().build().unwrap();
}

#[test]
fn missing_field() {
    check(
        |s| s.replace("spring_constant = 5.0e5\n", ""),
        &["spring_constant"],
    );
}

#[test]
fn negative_diameter() {
    check(
        |s| s.replace("diameter = 0.001231", "diameter = -0.001"),
        &["insert[0].diameter", "-0.001", "> 0"],
    );
}

#[test]
fn restitution_above_one() {
    check(
        |s| s.replace("restitution = 0.9165", "restitution = 1.2"),
        &["contact.restitution", "1.2", "(0, 1]"],
    );
}

#[test]
fn time_step_too_large() {
    check(
        |s| s.replace("duration = 0.001", "duration = 0.001\ndt = 1e-5"),
        &["simulation.dt", "collision time", "<="],
    );
}

#[test]
fn dt_over_tau_too_large() {
    check(
        |s| s.replace("duration = 0.001", "duration = 0.001\ndt_over_tau = 0.5"),
        &["simulation.dt_over_tau", "0.5"],
    );
}

#[test]
fn unknown_key() {
    check(
        |s| s.replace("friction = 0.2173", "friction = 0.2173\nfricton_wall = 0.1"),
        &["fricton_wall"],
    );
}

#[test]
fn unknown_wall_type() {
    check(
        |s| s.replace("type = \"plane\"", "type = \"sphere\""),
        &["sphere"],
    );
}

#[test]
fn zero_normal() {
    check(
        |s| s.replace("normal = [0.0, 1.0, 0.0]", "normal = [0.0, 0.0, 0.0]"),
        &["walls[0].normal"],
    );
}

#[test]
fn negative_duration() {
    check(
        |s| s.replace("duration = 0.001", "duration = -1.0"),
        &["simulation.duration", "-1"],
    );
}

#[test]
fn negative_spring_constant() {
    check(
        |s| s.replace("spring_constant = 5.0e5", "spring_constant = -3.0"),
        &["contact.spring_constant"],
    );
}

#[test]
fn wrong_type() {
    check(
        |s| s.replace("duration = 0.001", "duration = \"long\""),
        &["duration"],
    );
}

#[test]
fn unknown_law() {
    check(
        |s| s.replace("law = \"spring_dashpot\"", "law = \"hertz_magic\""),
        &["hertz_magic"],
    );
}

#[test]
fn inverted_box() {
    check(
        |s| {
            s.replace(
                "[[walls]]\ntype = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 1.0, 0.0]",
                "[[walls]]\ntype = \"box\"\nlo = [1.0, 0.0, 0.0]\nhi = [0.0, 1.0, 1.0]",
            )
        },
        &["walls[0].hi"],
    );
}

#[test]
fn lattice_region_too_small() {
    check(
        |s| {
            s.replace(
                "type = \"particle\"\nposition = [0.0, 0.001, 0.0]",
                "type = \"lattice\"\nlattice = \"hcp\"\ncount = 1000\nlo = [0.0, 0.0, 0.0]\nhi = [0.005, 0.005, 0.005]",
            )
        },
        &["insert[0]", "holds only"],
    );
}

#[test]
fn negative_overlap_limit() {
    check(
        |s| format!("{s}\n[guard]\nmax_overlap_fraction = -0.1\n"),
        &["guard.max_overlap_fraction"],
    );
}

#[test]
fn syntax_error_names_the_line() {
    check(
        |s| s.replace("friction = 0.2173", "friction = = 0.2"),
        &["t.toml", "line"],
    );
}

#[test]
fn missing_particle_file() {
    check(
        |s| {
            s.replace("type = \"particle\"\nposition = [0.0, 0.001, 0.0]\ndiameter = 0.001231\ndensity = 2615.0", "type = \"file\"\npath = \"/nonexistent/p.data\"")
        },
        &["/nonexistent/p.data"],
    );
}

#[test]
fn frozen_region_out_of_range() {
    fn region(lo: &'static str, hi: &'static str, at: &'static str) -> impl Fn(&str) -> String {
        move |s: &str| format!("{s}[[frozen]]\nlo = {lo}\nhi = {hi}\nat = {at}\n")
    }
    check(
        region("[0.0, 0.0, 0.0]", "[0.01, 0.0, 0.01]", "0.0"),
        &["frozen[0].hi", "every component > lo"],
    );
    check(
        region("[0.0, 0.0, 0.0]", "[0.01, 0.01, 0.01]", "-1.0"),
        &["frozen[0].at", ">= 0"],
    );
    check(
        |s: &str| {
            format!("{s}[[frozen]]\nlo = [0.0, 0.0, 0.0]\nhi = [1.0, 1.0, 1.0]\nwhen = 0.1\n")
        },
        &["when"],
    );
}
