//! The one error type of radarmap-grid: a bad parameter, argument or array.
//! The messages read "<name>: <value> is invalid (expected <allowed>)", the
//! form the Python bindings and the CLI show to the user.

/// Why a mapper, a parameter or a batch was refused.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum Error {
    /// A named value (parameter, argument, array) out of range or of the wrong shape.
    #[error("{name}: {value} is invalid (expected {expected})")]
    Invalid { name: String, value: String, expected: String },
    /// A batch whose per-measurement arrays disagree in length with its poses.
    #[error(
        "bearing_rad/beamwidth_rad: lengths {bearing}/{beamwidth} are invalid (expected {poses} = len(sensor_xyz_m))"
    )]
    PoseLengths { bearing: usize, beamwidth: usize, poses: usize },
    /// A name none of the parameters has; `known`: the ones there are.
    #[error("parameter: '{name}' is unknown (expected one of {})", .known.join(", "))]
    UnknownParameter { name: String, known: Vec<&'static str> },
}

impl Error {
    /// `name: value is invalid (expected …)`, with `value` and `expected` as they display.
    pub(crate) fn invalid(name: &str, value: impl std::fmt::Display, expected: impl std::fmt::Display) -> Self {
        Error::Invalid { name: name.into(), value: value.to_string(), expected: expected.to_string() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_keep_their_form() {
        assert_eq!(
            Error::invalid("p_max", 2.0, "0.5 < value <= 1").to_string(),
            "p_max: 2 is invalid (expected 0.5 < value <= 1)"
        );
        let e = Error::UnknownParameter { name: "nope".into(), known: vec!["a", "b"] };
        assert_eq!(e.to_string(), "parameter: 'nope' is unknown (expected one of a, b)");
        let e = Error::PoseLengths { bearing: 2, beamwidth: 3, poses: 3 };
        assert_eq!(
            e.to_string(),
            "bearing_rad/beamwidth_rad: lengths 2/3 are invalid (expected 3 = len(sensor_xyz_m))"
        );
    }
}
