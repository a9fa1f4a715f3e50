//! The route table: every endpoint once, with its method, path, handler
//! and whether it needs a key. The router is built from it, the key check
//! reads its open paths from it, and the contract test compares it with
//! openapi.yaml.

use std::sync::LazyLock;

use axum::http::Method;
use axum::routing::{MethodRouter, on};

use super::state::AppState;
use super::{batches, charts, dashboard, fleet, gyros, jobs, ops, runs, uploads};

/// Who may call an endpoint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    /// Anyone: liveness, readiness, the API description and the
    /// dashboard's static files, which hold no data.
    Open,
    /// A key of the role the method needs (when keys are in force).
    Key,
}

/// How an endpoint reads its body.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BodyKind {
    /// No body, or a small one, within the short request deadline.
    Small,
    /// A recording streamed in: a long deadline, a short one between
    /// chunks, and the upload's own size limit.
    Upload,
}

/// One endpoint.
pub struct Endpoint {
    pub method: Method,
    /// The path as openapi.yaml writes it.
    pub path: &'static str,
    pub access: Access,
    pub body: BodyKind,
    pub handler: MethodRouter<AppState>,
}

fn endpoint(
    method: Method,
    path: &'static str,
    access: Access,
    handler: MethodRouter<AppState>,
) -> Endpoint {
    Endpoint {
        method,
        path,
        access,
        body: BodyKind::Small,
        handler,
    }
}

/// Every endpoint of the API.
pub fn route_table() -> Vec<Endpoint> {
    use Access::{Key, Open};
    use axum::routing::MethodFilter as F;
    let get = |path, access, h: MethodRouter<AppState>| endpoint(Method::GET, path, access, h);
    vec![
        get("/", Open, on(F::GET, dashboard::index)),
        get("/dashboard/app.js", Open, on(F::GET, dashboard::app_js)),
        get("/dashboard/app.css", Open, on(F::GET, dashboard::app_css)),
        get("/healthz", Open, on(F::GET, ops::healthz)),
        get("/readyz", Open, on(F::GET, ops::readyz)),
        get("/metrics", Key, on(F::GET, ops::metrics)),
        get("/openapi.yaml", Open, on(F::GET, ops::openapi)),
        get("/v1/gyros", Key, on(F::GET, gyros::list)),
        get("/v1/gyros/{serial}", Key, on(F::GET, gyros::get)),
        Endpoint {
            method: Method::POST,
            path: "/v1/gyros/{serial}/runs",
            access: Key,
            body: BodyKind::Upload,
            handler: on(F::POST, uploads::upload),
        },
        get(
            "/v1/gyros/{serial}/coefficients",
            Key,
            on(F::GET, gyros::coefficients),
        ),
        get(
            "/v1/gyros/{serial}/forecast",
            Key,
            on(F::GET, gyros::forecast),
        ),
        get(
            "/v1/gyros/{serial}/forecast.svg",
            Key,
            on(F::GET, charts::forecast),
        ),
        endpoint(
            Method::POST,
            "/v1/gyros/{serial}/reanalyze",
            Key,
            on(F::POST, gyros::reanalyze),
        ),
        endpoint(
            Method::POST,
            "/v1/reanalyze-outdated",
            Key,
            on(F::POST, gyros::reanalyze_outdated),
        ),
        get("/v1/runs/{id}", Key, on(F::GET, runs::get)),
        endpoint(
            Method::DELETE,
            "/v1/runs/{id}",
            Key,
            on(F::DELETE, runs::delete),
        ),
        get("/v1/runs/{id}/analysis", Key, on(F::GET, runs::analysis)),
        get(
            "/v1/runs/{id}/allan.csv",
            Key,
            on(F::GET, runs::allan_table),
        ),
        get("/v1/runs/{id}/imu.yaml", Key, on(F::GET, runs::kalibr_yaml)),
        get("/v1/runs/{id}/allan.svg", Key, on(F::GET, charts::allan)),
        get("/v1/runs/{id}/frames.svg", Key, on(F::GET, charts::frames)),
        get("/v1/jobs", Key, on(F::GET, jobs::list)),
        get("/v1/jobs/{id}", Key, on(F::GET, jobs::get)),
        endpoint(
            Method::POST,
            "/v1/jobs/{id}/cancel",
            Key,
            on(F::POST, jobs::cancel),
        ),
        get("/v1/batches/{id}", Key, on(F::GET, batches::get)),
        get("/v1/fleet", Key, on(F::GET, fleet::fleet)),
    ]
}

/// True when `path` (as requested) is an open endpoint's, for any method:
/// a wrong method there gets a 405, not a 401.
pub fn is_open_path(path: &str) -> bool {
    open_paths().any(|p| p == path)
}

/// The open endpoints' paths, read once from the table. They have no
/// parameters, so a requested path matches one exactly or not at all.
fn open_paths() -> impl Iterator<Item = &'static str> {
    static OPEN: LazyLock<Vec<&'static str>> = LazyLock::new(|| {
        route_table()
            .into_iter()
            .filter(|e| e.access == Access::Open)
            .map(|e| e.path)
            .collect()
    });
    OPEN.iter().copied()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_open_paths_are_the_tables_open_endpoints() {
        let open: Vec<&str> = open_paths().collect();
        assert_eq!(
            open,
            [
                "/",
                "/dashboard/app.js",
                "/dashboard/app.css",
                "/healthz",
                "/readyz",
                "/openapi.yaml"
            ]
        );
        assert!(open.iter().all(|p| !p.contains('{')));
        assert!(is_open_path("/healthz"));
        assert!(!is_open_path("/v1/fleet"));
        assert!(!is_open_path("/dashboard/../v1/fleet"));
        assert!(!is_open_path("/healthz/"));
    }

    #[test]
    fn every_endpoint_is_listed_once() {
        let mut seen = std::collections::BTreeSet::new();
        for e in route_table() {
            assert!(
                seen.insert((e.method.to_string(), e.path)),
                "{} {}",
                e.method,
                e.path
            );
        }
    }
}
