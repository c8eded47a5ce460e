//! Several machines: `jetbed couple --hostfile FILE` places the DEM ranks on the hosts of an
//! MPI hostfile and every OpenFOAM processor on the host of the DEM rank that exchanges its
//! cells, since a pair talks through shared memory (iceoryx2), which does not cross hosts.
//! The DEM ranks fill the hosts' slots in the file's order; the processors follow their
//! ranks. Each side's `mpirun` gets a hostfile of its own, written into the run folder
//! (`hosts_dem.txt`, `hosts_fluid.txt`: the hosts in order, each with the count of that side's
//! processes on it), and maps its ranks by slot, so that rank i lands on the i-th slot.

use anyhow::{bail, Context, Result};
use std::path::Path;

/// One host of a hostfile: its name and how many processes it takes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HostSlots {
    /// The host's name, as mpirun reaches it.
    pub host: String,
    /// Processes it takes (`slots=N`; 1 when not given, as mpirun counts it).
    pub slots: usize,
}

/// Reads the hostfile at `path`: one host per line, `NAME [slots=N]`, `#` starting a comment.
///
/// # Errors
/// An unreadable file, no host, a repeated host, or a line of another form (naming the line
/// and the allowed form).
pub fn read_hostfile(path: &Path) -> Result<Vec<HostSlots>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading the hostfile {}", path.display()))?;
    parse_hostfile(&text).map_err(|e| anyhow::anyhow!("hostfile {}: {e}", path.display()))
}

/// The hosts of hostfile text `text` ([`read_hostfile`]'s form).
fn parse_hostfile(text: &str) -> std::result::Result<Vec<HostSlots>, String> {
    let mut hosts: Vec<HostSlots> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let mut words = line.split_whitespace();
        let host = words.next().unwrap_or_default().to_string();
        let slots = match (words.next(), words.next()) {
            (None, _) => Some(1),
            (Some(w), None) => w
                .strip_prefix("slots=")
                .and_then(|n| n.parse::<usize>().ok())
                .filter(|&n| n >= 1),
            _ => None,
        };
        let Some(slots) = slots else {
            return Err(format!(
                "line {}: '{line}'; allowed: NAME [slots=N], N >= 1",
                i + 1
            ));
        };
        if hosts.iter().any(|h| h.host == host) {
            return Err(format!(
                "line {}: host {host} listed twice; allowed: each host once",
                i + 1
            ));
        }
        hosts.push(HostSlots { host, slots });
    }
    if hosts.is_empty() {
        return Err("no host; allowed: one host per line, NAME [slots=N]".into());
    }
    Ok(hosts)
}

/// The host (index into `hosts`) of each of `ranks` DEM ranks: the hosts' slots filled in
/// order.
///
/// # Errors
/// More ranks than the hosts' slots.
pub fn place_ranks(hosts: &[HostSlots], ranks: usize) -> Result<Vec<usize>> {
    let slots: usize = hosts.iter().map(|h| h.slots).sum();
    if ranks > slots {
        bail!("--ranks {ranks}: the hostfile has {slots} slots; allowed: at most {slots} DEM ranks (one per slot)");
    }
    Ok(hosts
        .iter()
        .enumerate()
        .flat_map(|(i, h)| std::iter::repeat_n(i, h.slots))
        .take(ranks)
        .collect())
}

/// The host of each fluid processor j: the host of the DEM rank `owners[j]` that exchanges
/// its cells (`rank_host` from [`place_ranks`]).
///
/// # Errors
/// Processors whose hosts do not come in the hostfile's order (mpirun's mapping by slot
/// could not place them).
pub fn place_processors(rank_host: &[usize], owners: &[usize]) -> Result<Vec<usize>> {
    let hosts: Vec<usize> = owners.iter().map(|&r| rank_host[r]).collect();
    if let Some(j) = hosts.windows(2).position(|w| w[1] < w[0]) {
        bail!(
            "OpenFOAM processors {j} and {} pair with DEM ranks {} and {} on hosts out of the hostfile's order; allowed: a cut whose processors follow the ranks' order",
            j + 1,
            owners[j],
            owners[j + 1]
        );
    }
    Ok(hosts)
}

/// The hostfile text of processes placed on `placed` (a host index each, ascending): every
/// host that takes any, in order, with its count.
pub fn hostfile_text(hosts: &[HostSlots], placed: &[usize]) -> String {
    let mut out = String::new();
    for (i, h) in hosts.iter().enumerate() {
        let n = placed.iter().filter(|&&p| p == i).count();
        if n > 0 {
            out.push_str(&format!("{} slots={n}\n", h.host));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hosts(list: &[(&str, usize)]) -> Vec<HostSlots> {
        list.iter()
            .map(|&(h, s)| HostSlots {
                host: h.into(),
                slots: s,
            })
            .collect()
    }

    /// The hostfile's form: names, slots (1 by default), comments; bad lines named.
    #[test]
    fn hostfiles_are_read_and_bad_lines_named() {
        let got = parse_hostfile("# nodes\nnode1 slots=4\n\nnode2   # one slot\n").unwrap();
        assert_eq!(got, hosts(&[("node1", 4), ("node2", 1)]));
        for (text, says) in [
            ("node1 slots=0\n", "line 1"),
            ("node1 cpus=4\n", "allowed: NAME [slots=N]"),
            ("node1 slots=2 max=3\n", "line 1"),
            ("a\nb\na slots=2\n", "line 3: host a listed twice"),
            ("# nothing\n", "no host"),
        ] {
            let e = parse_hostfile(text).unwrap_err();
            assert!(e.contains(says), "{text:?}: {e}");
        }
    }

    /// Ranks fill the slots in order; each processor goes to its rank's host; each side's
    /// hostfile counts its own processes per host.
    #[test]
    fn processors_follow_the_ranks_that_exchange_their_cells() {
        let h = hosts(&[("a", 2), ("b", 2), ("c", 4)]);
        let ranks = place_ranks(&h, 4).unwrap();
        assert_eq!(ranks, vec![0, 0, 1, 1]);
        // 4 ranks, 4 processors: one each
        assert_eq!(place_processors(&ranks, &[0, 1, 2, 3]).unwrap(), ranks);
        // 4 ranks, 2 processors (ranks 0 and 2 exchange them)
        let fluid = place_processors(&ranks, &[0, 2]).unwrap();
        assert_eq!(fluid, vec![0, 1]);
        assert_eq!(hostfile_text(&h, &ranks), "a slots=2\nb slots=2\n");
        assert_eq!(hostfile_text(&h, &fluid), "a slots=1\nb slots=1\n");
        // 4 ranks, 8 processors (two per rank)
        let eight = place_processors(&ranks, &[0, 0, 1, 1, 2, 2, 3, 3]).unwrap();
        assert_eq!(hostfile_text(&h, &eight), "a slots=4\nb slots=4\n");
        let e = place_ranks(&h, 9).unwrap_err();
        assert!(format!("{e}").contains("at most 8 DEM ranks"), "{e}");
        let e = place_processors(&ranks, &[2, 0]).unwrap_err();
        assert!(
            format!("{e}").contains("out of the hostfile's order"),
            "{e}"
        );
    }
}
