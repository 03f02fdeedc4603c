//! Range processing: exactly what the sensor server does with a sample block.

pub mod range;

pub use range::RangeProcessor;
