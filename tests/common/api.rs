//! HTTP helpers on a [`TestApp`]: uploads, JSON reads with and without the
//! OpenAPI check, and waits for jobs. Each checks only what its doc says;
//! the test asserts the rest.

use std::time::Duration;

use reqwest::StatusCode;
use reqwest::header::HeaderMap;
use serde_json::Value;

use super::TestApp;

/// How long a test waits for one job: generous, for a slow, busy machine.
pub const JOB_WAIT: Duration = Duration::from_secs(120);

/// POSTs `body` to `/v1/gyros/{serial}/runs?{query}` as `content_type`.
pub async fn post_run(
    app: &TestApp,
    serial: &str,
    query: &str,
    content_type: &str,
    body: impl Into<reqwest::Body>,
) -> reqwest::Response {
    app.client
        .post(app.url(&format!("/v1/gyros/{serial}/runs?{query}")))
        .header("content-type", content_type)
        .body(body)
        .send()
        .await
        .expect("upload answered")
}

/// [`post_run`] of a CSV body.
pub async fn post_csv(
    app: &TestApp,
    serial: &str,
    query: &str,
    body: impl Into<reqwest::Body>,
) -> reqwest::Response {
    post_run(app, serial, query, "text/csv", body).await
}

/// Uploads a run, asserts 202, waits for its job ([`wait_succeeded`]) and
/// returns the 202 answer (`run` and `job`).
pub async fn upload_and_wait(
    app: &TestApp,
    serial: &str,
    query: &str,
    content_type: &str,
    body: impl Into<reqwest::Body>,
) -> Value {
    let resp = post_run(app, serial, query, content_type, body).await;
    assert_eq!(resp.status(), StatusCode::ACCEPTED);
    let created: Value = resp.json().await.expect("upload JSON");
    wait_succeeded(app, created["job"]["id"].as_i64().expect("job id")).await;
    created
}

/// GETs `path` and reads the body as JSON; status and schema unchecked.
pub async fn get_json(app: &TestApp, path: &str) -> Value {
    app.client
        .get(app.url(path))
        .send()
        .await
        .expect("GET")
        .json()
        .await
        .expect("JSON")
}

/// Reads a JSON answer and checks it against the OpenAPI document.
pub async fn answer(
    resp: reqwest::Response,
    method: &str,
    route: &str,
) -> (StatusCode, HeaderMap, Value) {
    let status = resp.status();
    let headers = resp.headers().clone();
    let text = resp.text().await.expect("body");
    let body: Value = serde_json::from_str(&text)
        .unwrap_or_else(|e| panic!("{method} {route}: {status} answer is not JSON ({e}): {text}"));
    super::openapi::check_response(method, route, status.as_u16(), &body);
    (status, headers, body)
}

/// GETs `path` (of the OpenAPI `route`), checking the answer's schema.
pub async fn get_checked(app: &TestApp, route: &str, path: &str) -> (StatusCode, Value) {
    let resp = app.client.get(app.url(path)).send().await.expect("GET");
    let (status, _, body) = answer(resp, "GET", route).await;
    (status, body)
}

/// [`get_checked`] that must answer 200.
pub async fn get_ok(app: &TestApp, route: &str, path: &str) -> Value {
    let (status, body) = get_checked(app, route, path).await;
    assert_eq!(status, StatusCode::OK, "GET {path}: {body}");
    body
}

/// Waits up to [`JOB_WAIT`] for a job to end and asserts it succeeded.
pub async fn wait_succeeded(app: &TestApp, job_id: i64) -> Value {
    let job = super::wait_job(app, job_id, JOB_WAIT).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    job
}

/// [`wait_succeeded`], also checking the job against the OpenAPI document.
pub async fn wait_ok(app: &TestApp, job_id: i64) -> Value {
    let job = super::wait_job(app, job_id, JOB_WAIT).await;
    super::openapi::check_response("GET", "/v1/jobs/{id}", 200, &job);
    assert_eq!(job["status"], "succeeded", "job {job_id}: {job}");
    job
}
