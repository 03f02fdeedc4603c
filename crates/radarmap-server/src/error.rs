//! The one error type of radarmap-server's own checks (request fields, the
//! configuration, the bind address, TLS files). The messages are those the
//! gRPC status and the CLI have always shown.

use radarmap_core::ConfigError;
use std::net::SocketAddr;
use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A request field out of its range: "<field>: <value> is invalid (expected <allowed>)".
    #[error("{field}: {value} is invalid (expected {expected})")]
    Invalid { field: String, value: String, expected: String },
    /// The merged configuration failed validation.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A bind that others could reach, without a bearer token.
    #[error("bind: {addr} is not a loopback address; a bearer token is required (--token or RADARMAP_TOKEN)")]
    BindNeedsToken { addr: SocketAddr },
    /// A TLS certificate or key file that could not be read (`what`: tls-cert or tls-key).
    #[error("{what}: {}: {source}", .path.display())]
    ReadTls { what: &'static str, path: PathBuf, source: std::io::Error },
}

impl Error {
    pub fn invalid(field: &str, value: impl std::fmt::Display, expected: impl std::fmt::Display) -> Self {
        Error::Invalid { field: field.into(), value: value.to_string(), expected: expected.to_string() }
    }
}

/// The errors a request can cause are the caller's: INVALID_ARGUMENT, with the message.
impl From<Error> for tonic::Status {
    fn from(e: Error) -> Self {
        tonic::Status::invalid_argument(e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_keep_their_form() {
        assert_eq!(Error::invalid("count", 0, "an integer").to_string(), "count: 0 is invalid (expected an integer)");
        let e = Error::BindNeedsToken { addr: "0.0.0.0:1".parse().unwrap() };
        assert_eq!(
            e.to_string(),
            "bind: 0.0.0.0:1 is not a loopback address; a bearer token is required (--token or RADARMAP_TOKEN)"
        );
        let e = Error::ReadTls {
            what: "tls-cert",
            path: "/x".into(),
            source: std::io::Error::new(std::io::ErrorKind::NotFound, "gone"),
        };
        assert_eq!(e.to_string(), "tls-cert: /x: gone");
    }
}
