//! The jet bed built from a case: the inlet cross-section against the analytic area of the half
//! ellipse (pi (W/2) D_mx / 2), and both jet models' volume flow against U_j pi D_j^2 / 4 per jet
//! after one step (the projection must carry exactly what the boundary imposes).
//! Tolerances: area 2e-3 relative at dx = 6.84 mm (the cut-cell faces are exact for the
//! piecewise-linear wall through the nodes; the chord error is ~(dx/R)^2/12 ~ 2e-4, doubled for
//! margin and the four nodes at the ends of the ellipse); flows 1e-9 relative (solver tolerance).

use fluid::case::{CaseSolver, FluidCase};
use fluid::solver::GasOnly;

fn case(model: &str) -> FluidCase {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenes/fluid_only/jetbed_coarse.toml"
    ))
    .unwrap()
    .replace("model = \"EB\"", &format!("model = \"{model}\""));
    FluidCase::from_str(&text).unwrap()
}

#[test]
fn jet_bed_area_and_jet_flows() {
    for model in ["EB", "flow"] {
        let mut s = case(model).build().unwrap();
        let exact = std::f64::consts::PI * (0.2858 / 2.0) * 0.15169 / 2.0;
        let area = s.geom.bottom_area();
        assert!(
            (area - exact).abs() / exact < 2e-3,
            "area {area} vs {exact}"
        );
        let gas = GasOnly::new(s.geom.n_cells());
        let pf = gas.fields();
        let dt = s.stable_dt();
        s.step(dt, &pf).unwrap();
        let q = 197.0 * std::f64::consts::PI * 0.00386f64.powi(2) / 4.0;
        let jets = -fluid::monitors::side_flow(&s, 0, 0) - fluid::monitors::side_flow(&s, 0, 1)
            + s.boundaries
                .wall_inflows
                .iter()
                .map(|w| w.flow)
                .sum::<f64>();
        assert!(
            (jets - 2.0 * q).abs() / (2.0 * q) < 1e-9,
            "{model}: jets {jets} vs {}",
            2.0 * q
        );
        let q_in = -fluid::monitors::side_flow(&s, 1, 0);
        let q_out = fluid::monitors::side_flow(&s, 1, 1);
        let rel = (q_out - q_in - jets).abs() / q_out;
        assert!(
            rel < 1e-9,
            "{model}: outlet {q_out} vs inlet {q_in} + jets {jets}"
        );
        println!("{model}: bed area {area:.6e} m^2 (exact {exact:.6e}), jets {jets:.6e} m^3/s");
    }
}
