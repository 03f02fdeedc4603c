//! The cells of a beam: the wedge ±beamwidth/2 about the bearing, cut to the
//! radial band of the interpolated bins, visited as row spans of cell centres.

// Index loops are deliberate in the hot paths (parallel arrays, vectorizable);
// negated comparisons are deliberate so that NaN fails the check.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

use crate::params::ArcMode;

/// Radial coordinate of a cell: distance (exact arcs) or the chord's
/// coordinate u·d / (sin h / h) (line arcs), so both index bins by range.
#[derive(Clone, Copy, Debug)]
pub struct Sector {
    pub sx: f64,
    pub sy: f64,
    /// Boresight unit vector.
    pub ux: f64,
    pub uy: f64,
    /// Right (β − h) and left (β + h) edge unit vectors.
    e1: (f64, f64),
    e2: (f64, f64),
    pub half_width_rad: f64,
    /// Radial band [s_lo, s_hi) in the mode's radial coordinate.
    pub s_lo: f64,
    pub s_hi: f64,
    pub mode: ArcMode,
    /// sin h / h: the least-squares chord of an arc of radius r lies at r·k.
    pub chord_k: f64,
}

const EPS: f64 = 1e-12;

impl Sector {
    pub fn new(sx: f64, sy: f64, bearing_rad: f64, beamwidth_rad: f64, s_lo: f64, s_hi: f64, mode: ArcMode) -> Self {
        let h = 0.5 * beamwidth_rad;
        let dir = |a: f64| (a.cos(), a.sin());
        let (ux, uy) = dir(bearing_rad);
        Sector {
            sx,
            sy,
            ux,
            uy,
            e1: dir(bearing_rad - h),
            e2: dir(bearing_rad + h),
            half_width_rad: h,
            s_lo: s_lo.max(0.0),
            s_hi,
            mode,
            chord_k: if h > 0.0 { h.sin() / h } else { 1.0 },
        }
    }

    /// World y extent of the region.
    fn y_extent(&self) -> (f64, f64) {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        let mut add = |y: f64| {
            lo = lo.min(y);
            hi = hi.max(y);
        };
        match self.mode {
            ArcMode::Exact => {
                for e in [self.e1, self.e2] {
                    add(self.sy + e.1 * self.s_lo);
                    add(self.sy + e.1 * self.s_hi);
                }
                // The outer circle's top / bottom if inside the wedge.
                for (y_dir, ext) in [(1.0, self.s_hi), (-1.0, -self.s_hi)] {
                    if self.in_wedge(0.0, y_dir) {
                        add(self.sy + ext);
                    }
                }
            }
            ArcMode::Line => {
                let c = self.half_width_rad.cos();
                for e in [self.e1, self.e2] {
                    for s in [self.s_lo, self.s_hi] {
                        add(self.sy + e.1 * self.chord_k * s / c);
                    }
                }
            }
        }
        (lo, hi)
    }

    fn in_wedge(&self, dx: f64, dy: f64) -> bool {
        self.e1.0 * dy - self.e1.1 * dx >= 0.0 && dx * self.e2.1 - dy * self.e2.0 >= 0.0
    }

    /// dx interval of the wedge on the line at height dy (may be empty).
    fn wedge_dx(&self, dy: f64) -> (f64, f64) {
        let mut lo = f64::NEG_INFINITY;
        let mut hi = f64::INFINITY;
        // cross(e1, d) >= 0  ⇔  e1y·dx <= e1x·dy
        let (ex, ey) = self.e1;
        if ey > EPS {
            hi = hi.min(ex * dy / ey);
        } else if ey < -EPS {
            lo = lo.max(ex * dy / ey);
        } else if ex * dy < -EPS {
            return (1.0, -1.0);
        }
        // cross(d, e2) >= 0  ⇔  e2y·dx >= e2x·dy
        let (ex, ey) = self.e2;
        if ey > EPS {
            lo = lo.max(ex * dy / ey);
        } else if ey < -EPS {
            hi = hi.min(ex * dy / ey);
        } else if ex * dy > EPS {
            return (1.0, -1.0);
        }
        (lo, hi)
    }

    /// Calls `f(row, col0, col1, dy)` for every row span of cell centres in the
    /// region (inclusive columns). Cells of resolution `res` anchored at world 0.
    pub fn for_each_span(&self, res: f64, mut f: impl FnMut(i32, i32, i32, f64)) {
        if !(self.s_hi > self.s_lo) {
            return;
        }
        let (y0, y1) = self.y_extent();
        let row0 = (y0 / res - 0.5).ceil() as i64;
        let row1 = (y1 / res - 0.5).floor() as i64;
        let (lo2, hi2) = (self.s_lo * self.s_lo, self.s_hi * self.s_hi);
        let mut emit = |row: i32, dy: f64, a: f64, b: f64| {
            if b < a {
                return;
            }
            let c0 = ((self.sx + a) / res - 0.5).ceil();
            let c1 = ((self.sx + b) / res - 0.5).floor();
            if c1 >= c0 {
                f(row, c0 as i32, c1 as i32, dy);
            }
        };
        for row in row0..=row1 {
            let dy = (row as f64 + 0.5) * res - self.sy;
            let (mut a, mut b) = self.wedge_dx(dy);
            if b < a {
                continue;
            }
            match self.mode {
                ArcMode::Exact => {
                    let o2 = hi2 - dy * dy;
                    if o2 < 0.0 {
                        continue;
                    }
                    let o = o2.sqrt();
                    a = a.max(-o);
                    b = b.min(o);
                    let i2 = lo2 - dy * dy;
                    if i2 > 0.0 {
                        let i = i2.sqrt();
                        emit(row as i32, dy, a, b.min(-i));
                        emit(row as i32, dy, a.max(i), b);
                    } else {
                        emit(row as i32, dy, a, b);
                    }
                }
                ArcMode::Line => {
                    // k·s_lo <= ux·dx + uy·dy <= k·s_hi
                    let (c_lo, c_hi) =
                        (self.chord_k * self.s_lo - self.uy * dy, self.chord_k * self.s_hi - self.uy * dy);
                    if self.ux > EPS {
                        a = a.max(c_lo / self.ux);
                        b = b.min(c_hi / self.ux);
                    } else if self.ux < -EPS {
                        a = a.max(c_hi / self.ux);
                        b = b.min(c_lo / self.ux);
                    } else if !(c_lo <= 0.0 && 0.0 <= c_hi) {
                        continue;
                    }
                    emit(row as i32, dy, a, b);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cells(s: &Sector, res: f64) -> Vec<(i32, i32)> {
        let mut v = Vec::new();
        s.for_each_span(res, |row, c0, c1, _| {
            for c in c0..=c1 {
                v.push((c, row));
            }
        });
        v
    }

    /// Brute force: every cell centre in the annular sector.
    fn brute(s: &Sector, res: f64) -> Vec<(i32, i32)> {
        let mut v = Vec::new();
        let n = ((s.s_hi + 1.0) / res) as i32 + 2;
        let (cx, cy) = ((s.sx / res) as i32, (s.sy / res) as i32);
        for row in cy - n..=cy + n {
            for col in cx - n..=cx + n {
                let dx = (col as f64 + 0.5) * res - s.sx;
                let dy = (row as f64 + 0.5) * res - s.sy;
                let d = (dx * dx + dy * dy).sqrt();
                let ang = (dx * s.uy - dy * s.ux).abs().atan2(dx * s.ux + dy * s.uy);
                if d >= s.s_lo && d <= s.s_hi && ang <= s.half_width_rad {
                    v.push((col, row));
                }
            }
        }
        v
    }

    #[test]
    fn exact_spans_match_brute_force_at_many_bearings() {
        for k in 0..48 {
            let bearing = k as f64 * std::f64::consts::TAU / 48.0 + 0.013;
            let s = Sector::new(0.37, -1.21, bearing, 26f64.to_radians(), 1.03, 4.51, ArcMode::Exact);
            let mut a = cells(&s, 0.05);
            let mut b = brute(&s, 0.05);
            a.sort();
            b.sort();
            assert_eq!(a, b, "bearing {bearing}");
        }
    }

    #[test]
    fn wide_beam_and_apex_are_handled() {
        let s = Sector::new(0.0, 0.0, 1.0, 170f64.to_radians(), 0.0, 2.0, ArcMode::Exact);
        let mut a = cells(&s, 0.1);
        let mut b = brute(&s, 0.1);
        a.sort();
        b.sort();
        assert_eq!(a, b);
    }
}
