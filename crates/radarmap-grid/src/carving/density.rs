//! View weights from the density of looks in pose space (`max_looks_per_pose`).
//!
//! Looks from nearly the same pose see the same geometry: the same multipath
//! ghosts, the same arc flanks. Summed as independent views, a log sampled
//! ten times as densely (a faster sensor, a robot standing still) would hold
//! ten times the evidence of every ghost and lift it over the prior, so the
//! same drive would map worse the faster it was recorded. A pose cell —
//! sensor positions within `pose_cell_m` and bearings within
//! `pose_cell_beamwidths` of the beamwidth, as an ellipsoid about each look —
//! holding n looks gives each min(1, `max_looks_per_pose` / n) of a view.
//! Online (`passes` 1) a look can count only the looks before it: n is
//! theirs plus one, so a robot standing still adds views only as the
//! logarithm of its looks (Σ min(1, c/k) ≈ c·(1 + ln(n/c))).

use std::collections::HashMap;
use std::hash::BuildHasherDefault;

use super::floor_i32;
use crate::tiles::KeyHasher;

/// A look's pose as the density count sees it.
#[derive(Clone, Copy)]
pub(super) struct Pose {
    pub(super) x_m: f64,
    pub(super) y_m: f64,
    pub(super) bearing_rad: f64,
}

/// Poses bucketed by pose cell, for counting the looks near a pose.
pub(super) struct PoseIndex {
    cell_m: f64,
    cell_rad: f64,
    /// Bearing buckets: they tile the circle exactly, each at least `cell_rad` wide.
    n_b: i32,
    b_w: f64,
    /// Poses by bucket key (`packed`), with the tiles' multiplicative hash.
    buckets: HashMap<u64, Vec<Pose>, BuildHasherDefault<KeyHasher>>,
}

impl PoseIndex {
    pub(super) fn new(cell_m: f64, cell_rad: f64) -> Self {
        let n_b = ((std::f64::consts::TAU / cell_rad).floor() as i32).max(1);
        PoseIndex { cell_m, cell_rad, n_b, b_w: std::f64::consts::TAU / n_b as f64, buckets: HashMap::default() }
    }

    fn key(&self, p: &Pose) -> (i32, i32, i32) {
        let b = p.bearing_rad.rem_euclid(std::f64::consts::TAU);
        (floor_i32(p.x_m / self.cell_m), floor_i32(p.y_m / self.cell_m), floor_i32(b / self.b_w).min(self.n_b - 1))
    }

    pub(super) fn insert(&mut self, p: Pose) {
        let (x, y, b) = self.key(&p);
        self.buckets.entry(packed(x, y, b)).or_default().push(p);
    }

    /// The bearing-bucket offsets to visit: fewer than three buckets are each met once.
    fn bearing_offsets(&self) -> &'static [i32] {
        if self.n_b < 3 {
            &[0]
        } else {
            &[-1, 0, 1]
        }
    }

    /// The buckets about bucket `k` (itself and its neighbours) that hold poses.
    fn around(&self, (kx, ky, kb): (i32, i32, i32)) -> impl Iterator<Item = &[Pose]> + '_ {
        (-1..=1)
            .flat_map(move |dx| (-1..=1).flat_map(move |dy| self.bearing_offsets().iter().map(move |&db| (dx, dy, db))))
            .filter_map(move |(dx, dy, db)| self.buckets.get(&packed(kx + dx, ky + dy, (kb + db).rem_euclid(self.n_b))))
            .map(Vec::as_slice)
    }

    /// The poses held in the buckets about bucket `k` (an upper bound of `count_near`).
    fn count_buckets(&self, k: (i32, i32, i32)) -> usize {
        self.around(k).map(<[Pose]>::len).sum()
    }

    /// The poses held within (|Δxy| / cell_m)² + (Δbearing / cell_rad)² ≤ 1 of `p`.
    pub(super) fn count_near(&self, p: &Pose) -> usize {
        let pi = std::f64::consts::PI;
        let near = |q: &&Pose| {
            let d = (q.bearing_rad - p.bearing_rad + pi).rem_euclid(std::f64::consts::TAU) - pi;
            let (ex, ey) = (q.x_m - p.x_m, q.y_m - p.y_m);
            (ex * ex + ey * ey) / (self.cell_m * self.cell_m) + (d / self.cell_rad).powi(2) <= 1.0
        };
        self.around(self.key(p)).flatten().filter(near).count()
    }
}

/// One u64 of a bucket (x, y, bearing): 24 bits of x and y (5 000 km of
/// 0.3 m cells before two buckets share a key — which costs time, not
/// counts: `count_near` tests every pose), 16 of the bearing bucket.
fn packed(x: i32, y: i32, b: i32) -> u64 {
    ((x as u32 as u64 & 0xff_ffff) << 40) | ((y as u32 as u64 & 0xff_ffff) << 16) | (b as u32 as u64 & 0xffff)
}

/// A look's share of a view when n looks (itself included) crowd its pose cell.
pub(super) fn share(max_looks: f64, n: usize) -> f64 {
    if max_looks <= 0.0 {
        1.0
    } else {
        (max_looks / n.max(1) as f64).min(1.0)
    }
}

/// A crowded look thinned (`thin_crowded_looks`): a full view with
/// probability `share`, else none (0), drawn from `key` — a hash of the look's
/// own pose and echoes, so the same look is kept or dropped wherever and in
/// whatever order it comes. The expected evidence stays `share` of a view.
fn keeps(share: f64, key: u64) -> f64 {
    if share >= 1.0 {
        return 1.0;
    }
    if uniform(key) < share {
        1.0
    } else {
        0.0
    }
}

/// A uniform number in [0, 1) drawn from `key`: the top 53 bits of a
/// SplitMix64 finaliser.
pub(super) fn uniform(key: u64) -> f64 {
    let mut z = key.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}

/// Thins crowded looks (`thin_crowded_looks`): each share below 1 becomes
/// `keeps` of it, drawn from the look's content key. Identical looks (a
/// replayed log, a noiseless stationary sensor) are told apart by their
/// occurrence: the k-th of them has its own draw, whatever the order they came in.
pub(super) fn thin(shares: &mut [f64], keys: impl Iterator<Item = u64>) {
    let mut seen: HashMap<u64, u64, BuildHasherDefault<KeyHasher>> = HashMap::default();
    for (w, key) in shares.iter_mut().zip(keys) {
        let nth = seen.entry(key).or_insert(0);
        *w = keeps(*w, key ^ nth.wrapping_mul(0xd6e8_feb8_6659_fd93));
        *nth += 1;
    }
}

/// A key of a look's content (its pose and echoes' bits), for `keeps`.
pub(super) fn content_key(values: impl Iterator<Item = f64>) -> u64 {
    // FNV-1a over the values' bits: looks that differ anywhere get unrelated keys.
    values.fold(0xcbf2_9ce4_8422_2325u64, |h, v| (h ^ v.to_bits()).wrapping_mul(0x0000_0100_0000_01b3))
}

/// min(1, max_looks / n) per pose, n = the looks (itself included) in its
/// pose cell. 0 `max_looks`: all 1.
pub(super) fn view_weights(poses: &[Pose], cell_m: f64, cell_rad: f64, max_looks: f64) -> Vec<f64> {
    if max_looks <= 0.0 || poses.len() as f64 <= max_looks {
        return vec![1.0; poses.len()];
    }
    let mut index = PoseIndex::new(cell_m, cell_rad);
    poses.iter().for_each(|&p| index.insert(p));
    // Where the 27 buckets about a pose hold no more than `max_looks` poses,
    // its ellipsoid cannot either: a full view, without counting.
    let mut around: HashMap<u64, usize, BuildHasherDefault<KeyHasher>> = HashMap::default();
    poses
        .iter()
        .map(|p| {
            let k = index.key(p);
            let bound = *around.entry(packed(k.0, k.1, k.2)).or_insert_with(|| index.count_buckets(k));
            if bound as f64 <= max_looks {
                1.0
            } else {
                share(max_looks, index.count_near(p))
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crowded_poses_share_their_views_and_sparse_ones_keep_theirs() {
        // 500 looks at one pose, and 50 looks 1 m apart along a line.
        let mut poses: Vec<Pose> = (0..500).map(|_| Pose { x_m: 0.0, y_m: 0.0, bearing_rad: 0.3 }).collect();
        poses.extend((0..50).map(|i| Pose { x_m: 10.0 + i as f64, y_m: 0.0, bearing_rad: 0.3 }));
        let w = view_weights(&poses, 0.3, 0.1, 100.0);
        let crowd: f64 = w[..500].iter().sum();
        assert!((crowd - 100.0).abs() < 1e-9, "the crowded pose is worth {crowd} views");
        assert!(w[500..].iter().all(|&v| v == 1.0));
        // The bearing wraps: looks at +179.9° and −179.9° are one pose.
        let pi = std::f64::consts::PI;
        let wrap = [
            Pose { x_m: 0.0, y_m: 0.0, bearing_rad: pi - 0.002 },
            Pose { x_m: 0.0, y_m: 0.0, bearing_rad: 0.002 - pi },
        ];
        assert_eq!(view_weights(&wrap, 0.3, 0.1, 1.0), vec![0.5, 0.5]);
        // Other bearings from the same place are other views.
        let fan: Vec<Pose> = (0..12).map(|i| Pose { x_m: 0.0, y_m: 0.0, bearing_rad: 0.5 * i as f64 }).collect();
        assert!(view_weights(&fan, 0.3, 0.1, 1.0).iter().all(|&v| v == 1.0));
        assert!(view_weights(&poses, 0.3, 0.1, 0.0).iter().all(|&v| v == 1.0), "0: off");
        // Counted as they come (online), the crowd's views grow as c·(1 + ln(n/c)).
        let mut index = PoseIndex::new(0.3, 0.1);
        let online: f64 = poses[..500]
            .iter()
            .map(|&p| {
                index.insert(p);
                share(100.0, index.count_near(&p))
            })
            .sum();
        let expect = 100.0 * (1.0 + (500.0f64 / 100.0).ln());
        assert!((online - expect).abs() < 1.0, "online {online}, expected ≈ {expect}");
    }
}
