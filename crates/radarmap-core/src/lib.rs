//! radarmap-core: the IGEP Radar Lambda sensor model and range processing.
//!
//! Pure functions and plain data, no I/O and no Python. Units are SI and named
//! in identifiers (`range_m`, `sample_rate_hz`); angles are radians inside.

pub mod config;
pub mod constants;
pub mod dsp;
pub mod pose;

pub use config::{ConfigError, Pattern, SensorConfig, Window};
pub use pose::{Mount, Pose2};
