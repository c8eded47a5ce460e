//! Running LIGGGHTS and reading its loop rate (also compiled into `jetbed bench mpi`).

use super::*;

/// Runs LIGGGHTS on `input` in `dir` with `np` MPI ranks (1: no mpirun); returns the log text.
pub(crate) fn run_liggghts(dir: &Path, input: &str, np: usize, log: &str) -> Result<String> {
    let inp = dir.join(format!("{log}.in"));
    std::fs::write(&inp, input)?;
    let mut cmd = if np > 1 {
        let mut c = Command::new("mpirun");
        c.args(["--allow-run-as-root", "-np", &np.to_string(), "liggghts"]);
        c
    } else {
        Command::new("liggghts")
    };
    // Screen output goes to a file: `-screen none` crashes LIGGGHTS 3.8 in insert/pack
    // (Region::reset_random prints to the null screen).
    let screen = std::fs::File::create(dir.join(format!("{log}.screen")))?;
    cmd.current_dir(dir)
        .args(["-echo", "none", "-log"])
        .arg(format!("{log}.log"))
        .arg("-in")
        .arg(&inp)
        .stdout(screen);
    let st = cmd
        .status()
        .context("starting liggghts (run scripts/setup_liggghts.sh)")?;
    let text = std::fs::read_to_string(dir.join(format!("{log}.log"))).unwrap_or_default();
    if !st.success() || text.contains("ERROR") {
        let tail: String = text.lines().rev().take(15).collect::<Vec<_>>().join("\n");
        bail!("liggghts failed ({st}) in {}: ...{tail}", dir.display());
    }
    Ok(text)
}

/// LIGGGHTS particle-steps per second from the `Loop time of T on P procs for S steps with N atoms` line.
pub(crate) fn loop_rate(log: &str) -> Result<f64> {
    let l = log
        .lines()
        .rev()
        .find(|l| l.starts_with("Loop time of"))
        .context("no Loop time line")?;
    let w: Vec<&str> = l.split_whitespace().collect();
    let t: f64 = w[3].parse()?;
    let steps: f64 = w[8].parse()?;
    let atoms: f64 = w[11].trim_end_matches(',').parse()?;
    Ok(steps * atoms / t)
}
