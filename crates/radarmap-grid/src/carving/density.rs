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

use std::collections::HashMap;

use super::floor_i32;

/// A look's pose as the density count sees it.
#[derive(Clone, Copy)]
pub(super) struct Pose {
    pub(super) x_m: f64,
    pub(super) y_m: f64,
    pub(super) bearing_rad: f64,
}

/// min(1, max_looks / n) per pose, n = the looks (itself included) within
/// (|Δxy| / cell_m)² + (Δbearing / cell_rad)² ≤ 1. 0 `max_looks`: all 1.
pub(super) fn view_weights(poses: &[Pose], cell_m: f64, cell_rad: f64, max_looks: f64) -> Vec<f64> {
    if max_looks <= 0.0 || poses.len() as f64 <= max_looks {
        return vec![1.0; poses.len()];
    }
    let tau = std::f64::consts::TAU;
    // Bearing buckets tile the circle exactly, each at least `cell_rad` wide.
    let n_b = ((tau / cell_rad).floor() as i32).max(1);
    let b_w = tau / n_b as f64;
    let key = |p: &Pose| {
        let b = p.bearing_rad.rem_euclid(tau);
        (floor_i32(p.x_m / cell_m), floor_i32(p.y_m / cell_m), (floor_i32(b / b_w)).min(n_b - 1))
    };
    let mut buckets: HashMap<(i32, i32, i32), Vec<u32>> = HashMap::new();
    for (i, p) in poses.iter().enumerate() {
        buckets.entry(key(p)).or_default().push(i as u32);
    }
    poses
        .iter()
        .map(|p| {
            let (kx, ky, kb) = key(p);
            let mut n = 0usize;
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for db in -1..=1 {
                        let b = (kb + db).rem_euclid(n_b);
                        if n_b < 3 && db != 0 {
                            continue; // fewer than three buckets: each is met once
                        }
                        let Some(list) = buckets.get(&(kx + dx, ky + dy, b)) else { continue };
                        n += list
                            .iter()
                            .filter(|&&j| {
                                let q = &poses[j as usize];
                                let d = (q.bearing_rad - p.bearing_rad + std::f64::consts::PI).rem_euclid(tau)
                                    - std::f64::consts::PI;
                                let (ex, ey) = (q.x_m - p.x_m, q.y_m - p.y_m);
                                (ex * ex + ey * ey) / (cell_m * cell_m) + (d / cell_rad).powi(2) <= 1.0
                            })
                            .count();
                    }
                }
            }
            (max_looks / n.max(1) as f64).min(1.0)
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
    }
}
