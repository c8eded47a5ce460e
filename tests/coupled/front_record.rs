//! The front-face record of a coupled run (`[coupling.front_record]`): the DEM side writes the
//! particles near the front face at the requested rate, in bed coordinates. The fluid side is
//! the test harness holding still air (no gas solver): a bead near the front face falls freely
//! (its Stokes response time, rho_p d^2 / (18 mu) = 12 s, is 4000 times the 3 ms run, so drag
//! changes its velocity by < 0.1 %), one deeper than the requested depth is left out.

use coupling::{CouplingGrid, Incoming, Session, SessionConfig};
use metrics::front::RecordReader;

use crate::support::beads::CONTACT_TOML;
use crate::support::{D_P as D, G};

#[test]
fn a_coupled_run_records_the_front_layer_at_the_requested_rate_in_bed_coordinates() {
    let run = format!("front_record_{}", std::process::id());
    let dir = std::env::temp_dir().join(&run);
    std::fs::create_dir_all(&dir).unwrap();
    let (dx, cells) = (0.004, [6usize, 8, 3]);
    // Bed of width 2 cm centred at x = 1.2 cm: its left wall is at x = 2 mm of the scene.
    // Bead A at z = 2 mm (< 3 d_p = 3.69 mm), bead B at z = 6 mm (behind the depth).
    let scene = format!(
        r#"
name = "{run}"
[simulation]
duration = 1.0
gravity = [0.0, -{G}, 0.0]
{CONTACT_TOML}
[[walls]]
type = "jet_bed"
width = 0.02
max_depth = 0.01
center_x = 0.012
[[insert]]
type = "particle"
position = [0.012, 0.02, 0.002]
diameter = {D}
density = 2615.0
[[insert]]
type = "particle"
position = [0.008, 0.02, 0.006]
diameter = {D}
density = 2615.0
[fluid]
density = 1.2
viscosity = 1.8e-5
superficial_velocity = 0.0
end_time = 1.0
dt = 1.0e-5
[fluid.grid]
origin = [0.0, 0.0, 0.0]
dx = {dx}
cells = {cells:?}
[fluid.geometry]
kind = "box"
side_walls = "slip"
[coupling]
drag = {{ WenYu = {{ sphericity = 1.0 }} }}
front_record = {{ rate_hz = 1000.0, depth = 3.0 }}
"#
    );
    let mut dem = crate::spawn_dem_side(&dir, &run, &scene);
    let grid = CouplingGrid::all_fluid([0.0; 3], dx, cells).unwrap();
    let n = grid.n_cells();
    let mut fluid = Session::connect_fluid(&SessionConfig::new(&run), &grid).unwrap();
    let dt_f = 1e-5;
    for k in 0..350 {
        // 3.5 ms: frames at 1, 2 and 3 ms
        let mut loan = fluid.loan_step(k, k as f64 * dt_f, dt_f).unwrap();
        loan.append(&vec![0.0; 3 * n]).unwrap(); // u_g = 0
        loan.append(&vec![0.0; 3 * n]).unwrap(); // grad p = 0
        fluid.send_step(loan, k).unwrap();
        match fluid.receive().unwrap() {
            Incoming::Step(_) => {}
            Incoming::Shutdown { .. } => panic!("DEM side stopped early"),
        }
    }
    fluid.shutdown().unwrap();
    assert!(dem.wait().unwrap().success());

    let mut r = RecordReader::open(&dir.join("dem/front.bin")).unwrap();
    let h = r.header();
    assert_eq!((h.particle_diameter, h.bed_width), (D, 0.02));
    // 3 d_p, one rounding.
    assert!(approx::abs_diff_eq!(
        h.record_depth,
        3.0 * D,
        epsilon = 1e-15
    ));
    assert_eq!(h.frame_count, Some(3), "finished when the run ended");
    let frames: Vec<_> = r.by_ref().map(Result::unwrap).collect();
    assert_eq!(frames.len(), 3);
    for (k, f) in frames.iter().enumerate() {
        let t = (k + 1) as f64 * 1e-3;
        // The step times are sums of 1e-5 s steps: rounding only (1e-12 s).
        assert!(
            approx::abs_diff_eq!(f.t, t, epsilon = 1e-12),
            "frame {k} at t = {}",
            f.t
        );
        assert_eq!(f.particles.len(), 1, "only bead A is in the front 3 d_p");
        let p = f.particles[0];
        // Bed coordinates: x from the left wall (scene x - 2 mm), y from the floor, z as is;
        // 1e-8 m covers the f32 rounding (3e-9 m at 2 cm) and the bead's drift in x and z
        // (no force across: none).
        assert!(
            approx::abs_diff_eq!(f64::from(p.x), 0.010, epsilon = 1e-8),
            "x = {}",
            p.x
        );
        assert!(
            approx::abs_diff_eq!(f64::from(p.z), 0.002, epsilon = 1e-8),
            "z = {}",
            p.z
        );
        // Free fall: v = -g t, y = y0 - g t^2 / 2; 0.5 % covers the drag (< 0.1 %) and the
        // first-order DEM integration of the velocity over 1e-5 s steps.
        let (vy, fall) = (f64::from(p.vy), 0.02 - f64::from(p.y));
        assert!((vy + G * t).abs() < 5e-3 * G * t, "vy = {vy} at t = {t}");
        assert!(
            approx::abs_diff_eq!(
                fall,
                0.5 * G * t * t,
                epsilon = 5e-3 * 0.5 * G * t * t + 1e-8
            ),
            "fall {fall}"
        );
    }
    assert!(r.truncation().is_none());
    std::fs::remove_dir_all(&dir).ok();
}
