//! The minimum fluidization velocity from a velocity ramp (the paper's calibration runs): the
//! superficial velocity U (m/s) at which the bed pressure drop (Pa) first reaches a threshold,
//! the paper's 99 % of the bed's weight per area.
//!
//! Samples before `ramp_start` (s) are ignored. Between the last sample below the threshold and
//! the first at or above it, time and U are interpolated linearly in the pressure drop (the
//! ramp's U is linear in t, so this is the crossing of the sampled record).

/// Why no U_mf could be read from a ramp.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum RampError {
    /// The three columns differ in length.
    #[error("the ramp record has {t} times, {u} velocities and {dp} pressure drops: one of each per sample is needed")]
    LengthMismatch {
        /// Number of times.
        t: usize,
        /// Number of velocities.
        u: usize,
        /// Number of pressure drops.
        dp: usize,
    },
    /// A value is NaN or infinite.
    #[error("{column}[{index}] = {value} is not finite")]
    NotFinite {
        /// `t`, `u` or `dp`.
        column: &'static str,
        /// Its index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// No sample at or after the ramp's start.
    #[error("no sample at or after the ramp's start t = {0} s")]
    NoRamp(f64),
    /// The first sample of the ramp is already at the threshold: the ramp started above U_mf.
    #[error("the pressure drop {dp} Pa is already at the threshold {threshold} Pa at the ramp's first sample (t = {t} s, U = {u} m/s): start the ramp at a velocity below U_mf")]
    StartedFluidized {
        /// Time of that sample (s).
        t: f64,
        /// Its U (m/s).
        u: f64,
        /// Its pressure drop (Pa).
        dp: f64,
        /// The threshold (Pa).
        threshold: f64,
    },
    /// The threshold is never reached.
    #[error("the pressure drop never reaches the threshold {threshold} Pa (largest {max_dp} Pa, U up to {u_end} m/s): ramp to a higher velocity")]
    NeverReached {
        /// The threshold (Pa).
        threshold: f64,
        /// The largest pressure drop on the ramp (Pa).
        max_dp: f64,
        /// The last U of the record (m/s).
        u_end: f64,
    },
}

/// Where the ramp crossed the threshold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RampCrossing {
    /// The superficial velocity at the crossing, U_mf (m/s).
    pub u_mf: f64,
    /// Its time (s).
    pub t: f64,
}

/// U_mf of the record (`t` s, superficial velocity `u` m/s, pressure drop `dp` Pa per sample,
/// in time order): the first crossing of `threshold` (Pa) at or after `ramp_start` (s).
///
/// # Errors
/// [`RampError`] for unequal columns, non-finite values, no sample on the ramp, a ramp that
/// starts at or above the threshold, or one that never reaches it.
pub fn umf_from_ramp(
    t: &[f64],
    u: &[f64],
    dp: &[f64],
    ramp_start: f64,
    threshold: f64,
) -> Result<RampCrossing, RampError> {
    if t.len() != u.len() || t.len() != dp.len() {
        return Err(RampError::LengthMismatch {
            t: t.len(),
            u: u.len(),
            dp: dp.len(),
        });
    }
    for (column, values) in [("t", t), ("u", u), ("dp", dp)] {
        if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(RampError::NotFinite {
                column,
                index,
                value,
            });
        }
    }
    let first = t
        .iter()
        .position(|&x| x >= ramp_start)
        .ok_or(RampError::NoRamp(ramp_start))?;
    if dp[first] >= threshold {
        return Err(RampError::StartedFluidized {
            t: t[first],
            u: u[first],
            dp: dp[first],
            threshold,
        });
    }
    for k in first + 1..t.len() {
        if dp[k] >= threshold {
            let w = (threshold - dp[k - 1]) / (dp[k] - dp[k - 1]);
            return Ok(RampCrossing {
                u_mf: u[k - 1] + w * (u[k] - u[k - 1]),
                t: t[k - 1] + w * (t[k] - t[k - 1]),
            });
        }
    }
    Err(RampError::NeverReached {
        threshold,
        max_dp: dp[first..]
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max),
        u_end: u[u.len() - 1],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A packed bed whose dp rises linearly with U (Darcy) up to the weight W, then stays:
    /// dp = W U / U_mf below U_mf. The 99 % crossing is at U = 0.99 U_mf exactly (linear
    /// interpolation is exact on a linear record; 1e-12 is round-off).
    #[test]
    fn a_darcy_bed_crosses_99_percent_at_0_99_umf() {
        let (w, umf, rate, t0, u0) = (375.0, 0.6, 2.0, 0.15, 0.4);
        let t: Vec<f64> = (0..400).map(|k| k as f64 * 1e-3).collect();
        let u: Vec<f64> = t.iter().map(|&x| u0 + rate * (x - t0).max(0.0)).collect();
        let dp: Vec<f64> = u.iter().map(|&x| w * (x / umf).min(1.0)).collect();
        let c = umf_from_ramp(&t, &u, &dp, t0, 0.99 * w).unwrap();
        assert!(
            approx::abs_diff_eq!(c.u_mf, 0.99 * umf, epsilon = 1e-12),
            "{}",
            c.u_mf
        );
        assert!(
            approx::abs_diff_eq!(c.t, (t0 + (0.99 * umf - u0) / rate), epsilon = 1e-12),
            "{}",
            c.t
        );
    }

    #[test]
    fn bad_records_are_refused_naming_the_cause() {
        let t = [0.0, 1.0, 2.0];
        let u = [0.1, 0.2, 0.3];
        assert!(matches!(
            umf_from_ramp(&t, &u, &[1.0, 2.0], 0.0, 5.0),
            Err(RampError::LengthMismatch { dp: 2, .. })
        ));
        assert!(matches!(
            umf_from_ramp(&t, &u, &[1.0, f64::NAN, 2.0], 0.0, 5.0),
            Err(RampError::NotFinite {
                column: "dp",
                index: 1,
                ..
            })
        ));
        assert_eq!(
            umf_from_ramp(&t, &u, &[1.0, 2.0, 3.0], 5.0, 5.0),
            Err(RampError::NoRamp(5.0))
        );
        let e = umf_from_ramp(&t, &u, &[6.0, 7.0, 8.0], 0.0, 5.0).unwrap_err();
        assert!(e.to_string().contains("below U_mf"), "{e}");
        let e = umf_from_ramp(&t, &u, &[1.0, 2.0, 3.0], 0.0, 5.0).unwrap_err();
        assert!(
            e.to_string().contains("largest 3 Pa") && e.to_string().contains("0.3 m/s"),
            "{e}"
        );
    }
}
