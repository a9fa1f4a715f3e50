//! The webhook policy at upload: in front of `POST /v1/gyros/{serial}/runs`,
//! a `callback_url` whose target the policy refuses is answered 400
//! naming the rule, before any of the body is read or stored. An address
//! literal or a `localhost` name is judged as written; any other name is
//! resolved (briefly) and refused when every address it has is refused.
//! A name that does not resolve now is accepted: the sender judges the
//! addresses again at every connection. The form of the URL (scheme,
//! credentials, length) is the upload handler's check.

use std::time::Duration;

use axum::extract::{Request, State};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use super::body::DRAIN_TIME;
use super::problem::ApiError;
use super::state::AppState;
use crate::webhook::{self, Route, WebhookPolicy};

/// How long an upload waits for the DNS answer about its callback host.
const RESOLVE_TIMEOUT: Duration = Duration::from_secs(2);

pub async fn check_callback_url(
    State(state): State<AppState>,
    req: Request,
    next: Next,
) -> Response {
    let urls: Vec<String> = form_urlencoded::parse(req.uri().query().unwrap_or("").as_bytes())
        .filter(|(k, _)| k == "callback_url")
        .map(|(_, v)| v.into_owned())
        .collect();
    for url in urls {
        if let Err(why) = admit(&state.limits.webhook_policy, &url).await {
            // Let an uploading client finish sending, so it reads the 400.
            super::body::drain_for(req.into_body(), DRAIN_TIME).await;
            return ApiError::param("callback_url", why).into_response();
        }
    }
    next.run(req).await
}

/// `Err` with the refusal's text when the policy refuses `text`'s target.
async fn admit(policy: &WebhookPolicy, text: &str) -> Result<(), String> {
    let Ok(url) = webhook::validate_callback_url(text) else {
        return Ok(());
    };
    let route = policy.check_url(&url).map_err(|r| r.to_string())?;
    if let (Route::Checked, Some(url::Host::Domain(name))) = (route, url.host()) {
        let port = url.port_or_known_default().unwrap_or(80);
        let lookup = tokio::net::lookup_host((name, port));
        if let Ok(Ok(addrs)) = tokio::time::timeout(RESOLVE_TIMEOUT, lookup).await {
            policy
                .filter_resolved(name, addrs)
                .map_err(|r| r.to_string())?;
        }
    }
    Ok(())
}
