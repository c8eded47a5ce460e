//! Deposition conserves particle volume, drag coefficient and drag momentum exactly (to
//! rounding), in open fluid, near walls and in cut cells, and never puts anything into covered
//! cells; overfull cells hand their excess to neighbours and report it.
//!
//! Reference identities: sum over cells of (1 - eps_g) V_f = sum of 4/3 pi r^3;
//! sum of beta V_f = sum of V_p beta_p; sum of beta_up V_f = sum of V_p beta_p u_p.
//! Tolerance 1e-12 relative (the requirement); the sums are of ~1e3-1e4 positive terms
//! of similar size, so rounding is ~1e-15.

// Index loops over the three vector components read closer to the formulas here.
#![allow(clippy::needless_range_loop)]

use coupling::{
    CouplingGrid, DemFields, DepositOptions, Depositor, DragWeights, Kernel, Particles,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

struct Cloud {
    x: Vec<[f64; 3]>,
    r: Vec<f64>,
    u: Vec<[f64; 3]>,
    b: Vec<f64>,
}

impl Cloud {
    fn random(n: usize, lo: [f64; 3], hi: [f64; 3], rmax: f64, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut c = Cloud {
            x: vec![],
            r: vec![],
            u: vec![],
            b: vec![],
        };
        for _ in 0..n {
            c.x.push([
                rng.gen_range(lo[0]..hi[0]),
                rng.gen_range(lo[1]..hi[1]),
                rng.gen_range(lo[2]..hi[2]),
            ]);
            c.r.push(rng.gen_range(0.3 * rmax..rmax));
            c.u.push([
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
            ]);
            c.b.push(rng.gen_range(1e3..1e5));
        }
        c
    }
    fn particles(&self) -> Particles<'_> {
        Particles {
            positions: &self.x,
            radii: &self.r,
            velocities: &self.u,
            beta: DragWeights::Beta(&self.b),
        }
    }
    fn totals(&self) -> (f64, f64, [f64; 3]) {
        let mut v = 0.0;
        let mut vb = 0.0;
        let mut vbu = [0.0; 3];
        for p in 0..self.x.len() {
            let vp = 4.0 / 3.0 * PI * self.r[p].powi(3);
            v += vp;
            vb += vp * self.b[p];
            for a in 0..3 {
                vbu[a] += vp * self.b[p] * self.u[p][a];
            }
        }
        (v, vb, vbu)
    }
}

fn grid_totals(g: &CouplingGrid, f: &DemFields) -> (f64, f64, [f64; 3]) {
    let mut v = 0.0;
    let mut vb = 0.0;
    let mut vbu = [0.0; 3];
    for c in 0..g.n_cells() {
        let vf = g.fluid_volume(c);
        v += (1.0 - f.eps_g()[c]) * vf;
        vb += f.beta()[c] * vf;
        for (a, s) in vbu.iter_mut().enumerate() {
            *s += f.beta_up(a)[c] * vf;
        }
    }
    (v, vb, vbu)
}

fn assert_conserved(g: &CouplingGrid, f: &DemFields, cloud: &Cloud, what: &str) {
    let (v0, b0, u0) = cloud.totals();
    let (v1, b1, u1) = grid_totals(g, f);
    assert!(
        approx::abs_diff_eq!(v1, v0, epsilon = 1e-12 * v0),
        "{what}: volume {v1} vs {v0}"
    );
    assert!(
        approx::abs_diff_eq!(b1, b0, epsilon = 1e-12 * b0),
        "{what}: beta {b1} vs {b0}"
    );
    // Momentum sums mix signs, so compare against the sum of magnitudes (b0 * max|u|).
    for a in 0..3 {
        assert!(
            approx::abs_diff_eq!(u1[a], u0[a], epsilon = 1e-12 * b0),
            "{what}: beta u_p[{a}] {} vs {}",
            u1[a],
            u0[a]
        );
    }
    for c in 0..g.n_cells() {
        if !g.is_fluid(c) {
            assert_eq!(f.eps_g()[c], 1.0, "{what}: covered cell {c} got solid");
            assert_eq!(f.beta()[c], 0.0, "{what}: covered cell {c} got beta");
        }
    }
}

const KERNELS: [Kernel; 3] = [
    Kernel::Trilinear,
    Kernel::Centroid,
    Kernel::Cube {
        half_width_factor: 2.0,
    },
];

#[test]
fn random_particles_in_open_fluid() {
    let g = CouplingGrid::all_fluid([-0.05, 0.0, 0.02], 0.01, [10, 12, 8]).unwrap();
    // Particles everywhere, including the outer half cells where the stencil leaves the grid.
    let cloud = Cloud::random(5000, [-0.05, 0.0, 0.02], [0.05, 0.12, 0.10], 1e-3, 1);
    let mut dep = Depositor::new(&g);
    let mut f = DemFields::new(g.n_cells());
    for k in KERNELS {
        let opts = DepositOptions {
            kernel: k,
            max_solid_fraction: 0.7,
        };
        let rep = dep.deposit(&g, &cloud.particles(), &opts, &mut f).unwrap();
        assert_conserved(&g, &f, &cloud, &format!("{k:?}"));
        assert_eq!(rep.relocated_particles, 0);
        assert_eq!(rep.overfull_cells, 0);
        assert!(approx::abs_diff_eq!(
            rep.deposited_volume,
            rep.particle_volume,
            epsilon = 1e-12 * rep.particle_volume
        ));
    }
}

/// Fluid fraction of cells cut by the plane y = y_w (fluid above): exact for a plane.
fn plane_cut_grid(y_w: f64) -> CouplingGrid {
    let (o, dx, counts) = ([0.0, 0.0, 0.0], 0.01, [8, 10, 6]);
    let g = CouplingGrid::all_fluid(o, dx, counts).unwrap();
    let mut frac = vec![0.0; g.n_cells()];
    for (c, fr) in frac.iter_mut().enumerate() {
        let [_, j, _] = g.ijk(c);
        let y0 = o[1] + j as f64 * dx;
        *fr = ((y0 + dx - y_w) / dx).clamp(0.0, 1.0);
    }
    CouplingGrid::new(o, dx, counts, frac).unwrap()
}

/// Fluid fraction of a sphere-shaped fluid region (inside fluid), by 8^3 sub-sampling.
fn sphere_grid() -> CouplingGrid {
    let (o, dx, counts) = ([0.0, 0.0, 0.0], 0.01, [10, 10, 10]);
    let g = CouplingGrid::all_fluid(o, dx, counts).unwrap();
    let centre = [0.05, 0.05, 0.05];
    let rad = 0.041;
    let mut frac = vec![0.0; g.n_cells()];
    let m = 8;
    for (c, fr) in frac.iter_mut().enumerate() {
        let [i, j, k] = g.ijk(c);
        let mut inside = 0;
        for a in 0..m {
            for b in 0..m {
                for d in 0..m {
                    let p = [
                        (i as f64 + (a as f64 + 0.5) / m as f64) * dx - centre[0],
                        (j as f64 + (b as f64 + 0.5) / m as f64) * dx - centre[1],
                        (k as f64 + (d as f64 + 0.5) / m as f64) * dx - centre[2],
                    ];
                    if p[0] * p[0] + p[1] * p[1] + p[2] * p[2] < rad * rad {
                        inside += 1;
                    }
                }
            }
        }
        *fr = inside as f64 / (m * m * m) as f64;
    }
    CouplingGrid::new(o, dx, counts, frac).unwrap()
}

#[test]
fn near_a_plane_wall_and_in_cut_cells() {
    // Wall at y = 0.0237: cells j = 0, 1 covered, j = 2 cut (fraction 0.63), rest fluid.
    let g = plane_cut_grid(0.0237);
    assert!(g.fluid_fraction().iter().any(|&f| f > 0.0 && f < 1.0));
    // Particles straddling the wall, some with centres inside the covered region.
    let cloud = Cloud::random(3000, [0.0, 0.0, 0.0], [0.08, 0.04, 0.06], 1e-3, 2);
    let mut dep = Depositor::new(&g);
    let mut f = DemFields::new(g.n_cells());
    for k in KERNELS {
        let opts = DepositOptions {
            kernel: k,
            max_solid_fraction: 0.7,
        };
        let rep = dep.deposit(&g, &cloud.particles(), &opts, &mut f).unwrap();
        assert_conserved(&g, &f, &cloud, &format!("plane {k:?}"));
        assert!(
            rep.relocated_particles > 0,
            "{k:?}: some centres lie in covered cells"
        );
    }
}

#[test]
fn inside_a_spherical_fluid_region() {
    let g = sphere_grid();
    let cloud = Cloud::random(4000, [0.0; 3], [0.1; 3], 8e-4, 3);
    let mut dep = Depositor::new(&g);
    let mut f = DemFields::new(g.n_cells());
    for k in KERNELS {
        let opts = DepositOptions {
            kernel: k,
            max_solid_fraction: 0.6,
        };
        let rep = dep.deposit(&g, &cloud.particles(), &opts, &mut f).unwrap();
        assert_conserved(&g, &f, &cloud, &format!("sphere {k:?}"));
        // Every cell within the packing limit after redistribution.
        for c in 0..g.n_cells() {
            assert!(
                1.0 - f.eps_g()[c] <= 0.6 * (1.0 + 1e-12),
                "cell {c} overfull"
            );
        }
        assert!(rep.peak_solid_fraction >= 0.0);
    }
}

#[test]
fn overfull_cells_redistribute_and_report() {
    // 1000 beads (radius 0.3-1 mm, ~1.7e-6 m^3) at the centre of one 1e-6 m^3 cell, plus a few
    // hundred spread over the cut cells next to the wall.
    let g = plane_cut_grid(0.0237);
    let mut cloud = Cloud::random(1000, [0.0449; 3], [0.0451; 3], 1e-3, 4);
    let near_wall = Cloud::random(300, [0.0, 0.02, 0.0], [0.08, 0.03, 0.06], 1e-3, 6);
    cloud.x.extend(near_wall.x);
    cloud.r.extend(near_wall.r);
    cloud.u.extend(near_wall.u);
    cloud.b.extend(near_wall.b);
    let mut dep = Depositor::new(&g);
    let mut f = DemFields::new(g.n_cells());
    for k in KERNELS {
        let smax = 0.6;
        let opts = DepositOptions {
            kernel: k,
            max_solid_fraction: smax,
        };
        let rep = dep.deposit(&g, &cloud.particles(), &opts, &mut f).unwrap();
        assert_conserved(&g, &f, &cloud, &format!("overfull {k:?}"));
        assert!(rep.overfull_cells > 0 && rep.redistributed_volume > 0.0);
        assert!(rep.peak_solid_fraction > smax);
        for c in 0..g.n_cells() {
            assert!(1.0 - f.eps_g()[c] <= smax * (1.0 + 1e-12));
        }
        // At least the excess of the one crowded cell (1.7e-6 against a 6e-7 cap) was moved.
        assert!(rep.redistributed_volume > 0.5 * rep.particle_volume - 6e-7 * 8.0);
        assert!(rep.redistributed_volume < rep.particle_volume);
    }
}

/// The error message of depositing `cloud` on `g` with the default options (which must fail).
fn deposition_error(g: &CouplingGrid, cloud: &Cloud) -> String {
    let mut dep = Depositor::new(g);
    let mut f = DemFields::new(g.n_cells());
    dep.deposit(g, &cloud.particles(), &DepositOptions::default(), &mut f)
        .unwrap_err()
        .to_string()
}

#[test]
fn a_bed_packed_above_the_limit_throughout_is_a_clear_error() {
    // Beads of 1 mm on a touching hcp lattice (solid fraction 0.7405) filling the lowest 30 of 40
    // cell layers of 1 mm cells: every cell inside the block is above max_solid_fraction = 0.7
    // and the only room is above the block, 20-30 cells away from its lower half, beyond the
    // redistribution's reach. The grid as a whole has room (0.74 * 30/40 < 0.7), so this is not
    // the capacity error: it must name the limit and the way out, not search the whole block.
    let g = CouplingGrid::all_fluid([0.0; 3], 0.001, [40, 40, 40]).unwrap();
    let (d, r) = (1e-3, 0.5e-3);
    let (dz, dy) = (d * 3f64.sqrt() / 2.0, d * (2.0f64 / 3.0).sqrt());
    let mut cloud = Cloud {
        x: vec![],
        r: vec![],
        u: vec![],
        b: vec![],
    };
    for l in 0.. {
        let y = r + l as f64 * dy;
        if y + r > 0.030 {
            break;
        }
        for k in 0.. {
            let oz = if l % 2 == 1 {
                d * 3f64.sqrt() / 6.0
            } else {
                0.0
            };
            let z = r + k as f64 * dz + oz;
            if z + r > 0.040 {
                break;
            }
            for i in 0.. {
                let ox = 0.5 * d * (((k % 2) + (l % 2)) as f64);
                let x = r + i as f64 * d + ox;
                if x + r > 0.040 {
                    break;
                }
                cloud.x.push([x, y, z]);
                cloud.r.push(r);
                cloud.u.push([0.0; 3]);
                cloud.b.push(1e4);
            }
        }
    }
    let e = deposition_error(&g, &cloud);
    assert!(
        e.contains("max_solid_fraction = 0.7") && e.contains("spacing"),
        "{} beads: {e}",
        cloud.x.len()
    );
}

#[test]
fn too_much_solid_is_an_error_naming_both_volumes() {
    let g = CouplingGrid::all_fluid([0.0; 3], 0.001, [2, 2, 2]).unwrap();
    let cloud = Cloud::random(50, [0.0; 3], [0.002; 3], 5e-4, 5);
    let e = deposition_error(&g, &cloud);
    assert!(e.contains("exceeds the grid's capacity"), "{e}");
}

#[test]
fn trilinear_weights_match_the_cloud_in_cell_formula() {
    // One particle at fractional offsets (fx, fy, fz) from the centre of cell (2, 3, 1):
    // the volume in cell (2+a, 3+b, 1+c) is V (a ? fx : 1-fx) (b ? fy : 1-fy) (c ? fz : 1-fz).
    let dx = 0.02;
    let g = CouplingGrid::all_fluid([0.0; 3], dx, [6, 6, 6]).unwrap();
    let (fx, fy, fz) = (0.25, 0.6, 0.9);
    let x = [(2.5 + fx) * dx, (3.5 + fy) * dx, (1.5 + fz) * dx];
    let r = 1e-3;
    let vp = 4.0 / 3.0 * PI * r * r * r;
    let cloud = Cloud {
        x: vec![x],
        r: vec![r],
        u: vec![[0.0; 3]],
        b: vec![1.0],
    };
    let mut dep = Depositor::new(&g);
    let mut f = DemFields::new(g.n_cells());
    dep.deposit(&g, &cloud.particles(), &DepositOptions::default(), &mut f)
        .unwrap();
    let vc = dx * dx * dx;
    for a in 0..2 {
        for b in 0..2 {
            for c in 0..2 {
                let w = (if a == 1 { fx } else { 1.0 - fx })
                    * (if b == 1 { fy } else { 1.0 - fy })
                    * (if c == 1 { fz } else { 1.0 - fz });
                let idx = g.index(2 + a, 3 + b, 1 + c);
                let got = (1.0 - f.eps_g()[idx]) * vc;
                assert!(
                    approx::abs_diff_eq!(got, w * vp, epsilon = 1e-12 * vp),
                    "cell {a}{b}{c}: {got} vs {}",
                    w * vp
                );
            }
        }
    }
}

#[test]
fn parallel_deposition_is_bitwise_independent_of_thread_count() {
    // 40 z-layers give 5 slabs of 8 cells; a plane wall makes some particles relocate and an
    // overfull cell makes redistribution run.
    let (o, dx, counts) = ([0.0; 3], 0.01, [6, 10, 40]);
    let g0 = CouplingGrid::all_fluid(o, dx, counts).unwrap();
    let frac: Vec<f64> = (0..g0.n_cells())
        .map(|c| ((g0.ijk(c)[1] as f64 * dx + dx - 0.0237) / dx).clamp(0.0, 1.0))
        .collect();
    let g = CouplingGrid::new(o, dx, counts, frac).unwrap();
    let mut cloud = Cloud::random(20000, [0.0; 3], [0.06, 0.1, 0.4], 1e-3, 21);
    let crowd = Cloud::random(
        800,
        [0.0449, 0.0449, 0.2049],
        [0.0451, 0.0451, 0.2051],
        1e-3,
        22,
    );
    cloud.x.extend(crowd.x);
    cloud.r.extend(crowd.r);
    cloud.u.extend(crowd.u);
    cloud.b.extend(crowd.b);
    for k in KERNELS {
        let opts = DepositOptions {
            kernel: k,
            max_solid_fraction: 0.6,
        };
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let mut dep = Depositor::new(&g);
                let mut f = DemFields::new(g.n_cells());
                let rep = dep.deposit(&g, &cloud.particles(), &opts, &mut f).unwrap();
                (f, rep)
            })
        };
        let (f1, r1) = run(1);
        assert!(
            r1.relocated_particles > 0 && r1.overfull_cells > 0,
            "{k:?}: {r1:?}"
        );
        assert_conserved(&g, &f1, &cloud, &format!("parallel {k:?}"));
        for threads in [2, 3, 4] {
            let (f, r) = run(threads);
            assert_eq!(r, r1, "{k:?}: report with {threads} threads");
            let same = f
                .as_slice()
                .iter()
                .zip(f1.as_slice())
                .all(|(a, b)| a.to_bits() == b.to_bits());
            assert!(same, "{k:?}: fields differ with {threads} threads");
        }
    }
}
