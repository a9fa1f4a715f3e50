//! `gyrocast upload` against the real binary serving a temporary database:
//! a streamed upload followed to its job's end, a refused parameter shown
//! with the server's problem detail, and API keys.

mod common;

use std::path::Path;
use std::process::{Command, Output};

use common::ServerProcess;
use serde_json::Value;

fn gyrocast(args: &[&str], env_key: Option<&str>) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_gyrocast"));
    cmd.args(args)
        .env_remove("GYROCAST_KEY")
        .env_remove("GYROCAST_SERVER");
    if let Some(k) = env_key {
        cmd.env("GYROCAST_KEY", k);
    }
    cmd.output().expect("gyrocast runs")
}

fn recording(dir: &Path) -> String {
    common::simulate(
        dir,
        "run.csv",
        &[
            "--rate",
            "200",
            "--duration-s",
            "60",
            "--axes",
            "x",
            "--input",
            "increment",
            "--unit",
            "arcsec",
            "--n",
            "0.01",
            "--seed",
            "3",
        ],
    )
    .display()
    .to_string()
}

fn upload_args<'a>(file: &'a str, server: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "upload",
        file,
        "--serial",
        "SN-UP",
        "--server",
        server,
        "--rate",
        "200",
        "--input",
        "increment",
        "--unit",
        "arcsec",
        "--frame-s",
        "10",
    ];
    args.extend_from_slice(extra);
    args
}

/// The JSON documents printed one after another on stdout.
fn json_documents(stdout: &[u8]) -> Vec<Value> {
    serde_json::Deserializer::from_slice(stdout)
        .into_iter::<Value>()
        .collect::<Result<_, _>>()
        .expect("stdout is JSON")
}

#[test]
fn upload_waits_for_the_job_and_shows_server_errors() {
    let dir = tempfile::tempdir().unwrap();
    let file = recording(dir.path());
    let server = ServerProcess::start(&dir.path().join("t.db"), &["--workers", "1"]);
    let base = server.base.clone();

    let out = gyrocast(
        &upload_args(&file, &base, &["--label", "bench 3", "--wait"]),
        None,
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "upload --wait: {stderr}");
    assert!(
        !stderr.contains('\r') && !stderr.contains('\u{1b}'),
        "bar on a pipe: {stderr:?}"
    );
    let docs = json_documents(&out.stdout);
    assert_eq!(docs.len(), 1, "the upload answer, with the final job");
    assert_eq!(docs[0]["run"]["serial"], "SN-UP");
    assert_eq!(docs[0]["run"]["label"], "bench 3");
    assert_eq!(docs[0]["run"]["frame_s"], 10.0);
    let job = &docs[0]["job"];
    assert_eq!(job["status"], "succeeded", "{job}");
    assert_eq!(job["run_id"], docs[0]["run"]["id"]);
    assert_eq!(job["progress"], 1.0);
    // The run as it is once its job succeeded.
    assert_eq!(docs[0]["run"]["analysed"], true, "{}", docs[0]["run"]);

    // Without --wait: only the answer (here the stored run, 200).
    let out = gyrocast(&upload_args(&file, &base, &[]), None);
    assert!(out.status.success());
    assert_eq!(json_documents(&out.stdout).len(), 1);

    // A parameter the server refuses: its problem detail, non-zero exit.
    let out = gyrocast(&upload_args(&file, &base, &["--scale", "zero"]), None);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.starts_with("error: parameter scale:") && stderr.contains("(HTTP 400)"),
        "{stderr}"
    );
    assert!(out.stdout.is_empty());

    // No server at all: a one-line transport error.
    drop(server);
    let out = gyrocast(&upload_args(&file, &base, &[]), None);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.starts_with("error: server:"), "{stderr}");
}

#[test]
fn upload_sends_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let file = recording(dir.path());
    let db = dir.path().join("k.db");
    let db_url = format!("sqlite://{}", db.display());
    let out = gyrocast(
        &["keys", "create", "--role", "write", "--db", &db_url],
        None,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let key = String::from_utf8(out.stdout).unwrap().trim().to_string();
    let server = ServerProcess::start(&db, &["--workers", "1"]);

    let out = gyrocast(&upload_args(&file, &server.base, &[]), None);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.starts_with("error: ") && stderr.contains("(HTTP 401)"),
        "{stderr}"
    );

    let out = gyrocast(
        &upload_args(&file, &server.base, &["--key", &key, "--wait"]),
        None,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(json_documents(&out.stdout)[0]["job"]["status"], "succeeded");

    // The key from the environment works too (the run exists now: 200).
    let out = gyrocast(&upload_args(&file, &server.base, &[]), Some(&key));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
