//! The time-averaged Froude-number map of the front face, the simulation's counterpart of the
//! paper's PIV post-processing (its section "Particle velocity").
//!
//! Per frame, the particles with z_p <= depth d_p (2 d_p) are sorted onto half-window cells
//! ([`super::windows`]); each 50 %-overlapping window's velocity is the mean over the particles
//! inside it (pooled, see below). Over the frames, each window's components are averaged over
//! the frames in which it holds a particle, and Fr = sqrt(u^2 + v^2) / sqrt(g d_p).
//!
//! **Pooling, not averaging coarse means.** A PIV window's displacement is that of the texture
//! inside it: every particle in the window weighs the same. Pooling the particles of its 2 x 2
//! cells gives exactly that mean; averaging the four cells' means would give a cell holding one
//! particle the weight of a cell holding twenty.
//!
//! **Time average of the components, then Fr** ([`TimeAverage::Components`], the default). The
//! paper non-dimensionalises "the 2-D particle (spatially averaged solids) velocity field" and
//! its maps are of the PIV data averaged over all samples: the averaged object is the velocity
//! field (u, v), PIV's time-averaged statistic, and Fr is taken of that mean field.
//! [`TimeAverage::Magnitude`] (mean over frames of the window's speed, never below the
//! component version) is kept as an option for comparison.
//!
//! **Empty windows.** A window without particles in a frame has no velocity in that frame: it
//! is left out of that frame (not counted as zero). A window empty in every frame is NaN in the
//! map and left out of the mean and the isoline.

use super::penetration::{penetration, Penetration, Side};
use super::record::{Frame, RecordHeader};
use super::windows::WindowGrid;
use super::{FrontError, Result};

/// How the per-frame window velocities are averaged over time.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TimeAverage {
    /// Mean u and mean v over the occupied frames, then Fr of the mean vector (the default).
    #[default]
    Components,
    /// Mean over the occupied frames of the window's speed sqrt(u^2 + v^2), then / sqrt(g d_p).
    Magnitude,
}

/// The geometry and the definitions of the analysis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FroudeSettings {
    /// Bed width W, m.
    pub bed_width: f64,
    /// Particle diameter d_p, m: of the particles the record holds (the parcels of a
    /// coarse-grained run), the unit of `depth` and what the record's header must state.
    pub particle_diameter: f64,
    /// The diameter in the Froude number's sqrt(g d), m: the real bead's. It equals
    /// `particle_diameter` unless the run's particles are coarse-grained parcels, which stand
    /// for beads of this diameter (the lab's Fr is of its beads).
    pub froude_diameter: f64,
    /// Depth filter in particle diameters: particles with z_p <= depth d_p are used (2).
    pub depth: f64,
    /// Non-overlapping windows across the bed (40); the map has 2n - 1 across.
    pub coarse_windows: usize,
    /// Non-overlapping windows upward from the distributor (40; more on a bed narrower than
    /// the paper's, for the region to reach `penetration_elevation`); 2m - 1 up in the map.
    pub rows_windows: usize,
    /// Gravity, m/s^2 (9.81).
    pub gravity: f64,
    /// Fr of the isoline that bounds the jet regions (0.15).
    pub threshold: f64,
    /// Elevation at which the penetration is read, m (0.08).
    pub penetration_elevation: f64,
    /// Bottom of the camera frame, m (0.040259): the mean Fr uses windows above it.
    pub frame_bottom: f64,
    /// The time average.
    pub time_average: TimeAverage,
}

impl FroudeSettings {
    /// The study's settings for a bed of width `bed_width` (m) and beads of `particle_diameter`
    /// (m, also the Froude number's diameter): depth 2 d_p, 40 x 40 windows, g = 9.81, Fr = 0.15 at y = 8 cm, frame bottom
    /// 40.259 mm, components averaged.
    ///
    /// Windows upward: 40, or on a bed narrower than the paper's (whose 40 windows of W / 40
    /// stop below y = 8 cm) as many as reach one window above the penetration elevation,
    /// ceil(0.08 / h) + 1 with h = W / 40; the paper's bed keeps its 40 x 40.
    pub fn study(bed_width: f64, particle_diameter: f64) -> Self {
        let (coarse, elevation) = (40, 0.08);
        let edge = bed_width / coarse as f64;
        let reach = (elevation / edge).ceil() + 1.0;
        // (a width of 0 or NaN gives a count that validate() refuses, after the width)
        let rows = (reach as usize).max(coarse);
        FroudeSettings {
            bed_width,
            particle_diameter,
            froude_diameter: particle_diameter,
            depth: 2.0,
            coarse_windows: coarse,
            rows_windows: rows,
            gravity: 9.81,
            threshold: 0.15,
            penetration_elevation: elevation,
            frame_bottom: 0.040259,
            time_average: TimeAverage::Components,
        }
    }

    /// The window grid these settings describe.
    pub fn grid(&self) -> WindowGrid {
        WindowGrid {
            width: self.bed_width,
            coarse: self.coarse_windows,
            rows: self.rows_windows,
        }
    }

    /// Checks every setting against its allowed range.
    ///
    /// # Errors
    /// [`FrontError::Invalid`] naming the setting, its value and the allowed range.
    pub fn validate(&self) -> Result<()> {
        let positive = [
            ("bed_width (m)", self.bed_width),
            ("particle_diameter (m)", self.particle_diameter),
            ("froude_diameter (m)", self.froude_diameter),
            ("depth (particle diameters)", self.depth),
            ("gravity (m/s^2)", self.gravity),
            ("threshold (Fr)", self.threshold),
        ];
        for (field, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(FrontError::invalid(field, v, "finite and > 0"));
            }
        }
        for (field, n) in [
            ("coarse_windows", self.coarse_windows),
            ("rows_windows", self.rows_windows),
        ] {
            if !(2..=10_000).contains(&n) {
                return Err(FrontError::invalid(
                    field,
                    n as f64,
                    "an integer in 2..=10000",
                ));
            }
        }
        let g = self.grid();
        let (lo, hi) = (g.centre(0), g.centre(g.overlapping_y() - 1));
        if !(lo..=hi).contains(&self.penetration_elevation) {
            return Err(FrontError::invalid(
                "penetration_elevation (m)",
                self.penetration_elevation,
                &format!("between the first and last window centres, {lo} ..= {hi} m (more windows up: rows_windows)"),
            ));
        }
        if !(self.frame_bottom.is_finite() && (0.0..g.height()).contains(&self.frame_bottom)) {
            return Err(FrontError::invalid(
                "frame_bottom (m)",
                self.frame_bottom,
                &format!("in 0 .. {} m (the region of interest)", g.height()),
            ));
        }
        Ok(())
    }

    /// Checks that a binary record was written for this bed: same d_p and W (relative 1e-6:
    /// the header stores the writer's f64 values) and a record depth covering the filter.
    ///
    /// # Errors
    /// [`FrontError::Invalid`] naming the header field that does not match.
    pub fn check_record(&self, h: &RecordHeader) -> Result<()> {
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-6 * b.abs();
        if !close(h.particle_diameter, self.particle_diameter) {
            return Err(FrontError::invalid(
                "record header particle_diameter (m)",
                h.particle_diameter,
                &format!("the scene's d_p = {} m", self.particle_diameter),
            ));
        }
        if !close(h.bed_width, self.bed_width) {
            return Err(FrontError::invalid(
                "record header bed_width (m)",
                h.bed_width,
                &format!("the scene's bed width W = {} m", self.bed_width),
            ));
        }
        let need = self.depth * self.particle_diameter;
        if need > h.record_depth * (1.0 + 1e-9) {
            return Err(FrontError::invalid(
                "depth (particle diameters)",
                self.depth,
                &format!(
                    "<= the record's depth {} m = {:.3} d_p (deeper particles were not written)",
                    h.record_depth,
                    h.record_depth / self.particle_diameter
                ),
            ));
        }
        Ok(())
    }
}

/// The time-averaged map and the study's numbers read off it.
#[derive(Clone, Debug, PartialEq)]
pub struct FrontMap {
    /// The settings it was computed with.
    pub settings: FroudeSettings,
    /// Window centres along x, m (2n - 1 of them).
    pub x: Vec<f64>,
    /// Window centres along y, m (2n - 1 of them).
    pub y: Vec<f64>,
    /// Fr per window, row-major by y: `fr[j * x.len() + i]` at (x[i], y[j]); NaN where the
    /// window never held a particle.
    pub fr: Vec<f64>,
    /// Frames in which each window held a particle (same layout as `fr`).
    pub occupied_frames: Vec<u64>,
    /// Left jet's penetration from the left wall.
    pub penetration_left: Penetration,
    /// Right jet's penetration from the right wall.
    pub penetration_right: Penetration,
    /// Mean Fr over the windows whose centre is above the frame bottom (NaN windows left out;
    /// NaN when there is none).
    pub fr_mean: f64,
    /// Frames reduced.
    pub frames: u64,
}

impl FrontMap {
    /// Fr at window (i, j): x[i], y[j].
    pub fn at(&self, i: usize, j: usize) -> f64 {
        self.fr[j * self.x.len() + i]
    }
}

/// Reduces frames one at a time (a run's record need not fit in memory).
pub struct FroudeAccumulator {
    settings: FroudeSettings,
    grid: WindowGrid,
    /// Per half-window cell, this frame: particle count, sum of vx, sum of vy.
    cell_n: Vec<u32>,
    cell_u: Vec<f64>,
    cell_v: Vec<f64>,
    /// Per overlapping window, over frames: sums of u, v, speed and the occupied frames.
    sum_u: Vec<f64>,
    sum_v: Vec<f64>,
    sum_speed: Vec<f64>,
    occupied: Vec<u64>,
    frames: u64,
    last_t: Option<f64>,
}

impl FroudeAccumulator {
    /// An empty accumulator.
    ///
    /// # Errors
    /// [`FroudeSettings::validate`]'s.
    pub fn new(settings: FroudeSettings) -> Result<Self> {
        settings.validate()?;
        let grid = settings.grid();
        let cells = grid.cells_x() * grid.cells_y();
        let windows = grid.overlapping_x() * grid.overlapping_y();
        Ok(FroudeAccumulator {
            settings,
            grid,
            cell_n: vec![0; cells],
            cell_u: vec![0.0; cells],
            cell_v: vec![0.0; cells],
            sum_u: vec![0.0; windows],
            sum_v: vec![0.0; windows],
            sum_speed: vec![0.0; windows],
            occupied: vec![0; windows],
            frames: 0,
            last_t: None,
        })
    }

    /// Adds one frame.
    ///
    /// # Errors
    /// [`FrontError::TimeOrder`] when `t` does not increase, [`FrontError::Invalid`] for a
    /// non-finite value, [`FrontError::OutsideBed`] for a particle with x outside 0..=W, or
    /// y or z below 0 (the record does not belong to this bed). On error the accumulator is
    /// unchanged.
    pub fn add_frame(&mut self, frame: &Frame) -> Result<()> {
        let index = self.frames;
        if !frame.t.is_finite() {
            return Err(FrontError::invalid(
                &format!("frame {index} t (s)"),
                frame.t,
                "finite",
            ));
        }
        if let Some(previous) = self.last_t {
            if frame.t <= previous {
                return Err(FrontError::TimeOrder {
                    frame: index,
                    t: frame.t,
                    previous,
                });
            }
        }
        self.sort_particles(frame)?;
        self.pool_windows();
        self.frames += 1;
        self.last_t = Some(frame.t);
        Ok(())
    }

    /// Sorts the frame's front-layer particles onto the cells (cleared first).
    fn sort_particles(&mut self, frame: &Frame) -> Result<()> {
        self.cell_n.fill(0);
        self.cell_u.fill(0.0);
        self.cell_v.fill(0.0);
        let (w, zmax) = (
            self.settings.bed_width,
            self.settings.depth * self.settings.particle_diameter,
        );
        let nc = self.grid.cells_x();
        let names = ["x", "y", "z", "vx", "vy", "vz"];
        for (k, p) in frame.particles.iter().enumerate() {
            let outside = |field, value: f64, allowed: String| FrontError::OutsideBed {
                frame: self.frames,
                t: frame.t,
                index: k,
                field,
                value,
                allowed,
            };
            if let Some(c) = p.values().iter().position(|v| !v.is_finite()) {
                return Err(FrontError::invalid(
                    &format!("frame {} particle {k} {}", self.frames, names[c]),
                    f64::from(p.values()[c]),
                    "finite",
                ));
            }
            let (x, y, z) = (f64::from(p.x), f64::from(p.y), f64::from(p.z));
            if !(0.0..=w).contains(&x) {
                return Err(outside("x", x, format!("the bed width 0 ..= {w} m")));
            }
            if y < 0.0 {
                return Err(outside("y", y, "y >= 0 (above the distributor)".into()));
            }
            if z < 0.0 {
                return Err(outside("z", z, "z >= 0 (behind the front face)".into()));
            }
            if z > zmax {
                continue;
            }
            let (Some(i), Some(j)) = (self.grid.cell_x(x), self.grid.cell_y(y)) else {
                continue; // above the region of interest
            };
            let c = j * nc + i;
            self.cell_n[c] += 1;
            self.cell_u[c] += f64::from(p.vx);
            self.cell_v[c] += f64::from(p.vy);
        }
        Ok(())
    }

    /// Each overlapping window's particle mean this frame, added to the time sums.
    fn pool_windows(&mut self) {
        let (nc, nw) = (self.grid.cells_x(), self.grid.overlapping_x());
        for j in 0..self.grid.overlapping_y() {
            for i in 0..nw {
                let cells = [
                    j * nc + i,
                    j * nc + i + 1,
                    (j + 1) * nc + i,
                    (j + 1) * nc + i + 1,
                ];
                let n: u32 = cells.iter().map(|&c| self.cell_n[c]).sum();
                if n == 0 {
                    continue;
                }
                let u = cells.iter().map(|&c| self.cell_u[c]).sum::<f64>() / f64::from(n);
                let v = cells.iter().map(|&c| self.cell_v[c]).sum::<f64>() / f64::from(n);
                let w = j * nw + i;
                self.sum_u[w] += u;
                self.sum_v[w] += v;
                self.sum_speed[w] += u.hypot(v);
                self.occupied[w] += 1;
            }
        }
    }

    /// Frames added so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// The map, the penetrations and the mean Fr.
    pub fn finish(self) -> FrontMap {
        let s = self.settings;
        let scale = 1.0 / (s.gravity * s.froude_diameter).sqrt();
        let fr: Vec<f64> = (0..self.occupied.len())
            .map(|w| {
                let n = self.occupied[w];
                if n == 0 {
                    return f64::NAN;
                }
                let n = n as f64;
                let speed = match s.time_average {
                    TimeAverage::Components => (self.sum_u[w] / n).hypot(self.sum_v[w] / n),
                    TimeAverage::Magnitude => self.sum_speed[w] / n,
                };
                speed * scale
            })
            .collect();
        let (xs, ys) = (self.grid.centres_x(), self.grid.centres_y());
        let nw = xs.len();
        let above: Vec<f64> = (0..fr.len())
            .filter(|w| ys[w / nw] > s.frame_bottom && fr[*w].is_finite())
            .map(|w| fr[w])
            .collect();
        let fr_mean = if above.is_empty() {
            f64::NAN
        } else {
            above.iter().sum::<f64>() / above.len() as f64
        };
        let read = |side| {
            penetration(
                &fr,
                &xs,
                &ys,
                s.penetration_elevation,
                s.threshold,
                s.bed_width,
                side,
            )
        };
        let (penetration_left, penetration_right) = (read(Side::Left), read(Side::Right));
        FrontMap {
            penetration_left,
            penetration_right,
            settings: s,
            x: xs,
            y: ys,
            fr,
            occupied_frames: self.occupied,
            fr_mean,
            frames: self.frames,
        }
    }
}

/// The map of a sequence of frames (from a [`super::RecordReader`], a
/// [`super::csv_io::CsvReader`] or memory).
///
/// # Errors
/// The first frame's read error, or [`FroudeAccumulator::add_frame`]'s.
pub fn front_map<I>(frames: I, settings: FroudeSettings) -> Result<FrontMap>
where
    I: IntoIterator<Item = Result<Frame>>,
{
    let mut acc = FroudeAccumulator::new(settings)?;
    for frame in frames {
        acc.add_frame(&frame?)?;
    }
    Ok(acc.finish())
}
