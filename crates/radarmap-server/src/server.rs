//! Serving the API: bind, authentication, TLS, message-size limits, reflection.

use crate::engine::Shared;
use crate::error::Error;
use crate::proto;
use crate::proto::radar_sensor_server::RadarSensorServer;
use crate::service::RadarService;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;
use tokio::net::TcpListener;
use tonic::service::interceptor::InterceptedService;
use tonic::transport::{Identity, Server, ServerTlsConfig};
use tonic::{Request, Status};

/// Largest request message accepted (requests are small; anything larger is
/// rejected by tonic with OUT_OF_RANGE, naming the limit, before it reaches a handler).
pub const MAX_REQUEST_BYTES: usize = 64 * 1024;
/// Largest response message (a Measure of many big frames is refused up front).
pub const MAX_RESPONSE_BYTES: usize = 32 * 1024 * 1024;

#[derive(Clone, Debug)]
pub struct ServeOptions {
    pub token: Option<String>,
    pub tls: Option<(PathBuf, PathBuf)>,
    pub default_queue: usize,
}

impl Default for ServeOptions {
    fn default() -> Self {
        ServeOptions { token: None, tls: None, default_queue: 64 }
    }
}

/// Refuses a non-loopback bind without a bearer token.
pub fn check_bind(addr: &SocketAddr, token: Option<&str>) -> Result<(), Error> {
    if !addr.ip().is_loopback() && token.map(|t| t.is_empty()).unwrap_or(true) {
        return Err(Error::BindNeedsToken { addr: *addr });
    }
    Ok(())
}

fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

/// Interceptor requiring "authorization: Bearer <token>" when a token is set.
#[derive(Clone)]
pub struct Auth {
    expected: Option<Arc<String>>,
}

impl tonic::service::Interceptor for Auth {
    fn call(&mut self, req: Request<()>) -> Result<Request<()>, Status> {
        let Some(expected) = &self.expected else {
            return Ok(req);
        };
        let got = req.metadata().get("authorization").and_then(|v| v.to_str().ok()).unwrap_or("");
        let token = got.strip_prefix("Bearer ").unwrap_or("");
        if constant_time_eq(token.as_bytes(), expected.as_bytes()) {
            Ok(req)
        } else {
            Err(Status::unauthenticated("authorization: missing or wrong bearer token"))
        }
    }
}

/// Serves on `listener` until `shutdown` resolves.
pub async fn serve(
    shared: Arc<Shared>,
    listener: TcpListener,
    opts: ServeOptions,
    shutdown: impl std::future::Future<Output = ()> + Send + 'static,
) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let addr = listener.local_addr()?;
    check_bind(&addr, opts.token.as_deref())?;
    let auth = Auth { expected: opts.token.clone().map(Arc::new) };
    let svc = RadarService { shared, default_queue: opts.default_queue, max_response_bytes: MAX_RESPONSE_BYTES };
    let api = RadarSensorServer::new(svc)
        .max_decoding_message_size(MAX_REQUEST_BYTES)
        .max_encoding_message_size(MAX_RESPONSE_BYTES);
    let reflection_v1 = tonic_reflection::server::Builder::configure()
        .register_encoded_file_descriptor_set(proto::FILE_DESCRIPTOR_SET)
        .build_v1()?;
    let reflection_v1alpha = tonic_reflection::server::Builder::configure()
        .register_encoded_file_descriptor_set(proto::FILE_DESCRIPTOR_SET)
        .build_v1alpha()?;
    let mut builder = Server::builder()
        .tcp_nodelay(true)
        .http2_keepalive_interval(Some(Duration::from_secs(10)))
        .http2_keepalive_timeout(Some(Duration::from_secs(20)))
        .max_concurrent_streams(Some(256))
        .concurrency_limit_per_connection(256);
    if let Some((cert, key)) = &opts.tls {
        let read = |what, path: &PathBuf| {
            std::fs::read(path).map_err(|source| Error::ReadTls { what, path: path.clone(), source })
        };
        let (cert, key) = (read("tls-cert", cert)?, read("tls-key", key)?);
        builder = builder.tls_config(ServerTlsConfig::new().identity(Identity::from_pem(cert, key)))?;
    }
    // The builder's tcp_nodelay applies only to listeners tonic binds itself; on ours, Nagle's algorithm held
    // each small frame until the client's delayed ACK (≈ 40 ms on Linux): p99 latency 40 ms, measured.
    let incoming = tokio_stream::StreamExt::map(tokio_stream::wrappers::TcpListenerStream::new(listener), |conn| {
        conn.and_then(|stream| stream.set_nodelay(true).map(|()| stream))
    });
    builder
        .add_service(InterceptedService::new(api, auth.clone()))
        .add_service(InterceptedService::new(reflection_v1, auth.clone()))
        .add_service(InterceptedService::new(reflection_v1alpha, auth))
        .serve_with_incoming_shutdown(incoming, shutdown)
        .await?;
    Ok(())
}
