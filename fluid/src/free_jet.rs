//! A jet into still gas (docs/jets.md): the paper's jet (a square window of edge `W`, 197 m/s,
//! air) issuing through a no-slip wall into a box of gas at rest, with pressure outlets
//! (p = 0 Pa, zero-gradient velocity, entrainment allowed in) on the four lateral sides and
//! the far end, resolved by `n` x `n` cells across the window. The time-mean axial velocity
//! over `[t_start, t_end]` gives the centreline decay and the half-width, compared with the
//! turbulent round free jet of the literature ([`Reference`]) at the equivalent diameter
//! `D = sqrt(4 W^2 / pi)`.
//!
//! Gravity is off (constant density: it would only add a hydrostatic head, which the lateral
//! outlets at p = 0 would turn into a flow).

use crate::error::{out_of_range, Result};
use crate::geometry::{Geometry, LevelSet};
use crate::solver::{Advection, Boundaries, FaceBc, FluidParams, GasOnly, InflowPatch};
use crate::Solver;
use std::time::Instant;

/// Settings of one free-jet run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JetOptions {
    /// Cells across the window edge (even, >= 2).
    pub cells_across: usize,
    /// Window edge W (m); the paper's jet is 2 cells of 1.71 mm.
    pub window_edge: f64,
    /// Jet (window) velocity (m/s).
    pub velocity: f64,
    /// Domain length downstream of the window, in equivalent diameters.
    pub length_d: f64,
    /// Distance from the jet axis to each lateral side, in equivalent diameters.
    pub half_width_d: f64,
    /// Start of the time average (s).
    pub t_start: f64,
    /// End of the run and of the average (s).
    pub t_end: f64,
    /// Courant number `sum_a |u_a| dt / dx` of the TVD scheme (<= 0.5, its positivity limit).
    pub courant_number: f64,
    /// Gas density (kg/m^3).
    pub density: f64,
    /// Gas dynamic viscosity (Pa s).
    pub viscosity: f64,
}

impl Default for JetOptions {
    /// The paper's jet at 2 x 2 cells: W = 3.42 mm, 197 m/s, air (1.2 kg/m^3, 1.8e-5 Pa s, as
    /// the scenes' `[fluid]`), 20 D long, 5 D to each side, mean over 4-12 ms, Courant 0.5.
    fn default() -> Self {
        Self {
            cells_across: 2,
            window_edge: 3.42e-3,
            velocity: 197.0,
            length_d: 20.0,
            half_width_d: 5.0,
            t_start: 4e-3,
            t_end: 12e-3,
            courant_number: 0.5,
            density: 1.2,
            viscosity: 1.8e-5,
        }
    }
}

impl JetOptions {
    /// Equivalent diameter `sqrt(4 W^2 / pi)` (m).
    pub fn diameter(&self) -> f64 {
        (4.0 * self.window_edge.powi(2) / std::f64::consts::PI).sqrt()
    }

    /// Cell edge `W / n` (m).
    pub fn dx(&self) -> f64 {
        self.window_edge / self.cells_across as f64
    }

    /// Jet Reynolds number `rho U_j D / mu`.
    pub fn reynolds(&self) -> f64 {
        self.density * self.velocity * self.diameter() / self.viscosity
    }

    /// Grid counts: x from the window plane over `length_d` D, y and z over `2 half_width_d`
    /// D, each rounded up to a multiple of 4 (multigrid; the window stays centred on a node).
    pub fn counts(&self) -> [usize; 3] {
        let up4 = |l: f64| 4 * ((l / self.dx() / 4.0).ceil().max(1.0) as usize);
        let d = self.diameter();
        let nl = up4(2.0 * self.half_width_d * d);
        [up4(self.length_d * d), nl, nl]
    }

    fn check(&self) -> Result<()> {
        let n = self.cells_across;
        if n < 2 || !n.is_multiple_of(2) {
            return Err(out_of_range("cells_across", n as f64, "even and >= 2"));
        }
        let pos = |f: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(out_of_range(f, v, "finite and > 0"))
            }
        };
        pos("window_edge (m)", self.window_edge)?;
        pos("velocity (m/s)", self.velocity)?;
        pos("density (kg/m^3)", self.density)?;
        pos("viscosity (Pa s)", self.viscosity)?;
        if !(self.length_d.is_finite() && self.length_d >= 4.0) {
            return Err(out_of_range("length_d (D)", self.length_d, ">= 4"));
        }
        if !(self.half_width_d.is_finite() && self.half_width_d >= 1.0) {
            return Err(out_of_range("half_width_d (D)", self.half_width_d, ">= 1"));
        }
        if !(self.t_start >= 0.0 && self.t_end > self.t_start) {
            return Err(out_of_range(
                "t_end (s)",
                self.t_end,
                format!("> t_start = {} s >= 0", self.t_start),
            ));
        }
        if !(self.courant_number > 0.0 && self.courant_number <= 0.5) {
            return Err(out_of_range(
                "courant_number",
                self.courant_number,
                "(0, 0.5] (TVD positivity limit)",
            ));
        }
        Ok(())
    }

    /// The solver at rest: window on the x-low side, the rest of that side a no-slip wall,
    /// pressure outlets on the other five sides, TVD (van Leer) advection.
    ///
    /// # Errors
    /// [`crate::FluidError::OutOfRange`] naming the bad setting.
    pub fn build(&self) -> Result<Solver> {
        self.check()?;
        let counts = self.counts();
        let dx = self.dx();
        let h = 0.5 * counts[1] as f64 * dx;
        let geom = Geometry::new(&LevelSet::All, [0.0, -h, -h], dx, counts)?;
        let w = 0.5 * self.window_edge;
        let advection = Advection::default();
        let params = FluidParams {
            density: self.density,
            viscosity: self.viscosity,
            gravity: [0.0; 3],
            cfl: self.courant_number * advection.courant_factor(),
            dt_max: 1e-3,
            pressure_tolerance: crate::case::DEFAULT_PRESSURE_TOLERANCE,
        };
        let out = FaceBc::Outlet;
        let mut s = Solver::new(
            geom,
            Boundaries {
                sides: [[FaceBc::Wall, out], [out, out], [out, out]],
                patches: vec![InflowPatch {
                    axis: 0,
                    side: 0,
                    lo: [-w, -w],
                    hi: [w, w],
                    velocity: self.velocity,
                }],
                wall_inflows: vec![],
            },
            params,
        )?;
        s.advection = advection;
        Ok(s)
    }
}

/// The time-mean jet of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct JetResult {
    /// The settings.
    pub options: JetOptions,
    /// Grid counts.
    pub counts: [usize; 3],
    /// Steps taken.
    pub steps: u64,
    /// Wall time of the run (s).
    pub wall_s: f64,
    /// Axial positions of the cell centres from the window plane, over D.
    pub x_over_d: Vec<f64>,
    /// Mean centreline axial velocity over U_j, over the whole averaging window.
    pub uc: Vec<f64>,
    /// The same over the first half of the window.
    pub uc_first: Vec<f64>,
    /// The same over the second half of the window.
    pub uc_second: Vec<f64>,
    /// Half-width (radius where the mean axial velocity is half the centreline's), over D;
    /// mean of the four directions +-y, +-z in the planes through the axis; NaN where the
    /// profile does not fall to half inside the domain.
    pub half_width: Vec<f64>,
    /// Time-mean advective axial momentum flux (rho u_x^2 over the plane of cell centres at
    /// each x) over the window's rho U_j^2 W^2 (dimensionless).
    pub momentum_ratio: Vec<f64>,
    /// The plane's pressure force (the integral of p, gauge to the outlets' 0 Pa) over the
    /// same (dimensionless): negative where entrainment draws the pressure down; the sum of
    /// the two is the axial momentum flux, which only the wall's suction and the box's sides
    /// change.
    pub pressure_ratio: Vec<f64>,
}

/// Runs the jet to `t_end`, averaging u_x over `[t_start, t_end]`; progress on stderr.
///
/// # Errors
/// Settings or solver errors.
pub fn run_jet(o: &JetOptions) -> Result<JetResult> {
    let mut s = o.build()?;
    let n = s.geom.n_cells();
    let gas = GasOnly::new(n);
    let pf = gas.fields();
    let t_mid = 0.5 * (o.t_start + o.t_end);
    let mut sums = [vec![0.0; n], vec![0.0; n]];
    // time integrals of rho u_x^2 and of p per cell (Pa s): the axial momentum flux's parts
    let mut flux_sum = vec![0.0; n];
    let mut p_sum = vec![0.0; n];
    let mut spans = [0.0; 2];
    let t0 = Instant::now();
    while s.state.t < o.t_end * (1.0 - 1e-12) {
        let dt = s.stable_dt().min(o.t_end - s.state.t).max(1e-15);
        s.step(dt, &pf)?;
        let t = s.state.t;
        if t > o.t_start {
            // the step's end state stands for the interval it closes (within the window)
            let h = usize::from(t > t_mid);
            let w = dt.min(t - o.t_start);
            spans[h] += w;
            for (a, u) in sums[h].iter_mut().zip(&s.state.u[0]) {
                *a += w * u;
            }
            let rho = o.density;
            for (a, u) in flux_sum.iter_mut().zip(&s.state.u[0]) {
                *a += w * rho * u * u;
            }
            for (a, p) in p_sum.iter_mut().zip(&s.state.p) {
                *a += w * p;
            }
        }
        if s.state.step % 500 == 0 {
            eprintln!(
                "free jet {0}x{0}: step {1}, t = {2:.3e} s, dt = {3:.2e} s, wall {4:.0} s",
                o.cells_across,
                s.state.step,
                t,
                dt,
                t0.elapsed().as_secs_f64()
            );
        }
    }
    let wall_s = t0.elapsed().as_secs_f64();
    let mean = |h: &[usize]| -> Vec<f64> {
        let span: f64 = h.iter().map(|&i| spans[i]).sum();
        (0..n)
            .map(|c| h.iter().map(|&i| sums[i][c]).sum::<f64>() / span.max(1e-300))
            .collect()
    };
    let (all, first, second) = (mean(&[0, 1]), mean(&[0]), mean(&[1]));
    let counts = s.geom.counts;
    let d = o.diameter();
    let uj = o.velocity;
    let x_over_d = (0..counts[0])
        .map(|i| (i as f64 + 0.5) * s.geom.dx / d)
        .collect();
    let line = |f: &[f64]| -> Vec<f64> {
        (0..counts[0])
            .map(|i| centreline_value(f, counts, i) / uj)
            .collect()
    };
    // the axial momentum flux through each plane of cell centres over the window's
    // rho U_j^2 W^2: conserved along a free jet (nothing but the far lateral outlets acts on it)
    let window_flux = o.density * uj * uj * o.window_edge.powi(2);
    let span = spans[0] + spans[1];
    let area = s.geom.dx * s.geom.dx;
    let plane_ratio = |f: &[f64]| -> Vec<f64> {
        (0..counts[0])
            .map(|i| {
                let plane: f64 = (0..counts[1] * counts[2])
                    .map(|jk| f[i + counts[0] * jk])
                    .sum();
                plane * area / span.max(1e-300) / window_flux
            })
            .collect()
    };
    let (momentum_ratio, pressure_ratio) = (plane_ratio(&flux_sum), plane_ratio(&p_sum));
    let half_width = (0..counts[0])
        .map(|i| half_width_at(&all, counts, i, s.geom.dx) / d)
        .collect();
    Ok(JetResult {
        options: *o,
        counts,
        steps: s.state.step,
        wall_s,
        x_over_d,
        uc: line(&all),
        uc_first: line(&first),
        uc_second: line(&second),
        half_width,
        momentum_ratio,
        pressure_ratio,
    })
}

/// Value on the axis (a node line when the lateral counts are even): the mean of the four cells
/// around it at column `i`.
fn centreline_value(f: &[f64], counts: [usize; 3], i: usize) -> f64 {
    let [nx, ny, nz] = counts;
    let (j, k) = (ny / 2, nz / 2);
    let at = |j: usize, k: usize| f[i + nx * (j + ny * k)];
    0.25 * (at(j - 1, k - 1) + at(j, k - 1) + at(j - 1, k) + at(j, k))
}

/// Radius (m) where the profile, in the four directions +-y (at z = 0) and +-z (at y = 0), each
/// the mean of the two cell rows beside the axis, first falls to half its axis value, by linear
/// interpolation from the axis outward; the mean of the four, NaN if any does not fall to half.
fn half_width_at(f: &[f64], counts: [usize; 3], i: usize, dx: f64) -> f64 {
    let [nx, ny, nz] = counts;
    let uc = centreline_value(f, counts, i);
    let at = |j: usize, k: usize| f[i + nx * (j + ny * k)];
    let (jc, kc) = (ny / 2, nz / 2);
    let mut total = 0.0;
    for dir in 0..4 {
        // distance q cells from the axis: cell centre at (q + 0.5) dx
        let value = |q: usize| -> f64 {
            match dir {
                0 => 0.5 * (at(jc + q, kc - 1) + at(jc + q, kc)),
                1 => 0.5 * (at(jc - 1 - q, kc - 1) + at(jc - 1 - q, kc)),
                2 => 0.5 * (at(jc - 1, kc + q) + at(jc, kc + q)),
                _ => 0.5 * (at(jc - 1, kc - 1 - q) + at(jc, kc - 1 - q)),
            }
        };
        let (mut r0, mut u0) = (0.0, uc);
        let mut found = None;
        for q in 0..jc.min(kc) {
            let (r1, u1) = ((q as f64 + 0.5) * dx, value(q));
            if u1 <= 0.5 * uc {
                found = Some(r0 + (r1 - r0) * (u0 - 0.5 * uc) / (u0 - u1));
                break;
            }
            (r0, u0) = (r1, u1);
        }
        match found {
            Some(r) => total += r,
            None => return f64::NAN,
        }
    }
    0.25 * total
}

/// The turbulent round free jet's centreline: U_c/U_j = min(1, B D / (x - x0)), the
/// self-similar decay capped at the jet velocity (the potential core ends where the two meet).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    /// Decay constant B (dimensionless).
    pub b: f64,
    /// Virtual origin x0 over D.
    pub x0_over_d: f64,
    /// Spreading rate d r_1/2 / dx (dimensionless).
    pub spreading: f64,
}

/// Panchapakesan & Lumley (1993, J. Fluid Mech. 246): B = 6.06, x0 = 0, dr_1/2/dx = 0.096.
pub const PANCHAPAKESAN_LUMLEY: Reference = Reference {
    b: 6.06,
    x0_over_d: 0.0,
    spreading: 0.096,
};

/// Hussein, Capp & George (1994, J. Fluid Mech. 258), laser-Doppler: B = 5.8, x0 = 4 D,
/// dr_1/2/dx = 0.094.
pub const HUSSEIN_CAPP_GEORGE: Reference = Reference {
    b: 5.8,
    x0_over_d: 4.0,
    spreading: 0.094,
};

impl Reference {
    /// Schlichting's laminar round jet for the run `o` (H. Schlichting, Ing.-Arch. 4, 1933; the
    /// boundary-layer similarity solution of a point source of momentum, Boundary-Layer Theory
    /// ch. 11): U_c = 3 K / (8 pi nu x) and r_1/2 = 2 sqrt(sqrt(2) - 1) nu x / sqrt(3 K /
    /// (16 pi)), with K = U_j^2 W^2 the window's kinematic momentum flux (m^4/s^2). In the form
    /// of [`Reference`]: B = 3 U_j W^2 / (8 pi nu D) = 3 Re_D / 32 and
    /// dr_1/2/dx = 2 sqrt(sqrt(2) - 1) / (Re_W sqrt(3 / (16 pi))), Re_W = U_j W / nu, both
    /// independent of the virtual origin, which the point source leaves open (`x0_over_d` 0
    /// here; [`compare`] fits it). The solution holds where the jet is slender (r_1/2 << x) and
    /// laminar: Re_D of tens to a few hundred.
    pub fn schlichting(o: &JetOptions) -> Reference {
        Self::schlichting_for_flux(o, 1.0)
    }

    /// [`Reference::schlichting`] for a jet that carries `flux_ratio` times the window's
    /// momentum flux, K = flux_ratio U_j^2 W^2: B scales with K, the spreading with
    /// 1 / sqrt(K). Near a plane wall a laminar jet's entrainment draws the wall's pressure
    /// down and takes momentum from the jet (the more, the lower the Reynolds number), so the
    /// far field is compared with the momentum flux it carries ([`JetResult::momentum_ratio`]
    /// over the fit range, [`mean_over`]).
    pub fn schlichting_for_flux(o: &JetOptions, flux_ratio: f64) -> Reference {
        use std::f64::consts::PI;
        let nu = o.viscosity / o.density;
        let re_w = o.velocity * o.window_edge / nu;
        let half = 2.0 * (2f64.sqrt() - 1.0).sqrt();
        Reference {
            b: flux_ratio * 3.0 * re_w * o.window_edge / (8.0 * PI * o.diameter()),
            x0_over_d: 0.0,
            spreading: half / (re_w * (3.0 * flux_ratio / (16.0 * PI)).sqrt()),
        }
    }

    /// U_c / U_j at `x_over_d`.
    pub fn centreline(&self, x_over_d: f64) -> f64 {
        let s = x_over_d - self.x0_over_d;
        if s <= self.b {
            1.0
        } else {
            self.b / s
        }
    }
}

/// Comparison of one run with a reference over a range of x/D.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Comparison {
    /// x/D where the mean centreline velocity first falls below 0.95 U_j (NaN if it does not).
    pub core_length: f64,
    /// Decay constant B of the fit U_j/U_c = (x - x0)/(B D) over the fit range.
    pub b: f64,
    /// Virtual origin of that fit, over D.
    pub x0_over_d: f64,
    /// Slope of the half-width over the fit range (least squares).
    pub spreading: f64,
    /// RMS of (U_c - U_ref)/U_j over the cells with x/D in [0, x_max].
    pub rms: f64,
    /// RMS of (U_c,first half - U_c,second half)/U_j over the same cells: the statistical
    /// uncertainty of the mean.
    pub rms_halves: f64,
}

/// Mean of `values` over the cells with x/D in `[range.0, range.1]` (NaN if there are none).
pub fn mean_over(r: &JetResult, values: &[f64], range: (f64, f64)) -> f64 {
    let inside: Vec<f64> = r
        .x_over_d
        .iter()
        .zip(values)
        .filter(|(&x, _)| x >= range.0 && x <= range.1)
        .map(|(_, &v)| v)
        .collect();
    inside.iter().sum::<f64>() / inside.len() as f64
}

/// Least-squares line `y = a + b x`: (a, b).
fn line_fit(p: &[(f64, f64)]) -> (f64, f64) {
    let n = p.len() as f64;
    let (sx, sy) = p.iter().fold((0.0, 0.0), |(a, b), &(x, y)| (a + x, b + y));
    let (mx, my) = (sx / n, sy / n);
    let sxx: f64 = p.iter().map(|&(x, _)| (x - mx).powi(2)).sum();
    let sxy: f64 = p.iter().map(|&(x, y)| (x - mx) * (y - my)).sum();
    let b = sxy / sxx;
    (my - b * mx, b)
}

/// Compares `r` with `reference`: core length, the decay and spreading fits over
/// `fit = (lo, hi)` in x/D, the RMS differences over x/D <= `x_max`.
pub fn compare(r: &JetResult, reference: &Reference, fit: (f64, f64), x_max: f64) -> Comparison {
    let core_length = r
        .x_over_d
        .iter()
        .zip(&r.uc)
        .find(|(_, &u)| u < 0.95)
        .map_or(f64::NAN, |(&x, _)| x);
    let in_fit = |x: f64| x >= fit.0 && x <= fit.1;
    let inv: Vec<(f64, f64)> = r
        .x_over_d
        .iter()
        .zip(&r.uc)
        .filter(|(&x, &u)| in_fit(x) && u > 0.0)
        .map(|(&x, &u)| (x, 1.0 / u))
        .collect();
    let (a, slope) = line_fit(&inv);
    let widths: Vec<(f64, f64)> = r
        .x_over_d
        .iter()
        .zip(&r.half_width)
        .filter(|(&x, w)| in_fit(x) && w.is_finite())
        .map(|(&x, &w)| (x, w))
        .collect();
    let spreading = if widths.len() >= 2 {
        line_fit(&widths).1
    } else {
        f64::NAN
    };
    let rms_of = |f: &dyn Fn(usize) -> f64| {
        let idx: Vec<usize> = (0..r.x_over_d.len())
            .filter(|&i| r.x_over_d[i] <= x_max)
            .collect();
        (idx.iter().map(|&i| f(i).powi(2)).sum::<f64>() / idx.len() as f64).sqrt()
    };
    Comparison {
        core_length,
        b: 1.0 / slope,
        x0_over_d: -a / slope,
        spreading,
        rms: rms_of(&|i| r.uc[i] - reference.centreline(r.x_over_d[i])),
        rms_halves: rms_of(&|i| r.uc_first[i] - r.uc_second[i]),
    }
}

/// The centreline and half-width as CSV: `x_over_d,uc_over_uj,uc_first,uc_second,
/// half_width_over_d,ref_panchapakesan_lumley,ref_hussein_capp_george,momentum_ratio,
/// pressure_ratio`.
pub fn csv(r: &JetResult) -> String {
    let mut t = String::from(
        "x_over_d,uc_over_uj,uc_first,uc_second,half_width_over_d,ref_panchapakesan_lumley,ref_hussein_capp_george,momentum_ratio,pressure_ratio\n",
    );
    for i in 0..r.x_over_d.len() {
        let x = r.x_over_d[i];
        t += &format!(
            "{x:.4},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5}\n",
            r.uc[i],
            r.uc_first[i],
            r.uc_second[i],
            r.half_width[i],
            PANCHAPAKESAN_LUMLEY.centreline(x),
            HUSSEIN_CAPP_GEORGE.centreline(x),
            r.momentum_ratio[i],
            r.pressure_ratio[i],
        );
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equivalent_diameter_and_grid_of_the_paper_jet() {
        // 2 x 2 cells of 1.71 mm: D = sqrt(4 (3.42 mm)^2 / pi) = 3.859 mm, the paper's 3.86 mm
        let o = JetOptions::default();
        assert!(approx::abs_diff_eq!(o.diameter(), 3.859e-3, epsilon = 1e-6));
        assert!(approx::abs_diff_eq!(o.dx(), 1.71e-3, epsilon = 1e-12));
        // 20 D = 77.2 mm = 45.1 cells -> 48; 10 D = 22.6 cells -> 24
        assert_eq!(o.counts(), [48, 24, 24]);
        let bad = JetOptions {
            cells_across: 3,
            ..o
        };
        assert!(bad.build().is_err());
    }

    #[test]
    fn reference_meets_the_core_at_b_and_decays_as_one_over_x() {
        let r = PANCHAPAKESAN_LUMLEY;
        assert_eq!(r.centreline(3.0), 1.0);
        assert!(approx::abs_diff_eq!(
            r.centreline(12.12),
            0.5,
            epsilon = 1e-12
        ));
        let h = HUSSEIN_CAPP_GEORGE;
        assert!(approx::abs_diff_eq!(
            h.centreline(4.0 + 11.6),
            0.5,
            epsilon = 1e-12
        ));
    }

    #[test]
    fn schlichting_constants_follow_the_reynolds_number() {
        // B = 3 Re_D / 32 for a square window (W^2 = pi D^2 / 4); dr_1/2/dx = 5.946 / Re_D
        let o = JetOptions {
            velocity: 0.2,
            ..JetOptions::default()
        };
        let re = o.reynolds();
        let r = Reference::schlichting(&o);
        assert!(approx::abs_diff_eq!(
            r.b,
            3.0 * re / 32.0,
            epsilon = 1e-12 * r.b
        ));
        assert!(approx::abs_diff_eq!(
            r.spreading * re,
            5.946,
            epsilon = 1e-3
        ));
        // a quarter of the momentum: the decay constant a quarter, the spreading twice
        let q = Reference::schlichting_for_flux(&o, 0.25);
        assert!(approx::abs_diff_eq!(q.b, 0.25 * r.b, epsilon = 1e-12 * r.b));
        assert!(approx::abs_diff_eq!(
            q.spreading,
            2.0 * r.spreading,
            epsilon = 1e-12 * r.spreading
        ));
        // the half-width is where (1 + xi^2 / 4)^-2 = 1/2
        let xi = 2.0 * (2f64.sqrt() - 1.0).sqrt();
        assert!(approx::abs_diff_eq!(
            (1.0 + xi * xi / 4.0).powi(-2),
            0.5,
            epsilon = 1e-15
        ));
    }

    #[test]
    fn the_fit_recovers_a_self_similar_profile() {
        // an exact B = 6, x0 = 1 D decay with half-width 0.1 (x - x0): the fit returns them
        let x: Vec<f64> = (0..40).map(|i| 0.5 * i as f64 + 0.25).collect();
        let u: Vec<f64> = x
            .iter()
            .map(|&x| if x - 1.0 <= 6.0 { 1.0 } else { 6.0 / (x - 1.0) })
            .collect();
        let r = JetResult {
            options: JetOptions::default(),
            counts: [40, 1, 1],
            steps: 0,
            wall_s: 0.0,
            half_width: x.iter().map(|&x| 0.1 * (x - 1.0)).collect(),
            momentum_ratio: vec![1.0; x.len()],
            pressure_ratio: vec![0.0; x.len()],
            x_over_d: x,
            uc_first: u.clone(),
            uc_second: u.clone(),
            uc: u,
        };
        let c = compare(&r, &PANCHAPAKESAN_LUMLEY, (8.0, 16.0), 20.0);
        assert!(approx::abs_diff_eq!(c.b, 6.0, epsilon = 1e-9) && (c.x0_over_d - 1.0).abs() < 1e-9);
        assert!(approx::abs_diff_eq!(c.spreading, 0.1, epsilon = 1e-9));
        assert_eq!(c.rms_halves, 0.0);
        // first cell below 0.95: x - 1 > 6.3158, x = 7.75
        assert!(approx::abs_diff_eq!(c.core_length, 7.75, epsilon = 1e-12));
    }
}
