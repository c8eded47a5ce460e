//! The checkpoint policy every side of a coupled run follows, so that the launcher finds a step
//! both sides can restart from: a side writes its state after fluid step K as `step_K` files
//! (K zero-padded to 9 digits) every `checkpoint_every` steps and at its end, and after each
//! write keeps only the two largest multiples of `every` and the newest step. Two multiples,
//! because a kill can fall between the two sides' writes of the same step: then the older one
//! is the newest step both have.

use std::path::Path;

/// The file stem of the checkpoint after fluid step `k`: `step_000000030`.
pub fn step_stem(k: u64) -> String {
    format!("step_{k:09}")
}

/// The step K of a file named `step_K.<ext>` (`ext` without the dot), if it is one.
pub fn step_of(file_name: &str, ext: &str) -> Option<u64> {
    file_name
        .strip_prefix("step_")?
        .strip_suffix(ext)?
        .strip_suffix('.')?
        .parse()
        .ok()
}

/// The step K of a file named `step_K.<anything>` (`step_K.bin`, `step_K.txt`,
/// `step_K.rank_0.bin`), if it is one.
pub fn step_of_any(file_name: &str) -> Option<u64> {
    let (k, _) = file_name.strip_prefix("step_")?.split_once('.')?;
    k.parse().ok()
}

/// Of the checkpointed `steps`, those the policy keeps after writing `newest`: the two largest
/// multiples of `every` and `newest` itself (sorted, without repeats).
pub fn kept_steps(steps: &[u64], every: u64, newest: u64) -> Vec<u64> {
    let mut multiples: Vec<u64> = steps
        .iter()
        .copied()
        .filter(|k| every > 0 && k % every == 0)
        .collect();
    multiples.sort_unstable();
    multiples.dedup();
    let mut keep: Vec<u64> = multiples.into_iter().rev().take(2).collect();
    keep.push(newest);
    keep.sort_unstable();
    keep.dedup();
    keep
}

/// Applies the policy in `dir` after writing step `newest`: the steps present are those with a
/// `step_K.<exts[0]>` file; every `step_K.<ext>` (for each of `exts`) of a step not kept is
/// removed.
///
/// # Errors
/// When `dir` cannot be read (a file that cannot be removed is left; the next write retries).
pub fn prune(dir: &Path, every: u64, newest: u64, exts: &[&str]) -> std::io::Result<()> {
    let Some(key) = exts.first() else {
        return Ok(());
    };
    let steps: Vec<u64> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok())
        .filter_map(|e| step_of(&e.file_name().to_string_lossy(), key))
        .collect();
    let keep = kept_steps(&steps, every, newest);
    for k in steps.into_iter().filter(|k| !keep.contains(k)) {
        for ext in exts {
            let _ = std::fs::remove_file(dir.join(format!("{}.{ext}", step_stem(k))));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        assert_eq!(step_stem(30), "step_000000030");
        assert_eq!(step_of("step_000000030.bin", "bin"), Some(30));
        assert_eq!(step_of("step_000000030.txt", "bin"), None);
        assert_eq!(step_of("step_000000030bin", "bin"), None);
        assert_eq!(step_of("latest.bin", "bin"), None);
        assert_eq!(step_of_any("step_000000030.rank_1.bin"), Some(30));
        assert_eq!(step_of_any("step_000000030.txt"), Some(30));
        assert_eq!(step_of_any("step_000000030"), None);
        assert_eq!(step_of_any("checkpoint.bin"), None);
    }

    #[test]
    fn keeps_two_multiples_and_the_newest() {
        // every 10: written 10, 20, 30 and the end at 34
        assert_eq!(kept_steps(&[10, 20, 30, 34], 10, 34), vec![20, 30, 34]);
        // the newest is itself a multiple
        assert_eq!(kept_steps(&[10, 20, 30], 10, 30), vec![20, 30]);
        // nothing older yet
        assert_eq!(kept_steps(&[5], 10, 5), vec![5]);
    }

    #[test]
    fn prune_removes_every_extension_of_the_steps_dropped() {
        let dir = std::env::temp_dir().join(format!("ckpt_policy_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for k in [10u64, 20, 30, 34] {
            for ext in ["txt", "bin"] {
                std::fs::write(dir.join(format!("{}.{ext}", step_stem(k))), "x").unwrap();
            }
        }
        std::fs::write(dir.join("checkpoint.bin"), "x").unwrap();
        prune(&dir, 10, 34, &["txt", "bin"]).unwrap();
        let mut left: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        left.sort();
        assert_eq!(
            left,
            [
                "checkpoint.bin",
                "step_000000020.bin",
                "step_000000020.txt",
                "step_000000030.bin",
                "step_000000030.txt",
                "step_000000034.bin",
                "step_000000034.txt"
            ]
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
