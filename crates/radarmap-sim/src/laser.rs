//! Reference planar laser scanner (Hokuyo/SICK-like) ray-cast against walls and
//! targets. Glass and other materials with `laser_transparency` let a beam pass
//! with that probability.

use crate::geometry::{ray_circle, ray_segment, Vec2};
use crate::scene::{LaserSpec, Scene};
use radarmap_core::Pose2;
use rand::Rng;
use rand_distr::StandardNormal;

/// One laser scan; ranges beyond `max_range_m` (no hit) are +∞.
#[derive(Clone, Debug, PartialEq)]
pub struct LaserScan {
    pub t_s: f64,
    /// True robot pose the scan was taken from.
    pub robot: Pose2,
    pub angle_min_rad: f64,
    pub angle_increment_rad: f64,
    pub ranges_m: Vec<f32>,
    pub max_range_m: f64,
    /// Scanner yaw on the robot.
    pub mount_yaw_rad: f64,
}

/// Casts one scan from `robot` at scene time `t_s`.
pub fn cast_scan<R: Rng>(scene: &Scene, spec: &LaserSpec, robot: Pose2, t_s: f64, rng: &mut R) -> LaserScan {
    let (c, s) = (robot.yaw_rad.cos(), robot.yaw_rad.sin());
    let o = Vec2::new(robot.x_m + c * spec.x_m - s * spec.y_m, robot.y_m + s * spec.x_m + c * spec.y_m);
    let n = spec.beams as usize;
    let full_circle = (spec.fov_rad - std::f64::consts::TAU).abs() < 1e-9;
    let inc = if n > 1 {
        if full_circle {
            spec.fov_rad / n as f64
        } else {
            spec.fov_rad / (n - 1) as f64
        }
    } else {
        0.0
    };
    let angle_min = if n > 1 { -spec.fov_rad / 2.0 } else { 0.0 };
    let targets: Vec<Vec2> = scene.targets.iter().map(|t| t.position_at(t_s)).collect();
    let mut hits: Vec<(f64, Option<usize>)> = Vec::with_capacity(16);
    let mut ranges = Vec::with_capacity(n);
    for i in 0..n {
        let a = robot.yaw_rad + spec.yaw_rad + angle_min + inc * i as f64;
        let d = Vec2::from_angle(a);
        hits.clear();
        for seg in &scene.segments {
            if let Some(t) = ray_segment(o, d, seg, 1e-6) {
                if t <= spec.max_range_m {
                    hits.push((t, Some(seg.material)));
                }
            }
        }
        for p in &targets {
            if let Some(t) = ray_circle(o, d, *p, spec.target_radius_m) {
                if t <= spec.max_range_m {
                    hits.push((t, None));
                }
            }
        }
        hits.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        let mut r = f64::INFINITY;
        for &(t, m) in &hits {
            let through = match m {
                Some(mi) => {
                    let p = scene.materials[mi].laser_transparency;
                    p > 0.0 && rng.gen::<f64>() < p
                }
                None => false,
            };
            if !through {
                let noise: f64 = rng.sample(StandardNormal);
                r = (t + spec.noise_std_m * noise).max(0.0);
                break;
            }
        }
        ranges.push(r as f32);
    }
    LaserScan {
        t_s,
        robot,
        angle_min_rad: angle_min,
        angle_increment_rad: inc,
        ranges_m: ranges,
        max_range_m: spec.max_range_m,
        mount_yaw_rad: spec.yaw_rad,
    }
}
