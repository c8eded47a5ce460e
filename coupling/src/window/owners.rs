//! Who owns which cells: the grid's cells cut into equal boxes of cell layers (slabs along one
//! axis, or a Px x Py x Pz grid of boxes, numbered ix + Px (iy + Py iz)), and which DEM rank
//! exchanges each box of the fluid side's when the fluid side's boxes are not the ranks'.

use super::CellBox;
use crate::error::{CouplingError, Result};

/// The bounds of `n` layers split into `parts` blocks of (nearly) equal thickness: `parts + 1`
/// values rising from 0 to `n` (equal values where a block is empty, `parts > n`).
pub fn equal_cuts(n: usize, parts: usize) -> Vec<usize> {
    (0..=parts).map(|p| p * n / parts).collect()
}

/// The boxes of the grid of owners with the layer bounds `cuts` along each axis (each as
/// [`equal_cuts`] gives them), in rank order: rank r = ix + Px (iy + Py iz), as the DEM
/// ranks' grid of boxes numbers its boxes.
pub fn boxes_of(cuts: &[Vec<usize>; 3]) -> Vec<CellBox> {
    let shape: [usize; 3] = std::array::from_fn(|a| cuts[a].len().saturating_sub(1));
    let mut out = Vec::with_capacity(shape.iter().product());
    for iz in 0..shape[2] {
        for iy in 0..shape[1] {
            for ix in 0..shape[0] {
                let i = [ix, iy, iz];
                out.push(CellBox {
                    lo: std::array::from_fn(|a| cuts[a][i[a]]),
                    hi: std::array::from_fn(|a| cuts[a][i[a] + 1]),
                });
            }
        }
    }
    out
}

/// The shape (owners along x, y, z) of the grid of owners of `ranks` DEM ranks that each
/// exchange their own cells of a grid of `counts` cells: `grid` when given (a Px x Py x Pz
/// grid of boxes, as the DEM ranks' `--grid`), else slabs along [`cut_axis`].
///
/// # Errors
/// A `grid` whose product is not `ranks`.
pub fn owner_shape(
    counts: [usize; 3],
    ranks: usize,
    grid: Option<[usize; 3]>,
) -> Result<[usize; 3]> {
    match grid {
        Some(g) if g.iter().product::<usize>() != ranks => Err(CouplingError::OutOfRange {
            field: "grid of cell owners (product of its counts)",
            value: g.iter().product::<usize>() as f64,
            allowed: "the number of DEM ranks",
        }),
        Some(g) => Ok(g),
        None => {
            let mut s = [1; 3];
            s[cut_axis(counts)] = ranks;
            Ok(s)
        }
    }
}

/// The layer bounds along each axis of the grid of owners of shape `shape` on a grid of
/// `counts` cells: equal blocks ([`equal_cuts`]) along every axis.
pub fn owner_cuts(counts: [usize; 3], shape: [usize; 3]) -> [Vec<usize>; 3] {
    std::array::from_fn(|a| equal_cuts(counts[a], shape[a]))
}

/// The cells each DEM rank owns when every rank exchanges its own cells with the fluid side:
/// the boxes of the grid of owners of shape `shape` ([`owner_shape`]), in rank order. The
/// DEM side, the native fluid side and the OpenFOAM case generator all cut by this.
pub fn owner_boxes(counts: [usize; 3], shape: [usize; 3]) -> Vec<CellBox> {
    boxes_of(&owner_cuts(counts, shape))
}

/// The horizontal axis (x or z; y is the vertical of the scenes, up from the distributor) of
/// a grid of `counts` cells with the more cells (x on a tie): the axis along which DEM ranks
/// on slabs that each exchange their own cells cut the grid and the bed. Cutting across the
/// height would give the upper ranks the freeboard's cells and few particles; across the
/// width, equal blocks of cells hold alike shares of a bed that fills the width.
pub fn cut_axis(counts: [usize; 3]) -> usize {
    if counts[2] > counts[0] {
        2
    } else {
        0
    }
}

/// Parses a grid of ranks `PxxPyxPz` (for example `2x2x1`: ranks along x, y and z), the form
/// of every `--grid` option (the DEM ranks' boxes, the cell owners').
///
/// # Errors
/// A text naming the option, the text and the allowed form.
pub fn parse_shape(text: &str) -> std::result::Result<[usize; 3], String> {
    let parts: Vec<Option<usize>> = text
        .split('x')
        .map(|s| s.trim().parse::<usize>().ok().filter(|&n| n > 0))
        .collect();
    match parts[..] {
        [Some(a), Some(b), Some(c)] => Ok([a, b, c]),
        _ => Err(format!(
            "--grid is {text:?}; allowed: three positive rank counts along x, y and z as PxxPyxPz \
             (for example 2x2x1)"
        )),
    }
}

/// The run name of the channels of the fluid side's box `pair` of cells (its processor or
/// paired rank `pair`) and the DEM rank that owns it (`RUN_rP`).
pub fn pair_run_name(run: &str, pair: usize) -> String {
    format!("{run}_r{pair}")
}

/// The DEM rank that exchanges each of `boxes` boxes of cells (slabs along one axis, in
/// order) when `boxes` fluid processors pair with `ranks` DEM ranks: box j goes to rank
/// floor(j R / B). With fewer boxes than ranks that is the first of the DEM slabs that equal
/// cuts would place in slab j; with more, every rank gets adjacent boxes (at least one);
/// with as many, every rank its own.
pub fn box_owners(boxes: usize, ranks: usize) -> Vec<usize> {
    (0..boxes).map(|j| j * ranks / boxes.max(1)).collect()
}

/// The DEM rank that exchanges each box of a grid of fluid boxes of shape `fluid` (the boxes
/// in [`owner_boxes`]'s order) when the DEM ranks' cells are owned in a grid of shape
/// `ranks` (rank ix + Px (iy + Py iz)): along each axis, fluid layer j of F goes to rank
/// layer floor(j P / F) ([`box_owners`] per axis). The boxes a rank gets make one box (a run
/// of adjacent layers along each axis); with fewer fluid layers than rank layers along an
/// axis, the ranks past the first of each share get none.
pub fn grid_box_owners(fluid: [usize; 3], ranks: [usize; 3]) -> Vec<usize> {
    let per_axis: [Vec<usize>; 3] = std::array::from_fn(|a| box_owners(fluid[a], ranks[a]));
    let mut out = Vec::with_capacity(fluid.iter().product());
    for &iz in &per_axis[2] {
        for &iy in &per_axis[1] {
            for &ix in &per_axis[0] {
                out.push(ix + ranks[0] * (iy + ranks[1] * iz));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The owners' boxes cover every cell once, in rank order ix + Px (iy + Py iz); slabs
    /// along the longer horizontal axis without a grid; a grid of another rank count is
    /// refused by name.
    #[test]
    fn owner_boxes_tile_the_grid_in_rank_order() {
        let counts = [10, 7, 12];
        let shape = owner_shape(counts, 12, Some([2, 3, 2])).unwrap();
        let boxes = owner_boxes(counts, shape);
        assert_eq!(boxes.len(), 12);
        let mut owner = vec![usize::MAX; counts.iter().product()];
        for (r, b) in boxes.iter().enumerate() {
            for (s, n) in b.runs(counts) {
                for c in &mut owner[s..s + n] {
                    assert_eq!(*c, usize::MAX, "cell {s}.. owned twice");
                    *c = r;
                }
            }
        }
        assert!(owner.iter().all(|&r| r < 12), "every cell owned");
        // rank 1 is the next box along x, rank 2 the next along y, rank 6 the next along z
        assert_eq!(
            (boxes[1].lo, boxes[2].lo, boxes[6].lo),
            ([5, 0, 0], [0, 2, 0], [0, 0, 6])
        );
        assert_eq!(
            owner_shape(counts, 3, None).unwrap(),
            [1, 1, 3],
            "slabs along z"
        );
        assert_eq!(owner_shape([12, 7, 10], 3, None).unwrap(), [3, 1, 1]);
        let e = owner_shape(counts, 8, Some([2, 3, 2]))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("grid of cell owners") && e.contains("DEM ranks"),
            "{e}"
        );
    }

    /// A grid of fluid boxes against a grid of owners: each fluid box goes to one rank, the
    /// boxes of a rank make one box of cells, and together they tile the grid; slabs against
    /// slabs are [`box_owners`]'s.
    #[test]
    fn fluid_boxes_of_another_grid_make_one_box_per_rank() {
        let counts = [24, 12, 8];
        for (fluid, ranks) in [
            ([2, 1, 1], [2, 1, 2]),
            ([4, 1, 1], [2, 1, 2]),
            ([4, 1, 2], [2, 1, 2]),
            ([1, 1, 2], [4, 1, 1]),
            ([3, 2, 1], [2, 1, 2]),
            ([6, 1, 1], [4, 1, 1]),
        ] {
            let boxes = owner_boxes(counts, fluid);
            let by = grid_box_owners(fluid, ranks);
            assert_eq!(by.len(), boxes.len());
            let n_ranks: usize = ranks.iter().product();
            let mut total = 0;
            for r in 0..n_ranks {
                let mine: Vec<&CellBox> = boxes
                    .iter()
                    .zip(&by)
                    .filter(|(_, &o)| o == r)
                    .map(|(b, _)| b)
                    .collect();
                if mine.is_empty() {
                    continue;
                }
                let hull = CellBox {
                    lo: std::array::from_fn(|a| mine.iter().map(|b| b.lo[a]).min().unwrap()),
                    hi: std::array::from_fn(|a| mine.iter().map(|b| b.hi[a]).max().unwrap()),
                };
                let cells: usize = mine.iter().map(|b| b.n_cells()).sum();
                assert_eq!(
                    cells,
                    hull.n_cells(),
                    "rank {r}'s boxes make its hull ({fluid:?} on {ranks:?})"
                );
                total += cells;
            }
            assert_eq!(total, counts.iter().product::<usize>(), "every cell once");
        }
        assert_eq!(grid_box_owners([4, 1, 1], [2, 1, 1]), box_owners(4, 2));
        assert_eq!(grid_box_owners([2, 1, 1], [2, 1, 2]), vec![0, 1]);
        assert_eq!(grid_box_owners([1, 1, 2], [2, 1, 2]), vec![0, 2]);
    }

    /// Fewer fluid boxes than DEM ranks: each box has its own owner, the first rank of its
    /// share, ascending; as many boxes as ranks: every rank its own; more: every rank a run
    /// of adjacent boxes.
    #[test]
    fn fewer_boxes_than_ranks_have_distinct_owners() {
        assert_eq!(box_owners(4, 4), vec![0, 1, 2, 3]);
        assert_eq!(box_owners(2, 4), vec![0, 2]);
        assert_eq!(box_owners(3, 8), vec![0, 2, 5]);
        for ranks in 1..12 {
            for boxes in 1..=ranks {
                let o = box_owners(boxes, ranks);
                assert!(o.windows(2).all(|w| w[0] < w[1]) && o[boxes - 1] < ranks);
            }
        }
        // more boxes than ranks: every rank a run of adjacent boxes, at least one
        assert_eq!(box_owners(4, 2), vec![0, 0, 1, 1]);
        assert_eq!(box_owners(5, 3), vec![0, 0, 1, 1, 2]);
        for ranks in 1..8 {
            for boxes in ranks..3 * ranks {
                let o = box_owners(boxes, ranks);
                assert!(o.windows(2).all(|w| w[1] == w[0] || w[1] == w[0] + 1));
                assert_eq!((o[0], o[boxes - 1]), (0, ranks - 1));
            }
        }
    }
}
