//! Range processing (exactly what the sensor server does with a sample block),
//! target detection over profiles, and triangle-sweep range/Doppler separation.

pub mod detect;
pub mod ramp_mean;
pub mod range;
pub mod relax;
pub mod targets;
pub mod triangle;

pub use detect::{
    ca_cfar, fixed_threshold, max_response, os_cfar, CfarParams, DetectOptions, Detection, DetectionResult, Detector,
    Interpolation, OsCfarParams,
};
pub use ramp_mean::RampMeanProcessor;
pub use range::RangeProcessor;
pub use targets::{detect_targets, NoiseModel, ProfileGeometry, Target, TargetDetector, TargetParams};
pub use triangle::{Combine, TriangleEstimate, TriangleOptions, TriangleProcessor, TriangleProfiles};
