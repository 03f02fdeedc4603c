//! Sensor front ends behind one trait: the simulator (`sim`), the Orion
//! hardware over Linux SPI (`spidev`) and a tone generator for pipeline tests
//! (`tone`).

pub mod sim;
pub mod spi;
pub mod tone;

use radarmap_core::{Mount, Pose2, SensorConfig};
use std::fmt;

/// What the pipeline asks of one acquisition.
#[derive(Clone, Copy, Debug)]
pub struct AcquireRequest {
    /// Sequence number the measurement will carry.
    pub seq: u64,
    /// Sensor time at the start of the measurement (s).
    pub t_s: f64,
    /// Pan angle reported by the pan source at the start of the measurement.
    pub pan_rad: f64,
}

/// What a front end reports besides the samples.
#[derive(Clone, Copy, Debug, Default)]
pub struct AcquireMeta {
    /// Overrides the sensor time (front ends with their own clock, e.g. the simulator).
    pub t_s: Option<f64>,
    /// Overrides the pan angle (front ends that move the sensor themselves).
    pub pan_rad: Option<f64>,
    /// True robot pose (simulator only).
    pub pose: Option<Pose2>,
    /// Odometry pose (simulator only).
    pub odometry: Option<Pose2>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct FrontEndError(pub String);

impl fmt::Display for FrontEndError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for FrontEndError {}

impl From<std::io::Error> for FrontEndError {
    fn from(e: std::io::Error) -> Self {
        FrontEndError(e.to_string())
    }
}

/// One sensor front end. The pipeline's acquisition thread owns it and calls
/// [`FrontEnd::configure`] only at measurement boundaries (when the config
/// revision changed) and [`FrontEnd::acquire`] once per measurement.
pub trait FrontEnd: Send {
    /// Short name for status ("sim", "spidev", "tone").
    fn name(&self) -> String;
    /// Program the front end for `config` (already validated).
    fn configure(&mut self, config: &SensorConfig) -> Result<(), FrontEndError>;
    /// Take one measurement: restart the modulation and capture `config.samples`
    /// decimated int16 ADC codes (−2048…2047) into `buf` (resized by the callee).
    fn acquire(&mut self, req: &AcquireRequest, buf: &mut Vec<i16>) -> Result<AcquireMeta, FrontEndError>;
    /// Real-time pacing rate (measurements/s), or None when the front end itself
    /// takes real time per measurement (hardware).
    fn nominal_rate_hz(&self, config: &SensorConfig) -> Option<f64>;
    /// True when the front end has its own (virtual) clock: sensor time then
    /// advances by 1/rate per measurement instead of following the wall clock.
    fn virtual_clock(&self) -> bool {
        false
    }
    /// Sensor mount on the robot.
    fn mount(&self) -> Mount {
        Mount::default()
    }
    /// Configuration to start with (e.g. the scene's); None: Table 4.1 defaults.
    fn initial_config(&self) -> Option<SensorConfig> {
        None
    }
    /// Initial sweep (amplitude rad, period s) for the simulated sweeper.
    fn initial_sweep(&self) -> Option<(f64, f64)> {
        None
    }
}
