//! The fluidized bed's reference pressure drop: the beads' buoyant weight per bed area.
//!
//! A bed held up by the gas alone carries its weight less the gas it displaces, so the pressure
//! drop across it is dp = sum_i m_i (1 - rho_g / rho_p,i) |g| / A (Kunii & Levenspiel,
//! Fluidization Engineering, 2nd ed., eq. 3.17 for one bead kind), with A the bed's
//! cross-section where the gas enters.

/// Buoyant weight per area, Pa, of beads given as (mass in kg, density in kg/m^3), in a gas of
/// density `gas_density` (kg/m^3), under gravity of magnitude `gravity` (m/s^2), over a bed
/// cross-section `area` (m^2).
///
/// # Panics
/// If `area` is not positive and finite: a bed without a cross-section has no reference.
pub fn buoyant_weight_per_area(
    beads: impl IntoIterator<Item = (f64, f64)>,
    gas_density: f64,
    gravity: f64,
    area: f64,
) -> f64 {
    assert!(
        area > 0.0 && area.is_finite(),
        "bed area must be positive, got {area} m^2"
    );
    let buoyant_mass: f64 = beads
        .into_iter()
        .map(|(mass, density)| mass * (1.0 - gas_density / density))
        .sum();
    buoyant_mass * gravity / area
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One kind of bead: N m (1 - rho_g/rho_p) g / A written out by hand for the jet bed's
    /// beads (d = 1.231 mm, rho_p = 2615 kg/m^3) in air; agreement to round-off (1e-12
    /// relative: a sum of 1000 equal terms).
    #[test]
    fn equals_the_closed_form_for_one_kind_of_bead() {
        let (d, rho_p, rho_g, g, area) = (1.231e-3, 2615.0, 1.2, 9.81, 2.0e-4);
        let m = rho_p * std::f64::consts::PI / 6.0 * d * d * d;
        let n = 1000;
        let got = buoyant_weight_per_area(std::iter::repeat_n((m, rho_p), n), rho_g, g, area);
        let want = n as f64 * m * (1.0 - rho_g / rho_p) * g / area;
        assert!(((got - want) / want).abs() < 1e-12, "{got} vs {want}");
    }

    /// Beads as dense as the gas weigh nothing in it.
    #[test]
    fn neutrally_buoyant_beads_weigh_nothing() {
        assert_eq!(
            buoyant_weight_per_area([(1e-6, 1.2); 10], 1.2, 9.81, 1e-3),
            0.0
        );
    }
}
