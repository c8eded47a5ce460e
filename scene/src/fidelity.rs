//! `[fidelity]`: coarse-grained parcels and spring softening, resolved here once so that the DEM
//! engine only ever sees parcels (docs/fidelity.md).
//!
//! A parcel of coarse-graining factor alpha has diameter alpha d_p and stands for alpha^3 real
//! beads of the same density (mass alpha^3 m). The linear spring-dashpot is scaled as in Radl et
//! al. (2011) and Bierwisch et al. (2009): k_n and k_t times alpha, which keeps the overlap over
//! diameter of a contact under the same loading (a bed's contact force grows as alpha^2, the
//! stress times the parcel's cross-section, so delta / D = F / (k D) is unchanged; an impact at
//! speed v overlaps v sqrt(m / k) ~ alpha^(3/2) / alpha^(1/2) = alpha, again the same fraction);
//! the damping follows from the unchanged restitution (eta = 2 sqrt(m_eff k) |ln e| /
//! sqrt(pi^2 + ln^2 e) grows as alpha^2); friction is unchanged. Spring softening multiplies
//! k_n (and k_t) by f <= 1 with the restitution kept. The collision time scales as
//! tau' = tau alpha / sqrt(f), and the DEM step follows it: `dt_over_tau` is a fraction of the
//! parcel's tau, an explicit `simulation.dt` is multiplied by alpha / sqrt(f).

use crate::coupling_section::CouplingSection;
use crate::error::{field, Result};
use crate::fluid::FluidCase;
use coupling::Kernel;
use dem::insert::InsertSpec;
use dem::scene::ContactSection;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Largest coarse-graining factor accepted (a parcel of 10 diameters holds 1000 beads).
pub const MAX_COARSE_GRAIN: f64 = 10.0;
/// Largest relative mass error of an insertion block's rounded parcel count.
pub const MAX_COUNT_MASS_ERROR: f64 = 0.01;
/// Expected peak overlap, as a fraction of the parcel diameter, above which a warning is given.
pub const WARN_OVERLAP_OF_DIAMETER: f64 = 0.01;

fn one() -> f64 {
    1.0
}

/// `[fidelity]` as written.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FidelitySection {
    /// Coarse-graining factor alpha (dimensionless, [1, 10]; default 1): a parcel of diameter
    /// alpha d_p stands for alpha^3 beads.
    #[serde(default = "one")]
    pub coarse_grain: f64,
    /// Spring softening f (dimensionless, (0, 1]; default 1): k_n multiplied by f.
    #[serde(default = "one")]
    pub spring_softening: f64,
    /// The highest normal impact speed the scene expects, m/s (> 0). Default: the largest of the
    /// free fall over the insertion regions' height, twice the largest inserted speed and the
    /// superficial gas velocity; required with jets.
    pub impact_speed: Option<f64>,
}

/// One insertion block: its real bead and the parcel that stands for it.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct BeadParcel {
    /// Index of the `[[insert]]` block.
    pub block: usize,
    /// Real bead diameter d_p, m.
    pub bead_diameter: f64,
    /// Parcel diameter alpha d_p, m.
    pub parcel_diameter: f64,
    /// Density (bead and parcel), kg/m^3.
    pub density: f64,
    /// Real bead mass, kg.
    pub bead_mass: f64,
    /// Parcel mass alpha^3 m, kg.
    pub parcel_mass: f64,
    /// Beads written in the block (`None`: every lattice site, or one `particle`).
    pub beads: Option<usize>,
    /// Parcels inserted (`None`: every lattice site).
    pub parcels: Option<usize>,
}

/// The expected peak overlap at the scene's highest impact speed.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct OverlapCheck {
    /// Normal impact speed, m/s.
    pub impact_speed: f64,
    /// What set it (`fidelity.impact_speed`, free fall, inserted speed, gas velocity).
    pub source: String,
    /// Peak parcel-parcel overlap of the damped linear spring, m.
    pub pair_overlap: f64,
    /// Peak parcel-wall overlap, m.
    pub wall_overlap: f64,
    /// The larger of the two over the parcel diameter.
    pub fraction_of_diameter: f64,
    /// The refusal limit over the parcel diameter (`guard.max_overlap_fraction` of the radius).
    pub limit_of_diameter: f64,
}

/// `[fidelity]` resolved: the factors, every block's bead and parcel, the overlap check.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Fidelity {
    /// alpha.
    pub coarse_grain: f64,
    /// alpha^3: real beads per parcel.
    pub beads_per_parcel: f64,
    /// f.
    pub spring_softening: f64,
    /// The factor on k_n and k_t: alpha f.
    pub stiffness_factor: f64,
    /// tau_parcel / tau_bead = alpha / sqrt(f): the factor on the collision time and DEM step.
    pub time_factor: f64,
    /// Real bead and parcel per insertion block.
    pub blocks: Vec<BeadParcel>,
    /// Expected peak overlap.
    pub overlap: OverlapCheck,
    /// Warnings (the expected overlap above 1 % of the parcel diameter).
    pub warnings: Vec<String>,
}

impl FidelitySection {
    /// Checks the ranges.
    ///
    /// # Errors
    /// [`crate::SceneError::Field`] naming the key, the value and the range.
    pub fn validate(&self) -> Result<()> {
        let a = self.coarse_grain;
        if !(a.is_finite() && (1.0..=MAX_COARSE_GRAIN).contains(&a)) {
            return Err(field(
                "fidelity.coarse_grain",
                a,
                format!("[1, {MAX_COARSE_GRAIN}] (parcel diameter over bead diameter)"),
            ));
        }
        let f = self.spring_softening;
        if !(f.is_finite() && f > 0.0 && f <= 1.0) {
            return Err(field(
                "fidelity.spring_softening",
                f,
                "(0, 1] (factor on k_n)",
            ));
        }
        if let Some(v) = self.impact_speed {
            if !(v.is_finite() && v > 0.0) {
                return Err(field("fidelity.impact_speed (m/s)", v, "> 0 (finite)"));
            }
        }
        Ok(())
    }

    /// Turns `d` (the DEM sections as written, for real beads) into the parcels' scene and
    /// returns what was resolved. `gas` and `cs` are the scene's `[fluid]` and `[coupling]`.
    ///
    /// # Errors
    /// [`crate::SceneError::Field`]: a file insert with alpha > 1, a count whose parcels miss
    /// its mass by more than 1 %, a parcel too large for the fluid cell, an expected overlap
    /// above the guard's limit, jets without `impact_speed`.
    pub fn apply(
        &self,
        d: &mut dem::Scene,
        gas: Option<&FluidCase>,
        cs: Option<&CouplingSection>,
    ) -> Result<Fidelity> {
        self.validate()?;
        let alpha = self.coarse_grain;
        let f = self.spring_softening;
        let beads_per_parcel = alpha.powi(3);
        let mut blocks = vec![];
        for (k, ins) in d.insert.iter_mut().enumerate() {
            blocks.push(scale_insert(k, ins, alpha)?);
        }
        d.contact = scale_contact(&d.contact, alpha, f);
        let time_factor = alpha / f.sqrt();
        if let Some(dt) = d.simulation.dt.as_mut() {
            *dt *= time_factor;
        }
        if let (Some(g), Some(c)) = (gas, cs) {
            if alpha > 1.0 {
                check_parcel_fits_cell(&blocks, g, c)?;
            }
        }
        let overlap = self.check_overlap(d, &blocks, gas)?;
        let mut warnings = vec![];
        if overlap.fraction_of_diameter > WARN_OVERLAP_OF_DIAMETER {
            warnings.push(format!(
                "expected peak overlap {:.2} % of the parcel diameter at {:.3} m/s ({}): above {} %; a stiffer spring (contact k_n, fidelity.spring_softening) lowers it, or state the speed the scene expects (fidelity.impact_speed)",
                100.0 * overlap.fraction_of_diameter,
                overlap.impact_speed,
                overlap.source,
                100.0 * WARN_OVERLAP_OF_DIAMETER
            ));
        }
        Ok(Fidelity {
            coarse_grain: alpha,
            beads_per_parcel,
            spring_softening: f,
            stiffness_factor: alpha * f,
            time_factor,
            blocks,
            overlap,
            warnings,
        })
    }

    /// The scene's highest impact speed and what set it.
    fn impact_speed_of(&self, d: &dem::Scene, gas: Option<&FluidCase>) -> Result<(f64, String)> {
        if let Some(v) = self.impact_speed {
            return Ok((v, "fidelity.impact_speed".into()));
        }
        if gas.is_some_and(|g| g.active_jets().is_some()) {
            return Err(field(
                "fidelity.impact_speed (m/s)",
                "absent",
                "> 0, required with jets: the speed of the beads a jet drives is not known beforehand",
            ));
        }
        let g = d.simulation.gravity;
        let gm = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
        let up = |x: [f64; 3]| {
            if gm > 0.0 {
                -(x[0] * g[0] + x[1] * g[1] + x[2] * g[2]) / gm
            } else {
                0.0
            }
        };
        let (mut lo, mut hi, mut vmax) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
        let speed = |v: Option<[f64; 3]>| {
            let v = v.unwrap_or_default();
            (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
        };
        for ins in &d.insert {
            match ins {
                InsertSpec::Lattice {
                    lo: a,
                    hi: b,
                    velocity,
                    ..
                }
                | InsertSpec::Random {
                    lo: a,
                    hi: b,
                    velocity,
                    ..
                } => {
                    // the height of a box along the upward direction: its corners' extremes
                    for c in 0..8 {
                        let x = [0, 1, 2].map(|i| if c >> i & 1 == 0 { a[i] } else { b[i] });
                        lo = lo.min(up(x));
                        hi = hi.max(up(x));
                    }
                    vmax = vmax.max(speed(*velocity));
                }
                InsertSpec::Particle {
                    position, velocity, ..
                } => {
                    lo = lo.min(up(*position));
                    hi = hi.max(up(*position));
                    vmax = vmax.max(speed(*velocity));
                }
                InsertSpec::File { .. } => {}
            }
        }
        let fall = if hi > lo {
            (2.0 * gm * (hi - lo)).sqrt()
        } else {
            0.0
        };
        let mut best = (
            fall,
            "free fall over the insertion regions' height".to_string(),
        );
        if 2.0 * vmax > best.0 {
            best = (2.0 * vmax, "twice the largest inserted speed".into());
        }
        if let Some(g) = gas {
            let mut u = g.superficial_velocity;
            if let Some(r) = &g.inlet_ramp {
                u = r.velocities.iter().copied().fold(u, f64::max);
            }
            if u > best.0 {
                best = (u, "the superficial gas velocity".into());
            }
        }
        Ok(best)
    }

    /// Peak overlaps of the heaviest parcel at the impact speed, against the guard's limit.
    fn check_overlap(
        &self,
        d: &dem::Scene,
        blocks: &[BeadParcel],
        gas: Option<&FluidCase>,
    ) -> Result<OverlapCheck> {
        let (v, source) = self.impact_speed_of(d, gas)?;
        // the heaviest parcel overlaps most at a given speed (delta ~ sqrt(m)); its diameter
        let (m, dia) = blocks
            .iter()
            .filter(|b| b.parcel_mass > 0.0)
            .map(|b| (b.parcel_mass, b.parcel_diameter))
            .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a });
        let (pair, wall) = if m > 0.0 {
            contact_peak_overlaps(&d.contact, m, v)
        } else {
            (0.0, 0.0)
        };
        let limit = 0.5 * d.guard.max_overlap_fraction;
        let frac = if dia > 0.0 { pair.max(wall) / dia } else { 0.0 };
        let check = OverlapCheck {
            impact_speed: v,
            source,
            pair_overlap: pair,
            wall_overlap: wall,
            fraction_of_diameter: frac,
            limit_of_diameter: limit,
        };
        if frac > limit {
            return Err(field(
                "fidelity.spring_softening",
                self.spring_softening,
                format!(
                    "a spring stiff enough that the expected peak overlap at {v:.3} m/s ({}) stays within the guard's {} of the radius ({:.2} % of the parcel diameter); it is {:.2} % (delta_max = v sqrt(m_eff / k) times the damping factor, m_eff of the heaviest parcel {m:.4e} kg)",
                    check.source,
                    d.guard.max_overlap_fraction,
                    100.0 * limit,
                    100.0 * frac
                ),
            ));
        }
        Ok(check)
    }
}

/// Peak overlap of the damped linear spring hit at normal speed `v` (m/s) with effective mass
/// `m_eff` (kg), stiffness `k` (N/m) and damping ratio `zeta` = eta / (2 sqrt(m_eff k)) < 1, m:
/// delta_max = v sqrt(m_eff / k) exp(-zeta / sqrt(1 - zeta^2) atan(sqrt(1 - zeta^2) / zeta)),
/// the undamped v sqrt(m_eff / k) reduced by the dashpot (the maximum of
/// (v / omega_d) e^(-zeta omega_0 t) sin(omega_d t)).
pub fn peak_overlap(v: f64, m_eff: f64, k: f64, zeta: f64) -> f64 {
    let s = (1.0 - zeta * zeta).max(0.0).sqrt();
    let factor = if s > 0.0 {
        (-zeta / s * (s / zeta).atan()).exp()
    } else {
        (-1.0f64).exp()
    };
    v * (m_eff / k).sqrt() * factor
}

/// Damping ratio of restitution e: |ln e| / sqrt(pi^2 + ln^2 e).
fn zeta_of_restitution(e: f64) -> f64 {
    let l = e.ln().abs();
    l / (PI * PI + l * l).sqrt()
}

/// (pair, wall) peak overlaps (m) of a parcel of mass `m` (kg) at speed `v` (m/s).
fn contact_peak_overlaps(c: &ContactSection, m: f64, v: f64) -> (f64, f64) {
    match c {
        ContactSection::SpringDashpot(p) => (
            peak_overlap(
                v,
                0.5 * m,
                p.spring_constant,
                zeta_of_restitution(p.restitution),
            ),
            peak_overlap(
                v,
                m,
                p.spring_constant,
                zeta_of_restitution(p.restitution_wall.unwrap_or(p.restitution)),
            ),
        ),
        ContactSection::LiggghtsHooke(p) => {
            let kn = p.kn;
            // eta = m_eff gamma_n, so zeta = gamma_n sqrt(m_eff / k) / 2
            let z = |g: f64, me: f64| (0.5 * g * (me / kn).sqrt()).min(1.0);
            (
                peak_overlap(v, 0.5 * m, kn, z(p.gamman, 0.5 * m)),
                peak_overlap(v, m, kn, z(p.gamman_wall.unwrap_or(p.gamman), m)),
            )
        }
    }
}

/// The contact law for parcels: stiffnesses times alpha f, the damping keeping the restitution
/// (spring-dashpot: given by e already; LIGGGHTS hooke: gamma = eta / m_eff times sqrt(f) /
/// alpha), friction unchanged.
fn scale_contact(c: &ContactSection, alpha: f64, f: f64) -> ContactSection {
    let mut c = c.clone();
    match &mut c {
        ContactSection::SpringDashpot(p) => p.spring_constant *= alpha * f,
        ContactSection::LiggghtsHooke(p) => {
            p.kn *= alpha * f;
            p.kt *= alpha * f;
            let g = f.sqrt() / alpha;
            p.gamman *= g;
            p.gammat *= g;
            for x in [&mut p.gamman_wall, &mut p.gammat_wall]
                .into_iter()
                .flatten()
            {
                *x *= g;
            }
        }
    }
    c
}

/// Mass of a sphere of diameter `d` (m) and density `rho` (kg/m^3), kg.
fn sphere_mass(d: f64, rho: f64) -> f64 {
    rho * PI / 6.0 * d * d * d
}

/// Scales insertion block `k` to parcels of factor `alpha`: diameter alpha d, a count of beads
/// to round(count / alpha^3) parcels (refused when that misses the block's mass by more than
/// [`MAX_COUNT_MASS_ERROR`]); a `particle` block becomes one parcel; a `file` is refused.
fn scale_insert(k: usize, ins: &mut InsertSpec, alpha: f64) -> Result<BeadParcel> {
    let per = alpha.powi(3);
    let parcels_of = |count: usize| -> Result<usize> {
        let exact = count as f64 / per;
        let n = exact.round();
        if n < 1.0 || (n - exact).abs() > MAX_COUNT_MASS_ERROR * exact {
            return Err(field(
                format!("insert[{k}].count"),
                count,
                format!(
                    "a bead count whose parcels keep its mass within {} %: {count} / alpha^3 = {exact:.3} parcels rounds to {n} (alpha = {alpha}); give at least {} beads or a multiple of {per:.3}",
                    100.0 * MAX_COUNT_MASS_ERROR,
                    (0.5 / MAX_COUNT_MASS_ERROR * per).ceil()
                ),
            ));
        }
        Ok(n as usize)
    };
    let (d, rho, beads, parcels) = match ins {
        InsertSpec::Lattice {
            diameter,
            density,
            count,
            ..
        } => {
            let parcels = count.map(parcels_of).transpose()?;
            let beads = *count;
            *count = parcels;
            let d = *diameter;
            *diameter *= alpha;
            (d, *density, beads, parcels)
        }
        InsertSpec::Random {
            diameter,
            density,
            count,
            ..
        } => {
            let parcels = parcels_of(*count)?;
            let beads = *count;
            *count = parcels;
            let d = *diameter;
            *diameter *= alpha;
            (d, *density, Some(beads), Some(parcels))
        }
        InsertSpec::Particle {
            diameter, density, ..
        } => {
            let d = *diameter;
            *diameter *= alpha;
            (d, *density, None, Some(1))
        }
        InsertSpec::File { .. } => {
            if alpha > 1.0 {
                return Err(field(
                    "fidelity.coarse_grain",
                    alpha,
                    format!("1 with insert[{k}] of type file (a data file lists its particles as they are)"),
                ));
            }
            (0.0, 0.0, None, None)
        }
    };
    Ok(BeadParcel {
        block: k,
        bead_diameter: d,
        parcel_diameter: alpha * d,
        density: rho,
        bead_mass: sphere_mass(d, rho),
        parcel_mass: sphere_mass(alpha * d, rho),
        beads,
        parcels,
    })
}

/// A lone parcel must fit its kernel's footprint below the largest solid fraction:
/// pi/6 (D / L)^3 <= `coupling.max_solid_fraction`, L = dx for the trilinear and centroid
/// kernels (their weights cover one cell's volume), L = 2 h for the cube of half-width
/// h = max(factor D / 2, dx / 2) (which may not exceed 3.5 dx). Otherwise a single parcel
/// overfills its cell and the deposition moves its volume to the neighbours on every step.
fn check_parcel_fits_cell(blocks: &[BeadParcel], g: &FluidCase, c: &CouplingSection) -> Result<()> {
    let dx = g.grid.dx;
    for b in blocks.iter().filter(|b| b.parcel_diameter > 0.0) {
        let dia = b.parcel_diameter;
        let l = match c.kernel {
            Kernel::Trilinear | Kernel::Centroid => dx,
            Kernel::Cube { half_width_factor } => {
                let h = (half_width_factor * 0.5 * dia).max(0.5 * dx);
                if h > 3.5 * dx {
                    return Err(field(
                        "fidelity.coarse_grain",
                        alpha_of(b),
                        format!(
                            "a parcel (diameter {dia:.4e} m, insert[{}]) whose cube kernel half-width {h:.4e} m stays within 3.5 dx = {:.4e} m",
                            b.block,
                            3.5 * dx
                        ),
                    ));
                }
                2.0 * h
            }
        };
        let phi = PI / 6.0 * (dia / l).powi(3);
        if phi > c.max_solid_fraction {
            let d_max = (6.0 * c.max_solid_fraction / PI).cbrt() * l;
            return Err(field(
                "fidelity.coarse_grain",
                alpha_of(b),
                format!(
                    "<= {:.4}: the parcel of insert[{}] (diameter {dia:.4e} m) must fit its kernel's footprint L = {l:.4e} m below coupling.max_solid_fraction {}: pi/6 (alpha d_p / L)^3 <= {} means alpha d_p <= {d_max:.4e} m",
                    d_max / b.bead_diameter,
                    b.block,
                    c.max_solid_fraction,
                    c.max_solid_fraction
                ),
            ));
        }
    }
    Ok(())
}

fn alpha_of(b: &BeadParcel) -> f64 {
    b.parcel_diameter / b.bead_diameter
}
