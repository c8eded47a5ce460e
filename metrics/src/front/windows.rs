//! The interrogation-window geometry of the front-face analysis.
//!
//! The region of interest is the full bed width W and, from the distributor y = 0, `m` windows
//! up: `n` non-overlapping ("coarse") windows of edge h = W / n across and m of the same edge
//! upward (the paper's 40 x 40, h = 7.145 mm = 5.8 d_p, its PIV window being 5.6 d_p; a bed
//! narrower than the paper's needs m > n for its region to reach the jets' y = 8 cm). The statistics use the
//! 2n - 1 = 79 windows across (2m - 1 up) of the same edge h with 50 % overlap, as the PIV's 81 windows
//! of 16 px at 8 px spacing: overlapping window k (0-based) spans [k h/2, k h/2 + h] and has its
//! centre at (k + 1) h / 2. The even ones are the coarse windows; an odd one straddles two coarse
//! windows (four in 2-D, a quarter of each).
//!
//! Particles are sorted onto the 2n x 2m half-windows ("cells") of edge h/2: every overlapping
//! window is exactly 2 x 2 cells, so pooling the cells' particles gives exactly the particles
//! inside the window, and the coarse windows are the same pools at even indices.

/// The windows over the region of interest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindowGrid {
    /// Bed width W, m (the region spans x in 0..W and y in 0..m W / n).
    pub width: f64,
    /// Non-overlapping windows across the bed (40 in the study).
    pub coarse: usize,
    /// Non-overlapping windows upward (40 in the study).
    pub rows: usize,
}

impl WindowGrid {
    /// Edge of every window (coarse and overlapping), m: W / n.
    pub fn edge(&self) -> f64 {
        self.width / self.coarse as f64
    }

    /// Height of the region of interest, m: m windows of edge W / n.
    pub fn height(&self) -> f64 {
        self.rows as f64 * self.edge()
    }

    /// Half-window cells across (2n).
    pub fn cells_x(&self) -> usize {
        2 * self.coarse
    }

    /// Half-window cells upward (2m).
    pub fn cells_y(&self) -> usize {
        2 * self.rows
    }

    /// Overlapping windows across (2n - 1).
    pub fn overlapping_x(&self) -> usize {
        self.cells_x() - 1
    }

    /// Overlapping windows upward (2m - 1).
    pub fn overlapping_y(&self) -> usize {
        self.cells_y() - 1
    }

    /// Centre of overlapping window `k` along either axis, m: (k + 1) h / 2.
    pub fn centre(&self, k: usize) -> f64 {
        (k + 1) as f64 * 0.5 * self.edge()
    }

    /// Centres of the overlapping windows across, m.
    pub fn centres_x(&self) -> Vec<f64> {
        (0..self.overlapping_x()).map(|k| self.centre(k)).collect()
    }

    /// Centres of the overlapping windows upward, m.
    pub fn centres_y(&self) -> Vec<f64> {
        (0..self.overlapping_y()).map(|k| self.centre(k)).collect()
    }

    /// The half-window cell across holding x = `s` (m), `None` outside 0..=W (a particle
    /// exactly on the far edge goes to the last cell).
    pub fn cell_x(&self, s: f64) -> Option<usize> {
        self.cell_in(s, self.width, self.cells_x())
    }

    /// The half-window cell upward holding y = `s` (m), `None` outside 0..=height.
    pub fn cell_y(&self, s: f64) -> Option<usize> {
        self.cell_in(s, self.height(), self.cells_y())
    }

    fn cell_in(&self, s: f64, extent: f64, n: usize) -> Option<usize> {
        if !(0.0..=extent).contains(&s) {
            return None;
        }
        let k = (s / (0.5 * self.edge())) as usize;
        Some(k.min(n - 1))
    }
}
