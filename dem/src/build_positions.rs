//! The particles' positions at the last neighbour build, kept for the skin test (a list is
//! rebuilt once some particle has moved more than half the skin since it was built): in double
//! precision for the LIGGGHTS law, which must rebuild on the very step LIGGGHTS does, and in
//! single precision for the default law (12 instead of 24 bytes per particle).
//!
//! A single-precision position is off by at most half a unit in the last place per component,
//! so by at most `|x| 2^-24` in all (`|x|` the distance from the origin). The test stays on the
//! safe side by taking that bound, doubled and for the farthest particle of the build, off the
//! half skin: [`BuildPositions::rounding`]. For a bed within 1 m of the origin that is 1.2e-7
//! m, against a half skin of tens of micrometres.

use crate::history::{serialize_widened, HistoryPrecision, HistoryWord};
use crate::vec3::{norm2, sub, Vec3};
use rayon::prelude::*;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// Positions at the last build, m, in the precision of the run's law.
#[derive(Clone, Debug, PartialEq)]
pub enum BuildPositions {
    /// Double-precision positions, m.
    Double(Vec<[f64; 3]>),
    /// Single-precision positions, m, and the bound on their rounding, m.
    Single {
        /// The positions, rounded to nearest.
        at: Vec<[f32; 3]>,
        /// Largest distance of a stored position from the exact one (a bound), m.
        rounding: f64,
    },
}

impl Default for BuildPositions {
    fn default() -> Self {
        BuildPositions::Double(Vec::new())
    }
}

/// Twice the largest relative rounding of a single-precision value (2 x 2^-24).
const SINGLE_ROUNDING: f64 = 2.0 / (1u64 << 24) as f64;

/// The rounding bound of single-precision positions `at`, m (see the module doc).
fn rounding_of(at: &[[f32; 3]]) -> f64 {
    let r2 = at
        .par_iter()
        .map(|x| norm2(x.load()))
        .reduce(|| 0.0, f64::max);
    r2.sqrt() * SINGLE_ROUNDING
}

impl BuildPositions {
    /// Replaces the stored positions with `positions` (m) in `precision`, reusing the storage.
    pub fn record(&mut self, positions: &[Vec3], precision: HistoryPrecision) {
        match (precision, &mut *self) {
            (HistoryPrecision::Double, BuildPositions::Double(v)) => {
                v.clear();
                v.extend_from_slice(positions);
                v.shrink_to_fit();
            }
            (HistoryPrecision::Single, BuildPositions::Single { at, rounding }) => {
                at.clear();
                at.par_extend(
                    positions
                        .par_iter()
                        .map(|&x| <[f32; 3] as HistoryWord>::store(x)),
                );
                at.shrink_to_fit();
                *rounding = rounding_of(at);
            }
            _ => {
                *self = match precision {
                    HistoryPrecision::Double => BuildPositions::Double(Vec::new()),
                    HistoryPrecision::Single => BuildPositions::Single {
                        at: Vec::new(),
                        rounding: 0.0,
                    },
                };
                self.record(positions, precision);
            }
        }
    }

    /// The precision the positions are stored in.
    pub fn precision(&self) -> HistoryPrecision {
        match self {
            BuildPositions::Double(_) => HistoryPrecision::Double,
            BuildPositions::Single { .. } => HistoryPrecision::Single,
        }
    }

    /// Number of positions stored.
    pub fn len(&self) -> usize {
        match self {
            BuildPositions::Double(v) => v.len(),
            BuildPositions::Single { at, .. } => at.len(),
        }
    }

    /// True when none is stored (no build yet).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Squared distance of `x` (m) from particle `i`'s stored position, m^2; infinite for a
    /// particle the build did not see.
    #[inline]
    pub fn displacement2(&self, i: usize, x: Vec3) -> f64 {
        let x0 = match self {
            BuildPositions::Double(v) => v.get(i).map(|w| w.load()),
            BuildPositions::Single { at, .. } => at.get(i).map(|w| w.load()),
        };
        x0.map_or(f64::INFINITY, |x0| norm2(sub(x, x0)))
    }

    /// Bound on the distance of a stored position from the exact one, m (0 in double
    /// precision).
    pub fn rounding(&self) -> f64 {
        match self {
            BuildPositions::Double(_) => 0.0,
            BuildPositions::Single { rounding, .. } => *rounding,
        }
    }

    /// The same positions stored in `precision` (rounded to nearest when narrowed).
    pub fn into_precision(self, precision: HistoryPrecision) -> Self {
        match (self, precision) {
            (BuildPositions::Double(v), HistoryPrecision::Single) => {
                let at: Vec<[f32; 3]> = v.into_iter().map(HistoryWord::store).collect();
                let rounding = rounding_of(&at);
                BuildPositions::Single { at, rounding }
            }
            (BuildPositions::Single { at, .. }, HistoryPrecision::Double) => {
                BuildPositions::Double(at.into_iter().map(HistoryWord::load).collect())
            }
            (same, _) => same,
        }
    }

    /// Releases the spare capacity.
    pub fn shrink_to_fit(&mut self) {
        match self {
            BuildPositions::Double(v) => v.shrink_to_fit(),
            BuildPositions::Single { at, .. } => at.shrink_to_fit(),
        }
    }

    /// Bytes of one stored position: 24 in double precision, 12 in single.
    pub fn word_bytes(&self) -> usize {
        match self {
            BuildPositions::Double(_) => 24,
            BuildPositions::Single { .. } => 12,
        }
    }

    /// Bytes held (capacity).
    pub fn heap_bytes(&self) -> usize {
        match self {
            BuildPositions::Double(v) => v.capacity() * 24,
            BuildPositions::Single { at, .. } => at.capacity() * 12,
        }
    }
}

impl Serialize for BuildPositions {
    /// Written as double-precision positions whatever the precision (a single value widens
    /// and narrows back to itself, and the rounding bound is made again from the same values:
    /// resume stays bitwise).
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            BuildPositions::Double(v) => v.serialize(s),
            BuildPositions::Single { at, .. } => serialize_widened(at, s),
        }
    }
}

impl<'de> Deserialize<'de> for BuildPositions {
    /// Read as double precision; the run narrows it to its law's precision
    /// ([`crate::neighbour::NeighbourList::set_history_precision`]).
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        Ok(BuildPositions::Double(Vec::deserialize(d)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Positions spread over a 1 m box, moved by known amounts.
    fn positions() -> Vec<Vec3> {
        (0..1000)
            .map(|k| {
                let t = k as f64 * 0.001;
                [t, 0.5 + 0.3 * (7.0 * t).sin(), 1.0 - t * t]
            })
            .collect()
    }

    #[test]
    fn single_displacement_is_within_its_rounding_bound() {
        let x = positions();
        let mut b = BuildPositions::default();
        b.record(&x, HistoryPrecision::Single);
        let r = b.rounding();
        // |x| <= sqrt(3) m: the bound is at most 2 x 2^-24 x sqrt(3)
        assert!(r > 0.0 && r <= 2.0 * 3f64.sqrt() / (1u64 << 24) as f64 * 1.0001);
        for (i, &xi) in x.iter().enumerate() {
            let moved = [xi[0] + 3e-5, xi[1] - 2e-5, xi[2]];
            let exact = norm2(sub(moved, xi)).sqrt();
            let seen = b.displacement2(i, moved).sqrt();
            assert!(
                (seen - exact).abs() <= r,
                "{i}: {seen} vs {exact}, bound {r}"
            );
        }
        assert_eq!(b.displacement2(x.len(), x[0]), f64::INFINITY);
    }

    #[test]
    fn double_is_exact_and_a_widened_single_narrows_back_to_itself() {
        let x = positions();
        let mut d = BuildPositions::default();
        d.record(&x, HistoryPrecision::Double);
        assert_eq!(d.rounding(), 0.0);
        assert_eq!(d.displacement2(5, x[5]), 0.0);
        let mut s = BuildPositions::default();
        s.record(&x, HistoryPrecision::Single);
        let back = s
            .clone()
            .into_precision(HistoryPrecision::Double)
            .into_precision(HistoryPrecision::Single);
        assert_eq!(back, s);
        assert_eq!(s.heap_bytes(), 12 * x.len());
    }
}
