//! Scan conversion of triangles over a pixel grid, sampled at pixel centres.
//!
//! A grid cell (i, j) covers [i, i+1) × [j, j+1) and is sampled at its centre (i + ½, j + ½),
//! so a cell is covered exactly when its centre lies inside the triangle (edges inclusive).

/// Calls `visit(i, j, a, [b0, b1, b2])` for every grid cell of a `width` × `height` grid whose
/// centre lies inside the triangle with corners `p` (grid coordinates). `a` is the attribute
/// given at the corners interpolated linearly in grid space, and `b` are the grid-space
/// barycentric coordinates of the cell centre. Degenerate triangles cover nothing.
#[inline]
pub fn rasterize_triangle(
    p: [[f64; 2]; 3],
    attr: [f64; 3],
    width: usize,
    height: usize,
    mut visit: impl FnMut(usize, usize, f64, [f64; 3]),
) {
    let [a, b, c] = p;
    let area = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
    if area.abs() < 1e-12 || !area.is_finite() {
        return;
    }
    let min_x = a[0].min(b[0]).min(c[0]);
    let max_x = a[0].max(b[0]).max(c[0]);
    let min_y = a[1].min(b[1]).min(c[1]);
    let max_y = a[1].max(b[1]).max(c[1]);
    let i0 = (min_x - 0.5).ceil().max(0.0);
    let j0 = (min_y - 0.5).ceil().max(0.0);
    let i1 = (max_x - 0.5).floor().min(width as f64 - 1.0);
    let j1 = (max_y - 0.5).floor().min(height as f64 - 1.0);
    if i0 > i1 || j0 > j1 {
        return;
    }
    let (i0, i1, j0, j1) = (i0 as usize, i1 as usize, j0 as usize, j1 as usize);
    let inv = 1.0 / area;
    // Edge function of the edge opposite corner k, normalised: the barycentric weight of k.
    let edge = |p: [f64; 2], q: [f64; 2], x: f64, y: f64| {
        ((q[0] - p[0]) * (y - p[1]) - (q[1] - p[1]) * (x - p[0])) * inv
    };
    let (dw0x, dw1x, dw2x) = (
        -(c[1] - b[1]) * inv,
        -(a[1] - c[1]) * inv,
        -(b[1] - a[1]) * inv,
    );
    let eps = -1e-12;
    for j in j0..=j1 {
        let y = j as f64 + 0.5;
        let x = i0 as f64 + 0.5;
        let mut w0 = edge(b, c, x, y);
        let mut w1 = edge(c, a, x, y);
        let mut w2 = edge(a, b, x, y);
        for i in i0..=i1 {
            if w0 >= eps && w1 >= eps && w2 >= eps {
                let at = w0 * attr[0] + w1 * attr[1] + w2 * attr[2];
                visit(i, j, at, [w0, w1, w2]);
            }
            w0 += dw0x;
            w1 += dw1x;
            w2 += dw2x;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn covers_exactly_the_cells_whose_centres_are_inside() {
        let tri = [[1.2, 0.7], [9.6, 2.1], [3.3, 8.9]];
        let mut covered = [false; 100];
        rasterize_triangle(tri, [0.0; 3], 10, 10, |i, j, _, w| {
            assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-9);
            covered[j * 10 + i] = true;
        });
        for j in 0..10 {
            for i in 0..10 {
                let (x, y) = (i as f64 + 0.5, j as f64 + 0.5);
                let s = |p: [f64; 2], q: [f64; 2]| {
                    (q[0] - p[0]) * (y - p[1]) - (q[1] - p[1]) * (x - p[0])
                };
                let (a, b, c) = (s(tri[0], tri[1]), s(tri[1], tri[2]), s(tri[2], tri[0]));
                let inside =
                    (a >= 0.0 && b >= 0.0 && c >= 0.0) || (a <= 0.0 && b <= 0.0 && c <= 0.0);
                assert_eq!(covered[j * 10 + i], inside, "cell {i},{j}");
            }
        }
    }

    #[test]
    fn attributes_interpolate_linearly_and_winding_does_not_matter() {
        let mut n = 0;
        rasterize_triangle(
            [[0.0, 0.0], [0.0, 8.0], [8.0, 0.0]],
            [0.0, 8.0, 0.0],
            8,
            8,
            |_, j, a, _| {
                assert!((a - (j as f64 + 0.5)).abs() < 1e-9);
                n += 1;
            },
        );
        assert_eq!(n, 36);
    }
}
