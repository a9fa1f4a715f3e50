//! Server-side SVG charts, rendered as `String`s: pure and synchronous like
//! the analysis modules (no I/O, no async runtime, no database).
//!
//! Three charts, each a plain input struct the HTTP layer can fill from
//! stored JSON (or build from the crate's own result types) and a
//! `render(Size) -> String` method:
//!
//! - [`AllanChart`]: a whole run's log-log Allan deviation with its 68.3 %
//!   confidence band, the fitted IEEE Std 952 model, its five term
//!   asymptotes labelled with their coefficients, and the classic slope
//!   read-off points;
//! - [`SeriesChart`]: per-frame coefficients of a run against time since
//!   the start of the run, one line per axis;
//! - [`ForecastChart`]: a grey GM(1,1) forecast: history, smoothed series
//!   (improved model), fitted values, the forecast past the history, the
//!   holdout region shaded, and C, P and the grade in the legend.
//!
//! [`stored`] reads chart inputs out of the stored analysis JSON
//! (`GET /v1/runs/{id}/analysis`).
//!
//! Every chart is a standalone SVG document: an opaque background and
//! colours that follow `prefers-color-scheme` (light and dark), with plain
//! presentation attributes underneath so a renderer without CSS still
//! draws black on white. All text is XML-escaped; values that cannot be
//! drawn (non-finite, or non-positive on a log axis) are skipped; a chart
//! with nothing to draw is a valid SVG saying "no data".
//!
//! Layout of the module, one responsibility per file: [`svg`] writes
//! elements and escapes text; [`theme`] holds the colour roles and the
//! stylesheet; [`format`](mod@format) turns numbers and units into label text;
//! [`scale`] maps data to pixels and picks ticks; `plot` lays out the plot
//! area and draws axes; `legend` lays out and draws legends; [`allan`],
//! [`series`] and [`forecast`] are the charts.

mod allan;
mod forecast;
pub(crate) mod format;
mod legend;
mod plot;
pub(crate) mod scale;
mod series;
mod stored;
pub(crate) mod svg;
#[cfg(test)]
mod test_support;
pub(crate) mod theme;

pub use allan::AllanChart;
pub use forecast::{AccuracyNote, ForecastChart};
pub use series::{SeriesChart, SeriesLine};
pub use stored::{StoredChartError, allan_of_report, frames_of_report};

use serde::{Deserialize, Serialize};

/// Size of a rendered chart in CSS pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Size {
    pub width: u32,
    pub height: u32,
}

impl Size {
    /// The default, 800 x 500.
    pub const DEFAULT: Size = Size {
        width: 800,
        height: 500,
    };
    /// Smallest size a chart is laid out at (smaller requests are raised);
    /// below about 600 x 400 the Allan chart's legend takes much of it.
    pub const MIN: Size = Size {
        width: 400,
        height: 300,
    };
    /// Largest size (larger requests are lowered).
    pub const MAX: Size = Size {
        width: 4000,
        height: 4000,
    };

    /// A size clamped to [`Size::MIN`]..=[`Size::MAX`] in each dimension.
    pub fn new(width: u32, height: u32) -> Self {
        Size {
            width: width.clamp(Self::MIN.width, Self::MAX.width),
            height: height.clamp(Self::MIN.height, Self::MAX.height),
        }
    }

    /// [`Size::new`] with either dimension defaulted (e.g. from optional
    /// query parameters).
    pub fn or_default(width: Option<u32>, height: Option<u32>) -> Self {
        Self::new(
            width.unwrap_or(Self::DEFAULT.width),
            height.unwrap_or(Self::DEFAULT.height),
        )
    }
}

impl Default for Size {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The media type to serve the charts with.
pub const CONTENT_TYPE: &str = "image/svg+xml; charset=utf-8";

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn size_is_clamped() {
        assert_eq!(Size::new(10, 100_000), Size::new(400, 4000));
        assert_eq!(Size::or_default(None, Some(600)), Size::new(800, 600));
        assert_eq!(Size::default(), Size::new(800, 500));
    }

    /// Any number, with the awkward ones often.
    fn number() -> impl Strategy<Value = f64> {
        prop_oneof![
            3 => 1e-9..1e9f64,
            1 => -1e3..1e3f64,
            1 => any::<f64>(),
            1 => prop_oneof![
                Just(f64::NAN),
                Just(f64::INFINITY),
                Just(f64::NEG_INFINITY),
                Just(0.0),
                Just(f64::MAX),
                Just(f64::MIN_POSITIVE),
            ],
        ]
    }

    fn numbers() -> impl Strategy<Value = Vec<f64>> {
        proptest::collection::vec(number(), 0..40)
    }

    fn well_formed(svg: &str) -> Result<(), TestCaseError> {
        let doc =
            roxmltree::Document::parse(svg).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert_eq!(doc.root_element().tag_name().name(), "svg");
        Ok(())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(96))]

        #[test]
        fn any_input_renders_well_formed_svg(
            a in numbers(), b in numbers(), c in numbers(), d in numbers(),
            coefs in proptest::collection::vec(number(), 5),
            title in ".{0,80}",
            n_train in 0usize..50,
            w in 0u32..5000, h in 0u32..5000,
        ) {
            let size = Size { width: w, height: h };
            let mut tau = a.clone();
            tau.sort_by(f64::total_cmp);
            let allan = AllanChart {
                title: title.clone(),
                tau_s: tau,
                adev: b.clone(),
                adev_lo: c.clone(),
                adev_hi: d.clone(),
                coefficients: Some(crate::fit::Coefficients::from_array([coefs[0], coefs[1], coefs[2], coefs[3], coefs[4]])),
                ..AllanChart::default()
            };
            well_formed(&allan.render(size))?;
            let series = SeriesChart {
                title: title.clone(),
                lines: vec![SeriesLine { name: title.clone(), x: a.clone(), y: b.clone() }],
                ..SeriesChart::default()
            };
            well_formed(&series.render(size))?;
            let forecast = ForecastChart {
                title,
                x: if c.len() % 2 == 0 { c.clone() } else { Vec::new() },
                x_step: d.first().copied(),
                history: a,
                n_train,
                fitted: b.clone(),
                smoothed: c,
                smoothed_from: n_train / 2,
                forecast: d,
                holdout_predicted: b,
                accuracy: vec![AccuracyNote { label: "fit".into(), c: coefs[0], p: coefs[1], grade: 4, grade_p: None }],
                ..ForecastChart::default()
            };
            well_formed(&forecast.render(size))?;
        }
    }
}
