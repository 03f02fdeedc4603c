//! The simulator front end (radarmap-sim): completed once the simulator lands.

use super::{AcquireMeta, AcquireRequest, FrontEnd, FrontEndError};
use radarmap_core::SensorConfig;
use std::path::Path;

pub struct SimFrontEnd;

impl SimFrontEnd {
    pub fn from_file(_path: &Path, _seed: Option<u64>) -> Result<Self, String> {
        Err("the radarmap-sim simulator is not available in this build yet".into())
    }
}

impl FrontEnd for SimFrontEnd {
    fn name(&self) -> String {
        "sim".into()
    }
    fn configure(&mut self, _config: &SensorConfig) -> Result<(), FrontEndError> {
        Ok(())
    }
    fn acquire(
        &mut self,
        _req: &AcquireRequest,
        _buf: &mut Vec<i16>,
    ) -> Result<AcquireMeta, FrontEndError> {
        Err(FrontEndError("sim unavailable".into()))
    }
    fn nominal_rate_hz(&self, _config: &SensorConfig) -> Option<f64> {
        None
    }
}
