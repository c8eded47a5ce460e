//! The fidelity ladder's arithmetic: each variant's metrics against the reference run's
//! (relative error), its cost per simulated second against the reference's (cost ratio), the
//! Pareto front of error against cost, and the noise floor (the relative difference of two
//! reference runs that differ only in their random seed).
//!
//! Units: wall times in s, costs in wall seconds per simulated second; errors are fractions
//! (0.1 = 10 %).

/// The header of `ladder.csv`, one row per (variant, metric).
pub const CSV_HEADER: &str =
    "variant,metric,reference,value,rel_error,wall_s,cost_per_sim_s,cost_ratio";

/// One run of the ladder: its name, its metrics (name, value; NaN where not measured) and its
/// cost.
#[derive(Clone, Debug, PartialEq)]
pub struct RunCost {
    /// The variant's name (the reference's included).
    pub variant: String,
    /// Its metrics in a fixed order shared by every run: (name, value in SI units).
    pub metrics: Vec<(String, f64)>,
    /// Wall time of its coupled steps, s.
    pub wall_s: f64,
    /// Simulated time of its coupled steps, s.
    pub sim_s: f64,
}

impl RunCost {
    /// Wall seconds per simulated second.
    pub fn cost_per_sim_s(&self) -> f64 {
        self.wall_s / self.sim_s
    }

    /// The value of metric `name` (None when the run has no such metric).
    pub fn metric(&self, name: &str) -> Option<f64> {
        self.metrics.iter().find(|m| m.0 == name).map(|m| m.1)
    }
}

/// `|value - reference| / |reference|`: 0 when the two are equal, NaN when either is NaN,
/// infinite when the reference is 0 and the value is not.
pub fn rel_error(reference: f64, value: f64) -> f64 {
    if value == reference {
        return 0.0;
    }
    (value - reference).abs() / reference.abs()
}

/// One row of `ladder.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct LadderRow {
    /// The variant's name.
    pub variant: String,
    /// The metric's name.
    pub metric: String,
    /// The reference run's value (SI).
    pub reference: f64,
    /// This variant's value (SI).
    pub value: f64,
    /// [`rel_error`] of the two.
    pub rel_error: f64,
    /// The variant's wall time, s.
    pub wall_s: f64,
    /// The variant's wall seconds per simulated second.
    pub cost_per_sim_s: f64,
    /// Its cost per simulated second over the reference's.
    pub cost_ratio: f64,
}

/// The rows of every run against `reference` (which is one of `runs` or a run of its own), in
/// the order of `runs` and of each run's metrics. Metrics absent from the reference are left
/// out.
pub fn rows(reference: &RunCost, runs: &[RunCost]) -> Vec<LadderRow> {
    let ref_cost = reference.cost_per_sim_s();
    let mut out = vec![];
    for run in runs {
        for (name, value) in &run.metrics {
            let Some(r) = reference.metric(name) else {
                continue;
            };
            out.push(LadderRow {
                variant: run.variant.clone(),
                metric: name.clone(),
                reference: r,
                value: *value,
                rel_error: rel_error(r, *value),
                wall_s: run.wall_s,
                cost_per_sim_s: run.cost_per_sim_s(),
                cost_ratio: run.cost_per_sim_s() / ref_cost,
            });
        }
    }
    out
}

/// `ladder.csv`'s text: [`CSV_HEADER`] and one line per row (Rust's shortest round-trip
/// formatting, `NaN` written `nan`).
pub fn csv(rows: &[LadderRow]) -> String {
    let f = |x: f64| {
        if x.is_nan() {
            "nan".to_string()
        } else {
            format!("{x:?}")
        }
    };
    let mut s = format!("{CSV_HEADER}\n");
    for r in rows {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{}\n",
            r.variant,
            r.metric,
            f(r.reference),
            f(r.value),
            f(r.rel_error),
            f(r.wall_s),
            f(r.cost_per_sim_s),
            f(r.cost_ratio)
        ));
    }
    s
}

/// The largest finite relative error of `variant` over `metrics` (all its metrics when empty);
/// NaN when none is finite.
pub fn worst_error(rows: &[LadderRow], variant: &str, metrics: &[&str]) -> f64 {
    rows.iter()
        .filter(|r| r.variant == variant)
        .filter(|r| metrics.is_empty() || metrics.contains(&r.metric.as_str()))
        .map(|r| r.rel_error)
        .filter(|e| e.is_finite())
        .fold(f64::NAN, f64::max)
}

/// The indices of the Pareto-optimal points of (cost, error): no other point is at most as
/// costly and at most as wrong with one of the two strictly smaller. Points with a non-finite
/// coordinate are never on the front. Sorted by cost.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<usize> {
    let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let mut front: Vec<usize> = (0..points.len())
        .filter(|&i| finite(&points[i]))
        .filter(|&i| {
            let (c, e) = points[i];
            !points
                .iter()
                .any(|q| finite(q) && q.0 <= c && q.1 <= e && (q.0 < c || q.1 < e))
        })
        .collect();
    front.sort_by(|&a, &b| points[a].0.total_cmp(&points[b].0));
    front
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(name: &str, dp: f64, wall: f64, sim: f64) -> RunCost {
        RunCost {
            variant: name.into(),
            metrics: vec![("dp_mean".into(), dp), ("f_bub".into(), f64::NAN)],
            wall_s: wall,
            sim_s: sim,
        }
    }

    #[test]
    fn rows_follow_from_values_and_costs() {
        let r = run("ref", 200.0, 100.0, 0.5);
        let v = run("cheap", 210.0, 10.0, 1.0);
        let rows = rows(&r, &[r.clone(), v]);
        assert_eq!(rows.len(), 4);
        assert_eq!(rows[0].rel_error, 0.0);
        assert_eq!(rows[0].cost_ratio, 1.0);
        // 210 / 200 - 1 = 0.05 and (10 / 1) / (100 / 0.5) = 0.05, up to rounding
        assert!(approx::abs_diff_eq!(
            rows[2].rel_error,
            0.05,
            epsilon = 1e-15
        ));
        assert!(approx::abs_diff_eq!(
            rows[2].cost_ratio,
            0.05,
            epsilon = 1e-15
        ));
        assert!(rows[1].rel_error.is_nan());
        let text = csv(&rows);
        assert!(text.starts_with(CSV_HEADER));
        assert!(
            text.contains("ref,f_bub,nan,nan,nan,100.0,200.0,1.0"),
            "{text}"
        );
    }

    #[test]
    fn the_pareto_front_keeps_only_undominated_points() {
        // (cost, error): 1 is dominated by 0 (costlier and worse), 3 by 2 (same cost, worse)
        let p = [
            (1.0, 0.1),
            (2.0, 0.2),
            (3.0, 0.01),
            (3.0, 0.05),
            (0.5, 0.5),
            (f64::NAN, 0.0),
        ];
        assert_eq!(pareto_front(&p), vec![4, 0, 2]);
    }
}
