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

/// The keys available: the `[fidelity]` factors and the DEM step as a fraction of the collision
/// time. The fluid cell size and the coupling interval (one exchange per fluid step) are not
/// knobs: changing `fluid.grid.dx` alone would leave the cell counts, the jets' ducts and the
/// tap cells inconsistent.
pub const KNOBS: [Knob; 3] = [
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
        bail!(
            "--vary {key}: not a ladder key; allowed: {} (the fluid cell size and the coupling interval are not keys yet)",
            names()
        );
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
        for (sec, key) in [("fluid", "end_time"), ("simulation", "duration")] {
            if let Some(x) = t.get_mut(sec).and_then(toml::Value::as_table_mut) {
                x.insert(key.into(), toml::Value::Float(e));
            }
        }
    }
    for (knob, v) in &variant.values {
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
        let e = parse_vary("dx=1").unwrap_err().to_string();
        assert!(e.contains("--vary dx") && e.contains("coarse_grain"), "{e}");
        let e = parse_vary("coarse_grain=1,x").unwrap_err().to_string();
        assert!(e.contains("`x` is not a finite number"), "{e}");
        assert!(parse_vary("coarse_grain=1,1").is_err());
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
