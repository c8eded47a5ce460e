//! Every scene of the repository (scenes/**/*.toml) is read by the scene crate, and each is one
//! of the three kinds the program runs: DEM only, gas only, or coupled (both with [coupling]).

use std::path::Path;

#[test]
fn every_scene_of_the_repository_parses() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let all = scene::files_under(&root).unwrap();
    // the repository holds the default scenes, validation/, regression/ and fluid_only/: a
    // handful would mean the walk missed folders
    assert!(
        all.len() >= 20,
        "only {} scenes found under {}",
        all.len(),
        root.display()
    );
    let mut failed = vec![];
    for p in &all {
        match scene::Scene::from_file(p) {
            Ok(s) => {
                let kind = match (&s.dem, &s.fluid, &s.coupling) {
                    (Some(_), None, None) => "dem",
                    (None, Some(_), None) => "gas",
                    (Some(_), Some(_), Some(_)) => "coupled",
                    _ => "incomplete",
                };
                assert_ne!(kind, "incomplete", "{}", p.display());
                println!("ok {kind:8} {}", p.display());
            }
            Err(e) => failed.push(format!("{}: {e}", p.display())),
        }
    }
    assert!(failed.is_empty(), "scenes rejected:\n{}", failed.join("\n"));
}
