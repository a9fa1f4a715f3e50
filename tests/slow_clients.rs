//! Slow, stalled and oversized requests cost a bounded amount: stalled
//! headers and stalled bodies are cut off, oversized headers are refused,
//! the connection cap holds, and a GET is answered meanwhile. SIGTERM with
//! a stalled upload open still ends the process within its grace time.

mod common;

use std::time::{Duration, Instant};

use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

fn host(app: &common::TestApp) -> String {
    app.base.trim_start_matches("http://").to_string()
}

/// Reads until the server closes the connection or `limit` passes.
async fn read_all(stream: &mut TcpStream, limit: Duration) -> Option<String> {
    let mut out = Vec::new();
    let read = tokio::time::timeout(limit, stream.read_to_end(&mut out)).await;
    read.ok()
        .map(|_| String::from_utf8_lossy(&out).into_owned())
}

async fn quick_app() -> common::TestApp {
    common::spawn_app_in(tempfile::tempdir().unwrap(), |c| {
        c.body_idle_timeout = Duration::from_millis(500);
        c.connections.header_timeout = Duration::from_millis(500);
        c.connections.max_connections = 16;
    })
    .await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stalled_body_gets_408_and_nothing_is_stored() {
    let app = quick_app().await;
    let mut s = TcpStream::connect(host(&app)).await.unwrap();
    let head = "POST /v1/gyros/SN-S1/runs?sample_rate_hz=100&input=rate&unit=deg/s HTTP/1.1\r\n\
                Host: 127.0.0.1\r\nContent-Type: text/csv\r\nContent-Length: 1000000\r\n\r\nrate\n0.1\n0.2\n";
    s.write_all(head.as_bytes()).await.unwrap();
    let started = Instant::now();
    let answer = read_all(&mut s, Duration::from_secs(10))
        .await
        .expect("the server answers a stalled body");
    assert!(answer.starts_with("HTTP/1.1 408"), "{answer}");
    assert!(answer.contains("application/problem+json"), "{answer}");
    assert!(answer.contains("paused"), "{answer}");
    assert!(started.elapsed() < Duration::from_secs(5));
    let gyros: serde_json::Value = app
        .client
        .get(app.url("/v1/gyros"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(gyros["gyros"].as_array().map(Vec::len), Some(0), "{gyros}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn stalled_headers_are_cut_off_while_gets_go_on() {
    let app = quick_app().await;
    // Twelve slowloris connections: a request line and one header, then nothing.
    let mut slow = Vec::new();
    for _ in 0..12 {
        let mut s = TcpStream::connect(host(&app)).await.unwrap();
        s.write_all(b"GET /v1/gyros HTTP/1.1\r\nHost: 127.0.0.1\r\n")
            .await
            .unwrap();
        slow.push(s);
    }
    // Meanwhile a normal GET is answered at once.
    let t = Instant::now();
    let resp = app.client.get(app.url("/v1/fleet")).send().await.unwrap();
    assert_eq!(resp.status(), 200);
    assert!(t.elapsed() < Duration::from_secs(2), "{:?}", t.elapsed());
    // And the stalled ones are closed after the header deadline.
    for s in &mut slow {
        let closed = read_all(s, Duration::from_secs(5)).await;
        assert!(closed.is_some(), "a stalled header connection stayed open");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn oversized_headers_are_refused() {
    let app = quick_app().await;
    let resp = app
        .client
        .get(app.url("/v1/gyros"))
        .header("x-padding", "a".repeat(100 * 1024))
        .send()
        .await;
    match resp {
        Ok(r) => assert_eq!(r.status(), 431),
        // hyper may close the connection before the client reads an answer.
        Err(e) => assert!(e.is_request() || e.is_connect() || e.is_body(), "{e}"),
    }
    let many: String = (0..200).map(|i| format!("x-h{i}: v\r\n")).collect();
    let mut s = TcpStream::connect(host(&app)).await.unwrap();
    s.write_all(format!("GET /v1/gyros HTTP/1.1\r\nHost: 127.0.0.1\r\n{many}\r\n").as_bytes())
        .await
        .unwrap();
    let answer = read_all(&mut s, Duration::from_secs(5))
        .await
        .unwrap_or_default();
    assert!(
        answer.is_empty() || answer.starts_with("HTTP/1.1 431"),
        "200 headers were accepted: {answer}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_connection_cap_holds() {
    let app = common::spawn_app_in(tempfile::tempdir().unwrap(), |c| {
        c.connections.max_connections = 4;
    })
    .await;
    let mut held = Vec::new();
    for _ in 0..4 {
        held.push(TcpStream::connect(host(&app)).await.unwrap());
    }
    tokio::time::sleep(Duration::from_millis(200)).await;
    let mut extra = TcpStream::connect(host(&app)).await.unwrap();
    let _ = extra
        .write_all(b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
        .await;
    let answer = read_all(&mut extra, Duration::from_secs(5)).await;
    assert_eq!(
        answer.as_deref(),
        Some(""),
        "the fifth connection was served"
    );
    drop(held);
    tokio::time::sleep(Duration::from_millis(200)).await;
    let resp = app.client.get(app.url("/healthz")).send().await.unwrap();
    assert_eq!(resp.status(), 200, "slots come back when connections close");
}

#[test]
fn sigterm_drains_within_the_grace_time() {
    let dir = tempfile::tempdir().unwrap();
    let server =
        common::ServerProcess::start(&dir.path().join("t.db"), &["--shutdown-grace-s", "2"]);
    let host = server.base.trim_start_matches("http://").to_string();
    // A stalled upload holds its connection open.
    let mut stalled = std::net::TcpStream::connect(&host).unwrap();
    std::io::Write::write_all(
        &mut stalled,
        b"POST /v1/gyros/SN-T/runs?sample_rate_hz=100&input=rate&unit=deg/s HTTP/1.1\r\n\
          Host: 127.0.0.1\r\nContent-Type: text/csv\r\nContent-Length: 999999\r\n\r\nrate\n0.1\n",
    )
    .unwrap();
    std::thread::sleep(Duration::from_millis(200));
    let mut server = server;
    let t = Instant::now();
    server.sigterm();
    let status = server
        .wait_exit(Duration::from_secs(10))
        .expect("still running 10 s after SIGTERM");
    assert!(status.success(), "{status:?}");
    assert!(
        t.elapsed() < Duration::from_secs(6),
        "took {:?}",
        t.elapsed()
    );
}
