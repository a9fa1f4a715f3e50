//! The webhook sender: a task of its own, next to the job workers, with
//! its own HTTP clients, so a slow or dead receiver never holds up an
//! analysis. A dispatcher picks due deliveries from the database and
//! starts each as a task of its own: a POST of the signed body with a
//! timeout, its record, and the retry scheduled with exponential backoff
//! from the end of the attempt, until a 2xx answer or the last attempt.
//! Deliveries in flight are capped per target (`host:port`) and in all;
//! deliveries to a target at its cap are passed over in the query, so a
//! dead receiver slows only its own deliveries.
//!
//! Every attempt goes through the webhook policy: the URL's host is
//! judged before the POST (address literals never reach a resolver), and
//! a name is resolved by [`PolicyResolver`], which drops refused
//! addresses at connect time, so the DNS answer that counts is the one
//! connected to. A refusal fails the delivery at once, without retries.

use std::collections::HashMap;
use std::future::Future;
use std::io;
use std::net::SocketAddr;
use std::pin::Pin;
use std::sync::Arc;
use std::time::{Duration, Instant};

use reqwest::dns::{Addrs, Name, Resolve, Resolving};
use thiserror::Error;
use tokio::sync::watch;
use tokio::task::{self, JoinError, JoinSet};

use crate::storage::{AttemptOutcome, BusyDeliveries, DueDelivery, Store, now_us};
use crate::webhook::{self, Backoff, Refusal, Route, WebhookPolicy, class};

/// How deliveries are sent.
#[derive(Debug, Clone)]
pub struct DeliveryConfig {
    /// The HMAC key of `X-Gyrocast-Signature`.
    pub secret: Arc<String>,
    pub backoff: Backoff,
    /// Longest the dispatcher sleeps before looking for due deliveries
    /// again (it sleeps less when one is due sooner).
    pub poll: Duration,
    /// Deliveries in flight at once, in all.
    pub concurrency: usize,
    /// Deliveries in flight at once to one `host:port`.
    pub per_target: usize,
    pub senders: Senders,
    /// This process's name on the deliveries it claims.
    pub owner: String,
    /// How long a claim lasts: longer than any one attempt takes.
    pub lease: Duration,
}

#[derive(Debug, Error)]
pub enum DeliveryError {
    #[error("cannot build the webhook HTTP client: {0}")]
    Client(String),
}

type LookupFuture = Pin<Box<dyn Future<Output = io::Result<Vec<SocketAddr>>> + Send>>;
/// Name to addresses; the system resolver outside tests.
type Lookup = Arc<dyn Fn(String) -> LookupFuture + Send + Sync>;

fn system_lookup() -> Lookup {
    Arc::new(|name: String| {
        Box::pin(async move { Ok(tokio::net::lookup_host((name.as_str(), 0)).await?.collect()) })
    })
}

/// The DNS resolver of checked deliveries: resolves, then keeps only the
/// addresses the policy allows; when none is left the connection fails
/// with the [`Refusal`], which the sender finds in the error's causes.
pub struct PolicyResolver {
    policy: Arc<WebhookPolicy>,
    lookup: Lookup,
}

impl Resolve for PolicyResolver {
    fn resolve(&self, name: Name) -> Resolving {
        let policy = self.policy.clone();
        let lookup = self.lookup.clone();
        let name = name.as_str().to_string();
        Box::pin(async move {
            let addrs = lookup(name.clone()).await?;
            let kept = policy.filter_resolved(&name, addrs)?;
            if kept.is_empty() {
                let none = io::Error::new(io::ErrorKind::NotFound, format!("{name}: no addresses"));
                return Err(none.into());
            }
            Ok(Box::new(kept.into_iter()) as Addrs)
        })
    }
}

/// The HTTP clients of deliveries, both with rustls (webpki roots plus
/// the operator's extra CAs), a per-request timeout, no redirects and no
/// proxy (a proxy would connect where the policy cannot see).
#[derive(Debug, Clone)]
pub struct Senders {
    policy: Arc<WebhookPolicy>,
    /// Names resolved through [`PolicyResolver`]; also address literals,
    /// which reqwest connects to without a resolver.
    checked: reqwest::Client,
    /// Names the allow list lists: resolved as they stand.
    trusted: reqwest::Client,
}

impl Senders {
    pub fn build(
        policy: Arc<WebhookPolicy>,
        timeout: Duration,
        extra_roots: &[reqwest::Certificate],
    ) -> Result<Self, DeliveryError> {
        Self::build_with(policy, timeout, extra_roots, system_lookup())
    }

    fn build_with(
        policy: Arc<WebhookPolicy>,
        timeout: Duration,
        extra_roots: &[reqwest::Certificate],
        lookup: Lookup,
    ) -> Result<Self, DeliveryError> {
        let builder = || {
            extra_roots.iter().fold(
                reqwest::Client::builder()
                    .use_rustls_tls()
                    .timeout(timeout)
                    .redirect(reqwest::redirect::Policy::none())
                    .no_proxy()
                    .user_agent(concat!("gyrocast/", env!("CARGO_PKG_VERSION"))),
                |b, root| b.add_root_certificate(root.clone()),
            )
        };
        let error = |e: reqwest::Error| DeliveryError::Client(error_text(&e));
        let checked = builder()
            .dns_resolver(Arc::new(PolicyResolver {
                policy: policy.clone(),
                lookup,
            }))
            .build()
            .map_err(error)?;
        let trusted = builder().build().map_err(error)?;
        Ok(Senders {
            policy,
            checked,
            trusted,
        })
    }

    /// The client for `url`, or why the policy refuses it.
    fn client_for(&self, url: &url::Url) -> Result<&reqwest::Client, Refusal> {
        Ok(match self.policy.check_url(url)? {
            Route::Checked => &self.checked,
            Route::Trusted => &self.trusted,
        })
    }
}

/// The deliveries in flight, by task.
#[derive(Default)]
struct Flights {
    by_task: HashMap<task::Id, (i64, String)>,
    per_target: HashMap<String, usize>,
}

impl Flights {
    fn len(&self) -> usize {
        self.by_task.len()
    }

    fn has_room(&self, target: &str, cap: usize) -> bool {
        self.per_target.get(target).copied().unwrap_or(0) < cap
    }

    fn take_off(&mut self, task: task::Id, delivery: i64, target: String) {
        *self.per_target.entry(target.clone()).or_default() += 1;
        self.by_task.insert(task, (delivery, target));
    }

    fn land(&mut self, done: Result<(task::Id, ()), JoinError>) {
        let task = match done {
            Ok((task, ())) => task,
            Err(e) => {
                if e.is_panic() {
                    tracing::error!("a webhook delivery task panicked; it stays due");
                }
                e.id()
            }
        };
        if let Some((_, target)) = self.by_task.remove(&task)
            && let Some(n) = self.per_target.get_mut(&target)
        {
            *n -= 1;
            if *n == 0 {
                self.per_target.remove(&target);
            }
        }
    }

    fn busy(&self, per_target: usize) -> BusyDeliveries {
        BusyDeliveries {
            ids: self.by_task.values().map(|(id, _)| *id).collect(),
            targets: self
                .per_target
                .iter()
                .filter(|(_, n)| **n >= per_target)
                .map(|(t, _)| t.clone())
                .collect(),
        }
    }
}

/// Sends deliveries until `shutdown` turns true. A delivery cut short by
/// shutdown is not recorded and goes out again after the restart (at
/// least once).
pub async fn run_deliveries(
    store: Store,
    config: DeliveryConfig,
    mut shutdown: watch::Receiver<bool>,
) -> Result<(), DeliveryError> {
    match store.fill_delivery_targets().await {
        Ok(0) => {}
        Ok(n) => tracing::info!(deliveries = n, "webhook deliveries given their targets"),
        Err(e) => tracing::warn!(error = %e, "could not fill in webhook delivery targets"),
    }
    let cap = config.concurrency.max(1);
    let per_target = config.per_target.max(1);
    let mut flights = Flights::default();
    let mut tasks = JoinSet::new();
    loop {
        if *shutdown.borrow() {
            break;
        }
        while let Some(done) = tasks.try_join_next_with_id() {
            flights.land(done);
        }
        let mut passed_over = false;
        let free = cap.saturating_sub(flights.len());
        if free > 0 {
            let now = now_us();
            let lease_until = now + i64::try_from(config.lease.as_micros()).unwrap_or(i64::MAX / 2);
            match store
                .claim_deliveries(
                    &config.owner,
                    now,
                    lease_until,
                    free as i64,
                    &flights.busy(per_target),
                )
                .await
            {
                Ok(due) => {
                    for d in due {
                        if !flights.has_room(&d.target, per_target) {
                            passed_over = true;
                            if let Err(e) =
                                store.release_deliveries(&config.owner, Some(d.id)).await
                            {
                                tracing::warn!(error = %e, "could not hand back a webhook delivery");
                            }
                            continue;
                        }
                        let (id, target) = (d.id, d.target.clone());
                        let handle = tasks.spawn(attempt(store.clone(), config.clone(), d));
                        flights.take_off(handle.id(), id, target);
                    }
                }
                Err(e) => tracing::warn!(error = %e, "could not read due webhook deliveries"),
            }
        }
        let wait = if passed_over {
            // The batch held more for one target than it may take: look
            // again at once, now with that target passed over.
            Duration::from_millis(1)
        } else if flights.len() >= cap {
            config.poll
        } else {
            match store.next_due_us(&flights.busy(per_target)).await {
                Ok(Some(at)) => Duration::from_micros(u64::try_from(at - now_us()).unwrap_or(0))
                    .clamp(Duration::from_millis(1), config.poll),
                Ok(None) => config.poll,
                Err(e) => {
                    tracing::warn!(error = %e, "could not read the next webhook due time");
                    config.poll
                }
            }
        };
        tokio::select! {
            _ = tokio::time::sleep(wait) => {}
            Some(done) = tasks.join_next_with_id(), if !tasks.is_empty() => flights.land(done),
            _ = shutdown.changed() => {}
        }
    }
    tasks.shutdown().await;
    if let Err(e) = store.release_deliveries(&config.owner, None).await {
        tracing::warn!(error = %e, "could not hand back claimed webhook deliveries");
    }
    Ok(())
}

/// What came of one POST.
enum Sent {
    Answered(reqwest::StatusCode),
    Failed {
        class: &'static str,
        error: String,
    },
    /// By the policy or by the URL's form: not retried.
    Refused(String),
}

async fn send(config: &DeliveryConfig, d: &DueDelivery) -> Sent {
    // Stored URLs may predate the checks (or the policy may have changed
    // since the upload): both are applied again here.
    let url = match webhook::validate_callback_url(&d.url) {
        Ok(u) => u,
        Err(e) => return Sent::Refused(format!("the callback URL {e}")),
    };
    let client = match config.senders.client_for(&url) {
        Ok(c) => c,
        Err(r) => return Sent::Refused(r.to_string()),
    };
    let signature = webhook::sign(config.secret.as_bytes(), d.body.as_bytes());
    let sent = client
        .post(url)
        .header(reqwest::header::CONTENT_TYPE, "application/json")
        .header("X-Gyrocast-Signature", signature)
        .header("X-Gyrocast-Delivery", &d.delivery_id)
        .header("X-Gyrocast-Event", &d.event)
        .body(d.body.clone())
        .send()
        .await;
    match sent {
        Ok(resp) => Sent::Answered(resp.status()),
        Err(e) => {
            if let Some(r) = refusal_in(&e) {
                return Sent::Refused(r.to_string());
            }
            let class = if e.is_timeout() {
                class::TIMEOUT
            } else if e.is_connect() {
                class::CONNECT
            } else {
                class::ERROR
            };
            Sent::Failed {
                class,
                error: error_text(&e),
            }
        }
    }
}

/// One delivery's attempt, and its record.
async fn attempt(store: Store, config: DeliveryConfig, d: DueDelivery) {
    let at_us = now_us();
    let started = Instant::now();
    let sent = send(&config, &d).await;
    let duration_ms = started.elapsed().as_millis() as i64;
    let number = u32::try_from(d.attempts + 1).unwrap_or(u32::MAX);
    // Counted from the end of this attempt.
    let retry = || {
        config
            .backoff
            .after(number)
            .map(|wait| now_us() + wait.as_micros() as i64)
    };
    let (http_status, class, error, retry_at_us) = match sent {
        Sent::Answered(status) if status.is_success() => (
            Some(status.as_u16()),
            class::of_status(status.as_u16()),
            None,
            None,
        ),
        Sent::Answered(status) => (
            Some(status.as_u16()),
            class::of_status(status.as_u16()),
            Some(format!("HTTP {status}")),
            retry(),
        ),
        Sent::Failed { class, error } => (None, class, Some(error), retry()),
        Sent::Refused(why) => (
            None,
            class::REFUSED_BY_POLICY,
            Some(format!("refused by webhook policy: {why}")),
            None,
        ),
    };
    let delivered = error.is_none();
    match (delivered, retry_at_us) {
        (true, _) => {
            tracing::info!(delivery = %d.delivery_id, attempt = number, "webhook delivered")
        }
        (false, Some(_)) => {
            tracing::warn!(delivery = %d.delivery_id, attempt = number, error = ?error, "webhook attempt failed; will retry")
        }
        (false, None) => {
            tracing::warn!(delivery = %d.delivery_id, attempt = number, error = ?error, "webhook failed for good")
        }
    }
    let outcome = AttemptOutcome {
        at_us,
        http_status,
        class,
        error,
        duration_ms,
        delivered,
        retry_at_us,
    };
    if let Err(e) = store.record_attempt(d.id, &outcome).await {
        // Unrecorded, the delivery stays due and is sent again.
        tracing::warn!(delivery = %d.delivery_id, error = %e, "could not record a webhook attempt");
    }
}

/// The policy's refusal among an error's causes (from [`PolicyResolver`]).
fn refusal_in<'a>(e: &'a (dyn std::error::Error + 'static)) -> Option<&'a Refusal> {
    let mut cause = Some(e);
    while let Some(c) = cause {
        if let Some(r) = c.downcast_ref::<Refusal>() {
            return Some(r);
        }
        cause = c.source();
    }
    None
}

/// An error with its causes, e.g. "error sending request: connection refused".
fn error_text(e: &(dyn std::error::Error + 'static)) -> String {
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let s = c.to_string();
        if !text.contains(&s) {
            text.push_str(": ");
            text.push_str(&s);
        }
        cause = c.source();
    }
    text.chars().take(500).collect()
}

#[cfg(test)]
mod tests {
    use std::sync::Mutex;

    use super::*;

    /// A lookup that answers `answers` in turn (the last one from then on),
    /// as a DNS server re-pointing a name would.
    fn scripted(answers: Vec<Vec<SocketAddr>>) -> Lookup {
        let answers = Arc::new(Mutex::new(answers));
        Arc::new(move |_name: String| {
            let answers = answers.clone();
            Box::pin(async move {
                let mut a = answers.lock().unwrap();
                Ok(if a.len() > 1 {
                    a.remove(0)
                } else {
                    a[0].clone()
                })
            })
        })
    }

    /// Counts the connections a listener gets.
    async fn counting_listener() -> (u16, Arc<Mutex<usize>>) {
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        let port = listener.local_addr().unwrap().port();
        let count = Arc::new(Mutex::new(0));
        let seen = count.clone();
        tokio::spawn(async move {
            while let Ok((mut sock, _)) = listener.accept().await {
                *seen.lock().unwrap() += 1;
                tokio::spawn(async move {
                    use tokio::io::{AsyncReadExt, AsyncWriteExt};
                    let mut buf = [0u8; 4096];
                    let _ = sock.read(&mut buf).await;
                    let _ = sock
                        .write_all(b"HTTP/1.1 204 No Content\r\ncontent-length: 0\r\n\r\n")
                        .await;
                });
            }
        });
        (port, count)
    }

    #[tokio::test]
    async fn a_name_resolving_to_loopback_is_refused_at_connect() {
        let (port, connections) = counting_listener().await;
        let loopback: SocketAddr = "127.0.0.1:0".parse().unwrap();
        let v6_mapped: SocketAddr = "[::ffff:127.0.0.1]:0".parse().unwrap();
        // A rebinding name: whatever it answered before (at upload, say),
        // the answer at connect time is the one judged.
        let senders = Senders::build_with(
            Arc::new(WebhookPolicy::default()),
            Duration::from_secs(2),
            &[],
            scripted(vec![vec![loopback], vec![v6_mapped, loopback]]),
        )
        .unwrap();
        for scheme in ["http", "https"] {
            let url = url::Url::parse(&format!("{scheme}://rebind.example:{port}/hook")).unwrap();
            let client = senders.client_for(&url).unwrap();
            let err = client.post(url.clone()).send().await.unwrap_err();
            let refusal = refusal_in(&err).unwrap_or_else(|| panic!("{scheme}: {err:?}"));
            let why = refusal.to_string();
            assert!(
                why.starts_with("rebind.example resolves to ")
                    && why
                        .ends_with("127.0.0.1, a loopback address; allow it with --webhook-allow"),
                "{why}"
            );
        }
        assert_eq!(
            *connections.lock().unwrap(),
            0,
            "nothing reached the listener"
        );

        // Allowed by address, the same name connects.
        let allowing = Senders::build_with(
            Arc::new(WebhookPolicy::new(vec!["127.0.0.1".parse().unwrap()])),
            Duration::from_secs(2),
            &[],
            scripted(vec![vec![loopback]]),
        )
        .unwrap();
        let url = url::Url::parse(&format!("http://rebind.example:{port}/hook")).unwrap();
        let resp = allowing
            .client_for(&url)
            .unwrap()
            .post(url)
            .send()
            .await
            .unwrap();
        assert_eq!(resp.status(), 204);
        assert_eq!(*connections.lock().unwrap(), 1);
    }

    #[tokio::test]
    async fn address_literals_are_judged_before_sending() {
        let senders = Senders::build_with(
            Arc::new(WebhookPolicy::default()),
            Duration::from_secs(2),
            &[],
            scripted(vec![vec![]]),
        )
        .unwrap();
        for url in [
            "http://127.0.0.1:9/",
            "http://2130706433:9/",
            "http://[::ffff:127.0.0.1]:9/",
        ] {
            let url = url::Url::parse(url).unwrap();
            let refusal = senders.client_for(&url).unwrap_err();
            assert!(refusal.to_string().contains("loopback"), "{url}: {refusal}");
        }
    }

    #[tokio::test]
    async fn flights_cap_targets() {
        let mut f = Flights::default();
        let mut set = JoinSet::new();
        let ids: Vec<task::Id> = (0..3)
            .map(|_| set.spawn(std::future::pending::<()>()).id())
            .collect();
        f.take_off(ids[0], 1, "a:80".into());
        f.take_off(ids[1], 2, "a:80".into());
        f.take_off(ids[2], 3, "b:80".into());
        assert!(!f.has_room("a:80", 2));
        assert!(f.has_room("b:80", 2));
        let busy = f.busy(2);
        assert_eq!(busy.targets, ["a:80"]);
        assert_eq!(busy.ids.len(), 3);
        f.land(Ok((ids[0], ())));
        assert!(f.has_room("a:80", 2));
        assert!(f.busy(2).targets.is_empty());
        assert_eq!(f.len(), 2);
        set.abort_all();
    }
}
