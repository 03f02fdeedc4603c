//! radarmap-grid: occupancy-grid mapping from radar range-response vectors.
//!
//! The thesis's algorithm (Burian 2014, chapter 5: sharpening, threshold
//! interpretation, normals, weighted Bayes update, confidence limiting) and a
//! standard log-odds baseline, on a world-anchored grid of tiles that grows as
//! the robot explores. See docs/mapper.md.

pub mod bench;
pub mod carving;
pub mod correlative;
pub mod error;
pub mod fastmath;
pub mod interpret;
pub mod mapper;
pub mod params;
pub mod sector;
pub mod tiles;

pub use carving::{CarvingMapper, CarvingParams, Echo, EvidenceMap, Look, ORIENTATION_BINS};
pub use error::Error;
pub use mapper::{Algorithm, BatchCounts, CellView, Mapper, Measurement, RangeAxes, SkipReason, Stats};
pub use params::{ArcMode, BayesParams, InterpretParams, NoTarget, ParamValue, SensorModel, ThesisParams};
pub use tiles::DenseMap;
