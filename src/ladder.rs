//! `jetbed study ladder SCENE --vary KEY=v1,v2,... [--vary ...]`: error against run time.
//!
//! Every variant of SCENE (its bases merged, the varied keys overridden through the toml crate
//! and validated by the scene crate before anything runs) is its own resumable coupled run,
//! target/runs/NAME_VARIANT, through the launcher's library entry (the calibration's
//! mechanism: a finished run of the same scene text is reused, an interrupted one resumed). The
//! reference can be run again with its random seeds offset (`--seeds 2`): the relative
//! difference of the two is the noise floor. Each run's metrics are computed with the study's
//! report code (`ladder/measure.rs`), compared with the reference's, and written as
//! `ladder.csv` (`variant,metric,reference,value,rel_error,wall_s,cost_per_sim_s,cost_ratio`)
//! and `ladder.png` (error against cost per simulated second, the Pareto front, the noise
//! floor) in `--out` (default target/runs/NAME_ladder).
//!
//! Variants are one key at a time from the reference by default: each knob's error is then
//! seen alone and the number of runs grows as the sum of the value counts, not their product
//! (each run here costs minutes to hours); `--product` runs every combination.

mod measure;
mod variants;

use anyhow::{bail, Context, Result};
use metrics::ladder::{self as lad, RunCost};
use std::path::PathBuf;

use crate::calibrate::runs::{ensure_scene_run, BaseScene};
use crate::report::files::Staged;

/// The study's commands.
#[derive(clap::Subcommand)]
pub enum StudyCommand {
    /// Error against run time: each variant of SCENE a resumable coupled run, its metrics
    /// against the reference's beside its cost (ladder.csv, ladder.png).
    Ladder(LadderArgs),
}

/// Runs a study command.
pub fn run(c: StudyCommand) -> Result<()> {
    match c {
        StudyCommand::Ladder(a) => ladder(&a),
    }
}

/// Arguments of `jetbed study ladder`.
#[derive(clap::Args, Debug)]
pub struct LadderArgs {
    /// The coupled scene (bases allowed): the reference is this scene with every varied key at
    /// its first value.
    pub scene: PathBuf,
    /// A key and its values, `KEY=v1,v2,...` (keys: coarse_grain, spring_softening,
    /// dt_over_tau, dx in m, coupling_interval in s); repeat for several keys.
    #[arg(long, required = true)]
    pub vary: Vec<String>,
    /// Every combination of the values instead of one key at a time.
    #[arg(long)]
    pub product: bool,
    /// The variant the errors are taken against (default: every key at its first value).
    #[arg(long)]
    pub reference: Option<String>,
    /// Runs of the reference with different seeds (2 gives the noise floor).
    #[arg(long, default_value_t = 1)]
    pub seeds: u64,
    /// Output folder (default target/runs/NAME_ladder).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Sampling rate of the pressure record, Hz (the lab's 100; short runs need more samples).
    #[arg(long, default_value_t = 100.0)]
    pub fs: f64,
    /// Start-up time dropped from the pressure record, s.
    #[arg(long, default_value_t = 0.0)]
    pub discard: f64,
    /// Segment length of the pressure statistics, s (default: the whole record after the
    /// discard).
    #[arg(long)]
    pub segment: Option<f64>,
    /// Simulated time of every run, s (sets `fluid.end_time` and `simulation.duration`;
    /// default: the scene's).
    #[arg(long)]
    pub end_time: Option<f64>,
    /// How each run is launched: fluid side, threads, DEM ranks.
    #[command(flatten)]
    pub launch: crate::couple::Launch,
    /// Wall-clock hours of this invocation (a chunk): the run under way when they have passed
    /// stops at its next checkpoint with exit code 75; the same command continues the ladder.
    #[arg(long, value_parser = crate::couple::positive_hours)]
    pub wall_hours: Option<f64>,
}

/// A planned run: its variant name, run name and scene text.
struct Planned {
    variant: String,
    run: String,
    text: String,
}

/// Every run's scene, checked before anything runs.
fn plan(a: &LadderArgs, base: &BaseScene) -> Result<(Vec<Planned>, String, Vec<String>)> {
    if a.seeds == 0 {
        bail!("--seeds = 0: allowed >= 1 (runs of the reference)");
    }
    let varies = a
        .vary
        .iter()
        .map(|v| variants::parse_vary(v))
        .collect::<Result<Vec<_>>>()?;
    let all = variants::enumerate(&varies, a.product)?;
    let names: Vec<String> = all.iter().map(|v| v.name.clone()).collect();
    let reference = match &a.reference {
        Some(r) if !names.contains(r) => {
            bail!(
                "--reference {r}: not a variant; the variants are {}",
                names.join(", ")
            )
        }
        Some(r) => r.clone(),
        None => names[0].clone(),
    };
    let mut planned = vec![];
    for v in &all {
        let seeds = if v.name == reference { a.seeds } else { 1 };
        for s in 0..seeds {
            let variant = if s == 0 {
                v.name.clone()
            } else {
                format!("{}_seed{}", v.name, s + 1)
            };
            let run = format!("{}_{variant}", base.name);
            if !coupling::transport::is_valid_run_name(&run) {
                bail!("the run name {run} is not allowed (1-64 letters, digits, '_' or '-'): shorten the scene's name");
            }
            let text = variants::scene_text(&base.table, &run, v, s, a.end_time)?;
            planned.push(Planned { variant, run, text });
        }
    }
    Ok((planned, reference, names))
}

/// Runs `jetbed study ladder`.
///
/// # Errors
/// A refused key or value (before anything runs), a failed run, a run whose records cannot be
/// reduced; nothing written before is overwritten by a failure.
pub fn ladder(a: &LadderArgs) -> Result<()> {
    let base = BaseScene::read(&a.scene)?;
    let (planned, reference, names) = plan(a, &base)?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("target/runs").join(format!("{}_ladder", base.name)));
    std::fs::create_dir_all(out.join("scenes"))
        .with_context(|| format!("creating {}", out.display()))?;
    println!(
        "== ladder of {} ({} runs: {}; reference {reference}, {} seed(s))",
        a.scene.display(),
        planned.len(),
        if a.product {
            "every combination"
        } else {
            "one key at a time"
        },
        a.seeds
    );
    let settings = measure::PressureSettings {
        fs: a.fs,
        discard_s: a.discard,
        segment_s: a.segment,
    };
    let mut costs: Vec<RunCost> = vec![];
    let started = std::time::Instant::now();
    for p in &planned {
        let scene_path = out.join("scenes").join(format!("{}.toml", p.run));
        let left = crate::couple::hours_left(a.wall_hours, started, &format!("run {}", p.run))?;
        let run = ensure_scene_run(&p.run, &p.text, &scene_path, &a.launch, left)
            .with_context(|| format!("the ladder run {}", p.run))?;
        let keep = out.join("records").join(&p.variant);
        let c = measure::measure(&p.variant, &run.dir, &run.scene, settings, &keep)?;
        println!(
            "   {}: {:.1} s wall for {:.4} s simulated ({:.4e} s per simulated s)",
            p.variant,
            c.wall_s,
            c.sim_s,
            c.cost_per_sim_s()
        );
        costs.push(c);
    }
    write_outputs(&out, &costs, &reference, &names, a)
}

/// ladder.csv, ladder.png and summary.txt, staged and renamed together.
fn write_outputs(
    out: &std::path::Path,
    costs: &[RunCost],
    reference: &str,
    names: &[String],
    a: &LadderArgs,
) -> Result<()> {
    let r = costs
        .iter()
        .find(|c| c.variant == reference)
        .context("the reference's run")?;
    let rows = lad::rows(r, costs);
    let seed2 = format!("{reference}_seed2");
    let noise: Vec<(String, f64)> = rows
        .iter()
        .filter(|x| x.variant == seed2)
        .map(|x| (x.metric.clone(), x.rel_error))
        .collect();
    let front_metrics = [
        "dp_mean",
        "f_bub",
        "penetration_left",
        "penetration_right",
        "fr_mean",
    ];
    let title = format!(
        "{}: error against cost ({})",
        a.scene.display(),
        a.vary.join(" ")
    );
    let fig = metrics::ladder_figure::LadderFigure {
        rows: &rows,
        reference,
        variants: names,
        front_metrics: &front_metrics,
        noise_floor: &noise,
        title: &title,
    };
    let mut text = format!("ladder of {} against {reference}\n", a.scene.display());
    for c in costs {
        text.push_str(&format!(
            "  {:<24} wall {:>10.1} s  simulated {:.5} s  cost {:.4e} s/s  worst error (DP mean, f_bub, P_j, Fr) {:.4e}\n",
            c.variant,
            c.wall_s,
            c.sim_s,
            c.cost_per_sim_s(),
            lad::worst_error(&rows, &c.variant, &front_metrics)
        ));
    }
    if noise.is_empty() {
        text.push_str("  noise floor: not measured (run with --seeds 2)\n");
    } else {
        for (m, e) in &noise {
            text.push_str(&format!("  noise floor {m:<22} {e:.4e}\n"));
        }
    }
    let mut staged = Staged::default();
    staged.write(&out.join("ladder.csv"), &lad::csv(&rows))?;
    metrics::ladder_figure::draw_ladder(&staged.temp_for(&out.join("ladder.png")), &fig)?;
    staged.write(&out.join("summary.txt"), &text)?;
    staged.commit()?;
    print!("{text}");
    println!(
        "outputs: {} (ladder.csv, ladder.png, summary.txt)",
        out.display()
    );
    Ok(())
}
