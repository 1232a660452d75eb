//! The cells a straight segment between two cell centres passes through (a supercover walk:
//! where the segment crosses a cell corner exactly, both side cells are visited too). The
//! agent's planner and the world's navigation grid both test line of sight with it.

/// What a visited cell is to the segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CellRole {
    /// The first cell (the segment's start; also its end when both are the same cell).
    Start,
    /// A side cell of an exact corner crossing.
    CornerSide,
    /// A cell the segment passes through between its ends.
    Between,
    /// The last cell.
    End,
}

/// Visits the cells from `a` to `b` (column, row) in order, the start first, until `visit`
/// returns false; true when every visit returned true.
#[inline]
pub fn walk_cells(
    a: (i64, i64),
    b: (i64, i64),
    mut visit: impl FnMut(i64, i64, CellRole) -> bool,
) -> bool {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (nx, ny) = (dx.abs(), dy.abs());
    let (sx, sy) = (dx.signum(), dy.signum());
    let (mut x, mut y) = a;
    if !visit(x, y, CellRole::Start) {
        return false;
    }
    let (mut ix, mut iy) = (0i64, 0i64);
    while ix < nx || iy < ny {
        let decision = (1 + 2 * ix) * ny - (1 + 2 * iy) * nx;
        if decision == 0 {
            if !visit(x + sx, y, CellRole::CornerSide) || !visit(x, y + sy, CellRole::CornerSide) {
                return false;
            }
            x += sx;
            y += sy;
            ix += 1;
            iy += 1;
        } else if decision < 0 {
            x += sx;
            ix += 1;
        } else {
            y += sy;
            iy += 1;
        }
        let role = if ix < nx || iy < ny {
            CellRole::Between
        } else {
            CellRole::End
        };
        if !visit(x, y, role) {
            return false;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cells(a: (i64, i64), b: (i64, i64)) -> Vec<(i64, i64, CellRole)> {
        let mut out = Vec::new();
        walk_cells(a, b, |x, y, role| {
            out.push((x, y, role));
            true
        });
        out
    }

    #[test]
    fn a_diagonal_visits_both_corner_sides() {
        use CellRole::*;
        assert_eq!(
            cells((0, 0), (1, 1)),
            vec![
                (0, 0, Start),
                (1, 0, CornerSide),
                (0, 1, CornerSide),
                (1, 1, End)
            ]
        );
        assert_eq!(cells((2, 3), (2, 3)), vec![(2, 3, Start)]);
        assert_eq!(
            cells((0, 0), (-3, 0)),
            vec![
                (0, 0, Start),
                (-1, 0, Between),
                (-2, 0, Between),
                (-3, 0, End)
            ]
        );
    }

    #[test]
    fn every_step_moves_to_a_neighbour_and_ends_at_b() {
        for (a, b) in [((0, 0), (7, 3)), ((5, -2), (-4, 6)), ((1, 1), (1, -9))] {
            let visited = cells(a, b);
            let on_line: Vec<_> = visited
                .iter()
                .filter(|c| c.2 != CellRole::CornerSide)
                .collect();
            assert_eq!((on_line[0].0, on_line[0].1), a);
            let last = on_line.last().unwrap();
            assert_eq!(((last.0, last.1), last.2), (b, CellRole::End));
            for w in on_line.windows(2) {
                assert!((w[1].0 - w[0].0).abs() <= 1 && (w[1].1 - w[0].1).abs() <= 1);
            }
        }
        let mut count = 0;
        assert!(!walk_cells((0, 0), (9, 0), |_, _, _| {
            count += 1;
            count < 4
        }));
        assert_eq!(count, 4, "the walk stops at the first refusal");
    }
}
