//! The one error type of radarmap-sim. Display texts are the one-line messages
//! users and tests match, so they are part of the interface.

use radarmap_core::ConfigError;

#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SimError {
    /// A scene field (dotted path such as `walls[3].material`) that does not follow the format.
    #[error("{}", field_message(.path, .message))]
    Field { path: String, message: String },
    /// A trajectory CSV line that is not a sample.
    #[error("line {line}: {message}")]
    CsvLine { line: usize, message: String },
    #[error("no samples (expected rows t,x,y,theta)")]
    CsvEmpty,
}

fn field_message(path: &str, message: &str) -> String {
    if path.is_empty() {
        message.to_string()
    } else {
        format!("{path}: {message}")
    }
}

impl SimError {
    pub fn field(path: impl Into<String>, message: impl Into<String>) -> SimError {
        SimError::Field { path: path.into(), message: message.into() }
    }

    /// "`value` is invalid (expected `expected`)" at `path`.
    pub fn invalid(path: impl Into<String>, value: impl std::fmt::Display, expected: &str) -> SimError {
        SimError::field(path, format!("{value} is invalid (expected {expected})"))
    }

    /// The same error for a field of the section `prefix`: checks of a section
    /// name fields relative to it.
    pub fn under(self, prefix: &str) -> SimError {
        match self {
            SimError::Field { path, message } => SimError::Field { path: format!("{prefix}.{path}"), message },
            other => other,
        }
    }
}

/// A sensor configuration is the scene's `sensor.config` section.
impl From<ConfigError> for SimError {
    fn from(e: ConfigError) -> SimError {
        SimError::invalid(format!("sensor.config.{}", e.field), e.value, &e.expected)
    }
}
