//! `jetbed calibrate SCENE --law wen_yu|syamlal_obrien [--values v1,v2,...]`: the paper's drag
//! calibration. For each value of the law's tuning parameter it runs SCENE (with its bases) as a
//! coupled run whose drag law is the law at that value, through the launcher's library entry
//! (`couple::run`: resumable, a finished run is reused); reads the run's U_mf where the
//! inlet-plane pressure drop first reaches 99 % of the beads' weight per bed area on the scene's
//! velocity ramp; fits U_mf against the parameter by least squares (metrics::calibration) and
//! solves for the parameter at the measured U_mf (reference/jetbed.toml: 0.5325 +- 0.0254 m/s).
//!
//! The scene must ramp U: its `[fluid.inlet_ramp]`'s last segment is the ramp (rising), and its
//! first point must be below every run's U_mf (the scene says which velocity and why).
//!
//! Outputs in target/runs/NAME_cal_LAW/: `scenes/` (one run scene per value), `umf.csv`
//! (param, U_mf, crossing time, threshold, run), `calibration.png` (U_mf against the parameter,
//! the fit, the measured band), `calibrated.toml` (the `[coupling]` drag of the calibrated value,
//! a part study scenes name as a `base`) and `summary.txt`. Each value's run is
//! target/runs/NAME_LAW_VALUE.

mod detect;
pub mod runs;

use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};

use crate::report::files::Staged;
use scene::TunedLaw;

/// Arguments of `jetbed calibrate`.
#[derive(clap::Args, Debug)]
pub struct CalibrateArgs {
    /// The calibration scene (TOML with [fluid.inlet_ramp], [coupling]; bases allowed).
    pub scene: PathBuf,
    /// The drag law whose parameter is calibrated.
    #[arg(long, value_enum)]
    pub law: TunedLaw,
    /// The parameter's values, comma separated (at least 3, distinct; default: four about the
    /// paper's calibrated value, see TunedLaw::default_values).
    #[arg(long, value_delimiter = ',', num_args = 1..)]
    pub values: Option<Vec<f64>>,
    /// How each run is launched: fluid side, threads, DEM ranks.
    #[command(flatten)]
    pub launch: crate::couple::Launch,
    /// Wall-clock hours of this invocation (a chunk): the run under way when they have passed
    /// stops at its next checkpoint with exit code 75; the same command continues.
    #[arg(long, value_parser = crate::couple::positive_hours)]
    pub wall_hours: Option<f64>,
    /// Also write the calibrated drag part here (e.g. scenes/study/parts/drag_wen_yu.toml).
    #[arg(long)]
    pub write: Option<PathBuf>,
}

/// The values to run: given (checked) or the law's defaults.
///
/// # Errors
/// Fewer than 3 values, a repeated value, or a value outside the law's allowed range (each
/// naming `--values`, the value and the range).
pub fn checked_values(law: TunedLaw, values: Option<&[f64]>) -> Result<Vec<f64>> {
    let v = values.map_or_else(|| law.default_values().to_vec(), <[f64]>::to_vec);
    if v.len() < 3 {
        bail!(
            "--values: {} value(s) given, at least 3 needed (the fit's standard error needs n - 2 >= 1 residual degree of freedom)",
            v.len()
        );
    }
    for (i, &p) in v.iter().enumerate() {
        law.drag(p).validate().map_err(|e| {
            anyhow::anyhow!(
                "--values[{i}] = {p} is outside the {} law's range: {e}",
                law.name()
            )
        })?;
        if v[..i].contains(&p) {
            bail!("--values[{i}] = {p} repeats an earlier value: each value is one run");
        }
    }
    Ok(v)
}

/// Runs `jetbed calibrate`.
///
/// # Errors
/// Bad arguments or scene, a failed run, a run whose U_mf cannot be read, a degenerate fit;
/// nothing computed before is overwritten by a failure.
pub fn run(a: &CalibrateArgs) -> Result<()> {
    let started = std::time::Instant::now();
    let values = checked_values(a.law, a.values.as_deref())?;
    let base = runs::BaseScene::read(&a.scene)?;
    let ramp = detect::Ramp::of(&base.fluid)
        .with_context(|| format!("the velocity ramp of {}", a.scene.display()))?;
    let reference = metrics::reference::Reference::load(&reference_path())?;
    let dir = PathBuf::from("target/runs").join(format!("{}_cal_{}", base.name, a.law.name()));
    std::fs::create_dir_all(dir.join("scenes"))
        .with_context(|| format!("creating {}", dir.display()))?;
    println!(
        "== calibrating {} on {} ({} values; ramp from {} m/s at t = {} s, dU/dt = {:.4} m/s^2)",
        a.law.name(),
        a.scene.display(),
        values.len(),
        ramp.u_start,
        ramp.t_start,
        ramp.rate
    );
    let mut points = vec![];
    for &p in &values {
        let left = crate::couple::hours_left(
            a.wall_hours,
            started,
            &format!("the run of {} = {p}", a.law.name()),
        )?;
        let run = runs::ensure_run(&base, a, &dir, p, left)?;
        let c = detect::umf_of_run(&run.dir, &run.scene, &ramp).with_context(|| {
            format!("U_mf of run {} ({} = {p})", run.dir.display(), a.law.name())
        })?;
        println!(
            "   {} = {p}: U_mf = {:.4} m/s (t = {:.4} s, threshold {:.2} Pa)",
            a.law.name(),
            c.u_mf,
            c.t,
            c.threshold
        );
        points.push((p, c, run.dir));
    }
    let target = reference.particles.u_mf;
    let band = reference.particles.u_mf_uncertainty;
    let paper = match a.law {
        TunedLaw::WenYu => reference.drag_calibration.wen_yu_sphericity,
        TunedLaw::SyamlalObrien => reference.drag_calibration.syamlal_c1,
    };
    let out = Outcome {
        law: a.law,
        points: &points,
        target,
        band,
        paper,
    };
    out.write(&dir, a.write.as_deref())
}

/// The repository's reference file (located at build time; the program reads it at run time).
fn reference_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("reference/jetbed.toml")
}

/// What a calibration found, and its files.
struct Outcome<'a> {
    law: TunedLaw,
    points: &'a [(f64, detect::Crossing, PathBuf)],
    target: f64,
    band: f64,
    paper: f64,
}

impl Outcome<'_> {
    /// Fits, prints, and writes umf.csv, calibrated.toml, calibration.png, summary.txt (and
    /// `extra`, a copy of calibrated.toml), each through a temporary file.
    fn write(&self, dir: &Path, extra: Option<&Path>) -> Result<()> {
        let params: Vec<f64> = self.points.iter().map(|p| p.0).collect();
        let umf: Vec<f64> = self.points.iter().map(|p| p.1.u_mf).collect();
        let fit = metrics::calibration::fit_line(&params, &umf)?;
        let inv = fit.invert(self.target, 0.0)?;
        let lo = fit.invert(self.target - self.band, 0.0)?.param;
        let hi = fit.invert(self.target + self.band, 0.0)?.param;
        let name = self.law.name();
        let mut csv = String::from("param,u_mf_m_s,t_cross_s,threshold_pa,run\n");
        for (p, c, run) in self.points {
            csv.push_str(&format!(
                "{p},{},{},{},{}\n",
                c.u_mf,
                c.t,
                c.threshold,
                run.display()
            ));
        }
        let mut text = format!(
            "calibration of {name} ({})\n  fit                   U_mf = {:.5} + {:.5} p m/s (se {:.5}, {:.5}; residual se {:.5} m/s, {} runs)\n",
            self.law.param_label(),
            fit.intercept,
            fit.slope,
            fit.intercept_se,
            fit.slope_se,
            fit.residual_se,
            fit.n
        );
        text.push_str(&format!(
            "  calibrated            {name} = {:.4} +- {:.4} (fit standard error) at U_mf = {} m/s\n",
            inv.param, inv.param_se, self.target
        ));
        text.push_str(&format!(
            "  measured band         U_mf {} +- {} m/s maps to {name} in [{:.4}, {:.4}]\n",
            self.target,
            self.band,
            lo.min(hi),
            lo.max(hi)
        ));
        text.push_str(&format!(
            "  paper (MFIX-Exa)      {name} = {} (its own numerics: docs/design.md, \"Drag\")\n",
            self.paper
        ));
        let part = format!(
            "# The {name} drag calibrated by `jetbed calibrate` ({} runs; fit standard error {:.4};\n# the paper's value for MFIX-Exa: {}). A scene part: name it as a `base`.\n[coupling]\ndrag = {}\n",
            fit.n,
            inv.param_se,
            self.paper,
            drag_inline(self.law, inv.param)
        );
        let fig = metrics::calibration::CalibrationFigure {
            params: &params,
            umf: &umf,
            fit: &fit,
            target: self.target,
            band_half_width: self.band,
            param_label: self.law.param_label(),
            title: &format!("U_mf against the {name} parameter"),
        };
        // every output under a temporary name first, renamed into place only when all are
        // written (the reports' mechanism)
        let mut staged = Staged::default();
        metrics::calibration::calibration_figure(
            &staged.temp_for(&dir.join("calibration.png")),
            &fig,
        )?;
        staged.write(&dir.join("umf.csv"), &csv)?;
        staged.write(&dir.join("calibrated.toml"), &part)?;
        text.push_str(&format!(
            "  files                 {} (umf.csv, calibrated.toml, calibration.png)\n",
            dir.display()
        ));
        if let Some(p) = extra {
            staged.write(p, &part)?;
            text.push_str(&format!("  written               {}\n", p.display()));
        }
        staged.write(&dir.join("summary.txt"), &text)?;
        staged.commit()?;
        print!("{text}");
        Ok(())
    }
}

/// The scene's inline drag table of `law` at `p`, e.g. `{ WenYu = { sphericity = 1.1 } }`.
pub fn drag_inline(law: TunedLaw, p: f64) -> String {
    match law {
        TunedLaw::WenYu => format!("{{ WenYu = {{ sphericity = {p:?} }} }}"),
        TunedLaw::SyamlalObrien => format!("{{ SyamlalOBrien = {{ c1 = {p:?} }} }}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_are_checked_against_the_count_repeats_and_the_law_range() {
        let e = checked_values(TunedLaw::WenYu, Some(&[1.0, 1.1])).unwrap_err();
        assert!(
            e.to_string().contains("--values: 2 value(s)") && e.to_string().contains("at least 3"),
            "{e}"
        );
        let e = checked_values(TunedLaw::SyamlalObrien, Some(&[0.4, 0.5, 1.2])).unwrap_err();
        let m = e.to_string();
        assert!(
            m.contains("--values[2] = 1.2") && m.contains("c1") && m.contains("(0, 1)"),
            "{m}"
        );
        let e = checked_values(TunedLaw::WenYu, Some(&[1.0, -0.5, 1.2])).unwrap_err();
        let m = e.to_string();
        assert!(
            m.contains("--values[1] = -0.5") && m.contains("sphericity") && m.contains("> 0"),
            "{m}"
        );
        let e = checked_values(TunedLaw::WenYu, Some(&[1.0, 1.1, 1.0])).unwrap_err();
        assert!(e.to_string().contains("--values[2] = 1 repeats"), "{e}");
        assert_eq!(checked_values(TunedLaw::WenYu, None).unwrap().len(), 4);
    }

    #[test]
    fn the_calibrated_part_parses_as_the_law_at_its_value() {
        for (law, p) in [(TunedLaw::WenYu, 1.0625), (TunedLaw::SyamlalObrien, 0.4757)] {
            let text = format!("drag = {}\n", drag_inline(law, p));
            #[derive(serde::Deserialize)]
            struct D {
                drag: coupling::drag::DragLaw,
            }
            let d: D = toml::from_str(&text).unwrap();
            assert_eq!(d.drag, law.drag(p));
        }
    }
}
