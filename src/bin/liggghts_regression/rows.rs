//! The comparison rows: a quantity of both engines, its rule and its verdict.

/// How a row passes.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Rule {
    /// |a - b| / max(|a|, |b|, floor) <= tol.
    Rel { tol: f64, floor: f64 },
    /// |a - b| <= tol.
    Abs { tol: f64 },
    /// ours / liggghts - 1 >= tol (throughput goal).
    AtLeast { tol: f64 },
    /// Both values <= tol (e.g. residual kinetic energy fractions).
    BothBelow { tol: f64 },
    /// Both values within tol of an analytic target (e.g. floor load / weight = 1).
    BothNear { target: f64, tol: f64 },
}

/// One row of the comparison.
pub(crate) struct Row {
    pub(crate) scene: String,
    pub(crate) quantity: String,
    pub(crate) liggghts: f64,
    pub(crate) ours: f64,
    pub(crate) rel_diff: f64,
    pub(crate) tolerance: f64,
    pub(crate) pass: bool,
}

impl Row {
    pub(crate) fn new(scene: &str, quantity: &str, lig: f64, ours: f64, rule: Rule) -> Row {
        let (rel_diff, tolerance, pass) = match rule {
            Rule::Rel { tol, floor } => {
                let s = lig.abs().max(ours.abs()).max(floor);
                let r = if s > 0.0 { (lig - ours).abs() / s } else { 0.0 };
                (r, tol, r <= tol)
            }
            Rule::Abs { tol } => {
                let r = (lig - ours).abs();
                (r, tol, r <= tol)
            }
            Rule::AtLeast { tol } => {
                let r = ours / lig - 1.0;
                (r, tol, r >= tol)
            }
            Rule::BothBelow { tol } => (lig.max(ours), tol, lig <= tol && ours <= tol),
            Rule::BothNear { target, tol } => {
                let r = (lig - target).abs().max((ours - target).abs()) / target.abs();
                (r, tol, r <= tol)
            }
        };
        Row {
            scene: scene.into(),
            quantity: quantity.into(),
            liggghts: lig,
            ours,
            rel_diff,
            tolerance,
            pass: pass && lig.is_finite() && ours.is_finite(),
        }
    }
}
