//! The isoline of a gridded field by marching squares: the segments where the field, linear
//! along each edge between grid points, equals a level. Squares with a NaN corner are skipped
//! (no isoline through windows that never held a particle).

/// One straight piece of an isoline: two (x, y) points, m.
pub type Segment = [(f64, f64); 2];

/// The `level` isoline of `f` (row-major by y: `f[j * x.len() + i]` at (x[i], y[j])).
///
/// A square whose corners alternate above/below (a saddle) is split by the mean of its four
/// corners: above the level, the above-corners are joined through the middle.
pub fn isoline(f: &[f64], x: &[f64], y: &[f64], level: f64) -> Vec<Segment> {
    let nx = x.len();
    let mut out = Vec::new();
    for j in 0..y.len().saturating_sub(1) {
        for i in 0..nx.saturating_sub(1) {
            // Corners counter-clockwise from the lower left.
            let p = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
            let v = p.map(|(a, b)| f[b * nx + a]);
            if v.iter().any(|z| !z.is_finite()) {
                continue;
            }
            let above = v.map(|z| z >= level);
            // The crossing on edge e (corner e to corner e + 1), when the edge crosses.
            let cross = |e: usize| -> Option<(f64, f64)> {
                let (a, b) = (e, (e + 1) % 4);
                if above[a] == above[b] {
                    return None;
                }
                let s = (level - v[a]) / (v[b] - v[a]);
                let (pa, pb) = (p[a], p[b]);
                Some((
                    x[pa.0] + s * (x[pb.0] - x[pa.0]),
                    y[pa.1] + s * (y[pb.1] - y[pa.1]),
                ))
            };
            let edges: Vec<(usize, (f64, f64))> =
                (0..4).filter_map(|e| cross(e).map(|q| (e, q))).collect();
            match edges.len() {
                2 => out.push([edges[0].1, edges[1].1]),
                4 => {
                    // Saddle: corners 0 and 2 on one side, 1 and 3 on the other.
                    let centre_above = v.iter().sum::<f64>() / 4.0 >= level;
                    let q: Vec<(f64, f64)> = edges.iter().map(|e| e.1).collect();
                    if centre_above == above[0] {
                        // Corners 0 and 2 connected: cut off corners 1 and 3.
                        out.push([q[0], q[1]]);
                        out.push([q[2], q[3]]);
                    } else {
                        // Cut off corners 0 and 2.
                        out.push([q[3], q[0]]);
                        out.push([q[1], q[2]]);
                    }
                }
                _ => {}
            }
        }
    }
    out
}
