//! The paper's Table 4 side by side with ours: per operating condition the experiment (value
//! ± 95 % CI), the paper's MFIX-Exa variants and our variants, each model value with its
//! relative error against the experiment, as a markdown table and as a long-format CSV.
//!
//! Missing values (a penetration the paper does not give, a `nan` of ours) are `-` in the
//! markdown and empty fields in the CSV. Units: Pa for the pressure drop statistics, m for the
//! penetrations, Fr dimensionless; relative errors are fractions (percent in the markdown).

use crate::reference::{Condition, Experiment, ModelRow, Reference, Variant};
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// The five metrics of Table 4, in its column order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    /// Mean bed pressure drop, Pa.
    DpMean,
    /// Standard deviation of the bed pressure drop, Pa.
    DpStd,
    /// Left jet penetration P_jL, m.
    PenetrationLeft,
    /// Right jet penetration P_jR, m.
    PenetrationRight,
    /// Mean front-face Froude number, -.
    FrMean,
}

impl Metric {
    /// All five, in Table 4's order.
    pub const ALL: [Metric; 5] = [
        Metric::DpMean,
        Metric::DpStd,
        Metric::PenetrationLeft,
        Metric::PenetrationRight,
        Metric::FrMean,
    ];

    /// The name used in the CSV and in the reports' `name: value` lines.
    pub fn name(self) -> &'static str {
        match self {
            Metric::DpMean => "dp_mean",
            Metric::DpStd => "dp_std",
            Metric::PenetrationLeft => "penetration_left",
            Metric::PenetrationRight => "penetration_right",
            Metric::FrMean => "fr_mean",
        }
    }

    /// The markdown column header, with the unit.
    pub fn header(self) -> &'static str {
        match self {
            Metric::DpMean => "mean ΔP (Pa)",
            Metric::DpStd => "σ(ΔP) (Pa)",
            Metric::PenetrationLeft => "P_jL (m)",
            Metric::PenetrationRight => "P_jR (m)",
            Metric::FrMean => "mean Fr (-)",
        }
    }

    /// Decimals shown in the markdown (the paper's precision).
    pub fn decimals(self) -> usize {
        match self {
            Metric::DpMean => 1,
            Metric::DpStd => 2,
            Metric::PenetrationLeft | Metric::PenetrationRight => 4,
            Metric::FrMean => 3,
        }
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// One of our runs' metrics; `None` or a non-finite value means missing.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct VariantMetrics {
    /// Mean bed pressure drop, Pa.
    pub dp_mean: Option<f64>,
    /// Standard deviation of the bed pressure drop, Pa.
    pub dp_std: Option<f64>,
    /// Left jet penetration P_jL, m.
    pub penetration_left: Option<f64>,
    /// Right jet penetration P_jR, m.
    pub penetration_right: Option<f64>,
    /// Mean front-face Froude number, -.
    pub fr_mean: Option<f64>,
}

impl VariantMetrics {
    /// The value of `m`, `None` when missing or not finite.
    pub fn get(&self, m: Metric) -> Option<f64> {
        let v = match m {
            Metric::DpMean => self.dp_mean,
            Metric::DpStd => self.dp_std,
            Metric::PenetrationLeft => self.penetration_left,
            Metric::PenetrationRight => self.penetration_right,
            Metric::FrMean => self.fr_mean,
        };
        v.filter(|x| x.is_finite())
    }
}

/// Our runs, keyed by condition and variant; absent pairs are not in the table.
pub type OurRuns = BTreeMap<(Condition, Variant), VariantMetrics>;

/// Where a row's numbers come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// The lab (with 95 % CIs).
    Experiment,
    /// The paper's MFIX-Exa simulations.
    MfixExa,
    /// Our runs.
    Ours,
}

impl Source {
    /// The name used in the markdown and the CSV.
    pub fn name(self) -> &'static str {
        match self {
            Source::Experiment => "experiment",
            Source::MfixExa => "MFIX-Exa",
            Source::Ours => "ours",
        }
    }
}

/// One row of Table 4: five values (Table 4's order), their CIs (experiment only) and their
/// relative errors against the experiment (models only).
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The operating condition.
    pub condition: Condition,
    /// Where the numbers come from.
    pub source: Source,
    /// The model variant (`None` for the experiment).
    pub variant: Option<Variant>,
    /// Values in [`Metric::ALL`] order; `None` where missing.
    pub values: [Option<f64>; 5],
    /// 95 % CI half-widths (experiment only).
    pub ci95: [Option<f64>; 5],
    /// (value - experiment) / experiment, fractions (models only).
    pub rel_error: [Option<f64>; 5],
}

/// Table 4, ours beside the paper's, for both conditions.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyTable {
    /// Per condition: experiment, the four MFIX-Exa variants, then ours in variant order.
    pub rows: Vec<Row>,
}

/// (value - reference) / reference; `None` when either is missing or the reference is zero.
pub fn relative_error(value: Option<f64>, reference: Option<f64>) -> Option<f64> {
    match (value, reference) {
        (Some(v), Some(r)) if r != 0.0 && v.is_finite() && r.is_finite() => Some((v - r) / r),
        _ => None,
    }
}

fn experiment_values(e: &Experiment) -> ([Option<f64>; 5], [Option<f64>; 5]) {
    (
        [
            e.dp_mean,
            e.dp_std,
            e.penetration_left,
            e.penetration_right,
            e.fr_mean,
        ]
        .map(Some),
        [
            e.dp_mean_ci,
            e.dp_std_ci,
            e.penetration_left_ci,
            e.penetration_right_ci,
            e.fr_mean_ci,
        ]
        .map(Some),
    )
}

fn model_values(m: &ModelRow) -> [Option<f64>; 5] {
    [
        Some(m.dp_mean),
        Some(m.dp_std),
        m.penetration_left,
        m.penetration_right,
        Some(m.fr_mean),
    ]
}

/// Builds the table from the reference and our runs.
pub fn build(reference: &Reference, ours: &OurRuns) -> StudyTable {
    let mut rows = Vec::new();
    for c in Condition::ALL {
        let paper = reference.results.condition(c);
        let (exp, ci) = experiment_values(&paper.experiment);
        rows.push(Row {
            condition: c,
            source: Source::Experiment,
            variant: None,
            values: exp,
            ci95: ci,
            rel_error: [None; 5],
        });
        let model_row = |source, v, values: [Option<f64>; 5]| Row {
            condition: c,
            source,
            variant: Some(v),
            values,
            ci95: [None; 5],
            rel_error: std::array::from_fn(|i| relative_error(values[i], exp[i])),
        };
        for v in Variant::ALL {
            rows.push(model_row(
                Source::MfixExa,
                v,
                model_values(paper.mfix_exa.variant(v)),
            ));
        }
        for v in Variant::ALL {
            if let Some(m) = ours.get(&(c, v)) {
                rows.push(model_row(Source::Ours, v, Metric::ALL.map(|k| m.get(k))));
            }
        }
    }
    StudyTable { rows }
}

impl StudyTable {
    /// The rows of one condition, in table order.
    pub fn condition(&self, c: Condition) -> impl Iterator<Item = &Row> {
        self.rows.iter().filter(move |r| r.condition == c)
    }

    /// The markdown table: one section per condition, one row per source and variant; model
    /// cells read `value (+x.x %)` with the relative error against the experiment.
    pub fn markdown(&self) -> String {
        let mut s = String::from("# Table 4: the paper's results and ours\n");
        for c in Condition::ALL {
            let _ = write!(s, "\n## {}\n\n| source | variant |", c.name());
            for m in Metric::ALL {
                let _ = write!(s, " {} |", m.header());
            }
            s.push_str("\n|---|---|");
            s.push_str(&"---:|".repeat(Metric::ALL.len()));
            s.push('\n');
            for row in self.condition(c) {
                s.push_str(&markdown_row(row));
                s.push('\n');
            }
        }
        s
    }

    /// The CSV: `condition,source,variant,metric,value,ci95,rel_error_vs_experiment`, one line
    /// per row and metric; empty fields where a value is missing or does not apply.
    pub fn csv(&self) -> String {
        let mut s =
            String::from("condition,source,variant,metric,value,ci95,rel_error_vs_experiment\n");
        let opt = |v: Option<f64>| v.map_or_else(String::new, |x| x.to_string());
        for row in &self.rows {
            for m in Metric::ALL {
                let i = m.index();
                let _ = writeln!(
                    s,
                    "{},{},{},{},{},{},{}",
                    row.condition.name(),
                    row.source.name(),
                    row.variant.map_or("", Variant::name),
                    m.name(),
                    opt(row.values[i]),
                    opt(row.ci95[i]),
                    opt(row.rel_error[i]),
                );
            }
        }
        s
    }
}

/// One markdown line of `row`.
pub fn markdown_row(row: &Row) -> String {
    let mut s = format!(
        "| {} | {} |",
        row.source.name(),
        row.variant.map_or("-", Variant::name)
    );
    for m in Metric::ALL {
        let _ = write!(s, " {} |", markdown_cell(row, m));
    }
    s
}

/// One markdown cell: `-` when missing, `v ± ci` for the experiment (the CI as given, e.g. the
/// paper's 13.75 Pa), `v (+x.x %)` for a model.
pub fn markdown_cell(row: &Row, m: Metric) -> String {
    let i = m.index();
    let d = m.decimals();
    match (row.values[i], row.ci95[i], row.rel_error[i]) {
        (None, _, _) => "-".into(),
        (Some(v), Some(ci), _) => format!("{v:.d$} ± {ci}"),
        (Some(v), None, Some(e)) => format!("{v:.d$} ({:+.1} %)", 100.0 * e),
        (Some(v), None, None) => format!("{v:.d$}"),
    }
}
