//! A processed measurement as shared by every client, and its wire form.

use crate::hub::Kind;
use crate::proto;
use prost::bytes::Bytes;
use radarmap_core::{Mount, Pose2};

#[derive(Clone, Debug)]
pub struct Frame {
    pub seq: u64,
    pub t_s: f64,
    pub config_revision: u64,
    pub pan_rad: f64,
    pub beamwidth_rad: f64,
    pub mount: Mount,
    pub acquired_unix_ns: u64,
    /// int16 codes, little-endian.
    pub raw_le: Bytes,
    pub n_samples: u32,
    pub sample_rate_hz: f64,
    /// float32 amplitudes, little-endian.
    pub profile_le: Bytes,
    pub n_bins: u32,
    pub range_bin_m: f64,
    pub pose: Option<Pose2>,
    pub odometry: Option<Pose2>,
}

impl Frame {
    pub fn raw(&self) -> Vec<i16> {
        self.raw_le.chunks_exact(2).map(|b| i16::from_le_bytes([b[0], b[1]])).collect()
    }

    pub fn profile(&self) -> Vec<f32> {
        self.profile_le.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect()
    }

    pub fn header(&self) -> proto::FrameHeader {
        proto::FrameHeader {
            seq: self.seq,
            t_s: self.t_s,
            config_revision: self.config_revision,
            pan_rad: self.pan_rad,
            beamwidth_rad: self.beamwidth_rad,
            mount: Some(proto::SensorMount {
                x_m: self.mount.x_m,
                y_m: self.mount.y_m,
                z_m: self.mount.z_m,
                yaw_rad: self.mount.yaw_rad,
                tilt_rad: self.mount.tilt_rad,
            }),
            acquired_unix_ns: self.acquired_unix_ns,
        }
    }

    /// Payload bytes of one wire frame of `kind` (for message-size checks).
    pub fn wire_size_estimate(n_samples: usize, n_bins: usize, kind: Kind) -> usize {
        let mut n = 256;
        if kind.wants_raw() {
            n += 2 * n_samples;
        }
        if kind.wants_profile() {
            n += 4 * n_bins;
        }
        n
    }

    pub fn to_wire(&self, kind: Kind, dropped_before: u64, client_id: u64) -> proto::StreamFrame {
        let header = self.header();
        let pose = |p: Option<Pose2>, truth: bool| {
            p.map(|p| proto::RobotPose {
                t_s: self.t_s,
                x_m: p.x_m,
                y_m: p.y_m,
                theta_rad: p.yaw_rad,
                ground_truth: truth,
            })
        };
        proto::StreamFrame {
            header: Some(header),
            raw: kind.wants_raw().then(|| proto::RawFrame {
                header: Some(header),
                samples_le_i16: self.raw_le.clone(),
                n_samples: self.n_samples,
                sample_rate_hz: self.sample_rate_hz,
            }),
            profile: kind.wants_profile().then(|| proto::RangeProfile {
                header: Some(header),
                amplitude_le_f32: self.profile_le.clone(),
                n_bins: self.n_bins,
                range_start_m: 0.0,
                range_bin_m: self.range_bin_m,
            }),
            pose: pose(self.pose, true),
            odometry: pose(self.odometry, false),
            client_dropped_total: dropped_before,
            client_id,
        }
    }
}
