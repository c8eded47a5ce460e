//! The ladder's variants: `--vary KEY=v1,v2,...` parsed, the variants enumerated (one key at a
//! time from the reference, or the Cartesian product), and each variant's scene: the scene with
//! its bases merged, renamed, its keys overridden through the toml crate and validated by the
//! scene crate before anything runs.

use anyhow::{bail, Context, Result};

/// A key the ladder may vary: its name on the command line, its place in the scene, its short
/// tag in run names.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Knob {
    /// The name after `--vary` (e.g. `coarse_grain`).
    pub name: &'static str,
    /// The scene table and key it sets (e.g. `fidelity`, `coarse_grain`).
    pub path: [&'static str; 2],
    /// The tag in variant names (e.g. `cg`).
    pub tag: &'static str,
}

/// The keys available: the `[fidelity]` factors, the DEM step as a fraction of the collision
/// time, the fluid cell size `dx` (m; the grid rebuilt over the same domain, see [`set_dx`]),
/// and the coupling interval (s): the fluid step `fluid.dt`, since the sides exchange once per
/// fluid step (the native side takes a shorter step where its stability limit is lower; the
/// DEM side subcycles ceil(dt_f / dt_p) steps in each).
pub const KNOBS: [Knob; 5] = [
    Knob {
        name: "coarse_grain",
        path: ["fidelity", "coarse_grain"],
        tag: "cg",
    },
    Knob {
        name: "spring_softening",
        path: ["fidelity", "spring_softening"],
        tag: "ks",
    },
    Knob {
        name: "dt_over_tau",
        path: ["simulation", "dt_over_tau"],
        tag: "dt",
    },
    Knob {
        name: "dx",
        path: ["fluid", "grid.dx"],
        tag: "dx",
    },
    Knob {
        name: "coupling_interval",
        path: ["fluid", "dt"],
        tag: "ci",
    },
];

/// One `--vary KEY=v1,v2,...`: the knob and its values (the first is the reference's).
#[derive(Clone, Debug, PartialEq)]
pub struct Vary {
    /// The knob.
    pub knob: Knob,
    /// Its values, in the order given.
    pub values: Vec<f64>,
}

/// Parses `KEY=v1,v2,...` (KEY a knob's name or its `table.key` path).
///
/// # Errors
/// An unknown key (the allowed ones listed), a missing `=`, a value that is no finite number,
/// a repeated value.
pub fn parse_vary(arg: &str) -> Result<Vary> {
    let Some((key, list)) = arg.split_once('=') else {
        bail!(
            "--vary {arg}: expected KEY=v1,v2,... (KEY one of {})",
            names()
        );
    };
    let key = key.trim();
    let Some(knob) = KNOBS
        .iter()
        .find(|k| k.name == key || format!("{}.{}", k.path[0], k.path[1]) == key)
    else {
        bail!("--vary {key}: not a ladder key; allowed: {}", names());
    };
    let mut values = vec![];
    for raw in list.split(',') {
        let v: f64 = raw
            .trim()
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite())
            .with_context(|| format!("--vary {key}: `{raw}` is not a finite number"))?;
        if values.contains(&v) {
            bail!("--vary {key}: the value {v} is given twice (each value is one run)");
        }
        values.push(v);
    }
    Ok(Vary {
        knob: *knob,
        values,
    })
}

fn names() -> String {
    KNOBS.iter().map(|k| k.name).collect::<Vec<_>>().join(", ")
}

/// A variant: a value for each varied knob.
#[derive(Clone, Debug, PartialEq)]
pub struct Variant {
    /// Its name: the knobs' tags and values (e.g. `cg2_ks0p1`).
    pub name: String,
    /// (knob, value) for every `--vary`.
    pub values: Vec<(Knob, f64)>,
}

fn tag_value(v: f64) -> String {
    format!("{v}").replace('.', "p").replace('-', "m")
}

fn variant(values: Vec<(Knob, f64)>) -> Variant {
    let name = values
        .iter()
        .map(|(k, v)| format!("{}{}", k.tag, tag_value(*v)))
        .collect::<Vec<_>>()
        .join("_");
    Variant { name, values }
}

/// The variants: with `product` every combination; otherwise the reference (every knob at its
/// first value) and one knob at a time through its other values, the rest at their first.
///
/// # Errors
/// The same knob varied twice.
pub fn enumerate(varies: &[Vary], product: bool) -> Result<Vec<Variant>> {
    for (i, v) in varies.iter().enumerate() {
        if varies[..i].iter().any(|w| w.knob == v.knob) {
            bail!(
                "--vary {}: the key is varied twice; give all its values in one --vary",
                v.knob.name
            );
        }
    }
    let first: Vec<(Knob, f64)> = varies.iter().map(|v| (v.knob, v.values[0])).collect();
    if !product {
        let mut out = vec![variant(first.clone())];
        for (i, v) in varies.iter().enumerate() {
            for &x in &v.values[1..] {
                let mut vals = first.clone();
                vals[i].1 = x;
                out.push(variant(vals));
            }
        }
        return Ok(out);
    }
    let mut combos: Vec<Vec<(Knob, f64)>> = vec![vec![]];
    for v in varies {
        combos = combos
            .into_iter()
            .flat_map(|c| {
                v.values.iter().map(move |&x| {
                    let mut c = c.clone();
                    c.push((v.knob, x));
                    c
                })
            })
            .collect();
    }
    Ok(combos.into_iter().map(variant).collect())
}

/// The scene of `variant` (seed offset `seed` added to every random insertion block's seed):
/// `table` (the merged scene) renamed `name`, the knobs set, with `end_time` (s) as both
/// `fluid.end_time` and `simulation.duration` when given, as TOML text, validated by the scene
/// crate (every range check of a scene file applies).
///
/// # Errors
/// The scene crate's refusal (naming the key and its allowed range), prefixed with the variant.
pub fn scene_text(
    table: &toml::Table,
    name: &str,
    variant: &Variant,
    seed: u64,
    end_time: Option<f64>,
) -> Result<String> {
    let mut t = table.clone();
    t.insert("name".into(), toml::Value::String(name.into()));
    if let Some(e) = end_time {
        for (sec, key) in scene::extension::END_KEYS {
            if let Some(x) = t.get_mut(sec).and_then(toml::Value::as_table_mut) {
                x.insert(key.into(), toml::Value::Float(e));
            }
        }
    }
    for (knob, v) in &variant.values {
        if knob.name == "dx" {
            set_dx(&mut t, *v)?;
            continue;
        }
        let section = t
            .entry(knob.path[0])
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .with_context(|| format!("`{}` in the scene is not a table", knob.path[0]))?;
        section.insert(knob.path[1].into(), toml::Value::Float(*v));
    }
    if seed > 0 {
        offset_seeds(&mut t, seed)?;
    }
    let text = format!(
        "# written by `jetbed study ladder`: variant {} (seed offset {seed})\n{}",
        variant.name,
        toml::to_string(&t)?
    );
    let knobs = variant
        .values
        .iter()
        .map(|(k, v)| format!("{}={v}", k.name))
        .collect::<Vec<_>>()
        .join(", ");
    scene::Scene::from_str(&text, name)
        .with_context(|| format!("--vary {knobs} (variant {}) is refused", variant.name))?;
    Ok(text)
}

/// Sets the fluid cell size to `dx` (m) over the same domain: every domain length must hold a
/// whole number of the new cells (within 1e-6 of a cell), so the domain, the walls and the bed
/// centre stay where they are; the cell counts follow. The jets (diameter, elevations, depth,
/// duct edge) keep their physical sizes and the scene crate snaps them to the new cells (a jet
/// narrower than one cell gets one cell: `fluid.jets` window of max(1, round(sqrt(pi/4) D_j /
/// dx)) cells); the tap keeps its elevation.
///
/// # Errors
/// No `[fluid.grid]`, a non-positive dx, a dx that does not divide the domain lengths (naming
/// them).
pub fn set_dx(t: &mut toml::Table, dx: f64) -> Result<()> {
    let grid = t
        .get_mut("fluid")
        .and_then(|f| f.get_mut("grid"))
        .and_then(toml::Value::as_table_mut)
        .context("--vary dx: the scene has no [fluid.grid]")?;
    if dx.is_nan() || dx <= 0.0 {
        bail!("--vary dx = {dx}: allowed > 0 (m)");
    }
    let old = grid
        .get("dx")
        .and_then(toml::Value::as_float)
        .context("--vary dx: fluid.grid.dx is not a number")?;
    let cells: Vec<i64> = grid
        .get("cells")
        .and_then(toml::Value::as_array)
        .map(|a| a.iter().filter_map(toml::Value::as_integer).collect())
        .filter(|c: &Vec<i64>| c.len() == 3)
        .context("--vary dx: fluid.grid.cells is not three integers")?;
    let lengths: Vec<f64> = cells.iter().map(|&n| n as f64 * old).collect();
    let mut new = vec![];
    for (a, l) in lengths.iter().enumerate() {
        let n = l / dx;
        if (n - n.round()).abs() > 1e-6 || n.round() < 1.0 {
            bail!(
                "--vary dx = {dx}: allowed a cell size dividing the domain lengths {lengths:?} m (fluid.grid.cells x dx), so that the domain, walls and bed centre stay; axis {a} would hold {n:.4} cells"
            );
        }
        new.push(toml::Value::Integer(n.round() as i64));
    }
    grid.insert("dx".into(), toml::Value::Float(dx));
    grid.insert("cells".into(), toml::Value::Array(new));
    Ok(())
}

/// Adds `offset` to the seed of every `random` insertion block.
///
/// # Errors
/// A scene without a random insertion block (its seeds cannot differ).
fn offset_seeds(t: &mut toml::Table, offset: u64) -> Result<()> {
    let mut any = false;
    if let Some(blocks) = t.get_mut("insert").and_then(toml::Value::as_array_mut) {
        for b in blocks.iter_mut().filter_map(toml::Value::as_table_mut) {
            if b.get("type").and_then(toml::Value::as_str) == Some("random") {
                let s = b.get("seed").and_then(toml::Value::as_integer).unwrap_or(0);
                b.insert("seed".into(), toml::Value::Integer(s + offset as i64));
                any = true;
            }
        }
    }
    if !any {
        bail!("--seeds: the scene has no `random` [[insert]] block, so its runs cannot differ by seed (a lattice has none)");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_and_values_are_parsed_or_refused_by_name() {
        let v = parse_vary("coarse_grain=1,2").unwrap();
        assert_eq!(v.knob.name, "coarse_grain");
        assert_eq!(v.values, vec![1.0, 2.0]);
        assert_eq!(
            parse_vary("simulation.dt_over_tau=0.05").unwrap().knob.name,
            "dt_over_tau"
        );
        let e = parse_vary("grid=1").unwrap_err().to_string();
        assert!(
            e.contains("--vary grid") && e.contains("coarse_grain"),
            "{e}"
        );
        let e = parse_vary("coarse_grain=1,x").unwrap_err().to_string();
        assert!(e.contains("`x` is not a finite number"), "{e}");
        assert!(parse_vary("coarse_grain=1,1").is_err());
    }

    #[test]
    fn dx_rebuilds_the_grid_over_the_same_domain_or_is_refused() {
        let mut t: toml::Table = "[fluid.grid]\ndx = 0.0025\ncells = [8, 40, 4]\n"
            .parse()
            .unwrap();
        set_dx(&mut t, 0.005).unwrap();
        let g = &t["fluid"]["grid"];
        assert_eq!(g["dx"].as_float(), Some(0.005));
        let cells: Vec<i64> = g["cells"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c.as_integer().unwrap())
            .collect();
        assert_eq!(cells, [4, 20, 2]);
        // 0.02 m / 0.003 m = 6.67 cells
        let e = set_dx(&mut t, 0.003).unwrap_err().to_string();
        assert!(
            e.contains("--vary dx = 0.003") && e.contains("dividing"),
            "{e}"
        );
    }

    #[test]
    fn the_coupling_interval_is_the_fluid_step_and_is_checked_by_the_scene_crate() {
        let path = std::path::Path::new("scenes/validation/ladder_tiny.toml");
        let (table, _) = scene::base::merged_table(path).unwrap();
        let one = |v: &str| {
            let vary = parse_vary(&format!("coupling_interval={v}")).unwrap();
            let var = variant(vec![(vary.knob, vary.values[0])]);
            scene_text(&table, "val_ladder_ci", &var, 0, None)
        };
        let text = one("1e-4").unwrap();
        let s = scene::Scene::from_str(&text, "variant").unwrap();
        assert_eq!(s.fluid().unwrap().dt, 1e-4);
        let e = format!("{:#}", one("-1e-4").unwrap_err());
        assert!(e.contains("fluid.dt"), "{e}");
    }

    #[test]
    fn one_at_a_time_and_product_enumerate_as_documented() {
        let a = parse_vary("coarse_grain=1,2").unwrap();
        let b = parse_vary("spring_softening=1,0.5,0.1").unwrap();
        let one = enumerate(&[a.clone(), b.clone()], false).unwrap();
        let names: Vec<&str> = one.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(names, ["cg1_ks1", "cg2_ks1", "cg1_ks0p5", "cg1_ks0p1"]);
        assert_eq!(enumerate(&[a.clone(), b], true).unwrap().len(), 6);
        assert!(enumerate(&[a.clone(), a], false).is_err());
    }
}
