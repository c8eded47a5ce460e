//! Shared helpers of the physics tests: scenes from TOML text, contact measurements.
#![allow(dead_code)]

use dem::vec3::*;
use dem::{Scene, Simulation};

#[path = "../../../tests/support/beads.rs"]
mod beads;
/// The jet bed's beads: diameter (m), density (kg/m^3), spring constant (N/m).
#[allow(unused_imports)]
pub use beads::{CONTACT_TOML, D_P as D, K_N as KN, RHO_P as RHO};

/// `text` with the key at `path` (table names then the key, e.g. `["contact", "restitution"]`)
/// set to `value`, edited through the toml crate (the file's other keys unchanged); panics if
/// a table on the path is missing, so a test cannot silently edit nothing.
pub fn with_value(text: &str, path: &[&str], value: impl Into<toml::Value>) -> String {
    let mut t: toml::Table = text.parse().expect("scene TOML");
    let (key, tables) = path.split_last().expect("a key");
    let mut at = &mut t;
    for name in tables {
        at = at
            .get_mut(*name)
            .and_then(toml::Value::as_table_mut)
            .unwrap_or_else(|| panic!("no table [{name}] in the scene"));
    }
    at.insert((*key).to_string(), value.into());
    toml::to_string(&t).expect("TOML text")
}

/// Builds a simulation from scene text.
pub fn build(text: &str) -> Simulation {
    Scene::from_str(text, "test scene")
        .unwrap()
        .build()
        .unwrap()
}

/// `sim` written as a checkpoint file (under the temporary folder, named after `tag`) and read
/// back: the state a resumed run starts from.
pub fn through_checkpoint(sim: &Simulation, tag: &str) -> Simulation {
    let dir = std::env::temp_dir().join(format!("dem_{tag}_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("cp.bin");
    dem::checkpoint::save(
        &path,
        &dem::checkpoint::CheckpointRef {
            format_version: dem::checkpoint::FORMAT_VERSION,
            scene_text: "",
            csv_len: 0,
            next_vtk: 0,
            sim,
        },
    )
    .unwrap();
    let loaded = dem::checkpoint::load(&path).unwrap().sim;
    std::fs::remove_dir_all(&dir).ok();
    loaded
}

/// Mass of one bead, kg.
pub fn bead_mass() -> f64 {
    RHO * std::f64::consts::PI / 6.0 * D * D * D
}

/// Analytic collision time pi / sqrt(k/m - (eta/2m)^2) and damping eta for restitution e.
pub fn analytic_tau(m_eff: f64, k: f64, e: f64) -> f64 {
    let l = e.ln().abs();
    let eta = 2.0 * (m_eff * k).sqrt() * l / (std::f64::consts::PI.powi(2) + l * l).sqrt();
    std::f64::consts::PI / (k / m_eff - (eta / (2.0 * m_eff)).powi(2)).sqrt()
}

/// Outcome of one impact.
pub struct Impact {
    /// Contact duration from linear interpolation of the overlap's zero crossings, s.
    pub duration: f64,
    /// Simulation after the contact ended.
    pub sim: Simulation,
}

/// Steps until the overlap returned by `overlap` has been positive and is negative again,
/// interpolating both zero crossings linearly in time. Panics after `max_steps`.
pub fn impact(mut sim: Simulation, overlap: impl Fn(&Simulation) -> f64, max_steps: u64) -> Impact {
    let mut prev = overlap(&sim);
    assert!(prev < 0.0, "particles start in contact");
    let mut t_start = None;
    for _ in 0..max_steps {
        let t_prev = sim.time;
        sim.step().unwrap();
        let now = overlap(&sim);
        let cross = t_prev + (sim.time - t_prev) * prev / (prev - now);
        if t_start.is_none() && now > 0.0 {
            t_start = Some(cross);
        } else if let Some(t0) = t_start {
            if now <= 0.0 {
                return Impact {
                    duration: cross - t0,
                    sim,
                };
            }
        }
        prev = now;
    }
    panic!("contact did not end within {max_steps} steps");
}

/// Overlap of particles 1 and 2 (by id), m.
pub fn pair_overlap(sim: &Simulation) -> f64 {
    let (a, b) = (sim.index_of(1).unwrap(), sim.index_of(2).unwrap());
    let p = &sim.particles;
    p.radius[a] + p.radius[b] - norm(sub(p.position[b], p.position[a]))
}

/// Velocity of particle `id`, m/s.
pub fn velocity(sim: &Simulation, id: u32) -> Vec3 {
    sim.particles.velocity[sim.index_of(id).unwrap()]
}

/// Angular velocity of particle `id`, rad/s.
pub fn omega(sim: &Simulation, id: u32) -> Vec3 {
    sim.particles.omega[sim.index_of(id).unwrap()]
}

/// Relative error |a - b| / |b|.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// The head of a test scene: its `name` and a `[simulation]` of 1 s under `gravity` (m/s^2).
/// Lines appended right after it still belong to `[simulation]`.
pub fn head(name: &str, gravity: Vec3) -> String {
    format!("name = \"{name}\"\n[simulation]\nduration = 1.0\ngravity = {gravity:?}\n")
}

/// A `[contact]` of the linear spring-dashpot: k_n (N/m), restitution e, friction mu. Lines
/// appended right after it (wall values, ratios) still belong to `[contact]`.
pub fn spring_dashpot(kn: f64, e: f64, mu: f64) -> String {
    format!(
        "[contact]\nlaw = \"spring_dashpot\"\nspring_constant = {kn:?}\nrestitution = {e:?}\n\
         friction = {mu:?}\n"
    )
}

/// The wall plane `floor` through the origin, normal +y (particles above it).
pub const FLOOR: &str = "[[walls]]\ntype = \"plane\"\nname = \"floor\"\n\
    point = [0.0, 0.0, 0.0]\nnormal = [0.0, 1.0, 0.0]\n";

/// One jet-bed bead (diameter [`D`], density [`RHO`]) at `position` (m) moving at `velocity`
/// (m/s).
pub fn bead(position: Vec3, velocity: Vec3) -> String {
    format!(
        "[[insert]]\ntype = \"particle\"\nposition = {position:?}\nvelocity = {velocity:?}\n\
         diameter = {D:?}\ndensity = {RHO:?}\n"
    )
}

/// The walls of the closed box from the origin to `hi` (m). Lines appended right after it
/// (`open = [...]`) still belong to the box.
pub fn closed_box(hi: Vec3) -> String {
    format!("[[walls]]\ntype = \"box\"\nlo = [0.0, 0.0, 0.0]\nhi = {hi:?}\n")
}

/// `count` jet-bed beads ([`D`], [`RHO`]) poured at random into the box from the origin to `hi`
/// (m) with `seed`.
pub fn random_pour(count: usize, hi: Vec3, seed: u64) -> String {
    format!(
        "[[insert]]\ntype = \"random\"\ndiameter = {D:?}\ndensity = {RHO:?}\ncount = {count}\n\
         lo = [0.0, 0.0, 0.0]\nhi = {hi:?}\nseed = {seed}\n"
    )
}

/// One bead falling on [`FLOOR`] under no gravity, with the spring-dashpot of k_n (N/m),
/// restitution e and friction mu; `position` and `velocity` in m and m/s.
pub fn floor_impact(
    name: &str,
    kn: f64,
    e: f64,
    mu: f64,
    position: Vec3,
    velocity: Vec3,
) -> String {
    head(name, [0.0; 3]) + &spring_dashpot(kn, e, mu) + FLOOR + &bead(position, velocity)
}

/// Contact block of each law, with the same physical stiffness, restitution and friction.
pub fn contact(law: &str) -> &'static str {
    match law {
        "liggghts_hooke" => {
            "law = \"liggghts_hooke\"\nkn = 5.0e5\nkt = 142857.14285714287\n\
             gamman = 34719.49137961703\ngammat = 17359.745689808515\nfriction = 0.2173\n\
             gamman_wall = 24550.38779387508\ngammat_wall = 12275.19389693754"
        }
        _ => "law = \"spring_dashpot\"\nspring_constant = 5.0e5\nrestitution = 0.9165\nfriction = 0.2173",
    }
}

/// A closed box filled with hcp lattices compressed by 0.5% of a diameter: it expands into
/// the gaps at the walls and becomes a dense, agitated bed with contacts everywhere. `poly` puts beads of 0.8 d in the upper half, so that effective
/// masses and radius sums differ between pairs.
pub fn dense_bed_scene(law: &str, edge: f64, poly: bool) -> String {
    let (mid, d2) = if poly {
        (0.5 * edge, 0.8 * D)
    } else {
        (edge, D)
    };
    let upper = if poly {
        format!(
            r#"
[[insert]]
type = "lattice"
lattice = "hcp"
diameter = {d2}
density = {RHO}
spacing = 0.995
lo = [0.0, {mid}, 0.0]
hi = [{edge}, {edge}, {edge}]
velocity = [-0.02, 0.0, 0.01]
"#
        )
    } else {
        String::new()
    };
    format!(
        r#"
name = "dense"
[simulation]
duration = 1.0
gravity = [0.0, -9.81, 0.0]
[contact]
{contact}
[[walls]]
type = "box"
lo = [0.0, 0.0, 0.0]
hi = [{edge}, {edge}, {edge}]
[[insert]]
type = "lattice"
lattice = "hcp"
diameter = {D}
density = {RHO}
spacing = 0.995
lo = [0.0, 0.0, 0.0]
hi = [{edge}, {mid}, {edge}]
velocity = [0.01, 0.0, -0.02]
{upper}"#,
        contact = contact(law)
    )
}
