//! The parser under mutated real scenes: every scene of the repository with one or two keys
//! dropped or their values replaced by out-of-range numbers (negative, zero, huge, nan, inf),
//! values of the wrong type, strings and NaN-like text. The parser must never panic, and every
//! refusal must name a key of the scene (the message is what a user has to go by).

use proptest::prelude::*;
use std::path::{Path, PathBuf};
use toml::Value;

#[derive(Clone, Debug)]
enum Seg {
    Key(String),
    Index(usize),
}

fn collect(v: &Value, path: &mut Vec<Seg>, out: &mut Vec<Vec<Seg>>, names: &mut Vec<String>) {
    match v {
        Value::Table(t) => {
            for (k, x) in t {
                names.push(k.clone());
                path.push(Seg::Key(k.clone()));
                out.push(path.clone());
                collect(x, path, out, names);
                path.pop();
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                path.push(Seg::Index(i));
                out.push(path.clone());
                collect(x, path, out, names);
                path.pop();
            }
        }
        _ => {}
    }
}

/// The value at `path` in `root`, with its parent for removal.
fn at<'a>(root: &'a mut Value, path: &[Seg]) -> Option<&'a mut Value> {
    let mut v = root;
    for s in path {
        v = match (s, v) {
            (Seg::Key(k), Value::Table(t)) => t.get_mut(k)?,
            (Seg::Index(i), Value::Array(a)) => a.get_mut(*i)?,
            _ => return None,
        };
    }
    Some(v)
}

fn remove(root: &mut Value, path: &[Seg]) {
    let (last, parent) = path.split_last().unwrap();
    if let Some(p) = at(root, parent) {
        match (last, p) {
            (Seg::Key(k), Value::Table(t)) => {
                t.remove(k);
            }
            (Seg::Index(i), Value::Array(a)) if *i < a.len() => {
                a.remove(*i);
            }
            _ => {}
        }
    }
}

/// Replacement values: out of range, wrong type, text.
fn replacement(k: usize, old: &Value) -> Value {
    let scaled = |f: f64| match old {
        Value::Float(x) => Value::Float(x * f),
        Value::Integer(x) => Value::Integer(x.saturating_mul(f as i64)),
        _ => Value::Float(f),
    };
    match k % 16 {
        0 => Value::Float(-1.0),
        1 => Value::Float(0.0),
        2 => Value::Float(f64::NAN),
        3 => Value::Float(f64::INFINITY),
        4 => Value::Float(-f64::INFINITY),
        5 => Value::Float(1e308),
        6 => Value::Integer(-1),
        7 => Value::Integer(i64::MAX),
        8 => Value::String("NaN".into()),
        9 => Value::String("1e-3 m".into()),
        10 => Value::Boolean(true),
        11 => Value::Array(vec![Value::Float(f64::NAN); 2]),
        12 => Value::Table(toml::Table::new()),
        13 => scaled(-1.0),
        14 => scaled(1e9),
        _ => Value::String(String::new()),
    }
}

/// Whether `msg` names key `n` as a key: delimited by a quote, a dot, a bracket, a space or an
/// equals sign on both sides (not as part of another word).
fn names_key(msg: &str, n: &str) -> bool {
    let before = |c: char| "`.[ \n|".contains(c);
    let after = |c: char| "`.[] =(/\n:".contains(c);
    msg.match_indices(n).any(|(i, _)| {
        let b = msg[..i].chars().next_back().is_none_or(before);
        let a = msg[i + n.len()..].chars().next().is_none_or(after);
        a && b
    })
}

fn all_scenes() -> Vec<(PathBuf, String)> {
    let v = scene::files_under(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes")).unwrap();
    v.into_iter()
        .map(|p| {
            // a scene with bases is fuzzed as the merged text its reader parses
            let t = scene::base::merged_text(&p).unwrap();
            (p, t)
        })
        .collect()
}

proptest! {
    // 10,000 mutated scenes: a CI-sized run (a few seconds in release)
    #![proptest_config(ProptestConfig { cases: 10_000, failure_persistence: None, ..ProptestConfig::default() })]
    #[test]
    fn mutated_scenes_never_panic_and_errors_name_a_key(
        which in any::<usize>(),
        picks in proptest::collection::vec((any::<usize>(), any::<bool>(), any::<usize>()), 1..3),
    ) {
        thread_local!(static SCENES: Vec<(PathBuf, String)> = all_scenes());
        let (path, text) = SCENES.with(|s| s[which % s.len()].clone());
        let mut doc: Value = Value::Table(toml::from_str(&text).unwrap());
        let (mut paths, mut names) = (vec![], vec![]);
        collect(&doc, &mut vec![], &mut paths, &mut names);
        for (key, drop, val) in &picks {
            let p = &paths[key % paths.len()];
            if *drop {
                remove(&mut doc, p);
            } else if let Some(v) = at(&mut doc, p) {
                *v = replacement(*val, v);
            }
        }
        let Ok(mutated) = toml::to_string(&doc) else {
            // e.g. a table replaced inside an array of scalars: not representable as TOML
            return Ok(());
        };
        let r = std::panic::catch_unwind(|| scene::Scene::from_str(&mutated, "mutated.toml"));
        let r = r.map_err(|_| TestCaseError::fail(format!("{}: parser panicked on\n{mutated}", path.display())))?;
        if let Err(e) = r {
            let msg = e.to_string();
            prop_assert!(
                names.iter().any(|n| names_key(&msg, n)),
                "{}: error names no key of the scene: {msg}\n{mutated}",
                path.display()
            );
        }
    }
}
