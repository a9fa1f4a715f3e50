//! One typed query per endpoint: each names every parameter it takes in
//! one list ([`EndpointQuery::NAMES`]), reads them once from the query
//! string and hands the handler a typed value. Defaults come from the
//! constants beside the request types they fill (`grey::DEFAULT_HORIZON`,
//! `analysis::DEFAULT_FRAME_S`).

use super::params::Query;
use super::problem::ApiError;
use crate::allan::TauText;
use crate::chart::Size;
use crate::export::kalibr::RosTopic;
use crate::fit::{DEFAULT_TERM, Term};
use crate::grey::Model;
use crate::serial::Serial;
use crate::service::fleet::FleetQuery;
use crate::service::forecast::{CACHED_HORIZON, ForecastQuery};
use crate::service::reanalysis::Reanalysis;
use crate::storage::{JobFilter, JobStatus};

/// The query of one endpoint.
pub trait EndpointQuery: Sized {
    /// Every parameter the endpoint takes; any other is a 400.
    const NAMES: &'static [&'static str];

    /// Reads the typed query from parsed parameters.
    fn read(q: &Query) -> Result<Self, ApiError>;

    /// Parses a raw query string.
    fn parse(raw: Option<&str>) -> Result<Self, ApiError> {
        Self::read(&Query::parse(raw, Self::NAMES)?)
    }
}

/// Endpoints that take no parameters.
pub struct NoQuery;

impl EndpointQuery for NoQuery {
    const NAMES: &'static [&'static str] = &[];
    fn read(_: &Query) -> Result<Self, ApiError> {
        Ok(NoQuery)
    }
}

/// `coef`: one of Q, N, B, K, R (default [`DEFAULT_TERM`]).
fn term(q: &Query) -> Result<Term, ApiError> {
    Ok(q.parsed::<Term>("coef", "one of Q, N, B, K, R")?
        .unwrap_or(DEFAULT_TERM))
}

/// `model`: classic, improved, linear, mean, last, shift or auto (default
/// [`Model::default`]).
fn model(q: &Query) -> Result<Model, ApiError> {
    Ok(q.parsed::<Model>(
        "model",
        "classic, improved, linear, mean, last, shift or auto",
    )?
    .unwrap_or_default())
}

/// `model` of the fleet view: the forecast cache holds auto (the
/// default), the classic and the improved model.
fn cached_model(q: &Query) -> Result<Model, ApiError> {
    match q.parsed::<Model>("model", "auto, classic or improved")? {
        None => Ok(Model::Auto),
        Some(m @ (Model::Auto | Model::Classic | Model::Improved)) => Ok(m),
        Some(m) => Err(ApiError::param(
            "model",
            format!(
                "\"{m}\" is not cached; the fleet view ranks auto, classic or improved forecasts"
            ),
        )),
    }
}

fn axis(q: &Query) -> Option<String> {
    q.text("axis").map(str::to_string)
}

/// `width` and `height` of a chart, px.
fn size(q: &Query) -> Result<Size, ApiError> {
    let w = q.integer("width", 400, 4000)?.map(|v| v as u32);
    let h = q.integer("height", 300, 4000)?.map(|v| v as u32);
    Ok(Size::or_default(w, h))
}

/// `GET /v1/gyros/{serial}/coefficients`.
#[derive(Debug, Clone, PartialEq)]
pub struct HistoryQuery {
    pub axis: Option<String>,
    pub term: Term,
    pub from_us: Option<i64>,
    pub to_us: Option<i64>,
}

impl EndpointQuery for HistoryQuery {
    const NAMES: &'static [&'static str] = &["axis", "coef", "from", "to"];
    fn read(q: &Query) -> Result<Self, ApiError> {
        Ok(HistoryQuery {
            term: term(q)?,
            from_us: q.time_us("from")?,
            to_us: q.time_us("to")?,
            axis: axis(q),
        })
    }
}

/// `GET /v1/gyros/{serial}/forecast`.
impl EndpointQuery for ForecastQuery {
    const NAMES: &'static [&'static str] = &[
        "axis",
        "coef",
        "model",
        "horizon",
        "holdout",
        "last",
        "threshold",
    ];
    fn read(q: &Query) -> Result<Self, ApiError> {
        let d = ForecastQuery::default();
        Ok(ForecastQuery {
            term: term(q)?,
            model: model(q)?,
            horizon: q
                .integer("horizon", 0, 1000)?
                .map_or(d.horizon, |v| v as usize),
            holdout: q
                .integer("holdout", 0, 100_000)?
                .map_or(d.holdout, |v| v as usize),
            last: q.integer("last", 4, 1_000_000)?.map(|v| v as usize),
            threshold: q.number("threshold")?,
            axis: axis(q),
        })
    }
}

/// `GET /v1/gyros/{serial}/forecast.svg`: a forecast and a chart size.
pub struct ForecastChartQuery {
    pub forecast: ForecastQuery,
    pub size: Size,
}

impl EndpointQuery for ForecastChartQuery {
    const NAMES: &'static [&'static str] = &[
        "axis",
        "coef",
        "model",
        "horizon",
        "holdout",
        "last",
        "threshold",
        "width",
        "height",
    ];
    fn read(q: &Query) -> Result<Self, ApiError> {
        let size = size(q)?;
        Ok(ForecastChartQuery {
            forecast: ForecastQuery::read(q)?,
            size,
        })
    }
}

/// `GET /v1/runs/{id}/allan.svg`.
pub struct AllanChartQuery {
    pub axis: Option<String>,
    pub size: Size,
}

impl EndpointQuery for AllanChartQuery {
    const NAMES: &'static [&'static str] = &["axis", "width", "height"];
    fn read(q: &Query) -> Result<Self, ApiError> {
        Ok(AllanChartQuery {
            size: size(q)?,
            axis: axis(q),
        })
    }
}

/// `GET /v1/runs/{id}/allan.csv`.
pub struct AllanTableQuery {
    pub axis: Option<String>,
}

impl EndpointQuery for AllanTableQuery {
    const NAMES: &'static [&'static str] = &["axis"];
    fn read(q: &Query) -> Result<Self, ApiError> {
        Ok(AllanTableQuery { axis: axis(q) })
    }
}

/// `GET /v1/runs/{id}/imu.yaml`.
pub struct KalibrQuery {
    pub topic: RosTopic,
}

impl EndpointQuery for KalibrQuery {
    const NAMES: &'static [&'static str] = &["topic"];
    fn read(q: &Query) -> Result<Self, ApiError> {
        let topic = match q.text("topic") {
            Some(t) => RosTopic::parse(t)?,
            None => RosTopic::default_imu(),
        };
        Ok(KalibrQuery { topic })
    }
}

/// `GET /v1/runs/{id}/frames.svg`.
pub struct FramesChartQuery {
    pub axis: Option<String>,
    pub term: Term,
    pub size: Size,
}

impl EndpointQuery for FramesChartQuery {
    const NAMES: &'static [&'static str] = &["axis", "coef", "width", "height"];
    fn read(q: &Query) -> Result<Self, ApiError> {
        Ok(FramesChartQuery {
            size: size(q)?,
            term: term(q)?,
            axis: axis(q),
        })
    }
}

/// `GET /v1/fleet`.
impl EndpointQuery for FleetQuery {
    const NAMES: &'static [&'static str] = &["coef", "axis", "horizon", "threshold", "model"];
    fn read(q: &Query) -> Result<Self, ApiError> {
        let d = FleetQuery::default();
        Ok(FleetQuery {
            term: term(q)?,
            horizon: q
                .integer("horizon", 1, CACHED_HORIZON as i64)?
                .map_or(d.horizon, |v| v as usize),
            threshold: q.number("threshold")?,
            model: cached_model(q)?,
            axis: axis(q),
        })
    }
}

/// `GET /v1/jobs`.
impl EndpointQuery for JobFilter {
    const NAMES: &'static [&'static str] = &["status", "serial", "limit", "cursor"];
    fn read(q: &Query) -> Result<Self, ApiError> {
        let status = q
            .text("status")
            .map(|s| {
                JobStatus::parse(s).ok_or_else(|| {
                    ApiError::param(
                        "status",
                        "must be queued, running, succeeded, failed or canceled",
                    )
                })
            })
            .transpose()?;
        let serial = q.text("serial").map(str::parse::<Serial>).transpose()?;
        Ok(JobFilter {
            status,
            serial,
            limit: q.integer("limit", 1, 1000)?.unwrap_or(100),
            before_id: q.integer("cursor", 1, i64::MAX)?,
        })
    }
}

/// `POST /v1/gyros/{serial}/reanalyze`.
impl EndpointQuery for Reanalysis {
    const NAMES: &'static [&'static str] = &["frame_s", "step_s", "taus", "outdated"];
    fn read(q: &Query) -> Result<Self, ApiError> {
        Ok(Reanalysis {
            outdated_only: q
                .parsed::<bool>("outdated", "true or false")?
                .unwrap_or(false),
            frame_s: q.positive("frame_s")?,
            step_s: q.positive("step_s")?,
            taus: q
                .text("taus")
                .map(str::parse::<TauText>)
                .transpose()
                .map_err(|e| ApiError::param("taus", e.to_string()))?,
        })
    }
}

/// `POST /v1/reanalyze-outdated`: a reanalysis of outdated runs only.
pub struct OutdatedReanalysis(pub Reanalysis);

impl EndpointQuery for OutdatedReanalysis {
    const NAMES: &'static [&'static str] = &["frame_s", "step_s", "taus"];
    fn read(q: &Query) -> Result<Self, ApiError> {
        Ok(OutdatedReanalysis(Reanalysis {
            outdated_only: true,
            ..Reanalysis::read(q)?
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_chart_queries_take_their_parts_names_and_no_others() {
        let joined: Vec<&str> = ForecastQuery::NAMES
            .iter()
            .chain(&["width", "height"])
            .copied()
            .collect();
        assert_eq!(ForecastChartQuery::NAMES, joined.as_slice());
        let e = ForecastChartQuery::parse(Some("horizon=5&colour=red"))
            .err()
            .unwrap();
        assert!(matches!(e, ApiError::BadParameter { name, .. } if name == "colour"));
    }

    #[test]
    fn defaults_come_from_the_request_types() {
        let f = ForecastQuery::parse(None).unwrap();
        assert_eq!(f, ForecastQuery::default());
        assert_eq!(f.horizon, crate::grey::DEFAULT_HORIZON);
        assert_eq!(FleetQuery::parse(None).unwrap(), FleetQuery::default());
        let r = Reanalysis::parse(Some("frame_s=30&taus=octave")).unwrap();
        assert_eq!(r.frame_s, Some(30.0));
        assert_eq!(r.taus.unwrap().as_str(), "octave");
    }

    #[test]
    fn bad_values_name_their_parameter() {
        for (raw, name) in [
            ("coef=X", "coef"),
            ("horizon=1001", "horizon"),
            ("model=holt", "model"),
            ("last=2", "last"),
            ("threshold=x", "threshold"),
        ] {
            let e = ForecastQuery::parse(Some(raw)).err().unwrap();
            assert!(
                matches!(&e, ApiError::BadParameter { name: n, .. } if n == name),
                "{raw}: {e:?}"
            );
        }
        // The fleet ranks cached forecasts, which only the grey models have.
        let e = FleetQuery::parse(Some("model=linear")).err().unwrap();
        assert!(
            matches!(&e, ApiError::BadParameter { name, .. } if name == "model"),
            "{e:?}"
        );
        let e = JobFilter::parse(Some("serial=-x")).err().unwrap();
        assert!(matches!(e, ApiError::BadParameter { name, .. } if name == "serial"));
    }
}
