//! Rules the repository keeps about itself, checked on every tracked file (`git ls-files`):
//! - no source file over 800 lines, no function over 150 lines (Rust, read from its syntax
//!   tree with `syn`; Python, from its `ast`), so that each file and function has one job a
//!   reader can hold;
//! - nothing points outside the repository (a clone has no sibling folders), and no comment
//!   or document cites an issue number (the issue tracker is not part of a clone).
//!
//! Each test lists every violation it finds, with the file and line.

use std::path::{Path, PathBuf};
use std::process::Command;
use syn::spanned::Spanned;
use syn::visit::Visit;

/// The most lines a source file may have.
const MAX_FILE_LINES: usize = 800;
/// The most lines a function may have, its signature and closing brace included.
const MAX_FUNCTION_LINES: usize = 150;
/// What counts as source.
const SOURCE_ENDINGS: [&str; 6] = [".rs", ".py", ".sh", ".C", ".H", ".cpp"];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The repository's tracked files, relative to its root.
fn tracked() -> Vec<String> {
    let out = Command::new("git")
        .arg("-C")
        .arg(root())
        .args(["ls-files", "-z"])
        .output()
        .expect("git ls-files");
    assert!(out.status.success(), "git ls-files failed");
    String::from_utf8(out.stdout)
        .unwrap()
        .split('\0')
        .filter(|f| !f.is_empty() && root().join(f).is_file())
        .map(str::to_string)
        .collect()
}

fn is_source(f: &str) -> bool {
    SOURCE_ENDINGS.iter().any(|e| f.ends_with(e))
}

/// The tracked text files (UTF-8), with their contents.
fn text_files() -> Vec<(String, String)> {
    tracked()
        .into_iter()
        .filter(|f| f != "Cargo.lock")
        .filter_map(|f| {
            let text = std::fs::read_to_string(root().join(&f)).ok()?;
            Some((f, text))
        })
        .collect()
}

fn report(what: &str, found: &[String]) {
    assert!(
        found.is_empty(),
        "{} {what}:\n{}",
        found.len(),
        found.join("\n")
    );
}

#[test]
fn no_source_file_is_over_800_lines() {
    let found: Vec<String> = text_files()
        .into_iter()
        .filter(|(f, _)| is_source(f))
        .filter_map(|(f, text)| {
            let n = text.lines().count();
            (n > MAX_FILE_LINES).then(|| format!("{f}: {n} lines"))
        })
        .collect();
    report(&format!("source files over {MAX_FILE_LINES} lines"), &found);
}

/// Collects the functions of one Rust file longer than the limit.
struct LongFunctions<'a> {
    file: &'a str,
    found: Vec<String>,
    /// The longest function seen (lines).
    longest: usize,
}

impl LongFunctions<'_> {
    fn check(&mut self, name: &syn::Ident, span: proc_macro2::Span) {
        let (start, end) = (span.start().line, span.end().line);
        let n = end + 1 - start;
        self.longest = self.longest.max(n);
        if n > MAX_FUNCTION_LINES {
            self.found
                .push(format!("{}:{start}: fn {name}: {n} lines", self.file));
        }
    }
}

impl<'ast> Visit<'ast> for LongFunctions<'_> {
    fn visit_item_fn(&mut self, f: &'ast syn::ItemFn) {
        self.check(&f.sig.ident, f.span());
        syn::visit::visit_item_fn(self, f);
    }
    fn visit_impl_item_fn(&mut self, f: &'ast syn::ImplItemFn) {
        self.check(&f.sig.ident, f.span());
        syn::visit::visit_impl_item_fn(self, f);
    }
    fn visit_trait_item_fn(&mut self, f: &'ast syn::TraitItemFn) {
        if f.default.is_some() {
            self.check(&f.sig.ident, f.span());
        }
        syn::visit::visit_trait_item_fn(self, f);
    }
}

#[test]
fn no_rust_function_is_over_150_lines() {
    let mut found = Vec::new();
    let (mut files, mut longest) = (0, 0);
    for (f, text) in text_files().iter().filter(|(f, _)| f.ends_with(".rs")) {
        let tree = syn::parse_file(text).unwrap_or_else(|e| panic!("{f}: {e}"));
        let mut v = LongFunctions {
            file: f,
            found: Vec::new(),
            longest: 0,
        };
        v.visit_file(&tree);
        found.extend(v.found);
        longest = longest.max(v.longest);
        files += 1;
    }
    assert!(files > 100, "only {files} Rust files found");
    // the spans cover whole bodies (a span of one token would make every function one line)
    assert!(longest > 60, "the longest function is {longest} lines");
    println!("{files} Rust files, longest function {longest} lines");
    report(
        &format!("Rust functions over {MAX_FUNCTION_LINES} lines"),
        &found,
    );
}

#[test]
fn no_python_function_is_over_150_lines() {
    let files: Vec<String> = tracked()
        .into_iter()
        .filter(|f| f.ends_with(".py"))
        .collect();
    assert!(!files.is_empty(), "no Python files found");
    // each function's first and last line from Python's own parser
    let script = "import ast, sys\n\
        for f in sys.argv[1:]:\n\
        \x20   for n in ast.walk(ast.parse(open(f).read(), f)):\n\
        \x20       if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)):\n\
        \x20           print(f, n.lineno, n.end_lineno - n.lineno + 1, n.name)\n";
    let out = Command::new("python3")
        .current_dir(root())
        .arg("-c")
        .arg(script)
        .args(&files)
        .output()
        .expect("python3");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.lines().count() > 20, "too few functions read:\n{text}");
    let found: Vec<String> = text
        .lines()
        .filter_map(|l| {
            let w: Vec<&str> = l.split(' ').collect();
            let n: usize = w[2].parse().unwrap();
            (n > MAX_FUNCTION_LINES).then(|| format!("{}:{}: def {}: {n} lines", w[0], w[1], w[3]))
        })
        .collect();
    report(
        &format!("Python functions over {MAX_FUNCTION_LINES} lines"),
        &found,
    );
}

/// The places in `text` where "issue" (any case) is followed by an optional '#' and a number.
fn issue_citations(text: &str) -> Vec<usize> {
    let lower = text.to_lowercase();
    let b = lower.as_bytes();
    let mut at = Vec::new();
    let mut from = 0;
    while let Some(k) = lower[from..].find("issue") {
        let mut i = from + k + "issue".len();
        while i < b.len() && (b[i] == b' ' || b[i] == b'#') {
            i += 1;
        }
        if i < b.len() && b[i].is_ascii_digit() && i > from + k + "issue".len() {
            at.push(lower[..from + k].matches('\n').count() + 1);
        }
        from += k + 1;
    }
    at
}

#[test]
fn nothing_points_outside_the_repository_or_cites_an_issue_number() {
    // this file names the patterns it looks for
    let me = Path::new(file!()).to_string_lossy().replace('\\', "/");
    let outside = [concat!("..", "/shared"), concat!("/", "work/")];
    let mut found = Vec::new();
    for (f, text) in text_files() {
        if me.ends_with(&f) {
            continue;
        }
        for (k, line) in text.lines().enumerate() {
            for p in outside {
                if line.contains(p) {
                    found.push(format!("{f}:{}: points outside: {}", k + 1, line.trim()));
                }
            }
        }
        for line in issue_citations(&text) {
            found.push(format!("{f}:{line}: cites an issue number"));
        }
    }
    report(
        "references outside the repository or to issue numbers",
        &found,
    );
}

#[test]
fn the_issue_citation_finder_finds_citations() {
    // the finder itself, on text with and without a citation
    assert_eq!(issue_citations("a\nsee Issue #12 here\n"), vec![2]);
    assert_eq!(issue_citations("issue 7"), vec![1]);
    assert!(issue_citations("the issue is 3 cells wide?").is_empty());
    assert_eq!(issue_citations("x\nissue 7\n"), vec![2]);
}

#[path = "support/beads.rs"]
mod beads;

#[test]
fn the_tests_bead_constants_are_the_reference_data() {
    let text = std::fs::read_to_string(root().join("reference/jetbed.toml")).unwrap();
    let t: toml::Table = text.parse().unwrap();
    let p = t["particles"].as_table().expect("[particles]");
    let get = |k: &str| {
        p[k].as_float()
            .unwrap_or_else(|| panic!("particles.{k} is not a number"))
    };
    // the same decimal numbers: equal to the last bit
    assert_eq!(beads::D_P, get("diameter"));
    assert_eq!(beads::RHO_P, get("density"));
    assert_eq!(beads::K_N, get("spring_constant"));
    assert_eq!(beads::RESTITUTION, get("restitution"));
    assert_eq!(beads::FRICTION, get("friction"));
}
