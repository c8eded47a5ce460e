//! Extending a run: two texts of one scene that differ only in where the run ends. A coupled
//! run that finished at its `fluid.end_time` can be continued to a later one from its last
//! checkpoint (the state at the old end is the state a straight run has there), so the
//! launcher and the DEM side's resume accept a scene whose only change is a later end: the
//! keys `fluid.end_time` and `simulation.duration`. Any other change (a bead, a law, a
//! cadence) makes the checkpoint belong to another run.

use crate::error::{Result, SceneError};

/// The keys that say where a run ends: (section, key).
pub const END_KEYS: [(&str, &str); 2] = [("fluid", "end_time"), ("simulation", "duration")];

/// The end of a run as one scene text states it, s: `fluid.end_time` (a coupled scene's clock),
/// else `simulation.duration`.
fn end_of(t: &toml::Table) -> Option<f64> {
    END_KEYS.iter().find_map(|(sec, key)| {
        let v = t.get(*sec)?.as_table()?.get(*key)?;
        v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
    })
}

/// The scene table without its end keys.
fn without_end(mut t: toml::Table) -> toml::Table {
    for (sec, key) in END_KEYS {
        if let Some(s) = t.get_mut(sec).and_then(toml::Value::as_table_mut) {
            s.remove(key);
        }
    }
    t
}

fn parse(text: &str, origin: &str) -> Result<toml::Table> {
    text.parse()
        .map_err(|e: toml::de::Error| SceneError::Parse {
            path: origin.into(),
            message: e.to_string(),
        })
}

/// How a scene's new text relates to the text a run was made with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Change {
    /// The same text.
    Same,
    /// The same scene ending later: (old end, new end), s.
    LaterEnd(f64, f64),
    /// Anything else: another scene, or the same one ending at or before the old end.
    Other,
}

/// Compares the text `new` of a scene with the text `old` its run was made with (both merged
/// texts, as [`crate::base::merged_text`] gives them).
///
/// # Errors
/// [`SceneError::Parse`] if either text is not TOML.
pub fn compare(old: &str, new: &str) -> Result<Change> {
    if old == new {
        return Ok(Change::Same);
    }
    let (a, b) = (parse(old, "the run's scene")?, parse(new, "the scene")?);
    let (Some(e0), Some(e1)) = (end_of(&a), end_of(&b)) else {
        return Ok(Change::Other);
    };
    if e1.partial_cmp(&e0) != Some(std::cmp::Ordering::Greater) || without_end(a) != without_end(b)
    {
        return Ok(Change::Other);
    }
    Ok(Change::LaterEnd(e0, e1))
}

#[cfg(test)]
mod tests {
    use super::*;

    const RUN: &str =
        "name = \"x\"\n[simulation]\nduration = 1.0\n[fluid]\nend_time = 1.0\ndt = 1e-4\n";

    #[test]
    fn a_later_end_is_an_extension_and_anything_else_is_not() {
        assert_eq!(compare(RUN, RUN).unwrap(), Change::Same);
        let later = RUN.replace("= 1.0", "= 2.5");
        assert_eq!(compare(RUN, &later).unwrap(), Change::LaterEnd(1.0, 2.5));
        // the coupled clock alone may move; an integer end reads as seconds
        let fluid_only = RUN.replace("end_time = 1.0", "end_time = 3");
        assert_eq!(
            compare(RUN, &fluid_only).unwrap(),
            Change::LaterEnd(1.0, 3.0)
        );
        let earlier = RUN.replace("= 1.0", "= 0.5");
        assert_eq!(compare(RUN, &earlier).unwrap(), Change::Other);
        let other = later.replace("dt = 1e-4", "dt = 2e-4");
        assert_eq!(compare(RUN, &other).unwrap(), Change::Other);
        // formatting alone is not a change of the scene
        let spaced = RUN
            .replace("duration = 1.0", "duration   =   1.0")
            .replace("= 1.0\ndt", "= 2.0\ndt");
        assert_eq!(compare(RUN, &spaced).unwrap(), Change::LaterEnd(1.0, 2.0));
        assert!(compare(RUN, "[fluid\n").is_err());
    }
}
