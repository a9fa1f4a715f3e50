//! Bearer-key authentication and role checks, in front of every route.
//! Keys are required once any key exists (revoked ones count, so revoking
//! the last key does not open the server) and always when the server
//! listens on a non-loopback address. `/healthz`, `/readyz` and the API
//! description stay open. A request that passes carries its [`Caller`] in
//! its extensions, for handlers that show more to admins. While no key
//! exists, a read is answered as the existence of keys is checked, not
//! after, and goes out only if none does.

use axum::body::Body;
use axum::extract::{Request, State};
use axum::http::{HeaderValue, Method, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use std::sync::atomic::Ordering;

use super::caller::Caller;
use super::problem::ApiError;
use super::state::AppState;
use crate::auth::{PresentedKey, Role};

use super::body::DRAIN_TIME;

pub async fn require_key(State(state): State<AppState>, mut req: Request, next: Next) -> Response {
    if super::routes::is_open_path(req.uri().path()) {
        return next.run(req).await;
    }
    if keyless_so_far(&state) && matches!(*req.method(), Method::GET | Method::HEAD) {
        return read_while_checking(state, req, next).await;
    }
    let needed = Role::needed_for(req.method());
    // Only the parts the check needs: a request body is not Sync, so the
    // request itself cannot be held across an await.
    let method = req.method().clone();
    let path = req.uri().path().to_string();
    let authorization = req.headers().get(header::AUTHORIZATION).cloned();
    match check(&state, authorization, needed, &method, &path).await {
        Ok(role) => {
            req.extensions_mut().insert(Caller { role });
            next.run(req).await
        }
        Err(e) => {
            // Let a client that is still sending (an upload) finish, within
            // bounds, so it reads the 401/403 instead of a broken pipe.
            super::body::drain_for(req.into_body(), DRAIN_TIME).await;
            e.into_response()
        }
    }
}

/// True while this node has seen no key and listens on loopback only.
fn keyless_so_far(state: &AppState) -> bool {
    !state.auth.always && !state.auth.keys_exist.load(Ordering::Relaxed)
}

/// A read in keyless mode: answered while the store is asked whether a
/// key now exists, rather than after, so that the check adds no round
/// trip to the database. The answer goes out only if no key exists (the
/// count starts after the request arrived, so a key made before it is
/// seen); otherwise the request is checked against the keys and, if it
/// passes, answered again as its caller.
async fn read_while_checking(state: AppState, req: Request, next: Next) -> Response {
    let mut again = Request::new(Body::empty());
    *again.method_mut() = req.method().clone();
    *again.uri_mut() = req.uri().clone();
    *again.version_mut() = req.version();
    *again.headers_mut() = req.headers().clone();
    *again.extensions_mut() = req.extensions().clone();
    let mut req = req;
    req.extensions_mut().insert(Caller { role: None });
    let (count, answer) = tokio::join!(state.store.key_count(), next.clone().run(req));
    match count {
        Ok(0) => return answer,
        Ok(_) => state.auth.keys_exist.store(true, Ordering::Relaxed),
        Err(e) => return ApiError::from(e).into_response(),
    }
    drop(answer);
    let authorization = again.headers().get(header::AUTHORIZATION).cloned();
    let method = again.method().clone();
    let path = again.uri().path().to_string();
    match check(
        &state,
        authorization,
        Role::needed_for(&method),
        &method,
        &path,
    )
    .await
    {
        Ok(role) => {
            again.extensions_mut().insert(Caller { role });
            next.run(again).await
        }
        Err(e) => e.into_response(),
    }
}

/// The caller's role when the request may go on; `None` in keyless mode.
async fn check(
    state: &AppState,
    authorization: Option<HeaderValue>,
    needed: Role,
    method: &Method,
    path: &str,
) -> Result<Option<Role>, ApiError> {
    if keyless_so_far(state) {
        if state.store.key_count().await? == 0 {
            return Ok(None);
        }
        state.auth.keys_exist.store(true, Ordering::Relaxed);
    }
    let header = authorization.ok_or_else(|| {
        ApiError::Unauthorized(
            "this server requires an API key: send Authorization: Bearer <key> \
                 (an operator makes one with `gyrocast keys create`)"
                .into(),
        )
    })?;
    let token = header
        .to_str()
        .ok()
        .and_then(|h| {
            let (scheme, token) = h.split_once(' ')?;
            scheme.eq_ignore_ascii_case("bearer").then(|| token.trim())
        })
        .ok_or_else(|| {
            ApiError::Unauthorized("the Authorization header must be `Bearer <key>`".into())
        })?;
    let presented = PresentedKey::parse(token)
        .map_err(|e| ApiError::Unauthorized(format!("the bearer token is {e}")))?;
    let stored = state
        .store
        .key(presented.id)
        .await?
        .filter(|k| presented.matches(&k.sha256))
        .ok_or_else(|| ApiError::Unauthorized("the key is not known to this server".into()))?;
    if stored.revoked {
        return Err(ApiError::Unauthorized("the key was revoked".into()));
    }
    if !stored.role.allows(needed) {
        return Err(ApiError::Forbidden(format!(
            "this key has role {}; {} {} needs role {needed}",
            stored.role, method, path
        )));
    }
    Ok(Some(stored.role))
}
