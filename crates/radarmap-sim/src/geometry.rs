//! Planar geometry: points, wall segments, ray/segment and ray/circle hits,
//! mirror images. Everything is in the world frame, metres.

/// A point or vector in the floor plane (m).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Vec2 {
    pub x: f64,
    pub y: f64,
}

impl Vec2 {
    pub const fn new(x: f64, y: f64) -> Self {
        Vec2 { x, y }
    }
    pub fn from_angle(a_rad: f64) -> Self {
        Vec2::new(a_rad.cos(), a_rad.sin())
    }
    #[allow(clippy::should_implement_trait)] // a plain method: no operator-trait import at every call
    pub fn add(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x + o.x, self.y + o.y)
    }
    #[allow(clippy::should_implement_trait)]
    pub fn sub(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x - o.x, self.y - o.y)
    }
    pub fn scale(self, k: f64) -> Vec2 {
        Vec2::new(self.x * k, self.y * k)
    }
    pub fn dot(self, o: Vec2) -> f64 {
        self.x * o.x + self.y * o.y
    }
    pub fn cross(self, o: Vec2) -> f64 {
        self.x * o.y - self.y * o.x
    }
    pub fn norm(self) -> f64 {
        self.x.hypot(self.y)
    }
    pub fn angle(self) -> f64 {
        self.y.atan2(self.x)
    }
}

/// One straight piece of a wall polyline with its material index.
#[derive(Clone, Debug)]
pub struct Segment {
    pub a: Vec2,
    pub b: Vec2,
    pub material: usize,
    /// Index of the wall (polyline) in the scene, for debugging output.
    pub wall: usize,
}

impl Segment {
    pub fn dir(&self) -> Vec2 {
        self.b.sub(self.a)
    }
    /// Unit normal (left of a→b).
    pub fn normal(&self) -> Vec2 {
        let d = self.dir();
        let n = d.norm().max(1e-12);
        Vec2::new(-d.y / n, d.x / n)
    }
    /// Foot of the perpendicular from `p` if it lies on the segment.
    pub fn foot(&self, p: Vec2) -> Option<Vec2> {
        let d = self.dir();
        let len2 = d.dot(d);
        if len2 < 1e-18 {
            return None;
        }
        let u = p.sub(self.a).dot(d) / len2;
        if (0.0..=1.0).contains(&u) {
            Some(self.a.add(d.scale(u)))
        } else {
            None
        }
    }
    /// Mirror image of `p` across the segment's line.
    pub fn mirror(&self, p: Vec2) -> Vec2 {
        let n = self.normal();
        let dist = p.sub(self.a).dot(n);
        p.sub(n.scale(2.0 * dist))
    }
}

/// Distance along the ray `o + t·d` (|d| = 1) to the segment, if hit with t > t_min.
#[inline]
pub fn ray_segment(o: Vec2, d: Vec2, s: &Segment, t_min: f64) -> Option<f64> {
    let e = s.dir();
    let denom = d.cross(e);
    if denom.abs() < 1e-15 {
        return None;
    }
    let w = s.a.sub(o);
    let t = w.cross(e) / denom;
    let u = w.cross(d) / denom;
    if t > t_min && (-1e-12..=1.0 + 1e-12).contains(&u) {
        Some(t)
    } else {
        None
    }
}

/// Distance along the ray `o + t·d` (|d| = 1) to a circle of radius `r` about `c`.
pub fn ray_circle(o: Vec2, d: Vec2, c: Vec2, r: f64) -> Option<f64> {
    let w = c.sub(o);
    let tc = w.dot(d);
    let d2 = w.dot(w) - tc * tc;
    if d2 > r * r {
        return None;
    }
    let h = (r * r - d2).sqrt();
    let t = if tc - h > 1e-9 { tc - h } else { tc + h };
    (t > 1e-9).then_some(t)
}

/// Wraps an angle to (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let mut x = a % std::f64::consts::TAU;
    if x <= -std::f64::consts::PI {
        x += std::f64::consts::TAU;
    } else if x > std::f64::consts::PI {
        x -= std::f64::consts::TAU;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_hits_perpendicular_wall() {
        let s = Segment { a: Vec2::new(3.0, -1.0), b: Vec2::new(3.0, 1.0), material: 0, wall: 0 };
        let t = ray_segment(Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), &s, 1e-9).unwrap();
        assert!((t - 3.0).abs() < 1e-12);
        assert!(ray_segment(Vec2::new(0.0, 0.0), Vec2::new(-1.0, 0.0), &s, 1e-9).is_none());
        let m = s.mirror(Vec2::new(0.0, 0.5));
        assert!((m.x - 6.0).abs() < 1e-12 && (m.y - 0.5).abs() < 1e-12);
        assert_eq!(s.foot(Vec2::new(0.0, 2.0)), None);
    }

    #[test]
    fn wrap() {
        assert!((wrap_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-12);
    }
}
