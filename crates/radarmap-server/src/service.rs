//! The gRPC service `radarmap.v1.RadarSensor`.

use crate::convert::{config_to_wire, invalid, merge_request};
use crate::engine::{SetConfigError, Shared};
use crate::frame::Frame;
use crate::hub::{ClientInfo, Delivery, Kind, Subscription};
use crate::proto;
use crate::proto::radar_sensor_server::RadarSensor;
use std::pin::Pin;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::task::{Context, Poll};
use std::time::{Duration, Instant};
use tonic::{Request, Response, Status};

/// Largest `count` of one Measure call.
pub const MAX_MEASURE_COUNT: u32 = 1000;
/// Largest per-client queue a client may ask for.
pub const MAX_QUEUE_CAPACITY: u32 = 4096;
/// Largest Measure timeout.
pub const MAX_MEASURE_TIMEOUT_S: f64 = 600.0;

#[derive(Clone)]
pub struct RadarService {
    pub shared: Arc<Shared>,
    pub default_queue: usize,
    pub max_response_bytes: usize,
}

fn kind_from(k: i32) -> Result<Kind, Status> {
    match proto::FrameKind::try_from(k) {
        Ok(proto::FrameKind::Unspecified) | Ok(proto::FrameKind::Profile) => Ok(Kind::Profile),
        Ok(proto::FrameKind::Raw) => Ok(Kind::Raw),
        Ok(proto::FrameKind::Both) => Ok(Kind::Both),
        Err(_) => Err(invalid("kind", k, "FRAME_KIND_PROFILE (1), FRAME_KIND_RAW (2) or FRAME_KIND_BOTH (3)").into()),
    }
}

fn kind_to(k: Kind) -> i32 {
    match k {
        Kind::Profile => proto::FrameKind::Profile as i32,
        Kind::Raw => proto::FrameKind::Raw as i32,
        Kind::Both => proto::FrameKind::Both as i32,
    }
}

fn peer<T>(req: &Request<T>) -> String {
    req.remote_addr().map(|a| a.to_string()).unwrap_or_else(|| "unknown".into())
}

/// A client's frame stream; dropping it (client gone) unsubscribes.
pub struct ClientStream {
    sub: Subscription,
    kind: Kind,
    ended: bool,
}

impl tokio_stream::Stream for ClientStream {
    type Item = Result<proto::StreamFrame, Status>;

    fn poll_next(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Option<Self::Item>> {
        match self.sub.rx.poll_recv(cx) {
            Poll::Ready(Some(Delivery { frame, dropped_before })) => {
                self.sub.counters.sent.fetch_add(1, Ordering::Relaxed);
                Poll::Ready(Some(Ok(frame.to_wire(self.kind, dropped_before, self.sub.id))))
            }
            // The hub closed the subscription: the server is shutting down.
            // UNAVAILABLE tells reconnecting clients to come back.
            Poll::Ready(None) if !self.ended => {
                self.ended = true;
                Poll::Ready(Some(Err(Status::unavailable("server shutting down"))))
            }
            Poll::Ready(None) => Poll::Ready(None),
            Poll::Pending => Poll::Pending,
        }
    }
}

impl RadarService {
    pub fn status(&self) -> proto::ServerStatus {
        let s = &self.shared;
        let (clients_total, sent_total, dropped_total) = s.hub.totals();
        let health = s.health.lock().unwrap().clone();
        let (amplitude_rad, period_s) = s.pan.lock().unwrap().sweep();
        let clients = s
            .hub
            .snapshot()
            .into_iter()
            .map(|c| proto::ClientStatus {
                id: c.id,
                peer: c.info.peer.clone(),
                kind: kind_to(c.info.kind),
                sent: c.sent,
                dropped: c.dropped,
                queued: c.queued as u32,
                queue_capacity: c.info.capacity as u32,
                connected_s: c.info.connected.elapsed().as_secs_f64(),
                rpc: c.info.rpc.to_string(),
            })
            .collect();
        proto::ServerStatus {
            acquired: s.acquired.load(Ordering::Relaxed),
            processed: s.processed.load(Ordering::Relaxed),
            published: s.published.load(Ordering::Relaxed),
            healthy: health.is_ok(),
            health: health.to_string(),
            config_revision: s.current().revision,
            clients,
            frontend: s.frontend_name.clone(),
            pan_source: s.pan_name.clone(),
            running: s.running.load(Ordering::SeqCst),
            as_fast_as_possible: s.options.as_fast_as_possible,
            rate_hz: s.pacing_rate_hz.lock().unwrap().unwrap_or(0.0),
            clients_total,
            dropped_total,
            sent_total,
            frontend_errors: s.frontend_errors.load(Ordering::Relaxed),
            sensor_time_s: s.last_t_s(),
            version: env!("CARGO_PKG_VERSION").to_string(),
            sweep: Some(self.sweep_state(amplitude_rad, period_s)),
            last_seq: s.last_seq.load(Ordering::Relaxed),
        }
    }

    fn sweep_state(&self, amplitude_rad: f64, period_s: f64) -> proto::SweepState {
        let pan = f64::from_bits(self.shared.last_pan_bits.load(Ordering::Relaxed));
        proto::SweepState { amplitude_rad, period_s, pan_rad: pan, source: self.shared.pan_name.clone() }
    }

    fn subscribe(&self, peer: String, rpc: &'static str, kind: Kind, capacity: usize) -> Result<Subscription, Status> {
        self.shared
            .hub
            .subscribe(ClientInfo { peer, rpc, kind, capacity, connected: Instant::now() })
            .map_err(|e| Status::resource_exhausted(format!("clients: {} connected is the limit", e.0)))
    }
}

#[tonic::async_trait]
impl RadarSensor for RadarService {
    async fn get_config(
        &self,
        _req: Request<proto::GetConfigRequest>,
    ) -> Result<Response<proto::SensorConfig>, Status> {
        Ok(Response::new(config_to_wire(&self.shared.current())))
    }

    async fn set_config(&self, req: Request<proto::SetConfigRequest>) -> Result<Response<proto::SensorConfig>, Status> {
        let req = req.into_inner();
        let base = self.shared.current();
        let merged = merge_request(&base.config, &req)?;
        // The merge above ran on a snapshot; installing re-checks the revision
        // so concurrent partial updates never overwrite each other silently.
        let expected = req.expected_revision.or(Some(base.revision));
        match self.shared.set_config(merged, expected) {
            Ok(v) => Ok(Response::new(config_to_wire(&v))),
            Err(SetConfigError::Invalid(e)) => Err(Status::invalid_argument(e.to_string())),
            Err(SetConfigError::Stale { expected, current }) => {
                if req.expected_revision.is_some() {
                    Err(Status::failed_precondition(format!(
                        "expected_revision: {expected} is stale (current revision {current})"
                    )))
                } else {
                    Err(Status::aborted(format!("configuration changed concurrently (revision {current}); retry")))
                }
            }
        }
    }

    async fn measure(&self, req: Request<proto::MeasureRequest>) -> Result<Response<proto::MeasureResponse>, Status> {
        let peer = peer(&req);
        let req = req.into_inner();
        let kind = kind_from(req.kind)?;
        let count = if req.count == 0 { 1 } else { req.count };
        if count > MAX_MEASURE_COUNT {
            return Err(invalid("count", count, format!("an integer in 1..={MAX_MEASURE_COUNT}")).into());
        }
        let cur = self.shared.current();
        let per_frame = Frame::wire_size_estimate(cur.config.samples as usize, cur.config.n_bins(), kind);
        let max_count = (self.max_response_bytes / per_frame).max(1) as u32;
        if count > max_count {
            return Err(invalid(
                "count",
                count,
                format!("an integer in 1..={max_count} for the current frame size ({per_frame} bytes, response limit {} bytes)", self.max_response_bytes),
            ).into());
        }
        if !(req.timeout_s.is_finite() && (0.0..=MAX_MEASURE_TIMEOUT_S).contains(&req.timeout_s)) {
            return Err(invalid(
                "timeout_s",
                req.timeout_s,
                format!("seconds in 0..={MAX_MEASURE_TIMEOUT_S} (0: default)"),
            )
            .into());
        }
        if !self.shared.running.load(Ordering::SeqCst) {
            return Err(Status::failed_precondition("acquisition is held; call SetAcquisition(running=true) first"));
        }
        let rate =
            cur.config.max_measurement_rate_hz().min(self.shared.pacing_rate_hz.lock().unwrap().unwrap_or(f64::MAX));
        let timeout = if req.timeout_s > 0.0 { req.timeout_s } else { 5.0 + 2.0 * count as f64 / rate.max(1.0) };
        // Room for frames of the previous revision still in the pipeline.
        let mut sub = self.subscribe(peer, "Measure", kind, count as usize + 8)?;
        let deadline = tokio::time::Instant::now() + Duration::from_secs_f64(timeout);
        let mut frames = Vec::with_capacity(count as usize);
        while frames.len() < count as usize {
            match tokio::time::timeout_at(deadline, sub.rx.recv()).await {
                Ok(Some(d)) => {
                    if d.frame.config_revision < cur.revision {
                        continue;
                    }
                    sub.counters.sent.fetch_add(1, Ordering::Relaxed);
                    frames.push(d.frame.to_wire(kind, d.dropped_before, sub.id));
                }
                Ok(None) => return Err(Status::unavailable("server shutting down")),
                Err(_) => {
                    return Err(Status::deadline_exceeded(format!(
                        "measure: {} of {count} frames within {timeout:.1} s (health: {})",
                        frames.len(),
                        self.shared.health.lock().unwrap()
                    )))
                }
            }
        }
        Ok(Response::new(proto::MeasureResponse { frames }))
    }

    type StreamStream = ClientStream;

    async fn stream(&self, req: Request<proto::StreamRequest>) -> Result<Response<Self::StreamStream>, Status> {
        let peer = peer(&req);
        let req = req.into_inner();
        let kind = kind_from(req.kind)?;
        if req.queue_capacity > MAX_QUEUE_CAPACITY {
            return Err(invalid(
                "queue_capacity",
                req.queue_capacity,
                format!("an integer in 0..={MAX_QUEUE_CAPACITY} (0: server default {})", self.default_queue),
            )
            .into());
        }
        let capacity = if req.queue_capacity == 0 { self.default_queue } else { req.queue_capacity as usize };
        let sub = self.subscribe(peer, "Stream", kind, capacity)?;
        Ok(Response::new(ClientStream { sub, kind, ended: false }))
    }

    async fn get_status(
        &self,
        _req: Request<proto::GetStatusRequest>,
    ) -> Result<Response<proto::ServerStatus>, Status> {
        Ok(Response::new(self.status()))
    }

    async fn set_sweep(&self, req: Request<proto::SetSweepRequest>) -> Result<Response<proto::SweepState>, Status> {
        let req = req.into_inner();
        let (a0, p0) = self.shared.pan.lock().unwrap().sweep();
        let a = req.amplitude_rad.unwrap_or(a0);
        let mut p = req.period_s.unwrap_or(p0);
        if a > 0.0 && p == 0.0 && req.period_s.is_none() {
            p = 6.0; // starting a sweep from stationary without a period
        }
        self.shared.set_sweep(a, p).map_err(|e| match e {
            crate::pan::PanError::Invalid { .. } => Status::invalid_argument(e.to_string()),
            crate::pan::PanError::Device(_) => Status::unavailable(e.to_string()),
        })?;
        Ok(Response::new(self.sweep_state(a, p)))
    }

    async fn get_sweep(&self, _req: Request<proto::GetSweepRequest>) -> Result<Response<proto::SweepState>, Status> {
        let (a, p) = self.shared.pan.lock().unwrap().sweep();
        Ok(Response::new(self.sweep_state(a, p)))
    }

    async fn set_acquisition(
        &self,
        req: Request<proto::SetAcquisitionRequest>,
    ) -> Result<Response<proto::ServerStatus>, Status> {
        self.shared.set_running(req.into_inner().running);
        Ok(Response::new(self.status()))
    }
}
