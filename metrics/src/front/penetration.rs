//! The jet penetration of the paper: the lateral extent of the Fr = 0.15 isoline at y = 8 cm,
//! measured from each wall.
//!
//! The row at the elevation is interpolated linearly in y between the two rows of window
//! centres around it (NaN when either is NaN). Scanning from the left wall inward over the
//! row's non-NaN windows, the first pair with Fr >= threshold followed by Fr < threshold gives
//! P_jL as the x where the straight line between them crosses the threshold. From the right
//! wall the scan runs leftward and P_jR = W - x of its first crossing.

/// What the scan from one wall found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Penetration {
    /// The isoline's distance from the wall, m.
    Extent(f64),
    /// Fr >= threshold across the whole row: the jets have merged (the paper's "-").
    Merged,
    /// Fr < threshold at the wall-most window and no crossing from above to below after it:
    /// the jet region does not reach the row.
    NotReached,
    /// No window of the row ever held a particle.
    NoData,
}

impl Penetration {
    /// The distance, m, when there is one.
    pub fn value(&self) -> Option<f64> {
        match self {
            Penetration::Extent(x) => Some(*x),
            _ => None,
        }
    }

    /// Why there is no distance, in words (`None` when there is one).
    pub fn reason(&self) -> Option<&'static str> {
        match self {
            Penetration::Extent(_) => None,
            Penetration::Merged => Some("Fr >= threshold across the whole row: the jets merged"),
            Penetration::NotReached => {
                Some("Fr < threshold at the wall and no crossing: the jet does not reach the row")
            }
            Penetration::NoData => Some("no window of the row held a particle"),
        }
    }
}

impl std::fmt::Display for Penetration {
    /// The distance in m, or `nan`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.value() {
            Some(x) => write!(f, "{x}"),
            None => write!(f, "nan"),
        }
    }
}

/// The wall a scan starts from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// x = 0, scanning toward +x.
    Left,
    /// x = W, scanning toward -x.
    Right,
}

/// Fr along the row at elevation `y0`, interpolated linearly between the window-centre rows
/// around it; `fr` is row-major by y (`fr[j * x.len() + i]`), `y` increasing.
pub fn row_at(fr: &[f64], x: &[f64], y: &[f64], y0: f64) -> Vec<f64> {
    let nx = x.len();
    let j = y.partition_point(|&yc| yc <= y0).clamp(1, y.len() - 1) - 1;
    let a = (y0 - y[j]) / (y[j + 1] - y[j]);
    (0..nx)
        .map(|i| (1.0 - a) * fr[j * nx + i] + a * fr[(j + 1) * nx + i])
        .collect()
}

/// The penetration from `side` of the Fr = `threshold` isoline at elevation `y0` (m); `width`
/// is the bed width W (m).
pub fn penetration(
    fr: &[f64],
    x: &[f64],
    y: &[f64],
    y0: f64,
    threshold: f64,
    width: f64,
    side: Side,
) -> Penetration {
    let row = row_at(fr, x, y, y0);
    let mut order: Vec<usize> = (0..x.len()).filter(|&i| row[i].is_finite()).collect();
    if side == Side::Right {
        order.reverse();
    }
    if order.is_empty() {
        return Penetration::NoData;
    }
    for pair in order.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        if row[a] >= threshold && row[b] < threshold {
            let s = (row[a] - threshold) / (row[a] - row[b]);
            let xc = x[a] + s * (x[b] - x[a]);
            return Penetration::Extent(match side {
                Side::Left => xc,
                Side::Right => width - xc,
            });
        }
    }
    if order.iter().all(|&i| row[i] >= threshold) {
        Penetration::Merged
    } else {
        Penetration::NotReached
    }
}
