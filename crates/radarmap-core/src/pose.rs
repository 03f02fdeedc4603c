//! Where the robot is and where the radar sits on it: the one definition the
//! simulator, the server and the bindings share.

/// Planar pose in the world frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pose2 {
    pub x_m: f64,
    pub y_m: f64,
    /// Heading, counter-clockwise from +x (rad).
    pub yaw_rad: f64,
}

/// Where the radar sits on the robot, in the robot frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mount {
    pub x_m: f64,
    pub y_m: f64,
    /// Height above the floor (m).
    pub z_m: f64,
    /// Boresight relative to the robot's heading (90° = facing left).
    pub yaw_rad: f64,
    /// Boresight elevation, positive up.
    pub tilt_rad: f64,
}

/// The usual mount: half a metre up, facing left of the robot, level.
pub const DEFAULT_MOUNT_Z_M: f64 = 0.5;
pub const DEFAULT_MOUNT_YAW_DEG: f64 = 90.0;

impl Default for Mount {
    fn default() -> Self {
        Mount { x_m: 0.0, y_m: 0.0, z_m: DEFAULT_MOUNT_Z_M, yaw_rad: DEFAULT_MOUNT_YAW_DEG.to_radians(), tilt_rad: 0.0 }
    }
}
