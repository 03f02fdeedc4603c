#![allow(dead_code)]
use radarmap_core::SensorConfig;
use radarmap_server::engine::{Engine, EngineOptions};
use radarmap_server::frontend::tone::ToneFrontEnd;
use radarmap_server::frontend::{AcquireMeta, AcquireRequest, FrontEnd, FrontEndError};
use radarmap_server::hub::{ClientInfo, Kind, Subscription};
use radarmap_server::pan::SimulatedSweeper;
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// Events a front end saw, in order.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    Configure { samples: u32 },
    AcquireStart { seq: u64 },
    AcquireEnd { seq: u64 },
}

/// Wraps the tone front end and logs every call, to check that configuration
/// happens only between measurements.
pub struct Recording {
    pub inner: ToneFrontEnd,
    pub log: Arc<Mutex<Vec<Event>>>,
}

impl FrontEnd for Recording {
    fn name(&self) -> String {
        "recording-tone".into()
    }
    fn configure(&mut self, c: &SensorConfig) -> Result<(), FrontEndError> {
        self.log.lock().unwrap().push(Event::Configure { samples: c.samples });
        self.inner.configure(c)
    }
    fn acquire(&mut self, r: &AcquireRequest, buf: &mut Vec<i16>) -> Result<AcquireMeta, FrontEndError> {
        self.log.lock().unwrap().push(Event::AcquireStart { seq: r.seq });
        let m = self.inner.acquire(r, buf);
        self.log.lock().unwrap().push(Event::AcquireEnd { seq: r.seq });
        m
    }
    fn nominal_rate_hz(&self, c: &SensorConfig) -> Option<f64> {
        self.inner.nominal_rate_hz(c)
    }
}

pub fn fast_engine(frontend: Box<dyn FrontEnd>) -> Engine {
    Engine::start(
        frontend,
        Box::new(SimulatedSweeper::new(0.5, 2.0)),
        EngineOptions { as_fast_as_possible: true, ..Default::default() },
    )
}

pub fn subscribe(engine: &Engine, capacity: usize, kind: Kind) -> Subscription {
    engine
        .shared
        .hub
        .subscribe(ClientInfo { peer: "test".into(), rpc: "Stream", kind, capacity, connected: Instant::now() })
        .unwrap()
}
