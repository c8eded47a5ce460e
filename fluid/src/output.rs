//! Field output (legacy VTK structured points, binary, which ParaView and VTK's own readers open)
//! and checkpoints that resume a run bit for bit.

use crate::error::{FluidError, Result};
use crate::solver::Solver;
use std::io::{Read, Write};
use std::path::Path;

fn io(p: &Path, e: std::io::Error) -> FluidError {
    FluidError::Io {
        path: p.display().to_string(),
        source: e,
    }
}

/// Writes `path` as a legacy binary VTK `STRUCTURED_POINTS` file with cell data: `p` (Pa),
/// `U` (m/s, interstitial), `grad_p` (Pa/m), `eps_g`, `kappa` (fluid volume fraction).
///
/// # Errors
/// [`FluidError::Io`] on a write failure.
pub fn write_vtk(s: &Solver, path: &Path) -> Result<()> {
    let g = &s.geom;
    let [nx, ny, nz] = g.counts;
    let n = g.n_cells();
    let mut buf: Vec<u8> = Vec::with_capacity(n * 8 * 12 + 1024);
    write!(
        buf,
        "# vtk DataFile Version 3.0\njetbed fluid t = {:.9e} s step {}\nBINARY\nDATASET STRUCTURED_POINTS\nDIMENSIONS {} {} {}\nORIGIN {} {} {}\nSPACING {} {} {}\nCELL_DATA {}\n",
        s.state.t, s.state.step, nx + 1, ny + 1, nz + 1, g.origin[0], g.origin[1], g.origin[2], g.dx, g.dx, g.dx, n
    )
    .map_err(|e| io(path, e))?;
    let scal = |buf: &mut Vec<u8>, name: &str, v: &[f64]| {
        buf.extend_from_slice(
            format!("SCALARS {name} double 1\nLOOKUP_TABLE default\n").as_bytes(),
        );
        for x in v {
            buf.extend_from_slice(&x.to_be_bytes());
        }
        buf.push(b'\n');
    };
    let vect = |buf: &mut Vec<u8>, name: &str, v: [&[f64]; 3]| {
        buf.extend_from_slice(format!("VECTORS {name} double\n").as_bytes());
        for c in 0..v[0].len() {
            for comp in v {
                buf.extend_from_slice(&comp[c].to_be_bytes());
            }
        }
        buf.push(b'\n');
    };
    scal(&mut buf, "p", &s.state.p);
    vect(&mut buf, "U", [&s.state.u[0], &s.state.u[1], &s.state.u[2]]);
    let gp = [
        s.pressure_gradient(0),
        s.pressure_gradient(1),
        s.pressure_gradient(2),
    ];
    vect(&mut buf, "grad_p", [&gp[0], &gp[1], &gp[2]]);
    scal(&mut buf, "eps_g", &s.state.eps);
    scal(&mut buf, "kappa", &g.kappa);
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d).map_err(|e| io(d, e))?;
    }
    std::fs::write(path, buf).map_err(|e| io(path, e))
}

/// The checkpoint's first bytes: 02 holds the last pressure increment after eps_g; a file of
/// 01 (without it) is read with a zero increment.
const MAGIC: &[u8; 8] = b"JBFLCK02";
/// The magic of the format before the pressure increment.
const MAGIC_01: &[u8; 8] = b"JBFLCK01";

/// Writes a checkpoint of the state (grid description, t, step, u, p, face velocities, eps_g,
/// the last pressure increment) to `path` atomically (a temporary file renamed into place).
///
/// # Errors
/// [`FluidError::Io`] on a write failure.
pub fn write_checkpoint(s: &Solver, path: &Path) -> Result<()> {
    let g = &s.geom;
    let st = &s.state;
    let mut b: Vec<u8> = Vec::new();
    b.extend_from_slice(MAGIC);
    for c in g.counts {
        b.extend_from_slice(&(c as u64).to_le_bytes());
    }
    for v in [g.dx, g.origin[0], g.origin[1], g.origin[2], st.t] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    b.extend_from_slice(&st.step.to_le_bytes());
    let arrays: [&[f64]; 9] = [
        &st.u[0], &st.u[1], &st.u[2], &st.p, &st.uf[0], &st.uf[1], &st.uf[2], &st.eps, &st.dp,
    ];
    for a in arrays {
        b.extend_from_slice(&(a.len() as u64).to_le_bytes());
        for v in a {
            b.extend_from_slice(&v.to_le_bytes());
        }
    }
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d).map_err(|e| io(d, e))?;
    }
    let tmp = path.with_extension("tmp");
    {
        let mut f = std::fs::File::create(&tmp).map_err(|e| io(&tmp, e))?;
        f.write_all(&b).map_err(|e| io(&tmp, e))?;
        f.sync_all().map_err(|e| io(&tmp, e))?;
    }
    std::fs::rename(&tmp, path).map_err(|e| io(path, e))
}

/// Loads a checkpoint into `s` (which must have been built from the same case).
///
/// # Errors
/// [`FluidError::Checkpoint`] for a file of another format or grid, or truncated;
/// [`FluidError::Io`] if unreadable.
pub fn read_checkpoint(s: &mut Solver, path: &Path) -> Result<()> {
    let bad = |d: String| FluidError::Checkpoint {
        path: path.display().to_string(),
        detail: d,
    };
    let mut b = vec![];
    std::fs::File::open(path)
        .and_then(|mut f| f.read_to_end(&mut b))
        .map_err(|e| io(path, e))?;
    let with_dp = match b.get(..8) {
        Some(m) if m == MAGIC => true,
        Some(m) if m == MAGIC_01 => false,
        _ => {
            return Err(bad(
                "not a jetbed fluid checkpoint (magic JBFLCK02 or JBFLCK01 missing)".into(),
            ))
        }
    };
    let mut pos = 8;
    let word = |pos: &mut usize| -> Result<[u8; 8]> {
        if *pos + 8 > b.len() {
            return Err(bad(format!("truncated at byte {}", *pos)));
        }
        let mut w = [0u8; 8];
        w.copy_from_slice(&b[*pos..*pos + 8]);
        *pos += 8;
        Ok(w)
    };
    let g = &s.geom;
    let mut counts = [0usize; 3];
    for c in counts.iter_mut() {
        *c = u64::from_le_bytes(word(&mut pos)?) as usize;
    }
    if counts != g.counts {
        return Err(bad(format!(
            "grid counts {:?}, this case has {:?}",
            counts, g.counts
        )));
    }
    let mut hdr = [0.0; 5];
    for h in hdr.iter_mut() {
        *h = f64::from_le_bytes(word(&mut pos)?);
    }
    let want = [g.dx, g.origin[0], g.origin[1], g.origin[2]];
    for a in 0..4 {
        if (hdr[a] - want[a]).abs() > 1e-12 * g.dx.max(want[a].abs()) {
            return Err(bad(format!(
                "grid dx/origin {:?}, this case has {:?}",
                &hdr[..4],
                want
            )));
        }
    }
    let step = u64::from_le_bytes(word(&mut pos)?);
    let st = &mut s.state;
    st.dp.iter_mut().for_each(|v| *v = 0.0);
    let targets: [&mut Vec<f64>; 9] = {
        let [u0, u1, u2] = &mut st.u;
        let [f0, f1, f2] = &mut st.uf;
        [u0, u1, u2, &mut st.p, f0, f1, f2, &mut st.eps, &mut st.dp]
    };
    for t in targets.into_iter().take(if with_dp { 9 } else { 8 }) {
        let len = u64::from_le_bytes(word(&mut pos)?) as usize;
        if len != t.len() {
            return Err(bad(format!("array of {len} values, expected {}", t.len())));
        }
        for v in t.iter_mut() {
            *v = f64::from_le_bytes(word(&mut pos)?);
        }
    }
    st.t = hdr[4];
    st.step = step;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::{CaseSolver, FluidCase};
    use crate::solver::ParticleFields;

    /// A small box column after two steps of gas at 0.5 m/s through a bed of eps_g = 0.6.
    fn stepped() -> Solver {
        let c = FluidCase::from_str(
            "[fluid]\nsuperficial_velocity = 0.5\nend_time = 1.0\ndt = 1e-3\n[fluid.grid]\n\
             origin = [0.0, 0.0, 0.0]\ndx = 0.01\ncells = [2, 6, 2]\n[fluid.geometry]\nkind = \"box\"\n",
        )
        .unwrap();
        let mut s = c.build().unwrap();
        let n = s.geom.n_cells();
        let (e, b, u) = (vec![0.6; n], vec![50.0; n], vec![0.0; n]);
        let pf = ParticleFields {
            eps_g: &e,
            beta: &b,
            beta_up: [&u, &u, &u],
        };
        s.set_eps(&e).unwrap();
        for _ in 0..2 {
            s.step(1e-3, &pf).unwrap();
        }
        s
    }

    #[test]
    fn a_checkpoint_holds_the_pressure_increment_and_reads_the_older_format() {
        let dir = std::env::temp_dir().join(format!("fluid_ckpt_{}", std::process::id()));
        let path = dir.join("c.bin");
        let s = stepped();
        assert!(
            s.state.dp.iter().any(|v| *v != 0.0),
            "the steps left an increment"
        );
        write_checkpoint(&s, &path).unwrap();
        let mut r = stepped();
        r.state.dp.iter_mut().for_each(|v| *v = 1.0);
        read_checkpoint(&mut r, &path).unwrap();
        assert_eq!(r.state.dp, s.state.dp);
        assert_eq!(r.state.p, s.state.p);
        // the format before the increment: magic 01, no last array; read with dp = 0
        let mut old = std::fs::read(&path).unwrap();
        old.truncate(old.len() - 8 * (1 + s.state.dp.len()));
        old[..8].copy_from_slice(MAGIC_01);
        std::fs::write(&path, &old).unwrap();
        read_checkpoint(&mut r, &path).unwrap();
        assert!(r.state.dp.iter().all(|v| *v == 0.0));
        assert_eq!(r.state.u, s.state.u);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
