//! The eight study scenes (scenes/study/*.toml) and the `base` mechanism they use.
//!
//! Reference: the paper's numbers in reference/jetbed.toml (operating points, bed, grid, beads,
//! the paper's calibrated drag parameters), read here with toml alone. Each study scene must be
//! the shared bed (scenes/study/parts/bed.toml) plus exactly what differs: its name, U, the jet
//! model and velocity (and the EB duct edge), the drag part and the shared start-up stage.

use scene::{base, GeometryKind, JetModel, Scene};
use std::path::{Path, PathBuf};
use toml::{Table, Value};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn reference() -> Table {
    std::fs::read_to_string(root().join("reference/jetbed.toml"))
        .unwrap()
        .parse()
        .unwrap()
}

fn num(t: &Table, path: &str) -> f64 {
    let mut v: &Value = &t[path.split('.').next().unwrap()];
    for k in path.split('.').skip(1) {
        v = &v[k];
    }
    v.as_float()
        .or_else(|| v.as_integer().map(|i| i as f64))
        .unwrap()
}

/// The keys (dotted) of `t` whose values differ from `base`'s, or are absent there.
fn differing(t: &Table, base: &Table, prefix: &str, out: &mut Vec<String>) {
    for (k, v) in t {
        let key = format!("{prefix}{k}");
        match (v, base.get(k)) {
            (Value::Table(a), Some(Value::Table(b))) => differing(a, b, &format!("{key}."), out),
            (a, Some(b)) if a == b => {}
            _ => out.push(key),
        }
    }
}

#[test]
fn the_eight_study_scenes_are_the_shared_bed_and_only_what_differs() {
    let r = reference();
    let dir = root().join("scenes/study");
    let bed: Table = std::fs::read_to_string(dir.join("parts/bed.toml"))
        .unwrap()
        .parse()
        .unwrap();
    let mut seen = 0;
    for cond in ["marginal", "slight"] {
        for (jet, model) in [("eb", JetModel::Eb), ("flow", JetModel::Flow)] {
            for law in ["wen_yu", "syamlal_obrien"] {
                let name = format!("{cond}_{jet}_{law}");
                let path = dir.join(format!("{name}.toml"));
                let s = Scene::from_file(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
                assert_eq!(s.name.as_deref(), Some(format!("study_{name}").as_str()));
                let g = s.fluid.as_ref().unwrap();
                assert_eq!(
                    g.superficial_velocity,
                    num(&r, &format!("operating.{cond}.u"))
                );
                let j = g.jets.as_ref().unwrap();
                assert_eq!(j.model, model);
                assert_eq!(j.velocity, num(&r, &format!("operating.{cond}.jet_left")));
                assert_eq!(j.velocity, num(&r, &format!("operating.{cond}.jet_right")));
                assert_eq!(j.diameter, num(&r, "bed.jet_diameter"));
                assert_eq!(
                    j.left_elevation,
                    num(&r, "model_geometry.jet_left_elevation")
                );
                assert_eq!(
                    j.right_elevation,
                    num(&r, "model_geometry.jet_right_elevation")
                );
                assert_eq!(j.depth, num(&r, "model_geometry.jet_depth"));
                assert_eq!(g.geometry.kind, GeometryKind::JetBed);
                assert_eq!(g.grid.dx, num(&r, "model_geometry.dx"));
                assert_eq!(g.grid.cells, [192, 384, 96]);
                assert_eq!(g.geometry.width, Some(num(&r, "bed.width")));
                assert_eq!(g.geometry.max_depth, Some(num(&r, "bed.max_depth")));
                let tap = g.monitors.as_ref().unwrap().pressure_tap_elevation;
                assert_eq!(tap, num(&r, "bed.pressure_tap_elevation"));
                let d = s.dem.as_ref().unwrap();
                let dem::scene::ContactSection::SpringDashpot(contact) = &d.contact else {
                    panic!("{name}: not the linear spring-dashpot of the paper")
                };
                assert_eq!(
                    contact.spring_constant,
                    num(&r, "particles.spring_constant")
                );
                assert_eq!(d.insert.len(), 1);
                let drag = s.coupling.as_ref().unwrap().drag;
                let want = if law == "wen_yu" {
                    coupling::drag::DragLaw::WenYu {
                        sphericity: num(&r, "drag_calibration.wen_yu_sphericity"),
                    }
                } else {
                    coupling::drag::DragLaw::SyamlalOBrien {
                        c1: num(&r, "drag_calibration.syamlal_c1"),
                        d1: None,
                    }
                };
                assert_eq!(drag, want, "{name}");
                // what the merged scene changes against the shared bed
                let (merged, files) = base::merged_table(&path).unwrap();
                assert_eq!(files.len(), 3, "{name}: the bed, the drag part, the scene");
                let mut diff = vec![];
                differing(&merged, &bed, "", &mut diff);
                diff.sort();
                let mut want = vec![
                    "coupling.drag",
                    "fluid.jets.model",
                    "fluid.jets.velocity",
                    "fluid.superficial_velocity",
                    "name",
                    "start",
                ];
                if jet == "eb" {
                    want.push("fluid.jets.duct_edge");
                }
                want.sort();
                assert_eq!(diff, want, "{name}");
                // every study run starts from the one shared start-up stage
                let stage = s.start.as_ref().map(|st| st.stage.clone());
                assert_eq!(stage, Some(dir.join("startup.toml")), "{name}");
                seen += 1;
            }
        }
    }
    assert_eq!(seen, 8);
}

#[test]
fn unknown_keys_in_a_base_are_refused_in_the_merged_scene() {
    let d = std::env::temp_dir().join(format!("study_scene_base_{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let bed = root().join("scenes/study/parts/bed.toml");
    let text = std::fs::read_to_string(&bed)
        .unwrap()
        .replace("[fluid.grid]\n", "[fluid.grid]\nspacing_typo = 1.0\n");
    std::fs::write(d.join("bed.toml"), text).unwrap();
    std::fs::write(
        d.join("drag.toml"),
        "[coupling]\ndrag = { WenYu = { sphericity = 1.0 } }\n",
    )
    .unwrap();
    let top = d.join("s.toml");
    std::fs::write(
        &top,
        "base = [\"bed.toml\", \"drag.toml\"]\nname = \"s\"\n[fluid]\nsuperficial_velocity = 0.5\n\
         [fluid.jets]\nmodel = \"EB\"\nvelocity = 197.0\n",
    )
    .unwrap();
    let e = Scene::from_file(&top).unwrap_err().to_string();
    assert!(e.contains("spacing_typo"), "{e}");
    // and a range check applies to what a base set: the drag part's sphericity
    std::fs::write(d.join("bed.toml"), std::fs::read_to_string(&bed).unwrap()).unwrap();
    std::fs::write(
        d.join("drag.toml"),
        "[coupling]\ndrag = { WenYu = { sphericity = -1.0 } }\n",
    )
    .unwrap();
    let e = Scene::from_file(&top).unwrap_err().to_string();
    assert!(e.contains("sphericity") && e.contains("> 0"), "{e}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_base_is_only_read_from_a_file() {
    let e = Scene::from_str("base = \"x.toml\"\nname = \"a\"\n", "<text>")
        .unwrap_err()
        .to_string();
    assert!(e.contains("`base`") && e.contains("from_file"), "{e}");
}
