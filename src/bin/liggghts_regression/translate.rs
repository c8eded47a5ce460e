//! Our scene as a LIGGGHTS input: the contact law as LIGGGHTS hooke/stiffness coefficients, the walls as primitive walls, the domain, the input script (also compiled into `jetbed bench mpi`).

use super::*;
use dem::scene::LiggghtsHookeParams;

/// LIGGGHTS hooke/stiffness coefficients of one pair type.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Hooke {
    /// Normal stiffness, N/m.
    pub(crate) kn: f64,
    /// Tangential stiffness, N/m.
    pub(crate) kt: f64,
    /// Normal damping per effective mass, 1/s.
    pub(crate) gamman: f64,
    /// Tangential damping per effective mass, 1/s.
    pub(crate) gammat: f64,
    /// Friction coefficient.
    pub(crate) mu: f64,
}

/// Particle-particle and particle-wall coefficients of a `liggghts_hooke` scene.
pub(crate) fn hooke_of(scene: &Scene) -> Result<(Hooke, Hooke)> {
    // The scene resolves its own defaults (wall values falling back to particle values).
    let (law, c) = scene.coefficients();
    ensure!(
        law == LawChoice::LiggghtsHooke,
        "LIGGGHTS input needs a liggghts_hooke scene"
    );
    let hooke = |p: &PairCoefficients| Hooke {
        kn: p.kn,
        kt: p.kt,
        gamman: p.normal_damping,
        gammat: p.tangential_damping,
        mu: p.friction,
    };
    Ok((hooke(&c.pp), hooke(&c.pw)))
}

/// The `liggghts_hooke` scene equivalent to a `spring_dashpot` one for equal masses `m` (kg):
/// eta_n = c(e) sqrt(m_eff k_n) = m_eff gamma_n gives gamma_n = c(e) sqrt(k_n / m_eff), with
/// m_eff = m/2 between particles and m at walls; k_t and eta_t / eta_n carry over.
pub(crate) fn hooke_equivalent(scene: &Scene, m: f64) -> Result<Scene> {
    // The spring-dashpot coefficients as the scene resolves them (k_t, eta_t / eta_n, c(e)).
    let (law, c) = scene.coefficients();
    ensure!(
        law == LawChoice::SpringDashpot,
        "hooke_equivalent needs a spring_dashpot scene"
    );
    let gpp = c.pp.normal_damping * (c.pp.kn / (0.5 * m)).sqrt();
    let gpw = c.pw.normal_damping * (c.pw.kn / m).sqrt();
    let mut s = scene.clone();
    s.contact = ContactSection::LiggghtsHooke(LiggghtsHookeParams {
        kn: c.pp.kn,
        kt: c.pp.kt,
        gamman: gpp,
        gammat: c.pp.tangential_damping * gpp,
        friction: c.pp.friction,
        gamman_wall: Some(gpw),
        gammat_wall: Some(c.pw.tangential_damping * gpw),
        friction_wall: Some(c.pw.friction),
    });
    Ok(s)
}

/// One LIGGGHTS primitive wall: fix id, our wall name, `xplane 0.0`-style arguments.
pub(crate) struct PrimWall {
    pub(crate) id: String,
    pub(crate) name: String,
    pub(crate) args: String,
}

/// Axis (0, 1, 2) of an axis-aligned unit vector, with its sign.
pub(crate) fn axis_of(v: Vec3) -> Option<(usize, f64)> {
    let n = norm(v);
    (0..3).find_map(|a| {
        let others = (0..3).filter(|&b| b != a).all(|b| v[b].abs() <= 1e-12 * n);
        (others && v[a] != 0.0).then(|| (a, v[a].signum()))
    })
}

/// The scene's walls as LIGGGHTS primitive walls (planes and cylinders on coordinate axes).
pub(crate) fn primitive_walls(scene: &Scene) -> Result<Vec<PrimWall>> {
    let ax = ["x", "y", "z"];
    let mut out = Vec::new();
    let walls = scene.walls().map_err(anyhow::Error::from)?;
    let mut k = 0usize;
    for (i, spec) in scene.walls.iter().enumerate() {
        let names: Vec<String> = spec
            .expand(i)
            .map_err(anyhow::Error::from)?
            .into_iter()
            .map(|w| w.name)
            .collect();
        match spec {
            WallSpec::Plane { point, normal, .. } => {
                let (a, _) =
                    axis_of(*normal).context("only axis-aligned planes map to LIGGGHTS")?;
                out.push(PrimWall {
                    id: format!("w{k}"),
                    name: names[0].clone(),
                    args: format!("{}plane {:.17e}", ax[a], point[a]),
                });
                k += 1;
            }
            WallSpec::Box { lo, hi, open, .. } => {
                let faces = ["xmin", "xmax", "ymin", "ymax", "zmin", "zmax"];
                let mut n = 0;
                for (f, face) in faces.iter().enumerate() {
                    if open.iter().any(|o| o == face) {
                        continue;
                    }
                    let a = f / 2;
                    let pos = if f % 2 == 0 { lo[a] } else { hi[a] };
                    out.push(PrimWall {
                        id: format!("w{k}"),
                        name: names[n].clone(),
                        args: format!("{}plane {:.17e}", ax[a], pos),
                    });
                    n += 1;
                    k += 1;
                }
            }
            WallSpec::Cylinder {
                center,
                axis,
                radius,
                ..
            } => {
                let (a, _) =
                    axis_of(*axis).context("only axis-aligned cylinders map to LIGGGHTS")?;
                let o: Vec<usize> = (0..3).filter(|&b| b != a).collect();
                out.push(PrimWall {
                    id: format!("w{k}"),
                    name: names[0].clone(),
                    args: format!(
                        "{}cylinder {:.17e} {:.17e} {:.17e}",
                        ax[a], radius, center[o[0]], center[o[1]]
                    ),
                });
                k += 1;
            }
            other => bail!("wall {other:?} has no LIGGGHTS primitive"),
        }
    }
    ensure!(out.len() == walls.len(), "wall count mismatch");
    Ok(out)
}

/// Simulation box of the LIGGGHTS run: the particles' reach over the run plus the walls.
pub(crate) fn domain(scene: &Scene, p: &Particles, steps: u64, dt: f64) -> (Vec3, Vec3) {
    let t = steps as f64 * dt;
    let d = 2.0 * p.max_radius();
    let vmax = p.velocity.iter().map(|v| norm(*v)).fold(0.0, f64::max);
    let reach = 2.0 * d + vmax * t + 0.5 * norm(scene.simulation.gravity) * t * t;
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for x in &p.position {
        for a in 0..3 {
            lo[a] = lo[a].min(x[a] - reach);
            hi[a] = hi[a].max(x[a] + reach);
        }
    }
    for w in &scene.walls {
        match w {
            WallSpec::Box {
                lo: blo, hi: bhi, ..
            } => {
                for a in 0..3 {
                    // A closed box bounds the particles: the domain is the box plus one diameter.
                    lo[a] = blo[a] - d;
                    hi[a] = bhi[a] + d;
                }
            }
            WallSpec::Cylinder {
                center,
                axis,
                radius,
                ..
            } => {
                if let Some((a, _)) = axis_of(*axis) {
                    for b in (0..3).filter(|&b| b != a) {
                        lo[b] = lo[b].min(center[b] - radius - d);
                        hi[b] = hi[b].max(center[b] + radius + d);
                    }
                }
            }
            _ => {}
        }
    }
    (lo, hi)
}

/// Writes `p` as a data file that both engines read, with the LIGGGHTS domain [lo, hi] (m) and
/// two atom types: particles 1, walls 2 (the wall material of [`liggghts_input`];
/// `write_liggghts_data` writes one).
pub(crate) fn write_shared_data_file(path: &Path, p: &Particles, lo: Vec3, hi: Vec3) -> Result<()> {
    write_liggghts_data(path, p, lo, hi).map_err(anyhow::Error::from)?;
    let text = std::fs::read_to_string(path)?.replacen("1 atom types", "2 atom types", 1);
    std::fs::write(path, text)?;
    Ok(())
}

/// Output requested from a LIGGGHTS run.
pub(crate) struct LigOutput {
    /// Thermo interval (steps) for the energy and wall-force history; 0 = none.
    pub(crate) thermo: u64,
    /// Interval (steps) of the per-atom trajectory dump `traj.dump` (id radius x v omega, 17
    /// digits); 0 = none.
    pub(crate) dump_every: u64,
}

/// The LIGGGHTS input script of a `liggghts_hooke` scene reading `data` and running `steps`.
pub(crate) fn liggghts_input(
    scene: &Scene,
    data: &Path,
    steps: u64,
    dt: f64,
    o: &LigOutput,
) -> Result<String> {
    let (pp, pw) = hooke_of(scene)?;
    let walls = primitive_walls(scene)?;
    // Wall material is atom type 2 so that its coefficients may differ (m_eff = m_i at walls).
    let table = |f: fn(&Hooke) -> f64| {
        let (a, b) = (f(&pp), f(&pw));
        format!("2 {a:.17e} {b:.17e} {b:.17e} {b:.17e}")
    };
    let d = 2.0
        * read_liggghts_data(data)
            .map_err(anyhow::Error::from)?
            .iter()
            .map(|p| 0.5 * p.diameter)
            .fold(0.0, f64::max);
    let skin = scene.simulation.skin_fraction * d;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Written by jetbed liggghts_regression from scene `{}`: do not edit.\n\
         units si\natom_style sphere\natom_modify map array\nboundary f f f\nnewton off\n\
         communicate single vel yes\nprocessors * 1 1\nread_data {}\n\
         neighbor {skin:.17e} bin\nneigh_modify delay 0\n\
         fix m1 all property/global kn peratomtypepair {}\n\
         fix m2 all property/global kt peratomtypepair {}\n\
         fix m3 all property/global gamman peratomtypepair {}\n\
         fix m4 all property/global gammat peratomtypepair {}\n\
         fix m5 all property/global coefficientFriction peratomtypepair {}\n\
         pair_style gran model hooke/stiffness tangential history limitForce on\n\
         pair_coeff * *\ntimestep {dt:.17e}",
        scene.name,
        data.display(),
        table(|h| h.kn),
        table(|h| h.kt),
        table(|h| h.gamman),
        table(|h| h.gammat),
        table(|h| h.mu),
    );
    let g = scene.simulation.gravity;
    let gm = norm(g);
    if gm > 0.0 {
        let _ = writeln!(
            s,
            "fix grav all gravity {gm:.17e} vector {:.17e} {:.17e} {:.17e}",
            g[0] / gm,
            g[1] / gm,
            g[2] / gm
        );
    }
    for w in &walls {
        let _ = writeln!(
            s,
            "fix {} all wall/gran model hooke/stiffness tangential history primitive type 2 {} \
             store_force yes limitForce on",
            w.id, w.args
        );
    }
    let _ = writeln!(s, "fix integ all nve/sphere");
    if o.thermo > 0 {
        let _ = writeln!(s, "compute ke all ke\ncompute rke all erotate/sphere");
        let mut cols = String::from("step atoms c_ke c_rke");
        for w in &walls {
            let _ = writeln!(
                s,
                "compute f{0} all reduce sum f_force_{0}[1] f_force_{0}[2] f_force_{0}[3]",
                w.id
            );
            let _ = write!(cols, " c_f{0}[1] c_f{0}[2] c_f{0}[3]", w.id);
        }
        let _ = writeln!(
            s,
            "thermo_style custom {cols}\nthermo_modify norm no lost error format float %.17g\n\
             thermo {}",
            o.thermo
        );
    } else {
        let _ = writeln!(s, "thermo {steps}");
    }
    if o.dump_every > 0 {
        let _ = writeln!(
            s,
            "dump traj all custom {} traj.dump id radius x y z vx vy vz omegax omegay omegaz\n\
             dump_modify traj format \"%d{}\"",
            o.dump_every,
            " %.17g".repeat(10)
        );
    }
    let _ = writeln!(
        s,
        "run {steps}\nwrite_dump all custom final.dump id radius x y z vx vy vz omegax omegay \
         omegaz modify format \"%d{}\"",
        " %.17g".repeat(10)
    );
    Ok(s)
}
