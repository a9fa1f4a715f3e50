//! Writers of one process take turns before they take a connection: a
//! burst of concurrent uploads is stored whole, on both backends, and on
//! PostgreSQL it holds one write connection instead of one per upload
//! (each extra one a server process forked mid-burst, and a connection
//! other writes could not have).

mod common;

use gyrocast::job::JobParams;
use gyrocast::recording::{Format, InputKind, Signal, Unit};
use gyrocast::storage::{NewRun, Store, UploadOutcome};

const UPLOADS: usize = 8;

/// Upload `i` of the burst: 2 000 samples of one axis at 100 Hz.
fn run(i: usize) -> NewRun {
    let n = 2_000;
    NewRun {
        serial: format!("BURST-{i}"),
        sha256: format!("{i:064x}"),
        idempotency_key: None,
        label: None,
        sample_rate_hz: 100.0,
        n_samples: n as i64,
        axes: vec!["x".into()],
        input_kind: InputKind::Rate,
        unit: Unit::DegPerS,
        format: Format::F64le,
        scale: 1.0,
        signal: Signal::RateDph,
        samples: (0..n).flat_map(|k| (k as f64).to_le_bytes()).collect(),
        body_bytes: (n * 8) as i64,
        started_us: 1_767_225_600_000_000 + i as i64,
        callback_url: None,
    }
}

/// Stores the burst at once and checks every upload made its run and job.
async fn store_burst(store: &Store) {
    let params = JobParams::frames_of(20.0);
    let tasks: Vec<_> = (0..UPLOADS)
        .map(|i| {
            let store = store.clone();
            let params = params.clone();
            tokio::spawn(async move { store.insert_upload(&run(i), &params, 3, 1_000).await })
        })
        .collect();
    for (i, task) in tasks.into_iter().enumerate() {
        match task.await.expect("the upload task") {
            Ok(UploadOutcome::Created { run, .. }) => assert_eq!(run.serial, format!("BURST-{i}")),
            other => panic!("upload {i}: {other:?}"),
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_burst_of_uploads_is_stored_whole_on_sqlite() {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&format!("sqlite://{}", dir.path().join("w.db").display()))
        .await
        .unwrap();
    store_burst(&store).await;
    assert_eq!(store.gyros().await.unwrap().len(), UPLOADS);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_burst_of_uploads_holds_one_write_connection_on_postgres() {
    let Some(pg) = common::postgres::server() else {
        return;
    };
    let url = pg.fresh_database();
    let store = Store::open(&url).await.unwrap();
    store_burst(&store).await;
    assert_eq!(store.gyros().await.unwrap().len(), UPLOADS);
    // The read pool keeps its 8 open; the write pool opened 2 at start and
    // at most one more for the burst; psql's own connection is the last.
    // Had each upload waited for the database's lock on a connection of
    // its own, the write pool would hold 8.
    let connections: usize = pg
        .psql(
            &url,
            "SELECT count(*) FROM pg_stat_activity WHERE datname = current_database()",
        )
        .parse()
        .unwrap();
    assert!(
        connections <= 8 + 3 + 1,
        "{connections} connections to the database after the burst"
    );
    store.close().await;
}
