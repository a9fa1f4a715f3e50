//! The API contract: `openapi.yaml` documents exactly the router's routes,
//! is a well-formed OpenAPI 3.1 document whose references all resolve, is
//! served at `/openapi.yaml`, and every answer of a real server (successes
//! and errors) matches the schema it documents for that route and status.

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::time::Duration;

use common::openapi;
use reqwest::header::{CONTENT_TYPE, HeaderMap, LOCATION, RETRY_AFTER};
use serde_json::{Value, json};

/// The routes the router is built from.
fn router_routes() -> BTreeSet<(String, String)> {
    gyrocast::http::route_table()
        .iter()
        .map(|e| (e.method.to_string(), e.path.to_string()))
        .collect()
}

#[test]
fn spec_and_router_document_the_same_routes() {
    let router = router_routes();
    assert_eq!(
        router.len(),
        gyrocast::http::route_table().len(),
        "the route table lists a route twice"
    );
    let spec: BTreeSet<(String, String)> = openapi::operations().into_iter().collect();
    let missing: Vec<_> = router.difference(&spec).collect();
    let extra: Vec<_> = spec.difference(&router).collect();
    assert!(
        missing.is_empty() && extra.is_empty(),
        "routes in the router but not in openapi.yaml: {missing:?}; in openapi.yaml but not in the router: {extra:?}"
    );
}

#[test]
fn spec_parses_and_every_ref_resolves() {
    let spec = openapi::spec();
    assert_eq!(spec["openapi"], "3.1.0");
    assert!(spec["info"]["title"].is_string() && spec["info"]["version"].is_string());
    assert!(
        spec["info"]["description"]
            .as_str()
            .is_some_and(|d| d.contains("curl")),
        "info.description has a curl example"
    );

    let mut refs = Vec::new();
    openapi::all_refs(spec, "", &mut refs);
    assert!(refs.len() > 50, "only {} $refs found", refs.len());
    let broken: Vec<String> = refs
        .iter()
        .filter_map(|(at, r)| {
            openapi::lookup_ref(spec, r)
                .err()
                .map(|e| format!("{at}: {e}"))
        })
        .collect();
    assert!(
        broken.is_empty(),
        "unresolved $refs:\n{}",
        broken.join("\n")
    );
    // Fully inlined, the whole document has no reference cycles.
    openapi::resolve(spec, spec).expect("the document resolves without cycles");

    // Every component schema and every response schema compiles as JSON
    // Schema 2020-12; every path template parameter is declared.
    for (name, schema) in spec["components"]["schemas"].as_object().unwrap() {
        let schema = openapi::resolve(spec, schema).unwrap();
        jsonschema::draft202012::new(&schema)
            .unwrap_or_else(|e| panic!("components/schemas/{name} does not compile: {e}"));
    }
    for (method, path) in openapi::operations() {
        let op =
            openapi::resolve(spec, &spec["paths"][&path][method.to_ascii_lowercase()]).unwrap();
        let responses = op["responses"].as_object().expect("responses");
        assert!(!responses.is_empty(), "{method} {path}: no responses");
        for (status, response) in responses {
            assert!(
                status == "default" || status.parse::<u16>().is_ok_and(|s| (100..600).contains(&s)),
                "{method} {path}: bad status key {status}"
            );
            assert!(
                response["description"].is_string(),
                "{method} {path} {status}: no description"
            );
            for (media, content) in response["content"].as_object().into_iter().flatten() {
                if status.starts_with('4') || status.starts_with('5') {
                    assert_eq!(
                        media, "application/problem+json",
                        "{method} {path} {status}: errors are problem+json"
                    );
                }
                jsonschema::draft202012::new(&content["schema"]).unwrap_or_else(|e| {
                    panic!("{method} {path} {status} {media}: schema does not compile: {e}")
                });
            }
        }
        let declared: BTreeSet<String> = op["parameters"]
            .as_array()
            .into_iter()
            .flatten()
            .filter(|p| p["in"] == "path")
            .map(|p| p["name"].as_str().unwrap().to_string())
            .collect();
        let in_template: BTreeSet<String> = path
            .split('/')
            .filter_map(|s| s.strip_prefix('{').and_then(|s| s.strip_suffix('}')))
            .map(str::to_string)
            .collect();
        assert_eq!(
            declared, in_template,
            "{method} {path}: path parameters declared vs in the template"
        );
    }
}

/// One answer, already checked against the spec.
struct Answer {
    status: u16,
    headers: HeaderMap,
    body: Value,
}

/// Sends requests to a test server and checks every answer against the
/// spec, remembering which routes were exercised.
struct Client<'a> {
    app: &'a common::TestApp,
    seen: BTreeMap<(String, String), BTreeSet<u16>>,
}

impl<'a> Client<'a> {
    fn new(app: &'a common::TestApp) -> Self {
        Client {
            app,
            seen: BTreeMap::new(),
        }
    }

    async fn send(
        &mut self,
        method: &str,
        template: &str,
        url: &str,
        build: impl FnOnce(reqwest::RequestBuilder) -> reqwest::RequestBuilder,
    ) -> Answer {
        let m = reqwest::Method::from_bytes(method.as_bytes()).unwrap();
        let req = build(self.app.client.request(m, self.app.url(url)));
        let resp = req
            .send()
            .await
            .unwrap_or_else(|e| panic!("{method} {url}: {e}"));
        let status = resp.status().as_u16();
        let headers = resp.headers().clone();
        let bytes = resp.bytes().await.expect("body");
        let content_type = headers
            .get(CONTENT_TYPE)
            .and_then(|v| v.to_str().ok())
            .map(str::to_string);
        let json_like = content_type
            .as_deref()
            .is_some_and(|c| c.starts_with("application/json") || c.contains("+json"));
        let body = if json_like {
            serde_json::from_slice(&bytes).unwrap_or_else(|e| {
                panic!(
                    "{method} {url} {status}: invalid JSON ({e}): {}",
                    String::from_utf8_lossy(&bytes)
                )
            })
        } else if bytes.is_empty() {
            Value::Null
        } else if content_type.as_deref() == Some("application/yaml") {
            // Documented (as schemathesis reads it) as the parsed document.
            openapi::parse_spec(&String::from_utf8_lossy(&bytes))
        } else {
            Value::String(String::from_utf8_lossy(&bytes).into_owned())
        };
        openapi::check_content_type(method, template, status, content_type.as_deref());
        openapi::check_response(method, template, status, &body);
        if status == 503 {
            assert!(
                headers.contains_key(RETRY_AFTER),
                "{method} {url}: 503 without Retry-After"
            );
        }
        self.seen
            .entry((method.to_string(), template.to_string()))
            .or_default()
            .insert(status);
        Answer {
            status,
            headers,
            body,
        }
    }

    async fn get(&mut self, template: &str, url: &str) -> Answer {
        self.send("GET", template, url, |r| r).await
    }

    async fn post(&mut self, template: &str, url: &str) -> Answer {
        self.send("POST", template, url, |r| r).await
    }
}

fn expect(a: &Answer, status: u16, what: &str) {
    assert_eq!(a.status, status, "{what}: {}", a.body);
}

fn location(a: &Answer) -> String {
    a.headers
        .get(LOCATION)
        .and_then(|v| v.to_str().ok())
        .expect("Location header")
        .to_string()
}

const UPLOAD: &str = "/v1/gyros/{serial}/runs";
const UPLOAD_QUERY: &str = "sample_rate_hz=100&input=rate&unit=deg/s&frame_s=20";

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_route_answers_as_documented() {
    let app = common::spawn_app().await;
    let dir = app.dir.path().to_path_buf();
    let sim = |name: &str, seed: &str| {
        common::simulate(
            &dir,
            name,
            &[
                "--rate",
                "100",
                "--duration-s",
                "120",
                "--axes",
                "x,y",
                "--n",
                "0.1",
                "--input",
                "rate",
                "--unit",
                "deg/s",
                "--seed",
                seed,
            ],
        )
    };
    let csv1 = std::fs::read(sim("run.csv", "1")).unwrap();
    let csv2 = std::fs::read(sim("run2.csv", "2")).unwrap();
    let csv3 = std::fs::read(sim("run3.csv", "3")).unwrap();
    let mut c = Client::new(&app);

    // ---- operations
    expect(&c.get("/healthz", "/healthz").await, 200, "healthz");
    expect(&c.get("/readyz", "/readyz").await, 200, "readyz");
    let spec_answer = c.get("/openapi.yaml", "/openapi.yaml").await;
    expect(&spec_answer, 200, "openapi.yaml");
    let on_disk =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/openapi.yaml")).unwrap();
    assert_eq!(
        spec_answer.body,
        openapi::parse_spec(&on_disk),
        "/openapi.yaml serves the file"
    );
    let empty = c.get("/v1/gyros", "/v1/gyros").await;
    expect(&empty, 200, "empty gyro list");
    assert_eq!(empty.body, json!({"gyros": []}));

    // ---- a CSV upload, its job, and the same upload again
    let url = format!("/v1/gyros/SN1/runs?{UPLOAD_QUERY}");
    let body = csv1.clone();
    let created = c
        .send("POST", UPLOAD, &url, |r| {
            r.header(CONTENT_TYPE, "text/csv")
                .header("Idempotency-Key", "contract-run-1")
                .body(body)
        })
        .await;
    expect(&created, 202, "upload");
    let job_id = created.body["job"]["id"].as_i64().unwrap();
    let run_id = created.body["run"]["id"].as_i64().unwrap();
    assert_eq!(location(&created), format!("/v1/jobs/{job_id}"));
    let job = common::wait_job(&app, job_id, Duration::from_secs(120)).await;
    assert_eq!(job["status"], "succeeded", "{job}");

    let body = csv1.clone();
    let again = c
        .send("POST", UPLOAD, &url, |r| {
            r.header(CONTENT_TYPE, "text/csv").body(body)
        })
        .await;
    expect(&again, 200, "same upload again");
    assert_eq!(again.body["run"]["id"], run_id);

    // ---- a multipart batch of two more recordings (later start times)
    let form = reqwest::multipart::Form::new()
        .part(
            "a",
            reqwest::multipart::Part::bytes(csv2)
                .file_name("run2.csv")
                .mime_str("text/csv")
                .unwrap(),
        )
        .part(
            "b",
            reqwest::multipart::Part::bytes(csv3)
                .file_name("run3.csv")
                .mime_str("text/csv")
                .unwrap(),
        );
    let batch_url = format!("{url}&started_at=2099-01-01T00:00:00Z");
    let batch = c
        .send("POST", UPLOAD, &batch_url, |r| r.multipart(form))
        .await;
    expect(&batch, 202, "multipart upload");
    let batch_id = batch.body["batch"]["id"].as_i64().unwrap();
    assert_eq!(location(&batch), format!("/v1/batches/{batch_id}"));
    let batch_runs: Vec<i64> = batch.body["runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["id"].as_i64().unwrap())
        .collect();
    assert_eq!(batch_runs.len(), 2);
    for j in batch.body["jobs"].as_array().unwrap() {
        let done =
            common::wait_job(&app, j["id"].as_i64().unwrap(), Duration::from_secs(120)).await;
        assert_eq!(done["status"], "succeeded", "{done}");
    }
    expect(
        &c.get("/v1/batches/{id}", &format!("/v1/batches/{batch_id}"))
            .await,
        200,
        "batch",
    );

    // ---- gyros, histories, forecasts, fleet
    expect(&c.get("/v1/gyros", "/v1/gyros").await, 200, "gyro list");
    let gyro = c.get("/v1/gyros/{serial}", "/v1/gyros/SN1").await;
    expect(&gyro, 200, "gyro");
    assert_eq!(gyro.body["runs"], 3);
    let coefs = "/v1/gyros/{serial}/coefficients";
    let history = c
        .get(coefs, "/v1/gyros/SN1/coefficients?axis=x&coef=N")
        .await;
    expect(&history, 200, "history");
    assert_eq!(history.body["points"].as_array().unwrap().len(), 18);
    expect(
        &c.get(
            coefs,
            "/v1/gyros/SN1/coefficients?coef=b&from=2000-01-01T00:00:00Z&to=2098-01-01T00:00:00Z",
        )
        .await,
        200,
        "bounded history",
    );
    let fc = "/v1/gyros/{serial}/forecast";
    let classic = c
        .get(
            fc,
            "/v1/gyros/SN1/forecast?axis=y&coef=N&horizon=5&holdout=4",
        )
        .await;
    expect(&classic, 200, "classic forecast");
    assert_eq!(classic.body["forecast_t"].as_array().unwrap().len(), 5);
    assert!(classic.body["validation"].is_object());
    expect(
        &c.get(
            fc,
            "/v1/gyros/SN1/forecast?coef=N&model=improved&horizon=3&holdout=3",
        )
        .await,
        200,
        "improved forecast",
    );
    expect(
        &c.get(fc, "/v1/gyros/SN1/forecast?coef=N&last=6&horizon=0")
            .await,
        200,
        "short forecast",
    );
    expect(
        &c.get(
            "/v1/fleet",
            "/v1/fleet?coef=N&horizon=10&threshold=1&model=improved",
        )
        .await,
        200,
        "improved fleet",
    );
    let fleet = c.get("/v1/fleet", "/v1/fleet").await;
    expect(&fleet, 200, "fleet defaults");
    assert_eq!(
        fleet.body["rows"].as_array().unwrap().len(),
        2,
        "{}",
        fleet.body
    );

    // ---- runs and jobs
    expect(
        &c.get("/v1/runs/{id}", &format!("/v1/runs/{run_id}")).await,
        200,
        "run",
    );
    let analysis = c
        .get(
            "/v1/runs/{id}/analysis",
            &format!("/v1/runs/{run_id}/analysis"),
        )
        .await;
    expect(&analysis, 200, "analysis");
    assert_eq!(analysis.body["axes"].as_array().unwrap().len(), 2);
    // The Allan table of one axis: a row per tau of its stored curve,
    // each tau and deviation exactly as in the JSON.
    let table = c
        .get(
            "/v1/runs/{id}/allan.csv",
            &format!("/v1/runs/{run_id}/allan.csv?axis=y"),
        )
        .await;
    expect(&table, 200, "allan.csv");
    let text = table.body.as_str().unwrap();
    let mut lines = text.split("\r\n").filter(|l| !l.is_empty());
    assert_eq!(
        lines.next(),
        Some("axis,tau_s,m,n,alpha,edf,adev_deg_h,adev_lo_deg_h,adev_hi_deg_h")
    );
    let curve = &analysis.body["axes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["name"] == "y")
        .unwrap()["allan"];
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), curve["tau_s"].as_array().unwrap().len());
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r[0], "y");
        assert_eq!(
            r[1].parse::<f64>().unwrap(),
            curve["tau_s"][i].as_f64().unwrap()
        );
        assert_eq!(r[2], curve["m"][i].to_string());
        assert_eq!(
            r[6].parse::<f64>().unwrap(),
            curve["adev"][i].as_f64().unwrap()
        );
    }
    expect(
        &c.get(
            "/v1/runs/{id}/allan.csv",
            &format!("/v1/runs/{run_id}/allan.csv?axis=nope"),
        )
        .await,
        404,
        "allan.csv of an unknown axis",
    );
    // Kalibr's imu.yaml: the largest axis N, converted by hand.
    let yaml = c
        .get(
            "/v1/runs/{id}/imu.yaml",
            &format!("/v1/runs/{run_id}/imu.yaml?topic=/imu/data_raw"),
        )
        .await;
    expect(&yaml, 200, "imu.yaml");
    let written = yaml.body["gyroscope_noise_density"].as_f64().unwrap();
    let largest_n = analysis.body["axes"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|a| a["coefficients"]["N"].as_f64())
        .fold(0.0, f64::max);
    let by_hand = largest_n * std::f64::consts::PI / 180.0 / 60.0;
    assert!(
        (written / by_hand - 1.0).abs() < 1e-6,
        "{written} vs {by_hand}"
    );
    assert_eq!(yaml.body["rostopic"], "/imu/data_raw");
    assert_eq!(yaml.body["update_rate"], analysis.body["sample_rate_hz"]);
    expect(
        &c.get(
            "/v1/runs/{id}/imu.yaml",
            &format!("/v1/runs/{run_id}/imu.yaml?topic=a%20b"),
        )
        .await,
        400,
        "imu.yaml with a bad topic",
    );
    // ---- charts and the dashboard
    let svg = |a: &Answer, what: &str| {
        expect(a, 200, what);
        let text = a.body.as_str().unwrap_or_default();
        assert!(
            text.starts_with("<svg") || text.starts_with("<?xml"),
            "{what}: {text:.80}"
        );
    };
    let allan = c
        .get(
            "/v1/runs/{id}/allan.svg",
            &format!("/v1/runs/{run_id}/allan.svg?axis=y&width=900"),
        )
        .await;
    svg(&allan, "allan.svg");
    assert!(allan.body.as_str().unwrap().contains("(deg/h)"));
    svg(
        &c.get(
            "/v1/runs/{id}/frames.svg",
            &format!("/v1/runs/{run_id}/frames.svg?coef=N"),
        )
        .await,
        "frames.svg",
    );
    let fsvg = c
        .get(
            "/v1/gyros/{serial}/forecast.svg",
            "/v1/gyros/SN1/forecast.svg?coef=N&model=improved&holdout=3",
        )
        .await;
    svg(&fsvg, "forecast.svg");
    assert!(
        fsvg.body.as_str().unwrap().contains("C ="),
        "C in the legend"
    );
    expect(
        &c.get(
            "/v1/runs/{id}/allan.svg",
            &format!("/v1/runs/{run_id}/allan.svg?axis=nope"),
        )
        .await,
        404,
        "allan.svg of an unknown axis",
    );
    expect(
        &c.get(
            "/v1/runs/{id}/allan.svg",
            &format!("/v1/runs/{run_id}/allan.svg?width=10"),
        )
        .await,
        400,
        "allan.svg too narrow",
    );
    let page = c.get("/", "/").await;
    expect(&page, 200, "dashboard");
    assert!(page.body.as_str().unwrap().contains("/dashboard/app.js"));
    expect(
        &c.get("/dashboard/app.js", "/dashboard/app.js").await,
        200,
        "script",
    );
    expect(
        &c.get("/dashboard/app.css", "/dashboard/app.css").await,
        200,
        "style",
    );
    let page = c.get("/v1/jobs", "/v1/jobs?limit=2").await;
    expect(&page, 200, "jobs page");
    let cursor = page.body["next_cursor"].as_i64().expect("a next page");
    expect(
        &c.get(
            "/v1/jobs",
            &format!("/v1/jobs?limit=2&cursor={cursor}&status=succeeded&serial=SN1"),
        )
        .await,
        200,
        "second jobs page",
    );
    expect(
        &c.get("/v1/jobs/{id}", &format!("/v1/jobs/{job_id}")).await,
        200,
        "job",
    );

    // ---- reanalysis, cancellation, deletion
    // Every run is current: nothing to analyse again, for the fleet or SN1.
    let none = c
        .post(
            "/v1/reanalyze-outdated",
            "/v1/reanalyze-outdated?frame_s=20",
        )
        .await;
    expect(&none, 200, "reanalyze outdated");
    let none = c
        .post(
            "/v1/gyros/{serial}/reanalyze",
            "/v1/gyros/SN1/reanalyze?outdated=true",
        )
        .await;
    expect(&none, 200, "reanalyze outdated of one gyro");
    let re = c
        .post(
            "/v1/gyros/{serial}/reanalyze",
            "/v1/gyros/SN1/reanalyze?frame_s=30&step_s=15&taus=octave",
        )
        .await;
    expect(&re, 202, "reanalyze");
    let re_batch = re.body["batch"]["id"].as_i64().unwrap();
    assert_eq!(location(&re), format!("/v1/batches/{re_batch}"));
    let first = re.body["jobs"][0]["id"].as_i64().unwrap();
    let canceled = c
        .post("/v1/jobs/{id}/cancel", &format!("/v1/jobs/{first}/cancel"))
        .await;
    expect(&canceled, 200, "cancel");
    assert!(
        matches!(
            canceled.body["status"].as_str(),
            Some("canceled" | "succeeded" | "failed")
        ),
        "{}",
        canceled.body
    );
    for j in re.body["jobs"].as_array().unwrap() {
        common::wait_job(&app, j["id"].as_i64().unwrap(), Duration::from_secs(120)).await;
    }
    let re_done = c
        .get("/v1/batches/{id}", &format!("/v1/batches/{re_batch}"))
        .await;
    expect(&re_done, 200, "reanalysis batch");
    let deleted = c
        .send(
            "DELETE",
            "/v1/runs/{id}",
            &format!("/v1/runs/{}", batch_runs[1]),
            |r| r,
        )
        .await;
    expect(&deleted, 200, "delete");
    assert_eq!(deleted.body["deleted"]["run_id"], batch_runs[1]);
    expect(&c.get("/metrics", "/metrics").await, 200, "metrics");

    // ---- 400: bad parameters
    let bad_400: &[(&str, &str, &str)] = &[
        ("GET", "/v1/gyros", "/v1/gyros?page=2"),
        ("GET", "/v1/gyros/{serial}", "/v1/gyros/-bad"),
        (
            "GET",
            "/v1/gyros/{serial}/coefficients",
            "/v1/gyros/SN1/coefficients?coef=Z",
        ),
        (
            "GET",
            "/v1/gyros/{serial}/coefficients",
            "/v1/gyros/SN1/coefficients?from=yesterday",
        ),
        (
            "GET",
            "/v1/gyros/{serial}/forecast",
            "/v1/gyros/SN1/forecast?horizon=1001",
        ),
        (
            "GET",
            "/v1/gyros/{serial}/forecast",
            "/v1/gyros/SN1/forecast?model=fancy",
        ),
        (
            "GET",
            "/v1/gyros/{serial}/forecast",
            "/v1/gyros/SN1/forecast?last=3",
        ),
        (
            "POST",
            "/v1/gyros/{serial}/reanalyze",
            "/v1/gyros/SN1/reanalyze?frame_s=-1",
        ),
        (
            "POST",
            "/v1/gyros/{serial}/reanalyze",
            "/v1/gyros/SN1/reanalyze?taus=sometimes",
        ),
        (
            "POST",
            "/v1/gyros/{serial}/reanalyze",
            "/v1/gyros/SN1/reanalyze?outdated=yes",
        ),
        (
            "POST",
            "/v1/reanalyze-outdated",
            "/v1/reanalyze-outdated?outdated=true",
        ),
        ("GET", "/v1/runs/{id}", "/v1/runs/abc"),
        ("DELETE", "/v1/runs/{id}", "/v1/runs/0"),
        ("GET", "/v1/runs/{id}/analysis", "/v1/runs/-3/analysis"),
        ("GET", "/v1/jobs", "/v1/jobs?limit=0"),
        ("GET", "/v1/jobs", "/v1/jobs?status=done"),
        ("GET", "/v1/jobs", "/v1/jobs?limit=5&limit=6"),
        ("GET", "/v1/jobs/{id}", "/v1/jobs/1.5"),
        ("POST", "/v1/jobs/{id}/cancel", "/v1/jobs/x/cancel"),
        (
            "GET",
            "/v1/batches/{id}",
            "/v1/batches/99999999999999999999",
        ),
        ("GET", "/v1/fleet", "/v1/fleet?horizon=121"),
        ("GET", "/v1/fleet", "/v1/fleet?threshold=inf"),
    ];
    for (method, template, url) in bad_400 {
        let a = c.send(method, template, url, |r| r).await;
        expect(&a, 400, url);
    }
    // Each parameter malformed on its own: 400 naming it.
    let upload_400: &[(&str, &str)] = &[
        ("input=rate&unit=deg/s", "text/csv"),
        ("sample_rate_hz=100&input=spin&unit=deg/s", "text/csv"),
        (
            "sample_rate_hz=100&input=rate&unit=deg/s&scale=0",
            "text/csv",
        ),
        (
            "sample_rate_hz=100&input=rate&unit=deg/s&axes=65",
            "text/csv",
        ),
        (
            "sample_rate_hz=100&input=rate&unit=deg/s&colour=red",
            "text/csv",
        ),
        (
            "sample_rate_hz=100&input=rate&unit=deg/s&label=",
            "text/csv",
        ),
    ];
    // Each parameter valid, but not together or not for this body: 422.
    let upload_422: &[(&str, &str)] = &[
        ("sample_rate_hz=100&input=rate&unit=arcsec", "text/csv"),
        (
            "sample_rate_hz=100&input=rate&unit=deg/s&format=f64le",
            "text/csv",
        ),
        (
            "sample_rate_hz=100&input=rate&unit=deg/s",
            "application/octet-stream",
        ),
        (
            "sample_rate_hz=100&input=rate&unit=deg/s&frame_s=0.1",
            "text/csv",
        ),
    ];
    for (query, media) in upload_422 {
        let body = csv1.clone();
        let a = c
            .send(
                "POST",
                UPLOAD,
                &format!("/v1/gyros/SN1/runs?{query}"),
                |r| r.header(CONTENT_TYPE, *media).body(body),
            )
            .await;
        expect(&a, 422, query);
        let detail = a.body["detail"].as_str().unwrap_or("");
        assert!(detail.starts_with("parameter "), "{query}: {detail}");
    }
    for (query, media) in upload_400 {
        let body = csv1.clone();
        let a = c
            .send(
                "POST",
                UPLOAD,
                &format!("/v1/gyros/SN1/runs?{query}"),
                |r| r.header(CONTENT_TYPE, *media).body(body),
            )
            .await;
        expect(&a, 400, query);
    }

    // ---- 404
    let not_found: &[(&str, &str, &str)] = &[
        ("GET", "/v1/gyros/{serial}", "/v1/gyros/NOPE"),
        (
            "GET",
            "/v1/gyros/{serial}/coefficients",
            "/v1/gyros/NOPE/coefficients",
        ),
        (
            "GET",
            "/v1/gyros/{serial}/coefficients",
            "/v1/gyros/SN1/coefficients?axis=q",
        ),
        (
            "GET",
            "/v1/gyros/{serial}/forecast",
            "/v1/gyros/NOPE/forecast",
        ),
        (
            "POST",
            "/v1/gyros/{serial}/reanalyze",
            "/v1/gyros/NOPE/reanalyze",
        ),
        (
            "GET",
            "/v1/runs/{id}",
            &format!("/v1/runs/{}", batch_runs[1]),
        ),
        ("DELETE", "/v1/runs/{id}", "/v1/runs/999999"),
        ("GET", "/v1/runs/{id}/analysis", "/v1/runs/999999/analysis"),
        ("GET", "/v1/jobs/{id}", "/v1/jobs/999999"),
        ("POST", "/v1/jobs/{id}/cancel", "/v1/jobs/999999/cancel"),
        ("GET", "/v1/batches/{id}", "/v1/batches/999999"),
    ];
    for (method, template, url) in not_found {
        let a = c.send(method, template, url, |r| r).await;
        expect(&a, 404, url);
    }

    // ---- 415 and 422
    for media in [None, Some("application/json")] {
        let a = c
            .send("POST", UPLOAD, &url, |r| {
                let r = r.body("{}");
                match media {
                    Some(m) => r.header(CONTENT_TYPE, m),
                    None => r,
                }
            })
            .await;
        expect(&a, 415, &format!("{media:?}"));
    }
    let bad_data: &[&[u8]] = &[b"", b"x,y\n1,2\nthree,4\n", b"x\n1\n2\n3\n"];
    for body in bad_data {
        let body = body.to_vec();
        let a = c
            .send("POST", UPLOAD, &url, |r| {
                r.header(CONTENT_TYPE, "text/csv").body(body)
            })
            .await;
        expect(&a, 422, "bad recording");
    }
    let a = c
        .send("POST", UPLOAD, &url, |r| {
            r.header(CONTENT_TYPE, "multipart/form-data; boundary=XYZ")
                .body("--XYZ--\r\n")
        })
        .await;
    expect(&a, 422, "empty multipart");
    expect(
        &c.get(fc, "/v1/gyros/SN1/forecast?coef=N&holdout=1").await,
        400,
        "holdout of one",
    );

    // Every route was exercised.
    let missing: Vec<_> = router_routes()
        .into_iter()
        .filter(|r| !c.seen.contains_key(r))
        .collect();
    assert!(missing.is_empty(), "routes never called: {missing:?}");
    app.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn too_large_uploads_are_413_problems() {
    let app = common::spawn_app_in(tempfile::tempdir().unwrap(), |c| c.max_body_bytes = 1000).await;
    let mut c = Client::new(&app);
    let body = "x\n".to_string() + &"0.001\n".repeat(2000);
    let url = format!("/v1/gyros/SN1/runs?{UPLOAD_QUERY}");
    let a = c
        .send("POST", UPLOAD, &url, |r| {
            r.header(CONTENT_TYPE, "text/csv").body(body)
        })
        .await;
    expect(&a, 413, "too large");
    app.stop().await;
}

#[test]
fn the_checker_rejects_what_the_spec_forbids() {
    let fails = |f: fn()| std::panic::catch_unwind(f).is_err();
    // A job without most of its fields.
    assert!(fails(|| openapi::check_response(
        "GET",
        "/v1/jobs/{id}",
        200,
        &json!({"id": 1})
    )));
    // A status the operation does not document.
    assert!(fails(|| openapi::check_response(
        "GET",
        "/healthz",
        404,
        &json!({})
    )));
    // A problem with the wrong status member.
    assert!(fails(|| openapi::check_response(
        "GET",
        "/v1/jobs/{id}",
        404,
        &json!({"type": "/problems/not-found", "title": "Not found", "status": 400, "detail": "x"})
    )));
    // A time that is not RFC 3339 (formats are checked).
    assert!(fails(|| openapi::check_response(
        "GET",
        "/v1/gyros",
        200,
        &json!({"gyros": [{"serial": "A", "runs": 0, "created_at": "yesterday", "last_run_started_at": null}]})
    )));
    // An undocumented route.
    assert!(fails(|| openapi::check_response(
        "PUT",
        "/v1/jobs/{id}",
        200,
        &json!({})
    )));
    // And a good answer passes.
    openapi::check_response(
        "GET",
        "/v1/gyros",
        200,
        &json!({"gyros": [{"serial": "A", "runs": 0, "created_at": "2026-01-02T03:04:05Z", "last_run_started_at": null}]}),
    );
    openapi::check_response(
        "GET",
        "/v1/jobs/{id}",
        404,
        &json!({"type": "/problems/not-found", "title": "Not found", "status": 404, "detail": "no job 7"}),
    );
}

/// Answers outside the documented operations (unknown path, wrong method)
/// are RFC 9457 problems too.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn unrouted_requests_are_problems() {
    let app = common::spawn_app().await;
    for (method, url, status) in [
        ("GET", "/nope", 404),
        ("GET", "/v1/gyros/SN1/runs", 405),
        ("PUT", "/v1/jobs/1", 405),
    ] {
        let resp = app
            .client
            .request(
                reqwest::Method::from_bytes(method.as_bytes()).unwrap(),
                app.url(url),
            )
            .send()
            .await
            .unwrap();
        assert_eq!(resp.status().as_u16(), status, "{method} {url}");
        assert_eq!(
            resp.headers().get(CONTENT_TYPE).unwrap(),
            "application/problem+json"
        );
        let body: Value = resp.json().await.unwrap();
        openapi::check_schema("Problem", &body);
        assert_eq!(body["status"], status);
    }
    app.stop().await;
}

/// A path segment that is not UTF-8 once percent-decoded is rejected by
/// axum's `Path<String>` extractor before the handler runs, with a
/// `text/plain` body instead of a problem (src/http/*.rs take
/// `Path<String>` directly).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn undecodable_path_segments_are_problems() {
    let app = common::spawn_app().await;
    let mut c = Client::new(&app);
    expect(
        &c.get("/v1/gyros/{serial}", "/v1/gyros/%FF").await,
        400,
        "serial %FF",
    );
    expect(&c.get("/v1/runs/{id}", "/v1/runs/%FF").await, 400, "id %FF");
    app.stop().await;
}

/// The parts of a multipart upload share `started_at`, so their frames
/// have the same times; `Store::latest_frames` (src/storage/frames.rs)
/// then returns one latest frame per run rather than per axis, and
/// `GET /v1/gyros/{serial}` lists each axis several times.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn gyro_detail_lists_each_axis_once() {
    let app = common::spawn_app().await;
    let dir = app.dir.path().to_path_buf();
    let mut form = reqwest::multipart::Form::new();
    for seed in ["1", "2"] {
        let path = common::simulate(
            &dir,
            &format!("run{seed}.csv"),
            &[
                "--rate",
                "100",
                "--duration-s",
                "120",
                "--axes",
                "x,y",
                "--n",
                "0.1",
                "--input",
                "rate",
                "--unit",
                "deg/s",
                "--seed",
                seed,
            ],
        );
        form = form.part(
            seed.to_string(),
            reqwest::multipart::Part::bytes(std::fs::read(path).unwrap())
                .mime_str("text/csv")
                .unwrap(),
        );
    }
    let mut c = Client::new(&app);
    let batch = c
        .send(
            "POST",
            UPLOAD,
            &format!("/v1/gyros/SN1/runs?{UPLOAD_QUERY}"),
            |r| r.multipart(form),
        )
        .await;
    expect(&batch, 202, "multipart upload");
    for j in batch.body["jobs"].as_array().unwrap() {
        common::wait_job(&app, j["id"].as_i64().unwrap(), Duration::from_secs(120)).await;
    }
    let gyro = c.get("/v1/gyros/{serial}", "/v1/gyros/SN1").await;
    let axes: Vec<&str> = gyro.body["axes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a["axis"].as_str().unwrap())
        .collect();
    assert_eq!(axes, ["x", "y"], "{}", gyro.body);
    app.stop().await;
}
