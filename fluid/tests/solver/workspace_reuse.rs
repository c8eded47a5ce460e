//! The step's work arrays are kept between steps: a step with reused buffers must give the
//! same state, bit for bit, as the same step with fresh buffers (a cloned solver starts with
//! empty ones). The steps vary dt and the drag, so that the pressure hierarchy is rebuilt and
//! its coefficient storage handed back to the buffers, and alternate with steps that reuse it.

use fluid::bench::{default_dt, jet_case};
use fluid::case::CaseSolver;
use fluid::solver::ParticleFields;

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn reused_work_arrays_match_fresh_ones_bitwise() {
    let mut s = jet_case(12_000).build().unwrap();
    let n = s.geom.n_cells();
    let dt0 = default_dt(&s);
    let eps: Vec<f64> = (0..n).map(|c| 0.9 + 0.1 * ((c % 7) as f64 / 7.0)).collect();
    s.set_eps(&eps).unwrap();
    let zero = vec![0.0; n];
    for (k, (dtf, drag)) in [(1.0, 0.0), (1.0, 0.0), (0.5, 2.0), (0.5, 2.0), (1.0, 5.0)]
        .into_iter()
        .enumerate()
    {
        let beta: Vec<f64> = (0..n).map(|c| drag * ((c % 5) as f64)).collect();
        let pf = ParticleFields {
            eps_g: &eps,
            beta: &beta,
            beta_up: [&zero, &zero, &zero],
        };
        let mut fresh = s.clone();
        let a = s.step(dtf * dt0, &pf).unwrap();
        let b = fresh.step(dtf * dt0, &pf).unwrap();
        assert_eq!(a.pressure, b.pressure, "step {k}");
        for m in 0..3 {
            assert_eq!(
                bits(&s.state.u[m]),
                bits(&fresh.state.u[m]),
                "u[{m}], step {k}"
            );
            assert_eq!(
                bits(&s.state.uf[m]),
                bits(&fresh.state.uf[m]),
                "uf[{m}], step {k}"
            );
        }
        assert_eq!(bits(&s.state.p), bits(&fresh.state.p), "p, step {k}");
    }
}
