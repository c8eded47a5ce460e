//! The particle-particle scenes of the LIGGGHTS quick set (scenes/regression/: single contacts
//! head-on, oblique sliding and sticking; the re-contact channels, whose LIGGGHTS-law histories
//! live until a list rebuild) on 2 ranks, one bead a slab, against today's one-rank engine:
//! bitwise equal final states. Each bead has one contact at a time and the pair kernel is
//! exactly antisymmetric, so the two ranks sum the same forces in the same order as one rank;
//! the one-rank engine's agreement with LIGGGHTS (the regression harness, docs/liggghts.md)
//! then carries over unchanged. The single-bead wall scenes cannot run on 2 ranks (refused:
//! bad_input.rs).

use crate::common::*;

const SCENES: [&str; 5] = [
    "contact_pp_head_on",
    "contact_pp_oblique_sliding",
    "contact_pp_oblique_sticking",
    "recontact_channel",
    "recontact_channel_rebuild",
];

#[test]
fn pair_regression_scenes_on_two_ranks_equal_one_rank_bitwise() {
    let dir = tempfile::tempdir().unwrap();
    for name in SCENES {
        let path = format!(
            "{}/../scenes/regression/{name}.toml",
            env!("CARGO_MANIFEST_DIR")
        );
        let text = std::fs::read_to_string(&path).unwrap();
        let scene = dem::Scene::from_str(&text, &path).unwrap();
        let dt = scene.build().unwrap().dt;
        let steps = ((scene.simulation.duration / dt) - 1e-9).ceil() as u64;
        let out = dir.path().join(format!("{name}.bin"));
        let s = mpirun_ok(
            2,
            &[
                &path,
                "--steps",
                &steps.to_string(),
                "--state",
                out.to_str().unwrap(),
            ],
        );
        let (_, one) = one_rank(&text, steps);
        assert_eq!(
            read_state(&out),
            one,
            "{name}: 2 ranks vs 1, bitwise ({s:?})"
        );
    }
}
