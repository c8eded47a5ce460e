//! `jetbed report study DIR`: the paper's Table 4 beside ours, from a folder of finished runs.
//!
//! DIR holds one folder per run named `<condition>_<variant>` (e.g. `marginal_EB_WenYu`), each
//! with the printed outputs of `jetbed report pressure` and `jetbed report front` saved as
//! `pressure.txt` and `front.txt`. Everything is read and checked before anything is written;
//! the outputs are staged under temporary names and renamed once all are complete.

use super::files::Staged;
use anyhow::{bail, ensure, Context, Result};
use metrics::reference::{Condition, Reference, Variant};
use metrics::study_figure::draw_study_chart;
use metrics::study_table::{self, OurRuns, VariantMetrics};
use std::path::{Path, PathBuf};

/// The reference file used when `--reference` is not given: the repository's, found from the
/// source tree this binary was built from.
pub const DEFAULT_REFERENCE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/reference/jetbed.toml");

/// Arguments of `jetbed report study`.
#[derive(clap::Args)]
pub struct StudyArgs {
    /// Folder of runs: one sub-folder `<condition>_<variant>` per run holding `pressure.txt`
    /// and `front.txt` (the printed `name: value` lines of the two reports).
    pub dir: PathBuf,
    /// The paper's numbers (default: the repository's reference/jetbed.toml, located at build
    /// time).
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// Output folder (default: DIR/study_report). Only table4.md, table4.csv and the two
    /// PNGs in it are overwritten.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// The file of each report's printed lines and the lines the table needs from it.
const PRESSURE_FILE: &str = "pressure.txt";
const FRONT_FILE: &str = "front.txt";
const PRESSURE_LINES: [&str; 2] = ["dp_mean", "dp_std"];
const FRONT_LINES: [&str; 3] = ["penetration_left", "penetration_right", "fr_mean"];

/// Runs the report: prints the markdown table, writes table4.md, table4.csv and
/// table4_<condition>.png.
pub fn run(args: &StudyArgs) -> Result<()> {
    let reference_path = args
        .reference
        .clone()
        .unwrap_or_else(|| PathBuf::from(DEFAULT_REFERENCE));
    let reference = Reference::load(&reference_path)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.dir.join("study_report"));
    let ours = read_runs(&args.dir, &out)?;
    let table = study_table::build(&reference, &ours);
    let markdown = table.markdown();
    let created = !out.exists();
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    if let Err(e) = write_outputs(&out, &table, &markdown) {
        if created {
            let _ = std::fs::remove_dir(&out);
        }
        return Err(e);
    }
    print!("{markdown}");
    eprintln!("outputs: {}", out.display());
    Ok(())
}

fn write_outputs(out: &Path, table: &study_table::StudyTable, markdown: &str) -> Result<()> {
    let mut staged = Staged::default();
    staged.write(&out.join("table4.md"), markdown)?;
    staged.write(&out.join("table4.csv"), &table.csv())?;
    for c in Condition::ALL {
        let png = out.join(format!("table4_{}.png", c.name()));
        draw_study_chart(&staged.temp_for(&png), table, c)?;
    }
    staged.commit()
}

/// Every allowed run folder name, for error messages.
fn allowed_names() -> String {
    Condition::ALL
        .iter()
        .flat_map(|c| {
            Variant::ALL
                .iter()
                .map(move |v| format!("{}_{}", c.name(), v.name()))
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The (condition, variant) a run folder's name stands for.
fn parse_name(name: &str) -> Option<(Condition, Variant)> {
    let (c, v) = name.split_once('_')?;
    Some((Condition::from_name(c)?, Variant::from_name(v)?))
}

/// Reads every run folder of `dir` (the output folder `out`, if inside, is skipped).
fn read_runs(dir: &Path, out: &Path) -> Result<OurRuns> {
    let entries = std::fs::read_dir(dir)
        .with_context(|| format!("reading the run folder {}", dir.display()))?;
    let out = out.canonicalize().ok();
    let mut folders = Vec::new();
    for entry in entries {
        let entry = entry.with_context(|| format!("reading {}", dir.display()))?;
        let path = entry.path();
        if !path.is_dir() || (out.is_some() && path.canonicalize().ok() == out) {
            continue;
        }
        folders.push(path);
    }
    folders.sort();
    let mut runs = OurRuns::new();
    for path in folders {
        let name = path
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        let Some(key) = parse_name(&name) else {
            bail!(
                "{}: folder name `{name}` is not `<condition>_<variant>`; allowed names: {}",
                path.display(),
                allowed_names()
            );
        };
        runs.insert(key, read_run(&path)?);
    }
    ensure!(
        !runs.is_empty(),
        "{}: no run folder; expected sub-folders named one of: {}",
        dir.display(),
        allowed_names()
    );
    Ok(runs)
}

/// The metrics of one run folder.
fn read_run(path: &Path) -> Result<VariantMetrics> {
    let p = read_lines(&path.join(PRESSURE_FILE), &PRESSURE_LINES)?;
    let f = read_lines(&path.join(FRONT_FILE), &FRONT_LINES)?;
    Ok(VariantMetrics {
        dp_mean: Some(p[0]),
        dp_std: Some(p[1]),
        penetration_left: Some(f[0]),
        penetration_right: Some(f[1]),
        fr_mean: Some(f[2]),
    })
}

/// The values of the `name: value` lines `names` in `file` (`nan` allowed, read as missing).
fn read_lines<const N: usize>(file: &Path, names: &[&str; N]) -> Result<[f64; N]> {
    let text = std::fs::read_to_string(file).with_context(|| {
        format!(
            "reading {} (save the report's printed lines there, see docs/study_metrics.md)",
            file.display()
        )
    })?;
    let mut values = [f64::NAN; N];
    for (k, name) in names.iter().enumerate() {
        let found = text.lines().enumerate().find_map(|(n, l)| {
            l.strip_prefix(name)
                .and_then(|rest| rest.strip_prefix(':'))
                .map(|v| (n + 1, v.trim()))
        });
        let Some((line, raw)) = found else {
            bail!(
                "{}: no `{name}: <value>` line (needed: {})",
                file.display(),
                names.join(", ")
            );
        };
        values[k] = raw.parse().map_err(|_| {
            anyhow::anyhow!(
                "{}:{line}: `{name}` is `{raw}`, not a number (a float or nan)",
                file.display()
            )
        })?;
    }
    Ok(values)
}
