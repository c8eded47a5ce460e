//! From a fluid side's monitors to the lab's kind of record: the bed pressure drop sampled at
//! a fixed rate, as a data-acquisition system samples a transducer.
//!
//! The fluid sides write the tap pressure and the outlet pressure once per fluid step (about
//! 1e-6 s apart at full scale, unevenly). The lab record is 100 Hz. Each output sample is the
//! monitor signal at t_k = t_0 + k / F_s, linearly interpolated between the two fluid steps
//! around it: a point sample, like the lab's DAQ, with no averaging over the interval (an
//! average would be a boxcar filter the lab record does not have).
//!
//! Freeboard: the lab's exit tap is `exit_tap_height` above the distributor (1.66 m), the
//! model's outlet at the top of its domain (0.657 m for the paper's grid). Between the two
//! there is only gas, whose hydrostatic weight the lab's DP includes and the model's does not:
//! DP_lab = p_tap - p_outlet + rho_g |g| (exit_tap_height - outlet_height) (with the pressure
//! including its hydrostatic part, as both fluid sides write it). For air over 1 m that is
//! ~12 Pa, a third of a percent of the bed's DP but half the lab's DP standard deviation, so
//! it is added, and stated in the output.

use super::PressureError;

/// The hydrostatic pressure of the gas column between the model's outlet and the lab's exit
/// tap (Pa): rho_g |g| (exit_tap_height - outlet_height). Negative when the tap is below the
/// outlet.
pub fn freeboard_correction(
    gas_density: f64,
    gravity: f64,
    exit_tap_height: f64,
    outlet_height: f64,
) -> f64 {
    gas_density * gravity * (exit_tap_height - outlet_height)
}

/// Samples the signal (`t`, `v`) at `fs` Hz from its first time to its last by linear
/// interpolation: pairs (t_k, v(t_k)), t_k = t[0] + k / fs.
///
/// # Errors
/// [`PressureError::Config`] for a rate that is not positive and finite;
/// [`PressureError::TooShort`] for fewer than two points or a span shorter than one sample
/// interval; [`PressureError::NotIncreasing`] names the first time that does not increase.
pub fn sample_at_rate(t: &[f64], v: &[f64], fs: f64) -> Result<Vec<(f64, f64)>, PressureError> {
    if !(fs > 0.0 && fs.is_finite()) {
        return Err(PressureError::Config {
            name: "fs",
            value: fs,
            allowed: "> 0 Hz",
        });
    }
    let n = t.len().min(v.len());
    if n < 2 {
        return Err(PressureError::TooShort {
            samples: n,
            needed: 2,
            what: "sampling a monitor signal",
        });
    }
    if let Some(i) = (1..n).find(|&i| t[i] <= t[i - 1] || t[i].is_nan()) {
        return Err(PressureError::NotIncreasing {
            index: i as u64 + 1,
            t: t[i],
            previous: t[i - 1],
        });
    }
    let count = ((t[n - 1] - t[0]) * fs * (1.0 + 1e-12)).floor() as usize + 1;
    if count < 2 {
        return Err(PressureError::TooShort {
            samples: count,
            needed: 2,
            what: "a record at the requested rate (the monitors span less than one interval)",
        });
    }
    let mut out = Vec::with_capacity(count);
    let mut j = 0;
    for k in 0..count {
        let tk = t[0] + k as f64 / fs;
        while j + 2 < n && t[j + 1] < tk {
            j += 1;
        }
        let w = ((tk - t[j]) / (t[j + 1] - t[j])).clamp(0.0, 1.0);
        out.push((tk, v[j] + w * (v[j + 1] - v[j])));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A straight line is reproduced exactly by linear interpolation from any uneven sampling.
    #[test]
    fn a_line_sampled_unevenly_is_exact_at_the_rate() {
        let t: Vec<f64> = (0..2000)
            .map(|i| 1e-3 * i as f64 + 3e-4 * ((i * 7) % 3) as f64)
            .collect();
        let v: Vec<f64> = t.iter().map(|t| 3500.0 + 40.0 * t).collect();
        let s = sample_at_rate(&t, &v, 100.0).unwrap();
        assert_eq!(s.len(), ((t[1999] - t[0]) * 100.0).floor() as usize + 1);
        for (tk, vk) in &s {
            // 1e-9 relative: round-off of the interpolation weights only
            assert!(
                approx::abs_diff_eq!(*vk, (3500.0 + 40.0 * tk), epsilon = 1e-9 * 3500.0),
                "{tk} {vk}"
            );
        }
        assert!((s[1].0 - s[0].0 - 0.01).abs() < 1e-15);
    }

    #[test]
    fn times_that_do_not_increase_are_refused_with_their_index() {
        let e = sample_at_rate(&[0.0, 0.1, 0.1, 0.2], &[1.0; 4], 100.0).unwrap_err();
        assert!(e.to_string().contains("sample 3 (t = 0.1 s)"), "{e}");
        assert!(sample_at_rate(&[0.0, 1.0], &[1.0, 2.0], 0.0).is_err());
        assert!(sample_at_rate(&[0.0, 0.001], &[1.0, 2.0], 100.0).is_err());
    }

    /// 1.2 kg/m^3 air over the lab's 1.66 m tap and the model's 0.65664 m outlet:
    /// 1.2 * 9.81 * 1.00336 = 11.8116 Pa.
    #[test]
    fn freeboard_of_the_paper_is_about_twelve_pascal() {
        let c = freeboard_correction(1.2, 9.81, 1.66, 0.65664);
        assert!(approx::abs_diff_eq!(c, 11.811_554, epsilon = 1e-5), "{c}");
    }
}
