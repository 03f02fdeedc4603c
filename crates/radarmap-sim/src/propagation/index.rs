//! Spatial index of the wall pieces: a uniform grid, each cell listing the
//! pieces that touch it (grown by a small margin). Queries return a
//! *superset* of the pieces an exact test could accept, sorted by piece index,
//! so the propagation runs the same exact tests in the same order as a loop
//! over every piece and its output is bit-identical; it only skips pieces that
//! cannot pass.
//!
//! Queries: the cells along a segment or ray (a DDA walk), and the cells under
//! a convex polygon (a scan over cell rows). Scenes with few pieces skip the
//! grid: every query returns all pieces.

use crate::geometry::{Segment, Vec2};

/// Cells and queries are grown by this much (m): far more than any rounding
/// of the DDA walk or of the exact tests, far less than a wall's size.
const MARGIN_M: f64 = 1e-6;
/// Below this many pieces the grid costs more than it saves.
pub(crate) const MIN_GRID_SEGMENTS: usize = 48;
/// Aim for about this many pieces per cell side (sets the cell size from the
/// scene's extent and number of pieces).
const CELL_SCALE: f64 = 1.5;
/// At most this many cells in all, whatever the scene.
const MAX_CELLS: usize = 1 << 20;

/// The index of one scene's wall pieces.
pub(crate) struct WallIndex {
    n: usize,
    /// Bit patterns of the endpoints it was built for (to notice a changed scene).
    key: Vec<[u64; 4]>,
    grid: Option<Grid>,
}

struct Grid {
    origin: Vec2,
    cell: f64,
    inv: f64,
    nx: usize,
    ny: usize,
    /// CSR: the pieces of cell c are `items[start[c]..start[c + 1]]`.
    start: Vec<u32>,
    items: Vec<u32>,
}

fn key_of(segs: &[Segment]) -> Vec<[u64; 4]> {
    segs.iter().map(|s| [s.a.x.to_bits(), s.a.y.to_bits(), s.b.x.to_bits(), s.b.y.to_bits()]).collect()
}

/// Liang–Barsky: the parameter range [t0, t1] of `o + t·d` inside the box, if any.
fn clip_box(o: Vec2, d: Vec2, mut t0: f64, mut t1: f64, lo: Vec2, hi: Vec2) -> Option<(f64, f64)> {
    for (p, dp, l, h) in [(o.x, d.x, lo.x, hi.x), (o.y, d.y, lo.y, hi.y)] {
        if dp == 0.0 {
            if p < l || p > h {
                return None;
            }
            continue;
        }
        let (mut ta, mut tb) = ((l - p) / dp, (h - p) / dp);
        if ta > tb {
            std::mem::swap(&mut ta, &mut tb);
        }
        t0 = t0.max(ta);
        t1 = t1.min(tb);
        if t0 > t1 {
            return None;
        }
    }
    Some((t0, t1))
}

impl WallIndex {
    /// The index of `segs`; `grid` false (or few pieces) gives the all-pieces index.
    pub(crate) fn new(segs: &[Segment], grid: bool) -> Self {
        let grid = (grid && segs.len() >= MIN_GRID_SEGMENTS).then(|| Grid::new(segs));
        WallIndex { n: segs.len(), key: key_of(segs), grid }
    }

    /// Whether this is the index of exactly these pieces.
    pub(crate) fn matches(&self, segs: &[Segment]) -> bool {
        self.n == segs.len()
            && self
                .key
                .iter()
                .zip(segs)
                .all(|(k, s)| *k == [s.a.x.to_bits(), s.a.y.to_bits(), s.b.x.to_bits(), s.b.y.to_bits()])
    }

    pub(crate) fn is_grid(&self) -> bool {
        self.grid.is_some()
    }

    fn all(&self, out: &mut Vec<u32>) {
        out.clear();
        out.extend(0..self.n as u32);
    }

    /// Pieces that may meet the segment a→b (sorted, unique) into `out`.
    pub(crate) fn along(&self, a: Vec2, b: Vec2, out: &mut Vec<u32>) {
        match &self.grid {
            None => self.all(out),
            Some(g) => g.walk(a, b.sub(a), 1.0, out),
        }
    }

    /// Pieces that may meet the ray `o + t·d`, 0 ≤ t ≤ `max_t` (unbounded if None).
    pub(crate) fn ray(&self, o: Vec2, d: Vec2, max_t: Option<f64>, out: &mut Vec<u32>) {
        match &self.grid {
            None => self.all(out),
            Some(g) => g.walk(o, d, max_t.unwrap_or(f64::INFINITY), out),
        }
    }

    /// Pieces that may meet the convex polygon `pts` (either winding).
    pub(crate) fn polygon(&self, pts: &[Vec2], out: &mut Vec<u32>) {
        match &self.grid {
            None => self.all(out),
            Some(g) => g.polygon(pts, out),
        }
    }

    /// All pieces (for queries the index cannot bound).
    pub(crate) fn everything(&self, out: &mut Vec<u32>) {
        self.all(out)
    }
}

impl Grid {
    fn new(segs: &[Segment]) -> Grid {
        let (mut lo, mut hi) = (Vec2::new(f64::INFINITY, f64::INFINITY), Vec2::new(-f64::INFINITY, -f64::INFINITY));
        for s in segs {
            for p in [s.a, s.b] {
                lo = Vec2::new(lo.x.min(p.x), lo.y.min(p.y));
                hi = Vec2::new(hi.x.max(p.x), hi.y.max(p.y));
            }
        }
        let pad = 4.0 * MARGIN_M;
        lo = lo.sub(Vec2::new(pad, pad));
        hi = hi.add(Vec2::new(pad, pad));
        let (w, h) = (hi.x - lo.x, hi.y - lo.y);
        let mut cell = CELL_SCALE * (w * h / segs.len() as f64).sqrt();
        cell = cell.max(w.max(h) / 4096.0).max(1e-3);
        while ((w / cell).ceil() * (h / cell).ceil()) as usize > MAX_CELLS {
            cell *= 1.5;
        }
        let nx = ((w / cell).ceil() as usize).max(1);
        let ny = ((h / cell).ceil() as usize).max(1);
        let mut g = Grid { origin: lo, cell, inv: 1.0 / cell, nx, ny, start: vec![0; nx * ny + 1], items: Vec::new() };
        let mut cells_of: Vec<Vec<u32>> = vec![Vec::new(); nx * ny];
        for (i, s) in segs.iter().enumerate() {
            g.register(s, |c| cells_of[c].push(i as u32));
        }
        for (c, list) in cells_of.iter().enumerate() {
            g.start[c + 1] = g.start[c] + list.len() as u32;
        }
        g.items = cells_of.concat();
        g
    }

    /// Calls `f` with every cell whose rectangle, grown by the margin, `s` touches.
    fn register(&self, s: &Segment, mut f: impl FnMut(usize)) {
        let m = MARGIN_M;
        let (ix0, iy0) = self.cell_of(Vec2::new(s.a.x.min(s.b.x) - m, s.a.y.min(s.b.y) - m));
        let (ix1, iy1) = self.cell_of(Vec2::new(s.a.x.max(s.b.x) + m, s.a.y.max(s.b.y) + m));
        for iy in iy0..=iy1 {
            for ix in ix0..=ix1 {
                let lo =
                    Vec2::new(self.origin.x + ix as f64 * self.cell - m, self.origin.y + iy as f64 * self.cell - m);
                let hi = Vec2::new(lo.x + self.cell + 2.0 * m, lo.y + self.cell + 2.0 * m);
                if clip_box(s.a, s.dir(), 0.0, 1.0, lo, hi).is_some() {
                    f(iy * self.nx + ix);
                }
            }
        }
    }

    /// The cell of `p`, clamped to the grid.
    fn cell_of(&self, p: Vec2) -> (usize, usize) {
        let fx = ((p.x - self.origin.x) * self.inv).floor();
        let fy = ((p.y - self.origin.y) * self.inv).floor();
        (fx.clamp(0.0, (self.nx - 1) as f64) as usize, fy.clamp(0.0, (self.ny - 1) as f64) as usize)
    }

    fn push_cell(&self, c: usize, out: &mut Vec<u32>) {
        out.extend_from_slice(&self.items[self.start[c] as usize..self.start[c + 1] as usize]);
    }

    fn finish(out: &mut Vec<u32>) {
        out.sort_unstable();
        out.dedup();
    }

    /// Amanatides–Woo walk of the cells along `o + t·d`, 0 ≤ t ≤ `t_max`.
    fn walk(&self, o: Vec2, d: Vec2, t_max: f64, out: &mut Vec<u32>) {
        out.clear();
        let hi = Vec2::new(self.origin.x + self.nx as f64 * self.cell, self.origin.y + self.ny as f64 * self.cell);
        let Some((t0, t1)) = clip_box(o, d, 0.0, t_max, self.origin, hi) else { return };
        let p = o.add(d.scale(t0));
        let (mut ix, mut iy) = self.cell_of(p);
        let (ex, ey) = self.cell_of(o.add(d.scale(t1)));
        // Parameter of the next x / y cell boundary and the step between them.
        let axis = |i: usize, o: f64, d: f64, org: f64| -> (i64, f64, f64) {
            if d > 0.0 {
                (1, (org + (i + 1) as f64 * self.cell - o) / d, self.cell / d)
            } else if d < 0.0 {
                (-1, (org + i as f64 * self.cell - o) / d, -self.cell / d)
            } else {
                (0, f64::INFINITY, f64::INFINITY)
            }
        };
        let (sx, mut tx, dx) = axis(ix, o.x, d.x, self.origin.x);
        let (sy, mut ty, dy) = axis(iy, o.y, d.y, self.origin.y);
        for _ in 0..self.nx + self.ny + 2 {
            self.push_cell(iy * self.nx + ix, out);
            if (ix, iy) == (ex, ey) || tx.min(ty) > t1 {
                break;
            }
            if tx < ty {
                let n = ix as i64 + sx;
                if n < 0 || n >= self.nx as i64 {
                    break;
                }
                ix = n as usize;
                tx += dx;
            } else {
                let n = iy as i64 + sy;
                if n < 0 || n >= self.ny as i64 {
                    break;
                }
                iy = n as usize;
                ty += dy;
            }
        }
        Self::finish(out);
    }

    /// The cells under the convex polygon `pts`, row by row.
    fn polygon(&self, pts: &[Vec2], out: &mut Vec<u32>) {
        out.clear();
        let m = MARGIN_M;
        let (ylo, yhi) = pts.iter().fold((f64::INFINITY, -f64::INFINITY), |(l, h), p| (l.min(p.y), h.max(p.y)));
        let (_, iy0) = self.cell_of(Vec2::new(0.0, ylo - m));
        let (_, iy1) = self.cell_of(Vec2::new(0.0, yhi + m));
        for iy in iy0..=iy1 {
            let b0 = self.origin.y + iy as f64 * self.cell - m;
            let b1 = b0 + self.cell + 2.0 * m;
            let Some((x0, x1)) = band_extent(pts, b0, b1) else { continue };
            let (ix0, _) = self.cell_of(Vec2::new(x0 - m, 0.0));
            let (ix1, _) = self.cell_of(Vec2::new(x1 + m, 0.0));
            for ix in ix0..=ix1 {
                self.push_cell(iy * self.nx + ix, out);
            }
        }
        Self::finish(out);
    }
}

/// The x extent of the convex polygon `pts` within the band b0 ≤ y ≤ b1.
fn band_extent(pts: &[Vec2], b0: f64, b1: f64) -> Option<(f64, f64)> {
    let (mut x0, mut x1) = (f64::INFINITY, -f64::INFINITY);
    let mut take = |x: f64| {
        x0 = x0.min(x);
        x1 = x1.max(x);
    };
    for (k, &p) in pts.iter().enumerate() {
        if (b0..=b1).contains(&p.y) {
            take(p.x);
        }
        let q = pts[(k + 1) % pts.len()];
        for y in [b0, b1] {
            if (p.y - y) * (q.y - y) < 0.0 {
                take(p.x + (q.x - p.x) * (y - p.y) / (q.y - p.y));
            }
        }
    }
    (x0 <= x1).then_some((x0, x1))
}

/// A convex polygon holding every point `f` with `r = |f − s_img|` ≤ `max_r`
/// whose ray from `s_img` passes through `mirror` before reaching `f` (the
/// part of the mirror's "window" beyond it); None when it cannot be bounded
/// (the image nearly on the mirror's line: the window is a half-plane).
pub(crate) fn mirror_window(mirror: &Segment, s_img: Vec2, max_r: f64) -> Option<[Vec2; 4]> {
    let e = mirror.dir();
    let len = e.norm();
    if len < 1e-12 {
        return None;
    }
    // The mirror grown a little at both ends: the exact test accepts a hair beyond.
    let grow = e.scale((1e-9 * (1.0 + len)) / len);
    let (qa, qb) = (mirror.a.sub(grow), mirror.b.add(grow));
    let (va, vb) = (qa.sub(s_img), qb.sub(s_img));
    let (la, lb) = (va.norm(), vb.norm());
    // Distance of the image from the mirror's line.
    if (va.cross(e) / len).abs() < 1e-3 || la < 1e-9 || lb < 1e-9 {
        return None;
    }
    let (ua, ub) = (va.scale(1.0 / la), vb.scale(1.0 / lb));
    let cos_half = (0.5 * (1.0 + ua.dot(ub))).max(0.0).sqrt();
    if cos_half < 0.1 {
        return None;
    }
    // The chord between points at R/cos(φ/2) on both edges is tangent to the
    // circle of radius R: the sector lies inside; push past the mirror's ends.
    let far = (max_r + 1e-3) / cos_half;
    let fa = s_img.add(ua.scale(far.max(la + 1e-3)));
    let fb = s_img.add(ub.scale(far.max(lb + 1e-3)));
    Some([qa, qb, fb, fa])
}
