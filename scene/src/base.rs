//! Scene bases: a scene file may start from other files with a top-level
//! `base = "file.toml"` or `base = ["a.toml", "b.toml"]` (paths relative to the file that names
//! them). The bases are merged in order, then the file itself on top, key by key: a table
//! present in both is merged recursively, any other value (numbers, strings, arrays, arrays of
//! tables such as `[[walls]]`) is replaced whole by the later file. Bases may have bases; a file
//! that reaches itself again is refused (a cycle), naming the chain.
//!
//! The merged result is what the scene's schema reads, so `deny_unknown_fields` and every range
//! check apply to it as to a single file. A base is a fragment (it need not be a scene on its
//! own); keep fragments in a folder named `parts/`, which [`crate::files_under`] skips.
//!
//! Relative paths inside the scene's sections (e.g. a settled-bed file) are taken from the
//! folder of the file that was opened, not of the base that wrote them.

use crate::error::{Result, SceneError};
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// The top-level key that names a scene's bases.
pub const BASE_KEY: &str = "base";

/// The folder name of scene fragments (bases that are not scenes on their own).
pub const PARTS_DIR: &str = "parts";

/// The file at `path` with its bases merged in (the `base` key removed), and the files read,
/// bases first and `path` last.
///
/// # Errors
/// [`SceneError::Io`] for a file that cannot be read, [`SceneError::Parse`] for TOML syntax or a
/// `base` that is not a string or an array of strings, and for a cycle of bases.
pub fn merged_table(path: &Path) -> Result<(Table, Vec<PathBuf>)> {
    let mut read = vec![];
    let t = load(path, &mut vec![], &mut read)?;
    Ok((t, read))
}

/// As [`merged_table`], written back as TOML text (a file without bases is returned as read,
/// so its parse errors keep their line numbers).
///
/// # Errors
/// As [`merged_table`].
pub fn merged_text(path: &Path) -> Result<String> {
    let text = read(path)?;
    let own = parse(&text, path)?;
    if !own.contains_key(BASE_KEY) {
        return Ok(text);
    }
    let (t, _) = merged_table(path)?;
    toml::to_string(&t).map_err(|e| SceneError::Parse {
        path: path.display().to_string(),
        message: format!("writing the merged scene back as TOML: {e}"),
    })
}

/// Merges `over` into `into` key by key (tables recursively, other values replaced).
pub fn merge(into: &mut Table, over: Table) {
    for (k, v) in over {
        match (into.get_mut(&k), v) {
            (Some(Value::Table(a)), Value::Table(b)) => merge(a, b),
            (_, v) => {
                into.insert(k, v);
            }
        }
    }
}

fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|source| SceneError::Io {
        path: path.display().to_string(),
        source,
    })
}

fn parse(text: &str, path: &Path) -> Result<Table> {
    text.parse::<Table>().map_err(|e| SceneError::Parse {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// The names in a `base` value (a string or an array of strings).
fn base_names(v: &Value, path: &Path) -> Result<Vec<String>> {
    let bad = || SceneError::Parse {
        path: path.display().to_string(),
        message: format!(
            "`{BASE_KEY}` = {v}: allowed a file name (string) or an array of file names"
        ),
    };
    match v {
        Value::String(s) => Ok(vec![s.clone()]),
        Value::Array(a) => a
            .iter()
            .map(|x| x.as_str().map(str::to_string).ok_or_else(bad))
            .collect(),
        _ => Err(bad()),
    }
}

fn load(path: &Path, chain: &mut Vec<PathBuf>, read_files: &mut Vec<PathBuf>) -> Result<Table> {
    let key = path.canonicalize().map_err(|source| SceneError::Io {
        path: path.display().to_string(),
        source,
    })?;
    if chain.contains(&key) {
        let names: Vec<String> = chain
            .iter()
            .chain(std::iter::once(&key))
            .map(|p| p.display().to_string())
            .collect();
        return Err(SceneError::Parse {
            path: path.display().to_string(),
            message: format!("a cycle of `{BASE_KEY}` files: {}", names.join(" -> ")),
        });
    }
    let mut own = parse(&read(path)?, path)?;
    let Some(v) = own.remove(BASE_KEY) else {
        read_files.push(path.to_path_buf());
        return Ok(own);
    };
    let dir = path.parent().unwrap_or(Path::new("."));
    chain.push(key);
    let mut merged = Table::new();
    for name in base_names(&v, path)? {
        merge(&mut merged, load(&dir.join(name), chain, read_files)?);
    }
    chain.pop();
    merge(&mut merged, own);
    read_files.push(path.to_path_buf());
    Ok(merged)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn later_files_win_key_by_key_and_arrays_are_replaced_whole() {
        let d = std::env::temp_dir().join(format!("scene_base_merge_{}", std::process::id()));
        write(
            &d,
            "parts/a.toml",
            "x = 1\nlist = [1, 2]\n[t]\np = 1\nq = 2\n[t.deep]\nr = 3\n",
        );
        write(&d, "parts/b.toml", "base = \"a.toml\"\n[t]\nq = 20\n");
        let top = write(
            &d,
            "top.toml",
            "base = [\"parts/b.toml\"]\nlist = [9]\n[t.deep]\ns = 4\n",
        );
        let (t, files) = merged_table(&top).unwrap();
        let want: Table = "x = 1\nlist = [9]\n[t]\np = 1\nq = 20\n[t.deep]\nr = 3\ns = 4\n"
            .parse()
            .unwrap();
        assert_eq!(t, want);
        assert_eq!(files.len(), 3);
        assert!(files[0].ends_with("parts/a.toml") && files[2].ends_with("top.toml"));
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_cycle_is_refused_naming_the_chain() {
        let d = std::env::temp_dir().join(format!("scene_base_cycle_{}", std::process::id()));
        write(&d, "a.toml", "base = \"b.toml\"\nx = 1\n");
        write(&d, "b.toml", "base = \"a.toml\"\ny = 1\n");
        let e = merged_table(&d.join("a.toml")).unwrap_err().to_string();
        assert!(
            e.contains("cycle") && e.contains("a.toml -> ") && e.contains("b.toml"),
            "{e}"
        );
        let own = write(&d, "self.toml", "base = \"self.toml\"\n");
        assert!(merged_table(&own)
            .unwrap_err()
            .to_string()
            .contains("cycle"));
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_bad_base_value_or_a_missing_base_is_an_error_naming_it() {
        let d = std::env::temp_dir().join(format!("scene_base_bad_{}", std::process::id()));
        let p = write(&d, "n.toml", "base = 3\n");
        let e = merged_table(&p).unwrap_err().to_string();
        assert!(
            e.contains("`base` = 3") && e.contains("array of file names"),
            "{e}"
        );
        let p = write(&d, "m.toml", "base = \"nowhere.toml\"\n");
        let e = merged_table(&p).unwrap_err().to_string();
        assert!(e.contains("nowhere.toml"), "{e}");
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn the_same_base_twice_without_a_cycle_is_allowed() {
        let d = std::env::temp_dir().join(format!("scene_base_diamond_{}", std::process::id()));
        write(&d, "c.toml", "z = 1\n");
        write(&d, "a.toml", "base = \"c.toml\"\nx = 1\n");
        write(&d, "b.toml", "base = \"c.toml\"\ny = 1\n");
        let top = write(&d, "top.toml", "base = [\"a.toml\", \"b.toml\"]\n");
        let (t, _) = merged_table(&top).unwrap();
        assert_eq!(t, "x = 1\ny = 1\nz = 1\n".parse::<Table>().unwrap());
        std::fs::remove_dir_all(&d).unwrap();
    }
}
