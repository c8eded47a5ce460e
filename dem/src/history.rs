//! Storage of the particle-particle tangential histories (one displacement per half-list entry,
//! m): in double precision for the LIGGGHTS law, whose regression rows compare with LIGGGHTS to
//! round-off, and in single precision for the default law, which halves the largest array of
//! a dense bed (12 instead of 24 bytes per entry). The double-precision kernels widen a
//! history when they read it and round it to nearest when they store it; the opt-in
//! single-precision kernel ([`crate::forces::PairKernel::LanesF32`]) uses it as it is.
//!
//! What single precision changes: each stored displacement is off by at most half a unit in
//! the last place, 2^-24 = 6e-8 of its size, so the spring force k_t s is too (far below the
//! other errors of the law, e.g. the first-order dashpot). An increment smaller than that
//! half unit is lost; for a sticking contact of |s| = 1e-6 m at dt = 1e-7 s this needs a
//! sliding speed below 6e-7 m/s, a creep that moves the contact by less than a micrometre a
//! second.

use crate::vec3::Vec3;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// One stored tangential displacement, m: what the force kernels read and write.
pub trait HistoryWord: Copy + Send + Sync + 'static {
    /// No displacement.
    const ZERO: Self;
    /// The displacement in double precision, m.
    fn load(self) -> Vec3;
    /// The stored form of `s` (m), rounded to nearest.
    fn store(s: Vec3) -> Self;
    /// The displacement rounded to single precision, m (the single-precision kernel's input).
    #[inline(always)]
    fn load_single(self) -> [f32; 3] {
        self.load().map(|x| x as f32)
    }
    /// The stored form of the single-precision `s` (m).
    #[inline(always)]
    fn store_single(s: [f32; 3]) -> Self {
        Self::store(s.map(f64::from))
    }
}

impl HistoryWord for [f64; 3] {
    const ZERO: Self = [0.0; 3];
    #[inline(always)]
    fn load(self) -> Vec3 {
        self
    }
    #[inline(always)]
    fn store(s: Vec3) -> Self {
        s
    }
}

impl HistoryWord for [f32; 3] {
    const ZERO: Self = [0.0; 3];
    #[inline(always)]
    fn load(self) -> Vec3 {
        self.map(f64::from)
    }
    #[inline(always)]
    fn store(s: Vec3) -> Self {
        s.map(|x| x as f32)
    }
    #[inline(always)]
    fn load_single(self) -> [f32; 3] {
        self
    }
    #[inline(always)]
    fn store_single(s: [f32; 3]) -> Self {
        s
    }
}

/// Precision of the stored particle-particle histories.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum HistoryPrecision {
    /// 24 bytes per entry (the LIGGGHTS law).
    #[default]
    Double,
    /// 12 bytes per entry (the default law).
    Single,
}

/// The histories of a half list, one per entry, in either precision (empty: the pairs are
/// frictionless). Serialised as double-precision displacements whatever the precision, so a
/// checkpoint's layout does not depend on it (a single value widens and narrows back to
/// itself: resume stays bitwise).
#[derive(Clone, Debug, PartialEq)]
pub enum PairHistory {
    /// Double-precision displacements, m.
    Double(Vec<[f64; 3]>),
    /// Single-precision displacements, m.
    Single(Vec<[f32; 3]>),
}

impl Default for PairHistory {
    fn default() -> Self {
        PairHistory::Double(Vec::new())
    }
}

impl PairHistory {
    /// `n` zero displacements in `precision`.
    pub fn zeros(precision: HistoryPrecision, n: usize) -> Self {
        match precision {
            HistoryPrecision::Double => PairHistory::Double(vec![[0.0; 3]; n]),
            HistoryPrecision::Single => PairHistory::Single(vec![[0.0; 3]; n]),
        }
    }

    /// The precision the histories are stored in.
    pub fn precision(&self) -> HistoryPrecision {
        match self {
            PairHistory::Double(_) => HistoryPrecision::Double,
            PairHistory::Single(_) => HistoryPrecision::Single,
        }
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        match self {
            PairHistory::Double(v) => v.len(),
            PairHistory::Single(v) => v.len(),
        }
    }

    /// True when there are none (frictionless pairs).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Entry `e` in double precision, m.
    pub fn get(&self, e: usize) -> Vec3 {
        match self {
            PairHistory::Double(v) => v[e].load(),
            PairHistory::Single(v) => v[e].load(),
        }
    }

    /// Stores `s` (m) at entry `e`, rounded to the list's precision.
    pub fn set(&mut self, e: usize, s: Vec3) {
        match self {
            PairHistory::Double(v) => v[e] = HistoryWord::store(s),
            PairHistory::Single(v) => v[e] = HistoryWord::store(s),
        }
    }

    /// Removes every entry (keeps the precision).
    pub fn clear(&mut self) {
        match self {
            PairHistory::Double(v) => v.clear(),
            PairHistory::Single(v) => v.clear(),
        }
    }

    /// The same displacements stored in `precision` (rounded to nearest when narrowed).
    pub fn into_precision(self, precision: HistoryPrecision) -> Self {
        match (self, precision) {
            (PairHistory::Double(v), HistoryPrecision::Single) => {
                PairHistory::Single(v.into_iter().map(HistoryWord::store).collect())
            }
            (PairHistory::Single(v), HistoryPrecision::Double) => {
                PairHistory::Double(v.into_iter().map(HistoryWord::load).collect())
            }
            (same, _) => same,
        }
    }

    /// All entries in double precision, m (a copy).
    pub fn to_vec(&self) -> Vec<Vec3> {
        (0..self.len()).map(|e| self.get(e)).collect()
    }

    /// Bytes of one stored entry: 24 in double precision, 12 in single, 0 without entries
    /// (frictionless pairs keep no history).
    pub fn entry_bytes(&self) -> usize {
        match self {
            _ if self.is_empty() => 0,
            PairHistory::Double(_) => 24,
            PairHistory::Single(_) => 12,
        }
    }

    /// Releases the spare capacity.
    pub fn shrink_to_fit(&mut self) {
        match self {
            PairHistory::Double(v) => v.shrink_to_fit(),
            PairHistory::Single(v) => v.shrink_to_fit(),
        }
    }

    /// Bytes held (capacity).
    pub fn heap_bytes(&self) -> usize {
        match self {
            PairHistory::Double(v) => v.capacity() * 24,
            PairHistory::Single(v) => v.capacity() * 12,
        }
    }
}

impl Serialize for PairHistory {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            PairHistory::Double(v) => v.serialize(s),
            PairHistory::Single(v) => serialize_widened(v, s),
        }
    }
}

/// Serialises single-precision 3-vectors `v` as the double-precision sequence they widen to
/// (what a checkpoint holds whatever the precision kept in memory).
pub(crate) fn serialize_widened<S: Serializer>(
    v: &[[f32; 3]],
    s: S,
) -> std::result::Result<S::Ok, S::Error> {
    use serde::ser::SerializeSeq;
    let mut seq = s.serialize_seq(Some(v.len()))?;
    for h in v {
        seq.serialize_element(&h.load())?;
    }
    seq.end()
}

impl<'de> Deserialize<'de> for PairHistory {
    /// Read as double precision; the run narrows it to its law's precision
    /// ([`crate::neighbour::NeighbourList::set_history_precision`]).
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        Ok(PairHistory::Double(Vec::deserialize(d)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_values_survive_widening_and_narrowing() {
        let h = PairHistory::Double(vec![[1.0e-6, -3.3e-7, 2.0 / 3.0 * 1e-6]]);
        let single = h.into_precision(HistoryPrecision::Single);
        let s0 = single.get(0);
        // a stored single value widens to f64 and narrows back to the same bits
        let again = PairHistory::Double(single.to_vec()).into_precision(HistoryPrecision::Single);
        assert_eq!(again, single);
        // rounding to nearest: within half a unit in the last place of f32 (2^-24 relative)
        for (a, b) in s0.iter().zip([1.0e-6, -3.3e-7, 2.0 / 3.0 * 1e-6]) {
            assert!((a - b).abs() <= b.abs() * 2f64.powi(-24));
        }
    }
}
