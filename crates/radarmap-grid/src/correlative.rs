//! The inner loop of correlative scan matching (Olson 2009), for the SLAM's
//! matcher (python/radarmap/slam/matcher.py, which documents the score): every
//! pose of a window scored against a log-likelihood field.
//!
//! Translations are whole cells of the field, so the cell of a translated point
//! is the cell of the rotated point plus the translation's offset: one rotation
//! per heading, then one lookup per point and translation.

use crate::error::Error;

/// A log-likelihood field: `nx` × `ny` cells of `cell_m`, row-major (x, then y),
/// whose border cells stand for everything outside it.
pub struct LogField<'a> {
    pub values: &'a [f64],
    pub nx: usize,
    pub ny: usize,
    pub cell_m: f64,
}

/// The poses of a window: headings (rad) and translations as whole-cell offsets
/// of the field's cell lattice (x and y).
pub struct Window<'a> {
    pub thetas_rad: &'a [f64],
    pub offsets_x: &'a [i64],
    pub offsets_y: &'a [i64],
}

/// Σᵢ wᵢ · field(pose ⊕ pᵢ) for every pose of the window, as
/// (heading, x offset, y offset) row-major. With `group` > 1 each run of `group`
/// points is one detection's arc with one weight, and an arc scores its best
/// point. A point beyond the field reads its nearest border cell.
pub fn correlative_scores(
    field: &LogField,
    points_m: &[[f64; 2]],
    weights: &[f64],
    window: &Window,
    group: usize,
) -> Result<Vec<f64>, Error> {
    let group = group.max(1);
    if field.values.len() != field.nx * field.ny || field.nx == 0 || field.ny == 0 {
        let expected = format!("nx·ny = {}·{} > 0 values", field.nx, field.ny);
        return Err(Error::invalid("field", field.values.len(), expected));
    }
    if points_m.len() != group * weights.len() {
        let expected = format!("{group} per weight, {}", group * weights.len());
        return Err(Error::invalid("points", points_m.len(), expected));
    }
    let (ntx, nty) = (window.offsets_x.len(), window.offsets_y.len());
    let mut out = vec![0.0; window.thetas_rad.len() * ntx * nty];
    let mut cells_x = vec![0i64; points_m.len()];
    let mut cells_y = vec![0i64; points_m.len()];
    let (max_x, max_y) = (field.nx as i64 - 1, field.ny as i64 - 1);
    let mut best = vec![f64::NEG_INFINITY; nty];
    for (k, &theta) in window.thetas_rad.iter().enumerate() {
        let (s, c) = theta.sin_cos();
        for (p, (cx, cy)) in points_m.iter().zip(cells_x.iter_mut().zip(cells_y.iter_mut())) {
            *cx = ((c * p[0] - s * p[1]) / field.cell_m).floor() as i64;
            *cy = ((s * p[0] + c * p[1]) / field.cell_m).floor() as i64;
        }
        for (a, &dx) in window.offsets_x.iter().enumerate() {
            let row = &mut out[(k * ntx + a) * nty..(k * ntx + a + 1) * nty];
            for (g, &w) in weights.iter().enumerate() {
                // The arc's best point per y offset; a point's cells along y are contiguous in the field.
                best.fill(f64::NEG_INFINITY);
                for q in g * group..(g + 1) * group {
                    let base = (cells_x[q] + dx).clamp(0, max_x) as usize * field.ny;
                    for (v, &dy) in best.iter_mut().zip(window.offsets_y) {
                        *v = v.max(field.values[base + (cells_y[q] + dy).clamp(0, max_y) as usize]);
                    }
                }
                for (total, v) in row.iter_mut().zip(&best) {
                    *total += w * v;
                }
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field_with_peak(nx: usize, ny: usize, at: (usize, usize)) -> Vec<f64> {
        let mut v = vec![-4.0; nx * ny];
        v[at.0 * ny + at.1] = 0.0;
        v
    }

    #[test]
    fn the_best_translation_puts_the_point_on_the_peak() {
        let values = field_with_peak(20, 30, (12, 7));
        let field = LogField { values: &values, nx: 20, ny: 30, cell_m: 0.1 };
        let offsets: Vec<i64> = (0..20).collect();
        let offsets_y: Vec<i64> = (0..30).collect();
        let window = Window { thetas_rad: &[0.0], offsets_x: &offsets, offsets_y: &offsets_y };
        // A point at (0.35, 0.25) m is in cell (3, 2): the peak (12, 7) is offset (9, 5).
        let scores = correlative_scores(&field, &[[0.35, 0.25]], &[2.0], &window, 1).unwrap();
        let best = scores.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).unwrap().0;
        assert_eq!((best / 30, best % 30), (9, 5));
        assert_eq!(scores[best], 0.0);
        assert_eq!(scores[0], -8.0);
    }

    #[test]
    fn a_quarter_turn_moves_the_point_to_the_other_axis() {
        let values = field_with_peak(20, 20, (5, 13));
        let field = LogField { values: &values, nx: 20, ny: 20, cell_m: 0.1 };
        let window = Window { thetas_rad: &[0.0, std::f64::consts::FRAC_PI_2], offsets_x: &[5], offsets_y: &[10] };
        // One arc of two points. Unturned, its second point (0.05, 0.35) is in cell (0, 3), offset
        // (5, 10) to the peak (5, 13): the arc scores its best point. Turned 90° the points land in
        // cells (−1, 3) and (−4, 0), offset to (4, 13) and (1, 10): both off the peak.
        let pts = [[0.35, 0.05], [0.05, 0.35]];
        let scores = correlative_scores(&field, &pts, &[1.0], &window, 2).unwrap();
        assert_eq!(scores[0], 0.0);
        assert_eq!(scores[1], -4.0);
    }

    #[test]
    fn points_beyond_the_field_read_its_border() {
        let mut values = vec![-1.0; 5 * 5];
        values[4 * 5 + 4] = -9.0; // the far corner
        let field = LogField { values: &values, nx: 5, ny: 5, cell_m: 1.0 };
        let window = Window { thetas_rad: &[0.0], offsets_x: &[100], offsets_y: &[100] };
        assert_eq!(correlative_scores(&field, &[[0.5, 0.5]], &[1.0], &window, 1).unwrap(), vec![-9.0]);
    }

    #[test]
    fn mismatched_points_and_weights_are_refused() {
        let values = vec![0.0; 4];
        let field = LogField { values: &values, nx: 2, ny: 2, cell_m: 1.0 };
        let window = Window { thetas_rad: &[0.0], offsets_x: &[0], offsets_y: &[0] };
        let e = correlative_scores(&field, &[[0.0, 0.0]; 3], &[1.0], &window, 2).unwrap_err();
        assert!(e.to_string().contains("points: 3 is invalid"), "{e}");
    }
}
