//! The throwaway PostgreSQL of `tests/common/postgres.rs`: one server per
//! test process, a fresh database per call. Without PostgreSQL here (and
//! without `GYROCAST_REQUIRE_POSTGRES=1`) both tests return early; the
//! harness printed `postgres tests skipped: <reason>`.

mod common;

use std::collections::HashSet;

#[test]
fn fresh_databases_exist_and_differ() {
    let Some(pg) = common::postgres::server() else {
        return;
    };
    let a = pg.fresh_database();
    let b = pg.fresh_database();
    assert_ne!(a, b);
    for url in [&a, &b] {
        let name = url.rsplit('/').next().expect("a database in the URL");
        assert!(name.starts_with("t_"), "{url}");
        assert_eq!(pg.psql(url, "SELECT current_database()"), name);
    }
}

#[test]
fn fresh_database_from_many_threads() {
    let Some(pg) = common::postgres::server() else {
        return;
    };
    let urls: Vec<String> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..6).map(|_| s.spawn(|| pg.fresh_database())).collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("fresh_database in a thread"))
            .collect()
    });
    let distinct: HashSet<&String> = urls.iter().collect();
    assert_eq!(distinct.len(), urls.len(), "{urls:?}");
    let admin = format!("{}/postgres", pg.base_url());
    for url in &urls {
        let name = url.rsplit('/').next().expect("a database in the URL");
        let found = pg.psql(
            &admin,
            &format!("SELECT count(*) FROM pg_database WHERE datname = '{name}'"),
        );
        assert_eq!(found, "1", "{url}");
    }
}
