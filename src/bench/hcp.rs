//! The dense hcp bed of the LIGGGHTS throughput comparison (scenes/regression/dense_bed.toml),
//! as the benchmarks start from it: relaxed under gravity, and widened to any bead count.

use anyhow::Result;

/// The regression scene of the dense hcp bed (scenes/regression/dense_bed.toml).
pub(crate) fn dense_bed_scene() -> Result<dem::Scene> {
    let text = include_str!("../../scenes/regression/dense_bed.toml");
    Ok(dem::Scene::from_str(
        text,
        "scenes/regression/dense_bed.toml",
    )?)
}

/// Beads of the regression scene's dense hcp bed (scenes/regression/dense_bed.toml).
pub(crate) const HCP_BEADS: usize = 100_000;

/// The regression scene of the dense hcp bed widened to `n` beads: its box and lattice region
/// scaled by sqrt(n / 100,000) in x and z and kept in y, so that the lattice holds the same
/// layers within one (the same weight on each bead, the same contacts) over a wider floor; `n` =
/// 100,000 is the scene unchanged.
///
/// # Errors
/// `n` below 1,000 (a bed narrower than about 4 d across), naming `--particles`.
pub(crate) fn dense_bed_of(n: usize) -> Result<dem::Scene> {
    let mut scene = dense_bed_scene()?;
    // the scene's own bead count (HCP_BEADS, asserted in the tests) is what is widened
    let base = scene
        .insert
        .iter()
        .find_map(|b| match b {
            dem::insert::InsertSpec::Lattice { count, .. } => *count,
            _ => None,
        })
        .ok_or_else(|| anyhow::anyhow!("scenes/regression/dense_bed.toml: no lattice count"))?;
    if n == base {
        return Ok(scene);
    }
    if n < 1000 {
        return Err(dem::DemError::field(
            "--particles",
            n,
            "at least 1000 beads for the widened hcp bed (default 100000)",
        )
        .into());
    }
    let s = (n as f64 / base as f64).sqrt();
    let widen = |v: &mut [f64; 3]| {
        v[0] *= s;
        v[2] *= s;
    };
    for w in &mut scene.walls {
        if let dem::scene::WallSpec::Box { lo, hi, .. } = w {
            widen(lo);
            widen(hi);
        }
    }
    for ins in &mut scene.insert {
        if let dem::insert::InsertSpec::Lattice { lo, hi, count, .. } = ins {
            widen(lo);
            widen(hi);
            *count = Some(n);
        }
    }
    scene.name = format!("dense_bed_{n}");
    scene.validate()?;
    Ok(scene)
}

/// The dense hcp bed of the LIGGGHTS throughput comparison, widened to `n` beads
/// ([`dense_bed_of`]): the lattice relaxed under gravity for the regression scene's duration,
/// then velocities and spins zeroed (what the regression harness writes as both engines'
/// start at 100,000 beads).
pub(crate) fn hcp_bed(n: usize) -> Result<dem::bench_state::BenchState> {
    relaxed_hcp(&dense_bed_of(n)?, n)
}

/// [`hcp_bed`] of the widened scene `scene` ([`dense_bed_of`] of `n` beads), for a caller
/// that needs the scene too.
pub(crate) fn relaxed_hcp(scene: &dem::Scene, n: usize) -> Result<dem::bench_state::BenchState> {
    let mut sim = scene.build()?;
    anyhow::ensure!(
        sim.particles.len() == n,
        "the widened hcp box holds {} beads, not the {n} asked for",
        sim.particles.len()
    );
    let relax = (scene.simulation.duration / sim.dt).round() as u64;
    sim.run_steps(relax)?;
    sim.particles.velocity.fill([0.0; 3]);
    sim.particles.omega.fill([0.0; 3]);
    let widened = match n {
        HCP_BEADS => String::new(),
        _ => format!(", widened to {n} beads (x and z scaled, the same layers within one)"),
    };
    Ok(dem::bench_state::BenchState {
        description: format!(
            "hcp lattice at contact spacing in a box (scenes/regression/dense_bed.toml{widened}), relaxed {relax} steps under gravity, velocities zeroed"
        ),
        sim,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Top of the lattice of `scene` (m): the highest bead centre plus a radius.
    fn lattice_top(scene: &dem::Scene) -> (usize, f64) {
        let sim = scene.build().unwrap();
        let p = &sim.particles;
        let top = (0..p.len())
            .map(|i| p.position[i][1] + p.radius[i])
            .fold(0.0, f64::max);
        (p.len(), top)
    }

    /// Widening keeps the layers: a bed of 4x the beads on a floor 2x as wide each way holds
    /// exactly the beads asked for and reaches the same height within one hcp layer
    /// (sqrt(2/3) d), the scene's step unchanged. The bound is one layer plus rounding: the
    /// first run of this test found the wide bed exactly one layer lower (the tolerance was one
    /// layer, exclusive of rounding, and the test failed by 2e-11 m): a wider floor has
    /// relatively fewer empty sites along its walls, so it holds more beads per layer.
    #[test]
    fn the_widened_bed_has_the_beads_asked_for_in_the_same_layers() {
        let base = dense_bed_scene().unwrap();
        let wide = dense_bed_of(4 * HCP_BEADS).unwrap();
        let (n0, top0) = lattice_top(&base);
        let (n1, top1) = lattice_top(&wide);
        assert_eq!((n0, n1), (HCP_BEADS, 4 * HCP_BEADS));
        let d = 1.231e-3;
        let layer = (2.0f64 / 3.0).sqrt() * d;
        assert!(
            (top1 - top0).abs() <= layer * (1.0 + 1e-6),
            "tops {top0} and {top1} m"
        );
        assert_eq!(wide.simulation.dt, base.simulation.dt);
        assert!(dense_bed_of(999).is_err());
    }
}
