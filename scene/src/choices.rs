//! One enum per model choice of a scene, shared by the scene's serde schema and, where the
//! command line offers the same choice, clap (`ValueEnum`). The spellings are the scene files'
//! (snake_case, except the OpenFOAM-named ones kept as OpenFOAM writes them).

use clap::ValueEnum;
use serde::{Deserialize, Serialize};

/// Which fluid solver runs the gas of a scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, ValueEnum, Default)]
#[serde(rename_all = "snake_case")]
pub enum FluidSide {
    /// The Rust-native solver (`fluid/`).
    #[default]
    Native,
    /// OpenFOAM's `jetbedFoam` (`openfoam_case/`).
    Openfoam,
}

impl std::fmt::Display for FluidSide {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            FluidSide::Native => "native",
            FluidSide::Openfoam => "openfoam",
        })
    }
}

/// `fluid.geometry.kind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GeometryKind {
    /// Box column (no embedded boundary).
    Box,
    /// The semicircular jet bed.
    JetBed,
}

/// `fluid.geometry.side_walls` of a box column (OpenFOAM's names).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, Default)]
pub enum SideWalls {
    /// No-slip.
    #[serde(rename = "noSlip")]
    #[default]
    NoSlip,
    /// Free slip.
    #[serde(rename = "slip")]
    Slip,
}

/// `fluid.geometry.y_ends` of a box column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum YEnds {
    /// Uniform superficial inflow at y = 0, pressure outlet at the top (the default).
    #[default]
    InflowOutlet,
    /// Periodic: the top joined to the bottom (no inflow, no hydrostatic head; for verification
    /// fields such as the Taylor-Green vortex).
    Periodic,
}

/// `fluid.jets.model` (the paper's names; also `generate_case.py --jets`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, ValueEnum)]
pub enum JetModel {
    /// Ducts in the geometry, inflow window at their far ends.
    #[serde(rename = "EB")]
    #[value(name = "EB")]
    Eb,
    /// Inflow through the bed-wall faces at the jet position.
    #[serde(rename = "flow")]
    Flow,
    /// No jets.
    #[serde(rename = "none")]
    None,
}

/// `fluid.native.advection`: the native solver's advection scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, ValueEnum, Default)]
#[serde(rename_all = "snake_case")]
pub enum AdvectionScheme {
    /// Second-order limited MUSCL with Heun's method (the default).
    #[default]
    Tvd,
    /// First-order upwind, forward Euler.
    Upwind,
}

/// `fluid.native.limiter`: the slope limiter of the TVD scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, ValueEnum, Default)]
#[serde(rename_all = "snake_case")]
pub enum LimiterChoice {
    /// van Leer (the default).
    #[default]
    VanLeer,
    /// Koren.
    Koren,
    /// minmod.
    Minmod,
}

/// `fluid.native.viscous`: how the native solver treats the viscous term.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, ValueEnum, Default)]
#[serde(rename_all = "snake_case")]
pub enum ViscousChoice {
    /// Implicit at low cell Reynolds number, explicit otherwise (the default).
    #[default]
    Auto,
    /// Always explicit.
    Explicit,
    /// Always implicit.
    Implicit,
}

/// A drag law with one tuning parameter, as `jetbed calibrate --law` names it: the paper's
/// calibration moves Wen-Yu's drag-diameter sphericity or Syamlal-O'Brien's c1 (with
/// d1 = 1.28 + ln c1 / ln 0.85).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, ValueEnum)]
#[serde(rename_all = "snake_case")]
#[value(rename_all = "snake_case")]
pub enum TunedLaw {
    /// Wen-Yu; the parameter is the sphericity psi in the drag diameter psi d_p (-).
    WenYu,
    /// Syamlal-O'Brien; the parameter is c1 (-), d1 follows from it.
    SyamlalObrien,
}

impl TunedLaw {
    /// The law's name as the command line spells it.
    pub fn name(self) -> &'static str {
        match self {
            TunedLaw::WenYu => "wen_yu",
            TunedLaw::SyamlalObrien => "syamlal_obrien",
        }
    }

    /// The tuning parameter's name and unit, for messages and axis labels.
    pub fn param_label(self) -> &'static str {
        match self {
            TunedLaw::WenYu => "Wen-Yu drag-diameter sphericity psi (-)",
            TunedLaw::SyamlalObrien => "Syamlal-O'Brien c1 (-), d1 = 1.28 + ln c1 / ln 0.85",
        }
    }

    /// The drag law with the parameter `p` (d1 of Syamlal-O'Brien left to its default).
    pub fn drag(self, p: f64) -> coupling::drag::DragLaw {
        match self {
            TunedLaw::WenYu => coupling::drag::DragLaw::WenYu { sphericity: p },
            TunedLaw::SyamlalObrien => coupling::drag::DragLaw::SyamlalOBrien { c1: p, d1: None },
        }
    }

    /// Four values about the paper's calibrated value, the scan `jetbed calibrate` runs when
    /// none are given (the paper ran four per law).
    pub fn default_values(self) -> [f64; 4] {
        match self {
            TunedLaw::WenYu => [1.0, 1.1, 1.2, 1.3],
            TunedLaw::SyamlalObrien => [0.40, 0.45, 0.50, 0.55],
        }
    }
}
