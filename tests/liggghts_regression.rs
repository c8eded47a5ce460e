//! Regression against LIGGGHTS 3.8 itself (Debian `liggghts`, the independent reference):
//! runs `scripts/liggghts_regression.sh --quick`, which installs LIGGGHTS if needed, runs the
//! single-contact scenes (exact mode: final displacement, velocity and spin to 1e-9 relative),
//! the re-contact scenes (the same at every step, with and without a list rebuild while the
//! pair is apart; equal rebuild counts) and a 500-bead settle (statistics within the tolerances written in docs/liggghts.md) in both
//! engines, and writes target/regression/liggghts.csv. The test fails if the script fails or any
//! row of the CSV has `pass = false`. About 2-4 minutes on 2 cores.

use std::path::Path;
use std::process::Command;

#[test]
fn quick_set_matches_liggghts() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let status = Command::new(root.join("scripts/liggghts_regression.sh"))
        .arg("--quick")
        .current_dir(root)
        .status()
        .expect("running scripts/liggghts_regression.sh");
    let csv = std::fs::read_to_string(root.join("target/regression/liggghts.csv"))
        .expect("target/regression/liggghts.csv written by the harness");
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("scene,quantity,liggghts,ours,rel_diff,tolerance,pass"),
        "CSV header"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(
        rows.iter().any(|r| r[0].starts_with("contact_"))
            && rows.iter().any(|r| r[0].starts_with("recontact_"))
            && rows.iter().any(|r| r[0].starts_with("settle_small")),
        "quick set must hold the single contacts, the re-contacts and the small settle"
    );
    let failed: Vec<String> = rows
        .iter()
        .filter(|r| r.len() != 7 || r[6] != "true")
        .map(|r| r.join(","))
        .collect();
    assert!(failed.is_empty(), "rows failed:\n{}", failed.join("\n"));
    assert!(status.success(), "liggghts_regression.sh --quick failed");
}
