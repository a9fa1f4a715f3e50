//! Issue 9, finding 5: deliveries are independent. With 30 deliveries to a
//! receiver that accepts connections and never answers (and a 1 s
//! webhook timeout), a healthy receiver's delivery still arrives within
//! 1 s of its job finishing, and a second dead receiver's attempts follow
//! the documented backoff (1, 2, 4 s after each failed attempt, counted
//! from its end). Its own binary, so no other test competes for the CPU.

mod common;

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime};

use axum::body::Bytes;
use serde_json::Value;
use time::OffsetDateTime;
use time::format_description::well_known::Rfc3339;

const QUERY: &str = "sample_rate_hz=100&input=increment&unit=arcsec&format=f64le&axes=1&frame_s=20";

/// Accepts connections, reads and never answers; returns its port and
/// when each connection came.
async fn dead_receiver() -> (u16, Arc<Mutex<Vec<Instant>>>) {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let port = listener.local_addr().unwrap().port();
    let accepted: Arc<Mutex<Vec<Instant>>> = Arc::default();
    let record = accepted.clone();
    tokio::spawn(async move {
        while let Ok((mut sock, _)) = listener.accept().await {
            record.lock().unwrap().push(Instant::now());
            tokio::spawn(async move {
                use tokio::io::AsyncReadExt;
                let mut buf = [0u8; 8192];
                while matches!(sock.read(&mut buf).await, Ok(n) if n > 0) {}
            });
        }
    });
    (port, accepted)
}

/// Answers 200; returns its port and when each request arrived.
async fn live_receiver() -> (u16, Arc<Mutex<Vec<(SystemTime, Bytes)>>>) {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let port = listener.local_addr().unwrap().port();
    let seen: Arc<Mutex<Vec<(SystemTime, Bytes)>>> = Arc::default();
    let record = seen.clone();
    let app = axum::Router::new().route(
        "/hook",
        axum::routing::post(move |body: Bytes| {
            let record = record.clone();
            async move {
                record.lock().unwrap().push((SystemTime::now(), body));
                "ok"
            }
        }),
    );
    tokio::spawn(async move {
        axum::serve(listener, app).await.unwrap();
    });
    (port, seen)
}

async fn upload(app: &common::TestApp, serial: &str, body: Vec<u8>, callback: &str) -> i64 {
    let callback: String = form_urlencoded::byte_serialize(callback.as_bytes()).collect();
    let query = format!("{QUERY}&callback_url={callback}");
    let resp = common::api::post_run(app, serial, &query, "application/octet-stream", body).await;
    let status = resp.status().as_u16();
    let created: Value = resp.json().await.unwrap();
    assert_eq!(status, 202, "{created}");
    created["job"]["id"].as_i64().unwrap()
}

async fn job(app: &common::TestApp, id: i64) -> Value {
    common::api::get_json(app, &format!("/v1/jobs/{id}")).await
}

fn time_of(text: &Value) -> SystemTime {
    OffsetDateTime::parse(text.as_str().unwrap(), &Rfc3339)
        .unwrap()
        .into()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_dead_receiver_delays_nobody_else_and_backoff_is_as_documented() {
    let (dead_port, dead_accepts) = dead_receiver().await;
    let (lone_port, lone_accepts) = dead_receiver().await;
    let (live_port, live_seen) = live_receiver().await;
    let app = common::spawn_app_in(tempfile::tempdir().unwrap(), |c| {
        c.webhook_allow = vec!["127.0.0.1".parse().unwrap()];
        c.webhook_timeout = Duration::from_secs(1);
    })
    .await;
    let body = common::sim::simulated(
        app.dir.path(),
        "r.f64le",
        &[
            "--rate",
            "100",
            "--duration-s",
            "100",
            "--axes",
            "x",
            "--format",
            "f64le",
            "--input",
            "increment",
            "--unit",
            "arcsec",
            "--n",
            "0.01",
            "--seed",
            "9",
        ],
    );

    // 30 deliveries to the dead receiver, one to a second dead one.
    let dead_url = format!("http://127.0.0.1:{dead_port}/hook");
    let mut ids = Vec::new();
    for i in 0..30 {
        ids.push(upload(&app, &format!("SN-DEAD-{i}"), body.clone(), &dead_url).await);
    }
    let lone = upload(
        &app,
        "SN-LONE",
        body.clone(),
        &format!("http://127.0.0.1:{lone_port}/hook"),
    )
    .await;
    ids.push(lone);
    let deadline = Instant::now() + Duration::from_secs(120);
    for id in &ids {
        while job(&app, *id).await["finished_at"].is_null() {
            assert!(Instant::now() < deadline, "job {id} did not finish");
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }
    while dead_accepts.lock().unwrap().len() < 8 {
        assert!(
            Instant::now() < deadline,
            "the dead receiver got no deliveries"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }

    // The healthy receiver, while the dead one has a backlog.
    let live = upload(
        &app,
        "SN-LIVE",
        body.clone(),
        &format!("http://127.0.0.1:{live_port}/hook"),
    )
    .await;
    let deadline = Instant::now() + Duration::from_secs(60);
    let finished = loop {
        let j = job(&app, live).await;
        if !j["finished_at"].is_null() {
            break time_of(&j["finished_at"]);
        }
        assert!(Instant::now() < deadline, "the live job did not finish");
        tokio::time::sleep(Duration::from_millis(20)).await;
    };
    while live_seen.lock().unwrap().is_empty() {
        assert!(Instant::now() < deadline, "the live delivery never came");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let arrived = live_seen.lock().unwrap()[0].0;
    let late = arrived.duration_since(finished).unwrap_or(Duration::ZERO);
    eprintln!("healthy delivery {late:?} after its job finished");
    assert!(
        late <= Duration::from_secs(1),
        "the healthy receiver's delivery came {late:?} after its job finished"
    );
    let pending: usize = {
        let mut n = 0;
        for id in &ids[..30] {
            if job(&app, *id).await["callback"]["state"] == "pending" {
                n += 1;
            }
        }
        n
    };
    assert!(
        pending >= 20,
        "only {pending} dead deliveries still pending"
    );

    // The second dead receiver: four attempts, the gaps as documented.
    let deadline = Instant::now() + Duration::from_secs(60);
    let attempts = loop {
        let j = job(&app, lone).await;
        let attempts = j["callback"]["attempts"].as_array().unwrap().clone();
        if attempts.len() >= 4 {
            break attempts;
        }
        assert!(Instant::now() < deadline, "too few attempts: {j}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    };
    for a in &attempts {
        assert_eq!(a["class"], "timeout", "{a}");
    }
    for (n, backoff_s) in [1.0f64, 2.0, 4.0].into_iter().enumerate() {
        let end = time_of(&attempts[n]["at"])
            + Duration::from_millis(attempts[n]["duration_ms"].as_u64().unwrap());
        let next = time_of(&attempts[n + 1]["at"]);
        let gap = next
            .duration_since(end)
            .unwrap_or(Duration::ZERO)
            .as_secs_f64();
        eprintln!(
            "after attempt {}: {gap:.3} s (backoff {backoff_s} s)",
            n + 1
        );
        assert!(
            gap >= backoff_s && gap <= backoff_s + 1.5,
            "after attempt {}: {gap:.3} s, expected {backoff_s} s",
            n + 1
        );
    }
    // As the receiver saw them: the 1 s timeout plus the backoff. The
    // strict bound is the one above, on the server's own times; here each
    // connection also carries its own start-up delay, so allow for it.
    let accepts = lone_accepts.lock().unwrap().clone();
    assert!(accepts.len() >= 4, "{accepts:?}");
    for (n, backoff_s) in [1.0f64, 2.0, 4.0].into_iter().enumerate() {
        let gap = (accepts[n + 1] - accepts[n]).as_secs_f64();
        assert!(
            gap >= 1.0 + backoff_s - 0.25 && gap <= 1.0 + backoff_s + 1.5,
            "between connections {} and {}: {gap:.3} s",
            n + 1,
            n + 2
        );
    }
    app.stop().await;
}
