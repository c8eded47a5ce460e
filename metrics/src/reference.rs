//! The paper's numbers (the repository's `reference/jetbed.toml`) as typed data: the measured
//! bed, the MFIX-Exa model geometry, the particles, the drag calibration, the operating points,
//! the run settings and Table 4 (experiment with 95 % CIs, MFIX-Exa per variant). The file's
//! structure is fixed: every table refuses unknown keys, so a typo or a new key is an error that
//! names it. SI units throughout (m, m/s, Pa, kg/m^3, s, Hz) unless a field says otherwise.

use serde::Deserialize;
use std::path::Path;

/// Why the reference file could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ReferenceError {
    /// The file cannot be read.
    #[error("cannot read the reference file {path}: {source}")]
    Io {
        /// The file's path.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not the expected TOML structure (the message names the key and line).
    #[error("{path}: {source}")]
    Parse {
        /// The file's path.
        path: String,
        /// toml's message (unknown or missing key, wrong type, with its line).
        source: Box<toml::de::Error>,
    },
}

/// The whole reference file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// Table 1: the measured test section.
    pub bed: Bed,
    /// Sec. 3.3: the geometry MFIX-Exa simulated.
    pub model_geometry: ModelGeometry,
    /// Table 2 and Sec. 3.4: the beads and their contact model.
    pub particles: Particles,
    /// Sec. 3.5: the drag laws' calibration to U_mf.
    pub drag_calibration: DragCalibration,
    /// Table 3: the two operating conditions.
    pub operating: Operating,
    /// Sec. 3.5 and 4: run length, sampling and the metrics' settings.
    pub run: RunSettings,
    /// Table 4 and the sample-averaged PIV penetrations.
    pub results: Results,
}

/// Table 1: the measured test section, m.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bed {
    /// Bed width W, m.
    pub width: f64,
    /// Maximum depth D_mx of the semicircular cross-section, m.
    pub max_depth: f64,
    /// Jet nozzle diameter D_j, m.
    pub jet_diameter: f64,
    /// Left jet elevation y_jL, m.
    pub jet_left_elevation: f64,
    /// Right jet elevation y_jR, m.
    pub jet_right_elevation: f64,
    /// Left jet distance from the front face z_jL, m.
    pub jet_left_depth: f64,
    /// Right jet distance from the front face z_jR, m.
    pub jet_right_depth: f64,
    /// Elevation of the back-wall pressure tap y_DP, m.
    pub pressure_tap_elevation: f64,
    /// Height of the exit pressure tap above the distributor, m.
    pub distributor_to_exit_tap: f64,
    /// Bottom of the high-speed camera frame, m (PIV data exist only above it).
    pub hsv_frame_bottom: f64,
}

/// Sec. 3.3: the MFIX-Exa geometry.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelGeometry {
    /// Fluid cell edge, m.
    pub dx: f64,
    /// Domain extent (Lx, Ly, Lz), m.
    pub domain: [f64; 3],
    /// Fluid cells per direction.
    pub cells: [u32; 3],
    /// Left jet elevation (30 dx), m.
    pub jet_left_elevation: f64,
    /// Right jet elevation (32 dx), m.
    pub jet_right_elevation: f64,
    /// Both jets' distance from the front face (10 dx), m.
    pub jet_depth: f64,
    /// EB variant: the square jet duct's edge, m.
    pub jet_duct_edge: f64,
    /// flow variant: wall cells carrying the flow-on-EB inflow.
    pub flow_jet_cells: u32,
    /// Edge of a fluid grid block, cells.
    pub grid_block: u32,
}

/// Table 2 and Sec. 3.4: the beads.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Particles {
    /// Diameter d_p, m.
    pub diameter: f64,
    /// Sphericity, -.
    pub sphericity: f64,
    /// Normal restitution coefficient, -.
    pub restitution: f64,
    /// Kinetic friction coefficient, -.
    pub friction: f64,
    /// Material density, kg/m^3.
    pub density: f64,
    /// Static bed height, m.
    pub static_bed_height: f64,
    /// Minimum fluidization velocity U_mf, m/s.
    pub u_mf: f64,
    /// The stated uncertainty (+-) of U_mf, m/s: the band of the calibration figure.
    pub u_mf_uncertainty: f64,
    /// Number of beads.
    pub count: u64,
    /// Linear spring constant k_n, N/m.
    pub spring_constant: f64,
    /// Collision time tau_coll, s.
    pub collision_time: f64,
    /// The particle time step rule (text).
    pub dt_particle: String,
    /// Gravitational acceleration, m/s^2.
    pub gravity: f64,
}

/// Sec. 3.5: the drag calibration.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DragCalibration {
    /// Wen-Yu's artificial sphericity in the drag diameter, -.
    pub wen_yu_sphericity: f64,
    /// Syamlal-O'Brien's calibrated c1, -.
    pub syamlal_c1: f64,
    /// The U_mf procedure (text).
    pub procedure: String,
    /// The fit of the tuning parameter (text).
    pub fit: String,
}

/// Table 3: both operating conditions.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Operating {
    /// Marginal fluidization (U/U_mf = 1.015).
    pub marginal: OperatingPoint,
    /// Slight fluidization (U/U_mf = 1.27).
    pub slight: OperatingPoint,
}

/// One operating condition, m/s.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperatingPoint {
    /// Superficial background gas velocity U, m/s.
    pub u: f64,
    /// Left jet velocity, m/s.
    pub jet_left: f64,
    /// Right jet velocity, m/s.
    pub jet_right: f64,
}

/// Sec. 3.5 and 4: run length, sampling and the metrics' settings.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSettings {
    /// Simulated time, s.
    pub simulated_time: f64,
    /// Start-up time discarded, s.
    pub discard_startup: f64,
    /// Front-face particle dump rate, Hz.
    pub front_dump_rate_hz: u32,
    /// The depth filter of the PIV analogue (text).
    pub front_depth_for_piv: String,
    /// Lab pressure sampling rate, Hz.
    pub pressure_sample_rate_hz: u32,
    /// Lab bubbling frequency, Hz.
    pub bubbling_frequency_hz: f64,
    /// Froude-number threshold of the penetration isoline, -.
    pub froude_threshold: f64,
    /// Elevation at which P_j is read, m.
    pub penetration_elevation: f64,
    /// Non-overlapping windows (x, y).
    pub windows_coarse: [u32; 2],
    /// Half-overlapping windows (x, y), used for statistics.
    pub windows_overlap: [u32; 2],
    /// The smoothing before the spectrum (text).
    pub smoothing: String,
    /// The spectrum's definition (text).
    pub spectrum: String,
    /// The segmentation of the lab records (text).
    pub segments: String,
}

/// Table 4 per condition and the sample-averaged PIV penetrations.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Results {
    /// Marginal fluidization.
    pub marginal: ConditionResults,
    /// Slight fluidization.
    pub slight: ConditionResults,
    /// Penetrations read off the sample-averaged Fr maps.
    pub sample_averaged_piv: SampleAveragedPiv,
}

/// Table 4 for one condition.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConditionResults {
    /// The lab's values with their 95 % CIs.
    pub experiment: Experiment,
    /// The paper's MFIX-Exa results per variant.
    pub mfix_exa: MfixExa,
}

/// The lab's Table 4 row: each value with its 95 % confidence half-width (`*_ci`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// Mean bed pressure drop, Pa.
    pub dp_mean: f64,
    /// Its 95 % CI half-width, Pa.
    pub dp_mean_ci: f64,
    /// Standard deviation of the bed pressure drop, Pa.
    pub dp_std: f64,
    /// Its 95 % CI half-width, Pa.
    pub dp_std_ci: f64,
    /// Left jet penetration P_jL, m.
    pub penetration_left: f64,
    /// Its 95 % CI half-width, m.
    pub penetration_left_ci: f64,
    /// Right jet penetration P_jR, m.
    pub penetration_right: f64,
    /// Its 95 % CI half-width, m.
    pub penetration_right_ci: f64,
    /// Mean front-face Froude number, -.
    pub fr_mean: f64,
    /// Its 95 % CI half-width, -.
    pub fr_mean_ci: f64,
}

/// The paper's MFIX-Exa rows, one per variant (jet BC x drag law).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MfixExa {
    /// EB jet ducts, calibrated Wen-Yu drag.
    #[serde(rename = "EB_WenYu")]
    pub eb_wen_yu: ModelRow,
    /// EB jet ducts, calibrated Syamlal-O'Brien drag.
    #[serde(rename = "EB_Syam")]
    pub eb_syam: ModelRow,
    /// Flow-on-EB jets, calibrated Wen-Yu drag.
    #[serde(rename = "flow_WenYu")]
    pub flow_wen_yu: ModelRow,
    /// Flow-on-EB jets, calibrated Syamlal-O'Brien drag.
    #[serde(rename = "flow_Syam")]
    pub flow_syam: ModelRow,
}

/// One simulation's Table 4 row; a penetration is absent where the jets merged below y = 8 cm.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelRow {
    /// Mean bed pressure drop, Pa.
    pub dp_mean: f64,
    /// Standard deviation of the bed pressure drop, Pa.
    pub dp_std: f64,
    /// Left jet penetration P_jL, m (absent: no value in the paper).
    pub penetration_left: Option<f64>,
    /// Right jet penetration P_jR, m (absent: no value in the paper).
    pub penetration_right: Option<f64>,
    /// Mean front-face Froude number, -.
    pub fr_mean: f64,
}

/// Penetrations read off the sample-averaged PIV Fr maps, per condition.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SampleAveragedPiv {
    /// Marginal fluidization.
    pub marginal: Penetrations,
    /// Slight fluidization.
    pub slight: Penetrations,
}

/// A pair of jet penetrations, m.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Penetrations {
    /// Left jet penetration, m.
    pub penetration_left: f64,
    /// Right jet penetration, m.
    pub penetration_right: f64,
}

/// The study's two operating conditions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Condition {
    /// U/U_mf = 1.015.
    Marginal,
    /// U/U_mf = 1.27.
    Slight,
}

impl Condition {
    /// Both, in the paper's order.
    pub const ALL: [Condition; 2] = [Condition::Marginal, Condition::Slight];

    /// The name used in the reference file and in run folder names.
    pub fn name(self) -> &'static str {
        match self {
            Condition::Marginal => "marginal",
            Condition::Slight => "slight",
        }
    }

    /// The condition called `name`, if any.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }
}

/// The paper's four model variants (jet boundary condition x calibrated drag law).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Variant {
    /// EB jet ducts, Wen-Yu drag.
    EbWenYu,
    /// EB jet ducts, Syamlal-O'Brien drag.
    EbSyam,
    /// Flow-on-EB jets, Wen-Yu drag.
    FlowWenYu,
    /// Flow-on-EB jets, Syamlal-O'Brien drag.
    FlowSyam,
}

impl Variant {
    /// All four, in the paper's order.
    pub const ALL: [Variant; 4] = [
        Variant::EbWenYu,
        Variant::EbSyam,
        Variant::FlowWenYu,
        Variant::FlowSyam,
    ];

    /// The name used in the reference file and in run folder names.
    pub fn name(self) -> &'static str {
        match self {
            Variant::EbWenYu => "EB_WenYu",
            Variant::EbSyam => "EB_Syam",
            Variant::FlowWenYu => "flow_WenYu",
            Variant::FlowSyam => "flow_Syam",
        }
    }

    /// The variant called `name`, if any.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|v| v.name() == name)
    }
}

impl Results {
    /// Table 4 of one condition.
    pub fn condition(&self, c: Condition) -> &ConditionResults {
        match c {
            Condition::Marginal => &self.marginal,
            Condition::Slight => &self.slight,
        }
    }
}

impl MfixExa {
    /// The MFIX-Exa row of one variant.
    pub fn variant(&self, v: Variant) -> &ModelRow {
        match v {
            Variant::EbWenYu => &self.eb_wen_yu,
            Variant::EbSyam => &self.eb_syam,
            Variant::FlowWenYu => &self.flow_wen_yu,
            Variant::FlowSyam => &self.flow_syam,
        }
    }
}

impl Reference {
    /// Parses reference TOML text; `origin` names it in errors.
    ///
    /// # Errors
    /// [`ReferenceError::Parse`] for an unknown, missing or mistyped key.
    pub fn parse(text: &str, origin: &str) -> Result<Self, ReferenceError> {
        toml::from_str(text).map_err(|e| ReferenceError::Parse {
            path: origin.to_string(),
            source: Box::new(e),
        })
    }

    /// Loads the reference file at `path` (the repository's `reference/jetbed.toml`).
    ///
    /// # Errors
    /// [`ReferenceError::Io`] when it cannot be read, [`ReferenceError::Parse`] when its
    /// structure differs from the fixed one.
    pub fn load(path: &Path) -> Result<Self, ReferenceError> {
        let text = std::fs::read_to_string(path).map_err(|source| ReferenceError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::parse(&text, &path.display().to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn real() -> Reference {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../reference/jetbed.toml");
        Reference::load(&path).unwrap()
    }

    // Transcription checks of the data file against the paper's Table 4 (exact decimal
    // literals: the parsed f64 must equal the same literal exactly).
    #[test]
    fn the_real_file_parses_with_the_papers_table_4_values() {
        let r = real();
        assert_eq!(r.results.marginal.experiment.dp_mean, 3563.3);
        assert_eq!(r.results.marginal.experiment.dp_mean_ci, 3.6);
        assert_eq!(r.results.slight.mfix_exa.eb_syam.dp_std, 714.4);
        assert_eq!(
            r.results.marginal.mfix_exa.flow_wen_yu.penetration_left,
            Some(0.1306)
        );
        let slight = &r.results.slight.mfix_exa;
        for v in [Variant::FlowWenYu, Variant::FlowSyam] {
            assert_eq!(slight.variant(v).penetration_left, None, "{}", v.name());
            assert_eq!(slight.variant(v).penetration_right, None, "{}", v.name());
        }
        assert_eq!(r.particles.count, 7_400_000);
        assert_eq!(r.model_geometry.cells, [192, 384, 96]);
    }

    #[test]
    fn an_unknown_key_is_an_error_naming_it() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../reference/jetbed.toml");
        let text = std::fs::read_to_string(path).unwrap();
        let bad = text.replace("dp_mean_ci = 3.6", "dp_mean_ci = 3.6\ndp_mean_cl = 3.6");
        let err = Reference::parse(&bad, "edited.toml")
            .unwrap_err()
            .to_string();
        assert!(err.contains("dp_mean_cl"), "{err}");
        assert!(err.contains("edited.toml"), "{err}");
        // an MFIX-Exa row is an inline table: it refuses unknown keys too
        let bad = text.replace("fr_mean = 1.591 }", "fr_mean = 1.591, fr_max = 2.0 }");
        let err = Reference::parse(&bad, "edited.toml")
            .unwrap_err()
            .to_string();
        assert!(err.contains("fr_max"), "{err}");
    }

    #[test]
    fn names_round_trip() {
        for v in Variant::ALL {
            assert_eq!(Variant::from_name(v.name()), Some(v));
        }
        for c in Condition::ALL {
            assert_eq!(Condition::from_name(c.name()), Some(c));
        }
        assert_eq!(Variant::from_name("EB_wenyu"), None);
    }
}
