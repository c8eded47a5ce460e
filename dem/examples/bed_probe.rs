//! Makes the settled bed of a scene (no cache) and prints the time of each stage and the bed's
//! figures: `cargo run --release -p dem --example bed_probe -- SCENE.toml [MAX_RELAX_STEPS] [SEED]
//! [block|bed]` (the route: the unloaded block tiled, the default, or the whole tiled bed
//! unloaded).

use dem::packing::{settled_bed, BedOptions, BedSpec, RelaxLimits, Route};
use std::sync::Arc;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let text = std::fs::read_to_string(&args[1]).expect("scene file");
    let sc = dem::Scene::from_str(&text, "probe").expect("scene");
    let seed = args.get(3).map_or(1, |s| s.parse().expect("seed"));
    let mut spec = BedSpec::from_scene(&sc, seed, 10.0).expect("spec");
    spec.route = match args.get(4).map(String::as_str) {
        None | Some("block") => Route::UnloadBlock,
        Some("bed") => Route::UnloadBed,
        Some(r) => panic!("route {r}: block or bed"),
    };
    let max_steps = args.get(2).map_or(50_000, |s| s.parse().expect("steps"));
    let t0 = Instant::now();
    let opts = BedOptions {
        no_cache: true,
        relax: Some(RelaxLimits {
            max_steps,
            ..Default::default()
        }),
        stage: Some(Arc::new(move |s: &str| {
            eprintln!("{:8.2} s: {s}", t0.elapsed().as_secs_f64())
        })),
        ..Default::default()
    };
    let bed = settled_bed(&spec, &text, &opts).expect("bed");
    println!("{:#?}\n{:#?}", bed.metrics, bed.timings);
}
