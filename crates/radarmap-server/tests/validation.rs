//! Every out-of-range parameter is rejected with INVALID_ARGUMENT naming the
//! field and the allowed range, and leaves the state unchanged; property-based
//! fuzzing of SetConfig requests.

mod common;
use common::*;
use proptest::prelude::*;
use radarmap_core::SensorConfig;
use radarmap_server::frontend::tone::ToneFrontEnd;
use radarmap_server::proto;
use radarmap_server::proto::radar_sensor_server::RadarSensor;
use radarmap_server::service::RadarService;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;
use tonic::{Code, Request};

fn service() -> (radarmap_server::engine::Engine, RadarService) {
    let engine = fast_engine(Box::new(ToneFrontEnd::default()));
    let svc = RadarService { shared: engine.shared.clone(), default_queue: 16, max_response_bytes: 32 << 20 };
    (engine, svc)
}

fn rt() -> &'static tokio::runtime::Runtime {
    static RT: OnceLock<tokio::runtime::Runtime> = OnceLock::new();
    RT.get_or_init(|| tokio::runtime::Builder::new_multi_thread().worker_threads(1).enable_all().build().unwrap())
}

fn set(svc: &RadarService, req: proto::SetConfigRequest) -> Result<proto::SensorConfig, tonic::Status> {
    rt().block_on(svc.set_config(Request::new(req))).map(|r| r.into_inner())
}

fn rejected(svc: &RadarService, req: proto::SetConfigRequest, field: &str, needle: &str) {
    let before = svc.shared.current();
    let e = set(svc, req).expect_err(&format!("{req:?} should be rejected"));
    assert_eq!(e.code(), Code::InvalidArgument, "{e:?}");
    assert!(e.message().starts_with(&format!("{field}: ")), "message {:?} should name {field}", e.message());
    assert!(e.message().contains("expected"), "{}", e.message());
    assert!(e.message().contains(needle), "message {:?} should contain {needle:?}", e.message());
    let after = svc.shared.current();
    assert_eq!(after.revision, before.revision, "state unchanged");
    assert_eq!(after.config, before.config, "state unchanged");
}

#[test]
fn every_out_of_range_parameter_is_named_with_its_allowed_range() {
    let (_e, svc) = service();
    let r = proto::SetConfigRequest::default;
    rejected(&svc, proto::SetConfigRequest { fstart: Some(0), ..r() }, "fstart", "1..=65535");
    rejected(&svc, proto::SetConfigRequest { fstart: Some(1900), ..r() }, "fstart", "24.00–24.25 GHz");
    rejected(&svc, proto::SetConfigRequest { fstart: Some(70000), ..r() }, "fstart", "1..=65535");
    rejected(&svc, proto::SetConfigRequest { slope: Some(0), ..r() }, "slope", "1..=65535");
    rejected(&svc, proto::SetConfigRequest { slope: Some(65536), ..r() }, "slope", "1..=65535");
    rejected(&svc, proto::SetConfigRequest { nincr: Some(0), ..r() }, "nincr", "1..=65535");
    rejected(&svc, proto::SetConfigRequest { nincr: Some(u32::MAX), ..r() }, "nincr", "1..=65535");
    rejected(&svc, proto::SetConfigRequest { bw_mhz: Some(0.0), ..r() }, "bw_mhz", "positive");
    rejected(&svc, proto::SetConfigRequest { bw_mhz: Some(-1.0), ..r() }, "bw_mhz", "positive");
    rejected(&svc, proto::SetConfigRequest { bw_mhz: Some(f64::NAN), ..r() }, "bw_mhz", "positive");
    rejected(&svc, proto::SetConfigRequest { bw_mhz: Some(f64::INFINITY), ..r() }, "bw_mhz", "positive");
    rejected(&svc, proto::SetConfigRequest { bw_mhz: Some(251.0), ..r() }, "bw_mhz", "24.25 GHz");
    rejected(&svc, proto::SetConfigRequest { divisor: Some(0), ..r() }, "divisor", "1..=512");
    rejected(&svc, proto::SetConfigRequest { divisor: Some(513), ..r() }, "divisor", "1..=512");
    rejected(&svc, proto::SetConfigRequest { samples: Some(0), ..r() }, "samples", "1..=16384");
    rejected(&svc, proto::SetConfigRequest { samples: Some(2049), ..r() }, "samples", "16384");
    rejected(&svc, proto::SetConfigRequest { samples: Some(16385), divisor: Some(1), ..r() }, "samples", "16384");
    rejected(&svc, proto::SetConfigRequest { padding: Some(0), ..r() }, "padding", "1..=64");
    rejected(&svc, proto::SetConfigRequest { padding: Some(65), ..r() }, "padding", "1..=64");
    rejected(&svc, proto::SetConfigRequest { pattern: Some(0), ..r() }, "pattern", "PATTERN_SAW");
    rejected(&svc, proto::SetConfigRequest { pattern: Some(7), ..r() }, "pattern", "PATTERN_TRIANGLE");
    rejected(&svc, proto::SetConfigRequest { window: Some(9), ..r() }, "window", "WINDOW_HANN");
    // A valid change bumps the revision and reports derived values.
    let ok = set(&svc, proto::SetConfigRequest { samples: Some(384), ..r() }).unwrap();
    assert_eq!(ok.revision, 2);
    assert_eq!(ok.samples, 384);
    assert!((ok.range_bin_m - 0.2).abs() < 0.01 * 288.0 / 384.0 * 10.0);
    // Optimistic concurrency.
    let e = set(&svc, proto::SetConfigRequest { samples: Some(288), expected_revision: Some(1), ..r() }).unwrap_err();
    assert_eq!(e.code(), Code::FailedPrecondition);
    assert!(e.message().starts_with("expected_revision: 1"));
    assert_eq!(svc.shared.current().revision, 2);
}

#[test]
fn other_requests_validate_their_fields() {
    let (_e, svc) = service();
    let e = rt()
        .block_on(svc.measure(Request::new(proto::MeasureRequest { count: 5000, ..Default::default() })))
        .unwrap_err();
    assert_eq!(e.code(), Code::InvalidArgument);
    assert!(e.message().starts_with("count: 5000 is invalid (expected an integer in 1..=1000"), "{}", e.message());
    let e = rt()
        .block_on(svc.measure(Request::new(proto::MeasureRequest { count: 1, kind: 9, timeout_s: 0.0 })))
        .unwrap_err();
    assert!(e.message().starts_with("kind: 9"), "{}", e.message());
    let e = rt()
        .block_on(svc.measure(Request::new(proto::MeasureRequest { count: 1, kind: 1, timeout_s: -1.0 })))
        .unwrap_err();
    assert!(e.message().starts_with("timeout_s: -1"), "{}", e.message());
    let e = rt()
        .block_on(svc.stream(Request::new(proto::StreamRequest { kind: 1, queue_capacity: 1_000_000 })))
        .err()
        .unwrap();
    assert!(e.message().starts_with("queue_capacity: 1000000"), "{}", e.message());
    let before = svc.shared.pan.lock().unwrap().sweep();
    for (a, p, field) in
        [(4.0, 6.0, "amplitude_rad"), (-0.1, 6.0, "amplitude_rad"), (1.0, 0.1, "period_s"), (1.0, f64::NAN, "period_s")]
    {
        let e = rt()
            .block_on(svc.set_sweep(Request::new(proto::SetSweepRequest { amplitude_rad: Some(a), period_s: Some(p) })))
            .unwrap_err();
        assert_eq!(e.code(), Code::InvalidArgument);
        assert!(e.message().starts_with(field), "{}", e.message());
        assert_eq!(svc.shared.pan.lock().unwrap().sweep(), before);
    }
    let ok = rt()
        .block_on(svc.set_sweep(Request::new(proto::SetSweepRequest { amplitude_rad: Some(1.2), period_s: Some(6.0) })))
        .unwrap()
        .into_inner();
    assert_eq!((ok.amplitude_rad, ok.period_s), (1.2, 6.0));
    // Measure returns consecutive frames of the current revision.
    let m = rt()
        .block_on(svc.measure(Request::new(proto::MeasureRequest { count: 5, kind: 3, timeout_s: 0.0 })))
        .unwrap()
        .into_inner();
    assert_eq!(m.frames.len(), 5);
    for w in m.frames.windows(2) {
        assert_eq!(w[1].header.as_ref().unwrap().seq, w[0].header.as_ref().unwrap().seq + 1);
    }
    assert!(m.frames.iter().all(|f| f.raw.is_some() && f.profile.is_some()));
}

static FUZZ_INPUTS: AtomicU64 = AtomicU64::new(0);
const FUZZ_CASES: u32 = 100_000;
static FUZZ_ACCEPTED: AtomicU64 = AtomicU64::new(0);

fn opt<T: std::fmt::Debug + Clone + 'static>(
    s: impl Strategy<Value = T> + 'static,
) -> impl Strategy<Value = Option<T>> {
    prop_oneof![1 => Just(None), 2 => s.prop_map(Some)]
}

/// Mostly plausible values, sometimes edges and garbage.
fn u32_field(typical: std::ops::RangeInclusive<u32>, lo: u32, hi: u32) -> BoxedStrategy<u32> {
    prop_oneof![
        12 => typical,
        2 => lo..=hi,
        1 => Just(lo),
        1 => Just(hi),
        1 => Just(0u32),
        1 => Just(hi.saturating_add(1)),
        1 => any::<u32>(),
    ]
    .boxed()
}

fn f64_field() -> BoxedStrategy<f64> {
    prop_oneof![
        12 => 1.0f64..200.0,
        2 => 240.0f64..260.0,
        1 => any::<f64>(),
        1 => Just(f64::NAN),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => Just(-5.0),
    ]
    .boxed()
}

fn request() -> impl Strategy<Value = proto::SetConfigRequest> {
    (
        opt(prop_oneof![8 => 1i32..=2, 1 => -2i32..5]),
        opt(prop_oneof![8 => 1920u32..=1925, 2 => 1900u32..1935, 1 => u32_field(1..=65535, 1, 65535)]),
        opt(u32_field(16..=512, 1, 65535)),
        opt(u32_field(64..=1024, 1, 65535)),
        opt(f64_field()),
        opt(u32_field(1..=16, 1, 512)),
        opt(u32_field(16..=1024, 1, 16384)),
        opt(u32_field(1..=4, 1, 64)),
        opt(prop_oneof![8 => 0i32..=2, 1 => -1i32..4]),
    )
        .prop_map(|(pattern, fstart, slope, nincr, bw_mhz, divisor, samples, padding, window)| {
            proto::SetConfigRequest {
                pattern,
                fstart,
                slope,
                nincr,
                bw_mhz,
                divisor,
                samples,
                padding,
                window,
                expected_revision: None,
            }
        })
}

/// The reference model: what the merged configuration should be, or which field must be named.
fn model(base: &SensorConfig, r: &proto::SetConfigRequest) -> Result<SensorConfig, String> {
    let mut c = base.clone();
    if let Some(p) = r.pattern {
        c.pattern = match p {
            1 => radarmap_core::Pattern::Saw,
            2 => radarmap_core::Pattern::Triangle,
            _ => return Err("pattern".into()),
        }
    }
    if let Some(w) = r.window {
        c.window = match w {
            0 | 1 => radarmap_core::Window::None,
            2 => radarmap_core::Window::Hann,
            _ => return Err("window".into()),
        }
    }
    c.fstart = r.fstart.unwrap_or(c.fstart);
    c.slope = r.slope.unwrap_or(c.slope);
    c.nincr = r.nincr.unwrap_or(c.nincr);
    c.bw_mhz = r.bw_mhz.unwrap_or(c.bw_mhz);
    c.divisor = r.divisor.unwrap_or(c.divisor);
    c.samples = r.samples.unwrap_or(c.samples);
    c.padding = r.padding.unwrap_or(c.padding);
    c.validate().map_err(|e| e.field)?;
    Ok(c)
}

#[test]
fn fuzz_set_config() {
    let (_e, svc) = service();
    let config = ProptestConfig {
        cases: FUZZ_CASES,
        max_shrink_iters: 200,
        failure_persistence: None,
        ..ProptestConfig::default()
    };
    let mut runner = proptest::test_runner::TestRunner::new(config);
    let result = runner.run(&request(), |req| {
        FUZZ_INPUTS.fetch_add(1, Ordering::Relaxed);
        let before = svc.shared.current();
        let expect = model(&before.config, &req);
        let got = set(&svc, req);
        let after = svc.shared.current();
        match (expect, got) {
            (Ok(c), Ok(wire)) => {
                FUZZ_ACCEPTED.fetch_add(1, Ordering::Relaxed);
                prop_assert_eq!(after.revision, before.revision + 1);
                prop_assert_eq!(wire.revision, after.revision);
                prop_assert_eq!(&after.config, &c);
                prop_assert!(after.config.validate().is_ok());
            }
            (Err(field), Err(status)) => {
                prop_assert_eq!(status.code(), Code::InvalidArgument);
                let prefix = format!("{}: ", field);
                prop_assert!(status.message().starts_with(&prefix), "{} vs {}", status.message(), field);
                prop_assert!(status.message().contains("expected"));
                prop_assert_eq!(after.revision, before.revision);
                prop_assert_eq!(&after.config, &before.config);
            }
            (e, g) => prop_assert!(false, "model {:?} vs server {:?}", e, g.map(|w| w.revision)),
        }
        if FUZZ_INPUTS.load(Ordering::Relaxed).is_multiple_of(50) {
            svc.shared.set_config(SensorConfig::default(), None).unwrap();
        }
        Ok(())
    });
    let n = FUZZ_INPUTS.load(Ordering::Relaxed);
    let ok = FUZZ_ACCEPTED.load(Ordering::Relaxed);
    eprintln!("fuzz_set_config: {n} SetConfig inputs run, {ok} accepted, {} rejected", n - ok);
    result.unwrap();
    assert!(n >= FUZZ_CASES as u64);
    assert!(ok > n / 10 && ok < n * 9 / 10, "the generator should mix valid and invalid requests");
}
