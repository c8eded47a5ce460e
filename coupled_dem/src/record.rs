//! `coupling.csv`, the DEM side's record of every fluid step, kept consistent across a resume.
//! Columns: `step`, `t` (s, the step's end), `dt_f` (s), `substeps`, `redistributed_volume`
//! (m^3, solid volume the deposition moved out of cells above `max_solid_fraction`),
//! `peak_solid_fraction` (largest cell solid fraction before that), `exchange_s`, `dem_s`
//! (wall times, s), `wall_force_y` (N, the particles' vertical force on the walls, mean over
//! the substeps), `wait_s`, `interp_s` (s), `max_overlap_pp` and `max_overlap_pw`: the largest
//! particle-particle overlap (as a fraction of the smaller diameter of the pair) and
//! particle-wall overlap (as a fraction of the particle's diameter) measured by the contact
//! passes of the step's substeps (dimensionless; a parcel's own diameter in a coarse-grained
//! run), `momentum_y` (kg m/s, the particles' vertical momentum at the step's end). Readers
//! find columns by name.

use crate::side::StepOutcome;
use anyhow::{bail, Context, Result};
use std::io::Write;
use std::path::Path;

/// Opens `coupling.csv`: created with its header for a fresh run; for a run resumed at fluid
/// step `k`, the header and the rows of steps < k are kept (later ones, written after the
/// checkpoint by the interrupted run, and a torn last line are dropped) and rows are appended.
pub fn open_coupling_csv(
    path: &Path,
    resume_at: Option<u64>,
) -> Result<std::io::BufWriter<std::fs::File>> {
    const HEADER: &str =
        "step,t,dt_f,substeps,redistributed_volume,peak_solid_fraction,exchange_s,dem_s,wall_force_y,wait_s,interp_s,max_overlap_pp,max_overlap_pw,momentum_y";
    let mut keep = format!("{HEADER}\n");
    if let Some(k) = resume_at {
        let old = std::fs::read_to_string(path).unwrap_or_default();
        let n_cols = HEADER.split(',').count();
        if let Some(head) = old.lines().next().filter(|h| *h != HEADER) {
            bail!(
                "{}: written by another build ({} columns, this build writes {n_cols}: {HEADER}); cannot resume this run with this build (use --force to start over)",
                path.display(),
                head.split(',').count()
            );
        }
        let mut expect = 0u64;
        for line in old.lines().skip(1) {
            let cols: Vec<&str> = line.split(',').collect();
            let Some(step) = cols.first().and_then(|v| v.parse::<u64>().ok()) else {
                continue;
            };
            if cols.len() != n_cols || step >= k {
                continue;
            }
            if step != expect {
                bail!(
                    "{}: row of step {step} where step {expect} was expected; cannot resume at step {k} with a broken series (use --force to start over)",
                    path.display()
                );
            }
            expect += 1;
            keep.push_str(line);
            keep.push('\n');
        }
        if expect != k {
            bail!(
                "{} holds rows up to step {} only; cannot resume at step {k} (use --force to start over)",
                path.display(),
                expect as i64 - 1
            );
        }
    }
    std::fs::write(path, &keep).with_context(|| format!("writing {}", path.display()))?;
    let f = std::fs::OpenOptions::new()
        .append(true)
        .open(path)
        .with_context(|| format!("opening {}", path.display()))?;
    Ok(std::io::BufWriter::new(f))
}

/// Writes the row of fluid step `k` (ending at `t_done` s, of length `dt_f` s) answered with
/// `o`, after `wait_s` s waiting for the fluid side and `exchange_s` s of deposition and
/// sending, and flushes it: the launcher reads the last row for its progress and for the step
/// a chunk (`--wall-hours`) stops after, so every row must be on disk when its step is done
/// (one write per fluid step).
pub fn write_row(
    csv: &mut impl Write,
    k: u64,
    t_done: f64,
    dt_f: f64,
    o: &StepOutcome,
    exchange_s: f64,
    wait_s: f64,
) -> std::io::Result<()> {
    writeln!(
        csv,
        "{k},{t_done:.9e},{dt_f:.6e},{},{:.6e},{:.6},{exchange_s:.6e},{:.6e},{:.6e},{wait_s:.6e},{:.6e},{:.6e},{:.6e},{:.9e}",
        o.substeps,
        o.deposition.redistributed_volume,
        o.deposition.peak_solid_fraction,
        o.dem_s,
        o.wall_force_y,
        o.interp_s,
        o.max_pair_overlap,
        o.max_wall_overlap,
        o.momentum_y
    )?;
    csv.flush()
}

#[cfg(test)]
mod tests {
    use super::open_coupling_csv;

    /// A record whose header is not this build's (an older build's, with a column fewer) is
    /// refused on resume, naming both layouts, and left as it was.
    #[test]
    fn a_record_of_another_layout_is_refused_on_resume() {
        let dir = std::env::temp_dir().join(format!("coupling_csv_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("coupling.csv");
        let old = "step,t,dt_f\n0,1e-3,1e-3\n1,2e-3,1e-3\n";
        std::fs::write(&path, old).unwrap();
        let e = open_coupling_csv(&path, Some(2)).unwrap_err().to_string();
        assert!(
            e.contains("written by another build (3 columns") && e.contains("--force"),
            "{e}"
        );
        assert_eq!(std::fs::read_to_string(&path).unwrap(), old);
        // a fresh run writes the header alone
        drop(open_coupling_csv(&path, None).unwrap());
        let head = std::fs::read_to_string(&path).unwrap();
        assert!(head.starts_with("step,t,dt_f,substeps,") && head.ends_with("momentum_y\n"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
