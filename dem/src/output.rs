//! Output writers: legacy binary VTK particle snapshots (ParaView opens them) and the CSV time
//! series of energies, overlaps, contact counts and wall forces.

use crate::sim::Simulation;
use crate::{DemError, Result};
use std::io::Write;
use std::path::Path;

/// Writes a legacy VTK POLYDATA file with positions (m), ids, diameters (m), velocities (m/s)
/// and angular velocities (rad/s), big-endian binary. Streamed through a buffer: a snapshot of
/// 7.4M beads is 0.74 GB, which is never held in memory.
pub fn write_vtk(path: &Path, sim: &Simulation) -> Result<()> {
    let io = |e| DemError::io(format!("writing {}", path.display()), e);
    let f = std::fs::File::create(path).map_err(io)?;
    let mut b = std::io::BufWriter::with_capacity(1 << 20, f);
    write_vtk_to(&mut b, sim).map_err(io)?;
    b.flush().map_err(io)
}

/// The point arrays of a VTK snapshot, in the file's order ([`VTK_ARRAYS`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VtkArray {
    /// Centres, m (the POINTS).
    Positions,
    /// Particle ids.
    Ids,
    /// Diameters, m.
    Diameters,
    /// Velocities, m/s.
    Velocities,
    /// Angular velocities, rad/s.
    AngularVelocities,
}

/// Every array of a snapshot in the order the file holds them.
pub const VTK_ARRAYS: [VtkArray; 5] = [
    VtkArray::Positions,
    VtkArray::Ids,
    VtkArray::Diameters,
    VtkArray::Velocities,
    VtkArray::AngularVelocities,
];

/// The header of a snapshot of `n` particles at `step` and `time` (s): what precedes the
/// positions' values. A snapshot is the header, then for each of [`VTK_ARRAYS`] its
/// [`vtk_array_start`] and the values of every particle ([`vtk_array_bytes`], which several
/// writers may give piece by piece: the ranks of a run on MPI), then [`vtk_end`].
pub fn vtk_begin(b: &mut impl Write, step: u64, time: f64, n: usize) -> std::io::Result<()> {
    write!(
        b,
        "# vtk DataFile Version 3.0\njetbed particles step {step} time {time:.9e}\nBINARY\nDATASET POLYDATA\nPOINTS {n} double\n"
    )
}

/// What precedes the values of `array` in a snapshot of `n` particles (after the previous
/// array's values): before the ids, the vertices (one per point) and the field header.
pub fn vtk_array_start(b: &mut impl Write, array: VtkArray, n: usize) -> std::io::Result<()> {
    match array {
        VtkArray::Positions => Ok(()),
        VtkArray::Ids => {
            write!(b, "\nVERTICES {n} {}\n", 2 * n)?;
            for i in 0..n as i32 {
                b.write_all(&1i32.to_be_bytes())?;
                b.write_all(&i.to_be_bytes())?;
            }
            // FIELD data: every reader (ParaView, VTK's default legacy reader) loads all four
            // arrays.
            write!(b, "\nPOINT_DATA {n}\nFIELD attributes 4\nid 1 {n} int\n")
        }
        VtkArray::Diameters => write!(b, "\ndiameter 1 {n} double\n"),
        VtkArray::Velocities => write!(b, "\nvelocity 3 {n} double\n"),
        VtkArray::AngularVelocities => write!(b, "\nomega 3 {n} double\n"),
    }
}

/// The values of `array` of the particles of `p` at `indices`, in that order, as the file
/// holds them (big-endian), appended to `out`.
pub fn vtk_array_bytes(
    p: &crate::particles::Particles,
    array: VtkArray,
    indices: impl Iterator<Item = usize>,
    out: &mut Vec<u8>,
) {
    for i in indices {
        match array {
            VtkArray::Ids => out.extend_from_slice(&(p.id[i] as i32).to_be_bytes()),
            VtkArray::Diameters => out.extend_from_slice(&(2.0 * p.radius[i]).to_be_bytes()),
            VtkArray::Positions | VtkArray::Velocities | VtkArray::AngularVelocities => {
                let v = match array {
                    VtkArray::Positions => p.position[i],
                    VtkArray::Velocities => p.velocity[i],
                    _ => p.omega[i],
                };
                for c in v {
                    out.extend_from_slice(&c.to_be_bytes());
                }
            }
        }
    }
}

/// The end of a snapshot.
pub fn vtk_end(b: &mut impl Write) -> std::io::Result<()> {
    b.write_all(b"\n")
}

/// The VTK snapshot of [`write_vtk`] into `b`, one array at a time (a chunk of particles'
/// values in memory, never the whole file).
fn write_vtk_to(b: &mut impl Write, sim: &Simulation) -> std::io::Result<()> {
    let p = &sim.particles;
    let n = p.len();
    vtk_begin(b, sim.step, sim.time, n)?;
    let mut bytes = Vec::new();
    for array in VTK_ARRAYS {
        vtk_array_start(b, array, n)?;
        for lo in (0..n).step_by(1 << 16) {
            bytes.clear();
            let hi = (lo + (1 << 16)).min(n);
            vtk_array_bytes(p, array, lo..hi, &mut bytes);
            b.write_all(&bytes)?;
        }
    }
    vtk_end(b)
}

/// Header of the CSV time series for the run's walls.
pub fn csv_header(sim: &Simulation) -> String {
    let mut h = String::from(
        "time,step,ke_translational,ke_rotational,potential,elastic,max_overlap_ratio,pair_contacts,wall_contacts",
    );
    for w in &sim.walls {
        for c in ["fx", "fy", "fz"] {
            h.push_str(&format!(",wall_{}_{c}", w.name));
        }
    }
    h
}

/// One CSV row of the current state (SI units: s, J, N).
pub fn csv_row(sim: &Simulation) -> String {
    let s = &sim.stats;
    let mut r = format!(
        "{:.9e},{},{:.9e},{:.9e},{:.9e},{:.9e},{:.6e},{},{}",
        sim.time,
        sim.step,
        s.kinetic_translational,
        s.kinetic_rotational,
        s.potential,
        s.elastic,
        s.max_overlap_ratio,
        s.pair_contacts,
        s.wall_contacts
    );
    for f in &s.wall_force {
        r.push_str(&format!(",{:.9e},{:.9e},{:.9e}", f[0], f[1], f[2]));
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reads the file back the way a legacy-VTK reader does (header lines, block keywords,
    /// big-endian values) and checks the positions round-trip.
    #[test]
    fn vtk_file_has_the_legacy_layout_and_round_trips() {
        let scene = crate::Scene::from_str(
            r#"
name = "vtk"
[simulation]
duration = 1.0
[contact]
law = "spring_dashpot"
spring_constant = 1e5
restitution = 0.9
friction = 0.0
[[insert]]
type = "particle"
position = [0.1, 0.2, 0.3]
velocity = [1.0, 2.0, 3.0]
diameter = 0.002
density = 2000.0
[[insert]]
type = "particle"
position = [0.5, 0.2, 0.3]
diameter = 0.003
density = 2000.0
"#,
            "vtk",
        )
        .unwrap();
        let sim = scene.build().unwrap();
        let path = std::env::temp_dir().join(format!("vtk_test_{}.vtk", std::process::id()));
        write_vtk(&path, &sim).unwrap();
        let b = std::fs::read(&path).unwrap();
        std::fs::remove_file(&path).ok();
        let mut pos = 0;
        let mut line = || {
            let end = pos + b[pos..].iter().position(|&c| c == b'\n').unwrap();
            let l = String::from_utf8(b[pos..end].to_vec()).unwrap();
            pos = end + 1;
            l
        };
        assert_eq!(line(), "# vtk DataFile Version 3.0");
        line();
        assert_eq!(line(), "BINARY");
        assert_eq!(line(), "DATASET POLYDATA");
        assert_eq!(line(), "POINTS 2 double");
        let f64_at = |at: usize| f64::from_be_bytes(b[at..at + 8].try_into().unwrap());
        let first = sim.particles.id.iter().position(|&i| i == 1).unwrap();
        let p0 = pos + first * 24;
        assert_eq!(
            [f64_at(p0), f64_at(p0 + 8), f64_at(p0 + 16)],
            [0.1, 0.2, 0.3]
        );
        let text = String::from_utf8_lossy(&b);
        for key in [
            "VERTICES 2 4",
            "POINT_DATA 2",
            "FIELD attributes 4",
            "id 1 2 int",
            "diameter 1 2 double",
            "velocity 3 2 double",
            "omega 3 2 double",
        ] {
            assert!(text.contains(key), "missing `{key}`");
        }
    }
}
