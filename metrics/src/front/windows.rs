//! The interrogation-window geometry of the front-face analysis.
//!
//! The region of interest is the full bed width W and, from the distributor y = 0, the same
//! height: `n` non-overlapping ("coarse") windows of edge h = W / n along each side (the paper's
//! 40 x 40, h = 7.145 mm = 5.8 d_p, its PIV window being 5.6 d_p). The statistics use the
//! 2n - 1 = 79 windows per side of the same edge h with 50 % overlap, as the PIV's 81 windows
//! of 16 px at 8 px spacing: overlapping window k (0-based) spans [k h/2, k h/2 + h] and has its
//! centre at (k + 1) h / 2. The even ones are the coarse windows; an odd one straddles two coarse
//! windows (four in 2-D, a quarter of each).
//!
//! Particles are sorted onto the 2n x 2n half-windows ("cells") of edge h/2: every overlapping
//! window is exactly 2 x 2 cells, so pooling the cells' particles gives exactly the particles
//! inside the window, and the coarse windows are the same pools at even indices.

/// The windows over the region of interest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindowGrid {
    /// Bed width W, m (the region spans x in 0..W and y in 0..W).
    pub width: f64,
    /// Non-overlapping windows per side (40 in the study).
    pub coarse: usize,
}

impl WindowGrid {
    /// Edge of every window (coarse and overlapping), m: W / n.
    pub fn edge(&self) -> f64 {
        self.width / self.coarse as f64
    }

    /// Height of the region of interest, m: n windows of edge W / n, i.e. W.
    pub fn height(&self) -> f64 {
        self.width
    }

    /// Half-window cells per side (2n).
    pub fn cells(&self) -> usize {
        2 * self.coarse
    }

    /// Overlapping windows per side (2n - 1).
    pub fn overlapping(&self) -> usize {
        2 * self.coarse - 1
    }

    /// Centre of overlapping window `k` along either axis, m: (k + 1) h / 2.
    pub fn centre(&self, k: usize) -> f64 {
        (k + 1) as f64 * 0.5 * self.edge()
    }

    /// Centres of the overlapping windows along either axis, m.
    pub fn centres(&self) -> Vec<f64> {
        (0..self.overlapping()).map(|k| self.centre(k)).collect()
    }

    /// The half-window cell holding coordinate `s` (m) along either axis, `None` outside
    /// 0..=extent (a particle exactly on the far edge goes to the last cell).
    pub fn cell(&self, s: f64) -> Option<usize> {
        let n = self.cells();
        let extent = self.height();
        if !(0.0..=extent).contains(&s) {
            return None;
        }
        let k = (s / (0.5 * self.edge())) as usize;
        Some(k.min(n - 1))
    }
}
