//! The study table on synthetic metrics: relative errors against hand-computed fractions, the
//! markdown rows written out by hand, `-` for missing values, the CSV's shape, and the bar
//! chart as a real image with our bars in it.

use approx::assert_relative_eq;
use metrics::reference::{Condition, Reference, Variant};
use metrics::study_figure::draw_study_chart;
use metrics::study_table::{build, relative_error, OurRuns, Source, VariantMetrics};
use std::path::Path;

/// The repository's reference file with round experiment values, so every relative error is
/// a fraction one can write down by hand.
fn reference() -> Reference {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../reference/jetbed.toml");
    let mut r = Reference::load(&path).unwrap();
    let e = &mut r.results.marginal.experiment;
    e.dp_mean = 4000.0;
    e.dp_mean_ci = 4.0;
    e.dp_std = 20.0;
    e.dp_std_ci = 1.0;
    e.penetration_left = 0.1;
    e.penetration_left_ci = 0.002;
    e.penetration_right = 0.08;
    e.penetration_right_ci = 0.001;
    e.fr_mean = 0.5;
    e.fr_mean_ci = 0.02;
    r
}

/// Ours: a complete marginal EB_WenYu run except a `nan` right penetration, and a slight
/// flow_Syam run without front metrics.
fn ours() -> OurRuns {
    let mut runs = OurRuns::new();
    runs.insert(
        (Condition::Marginal, Variant::EbWenYu),
        VariantMetrics {
            dp_mean: Some(4200.0),
            dp_std: Some(30.0),
            penetration_left: Some(0.09),
            penetration_right: Some(f64::NAN),
            fr_mean: Some(0.6),
        },
    );
    runs.insert(
        (Condition::Slight, Variant::FlowSyam),
        VariantMetrics {
            dp_mean: Some(3500.0),
            dp_std: Some(50.0),
            ..VariantMetrics::default()
        },
    );
    runs
}

#[test]
fn relative_errors_are_the_hand_computed_fractions() {
    let table = build(&reference(), &ours());
    let row = table
        .rows
        .iter()
        .find(|r| r.source == Source::Ours && r.condition == Condition::Marginal)
        .unwrap();
    // (4200 - 4000) / 4000, (30 - 20) / 20, (0.09 - 0.1) / 0.1, (0.6 - 0.5) / 0.5; a few ulps
    // from one subtraction and one division of decimal fractions (1e-12 relative)
    let expected = [0.05, 0.5, -0.1, 0.2];
    for (i, e) in [0, 1, 2, 4].into_iter().zip(expected) {
        assert_relative_eq!(row.rel_error[i].unwrap(), e, max_relative = 1e-12);
    }
    assert_eq!(row.values[3], None, "a nan penetration is missing");
    assert_eq!(row.rel_error[3], None);
    // the paper's own MFIX-Exa marginal EB_WenYu mean against the paper's experiment:
    // (3849.4 - 3563.3) / 3563.3 = 286.1 / 3563.3, written out independently (1e-12 relative)
    let paper = build(
        &Reference::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../reference/jetbed.toml"))
            .unwrap(),
        &OurRuns::new(),
    );
    let mfix = paper
        .rows
        .iter()
        .find(|r| r.source == Source::MfixExa && r.variant == Some(Variant::EbWenYu))
        .unwrap();
    assert_relative_eq!(
        mfix.rel_error[0].unwrap(),
        286.1 / 3563.3,
        max_relative = 1e-12
    );
    assert_eq!(relative_error(Some(1.0), Some(0.0)), None, "zero reference");
    assert_eq!(relative_error(None, Some(1.0)), None);
}

#[test]
fn the_markdown_holds_the_expected_rows_with_dashes_for_missing() {
    let md = build(&reference(), &ours()).markdown();
    for line in [
        "| experiment | - | 4000.0 ± 4 | 20.00 ± 1 | 0.1000 ± 0.002 | 0.0800 ± 0.001 | 0.500 ± 0.02 |",
        "| ours | EB_WenYu | 4200.0 (+5.0 %) | 30.00 (+50.0 %) | 0.0900 (-10.0 %) | - | 0.600 (+20.0 %) |",
        // slight experiment is the paper's: (3500 - 3680.6) / 3680.6 = -4.9 %, (50 - 41.72) / 41.72 = +19.8 %
        "| ours | flow_Syam | 3500.0 (-4.9 %) | 50.00 (+19.8 %) | - | - | - |",
        // the paper gives no slight flow_* penetration: (4148.4 - 3680.6) / 3680.6 = +12.7 %,
        // (592.4 - 41.72) / 41.72 = +1319.9 %, (1.591 - 1.151) / 1.151 = +38.2 %
        "| MFIX-Exa | flow_Syam | 4148.4 (+12.7 %) | 592.40 (+1319.9 %) | - | - | 1.591 (+38.2 %) |",
    ] {
        assert!(md.lines().any(|l| l == line), "no line\n{line}\nin\n{md}");
    }
    // variants we did not run are not in the table
    assert!(!md.contains("| ours | EB_Syam |"), "{md}");
    assert_eq!(md.matches("| ours |").count(), 2, "{md}");
    assert!(md.contains("## marginal") && md.contains("## slight"));
}

#[test]
fn the_csv_has_one_line_per_row_and_metric() {
    let csv = build(&reference(), &ours()).csv();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(
        lines[0],
        "condition,source,variant,metric,value,ci95,rel_error_vs_experiment"
    );
    // two conditions x (experiment + 4 MFIX-Exa) rows + our 2 rows, 5 metrics each
    assert_eq!(lines.len() - 1, (2 * 5 + 2) * 5);
    assert!(lines.iter().all(|l| l.split(',').count() == 7));
    assert!(lines.contains(&"marginal,experiment,,dp_mean,4000,4,"));
    assert!(lines.contains(&"marginal,ours,EB_WenYu,penetration_right,,,"));
    assert!(lines.contains(&"slight,MFIX-Exa,flow_WenYu,penetration_left,,,"));
    let row = lines
        .iter()
        .find(|l| l.starts_with("marginal,ours,EB_WenYu,dp_mean,"))
        .unwrap();
    let rel: f64 = row.rsplit(',').next().unwrap().parse().unwrap();
    // (4200 - 4000) / 4000 through the CSV's shortest round-trip text (1e-12 relative)
    assert_relative_eq!(rel, 0.05, max_relative = 1e-12);
}

#[test]
fn the_chart_is_an_image_with_our_bars() {
    let dir = tempfile::tempdir().unwrap();
    let table = build(&reference(), &ours());
    let path = dir.path().join("marginal.png");
    draw_study_chart(&path, &table, Condition::Marginal).unwrap();
    let img = image::open(&path).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (1400, 700));
    // our first variant's bar colour (and the experiment's dark grey) must be drawn
    let count = |c: [u8; 3]| img.pixels().filter(|p| p.0 == c).count();
    assert!(count([214, 39, 40]) > 500, "our bars are missing");
    assert!(
        count([60, 60, 60]) > 500,
        "the experiment's bars are missing"
    );
}
