//! Output writers: legacy binary VTK particle snapshots (ParaView opens them) and the CSV time
//! series of energies, overlaps, contact counts and wall forces.

use crate::sim::Simulation;
use crate::{DemError, Result};
use std::io::Write;
use std::path::Path;

/// Writes a legacy VTK POLYDATA file with positions (m), ids, diameters (m), velocities (m/s)
/// and angular velocities (rad/s), big-endian binary.
pub fn write_vtk(path: &Path, sim: &Simulation) -> Result<()> {
    let p = &sim.particles;
    let n = p.len();
    let mut b: Vec<u8> = Vec::with_capacity(n * 100 + 512);
    let _ = write!(
        b,
        "# vtk DataFile Version 3.0\njetbed particles step {} time {:.9e}\nBINARY\nDATASET POLYDATA\nPOINTS {n} double\n",
        sim.step, sim.time
    );
    for x in &p.position {
        for c in x {
            b.extend_from_slice(&c.to_be_bytes());
        }
    }
    let _ = write!(b, "\nVERTICES {n} {}\n", 2 * n);
    for i in 0..n as i32 {
        b.extend_from_slice(&1i32.to_be_bytes());
        b.extend_from_slice(&i.to_be_bytes());
    }
    let _ = write!(
        b,
        "\nPOINT_DATA {n}\nSCALARS id int 1\nLOOKUP_TABLE default\n"
    );
    for &id in &p.id {
        b.extend_from_slice(&(id as i32).to_be_bytes());
    }
    let _ = write!(b, "\nSCALARS diameter double 1\nLOOKUP_TABLE default\n");
    for &r in &p.radius {
        b.extend_from_slice(&(2.0 * r).to_be_bytes());
    }
    for (name, field) in [("velocity", &p.velocity), ("omega", &p.omega)] {
        let _ = write!(b, "\nVECTORS {name} double\n");
        for v in field.iter() {
            for c in v {
                b.extend_from_slice(&c.to_be_bytes());
            }
        }
    }
    b.push(b'\n');
    std::fs::write(path, b).map_err(|e| DemError::io(format!("writing {}", path.display()), e))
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
