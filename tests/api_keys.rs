//! API keys end to end, made with the real `gyrocast keys` command: no key
//! is 401 with WWW-Authenticate, a read key that uploads is 403, a write
//! key uploads, only admin deletes, a revoked key is refused from the next
//! request on, and only digests reach the database file.

mod common;

use std::path::Path;
use std::process::Command;

use serde_json::Value;

const UPLOAD: &str = "/v1/gyros/SN-K1/runs?sample_rate_hz=100&input=rate&unit=deg/s&frame_s=20";

fn create(db: &Path, role: &str) -> String {
    common::create_key(db, role, "test")
}

async fn assert_problem(resp: reqwest::Response, status: u16, method: &str, route: &str) -> Value {
    assert_eq!(resp.status(), status);
    assert_eq!(resp.headers()["content-type"], "application/problem+json");
    if status == 401 {
        assert!(
            resp.headers()["www-authenticate"]
                .to_str()
                .unwrap()
                .starts_with("Bearer"),
        );
    }
    let body: Value = resp.json().await.unwrap();
    common::openapi::check_response(method, route, status, &body);
    body
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn keys_gate_every_route_by_role() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("test.db");
    let read = create(&db, "read");
    let write = create(&db, "write");
    let admin = create(&db, "admin");
    let body = common::sim::rate_csv(dir.path(), "k.csv", "x", 40, None);
    let app = common::spawn_app_in(dir, |_| {}).await;
    let c = &app.client;

    // Open endpoints.
    for path in ["/healthz", "/readyz"] {
        assert_eq!(
            c.get(app.url(path)).send().await.unwrap().status(),
            200,
            "{path}"
        );
    }
    // No key, a foreign scheme, garbage, a forged key.
    let resp = c.get(app.url("/v1/gyros")).send().await.unwrap();
    let p = assert_problem(resp, 401, "GET", "/v1/gyros").await;
    assert!(p["detail"].as_str().unwrap().contains("Bearer"), "{p}");
    for auth in [
        "Basic dXNlcjpwYXNz".to_string(),
        "Bearer nonsense".to_string(),
        format!("Bearer {}", read.replace(&read[read.len() - 4..], "0000")),
        format!("Bearer gyc_999_{}", "a".repeat(64)),
    ] {
        let resp = c
            .get(app.url("/v1/gyros"))
            .header("authorization", &auth)
            .send()
            .await
            .unwrap();
        assert_problem(resp, 401, "GET", "/v1/gyros").await;
    }

    // read: GET yes, upload no.
    let resp = c
        .get(app.url("/v1/gyros"))
        .bearer_auth(&read)
        .send()
        .await
        .unwrap();
    assert_eq!(resp.status(), 200);
    let resp = c
        .post(app.url(UPLOAD))
        .bearer_auth(&read)
        .header("content-type", "text/csv")
        .body(body.clone())
        .send()
        .await
        .unwrap();
    let p = assert_problem(resp, 403, "POST", "/v1/gyros/{serial}/runs").await;
    assert!(
        p["detail"].as_str().unwrap().contains("needs role write"),
        "{p}"
    );

    // write: uploads, but cannot delete.
    let resp = c
        .post(app.url(UPLOAD))
        .bearer_auth(&write)
        .header("content-type", "text/csv")
        .body(body.clone())
        .send()
        .await
        .unwrap();
    assert_eq!(resp.status(), 202);
    let created: Value = resp.json().await.unwrap();
    let run_id = created["run"]["id"].as_i64().unwrap();
    let resp = c
        .delete(app.url(&format!("/v1/runs/{run_id}")))
        .bearer_auth(&write)
        .send()
        .await
        .unwrap();
    assert_problem(resp, 403, "DELETE", "/v1/runs/{id}").await;

    // Revoke the write key while the server runs: refused from then on.
    let write_id = write.split('_').nth(1).unwrap();
    let (ok, _, stderr) = common::keys(&app.db_path(), &["revoke", write_id]);
    assert!(ok, "{stderr}");
    let resp = c
        .get(app.url("/v1/gyros"))
        .bearer_auth(&write)
        .send()
        .await
        .unwrap();
    let p = assert_problem(resp, 401, "GET", "/v1/gyros").await;
    assert!(p["detail"].as_str().unwrap().contains("revoked"), "{p}");

    // admin deletes (after the job is final).
    let job_id = created["job"]["id"].as_i64().unwrap();
    let job = common::wait_job_with_key(&app, job_id, &admin).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    let resp = c
        .delete(app.url(&format!("/v1/runs/{run_id}")))
        .bearer_auth(&admin)
        .send()
        .await
        .unwrap();
    assert_eq!(resp.status(), 200);

    // The list shows roles and revocation, never key text.
    let (ok, stdout, _) = common::keys(&app.db_path(), &["list"]);
    assert!(ok);
    let list: Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(list.as_array().unwrap().len(), 3);
    assert_eq!(list[1]["role"], "write");
    assert!(list[1]["revoked_at"].is_string(), "{list}");
    assert!(list[0]["revoked_at"].is_null());
    let dir = app.stop().await;
    for key in [&read, &write, &admin] {
        assert!(!stdout.contains(key.as_str()));
        let secret = key.rsplit('_').next().unwrap();
        for file in std::fs::read_dir(dir.path()).unwrap() {
            let bytes = std::fs::read(file.unwrap().path()).unwrap();
            assert!(
                !bytes.windows(secret.len()).any(|w| w == secret.as_bytes()),
                "a key's text reached the database directory"
            );
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_first_key_closes_a_running_open_server() {
    let app = common::spawn_app().await;
    let resp = app.client.get(app.url("/v1/fleet")).send().await.unwrap();
    assert_eq!(resp.status(), 200, "no key yet: loopback is open");
    let key = create(&app.db_path(), "read");
    let resp = app.client.get(app.url("/v1/fleet")).send().await.unwrap();
    assert_problem(resp, 401, "GET", "/v1/fleet").await;
    // Revoking the only key keeps the server closed.
    let id = key.split('_').nth(1).unwrap();
    assert!(common::keys(&app.db_path(), &["revoke", id]).0);
    let resp = app.client.get(app.url("/v1/fleet")).send().await.unwrap();
    assert_problem(resp, 401, "GET", "/v1/fleet").await;
}

/// An open server answers reads while it checks that no key exists yet;
/// the first read after a key appears is answered as the key's caller,
/// not as the keyless operator it was started for.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_first_read_after_a_key_appears_is_answered_as_its_caller() {
    let app = common::spawn_app_in(tempfile::tempdir().unwrap(), |c| {
        c.webhook_allow = vec!["127.0.0.1".parse().unwrap()];
    })
    .await;
    let body = common::sim::rate_csv(app.dir.path(), "k.csv", "x", 60, Some(3));
    let resp = app
        .client
        .post(app.url(&format!(
            "{UPLOAD}&callback_url=http%3A%2F%2F127.0.0.1%3A9%2Fhook"
        )))
        .header("content-type", "text/csv")
        .body(body)
        .send()
        .await
        .unwrap();
    assert_eq!(resp.status(), 202);
    let created: Value = resp.json().await.unwrap();
    let job = format!("/v1/jobs/{}", created["job"]["id"]);
    let keyless = common::api::get_json(&app, &job).await;
    assert_eq!(keyless["callback"]["detail"], "full", "{keyless}");

    let read = create(&app.db_path(), "read");
    let resp = app
        .client
        .get(app.url(&job))
        .bearer_auth(&read)
        .send()
        .await
        .unwrap();
    assert_eq!(resp.status(), 200);
    let as_reader: Value = resp.json().await.unwrap();
    common::openapi::check_response("GET", "/v1/jobs/{id}", 200, &as_reader);
    assert_eq!(as_reader["callback"]["detail"], "summary", "{as_reader}");
    assert!(as_reader["callback"].get("url").is_none(), "{as_reader}");
    let resp = app.client.get(app.url(&job)).send().await.unwrap();
    assert_problem(resp, 401, "GET", "/v1/jobs/{id}").await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn beyond_loopback_a_key_is_required_to_start() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("test.db");
    let out = Command::new(env!("CARGO_BIN_EXE_gyrocast"))
        .args(["serve", "--addr", "0.0.0.0:0", "--db"])
        .arg(format!("sqlite://{}", db.display()))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(
        stderr.contains("refusing to listen on 0.0.0.0:0 without an API key"),
        "{stderr}"
    );
    assert!(stderr.contains("gyrocast keys create"), "{stderr}");

    let key = create(&db, "read");
    let app = common::spawn_app_in(dir, |c| c.addr = "0.0.0.0:0".into()).await;
    let base = app.base.replace("0.0.0.0", "127.0.0.1");
    let resp = app
        .client
        .get(format!("{base}/v1/gyros"))
        .send()
        .await
        .unwrap();
    assert_eq!(resp.status(), 401);
    let resp = app
        .client
        .get(format!("{base}/v1/gyros"))
        .bearer_auth(&key)
        .send()
        .await
        .unwrap();
    assert_eq!(resp.status(), 200);
}

#[test]
fn keys_commands_name_their_bad_arguments() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("k.db");
    let (ok, _, stderr) = common::keys(&db, &["create", "--role", "root"]);
    assert!(!ok);
    assert!(stderr.contains("read, write or admin"), "{stderr}");
    let (ok, _, stderr) = common::keys(&db, &["revoke", "12"]);
    assert!(!ok);
    assert!(stderr.contains("no key 12"), "{stderr}");
}
