//! What the launcher (`jetbed couple`) refuses before it starts either side, with nothing
//! created or removed: a scene whose channels need more /dev/shm than is free (the message names
//! both sizes), an interrupted run resumed with another fluid side than it was started with, and
//! more DEM ranks paired with OpenFOAM processors than the grid has cell layers to give them.

use super::root;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// scenes/fluidized_column.toml named NAME, with `edit` applied, edited through the toml crate
/// and written to target/couple_refusals/NAME.toml.
fn scene(name: &str, edit: impl FnOnce(&mut toml::Table)) -> PathBuf {
    let text = std::fs::read_to_string(root().join("scenes/fluidized_column.toml")).unwrap();
    let mut doc: toml::Table = text.parse().unwrap();
    doc.insert("name".into(), name.into());
    edit(&mut doc);
    let dir = root().join("target/couple_refusals");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, toml::to_string(&doc).unwrap()).unwrap();
    p
}

fn couple(scene: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_jetbed"))
        .arg("couple")
        .arg(scene)
        .args(args)
        .current_dir(root())
        .output()
        .unwrap()
}

/// Runs `jetbed couple SCENE ARGS` and asserts that it is refused (exit 2) with every text of
/// `says` in its message, and that it made no run folder `run`.
fn assert_refused(scene: &Path, run: &Path, args: &[&str], says: &[&str]) {
    let out = couple(scene, args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    for s in says {
        assert!(err.contains(s), "{args:?}: no '{s}' in: {err}");
    }
    assert!(!run.exists(), "{args:?}: a run folder was made");
}

/// The number after `prefix` in `text`.
fn number_after(text: &str, prefix: &str) -> u64 {
    let i = text
        .find(prefix)
        .unwrap_or_else(|| panic!("no '{prefix}' in: {text}"))
        + prefix.len();
    text[i..]
        .split(|c: char| !c.is_ascii_digit())
        .next()
        .unwrap()
        .parse()
        .unwrap()
}

#[test]
fn dev_shm_too_small_is_refused_before_start_with_the_size_needed() {
    // The same column on a grid 400x finer in each direction: 1.28e11 cells, whose exchange
    // blocks no /dev/shm holds.
    let cells: [i64; 3] = [4000, 16000, 2000];
    let sc = scene("refuse_shm", |d| {
        let grid = d
            .get_mut("fluid")
            .and_then(|f| f.get_mut("grid"))
            .and_then(|g| g.as_table_mut())
            .expect("[fluid.grid] in the scene");
        grid.insert("dx".into(), (0.0025 / 400.0).into());
        grid.insert(
            "cells".into(),
            toml::Value::Array(cells.iter().map(|&c| c.into()).collect()),
        );
    });
    let run = root().join("target/runs/refuse_shm");
    let _ = std::fs::remove_dir_all(&run);
    let out = couple(&sc, &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    let free = number_after(&err, "/dev/shm has ");
    let needed = number_after(&err, "need ");
    // Lower bound from the protocol alone: each direction keeps 3 samples of its field block,
    // 8 bytes per component per cell.
    let n: u64 = cells.iter().map(|&c| c as u64).product();
    let fields = (coupling::DEM_COMPONENTS + coupling::FLUID_COMPONENTS) as u64;
    assert!(
        needed >= 3 * 8 * n * fields,
        "needed {needed} B below the protocol's bound"
    );
    assert!(needed > free, "{err}");
    assert!(err.contains("nothing was started"), "{err}");
    assert!(!run.exists(), "the refused run created its folder");
}

#[test]
fn interrupted_run_of_another_fluid_side_is_refused_and_kept() {
    let sc = scene("refuse_conf", |_| {});
    let run = root().join("target/runs/refuse_conf");
    let _ = std::fs::remove_dir_all(&run);
    std::fs::create_dir_all(run.join("dem")).unwrap();
    std::fs::write(run.join("run.conf"), "fluid=openfoam np=2\n").unwrap();
    std::fs::write(run.join("dem/kept.txt"), "an earlier attempt's output").unwrap();
    let out = couple(&sc, &["--fluid", "native"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("started with 'fluid=openfoam np=2', not 'fluid=native np=1'"),
        "{err}"
    );
    assert!(
        run.join("dem/kept.txt").is_file(),
        "the interrupted run's files were removed"
    );
}

/// More DEM ranks paired with OpenFOAM processors than the grid has cell layers along its cut
/// axis (scenes/fluidized_column.toml: 10 x 40 x 5 cells of 2.5 mm, cut along x), or a grid of
/// ranks with more boxes along z than its 5 layers, is refused before anything starts, naming
/// the layers and the largest count allowed; so is a `--grid` whose product is not `--ranks`.
/// No run folder is made.
#[test]
fn more_paired_openfoam_ranks_than_cell_layers_are_refused() {
    let sc = scene("refuse_blocks", |_| {});
    let run = root().join("target/runs/refuse_blocks");
    let _ = std::fs::remove_dir_all(&run);
    for (args, says) in [
        (
            &["--fluid", "openfoam", "--ranks", "11"][..],
            &[
                "--ranks 11 with --np 11",
                "10 cell layers along x",
                "at most 10 boxes along x",
            ][..],
        ),
        (
            &["--fluid", "openfoam", "--ranks", "6", "--grid", "1x1x6"][..],
            &["5 cell layers along z", "at most 5 boxes along z"][..],
        ),
        (
            &["--ranks", "4", "--grid", "2x2x2"][..],
            &["--grid 2x2x2 has 8 boxes for --ranks 4"][..],
        ),
        (&["--grid", "2x1x1"][..], &["with --ranks above 1"][..]),
        (&["--ranks", "2", "--grid", "2x1"][..], &["PxxPyxPz"][..]),
    ] {
        assert_refused(&sc, &run, args, says);
    }
}

/// `--hostfile` is refused before anything starts, naming what is allowed: with a side that
/// mpirun does not start (the native fluid side, one DEM process, one OpenFOAM process), a
/// line of another form than `NAME [slots=N]`, more DEM ranks than the hosts' slots. No run
/// folder is made.
#[test]
fn bad_hostfiles_are_refused() {
    let sc = scene("refuse_hosts", |_| {});
    let run = root().join("target/runs/refuse_hosts");
    let _ = std::fs::remove_dir_all(&run);
    let dir = root().join("target/cli_hostfiles");
    std::fs::create_dir_all(&dir).unwrap();
    let file = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let (two, bad) = (
        file("two.txt", "a slots=1\nb slots=1\n"),
        file("bad.txt", "a cpus=2\n"),
    );
    let foam = ["--fluid", "openfoam", "--ranks", "2", "--np", "2"];
    let cases: [(Vec<&str>, &[&str]); 5] = [
        (
            vec!["--ranks", "2", "--hostfile", &two],
            &[
                "--fluid native",
                "allowed only with --ranks above 1 and --fluid openfoam",
            ],
        ),
        (
            vec!["--fluid", "openfoam", "--np", "2", "--hostfile", &two],
            &["--ranks 1"],
        ),
        (
            vec![
                "--fluid",
                "openfoam",
                "--ranks",
                "2",
                "--np",
                "1",
                "--hostfile",
                &two,
            ],
            &["--np 1"],
        ),
        (
            [&foam[..], &["--hostfile", &bad]].concat(),
            &["line 1: 'a cpus=2'", "NAME [slots=N]"],
        ),
        (
            vec![
                "--fluid",
                "openfoam",
                "--ranks",
                "3",
                "--np",
                "3",
                "--hostfile",
                &two,
            ],
            &["the hostfile has 2 slots", "at most 2 DEM ranks"],
        ),
    ];
    for (args, says) in cases {
        assert_refused(&sc, &run, &args, says);
    }
}

/// `--fluid-grid` is refused before anything starts, naming what is allowed: a product other
/// than --np, the native side, --np equal to --ranks (the processors then take the ranks'
/// boxes). No run folder is made.
#[test]
fn bad_fluid_grids_are_refused() {
    let sc = scene("refuse_fluid_grid", |_| {});
    let run = root().join("target/runs/refuse_fluid_grid");
    let _ = std::fs::remove_dir_all(&run);
    let foam = ["--fluid", "openfoam", "--ranks", "2"];
    for args in [
        [&foam[..], &["--np", "4", "--fluid-grid", "2x1x1"]].concat(),
        [&foam[..], &["--np", "2", "--fluid-grid", "2x1x1"]].concat(),
        vec!["--ranks", "2", "--fluid-grid", "2x1x1"],
    ] {
        let says = "allowed with --fluid openfoam, --ranks above 1 and --np other than --ranks, a grid whose product is --np";
        assert_refused(&sc, &run, &args, &[says]);
    }
}
