//! The pipeline's health: ok, or the stage whose last attempt failed and why.
//! Rendered (`Display`) to the strings the status reply has always carried:
//! `ok`, `configure failed: …`, `pan source failed: …`, `acquisition failed: …`.

use std::fmt;

/// A stage of the acquisition loop that can fail.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// Applying a new configuration to the front end.
    Configure,
    /// Reading the pan angle for a measurement.
    PanSource,
    /// Acquiring a measurement from the front end.
    Acquisition,
}

impl fmt::Display for Stage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Stage::Configure => "configure",
            Stage::PanSource => "pan source",
            Stage::Acquisition => "acquisition",
        })
    }
}

/// Ok until a stage fails; ok again after the next acquisition with a pan angle.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum Health {
    #[default]
    Ok,
    /// `error`: the failure's message, as the front end or pan source gave it.
    Failed { stage: Stage, error: String },
}

impl Health {
    pub fn is_ok(&self) -> bool {
        matches!(self, Health::Ok)
    }
}

impl fmt::Display for Health {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Health::Ok => f.write_str("ok"),
            Health::Failed { stage, error } => write!(f, "{stage} failed: {error}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_the_status_strings() {
        let failed = |stage| Health::Failed { stage, error: "boom".into() };
        assert_eq!(Health::Ok.to_string(), "ok");
        assert_eq!(failed(Stage::Configure).to_string(), "configure failed: boom");
        assert_eq!(failed(Stage::PanSource).to_string(), "pan source failed: boom");
        assert_eq!(failed(Stage::Acquisition).to_string(), "acquisition failed: boom");
        assert!(Health::Ok.is_ok() && !failed(Stage::Acquisition).is_ok());
    }
}
