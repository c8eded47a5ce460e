//! Drag laws against values computed independently from their published formulas
//! (`fixtures/drag_laws.py`, output checked in as `fixtures/drag_laws.json`), plus branch
//! continuity and the zero-slip (Stokes) limits derived by hand.
//!
//! Tolerance: 1e-12 relative. The Python script and the Rust code evaluate algebraically equal
//! but differently arranged expressions (C_D |u| versus C_D Re), so they agree to a few ulps
//! times the conditioning of `powf` and `sqrt`; 1e-12 leaves three orders of margin and would
//! still catch any wrong constant or exponent.

// Index loops over the three vector components read closer to the formulas here.
#![allow(clippy::needless_range_loop)]

use coupling::drag::{beetstra, gidaspow, syamlal_obrien, wen_yu};
use coupling::{beta, fluid_force, parcel_fluid_force, DragInput, DragLaw, FluidForceInput};

#[derive(serde::Deserialize)]
struct Case {
    law: DragLaw,
    d_p: f64,
    eps_g: f64,
    rho_g: f64,
    mu_g: f64,
    slip: f64,
    beta_p: f64,
}

#[derive(serde::Deserialize)]
struct Fixture {
    cases: Vec<Case>,
}

fn input(d_p: f64, eps_g: f64, slip: f64) -> DragInput {
    DragInput {
        d_p,
        eps_g,
        rho_g: 1.2,
        mu_g: 1.8e-5,
        slip,
    }
}

#[test]
fn every_law_matches_its_published_formula() {
    let text = include_str!("../fixtures/drag_laws.json");
    let fx: Fixture = serde_json::from_str(text).unwrap();
    assert!(fx.cases.len() > 1000);
    let mut worst = 0.0f64;
    for c in &fx.cases {
        c.law.validate().unwrap();
        let inp = DragInput {
            d_p: c.d_p,
            eps_g: c.eps_g,
            rho_g: c.rho_g,
            mu_g: c.mu_g,
            slip: c.slip,
        };
        inp.validate().unwrap();
        let got = beta(&inp, &c.law);
        let rel = (got - c.beta_p).abs() / c.beta_p.abs();
        worst = worst.max(rel);
        assert!(
            rel < 1e-12,
            "{:?} d_p={} eps_g={} slip={}: rust {got} vs python {} (rel {rel:e})",
            c.law,
            c.d_p,
            c.eps_g,
            c.slip,
            c.beta_p
        );
    }
    eprintln!("worst relative deviation from the fixture: {worst:e}");
}

#[test]
fn syamlal_obrien_default_d1_is_continuous_at_085() {
    // d1 = 1.28 + ln c1 / ln 0.85 makes B (hence V_r and beta) continuous at eps_g = 0.85:
    // the one-sided values differ only by the O(delta) slope.
    let c1 = 0.4757;
    let d1 = syamlal_obrien::default_d1(c1);
    assert!(
        approx::abs_diff_eq!(d1, 5.852, epsilon = 5e-4),
        "docs/design.md quotes d1 = 5.852, got {d1}"
    );
    let law = DragLaw::SyamlalOBrien { c1, d1: None };
    for &slip in &[0.01, 0.5, 5.0] {
        let lo = beta(&input(1e-3, 0.85, slip), &law);
        let hi = beta(&input(1e-3, 0.85 + 1e-9, slip), &law);
        // Relative slope of beta in eps_g is O(10), so a 1e-9 step moves it by ~1e-8.
        assert!((hi - lo).abs() / lo < 1e-7, "jump at 0.85: {lo} vs {hi}");
    }
    // Original constants: d1 = 1.28 + ln 0.8 / ln 0.85 = 2.653 (the published 2.65, rounded).
    assert!(approx::abs_diff_eq!(
        syamlal_obrien::default_d1(0.8),
        2.65,
        epsilon = 5e-3
    ));
}

#[test]
fn wen_yu_jump_at_re_1000_is_the_published_one() {
    // Published C_D: 24/Re (1 + 0.15 Re^0.687) -> 0.4387 just below Re = 1000, 0.44 above.
    let below = 24.0 / 1000.0 * (1.0 + 0.15 * 1000f64.powf(0.687));
    let expect = 0.44 / below;
    let eps = 0.9;
    let d = 1e-3;
    // slip giving Re = 1000 exactly: Re = eps rho d slip / mu
    let slip = 1000.0 * 1.8e-5 / (eps * 1.2 * d);
    let law = DragLaw::WenYu { sphericity: 1.0 };
    let lo = beta(&input(d, eps, slip * (1.0 - 1e-12)), &law);
    let hi = beta(&input(d, eps, slip), &law);
    let ratio = hi / lo;
    assert!(
        approx::abs_diff_eq!(ratio, expect, epsilon = 1e-9),
        "ratio {ratio}, expected {expect}"
    );
    assert!(
        approx::abs_diff_eq!(ratio, 1.0, epsilon = 0.004),
        "jump is about 0.3 %"
    );
    assert_eq!(wen_yu::RE_NEWTON, 1000.0);
}

#[test]
fn gidaspow_dense_branch_is_ergun_and_dilute_is_wen_yu() {
    let inp = input(5e-4, 0.45, 0.3);
    let eps_s = 0.55;
    // Ergun (1952): dp/dL = 150 mu eps_s^2 U / (eps^3 d^2) + 1.75 rho eps_s U^2 / (eps^3 d),
    // superficial U = eps_g * slip.
    let dp_dl = 150.0 * eps_s * eps_s * 1.8e-5 / (0.45f64.powi(3) * 5e-4 * 5e-4) * (0.45 * 0.3)
        + 1.75 * eps_s * 1.2 / (0.45f64.powi(3) * 5e-4) * (0.45 * 0.3) * (0.45 * 0.3);
    // Model A force balance on the gas of a packed bed: the drag per bed volume,
    // eps_s beta_p slip, balances eps_g dp/dL.
    let expect = 0.45 * dp_dl / (eps_s * 0.3);
    let got = gidaspow::beta(&inp);
    assert!((got - expect).abs() / expect < 1e-12, "{got} vs {expect}");
    let dil = input(5e-4, 0.9, 0.3);
    assert_eq!(gidaspow::beta(&dil), wen_yu::beta(&dil, 1.0));
    assert_eq!(gidaspow::EPS_SWITCH, 0.8);
}

#[test]
fn zero_slip_limits_are_stokes_like() {
    let d = 2e-3;
    let mu = 1.8e-5;
    let stokes = 18.0 * mu / (d * d);
    for &eps in &[0.4, 0.7, 0.95, 1.0] {
        let i0 = input(d, eps, 0.0);
        // Wen-Yu: C_D Re -> 24, beta_p -> 18 mu eps^-2.65 / (psi d)^2.
        let psi = 1.167;
        let wy = beta(&i0, &DragLaw::WenYu { sphericity: psi });
        let wy_ref = 18.0 * mu * eps.powf(-2.65) / (psi * psi * d * d);
        assert!((wy - wy_ref).abs() / wy_ref < 1e-14);
        // Syamlal-O'Brien: V_r -> A = eps^4.14, C_D Re -> 4.8^2 V_r.
        let so = beta(
            &i0,
            &DragLaw::SyamlalOBrien {
                c1: 0.8,
                d1: Some(2.65),
            },
        );
        let a = eps.powf(4.14);
        let so_ref = 0.75 * eps * mu * 23.04 * a / (a * a * d * d);
        assert!((so - so_ref).abs() / so_ref < 1e-13, "{so} vs {so_ref}");
        // Beetstra: F -> 10 phi/eps^2 + eps^2 (1 + 1.5 sqrt phi).
        let phi = 1.0 - eps;
        let f = 10.0 * phi / (eps * eps) + eps * eps * (1.0 + 1.5 * phi.sqrt());
        let bv = beetstra::beta(&i0);
        let bv_ref = stokes * eps * f;
        assert!((bv - bv_ref).abs() / bv_ref < 1e-14);
        // Approaching zero slip is continuous (no branch at Re = 0).
        let small = beetstra::beta(&input(d, eps, 1e-12));
        assert!((small - bv).abs() / bv < 1e-6);
    }
    // A single sphere in unbounded gas (eps = 1) under every law tends to Stokes (within the
    // law's own low-Re constant: Syamlal-O'Brien's 4.8^2 * 3/4 = 17.28, not 18).
    assert!(approx::abs_diff_eq!(
        beta(&input(d, 1.0, 0.0), &DragLaw::WenYu { sphericity: 1.0 }),
        stokes,
        epsilon = 1e-9 * stokes
    ));
    assert!(approx::abs_diff_eq!(
        beetstra::beta(&input(d, 1.0, 0.0)),
        stokes,
        epsilon = 1e-9 * stokes
    ));
}

#[test]
fn fluid_force_split_adds_up() {
    let law = DragLaw::WenYu { sphericity: 1.167 };
    let inp = FluidForceInput {
        d_p: 1e-3,
        u_p: [0.1, -0.2, 0.05],
        u_g: [0.4, 0.9, -0.1],
        grad_p: [10.0, -9000.0, 3.0],
        eps_g: 0.45,
        rho_g: 1.2,
        mu_g: 1.8e-5,
    };
    let f = fluid_force(&inp, &law);
    let vp = std::f64::consts::PI * 1e-9 / 6.0;
    let rel = [0.3f64, 1.1, -0.15];
    let slip = (rel[0] * rel[0] + rel[1] * rel[1] + rel[2] * rel[2]).sqrt();
    let b = beta(
        &DragInput {
            d_p: 1e-3,
            eps_g: 0.45,
            rho_g: 1.2,
            mu_g: 1.8e-5,
            slip,
        },
        &law,
    );
    assert!(approx::abs_diff_eq!(f.beta_p, b, epsilon = 1e-15 * b));
    assert!(approx::abs_diff_eq!(
        f.beta_vp,
        vp * b,
        epsilon = 1e-15 * vp * b
    ));
    for a in 0..3 {
        let scale = f.beta_vp * 1.0;
        // drag = explicit part - beta_vp u_p
        assert!(approx::abs_diff_eq!(
            f.drag[a],
            (f.drag_explicit[a] - f.beta_vp * inp.u_p[a]),
            epsilon = 1e-14 * scale
        ));
        assert!(approx::abs_diff_eq!(
            f.drag[a],
            vp * b * rel[a],
            epsilon = 1e-14 * scale
        ));
        assert!((f.pressure[a] + vp * inp.grad_p[a]).abs() <= 1e-15 * vp * 9000.0);
    }
}

/// A coarse-grained parcel of alpha = 2.5 standing for alpha^3 beads: its drag is alpha^3 times
/// the drag of one real bead at the real bead's Reynolds number (Wen-Yu's published formula
/// through [`beta`] with the bead's diameter), not the drag of a sphere of the parcel's size,
/// whose beta_p (~1/d for Wen-Yu at this Re) would be about 2.5x smaller. Rounding only: 1e-14.
#[test]
fn a_parcel_feels_the_drag_of_its_real_beads() {
    let law = DragLaw::WenYu { sphericity: 1.0 };
    let (alpha, d) = (2.5f64, 1.231e-3);
    let inp = FluidForceInput {
        d_p: d,
        u_p: [0.0, 0.1, 0.0],
        u_g: [0.05, 1.3, 0.0],
        grad_p: [0.0, -9000.0, 0.0],
        eps_g: 0.5,
        rho_g: 1.2,
        mu_g: 1.8e-5,
    };
    let beads = alpha.powi(3);
    let one = fluid_force(&inp, &law);
    let p = parcel_fluid_force(&inp, &law, beads);
    let slip = (0.05f64.powi(2) + 1.2f64.powi(2)).sqrt();
    let b = beta(
        &DragInput {
            d_p: d,
            eps_g: 0.5,
            rho_g: 1.2,
            mu_g: 1.8e-5,
            slip,
        },
        &law,
    );
    assert!(
        approx::abs_diff_eq!(p.beta_p, b, epsilon = 1e-14 * b),
        "beta_p per solid volume is the bead's"
    );
    let v_parcel = std::f64::consts::PI / 6.0 * (alpha * d).powi(3);
    assert!(approx::abs_diff_eq!(
        p.beta_vp,
        v_parcel * b,
        epsilon = 1e-14 * v_parcel * b
    ));
    for a in 0..3 {
        assert!(approx::abs_diff_eq!(
            p.drag[a],
            beads * one.drag[a],
            epsilon = 1e-14 * p.beta_vp * 1.3
        ));
        assert!((p.pressure[a] + v_parcel * inp.grad_p[a]).abs() <= 1e-14 * v_parcel * 9000.0);
    }
    let big = beta(
        &DragInput {
            d_p: alpha * d,
            eps_g: 0.5,
            rho_g: 1.2,
            mu_g: 1.8e-5,
            slip,
        },
        &law,
    );
    assert!(
        big < 0.6 * b,
        "a parcel-sized sphere's beta_p {big} vs the bead's {b}"
    );
}

#[test]
fn invalid_inputs_are_named() {
    let e = input(1e-3, 1.2, 0.1).validate().unwrap_err().to_string();
    assert!(e.contains("eps_g") && e.contains("1.2"), "{e}");
    let e = DragLaw::SyamlalOBrien { c1: 1.5, d1: None }
        .validate()
        .unwrap_err()
        .to_string();
    assert!(e.contains("c1") && e.contains("1.5"), "{e}");
}
