//! `[coupling]`: the settings of a coupled run that both sides share (drag law, kernel,
//! checkpoint cadence, the front-face record).

use crate::error::{field, positive, Result};
pub use coupling::{DragLaw, Kernel};
use serde::{Deserialize, Serialize};

/// Fluid steps between the checkpoints of a coupled run when `coupling.checkpoint_every` is
/// absent (both sides checkpoint at the same steps).
pub const DEFAULT_COUPLED_CHECKPOINT_EVERY: u64 = 100;

fn default_kernel() -> Kernel {
    Kernel::Trilinear
}
fn default_max_solid() -> f64 {
    0.7
}
fn default_cp() -> u64 {
    DEFAULT_COUPLED_CHECKPOINT_EVERY
}
fn default_rate() -> f64 {
    1000.0
}
fn default_depth() -> f64 {
    10.0
}

/// `[coupling]` of a coupled scene.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CouplingSection {
    /// Drag law, e.g. `drag = { WenYu = { sphericity = 1.167 } }` (the coupling crate's names).
    pub drag: DragLaw,
    /// Deposition and interpolation kernel (default trilinear).
    #[serde(default = "default_kernel")]
    pub kernel: Kernel,
    /// Largest solid fraction per cell before redistribution (dimensionless, (0, 1); default 0.7).
    #[serde(default = "default_max_solid")]
    pub max_solid_fraction: f64,
    /// Fluid steps between checkpoints of both sides (>= 1; default
    /// [`DEFAULT_COUPLED_CHECKPOINT_EVERY`]).
    #[serde(default = "default_cp")]
    pub checkpoint_every: u64,
    /// The front-face particle record (`front.bin`; absent: none is written).
    #[serde(default)]
    pub front_record: Option<FrontRecordSection>,
}

/// `[coupling.front_record]`: what to record.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FrontRecordSection {
    /// Frames per simulated second, Hz (default 1000, the camera's rate; > 0).
    #[serde(default = "default_rate")]
    pub rate_hz: f64,
    /// Particles with z_p < depth d_p are written, particle diameters (default 10; > 0).
    #[serde(default = "default_depth")]
    pub depth: f64,
}

impl CouplingSection {
    /// Checks the drag law's parameters and the ranges above.
    ///
    /// # Errors
    /// [`crate::SceneError::Field`] naming the key.
    pub fn validate(&self) -> Result<()> {
        self.drag
            .validate()
            .map_err(|e| field("coupling.drag", format!("{:?}", self.drag), e.to_string()))?;
        if let Kernel::Cube { half_width_factor } = self.kernel {
            positive("coupling.kernel.Cube.half_width_factor", half_width_factor)?;
        }
        if !(self.max_solid_fraction > 0.0 && self.max_solid_fraction < 1.0) {
            return Err(field(
                "coupling.max_solid_fraction",
                self.max_solid_fraction,
                "(0, 1)",
            ));
        }
        if self.checkpoint_every == 0 {
            return Err(field("coupling.checkpoint_every", 0, ">= 1 (fluid steps)"));
        }
        if let Some(f) = &self.front_record {
            positive("coupling.front_record.rate_hz (Hz)", f.rate_hz)?;
            positive("coupling.front_record.depth (particle diameters)", f.depth)?;
        }
        Ok(())
    }
}
