//! `jetbed report front` and `jetbed export front`: the front-face Froude map, the jet
//! penetrations and the mean Fr from a front-face particle record, and the record as CSV.
//!
//! Everything is computed before anything is written; outputs are written under temporary
//! names in the output folder and renamed into place, so a failure leaves earlier outputs as
//! they were.

use anyhow::{bail, ensure, Context, Result};
use metrics::front::csv_io::{CsvReader, CsvWriter};
use metrics::front::figure::draw_front_map;
use metrics::front::{front_map, FrontMap, FroudeSettings, RecordReader};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Where a run writes its front-face record, relative to the run folder.
pub const RUN_RECORD: &str = "dem/front.bin";

/// The bed width W (m) of the scene's `jet_bed` wall and its particle diameter d_p (m): of the
/// DEM's particles, the parcels of a coarse-grained scene.
pub fn scene_geometry(path: &Path) -> Result<(f64, f64)> {
    let (width, dp, _) = scene_geometry_and_alpha(path)?;
    Ok((width, dp))
}

/// As [`scene_geometry`], with the scene's coarse-graining factor alpha (1 without
/// `[fidelity]`): the real beads' diameter is d_p / alpha.
fn scene_geometry_and_alpha(path: &Path) -> Result<(f64, f64, f64)> {
    let scene = scene::Scene::from_file(path)
        .with_context(|| format!("reading the scene {}", path.display()))?;
    let bed = coupled_dem::bed::bed_geometry(scene.dem()?, path)?;
    Ok((bed.width, bed.particle_diameter, scene.coarse_grain()))
}

/// The record an input names: a `.bin` or `.csv` file, or a run folder's `dem/front.bin`.
enum Source {
    Binary(PathBuf),
    Csv(PathBuf),
}

fn source(input: &Path) -> Result<Source> {
    if input.is_dir() {
        let bin = input.join(RUN_RECORD);
        ensure!(
            bin.is_file(),
            "{} is a folder without {RUN_RECORD}: give a run folder whose DEM side wrote a front-face record, or a .bin / .csv record",
            input.display()
        );
        return Ok(Source::Binary(bin));
    }
    match input.extension().and_then(|e| e.to_str()) {
        Some("bin") => Ok(Source::Binary(input.to_path_buf())),
        Some("csv") => Ok(Source::Csv(input.to_path_buf())),
        _ => bail!(
            "{}: not a front-face record: expected a .bin or .csv file or a run folder with {RUN_RECORD}",
            input.display()
        ),
    }
}

/// The map of the record `input` for the scene's bed, `depth` in particle diameters.
pub fn compute(input: &Path, scene: &Path, depth: f64) -> Result<FrontMap> {
    let (width, dp, alpha) = scene_geometry_and_alpha(scene)?;
    let mut settings = FroudeSettings::study(width, dp);
    // Fr of the real beads the parcels stand for; the depth filter stays in the record's
    // particle diameters (the layer of parcels at the face, the layer the PIV sees)
    settings.froude_diameter = dp / alpha;
    settings.depth = depth;
    settings.validate().context("--depth")?;
    let map = match source(input)? {
        Source::Binary(path) => {
            let mut reader = RecordReader::open(&path)?;
            settings
                .check_record(&reader.header())
                .with_context(|| format!("{} against {}", path.display(), scene.display()))?;
            let map = front_map(&mut reader, settings)
                .with_context(|| format!("{} against {}", path.display(), scene.display()))?;
            if let Some(t) = reader.truncation() {
                eprintln!("warning: {}: {t}", path.display());
            }
            map
        }
        Source::Csv(path) => front_map(CsvReader::open(&path)?, settings)
            .with_context(|| format!("{} against {}", path.display(), scene.display()))?,
    };
    ensure!(
        map.frames > 0,
        "{}: the record has no frame",
        input.display()
    );
    Ok(map)
}

/// `jetbed report front`: prints the numbers, writes froude_map.csv and froude_map.png.
pub fn report(input: &Path, scene: &Path, depth: f64, out: Option<&Path>) -> Result<()> {
    let map = compute(input, scene, depth)?;
    let out = out.map_or_else(|| super::files::beside(input, "front"), Path::to_path_buf);
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let mut staged = super::files::Staged::default();
    write_map_csv(&map, &staged.temp_for(&out.join("froude_map.csv")))?;
    draw_front_map(&map, &staged.temp_for(&out.join("froude_map.png")))?;
    staged.commit()?;
    for (name, p) in [
        ("penetration_left", map.penetration_left),
        ("penetration_right", map.penetration_right),
    ] {
        println!("{name}: {p}");
        if let Some(why) = p.reason() {
            eprintln!("note: {name} is nan: {why}");
        }
    }
    println!("fr_mean: {}", super::files::number(map.fr_mean));
    println!("frames: {}", map.frames);
    println!("outputs: {}", out.display());
    Ok(())
}

/// froude_map.csv: `x,y,fr` per window centre (m, m, -), `nan` where never occupied.
fn write_map_csv(map: &FrontMap, path: &Path) -> Result<()> {
    let mut text = String::from("x,y,fr\n");
    for (j, y) in map.y.iter().enumerate() {
        for (i, x) in map.x.iter().enumerate() {
            text.push_str(&format!("{x},{y},{}\n", super::files::number(map.at(i, j))));
        }
    }
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}

/// `jetbed export front`: the binary record `input` as the CSV `csv`.
pub fn export(input: &Path, csv: &Path) -> Result<()> {
    let tmp = csv.with_extension("partial.csv");
    let outcome = export_to(input, &tmp);
    match outcome {
        Ok((frames, rows, empty)) => {
            std::fs::rename(&tmp, csv).with_context(|| format!("writing {}", csv.display()))?;
            if empty > 0 {
                eprintln!(
                    "warning: {empty} frames without particles have no CSV row and are not in {}",
                    csv.display()
                );
            }
            println!("frames: {frames}");
            println!("rows: {rows}");
            println!("outputs: {}", csv.display());
            Ok(())
        }
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// Writes the CSV to `tmp`; returns (frames, rows, empty frames).
fn export_to(input: &Path, tmp: &Path) -> Result<(u64, u64, u64)> {
    let mut reader = RecordReader::open(input)?;
    let file = std::fs::File::create(tmp).with_context(|| format!("creating {}", tmp.display()))?;
    let mut w = CsvWriter::new(std::io::BufWriter::new(file))?;
    let (mut frames, mut rows, mut empty) = (0, 0, 0);
    for frame in &mut reader {
        let frame = frame?;
        frames += 1;
        rows += frame.particles.len() as u64;
        if !w.write_frame(&frame)? {
            empty += 1;
        }
    }
    if let Some(t) = reader.truncation() {
        eprintln!("warning: {}: {t}", input.display());
    }
    w.finish()?
        .flush()
        .with_context(|| format!("writing {}", tmp.display()))?;
    Ok((frames, rows, empty))
}
