//! The mechanics of a coupled run: the DEM side against a scripted fluid side, the in-process
//! library, `--steps`, the front-face record.

#[path = "../support/mod.rs"]
mod support;

mod dem_side;
mod front_record;
mod in_process;
mod steps;

/// Writes `scene` to DIR/scene.toml and starts the DEM side on it, coupled to run `run`
/// (`jetbed run DIR/scene.toml --quiet --couple RUN --output DIR/dem`).
pub fn spawn_dem_side(dir: &std::path::Path, run: &str, scene: &str) -> std::process::Child {
    let scene_path = dir.join("scene.toml");
    std::fs::write(&scene_path, scene).unwrap();
    std::process::Command::new(env!("CARGO_BIN_EXE_jetbed"))
        .args([
            "run",
            scene_path.to_str().unwrap(),
            "--quiet",
            "--couple",
            run,
            "--output",
        ])
        .arg(dir.join("dem"))
        .spawn()
        .unwrap()
}
