//! The webhook policy at upload: a `callback_url` of `POST
//! /v1/gyros/{serial}/runs` whose target the policy refuses is answered 400
//! naming the rule, before any of the body is read or stored. An address
//! literal or a `localhost` name is judged as written; any other name is
//! resolved (briefly) and refused when every address it has is refused.
//! A name that does not resolve now is accepted: the sender judges the
//! addresses again at every connection. The form of the URL (scheme,
//! credentials, length) was checked with the upload's query.

use std::time::Duration;

use crate::webhook::{self, Route, WebhookPolicy};

/// How long an upload waits for the DNS answer about its callback host.
const RESOLVE_TIMEOUT: Duration = Duration::from_secs(2);

/// `Err` with the refusal's text when the policy refuses `text`'s target.
pub async fn admit(policy: &WebhookPolicy, text: &str) -> Result<(), String> {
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
