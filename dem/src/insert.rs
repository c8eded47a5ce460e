//! Particle insertion: lattices (hexagonal close packed, simple cubic) filling a region cut by
//! the walls' level sets, random non-overlapping fill, single particles, and LIGGGHTS data files.

use crate::particles::{ParticleInit, Particles};
use crate::scene::{finite_vec, ordered_corners, positive};
use crate::vec3::*;
use crate::wall::Wall;
use crate::{DemError, Result};
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Lattice kinds.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum LatticeKind {
    /// Hexagonal close packed: layers normal to y (solid fraction 0.7405 at contact spacing).
    Hcp,
    /// Simple cubic (solid fraction 0.5236 at contact spacing).
    Cubic,
}

/// `[[insert]]`: one insertion block, by `type`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum InsertSpec {
    /// Lattice sites inside [lo, hi] and inside every wall, lowest y first, up to `count`.
    Lattice {
        /// Lattice kind.
        lattice: LatticeKind,
        /// Particle diameter, m.
        diameter: f64,
        /// Particle density, kg/m^3.
        density: f64,
        /// Number of particles (default: every site).
        count: Option<usize>,
        /// Region lower corner, m.
        lo: Vec3,
        /// Region upper corner, m.
        hi: Vec3,
        /// Centre distance / diameter (>= 0.95, default 1.001; below 1 starts with overlaps).
        spacing: Option<f64>,
        /// Initial velocity, m/s (default 0).
        velocity: Option<Vec3>,
    },
    /// Random sequential addition without overlap inside [lo, hi] and inside every wall.
    Random {
        /// Particle diameter, m.
        diameter: f64,
        /// Particle density, kg/m^3.
        density: f64,
        /// Number of particles.
        count: usize,
        /// Region lower corner, m.
        lo: Vec3,
        /// Region upper corner, m.
        hi: Vec3,
        /// Seed of the ChaCha8 generator (reproducible fills).
        #[serde(default)]
        seed: u64,
        /// Initial velocity, m/s (default 0).
        velocity: Option<Vec3>,
    },
    /// One particle.
    Particle {
        /// Centre, m.
        position: Vec3,
        /// Velocity, m/s (default 0).
        velocity: Option<Vec3>,
        /// Angular velocity, rad/s (default 0).
        omega: Option<Vec3>,
        /// Diameter, m.
        diameter: f64,
        /// Density, kg/m^3.
        density: f64,
    },
    /// A LIGGGHTS data file (atom_style sphere/granular: `id type diameter density x y z`,
    /// optional Velocities section `id vx vy vz wx wy wz`).
    File {
        /// Path, relative to the scene file.
        path: PathBuf,
    },
}

impl InsertSpec {
    pub(crate) fn resolve_paths(&mut self, base: &Path) {
        if let InsertSpec::File { path } = self {
            if path.is_relative() {
                *path = base.join(&*path);
            }
        }
    }

    /// Checks the block's values; `field` is its scene path (e.g. `insert[0]`).
    pub fn validate(&self, field: &str) -> Result<()> {
        let region = |lo: &Vec3, hi: &Vec3| -> Result<()> {
            finite_vec(&format!("{field}.lo"), *lo)?;
            finite_vec(&format!("{field}.hi"), *hi)?;
            ordered_corners(field, *lo, *hi)
        };
        match self {
            InsertSpec::Lattice {
                diameter,
                density,
                lo,
                hi,
                spacing,
                count,
                velocity,
                ..
            } => {
                positive(&format!("{field}.diameter"), *diameter)?;
                positive(&format!("{field}.density"), *density)?;
                region(lo, hi)?;
                if let Some(s) = spacing {
                    if !(s.is_finite() && *s >= 0.95) {
                        return Err(DemError::field(
                            format!("{field}.spacing"),
                            s,
                            ">= 0.95 (diameters; below 1 the lattice starts compressed, 0.95 keeps initial overlaps at 5% of a diameter)",
                        ));
                    }
                }
                if *count == Some(0) {
                    return Err(DemError::field(format!("{field}.count"), 0, ">= 1"));
                }
                if let Some(v) = velocity {
                    finite_vec(&format!("{field}.velocity"), *v)?;
                }
            }
            InsertSpec::Random {
                diameter,
                density,
                count,
                lo,
                hi,
                velocity,
                ..
            } => {
                positive(&format!("{field}.diameter"), *diameter)?;
                positive(&format!("{field}.density"), *density)?;
                region(lo, hi)?;
                if *count == 0 {
                    return Err(DemError::field(format!("{field}.count"), 0, ">= 1"));
                }
                if let Some(v) = velocity {
                    finite_vec(&format!("{field}.velocity"), *v)?;
                }
            }
            InsertSpec::Particle {
                position,
                velocity,
                omega,
                diameter,
                density,
            } => {
                finite_vec(&format!("{field}.position"), *position)?;
                finite_vec(&format!("{field}.velocity"), velocity.unwrap_or_default())?;
                finite_vec(&format!("{field}.omega"), omega.unwrap_or_default())?;
                positive(&format!("{field}.diameter"), *diameter)?;
                positive(&format!("{field}.density"), *density)?;
            }
            InsertSpec::File { .. } => {}
        }
        Ok(())
    }
}

/// Runs every insertion block in order; ids are 1-based and consecutive unless a file gives them.
pub fn insert_all(specs: &[InsertSpec], walls: &[Wall]) -> Result<Particles> {
    let mut p = Particles::default();
    for q in &inserted(specs, walls)? {
        p.push(q);
    }
    Ok(p)
}

/// The particles every insertion block places, in order, before they become a state (96 B a
/// particle): [`insert_all`] without the state, for a start that keeps only a part of them
/// (or [`each_inserted`], which holds none of them).
pub fn inserted(specs: &[InsertSpec], walls: &[Wall]) -> Result<Vec<ParticleInit>> {
    // the blocks' stated counts: the list is allocated once where they are all known
    let hint: usize = specs
        .iter()
        .map(|s| match s {
            InsertSpec::Lattice { count, .. } => count.unwrap_or(0),
            InsertSpec::Random { count, .. } => *count,
            InsertSpec::Particle { .. } => 1,
            InsertSpec::File { .. } => 0,
        })
        .sum();
    let mut all = Vec::with_capacity(hint);
    each_inserted(specs, walls, |q| all.push(*q))?;
    Ok(all)
}

/// What a start needs to know of the whole insertion besides its particles: their number and
/// the bounds that set the run's time step and neighbour skin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InsertionBounds {
    /// Particles inserted.
    pub count: usize,
    /// The two smallest particle masses, kg (both the one mass of a single particle), with
    /// the arithmetic of [`Particles::push`].
    pub lightest: [f64; 2],
    /// The largest particle radius, m.
    pub max_radius: f64,
}

impl InsertionBounds {
    /// The bounds of the particles `all`.
    pub fn of(all: &[ParticleInit]) -> Self {
        let mut b = Self::empty();
        for q in all {
            b.add(q);
        }
        b
    }

    fn empty() -> Self {
        InsertionBounds {
            count: 0,
            lightest: [f64::INFINITY; 2],
            max_radius: 0.0,
        }
    }

    fn add(&mut self, q: &ParticleInit) {
        let m = q.density * crate::particles::sphere_volume(0.5 * q.diameter);
        if m < self.lightest[0] {
            self.lightest = [m, self.lightest[0]];
        } else if m < self.lightest[1] {
            self.lightest[1] = m;
        }
        self.max_radius = self.max_radius.max(0.5 * q.diameter);
        self.count += 1;
    }

    /// The two lightest masses of a run (kg): a single particle pairs with its own mass.
    pub fn lightest_pair(&self) -> [f64; 2] {
        match self.count {
            1 => [self.lightest[0]; 2],
            _ => self.lightest,
        }
    }
}

/// Hands every particle the insertion blocks place to `f`, one at a time, in the order and with
/// the ids of [`inserted`], without holding them: lattice sites are generated as they are
/// handed on; only where a random block follows are the earlier blocks' particles kept (it
/// places its particles clear of them), and a data file is read whole. Returns the
/// insertion's [`InsertionBounds`]. Ids are 1-based and consecutive unless a file gives them.
///
/// # Errors
/// A block that cannot place its particles (naming it), a data file that cannot be read, and
/// an id given twice.
pub fn each_inserted(
    specs: &[InsertSpec],
    walls: &[Wall],
    mut f: impl FnMut(&ParticleInit),
) -> Result<InsertionBounds> {
    let last_random = specs
        .iter()
        .rposition(|s| matches!(s, InsertSpec::Random { .. }));
    let any_file = specs.iter().any(|s| matches!(s, InsertSpec::File { .. }));
    // the particles a later random block must avoid
    let mut earlier: Vec<ParticleInit> = Vec::new();
    // every id, where a file may repeat one
    let mut ids: Vec<u32> = Vec::new();
    let mut bounds = InsertionBounds::empty();
    let mut max_id = 0u32;
    for (k, spec) in specs.iter().enumerate() {
        let which = format!("insert[{k}]");
        let next_id = max_id + 1;
        let keep = last_random.is_some_and(|r| k < r);
        // a random block's sites, placed clear of the earlier blocks' particles
        let random_sites = match spec {
            InsertSpec::Random {
                diameter,
                count,
                lo,
                hi,
                seed,
                ..
            } => Some(
                random_fill(*diameter, *count, *lo, *hi, *seed, walls, &earlier).map_err(
                    |message| DemError::Insertion {
                        which: which.clone(),
                        message,
                    },
                )?,
            ),
            _ => None,
        };
        let mut emit = |q: ParticleInit| {
            max_id = max_id.max(q.id);
            bounds.add(&q);
            if any_file {
                ids.push(q.id);
            }
            if keep {
                earlier.push(q);
            }
            f(&q);
        };
        let with_id = |mut q: ParticleInit, n: usize| {
            q.id = next_id + n as u32;
            q
        };
        match spec {
            InsertSpec::Lattice {
                lattice,
                diameter,
                density,
                count,
                lo,
                hi,
                spacing,
                velocity,
            } => {
                let v = velocity.unwrap_or_default();
                let mut n = 0;
                each_lattice_site(
                    *lattice,
                    *diameter * spacing.unwrap_or(1.001),
                    0.5 * diameter,
                    *lo,
                    *hi,
                    walls,
                    |x| {
                        if count.is_some_and(|want| n >= want) {
                            return false;
                        }
                        emit(with_id(init(x, v, *diameter, *density), n));
                        n += 1;
                        true
                    },
                );
                if let Some(want) = count.filter(|&want| n < want) {
                    return Err(DemError::Insertion {
                        which,
                        message: format!(
                            "the region holds only {n} lattice sites, {want} requested: enlarge \
                             lo/hi or lower the spacing"
                        ),
                    });
                }
            }
            InsertSpec::Random {
                diameter,
                density,
                velocity,
                ..
            } => {
                let v = velocity.unwrap_or_default();
                for (n, x) in random_sites.into_iter().flatten().enumerate() {
                    emit(with_id(init(x, v, *diameter, *density), n));
                }
            }
            InsertSpec::Particle {
                position,
                velocity,
                omega,
                diameter,
                density,
            } => emit(with_id(
                ParticleInit {
                    id: 0,
                    position: *position,
                    velocity: velocity.unwrap_or_default(),
                    omega: omega.unwrap_or_default(),
                    diameter: *diameter,
                    density: *density,
                },
                0,
            )),
            InsertSpec::File { path } => {
                for q in read_liggghts_data(path)? {
                    emit(q);
                }
            }
        }
    }
    ids.sort_unstable();
    if let Some(w) = ids.windows(2).find(|w| w[0] == w[1]) {
        return Err(DemError::field(
            "insert",
            format!("particle id {} twice", w[0]),
            "unique ids",
        ));
    }
    Ok(bounds)
}

fn init(x: Vec3, v: Vec3, d: f64, rho: f64) -> ParticleInit {
    ParticleInit {
        id: 0,
        position: x,
        velocity: v,
        omega: [0.0; 3],
        diameter: d,
        density: rho,
    }
}

fn inside(x: Vec3, r: f64, lo: Vec3, hi: Vec3, walls: &[Wall]) -> bool {
    (0..3).all(|k| x[k] - r >= lo[k] && x[k] + r <= hi[k])
        && walls.iter().all(|w| w.level_set(x, r).0 >= r)
}

/// Hands the lattice sites with centre distance `a` (m) for spheres of radius `r` inside the
/// region and every wall to `f`, sorted by y, then z, then x (the fill grows upwards), one at a
/// time, until `f` returns false.
fn each_lattice_site(
    kind: LatticeKind,
    a: f64,
    r: f64,
    lo: Vec3,
    hi: Vec3,
    walls: &[Wall],
    mut f: impl FnMut(Vec3) -> bool,
) {
    let (dx, dz, dy) = match kind {
        LatticeKind::Cubic => (a, a, a),
        LatticeKind::Hcp => (a, a * 3f64.sqrt() / 2.0, a * (2.0f64 / 3.0).sqrt()),
    };
    let ny = ((hi[1] - lo[1] - 2.0 * r) / dy).floor() as i64 + 1;
    let nz = ((hi[2] - lo[2] - 2.0 * r) / dz).floor() as i64 + 1;
    let nx = ((hi[0] - lo[0] - 2.0 * r) / dx).floor() as i64 + 1;
    for l in 0..ny.max(0) {
        for k in 0..nz.max(0) {
            for i in 0..nx.max(0) {
                let (mut ox, mut oz) = (0.0, 0.0);
                if kind == LatticeKind::Hcp {
                    if k % 2 == 1 {
                        ox += 0.5 * a;
                    }
                    if l % 2 == 1 {
                        ox += 0.5 * a;
                        oz += a * 3f64.sqrt() / 6.0;
                    }
                }
                let x = [
                    lo[0] + r + i as f64 * dx + ox,
                    lo[1] + r + l as f64 * dy,
                    lo[2] + r + k as f64 * dz + oz,
                ];
                if inside(x, r, lo, hi, walls) && !f(x) {
                    return;
                }
            }
        }
    }
}

/// Random sequential addition of `count` spheres of diameter `d` (m), no overlap with each other
/// or with `existing`; a hash grid keeps it O(count). Fails after 2000 * count + 10^5 tries.
fn random_fill(
    d: f64,
    count: usize,
    lo: Vec3,
    hi: Vec3,
    seed: u64,
    walls: &[Wall],
    existing: &[ParticleInit],
) -> std::result::Result<Vec<Vec3>, String> {
    let r = 0.5 * d;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let h = d.max(existing.iter().map(|p| p.diameter).fold(0.0, f64::max));
    let mut grid: std::collections::HashMap<[i64; 3], Vec<(Vec3, f64)>> = Default::default();
    let key = |x: Vec3| {
        [
            (x[0] / h).floor() as i64,
            (x[1] / h).floor() as i64,
            (x[2] / h).floor() as i64,
        ]
    };
    for p in existing {
        grid.entry(key(p.position))
            .or_default()
            .push((p.position, 0.5 * p.diameter));
    }
    let mut out = Vec::with_capacity(count);
    let max_tries = 2000 * count as u64 + 100_000;
    let mut tries = 0u64;
    while out.len() < count {
        tries += 1;
        if tries > max_tries {
            return Err(format!(
                "placed only {} of {count} particles after {max_tries} random tries: the region is \
                 too small for a random fill (random sequential addition jams near solid fraction \
                 0.38); enlarge lo/hi or use a lattice",
                out.len()
            ));
        }
        let x = [
            rng.gen_range(lo[0] + r..=hi[0] - r),
            rng.gen_range(lo[1] + r..=hi[1] - r),
            rng.gen_range(lo[2] + r..=hi[2] - r),
        ];
        if !walls.iter().all(|w| w.level_set(x, r).0 >= r) {
            continue;
        }
        let k = key(x);
        let mut free = true;
        'outer: for a in -1..=1 {
            for b in -1..=1 {
                for c in -1..=1 {
                    if let Some(v) = grid.get(&[k[0] + a, k[1] + b, k[2] + c]) {
                        if v.iter()
                            .any(|(y, ry)| norm2(sub(*y, x)) < (r + ry) * (r + ry))
                        {
                            free = false;
                            break 'outer;
                        }
                    }
                }
            }
        }
        if free {
            grid.entry(k).or_default().push((x, r));
            out.push(x);
        }
    }
    Ok(out)
}

/// Reads a LIGGGHTS data file with atom_style sphere (`id type diameter density x y z`) and an
/// optional `Velocities` section (`id vx vy vz wx wy wz`).
pub fn read_liggghts_data(path: &Path) -> Result<Vec<ParticleInit>> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| DemError::io(format!("reading particle file {}", path.display()), e))?;
    let err = |line: usize, message: String| DemError::ParticleFile {
        path: path.display().to_string(),
        line,
        message,
    };
    let mut natoms: Option<usize> = None;
    let mut section = "";
    let mut atoms: Vec<ParticleInit> = Vec::new();
    let mut vel: std::collections::HashMap<u32, (Vec3, Vec3)> = Default::default();
    for (ln, raw) in text.lines().enumerate().skip(1) {
        let line_no = ln + 1;
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let words: Vec<&str> = line.split_whitespace().collect();
        if words.len() == 2 && words[1] == "atoms" {
            natoms = Some(
                words[0]
                    .parse()
                    .map_err(|_| err(line_no, format!("bad atom count `{}`", words[0])))?,
            );
            continue;
        }
        if words[0] == "Atoms" || words[0] == "Velocities" {
            section = if words[0] == "Atoms" {
                "atoms"
            } else {
                "velocities"
            };
            continue;
        }
        if section.is_empty() {
            continue; // header lines: atom types, box bounds
        }
        let nums: std::result::Result<Vec<f64>, _> =
            words.iter().map(|w| w.parse::<f64>()).collect();
        let nums = nums.map_err(|_| err(line_no, format!("expected numbers, found `{line}`")))?;
        match section {
            "atoms" => {
                if nums.len() < 7 {
                    return Err(err(
                        line_no,
                        format!(
                            "an Atoms line needs `id type diameter density x y z`, found {} values",
                            nums.len()
                        ),
                    ));
                }
                let (d, rho) = (nums[2], nums[3]);
                if !(d > 0.0 && d.is_finite()) {
                    return Err(err(line_no, format!("diameter {d} must be > 0")));
                }
                if !(rho > 0.0 && rho.is_finite()) {
                    return Err(err(line_no, format!("density {rho} must be > 0")));
                }
                if nums[0] < 1.0 || nums[0] > u32::MAX as f64 || nums[0].fract() != 0.0 {
                    return Err(err(
                        line_no,
                        format!("id {} must be a positive integer", nums[0]),
                    ));
                }
                atoms.push(ParticleInit {
                    id: nums[0] as u32,
                    position: [nums[4], nums[5], nums[6]],
                    velocity: [0.0; 3],
                    omega: [0.0; 3],
                    diameter: d,
                    density: rho,
                });
            }
            _ => {
                if nums.len() < 7 {
                    return Err(err(
                        line_no,
                        "a Velocities line needs `id vx vy vz wx wy wz`".into(),
                    ));
                }
                vel.insert(
                    nums[0] as u32,
                    ([nums[1], nums[2], nums[3]], [nums[4], nums[5], nums[6]]),
                );
            }
        }
    }
    if let Some(n) = natoms {
        if n != atoms.len() {
            return Err(err(
                1,
                format!("header says {n} atoms, Atoms section has {}", atoms.len()),
            ));
        }
    }
    for a in &mut atoms {
        if let Some((v, w)) = vel.get(&a.id) {
            a.velocity = *v;
            a.omega = *w;
        }
    }
    Ok(atoms)
}

/// Writes particles as a LIGGGHTS data file (atom_style sphere, one atom type) with box bounds
/// `lo`/`hi` (m), so that both engines can start from identical states (17 significant digits).
pub fn write_liggghts_data(path: &Path, p: &Particles, lo: Vec3, hi: Vec3) -> Result<()> {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "LIGGGHTS data file written by jetbed\n\n{} atoms\n1 atom types\n",
        p.len()
    );
    for (k, ax) in ["x", "y", "z"].iter().enumerate() {
        let _ = writeln!(s, "{:.17e} {:.17e} {ax}lo {ax}hi", lo[k], hi[k]);
    }
    let _ = writeln!(s, "\nAtoms\n");
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_by_key(|&i| p.id[i]);
    for &i in &order {
        let x = p.position[i];
        let _ = writeln!(
            s,
            "{} 1 {:.17e} {:.17e} {:.17e} {:.17e} {:.17e}",
            p.id[i],
            2.0 * p.radius[i],
            p.density(i),
            x[0],
            x[1],
            x[2]
        );
    }
    let _ = writeln!(s, "\nVelocities\n");
    for &i in &order {
        let (v, w) = (p.velocity[i], p.omega[i]);
        let _ = writeln!(
            s,
            "{} {:.17e} {:.17e} {:.17e} {:.17e} {:.17e} {:.17e}",
            p.id[i], v[0], v[1], v[2], w[0], w[1], w[2]
        );
    }
    std::fs::write(path, s).map_err(|e| DemError::io(format!("writing {}", path.display()), e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hcp_sites_touch_at_the_spacing() {
        let mut s = Vec::new();
        each_lattice_site(LatticeKind::Hcp, 1.0, 0.5, [0.0; 3], [6.0; 3], &[], |x| {
            s.push(x);
            true
        });
        let mut min = f64::INFINITY;
        for (a, x) in s.iter().enumerate() {
            for y in &s[a + 1..] {
                min = min.min(norm(sub(*x, *y)));
            }
        }
        assert!(
            approx::abs_diff_eq!(min, 1.0, epsilon = 1e-12),
            "closest pair {min}"
        );
    }

    #[test]
    fn liggghts_data_file_round_trips_to_the_last_digit() {
        let mut p = Particles::default();
        for k in 0..5u32 {
            p.push(&ParticleInit {
                id: 10 + k,
                position: [0.1 * k as f64 + 1e-17, -0.3, 1.0 / 3.0],
                velocity: [1.0 / 7.0, -2.0, 0.0],
                omega: [3.0, 1e-300, -5.5],
                diameter: 0.001231 * (1.0 + k as f64 / 3.0),
                density: 2615.0,
            });
        }
        let path = std::env::temp_dir().join(format!("lig_{}.data", std::process::id()));
        write_liggghts_data(&path, &p, [-1.0; 3], [1.0; 3]).unwrap();
        let back = read_liggghts_data(&path).unwrap();
        std::fs::remove_file(&path).ok();
        assert_eq!(back.len(), 5);
        for (k, b) in back.iter().enumerate() {
            assert_eq!(b.id, p.id[k]);
            assert_eq!(b.position, p.position[k]);
            assert_eq!(b.velocity, p.velocity[k]);
            assert_eq!(b.omega, p.omega[k]);
            assert_eq!(b.diameter, 2.0 * p.radius[k]);
            // density goes through m / V and back: equal to round-off
            assert!(approx::abs_diff_eq!(b.density, 2615.0, epsilon = 1e-9));
        }
    }

    /// A lattice, a random fill, a single bead and a second lattice, streamed: ids 1..N in
    /// order, the random fill clear of the first lattice's beads it was placed among (the
    /// stream keeps them for it), no pair closer than its radius sum, and the bounds those of
    /// the beads themselves (count, the two lightest masses, the largest radius).
    #[test]
    fn a_streamed_insertion_places_random_fills_clear_of_earlier_blocks() {
        let lattice = |d: f64, lo: f64, hi: f64| InsertSpec::Lattice {
            lattice: LatticeKind::Cubic,
            diameter: d,
            density: 2500.0,
            count: None,
            lo: [0.0, lo, 0.0],
            hi: [6.0, hi, 6.0],
            spacing: Some(1.5),
            velocity: None,
        };
        let specs = [
            lattice(1.0, 0.0, 6.0),
            InsertSpec::Random {
                diameter: 0.4,
                density: 1000.0,
                count: 300,
                lo: [0.0; 3],
                hi: [6.0; 3],
                seed: 3,
                velocity: None,
            },
            InsertSpec::Particle {
                position: [3.0, 9.0, 3.0],
                velocity: None,
                omega: None,
                diameter: 0.3,
                density: 1200.0,
            },
            lattice(0.5, 10.0, 12.0),
        ];
        let mut all = Vec::new();
        let bounds = each_inserted(&specs, &[], |q| all.push(*q)).unwrap();
        let ids: Vec<u32> = all.iter().map(|q| q.id).collect();
        assert_eq!(ids, (1..=all.len() as u32).collect::<Vec<_>>());
        assert_eq!(bounds, InsertionBounds::of(&all));
        assert_eq!(bounds.count, all.len());
        let kinds = |d: f64| all.iter().filter(|q| q.diameter == d).count();
        assert_eq!((kinds(1.0), kinds(0.4), kinds(0.3)), (64, 300, 1));
        assert!(kinds(0.5) > 0, "the second lattice");
        for (a, p) in all.iter().enumerate() {
            for q in &all[a + 1..] {
                let reach = 0.5 * (p.diameter + q.diameter);
                assert!(
                    norm(sub(p.position, q.position)) >= reach,
                    "beads {} and {} overlap",
                    p.id,
                    q.id
                );
            }
        }
        let m = |d: f64, rho: f64| rho * crate::particles::sphere_volume(0.5 * d);
        assert_eq!(bounds.lightest, [m(0.3, 1200.0), m(0.4, 1000.0)]);
        assert_eq!(bounds.max_radius, 0.5);
    }

    #[test]
    fn random_fill_has_no_overlap() {
        let x = random_fill(1.0, 200, [0.0; 3], [10.0; 3], 7, &[], &[]).unwrap();
        for (a, p) in x.iter().enumerate() {
            for q in &x[a + 1..] {
                assert!(norm(sub(*p, *q)) >= 1.0);
            }
        }
    }
}
