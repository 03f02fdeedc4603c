//! Robot trajectories: waypoints driven at constant speed with turns on the
//! spot, or samples (t, x, y, θ) from a CSV file, interpolated linearly.

use crate::error::SimError;
use crate::geometry::wrap_angle;
use radarmap_core::Pose2;

#[derive(Clone, Debug)]
pub enum Phase {
    Turn { x: f64, y: f64, from: f64, delta: f64, duration_s: f64 },
    Drive { x0: f64, y0: f64, x1: f64, y1: f64, theta: f64, duration_s: f64 },
}

#[derive(Clone, Debug)]
pub enum Trajectory {
    /// Turn-then-drive phases; the pose holds after the last one.
    Phases { phases: Vec<Phase>, start: Pose2 },
    /// Samples sorted by time; `theta` unwrapped so interpolation never jumps.
    Samples { t_s: Vec<f64>, x_m: Vec<f64>, y_m: Vec<f64>, yaw_rad: Vec<f64> },
}

impl Trajectory {
    /// Waypoints driven at `speed_mps`, turning on the spot at `turn_rate_rad_s`.
    /// The initial heading faces the first leg unless `start_heading_rad` is given.
    pub fn from_waypoints(
        points: &[[f64; 2]],
        speed_mps: f64,
        turn_rate_rad_s: f64,
        start_heading_rad: Option<f64>,
    ) -> Trajectory {
        let first_heading = points
            .windows(2)
            .find(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]) > 1e-9)
            .map(|w| (w[1][1] - w[0][1]).atan2(w[1][0] - w[0][0]))
            .unwrap_or(0.0);
        let mut heading = start_heading_rad.unwrap_or(first_heading);
        let start = Pose2 { x_m: points[0][0], y_m: points[0][1], yaw_rad: heading };
        let mut phases = Vec::new();
        for w in points.windows(2) {
            let (dx, dy) = (w[1][0] - w[0][0], w[1][1] - w[0][1]);
            let len = dx.hypot(dy);
            if len < 1e-9 {
                continue;
            }
            let target = dy.atan2(dx);
            let delta = wrap_angle(target - heading);
            if delta.abs() > 1e-9 {
                phases.push(Phase::Turn {
                    x: w[0][0],
                    y: w[0][1],
                    from: heading,
                    delta,
                    duration_s: delta.abs() / turn_rate_rad_s,
                });
            }
            heading = target;
            phases.push(Phase::Drive {
                x0: w[0][0],
                y0: w[0][1],
                x1: w[1][0],
                y1: w[1][1],
                theta: target,
                duration_s: len / speed_mps,
            });
        }
        Trajectory::Phases { phases, start }
    }

    /// Samples (t, x, y, θ); times must increase.
    pub fn from_samples(rows: &[[f64; 4]]) -> Trajectory {
        let mut t = Vec::with_capacity(rows.len());
        let mut x = Vec::with_capacity(rows.len());
        let mut y = Vec::with_capacity(rows.len());
        let mut th: Vec<f64> = Vec::with_capacity(rows.len());
        for r in rows {
            t.push(r[0]);
            x.push(r[1]);
            y.push(r[2]);
            let v = match th.last() {
                Some(&prev) => prev + wrap_angle(r[3] - prev),
                None => r[3],
            };
            th.push(v);
        }
        Trajectory::Samples { t_s: t, x_m: x, y_m: y, yaw_rad: th }
    }

    /// Time of the last motion (s); the pose is constant afterwards.
    pub fn duration_s(&self) -> f64 {
        match self {
            Trajectory::Phases { phases, .. } => phases
                .iter()
                .map(|p| match p {
                    Phase::Turn { duration_s, .. } | Phase::Drive { duration_s, .. } => *duration_s,
                })
                .sum(),
            Trajectory::Samples { t_s, .. } => *t_s.last().unwrap_or(&0.0),
        }
    }

    /// True pose at time `t_s` (θ wrapped to (−π, π]).
    pub fn pose(&self, t_s: f64) -> Pose2 {
        match self {
            Trajectory::Phases { phases, start } => {
                let mut t = t_s.max(0.0);
                let mut last = *start;
                for p in phases {
                    match *p {
                        Phase::Turn { x, y, from, delta, duration_s } => {
                            if t < duration_s {
                                let th = from + delta * t / duration_s;
                                return Pose2 { x_m: x, y_m: y, yaw_rad: wrap_angle(th) };
                            }
                            t -= duration_s;
                            last = Pose2 { x_m: x, y_m: y, yaw_rad: wrap_angle(from + delta) };
                        }
                        Phase::Drive { x0, y0, x1, y1, theta, duration_s } => {
                            if t < duration_s {
                                let u = t / duration_s;
                                return Pose2 {
                                    x_m: x0 + (x1 - x0) * u,
                                    y_m: y0 + (y1 - y0) * u,
                                    yaw_rad: wrap_angle(theta),
                                };
                            }
                            t -= duration_s;
                            last = Pose2 { x_m: x1, y_m: y1, yaw_rad: wrap_angle(theta) };
                        }
                    }
                }
                last
            }
            Trajectory::Samples { t_s: ts, x_m, y_m, yaw_rad } => {
                let n = ts.len();
                if t_s <= ts[0] {
                    return Pose2 { x_m: x_m[0], y_m: y_m[0], yaw_rad: wrap_angle(yaw_rad[0]) };
                }
                if t_s >= ts[n - 1] {
                    return Pose2 { x_m: x_m[n - 1], y_m: y_m[n - 1], yaw_rad: wrap_angle(yaw_rad[n - 1]) };
                }
                let i = ts.partition_point(|&v| v <= t_s).max(1) - 1;
                let u = (t_s - ts[i]) / (ts[i + 1] - ts[i]);
                let lerp = |a: &[f64]| a[i] + (a[i + 1] - a[i]) * u;
                Pose2 { x_m: lerp(x_m), y_m: lerp(y_m), yaw_rad: wrap_angle(lerp(yaw_rad)) }
            }
        }
    }
}

/// Parses `t,x,y,theta` CSV text (header line and `#` comments allowed).
pub fn parse_csv(text: &str) -> Result<Vec<[f64; 4]>, SimError> {
    let mut rows: Vec<[f64; 4]> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let parts: Vec<&str> = l.split([',', ';', '\t']).map(str::trim).collect();
        let nums: Option<Vec<f64>> = parts.iter().map(|p| p.parse::<f64>().ok()).collect();
        match nums {
            Some(v) if v.len() >= 4 && v.iter().all(|x| x.is_finite()) => {
                if let Some(prev) = rows.last() {
                    if v[0] <= prev[0] {
                        let message = format!("time {} does not increase (expected increasing t)", v[0]);
                        return Err(SimError::CsvLine { line: i + 1, message });
                    }
                }
                rows.push([v[0], v[1], v[2], v[3]]);
            }
            _ if rows.is_empty() && parts.first().is_some_and(|p| p.parse::<f64>().is_err()) => continue, // header
            _ => {
                let message = format!("'{l}' is invalid (expected 4 numbers t,x,y,theta)");
                return Err(SimError::CsvLine { line: i + 1, message });
            }
        }
    }
    if rows.is_empty() {
        return Err(SimError::CsvEmpty);
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn waypoints_turn_on_the_spot_then_drive() {
        let tr = Trajectory::from_waypoints(&[[0.0, 0.0], [2.0, 0.0], [2.0, 1.0]], 0.5, FRAC_PI_2, None);
        // 4 s drive, 1 s turn (90° at 90°/s), 2 s drive.
        assert!((tr.duration_s() - 7.0).abs() < 1e-12);
        let p = tr.pose(2.0);
        assert!((p.x_m - 1.0).abs() < 1e-12 && p.yaw_rad.abs() < 1e-12);
        let p = tr.pose(4.5);
        assert!((p.x_m - 2.0).abs() < 1e-12 && (p.yaw_rad - FRAC_PI_2 / 2.0).abs() < 1e-12);
        let p = tr.pose(100.0);
        assert!((p.y_m - 1.0).abs() < 1e-12 && (p.yaw_rad - FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn csv_interpolates_through_the_wrap() {
        let rows = parse_csv("t,x,y,theta\n0,0,0,3.1\n1,1,0,-3.1\n").unwrap();
        let tr = Trajectory::from_samples(&rows);
        let p = tr.pose(0.5);
        assert!((p.x_m - 0.5).abs() < 1e-12);
        assert!((p.yaw_rad.abs() - std::f64::consts::PI).abs() < 1e-9, "{}", p.yaw_rad);
        assert!(parse_csv("0,0,0\n").unwrap_err().to_string().contains("line 1"));
    }
}
