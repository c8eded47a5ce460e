//! Malformed scenes: each gives an error that names the offending key (and, for values, the
//! allowed range), never a panic. The DEM sections' own cases are in dem/tests/scene_files/scene_errors.rs;
//! these cover the whole file: the gas, the coupling, and how the sections go together.

use scene::Scene;

/// A small coupled jet-bed scene: every section present.
pub const GOOD: &str = include_str!("../fixtures/small_jet_bed.toml");

/// Parses; returns the error message (panics if the scene is accepted or the parser panics).
fn error_of(text: &str) -> String {
    let r = std::panic::catch_unwind(|| Scene::from_str(text, "t.toml").map(|_| ()));
    match r {
        Ok(Ok(())) => panic!("scene was accepted:\n{text}"),
        Ok(Err(e)) => e.to_string(),
        Err(_) => panic!("scene made the parser panic:\n{text}"),
    }
}

/// `GOOD` with `from` replaced by `to` must be refused with a message holding every `want`.
fn check(from: &str, to: &str, want: &[&str]) {
    assert!(GOOD.contains(from), "`{from}` is not in the scene");
    let msg = error_of(&GOOD.replacen(from, to, 1));
    for w in want {
        assert!(
            msg.contains(w),
            "`{from}` -> `{to}`: message `{msg}` lacks `{w}`"
        );
    }
    println!("ok: {msg}");
}

#[test]
fn good_scene_is_accepted_with_its_parts() {
    let s = Scene::from_str(GOOD, "good").unwrap();
    assert!(s.dem.is_some() && s.fluid.is_some() && s.coupling.is_some());
    assert_eq!(s.coupled_checkpoint_every(), 20);
}

#[test]
fn gas_values_out_of_range_name_key_value_and_range() {
    check(
        "dx = 0.00684",
        "dx = -0.00684",
        &["fluid.grid.dx", "-0.00684", "> 0"],
    );
    check(
        "max_courant = 0.5",
        "max_courant = 2.0",
        &["fluid.max_courant", "2", "(0, 1]"],
    );
    check("density = 1.2", "density = 0.0", &["fluid.density", "> 0"]);
    check(
        "viscosity = 1.8e-5",
        "viscosity = nan",
        &["fluid.viscosity", "NaN"],
    );
    check(
        "end_time = 0.01",
        "end_time = -1.0",
        &["fluid.end_time", "> 0"],
    );
    check(
        "superficial_velocity = 0.5405",
        "superficial_velocity = -0.1",
        &["fluid.superficial_velocity", ">= 0"],
    );
    check(
        "cells = [48, 96, 32]",
        "cells = [48, 0, 24]",
        &["fluid.grid.cells[1]", ">= 1"],
    );
    check(
        "max_courant = 0.5",
        "max_courant = 0.5\nn_procs = 0",
        &["fluid.n_procs", "1..=256"],
    );
    check(
        "max_courant = 0.5",
        "max_courant = 0.5\nn_correctors = 11",
        &["fluid.n_correctors", "1..=10"],
    );
    check(
        "pressure_tap_elevation = 0.07036",
        "pressure_tap_elevation = 0.7",
        &[
            "fluid.monitors.pressure_tap_elevation",
            "0.7",
            "inside the domain",
        ],
    );
}

#[test]
fn bed_and_jets_out_of_range_name_the_key() {
    check(
        "width = 0.2858\nmax_depth = 0.15169\n[fluid.jets]",
        "width = 0.33\nmax_depth = 0.15169\n[fluid.jets]",
        &["fluid.geometry.width", "0.33", "domain width"],
    );
    check(
        "max_depth = 0.15169\n[fluid.jets]",
        "max_depth = 0.22\n[fluid.jets]",
        &["fluid.geometry.max_depth", "0.22", "domain depth"],
    );
    check(
        "depth = 0.0342",
        "depth = 0.005",
        &["fluid.jets.depth", "front plane"],
    );
    check(
        "depth = 0.0342",
        "depth = 0.07",
        &["fluid.jets.depth", "half the bed depth"],
    );
    check(
        "left_elevation = 0.0513",
        "left_elevation = 0.005",
        &["fluid.jets.left_elevation", "inside the domain"],
    );
    check(
        "diameter = 0.00386",
        "diameter = 0.0",
        &["fluid.jets.diameter", "> 0"],
    );
    check("model = \"EB\"", "model = \"eb\"", &["model", "EB"]);
    check(
        "kind = \"jet_bed\"",
        "kind = \"box\"",
        &["fluid.geometry.width", "jet_bed"],
    );
    check(
        "[fluid.grid]\norigin = [0.0, 0.0, 0.0]",
        "[fluid.grid]\norigin = [0.0, 0.0, 0.01]",
        &["fluid.grid.origin[2]", "0"],
    );
}

#[test]
fn dem_and_gas_descriptions_of_the_bed_must_agree() {
    check(
        "center_x = 0.16416",
        "center_x = 0.15",
        &["walls[0].center_x", "0.15", "0.1641"],
    );
    check(
        "type = \"jet_bed\"\nwidth = 0.2858",
        "type = \"jet_bed\"\nwidth = 0.28",
        &["width", "0.2858"],
    );
}

#[test]
fn coupling_values_out_of_range_name_the_key() {
    check(
        "checkpoint_every = 20",
        "checkpoint_every = 0",
        &["coupling.checkpoint_every", ">= 1"],
    );
    check(
        "checkpoint_every = 20",
        "checkpoint_every = 20\nmax_solid_fraction = 1.5",
        &["coupling.max_solid_fraction", "(0, 1)"],
    );
    check(
        "sphericity = 1.167",
        "sphericity = -1.0",
        &["coupling.drag", "sphericity"],
    );
    check(
        "kernel = \"Trilinear\"",
        "kernel = \"Bilinear\"",
        &["kernel", "Trilinear"],
    );
    check("drag = { WenYu = { sphericity = 1.167 } }\n", "", &["drag"]);
    check(
        "checkpoint_every = 20",
        "checkpoint_every = 20\n[coupling.front_record]\nrate_hz = 0.0",
        &["coupling.front_record.rate_hz", "> 0"],
    );
}

#[test]
fn unknown_keys_and_wrong_types_name_the_key() {
    check("dt = 1.0e-4", "dt = 1.0e-4\ndensty = 1.2", &["densty"]);
    check("dt = 1.0e-4", "dt = \"small\"", &["dt", "string"]);
    check("[fluid.monitors]", "[fluid.monitor]", &["monitor"]);
    check(
        "checkpoint_every = 20",
        "checkpoint_every = 2.5",
        &["checkpoint_every"],
    );
    check(
        "name = \"good\"",
        "name = \"good\"\n[gas]\nrho = 1.2",
        &["gas"],
    );
}

#[test]
fn sections_that_need_each_other() {
    // [coupling] without the particles
    let gas_only = GOOD[GOOD.find("[coupling]").unwrap()..].to_string();
    let m = error_of(&gas_only);
    assert!(m.contains("coupling") && m.contains("both"), "{m}");
    // the DEM sections without a name
    check("name = \"good\"\n", "", &["name", "required"]);
    // nothing at all
    let m = error_of("");
    assert!(m.contains("simulation / fluid"), "{m}");
}

/// A folder of its own under target/ for the `[start]` files (no temporary-file crate needed).
fn start_dir(name: &str) -> std::path::PathBuf {
    let d = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../target/scene_start_tests")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn a_start_stage_must_hold_the_same_beads_and_no_stage_of_its_own() {
    let d = start_dir("stage");
    std::fs::write(d.join("stage.toml"), GOOD).unwrap();
    let main = "base = \"stage.toml\"\nname = \"main\"\n[start]\nstage = \"stage.toml\"\n";
    std::fs::write(d.join("main.toml"), main).unwrap();
    let s = Scene::from_file(&d.join("main.toml")).unwrap();
    let stage = s.start.expect("[start] kept").stage;
    assert_eq!(
        stage,
        d.join("stage.toml"),
        "resolved from the scene's folder"
    );

    // other beads: the particle's diameter differs
    let other = format!(
        "{main}[[insert]]\ntype = \"particle\"\nposition = [0.1, 0.01, 0.05]\ndiameter = 0.002\ndensity = 2615.0\n"
    );
    std::fs::write(d.join("other_beads.toml"), other).unwrap();
    let e = Scene::from_file(&d.join("other_beads.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("start.stage") && e.contains("`insert` differs"),
        "{e}"
    );

    // a stage that starts from a stage of its own
    std::fs::write(
        d.join("staged_stage.toml"),
        format!("{GOOD}[start]\nstage = \"stage.toml\"\n"),
    )
    .unwrap();
    std::fs::write(
        d.join("main2.toml"),
        "base = \"stage.toml\"\nname = \"main2\"\n[start]\nstage = \"staged_stage.toml\"\n",
    )
    .unwrap();
    let e = Scene::from_file(&d.join("main2.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("without a [start] of its own"), "{e}");

    // a stage that is not there
    std::fs::write(
        d.join("main3.toml"),
        "base = \"stage.toml\"\nname = \"main3\"\n[start]\nstage = \"missing.toml\"\n",
    )
    .unwrap();
    let e = Scene::from_file(&d.join("main3.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("start.stage") && e.contains("missing.toml"),
        "{e}"
    );

    // [start] in a scene without the coupling
    let dem_only = "name = \"d\"\n[simulation]\nduration = 1.0\n[contact]\nlaw = \"spring_dashpot\"\nspring_constant = 1.0e3\nrestitution = 0.5\nfriction = 0.0\n[[insert]]\ntype = \"particle\"\nposition = [0.0, 0.0, 0.0]\ndiameter = 0.001\ndensity = 2600.0\n[start]\nstage = \"stage.toml\"\n";
    let e = error_of(dem_only);
    assert!(e.contains("`start`") && e.contains("coupled scene"), "{e}");
}
