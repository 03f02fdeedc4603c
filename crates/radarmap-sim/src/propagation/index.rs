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
use std::sync::Mutex;

/// Cells and queries are grown by this much (m): far more than any rounding
/// of the DDA walk or of the exact tests, far less than a wall's size.
const MARGIN_M: f64 = 1e-6;
/// Below this many pieces the grid costs more than it saves.
pub(crate) const MIN_GRID_SEGMENTS: usize = 48;
/// Cell side over the mean spacing of the pieces, sqrt(area / pieces), of the
/// grid of all pieces and of the grids of one orientation class (tuned on the
/// CARMEN buildings).
const CELL_SCALE: f64 = 1.0;
const FACING_CELL_SCALE: f64 = 1.5;
/// At most this many cells in all, whatever the scene.
const MAX_CELLS: usize = 1 << 20;

/// Orientation classes of the mirror-pair index (over a half turn of normal
/// direction, in "diamond" angle: 2 per half turn, monotonic in the angle).
const N_FACING_BINS: usize = 32;
/// Slack of the orientation test (diamond units, ≤ rad): far above rounding, far below a class.
const FACING_TOL: f64 = 1e-6;

/// The index of one scene's wall pieces.
pub(crate) struct WallIndex {
    n: usize,
    /// Bit patterns of the endpoints it was built for (to notice a changed scene).
    key: Vec<[u64; 4]>,
    /// All pieces (None: few pieces, every query returns all).
    grid: Option<Grid>,
    /// The pieces by the direction of their normal (mod π), one grid per class.
    facing: Vec<Option<Grid>>,
    /// Scratch: one bit per piece, to gather a query's pieces sorted and
    /// unique without sorting (all clear between queries).
    /// (A mutex, never contended, so the propagator stays `Sync` for Python.)
    seen: Mutex<Vec<u64>>,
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

/// Marked pieces of one query: bits and the range of words touched.
struct Marks {
    seen: Vec<u64>,
    span: (usize, usize),
}

impl Marks {
    fn mark(&mut self, i: u32) {
        let w = i as usize >> 6;
        self.seen[w] |= 1u64 << (i & 63);
        self.span.0 = self.span.0.min(w);
        self.span.1 = self.span.1.max(w + 1);
    }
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

/// "Diamond" angle of `v` in [0, 4): a cheap stand-in for the angle (no
/// atan2), increasing with it, a quarter turn per unit, so a half turn adds 2.
fn diamond(v: Vec2) -> f64 {
    let (x, y) = (v.x, v.y);
    let l1 = x.abs() + y.abs();
    if l1 == 0.0 {
        return 0.0;
    }
    match (x >= 0.0, y >= 0.0) {
        (true, true) => y / l1,
        (false, true) => 1.0 - x / l1,
        (false, false) => 2.0 - y / l1,
        (true, false) => 3.0 + x / l1,
    }
}

/// Direction of a piece's normal, mod a half turn, in diamond units [0, 2).
fn facing_of(s: &Segment) -> f64 {
    let d = s.dir();
    diamond(Vec2::new(-d.y, d.x)).rem_euclid(2.0)
}

fn facing_bin(f: f64) -> usize {
    ((f * 0.5 * N_FACING_BINS as f64).max(0.0) as usize).min(N_FACING_BINS - 1)
}

impl WallIndex {
    /// The index of `segs`; `grid` false (or few pieces) gives the all-pieces index.
    pub(crate) fn new(segs: &[Segment], grid: bool) -> Self {
        let n = segs.len();
        let grid = grid && n >= MIN_GRID_SEGMENTS;
        let mut facing = Vec::new();
        if grid {
            let mut classes = vec![Vec::new(); N_FACING_BINS];
            for (i, s) in segs.iter().enumerate() {
                classes[facing_bin(facing_of(s))].push(i as u32);
            }
            facing = classes.iter().map(|c| (!c.is_empty()).then(|| Grid::new(segs, c, FACING_CELL_SCALE))).collect();
        }
        let all: Vec<u32> = (0..n as u32).collect();
        WallIndex {
            n,
            key: key_of(segs),
            grid: grid.then(|| Grid::new(segs, &all, CELL_SCALE)),
            facing,
            seen: Mutex::new(vec![0; n.div_ceil(64)]),
        }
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

    /// Runs `f` on fresh marks, then writes the marked pieces in increasing order into `out`.
    fn gather(&self, out: &mut Vec<u32>, f: impl FnOnce(&mut Marks)) {
        out.clear();
        let mut guard = self.seen.lock().unwrap_or_else(|e| e.into_inner());
        let mut m = Marks { seen: std::mem::take(&mut *guard), span: (usize::MAX, 0) };
        f(&mut m);
        if m.span.0 < m.span.1 {
            for (w, word) in m.seen.iter_mut().enumerate().take(m.span.1).skip(m.span.0) {
                let mut bits = std::mem::take(word);
                while bits != 0 {
                    out.push((w as u32) << 6 | bits.trailing_zeros());
                    bits &= bits - 1;
                }
            }
        }
        *guard = m.seen;
    }

    /// Pieces that may meet the segment a→b (sorted, unique) into `out`.
    pub(crate) fn along(&self, a: Vec2, b: Vec2, out: &mut Vec<u32>) {
        match &self.grid {
            None => self.all(out),
            Some(g) => self.gather(out, |m| g.walk(a, b.sub(a), 1.0, m)),
        }
    }

    /// Pieces that may meet the ray `o + t·d`, 0 ≤ t ≤ `max_t` (unbounded if None).
    pub(crate) fn ray(&self, o: Vec2, d: Vec2, max_t: Option<f64>, out: &mut Vec<u32>) {
        match &self.grid {
            None => self.all(out),
            Some(g) => self.gather(out, |m| g.walk(o, d, max_t.unwrap_or(f64::INFINITY), m)),
        }
    }

    /// Pieces that may meet the fan ±`half` about bearing `yaw` from `s`
    /// within `max_r` of it (all pieces for a fan wider than ±80°).
    pub(crate) fn fan(&self, s: Vec2, yaw: f64, half: f64, max_r: f64, out: &mut Vec<u32>) {
        if self.grid.is_none() || half.abs() >= 80f64.to_radians() {
            return self.all(out);
        }
        let (e0, e1) = (Vec2::from_angle(yaw - half), Vec2::from_angle(yaw + half));
        // The sector of radius R lies inside the triangle with sides R/cos(half).
        let far = (max_r + 1e-3) / half.cos();
        let tri = [s, s.add(e0.scale(far)), s.add(e1.scale(far))];
        let g = self.grid.as_ref().expect("checked above");
        self.gather(out, |m| g.polygon(&tri, m));
    }

    /// Pieces `w2` that may be seen perpendicularly from the image `s_img` of
    /// the sensor in `mirror` through the mirror, within `max_r` of the image:
    /// the foot on `w2` lies in the mirror's window ([`mirror_window`]) and
    /// `w2`'s normal points along a direction of the window.
    pub(crate) fn mirror_pairs(&self, mirror: &Segment, s_img: Vec2, max_r: f64, out: &mut Vec<u32>) {
        let window = match (&self.grid, mirror_window(mirror, s_img, max_r)) {
            (Some(_), Some(w)) => w,
            _ => return self.all(out),
        };
        // The window's directions mod a half turn (diamond units): [lo, lo + |turn|], |turn| < 2.
        let (da, db) = (diamond(window[0].sub(s_img)), diamond(window[1].sub(s_img)));
        let turn = (db - da + 2.0).rem_euclid(4.0) - 2.0;
        let lo = if turn >= 0.0 { da } else { db }.rem_euclid(2.0);
        let width = 2.0 / N_FACING_BINS as f64;
        let k0 = ((lo - FACING_TOL) / width).floor() as i64;
        let k1 = ((lo + turn.abs() + FACING_TOL) / width).floor() as i64;
        let nb = N_FACING_BINS as i64;
        self.gather(out, |m| {
            for k in k0..=k1.min(k0 + nb - 1) {
                if let Some(g) = &self.facing[k.rem_euclid(nb) as usize] {
                    g.polygon(&window, m);
                }
            }
        });
    }
}

impl Grid {
    /// A grid over the pieces `members` of `segs`.
    fn new(segs: &[Segment], members: &[u32], scale: f64) -> Grid {
        let (mut lo, mut hi) = (Vec2::new(f64::INFINITY, f64::INFINITY), Vec2::new(-f64::INFINITY, -f64::INFINITY));
        for &i in members {
            let s = &segs[i as usize];
            for p in [s.a, s.b] {
                lo = Vec2::new(lo.x.min(p.x), lo.y.min(p.y));
                hi = Vec2::new(hi.x.max(p.x), hi.y.max(p.y));
            }
        }
        let pad = 4.0 * MARGIN_M;
        lo = lo.sub(Vec2::new(pad, pad));
        hi = hi.add(Vec2::new(pad, pad));
        let (w, h) = (hi.x - lo.x, hi.y - lo.y);
        let mut cell = scale * (w * h / members.len() as f64).sqrt();
        cell = cell.max(w.max(h) / 4096.0).max(1e-3);
        while ((w / cell).ceil() * (h / cell).ceil()) as usize > MAX_CELLS {
            cell *= 1.5;
        }
        let nx = ((w / cell).ceil() as usize).max(1);
        let ny = ((h / cell).ceil() as usize).max(1);
        let mut g = Grid { origin: lo, cell, inv: 1.0 / cell, nx, ny, start: vec![0; nx * ny + 1], items: Vec::new() };
        let mut cells_of: Vec<Vec<u32>> = vec![Vec::new(); nx * ny];
        for &i in members {
            g.register(&segs[i as usize], |c| cells_of[c].push(i));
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
        (self.column(p.x), self.row(p.y))
    }

    /// Truncation is the floor here: negative values clamp to 0 (and NaN casts to 0).
    fn column(&self, x: f64) -> usize {
        (((x - self.origin.x) * self.inv).max(0.0) as usize).min(self.nx - 1)
    }

    fn row(&self, y: f64) -> usize {
        (((y - self.origin.y) * self.inv).max(0.0) as usize).min(self.ny - 1)
    }

    fn mark_cell(&self, c: usize, m: &mut Marks) {
        for &i in &self.items[self.start[c] as usize..self.start[c + 1] as usize] {
            m.mark(i);
        }
    }

    /// Amanatides–Woo walk of the cells along `o + t·d`, 0 ≤ t ≤ `t_max`.
    fn walk(&self, o: Vec2, d: Vec2, t_max: f64, m: &mut Marks) {
        let hi = Vec2::new(self.origin.x + self.nx as f64 * self.cell, self.origin.y + self.ny as f64 * self.cell);
        let Some((t0, t1)) = clip_box(o, d, 0.0, t_max, self.origin, hi) else { return };
        let (mut ix, mut iy) = self.cell_of(o.add(d.scale(t0)));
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
            self.mark_cell(iy * self.nx + ix, m);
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
    }

    /// The cells under the convex polygon `pts`, row by row.
    fn polygon(&self, pts: &[Vec2], marks: &mut Marks) {
        let m = MARGIN_M;
        let (mut lo, mut hi) = (Vec2::new(f64::INFINITY, f64::INFINITY), Vec2::new(-f64::INFINITY, -f64::INFINITY));
        for p in pts {
            lo = Vec2::new(lo.x.min(p.x), lo.y.min(p.y));
            hi = Vec2::new(hi.x.max(p.x), hi.y.max(p.y));
        }
        let top = Vec2::new(self.origin.x + self.nx as f64 * self.cell, self.origin.y + self.ny as f64 * self.cell);
        if hi.x + m < self.origin.x || hi.y + m < self.origin.y || lo.x - m > top.x || lo.y - m > top.y {
            return;
        }
        let (iy0, iy1) = (self.row(lo.y - m), self.row(hi.y + m));
        for iy in iy0..=iy1 {
            let b0 = self.origin.y + iy as f64 * self.cell - m;
            let b1 = b0 + self.cell + 2.0 * m;
            let Some((x0, x1)) = band_extent(pts, b0, b1) else { continue };
            for ix in self.column(x0 - m)..=self.column(x1 + m) {
                self.mark_cell(iy * self.nx + ix, marks);
            }
        }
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
    let len = e.dot(e).sqrt();
    if len < 1e-12 {
        return None;
    }
    // The mirror grown a little at both ends: the exact test accepts a hair beyond.
    let grow = e.scale((1e-9 * (1.0 + len)) / len);
    let (qa, qb) = (mirror.a.sub(grow), mirror.b.add(grow));
    let (va, vb) = (qa.sub(s_img), qb.sub(s_img));
    let (la, lb) = (va.dot(va).sqrt(), vb.dot(vb).sqrt());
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
