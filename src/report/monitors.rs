//! The fluid sides' monitor files and the DEM side's step record: CSVs of numbers with one
//! header line, read by the run report and the pressure export.

use anyhow::{bail, Context, Result};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// A monitor CSV of a fluid side: a `Time` column and named value columns.
pub struct Monitor {
    path: PathBuf,
    names: Vec<String>,
    /// The `Time` column, s.
    pub time: Vec<f64>,
    values: Vec<Vec<f64>>,
}

impl Monitor {
    /// Reads a monitor file; it must have a `Time` column.
    pub fn read(path: &Path) -> Result<Self> {
        let (names, rows) = read_csv(path)?;
        let t = names
            .iter()
            .position(|n| n == "Time")
            .with_context(|| format!("{} has no Time column", path.display()))?;
        Ok(Monitor {
            path: path.to_path_buf(),
            time: rows.iter().map(|r| r[t]).collect(),
            values: (0..names.len())
                .map(|c| rows.iter().map(|r| r[c]).collect())
                .collect(),
            names,
        })
    }

    /// The column `name`, or an error naming the file and its columns.
    pub fn column(&self, name: &str) -> Result<&[f64]> {
        match self.names.iter().position(|n| n == name) {
            Some(c) => Ok(&self.values[c]),
            None => bail!(
                "{} has no column {name:?} (columns: {})",
                self.path.display(),
                self.names.join(", ")
            ),
        }
    }
}

/// A CSV of numbers with one header line; empty cells read as 0 (the records leave optional
/// timings empty). A cell that is not a number is an error naming the file, row and column.
pub fn read_csv(path: &Path) -> Result<(Vec<String>, Vec<Vec<f64>>)> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut lines = text.lines();
    let names: Vec<String> = lines
        .next()
        .with_context(|| format!("{} is empty", path.display()))?
        .split(',')
        .map(|s| s.trim().to_string())
        .collect();
    let mut rows = Vec::new();
    for (i, l) in lines.enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let cells: Vec<&str> = l.split(',').collect();
        if cells.len() != names.len() {
            bail!(
                "{} row {}: {} cells, the header has {}",
                path.display(),
                i + 2,
                cells.len(),
                names.len()
            );
        }
        let row = cells
            .iter()
            .zip(&names)
            .map(|(c, name)| match c.trim() {
                "" => Ok(0.0),
                s => s.parse::<f64>().with_context(|| {
                    format!(
                        "{} row {}, column {name}: {s:?} is not a number",
                        path.display(),
                        i + 2
                    )
                }),
            })
            .collect::<Result<Vec<f64>>>()?;
        rows.push(row);
    }
    Ok((names, rows))
}

/// The outlet's area-averaged pressure (Pa) of `fluid/monitors/outletPressure.csv` in the
/// folder `monitors`, keyed by the bits of its `Time` (s): the other monitors are written at the
/// same fluid steps, so a difference to the outlet matches times exactly.
pub fn outlet_pressure_by_time(monitors: &Path) -> Result<HashMap<u64, f64>> {
    let outlet = Monitor::read(&monitors.join("outletPressure.csv"))?;
    Ok(outlet
        .time
        .iter()
        .zip(outlet.column("areaAverage(p)")?)
        .map(|(t, p)| (t.to_bits(), *p))
        .collect())
}

/// The inlet plane's area-averaged pressure minus the outlet's (Pa) at each `Time` (s) both
/// monitors in the folder `monitors` hold, and the inlet plane's area (m^2: the bed-area
/// monitor, the fluid cross-section where the gas enters).
pub fn inlet_minus_outlet(monitors: &Path) -> Result<(Vec<(f64, f64)>, f64)> {
    let inlet = Monitor::read(&monitors.join("inletPressure.csv"))?;
    let p_in = inlet.column("areaAverage(p)")?;
    let area = *inlet
        .column("Area")?
        .last()
        .context("inletPressure.csv has no rows")?;
    let p_out = outlet_pressure_by_time(monitors)?;
    let series = inlet
        .time
        .iter()
        .zip(p_in)
        .filter_map(|(t, p)| p_out.get(&t.to_bits()).map(|q| (*t, p - q)))
        .collect();
    Ok((series, area))
}
