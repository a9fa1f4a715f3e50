//! CSV downloads of the coefficient history, the fleet ranking and a run's
//! analysis: the same numbers as the JSON answers, one row per point, and
//! a cache that never answers one representation with the other.

mod common;

use common::TestApp;
use common::sim::INCREMENT_Q;
use reqwest::StatusCode;
use serde_json::Value;

/// Parses RFC 4180 text (quoted fields, doubled quotes, CRLF or LF rows).
fn parse_csv(text: &str) -> Vec<Vec<String>> {
    let mut rows = Vec::new();
    let mut row = Vec::new();
    let mut field = String::new();
    let mut quoted = false;
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (true, '"') if chars.peek() == Some(&'"') => {
                chars.next();
                field.push('"');
            }
            (true, '"') => quoted = false,
            (true, c) => field.push(c),
            (false, '"') => quoted = true,
            (false, ',') => row.push(std::mem::take(&mut field)),
            (false, '\r') => {}
            (false, '\n') => {
                row.push(std::mem::take(&mut field));
                rows.push(std::mem::take(&mut row));
            }
            (false, c) => field.push(c),
        }
    }
    assert!(
        field.is_empty() && row.is_empty(),
        "CSV does not end in a line end"
    );
    rows
}

/// Header and rows as maps from column name to field.
fn records(text: &str) -> (Vec<String>, Vec<std::collections::HashMap<String, String>>) {
    let mut rows = parse_csv(text);
    assert!(!rows.is_empty(), "no header row");
    let header = rows.remove(0);
    let maps = rows
        .into_iter()
        .map(|r| {
            assert_eq!(r.len(), header.len(), "ragged row {r:?}");
            header.iter().cloned().zip(r).collect()
        })
        .collect();
    (header, maps)
}

fn same_number(csv: &str, json: &Value, what: &str) {
    match json.as_f64() {
        None => assert!(
            json.is_null() && csv.is_empty(),
            "{what}: {csv:?} vs {json}"
        ),
        Some(j) => {
            let c: f64 = csv
                .parse()
                .unwrap_or_else(|_| panic!("{what}: {csv:?} is not a number"));
            assert!(
                c == j || (c - j).abs() <= 1e-12 * c.abs().max(j.abs()),
                "{what}: CSV {c} vs JSON {j}"
            );
        }
    }
}

async fn get_json(app: &TestApp, route: &str, path: &str, accept: Option<&str>) -> Value {
    let mut req = app.client.get(app.url(path));
    if let Some(a) = accept {
        req = req.header("accept", a);
    }
    let resp = req.send().await.expect("GET");
    let status = resp.status();
    let ct = resp
        .headers()
        .get("content-type")
        .and_then(|v| v.to_str().ok())
        .map(str::to_string);
    assert_eq!(status, StatusCode::OK, "GET {path}");
    common::openapi::check_content_type("GET", route, 200, ct.as_deref());
    assert!(ct.unwrap_or_default().starts_with("application/json"));
    let body: Value = resp.json().await.expect("JSON");
    common::openapi::check_response("GET", route, 200, &body);
    body
}

/// A CSV answer: checks its headers, returns header names and rows.
async fn get_csv(
    app: &TestApp,
    route: &str,
    path: &str,
    accept: &str,
    filename: &str,
) -> (Vec<String>, Vec<std::collections::HashMap<String, String>>) {
    let resp = app
        .client
        .get(app.url(path))
        .header("accept", accept)
        .send()
        .await
        .expect("GET");
    assert_eq!(resp.status(), StatusCode::OK, "GET {path}");
    let h = resp.headers().clone();
    let ct = h.get("content-type").and_then(|v| v.to_str().ok());
    common::openapi::check_content_type("GET", route, 200, ct);
    assert_eq!(ct, Some("text/csv; charset=utf-8"));
    assert_eq!(
        h.get("content-disposition").and_then(|v| v.to_str().ok()),
        Some(format!("attachment; filename=\"{filename}\"").as_str())
    );
    assert_eq!(h.get("vary").and_then(|v| v.to_str().ok()), Some("accept"));
    records(&resp.text().await.expect("body"))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn csv_exports_carry_the_json_numbers() {
    let app = common::spawn_app().await;
    let files = tempfile::tempdir().unwrap();
    let body = common::sim::simulated(
        files.path(),
        "r.csv",
        &[
            "--rate",
            "500",
            "--duration-s",
            "120",
            "--axes",
            "x,y",
            "--input",
            "increment",
            "--unit",
            "arcsec",
            "--q",
            "0.5",
            "--n",
            "0.01",
            "--b",
            "0.005",
            "--drift",
            "N=linear:0.03",
            "--seed",
            "5",
        ],
    );
    let answer = common::api::upload_and_wait(&app, "SN-7", INCREMENT_Q, "text/csv", body).await;
    let run_id = answer["run"]["id"].as_i64().unwrap();

    // History: JSON first (cached), then CSV of the same path and query.
    let route = "/v1/gyros/{serial}/coefficients";
    for (query, filename, unit) in [
        (
            "?axis=y&coef=N",
            "SN-7_coefficients_y_N.csv",
            "deg_per_sqrt_h",
        ),
        ("", "SN-7_coefficients_N.csv", "deg_per_sqrt_h"),
        ("?coef=Q", "SN-7_coefficients_Q.csv", "arcsec"),
    ] {
        let p = format!("/v1/gyros/SN-7/coefficients{query}");
        let json = get_json(&app, route, &p, None).await;
        let (header, rows) = get_csv(&app, route, &p, "text/csv", filename).await;
        let value_col = format!("value_{unit}");
        let se_col = format!("std_error_{unit}");
        assert_eq!(
            header,
            ["t", value_col.as_str(), se_col.as_str(), "run_id", "frame"]
        );
        let points = json["points"].as_array().unwrap();
        assert_eq!(rows.len(), points.len());
        assert_eq!(rows.len(), 6);
        for (r, p) in rows.iter().zip(points) {
            assert_eq!(r["t"], p["t"].as_str().unwrap());
            same_number(&r[&value_col], &p["value"], "value");
            // Frames keep their standard errors.
            same_number(&r[&se_col], &p["std_error"], "std_error");
            assert_eq!(r["run_id"], p["run_id"].to_string());
            assert_eq!(r["frame"], p["frame"].to_string());
        }
        // The cache keeps both: JSON again is JSON, `*/*` too.
        assert_eq!(get_json(&app, route, &p, Some("*/*")).await, json);
        assert_eq!(
            get_json(&app, route, &p, Some("text/csv;q=0.5, application/json")).await,
            json
        );
    }

    // Fleet.
    let route = "/v1/fleet";
    let p = "/v1/fleet?coef=N&threshold=0.02";
    let json = get_json(&app, route, p, None).await;
    let (header, rows) = get_csv(&app, route, p, "text/csv, */*;q=0.1", "fleet_N_auto.csv").await;
    assert_eq!(
        header,
        [
            "serial",
            "axis",
            "latest_deg_per_sqrt_h",
            "forecast_at_horizon_deg_per_sqrt_h",
            "grade",
            "trend_a",
            "first_step_over_threshold",
            "risk",
            "p_exceed",
            "chosen_model"
        ]
    );
    let jrows = json["rows"].as_array().unwrap();
    assert_eq!(rows.len(), jrows.len());
    assert_eq!(rows.len(), 2);
    for (r, j) in rows.iter().zip(jrows) {
        assert_eq!(r["serial"], j["serial"].as_str().unwrap());
        assert_eq!(r["axis"], j["axis"].as_str().unwrap());
        same_number(&r["latest_deg_per_sqrt_h"], &j["latest"], "latest");
        same_number(
            &r["forecast_at_horizon_deg_per_sqrt_h"],
            &j["forecast_at_horizon"],
            "forecast_at_horizon",
        );
        same_number(&r["grade"], &j["grade"], "grade");
        same_number(&r["trend_a"], &j["trend_a"], "trend_a");
        same_number(
            &r["first_step_over_threshold"],
            &j["first_step_over_threshold"],
            "first_step_over_threshold",
        );
        same_number(&r["risk"], &j["risk"], "risk");
        same_number(&r["p_exceed"], &j["p_exceed"], "p_exceed");
        // The default model is auto, and every row says what it chose.
        let chosen = j["chosen_model"].as_str().unwrap();
        assert!(
            ["mean", "linear", "shift", "classic", "improved"].contains(&chosen),
            "{j}"
        );
        assert_eq!(r["chosen_model"], chosen);
    }

    // Analysis: one row per frame and axis, timed like the history.
    let route = "/v1/runs/{id}/analysis";
    let p = format!("/v1/runs/{run_id}/analysis");
    let json = get_json(&app, route, &p, Some("application/json")).await;
    let filename = format!("run-{run_id}-analysis.csv");
    let (header, rows) = get_csv(&app, route, &p, "text/csv", &filename).await;
    let coef_cols = [
        ("Q", "Q_arcsec"),
        ("N", "N_deg_per_sqrt_h"),
        ("B", "B_deg_per_h"),
        ("K", "K_deg_per_h_per_sqrt_h"),
        ("R", "R_deg_per_h2"),
    ];
    let mut expected_header = vec!["axis", "frame", "start_s", "end_s", "t"];
    expected_header.extend(coef_cols.iter().map(|(_, c)| *c));
    assert_eq!(header, expected_header);
    let mut want = Vec::new();
    for axis in json["axes"].as_array().unwrap() {
        for f in axis["frames"].as_array().unwrap() {
            want.push((axis["name"].as_str().unwrap().to_string(), f.clone()));
        }
    }
    assert_eq!(rows.len(), want.len());
    assert_eq!(rows.len(), 12);
    let history = get_json(
        &app,
        "/v1/gyros/{serial}/coefficients",
        "/v1/gyros/SN-7/coefficients?axis=y",
        None,
    )
    .await;
    let y_times: Vec<&str> = history["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["t"].as_str().unwrap())
        .collect();
    let mut y_seen = Vec::new();
    for (r, (axis, f)) in rows.iter().zip(&want) {
        assert_eq!(&r["axis"], axis);
        assert_eq!(r["frame"], f["index"].to_string());
        same_number(&r["start_s"], &f["start_s"], "start_s");
        same_number(&r["end_s"], &f["end_s"], "end_s");
        for (name, col) in coef_cols {
            same_number(&r[col], &f["coefficients"][name], col);
        }
        if axis == "y" {
            y_seen.push(r["t"].clone());
        }
    }
    assert_eq!(y_seen, y_times);
    app.stop().await;
}
