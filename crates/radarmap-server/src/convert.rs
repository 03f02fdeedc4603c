//! SensorConfig between radarmap-core and the wire, and request validation
//! messages ("<field>: <value> is invalid (expected <allowed>)").

use crate::engine::Versioned;
use crate::error::Error;
use crate::proto;
use radarmap_core::{Pattern, SensorConfig, Window};

pub fn invalid(field: &str, value: impl std::fmt::Display, expected: impl std::fmt::Display) -> Error {
    Error::invalid(field, value, expected)
}

pub fn config_to_wire(v: &Versioned) -> proto::SensorConfig {
    let c = &v.config;
    proto::SensorConfig {
        pattern: match c.pattern {
            Pattern::Saw => proto::Pattern::Saw as i32,
            Pattern::Triangle => proto::Pattern::Triangle as i32,
        },
        fstart: c.fstart,
        slope: c.slope,
        nincr: c.nincr,
        bw_mhz: c.bw_mhz,
        divisor: c.divisor,
        samples: c.samples,
        padding: c.padding,
        window: match c.window {
            Window::None => proto::Window::None as i32,
            Window::Hann => proto::Window::Hann as i32,
        },
        sample_rate_hz: c.sample_rate_hz(),
        range_bin_m: c.range_bin_m(),
        min_range_m: c.min_range_m(),
        max_range_m: c.max_range_m(),
        measurement_duration_s: c.measurement_duration_s(),
        max_measurement_rate_hz: c.max_measurement_rate_hz(),
        revision: v.revision,
    }
}

/// Applies the set fields of `req` to `base`; enum values are checked here,
/// everything else by [`SensorConfig::validate`].
pub fn merge_request(base: &SensorConfig, req: &proto::SetConfigRequest) -> Result<SensorConfig, Error> {
    let mut c = base.clone();
    if let Some(p) = req.pattern {
        c.pattern = match proto::Pattern::try_from(p) {
            Ok(proto::Pattern::Saw) => Pattern::Saw,
            Ok(proto::Pattern::Triangle) => Pattern::Triangle,
            _ => return Err(invalid("pattern", p, "PATTERN_SAW (1) or PATTERN_TRIANGLE (2)")),
        };
    }
    if let Some(w) = req.window {
        c.window = match proto::Window::try_from(w) {
            Ok(proto::Window::Unspecified) | Ok(proto::Window::None) => Window::None,
            Ok(proto::Window::Hann) => Window::Hann,
            _ => return Err(invalid("window", w, "WINDOW_NONE (1) or WINDOW_HANN (2)")),
        };
    }
    if let Some(v) = req.fstart {
        c.fstart = v;
    }
    if let Some(v) = req.slope {
        c.slope = v;
    }
    if let Some(v) = req.nincr {
        c.nincr = v;
    }
    if let Some(v) = req.bw_mhz {
        c.bw_mhz = v;
    }
    if let Some(v) = req.divisor {
        c.divisor = v;
    }
    if let Some(v) = req.samples {
        c.samples = v;
    }
    if let Some(v) = req.padding {
        c.padding = v;
    }
    c.validate()?;
    Ok(c)
}
