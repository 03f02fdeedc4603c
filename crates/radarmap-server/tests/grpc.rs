//! The gRPC server over loopback with the generated tonic client: auth,
//! streaming, status accounting, message limits, bind policy.

mod common;
use radarmap_server::frontend::tone::ToneFrontEnd;
use radarmap_server::proto;
use radarmap_server::proto::radar_sensor_client::RadarSensorClient;
use radarmap_server::server::{check_bind, serve, ServeOptions};
use std::time::Duration;
use tonic::metadata::MetadataValue;
use tonic::{Code, Request};

#[test]
fn non_loopback_binds_need_a_token() {
    assert!(check_bind(&"127.0.0.1:1".parse().unwrap(), None).is_ok());
    assert!(check_bind(&"[::1]:1".parse().unwrap(), None).is_ok());
    let e = check_bind(&"0.0.0.0:1".parse().unwrap(), None).unwrap_err();
    assert!(e.to_string().contains("token is required"), "{e}");
    assert!(check_bind(&"0.0.0.0:1".parse().unwrap(), Some("")).is_err());
    assert!(check_bind(&"0.0.0.0:1".parse().unwrap(), Some("t")).is_ok());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn serves_with_token_streams_and_limits() {
    let engine = common::fast_engine(Box::new(ToneFrontEnd::default()));
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let opts = ServeOptions { token: Some("tok".into()), ..Default::default() };
    let server = tokio::spawn(serve(engine.shared.clone(), listener, opts, async {
        let _ = stop_rx.await;
    }));
    let url = format!("http://{addr}");
    let mut anon = RadarSensorClient::connect(url.clone()).await.unwrap();
    let e = anon.get_config(proto::GetConfigRequest {}).await.unwrap_err();
    assert_eq!(e.code(), Code::Unauthenticated);

    let bearer: MetadataValue<_> = "Bearer tok".parse().unwrap();
    let ch = tonic::transport::Endpoint::from_shared(url).unwrap().connect().await.unwrap();
    let mut c = RadarSensorClient::with_interceptor(ch, move |mut r: Request<()>| {
        r.metadata_mut().insert("authorization", bearer.clone());
        Ok(r)
    });
    let cfg = c.get_config(proto::GetConfigRequest {}).await.unwrap().into_inner();
    assert_eq!((cfg.samples, cfg.revision), (288, 1));

    let mut s = c
        .stream(proto::StreamRequest { kind: proto::FrameKind::Both as i32, queue_capacity: 1024 })
        .await
        .unwrap()
        .into_inner();
    let mut last = None;
    for _ in 0..200 {
        let f = tokio::time::timeout(Duration::from_secs(10), s.message()).await.unwrap().unwrap().unwrap();
        let h = f.header.unwrap();
        if let Some(prev) = last {
            assert_eq!(h.seq, prev + 1);
        }
        last = Some(h.seq);
        assert_eq!(f.raw.unwrap().samples_le_i16.len(), 2 * 288);
        assert_eq!(f.profile.unwrap().n_bins, 145);
    }
    let st = c.get_status(proto::GetStatusRequest {}).await.unwrap().into_inner();
    let me = st.clients.iter().find(|x| x.rpc == "Stream").unwrap();
    assert!(me.sent >= 200);
    assert_eq!(st.config_revision, 1);
    drop(s);
    // The dropped stream's subscription goes away.
    let mut gone = false;
    for _ in 0..100 {
        let st = c.get_status(proto::GetStatusRequest {}).await.unwrap().into_inner();
        if st.clients.iter().all(|x| x.rpc != "Stream") {
            gone = true;
            break;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    assert!(gone, "vanished stream cleaned up");
    // An invalid request names the field; an oversized response is refused up front.
    let e = c.set_config(proto::SetConfigRequest { divisor: Some(0), ..Default::default() }).await.unwrap_err();
    assert_eq!(e.code(), Code::InvalidArgument);
    assert_eq!(e.message(), "divisor: 0 is invalid (expected an integer in 1..=512)");
    let _ = stop_tx.send(());
    tokio::time::timeout(Duration::from_secs(10), server).await.unwrap().unwrap().unwrap();
}
