//! The fleet question, "which gyros exceed spec within H frames?",
//! answered from the forecast cache: one row per gyro and axis, ranked by
//! risk. First come the gyros whose forecast crosses the threshold
//! soonest, then those whose forecast rises most relative to the limit
//! (or, without a threshold, to their latest value).

use std::cmp::Ordering;
use std::sync::Arc;

use crate::fit::{DEFAULT_TERM, Term};
use crate::grey::interval::exceed_probability;
use crate::grey::{DEFAULT_HORIZON, Model};
use crate::storage::{FleetRow, Store};

use super::ServiceError;
use super::fleet_copy::FleetCopies;

/// What a fleet request asks for.
#[derive(Debug, Clone, PartialEq)]
pub struct FleetQuery {
    pub term: Term,
    pub model: Model,
    /// Only this axis of every gyro.
    pub axis: Option<String>,
    /// Steps ahead, 1 to [`super::forecast::CACHED_HORIZON`].
    pub horizon: usize,
    /// The spec limit, in the coefficient's unit.
    pub threshold: Option<f64>,
}

impl Default for FleetQuery {
    fn default() -> Self {
        FleetQuery {
            term: DEFAULT_TERM,
            model: Model::Auto,
            axis: None,
            horizon: DEFAULT_HORIZON,
            threshold: None,
        }
    }
}

/// One gyro axis of the ranking.
#[derive(Debug, Clone, PartialEq)]
pub struct Ranked {
    pub row: Arc<FleetRow>,
    /// The forecast `horizon` steps ahead.
    pub at_horizon: f64,
    /// The first step (1-based) whose forecast reaches the threshold.
    pub first_crossing: Option<usize>,
    /// The forecast at the horizon over the threshold (or the latest value).
    pub risk: f64,
    /// With a threshold and cached standard deviations: the probability
    /// that the coefficient exceeds the threshold within the horizon.
    pub p_exceed: Option<f64>,
}

impl Ranked {
    fn new(row: Arc<FleetRow>, horizon: usize, threshold: Option<f64>) -> Option<Self> {
        let at_horizon = *row.path.get(horizon.checked_sub(1)?)?;
        let first_crossing =
            threshold.and_then(|t| row.path.iter().position(|v| *v >= t).map(|i| i + 1));
        let p_exceed = threshold.and_then(|t| {
            let sd = row.path_sd.as_ref()?;
            Some(exceed_probability(&row.path[..horizon], sd, t))
        });
        let reference = threshold.unwrap_or(row.latest);
        let risk = if reference.abs() > 0.0 {
            at_horizon / reference
        } else {
            0.0
        };
        Some(Ranked {
            row,
            at_horizon,
            first_crossing,
            risk,
            p_exceed,
        })
    }

    /// What the ranking orders by, riskiest first: the crossing
    /// probability, the first crossing, the risk, then the row's place in
    /// (serial, axis) order. A key holds no pointers, so sorting tens of
    /// thousands of rows never chases a serial's text.
    fn key(&self, place: usize) -> RankKey {
        RankKey {
            p_exceed: self.p_exceed.unwrap_or(-1.0),
            first_crossing: self.first_crossing.unwrap_or(usize::MAX),
            risk: self.risk,
            place,
        }
    }
}

struct RankKey {
    p_exceed: f64,
    first_crossing: usize,
    risk: f64,
    place: usize,
}

impl RankKey {
    fn riskier_first(a: &RankKey, b: &RankKey) -> Ordering {
        b.p_exceed
            .total_cmp(&a.p_exceed)
            .then_with(|| a.first_crossing.cmp(&b.first_crossing))
            .then_with(|| b.risk.total_cmp(&a.risk))
            .then_with(|| a.place.cmp(&b.place))
    }
}

/// Ranks cached forecasts, riskiest first, optionally of one axis only;
/// ties go by serial, then axis. Rows whose cached path is shorter than
/// the horizon are left out.
pub fn rank(
    rows: impl IntoIterator<Item = Arc<FleetRow>>,
    axis: Option<&str>,
    horizon: usize,
    threshold: Option<f64>,
) -> Vec<Ranked> {
    let mut rows: Vec<Arc<FleetRow>> = rows
        .into_iter()
        .filter(|r| axis.is_none_or(|a| r.axis == a))
        .collect();
    // Rows usually come in this order already, which the sort sees in one
    // pass.
    rows.sort_by(|a, b| (&a.serial, &a.axis).cmp(&(&b.serial, &b.axis)));
    let mut keyed: Vec<(RankKey, Ranked)> = rows
        .into_iter()
        .filter_map(|r| Ranked::new(r, horizon, threshold))
        .enumerate()
        .map(|(place, r)| (r.key(place), r))
        .collect();
    keyed.sort_unstable_by(|a, b| RankKey::riskier_first(&a.0, &b.0));
    keyed.into_iter().map(|(_, r)| r).collect()
}

/// The ranking `q` asks for, from this node's copy of the forecast cache.
pub async fn fleet(
    store: &Store,
    copies: &FleetCopies,
    q: &FleetQuery,
) -> Result<Vec<Ranked>, ServiceError> {
    let rows = copies.rows(store, q.term, q.model).await?;
    Ok(rank(rows, q.axis.as_deref(), q.horizon, q.threshold))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(serial: &str, latest: f64, path: Vec<f64>) -> Arc<FleetRow> {
        Arc::new(FleetRow {
            serial: serial.into(),
            axis: "x".into(),
            coefficient: Term::N,
            model: Model::Classic,
            latest,
            at_horizon: None,
            a: None,
            grade: None,
            horizon: path.len() as i64,
            path_sd: None,
            chosen_model: None,
            path,
        })
    }

    #[test]
    fn the_soonest_crossing_ranks_first_then_the_largest_rise() {
        let rows = vec![
            row("slow", 1.0, vec![1.0, 1.1, 1.2]),
            row("fast", 1.0, vec![1.0, 2.0, 3.0]),
            row("flat", 1.0, vec![1.0, 1.0, 1.0]),
            row("soon", 1.0, vec![1.6, 1.6, 1.6]),
        ];
        let r = rank(rows.clone(), None, 3, Some(1.5));
        let order: Vec<&str> = r.iter().map(|x| x.row.serial.as_str()).collect();
        assert_eq!(order, ["soon", "fast", "slow", "flat"]);
        assert_eq!(r[0].first_crossing, Some(1));
        assert_eq!(r[1].first_crossing, Some(2));
        assert_eq!(r[2].first_crossing, None);
        assert_eq!(r[1].risk, 2.0);
        // Without a threshold the rise is measured against the latest value.
        let r = rank(rows, None, 2, None);
        assert_eq!(r[0].row.serial, "fast");
        assert_eq!(r[0].at_horizon, 2.0);
    }

    #[test]
    fn with_standard_deviations_the_likeliest_crossing_ranks_first() {
        let with_sd = |r: Arc<FleetRow>, sd: f64| {
            let mut r = Arc::unwrap_or_clone(r);
            r.path_sd = Some(vec![sd; 3]);
            Arc::new(r)
        };
        let sure = with_sd(row("sure", 1.0, vec![1.2, 1.4, 1.6]), 0.01);
        let vague = with_sd(row("vague", 1.0, vec![1.2, 1.5, 1.7]), 1.0);
        let old = row("old", 1.0, vec![2.0, 2.0, 2.0]);
        let r = rank(vec![vague, old, sure], None, 3, Some(1.55));
        let order: Vec<&str> = r.iter().map(|x| x.row.serial.as_str()).collect();
        // "sure" crosses at step 3 almost certainly; "vague" crosses sooner
        // on its point forecast but is a coin toss; rows cached without
        // standard deviations come last.
        assert_eq!(order, ["sure", "vague", "old"]);
        assert!(r[0].p_exceed.unwrap() > 0.99);
        assert!(
            (r[1].p_exceed.unwrap() - 0.56).abs() < 0.02,
            "{:?}",
            r[1].p_exceed
        );
        assert_eq!(r[2].p_exceed, None);
    }

    #[test]
    fn an_axis_filter_keeps_only_that_axis_and_ties_order_by_serial_then_axis() {
        let on = |serial: &str, axis: &str| {
            let mut r = Arc::unwrap_or_clone(row(serial, 1.0, vec![1.0, 1.0]));
            r.axis = axis.into();
            Arc::new(r)
        };
        let rows = vec![on("b", "y"), on("a", "y"), on("a", "x"), on("b", "x")];
        let all: Vec<(String, String)> = rank(rows.clone(), None, 2, None)
            .into_iter()
            .map(|r| (r.row.serial.clone(), r.row.axis.clone()))
            .collect();
        let pairs = |v: &[(&str, &str)]| -> Vec<(String, String)> {
            v.iter()
                .map(|(s, a)| (s.to_string(), a.to_string()))
                .collect()
        };
        assert_eq!(
            all,
            pairs(&[("a", "x"), ("a", "y"), ("b", "x"), ("b", "y")])
        );
        let y: Vec<String> = rank(rows, Some("y"), 2, None)
            .into_iter()
            .map(|r| r.row.serial.clone())
            .collect();
        assert_eq!(y, ["a", "b"]);
    }

    #[test]
    fn short_cached_paths_are_left_out() {
        assert!(rank(vec![row("a", 1.0, vec![1.0])], None, 2, None).is_empty());
    }
}
