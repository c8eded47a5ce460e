//! Times deposition and interpolation of random particles:
//! `cargo run --release -p coupling --example deposit_timing -- PARTICLES CELLS_X [--sorted]`
//! (a cubic all-fluid grid of CELLS_X^3 cells, beads of radius 0.4 dx).

use coupling::{
    CouplingGrid, DemFields, DepositOptions, Depositor, DragWeights, FluidFieldsView,
    GasAtParticle, Interpolator, Kernel, Particles,
};
use std::time::Instant;

fn main() {
    let a: Vec<usize> = std::env::args()
        .skip(1)
        .filter(|s| !s.starts_with("--"))
        .map(|s| s.parse().expect("integer arguments"))
        .collect();
    let (np, nx) = (
        a.first().copied().unwrap_or(1_000_000),
        a.get(1).copied().unwrap_or(100),
    );
    let dx = 1e-3;
    let g = CouplingGrid::all_fluid([0.0; 3], dx, [nx; 3]).unwrap();
    let n = g.n_cells();
    // Deterministic scatter (a simple LCG), no rand dependency in examples.
    let mut s = 12345u64;
    let mut next = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let len = nx as f64 * dx;
    let mut x: Vec<[f64; 3]> = (0..np)
        .map(|_| [next() * len, next() * len, next() * len])
        .collect();
    let sorted = std::env::args().any(|a| a == "--sorted");
    if sorted {
        // Order particles by the cell that holds them, as a cell-sorted DEM keeps them.
        x.sort_by_key(|p| {
            let c = g.cell_of(*p);
            g.index(c[0], c[1], c[2])
        });
    }
    let r = vec![0.4 * dx * 0.5; np];
    let u = vec![[0.1, 0.2, 0.3]; np];
    let b = vec![1e4; np];
    let mut dep = Depositor::new(&g);
    let mut f = DemFields::new(n);
    let opts = DepositOptions {
        kernel: Kernel::Trilinear,
        max_solid_fraction: 0.7,
    };
    let p = Particles {
        positions: &x,
        radii: &r,
        velocities: &u,
        beta: DragWeights::Beta(&b),
    };
    dep.deposit(&g, &p, &opts, &mut f).unwrap();
    let t = Instant::now();
    let rep = dep.deposit(&g, &p, &opts, &mut f).unwrap();
    let t_dep = t.elapsed().as_secs_f64() * 1e3;
    let fluid = vec![0.5; 6 * n];
    let view = FluidFieldsView::new(n, &fluid).unwrap();
    let mut out = vec![GasAtParticle::default(); np];
    let mut ip = Interpolator::new(Kernel::Trilinear);
    let t = Instant::now();
    ip.interpolate(&g, &view, Some(f.eps_g()), &x, &r, &mut out)
        .unwrap();
    let t_int = t.elapsed().as_secs_f64() * 1e3;
    println!(
        "particles: {np} ({})",
        if sorted {
            "cell-sorted"
        } else {
            "random order"
        }
    );
    println!("cells: {n}");
    println!("deposit_ms: {t_dep:.1}");
    println!("interpolate_ms: {t_int:.1}");
    println!(
        "volume_rel_error: {:e}",
        (rep.deposited_volume - rep.particle_volume).abs() / rep.particle_volume
    );
}
