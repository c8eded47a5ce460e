//! Reading LIGGGHTS dump files (per-atom frames) and thermo rows of its logs.

use super::*;

/// Final particle state from a `write_dump` file.
pub(crate) struct DumpAtom {
    pub(crate) radius: f64,
    pub(crate) x: Vec3,
    pub(crate) v: Vec3,
    pub(crate) w: Vec3,
}

/// Atoms of one dump frame by id.
pub(crate) type Frame = std::collections::BTreeMap<u32, DumpAtom>;

/// The last frame of a `write_dump` file.
pub(crate) fn read_dump(path: &Path) -> Result<Frame> {
    read_frames(path)?
        .pop()
        .map(|(_, f)| f)
        .with_context(|| format!("no frame in {}", path.display()))
}

/// All frames (time step, atoms) of a custom dump `id radius x y z vx vy vz omegax omegay omegaz`.
pub(crate) fn read_frames(path: &Path) -> Result<Vec<(u64, Frame)>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}", path.display()))?;
    let mut frames: Vec<(u64, Frame)> = Vec::new();
    let mut in_atoms = false;
    let mut lines = text.lines();
    while let Some(line) = lines.next() {
        if line.starts_with("ITEM: TIMESTEP") {
            let step = lines
                .next()
                .and_then(|l| l.trim().parse().ok())
                .with_context(|| format!("time step after `{line}` in {}", path.display()))?;
            frames.push((step, Frame::new()));
            in_atoms = false;
            continue;
        }
        if line.starts_with("ITEM: ATOMS") {
            in_atoms = true;
            continue;
        }
        if line.starts_with("ITEM:") {
            in_atoms = false;
            continue;
        }
        if !in_atoms {
            continue;
        }
        let out = &mut frames
            .last_mut()
            .with_context(|| format!("atoms before a time step in {}", path.display()))?
            .1;
        let f: Vec<f64> = line
            .split_whitespace()
            .map(|w| w.parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .with_context(|| format!("dump line `{line}`"))?;
        ensure!(f.len() == 11, "dump line `{line}`");
        out.insert(
            f[0] as u32,
            DumpAtom {
                radius: f[1],
                x: [f[2], f[3], f[4]],
                v: [f[5], f[6], f[7]],
                w: [f[8], f[9], f[10]],
            },
        );
    }
    Ok(frames)
}

/// Thermo rows (step first) of a LIGGGHTS log with `ncol` columns.
pub(crate) fn thermo_rows(log: &str, ncol: usize) -> Vec<Vec<f64>> {
    log.lines()
        .filter_map(|l| {
            let v: Option<Vec<f64>> = l.split_whitespace().map(|w| w.parse().ok()).collect();
            v.filter(|v| v.len() == ncol)
        })
        .collect()
}
