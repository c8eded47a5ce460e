//! Pressure drop of a bed of grid cells of known voidage under a local drag law, in the two
//! network limits that bracket any flow the grid can carry: columns in parallel (every vertical
//! column of cells carries its own flow, no cross flow: the most constrained flow, highest dp)
//! and layers in series (pressure uniform over each row, its cells in parallel: free cross
//! flow, lowest dp). For a linear (Darcy) network these are the classical upper and lower
//! bounds of the resistance; the Ergun and Wen-Yu laws at the particle Reynolds numbers of the
//! validations (Re_p < 60) are mildly nonlinear (dp ~ U^1-1.3), which keeps them brackets.
//! Solved by nested bisection.

use super::Vtk;

/// Largest local superficial velocity the inversions look at (m/s): far above any in a bed.
const U_CAP: f64 = 100.0;

/// x in [0, hi] with f(x) = y for f increasing (bisection, 48 halvings: 4e-15 of the range,
/// far below the 1e-3 the check needs; the nested solves make this the test's cost).
pub fn invert(f: impl Fn(f64) -> f64, y: f64, hi: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, hi);
    for _ in 0..48 {
        let m = 0.5 * (lo + hi);
        if f(m) < y {
            lo = m;
        } else {
            hi = m;
        }
    }
    0.5 * (lo + hi)
}

/// A bed of grid cells of known voidage, with a local law for the pressure gradient.
pub struct Bed {
    /// Voidage of each cell, per column (x-z position), bottom to top.
    pub columns: Vec<Vec<f64>>,
    /// Cell height (m).
    pub dy: f64,
    /// Pressure gradient (Pa/m) of a cell of voidage eps at local superficial velocity u (m/s).
    pub gradient: Box<dyn Fn(f64, f64) -> f64>,
}

impl Bed {
    /// The cells of a written field, with the cell law `gradient`.
    pub fn new(v: &Vtk, gradient: impl Fn(f64, f64) -> f64 + 'static) -> Bed {
        let [nx, ny, nz] = v.counts;
        let columns = (0..nx * nz)
            .map(|c| {
                let (i, k) = (c % nx, c / nx);
                (0..ny).map(|j| v.eps_g[i + nx * (j + ny * k)]).collect()
            })
            .collect();
        Bed {
            columns,
            dy: v.dx,
            gradient: Box::new(gradient),
        }
    }

    /// Pressure drop (Pa) at mean superficial velocity `u`, layers in series.
    pub fn dp_layers(&self, u: f64) -> f64 {
        let ny = self.columns[0].len();
        (0..ny)
            .map(|j| {
                let row: Vec<f64> = self.columns.iter().map(|c| c[j]).collect();
                let mean_u = |g: f64| {
                    row.iter()
                        .map(|&e| invert(|x| (self.gradient)(e, x), g, U_CAP))
                        .sum::<f64>()
                        / row.len() as f64
                };
                let g_max = row
                    .iter()
                    .map(|&e| (self.gradient)(e, u))
                    .fold(0.0, f64::max);
                if g_max == 0.0 {
                    return 0.0;
                }
                invert(mean_u, u, g_max) * self.dy
            })
            .sum()
    }

    /// Pressure drop (Pa) at mean superficial velocity `u`, columns in parallel.
    pub fn dp_columns(&self, u: f64) -> f64 {
        let column_dp = |c: &[f64], x: f64| {
            c.iter()
                .map(|&e| (self.gradient)(e, x) * self.dy)
                .sum::<f64>()
        };
        let mean_u = |p: f64| {
            self.columns
                .iter()
                .map(|c| invert(|x| column_dp(c, x), p, U_CAP))
                .sum::<f64>()
                / self.columns.len() as f64
        };
        let p_max = self
            .columns
            .iter()
            .map(|c| column_dp(c, u))
            .fold(0.0, f64::max);
        invert(mean_u, u, p_max)
    }
}
