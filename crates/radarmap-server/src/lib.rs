//! radarmap-server: the IGEP Radar Lambda sensor server (thesis 4.3).
//!
//! - [`engine`]: acquisition thread → processing thread (two buffers) → [`hub`]
//!   fan-out with bounded per-client queues.
//! - [`frontend`]: the `sim`, `spidev` and `tone` front ends behind [`frontend::FrontEnd`].
//! - [`pan`]: pan sources (simulated sweeper, serial stepper controller).
//! - [`service`], [`server`]: the gRPC API `radarmap.v1.RadarSensor` with
//!   reflection, bearer-token auth, TLS and message-size limits.

pub mod cli;
pub mod convert;
pub mod engine;
pub mod error;
pub mod frame;
pub mod frontend;
pub mod health;
pub mod hub;
pub mod pan;
pub mod server;
pub mod service;

pub mod proto {
    #![allow(clippy::all)]
    tonic::include_proto!("radarmap.v1");
    pub const FILE_DESCRIPTOR_SET: &[u8] = tonic::include_file_descriptor_set!("radarmap_descriptor");
}
