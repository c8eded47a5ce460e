//! The jet bed a scene describes, as the front-face record needs it: the `jet_bed` wall's
//! width and position, and the one particle diameter.

use anyhow::{bail, Result};
use dem::insert::InsertSpec;
use dem::scene::WallSpec;
use dem::Scene;
use std::path::Path;

/// The bed of a scene, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BedGeometry {
    /// Bed width W (the `jet_bed` wall's `width`), m.
    pub width: f64,
    /// x of the bed's centre in the scene's frame, m (its left wall is at center_x - W/2).
    pub center_x: f64,
    /// Elevation of the distributor in the scene's frame, m.
    pub floor_y: f64,
    /// The particle diameter d_p of every insert block, m.
    pub particle_diameter: f64,
}

impl BedGeometry {
    /// Bed coordinates (x from the left wall, y from the distributor, z from the front face)
    /// of a scene position, m.
    pub fn bed_coordinates(&self, p: [f64; 3]) -> [f64; 3] {
        [
            p[0] - (self.center_x - 0.5 * self.width),
            p[1] - self.floor_y,
            p[2],
        ]
    }
}

/// The bed of `scene` (read from `path`, named in messages).
///
/// # Errors
/// When the scene has no `jet_bed` wall or several, no insert block, an insert block read from
/// a file (its diameter is not in the scene) or insert blocks of different diameters.
pub fn bed_geometry(scene: &Scene, path: &Path) -> Result<BedGeometry> {
    let beds: Vec<(f64, f64, f64)> = scene
        .walls
        .iter()
        .filter_map(|w| match w {
            WallSpec::JetBed {
                width,
                center_x,
                floor_y,
                ..
            } => Some((*width, *center_x, *floor_y)),
            _ => None,
        })
        .collect();
    let (width, center_x, floor_y) = match beds[..] {
        [b] => b,
        [] => bail!(
            "{}: no jet bed: the front-face analysis needs a [[walls]] entry with type = \"jet_bed\" (its `width` is the bed width W)",
            path.display()
        ),
        _ => bail!(
            "{}: {} jet_bed walls, the front-face analysis needs exactly one",
            path.display(),
            beds.len()
        ),
    };
    let mut diameters = Vec::new();
    for (k, ins) in scene.insert.iter().enumerate() {
        match ins {
            InsertSpec::Lattice { diameter, .. }
            | InsertSpec::Random { diameter, .. }
            | InsertSpec::Particle { diameter, .. } => diameters.push(*diameter),
            InsertSpec::File { path: file } => bail!(
                "{}: insert[{k}] reads {}: the particle diameter d_p is not in the scene",
                path.display(),
                file.display()
            ),
        }
    }
    let Some(&particle_diameter) = diameters.first() else {
        bail!(
            "{}: no [[insert]] block: the particle diameter d_p is missing",
            path.display()
        );
    };
    if let Some(other) = diameters.iter().find(|&&d| d != particle_diameter) {
        bail!(
            "{}: insert diameters {particle_diameter} m and {other} m differ: the Froude number needs one d_p (a monodisperse bed)",
            path.display()
        );
    }
    Ok(BedGeometry {
        width,
        center_x,
        floor_y,
        particle_diameter,
    })
}
