//! The forecast chart of one coefficient series: the measured history, the
//! wavelet-smoothed series the improved model sees (optional), the model's
//! in-sample fitted values, the forecast continuing past the training
//! part, the holdout region shaded with the model's predictions of it, and
//! the posterior-variance check (C, P and the precision grade of the
//! paper's Table 2) in the legend.

use serde::{Deserialize, Serialize};

use super::Size;
use super::format::{significant, with_unit};
use super::legend::{Entry, Legend, Swatch};
use super::plot::{self, AxisSpec, PAD, Plot, polyline, runs};
use super::scale::{ScaleKind, extent};
use super::svg::Shape;
use super::theme::Role;
use crate::fit::Term;
use crate::grey::{FitAccuracy, ForecastReport, Validation};

/// One line of accuracy figures for the legend.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AccuracyNote {
    /// What was compared, e.g. "fit" or "holdout".
    pub label: String,
    /// Posterior variance ratio C = S2/S1 (eq. 15).
    pub c: f64,
    /// Small-error probability P.
    pub p: f64,
    /// Precision grade from C (Table 2: 1 good .. 4 unqualified).
    pub grade: u8,
    /// Grade from P, shown when it differs from `grade`.
    pub grade_p: Option<u8>,
}

impl AccuracyNote {
    /// The in-sample figures of a fit.
    pub fn of_fit(label: impl Into<String>, a: &FitAccuracy) -> Self {
        AccuracyNote {
            label: label.into(),
            c: a.c_ratio,
            p: a.p_small_error,
            grade: a.grade,
            grade_p: Some(a.grade_p),
        }
    }

    /// The out-of-sample figures of a validation.
    pub fn of_validation(label: impl Into<String>, v: &Validation) -> Self {
        AccuracyNote {
            label: label.into(),
            c: v.c_ratio,
            p: v.p_small_error,
            grade: v.grade,
            grade_p: Some(v.grade_p),
        }
    }

    /// "fit: C = 0.213, P = 1.00, grade 1".
    pub fn text(&self) -> String {
        let mut s = format!(
            "{}: C = {}, P = {}, grade {}",
            self.label,
            significant(self.c, 3),
            significant(self.p, 3),
            self.grade
        );
        if let Some(gp) = self.grade_p.filter(|&g| g != self.grade) {
            s.push_str(&format!(" (P grade {gp})"));
        }
        s
    }
}

/// Input of the forecast chart. Indices are into `history`: the forecast
/// continues past its end; the holdout `history[n_train..]` was predicted
/// by a model trained on `history[..n_train]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ForecastChart {
    pub title: String,
    /// Coefficient name, e.g. "N" (the y axis reads "N (deg/√h)").
    pub coefficient: String,
    /// Its unit in the crate's ASCII form, e.g. "deg/sqrt(h)".
    pub unit: String,
    /// Model name for the legend, e.g. "classic" or "improved".
    pub model: String,
    /// Position of each history value on x; empty: 1, 2, ..., n.
    pub x: Vec<f64>,
    /// Title of the x axis with its unit, e.g. "time since first frame (h)".
    pub x_label: String,
    /// x distance between forecast steps; `None`: the median spacing of the
    /// training part of `x` (1 without `x`).
    pub x_step: Option<f64>,
    /// Measured series, training part then holdout.
    pub history: Vec<f64>,
    /// Length of the training part (clamped to the history).
    pub n_train: usize,
    /// In-sample values of the model fitted to the whole history, at
    /// `history[..]` (shorter is fine).
    pub fitted: Vec<f64>,
    /// Smoothed series (improved model), at history indices
    /// `smoothed_from..`; empty for none.
    pub smoothed: Vec<f64>,
    pub smoothed_from: usize,
    /// Values 1, 2, ... steps after the last history value.
    pub forecast: Vec<f64>,
    /// The 80 % prediction interval of each forecast step; empty for none.
    pub interval_lo: Vec<f64>,
    pub interval_hi: Vec<f64>,
    /// A threshold drawn as a horizontal line, in the coefficient's unit.
    pub threshold: Option<f64>,
    /// The model's predictions of the holdout values, at
    /// `history[n_train..]`; empty for none.
    pub holdout_predicted: Vec<f64>,
    /// Accuracy lines for the legend, in order.
    pub accuracy: Vec<AccuracyNote>,
}

impl Default for ForecastChart {
    fn default() -> Self {
        ForecastChart {
            title: String::new(),
            coefficient: String::new(),
            unit: String::new(),
            model: String::new(),
            x: Vec::new(),
            x_label: "frame".into(),
            x_step: None,
            history: Vec::new(),
            n_train: 0,
            fitted: Vec::new(),
            smoothed: Vec::new(),
            smoothed_from: 0,
            forecast: Vec::new(),
            interval_lo: Vec::new(),
            interval_hi: Vec::new(),
            threshold: None,
            holdout_predicted: Vec::new(),
            accuracy: Vec::new(),
        }
    }
}

/// Which optional parts a rendered chart has, for its legend.
struct Shown {
    band: bool,
    smoothed: bool,
    fitted: bool,
    predicted: bool,
    holdout: bool,
}

/// The median of the positive steps of `x`.
fn median_step(x: &[f64]) -> Option<f64> {
    let mut steps: Vec<f64> = x
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| d.is_finite() && *d > 0.0)
        .collect();
    if steps.is_empty() {
        return None;
    }
    steps.sort_by(f64::total_cmp);
    Some(steps[steps.len() / 2])
}

/// A forecast chart laid out in data coordinates, ready to draw.
struct Laid {
    n: usize,
    n_train: usize,
    hist: Vec<(f64, f64)>,
    fitted: Vec<(f64, f64)>,
    smoothed: Vec<(f64, f64)>,
    forecast: Vec<(f64, f64)>,
    /// The 80 % band's outline: upper bounds forward, lower bounds back.
    band: Vec<(f64, f64)>,
    predicted: Vec<(f64, f64)>,
    /// The last history point's x, where the forecast starts.
    origin: f64,
    /// The shaded holdout band, x from and to.
    holdout: Option<(f64, f64)>,
    xe: (f64, f64),
    ye: (f64, f64),
}

impl ForecastChart {
    /// The chart of `report`, a forecast of `series` (the whole series the
    /// report was computed from, holdout included) of coefficient `term`.
    pub fn from_report(
        title: impl Into<String>,
        term: Term,
        series: &[f64],
        report: &ForecastReport,
    ) -> Self {
        let mut accuracy = vec![AccuracyNote::of_fit("fit", &report.accuracy)];
        if let Some(v) = &report.validation {
            accuracy.push(AccuracyNote::of_validation("holdout", v));
        }
        if let Some(v) = &report.validation_smoothed {
            accuracy.push(AccuracyNote::of_validation("holdout vs smoothed", v));
        }
        let (smoothed, smoothed_from) = match &report.improved {
            // The diagnostics are of the last window of the whole series,
            // series[n - window ..n], modelled from `modelled_from` on.
            Some(d) => (
                d.processed.smoothed.series.clone(),
                (series.len() + d.processed.modelled_from).saturating_sub(d.window),
            ),
            None => (Vec::new(), 0),
        };
        ForecastChart {
            title: title.into(),
            coefficient: term.name().into(),
            unit: term.unit().into(),
            model: report.chosen_model.to_string(),
            history: series.to_vec(),
            n_train: report.n_train,
            fitted: report.fitted.clone(),
            smoothed,
            smoothed_from,
            forecast: report.forecast.clone(),
            interval_lo: report.intervals.p80.lo.clone(),
            interval_hi: report.intervals.p80.hi.clone(),
            threshold: report.threshold.as_ref().map(|t| t.value),
            holdout_predicted: report
                .validation
                .as_ref()
                .map(|v| v.predicted.clone())
                .unwrap_or_default(),
            accuracy,
            ..ForecastChart::default()
        }
    }

    /// Without explicit x, point i sits at frame index i, counted from 0
    /// as the API and CSV count frames.
    fn x_of(&self, i: usize) -> f64 {
        if self.x.is_empty() {
            i as f64
        } else {
            self.x.get(i).copied().unwrap_or(f64::NAN)
        }
    }

    /// Renders the chart as a standalone SVG document: [`Self::lay_out`]
    /// places the points in data coordinates, [`Self::draw`] draws them.
    pub fn render(&self, size: Size) -> String {
        let size = Size::new(size.width, size.height);
        match self.lay_out() {
            Some(laid) => self.draw(&laid, size),
            None => plot::no_data(size, "forecast", &self.title, "no series to draw"),
        }
    }

    /// Every series in data coordinates, with the forecast's origin and
    /// step, the holdout band and the extents; `None` with nothing to draw.
    fn lay_out(&self) -> Option<Laid> {
        let lin = ScaleKind::Linear;
        let n = self.history.len();
        let n_train = self.n_train.min(n);
        let hist: Vec<(f64, f64)> = (0..n).map(|i| (self.x_of(i), self.history[i])).collect();
        let fitted: Vec<(f64, f64)> = self
            .fitted
            .iter()
            .take(n)
            .enumerate()
            .map(|(i, &v)| (self.x_of(i), v))
            .collect();
        let smoothed: Vec<(f64, f64)> = self
            .smoothed
            .iter()
            .enumerate()
            .filter(|(i, _)| self.smoothed_from + i < n)
            .map(|(i, &v)| (self.x_of(self.smoothed_from + i), v))
            .collect();
        let train_x: Vec<f64> = (0..n_train).map(|i| self.x_of(i)).collect();
        let step = self
            .x_step
            .filter(|s| s.is_finite() && *s > 0.0)
            .or_else(|| {
                if self.x.is_empty() {
                    Some(1.0)
                } else {
                    median_step(&train_x)
                }
            })
            .unwrap_or(1.0);
        // The forecast's origin: the last history point.
        let origin = if n > 0 {
            self.x_of(n - 1)
        } else if self.x.is_empty() {
            0.0
        } else {
            self.x_of(0) - step
        };
        let forecast: Vec<(f64, f64)> = self
            .forecast
            .iter()
            .enumerate()
            .map(|(k, &v)| (origin + (k + 1) as f64 * step, v))
            .collect();
        let steps = self
            .interval_lo
            .len()
            .min(self.interval_hi.len())
            .min(forecast.len());
        let band: Vec<(f64, f64)> = (0..steps)
            .map(|k| (forecast[k].0, self.interval_hi[k]))
            .chain(
                (0..steps)
                    .rev()
                    .map(|k| (forecast[k].0, self.interval_lo[k])),
            )
            .collect();
        let predicted: Vec<(f64, f64)> = self
            .holdout_predicted
            .iter()
            .enumerate()
            .filter(|(k, _)| n_train + k < n)
            .map(|(k, &v)| (self.x_of(n_train + k), v))
            .collect();

        let ok = |p: &&(f64, f64)| p.0.is_finite() && p.1.is_finite();
        let threshold: Vec<(f64, f64)> = self
            .threshold
            .filter(|t| t.is_finite())
            .map(|t| (hist.first().map_or(origin, |p| p.0), t))
            .into_iter()
            .collect();
        let all: Vec<(f64, f64)> = [
            &hist, &fitted, &smoothed, &forecast, &band, &predicted, &threshold,
        ]
        .into_iter()
        .flat_map(|s| s.iter().filter(ok).copied())
        .collect();
        let xe = extent(lin, all.iter().map(|p| &p.0))?;
        let ye = extent(lin, all.iter().map(|p| &p.1))?;
        // Room for the shaded holdout to reach half a step past its last point.
        let holdout = (n_train < n)
            .then(|| {
                let first = self.x_of(n_train);
                let start = if n_train > 0 {
                    0.5 * (self.x_of(n_train - 1) + first)
                } else {
                    first - 0.5 * step
                };
                (start, self.x_of(n - 1) + 0.5 * step)
            })
            .filter(|(a, b)| a.is_finite() && b.is_finite() && b > a);
        let xe = match holdout {
            Some((a, b)) => (xe.0.min(a), xe.1.max(b)),
            None => xe,
        };
        Some(Laid {
            n,
            n_train,
            hist,
            fitted,
            smoothed,
            forecast,
            band,
            predicted,
            origin,
            holdout,
            xe,
            ye,
        })
    }

    /// Draws a laid-out chart.
    fn draw(&self, laid: &Laid, size: Size) -> String {
        let lin = ScaleKind::Linear;
        let Laid {
            n,
            n_train,
            ref hist,
            ref fitted,
            ref smoothed,
            ref forecast,
            ref band,
            ref predicted,
            origin,
            holdout,
            xe,
            ye,
        } = *laid;
        let legend = Legend::layout(
            self.legend_entries(
                n,
                n_train,
                Shown {
                    band: !band.is_empty(),
                    smoothed: !smoothed.is_empty(),
                    fitted: !fitted.is_empty(),
                    predicted: !predicted.is_empty(),
                    holdout: holdout.is_some(),
                },
            ),
            size.width as f64 - 2.0 * PAD,
        );
        let coefficient = if self.coefficient.is_empty() {
            "value"
        } else {
            &self.coefficient
        };
        let plot = Plot::new(
            size,
            "forecast",
            !self.title.is_empty(),
            &AxisSpec {
                kind: lin,
                extent: xe,
                label: self.x_label.clone(),
            },
            &AxisSpec {
                kind: lin,
                extent: ye,
                label: with_unit(coefficient, &self.unit),
            },
            legend.height(),
        );
        let map = |s: &[(f64, f64)]| -> Vec<Option<(f64, f64)>> {
            s.iter().map(|&(x, y)| plot.px(x, y)).collect()
        };

        let mut svg = plot::begin(size, "forecast", &self.title);
        plot.defs(&mut svg);
        if let Some((a, b)) = holdout
            && let (Some(x0), Some(x1)) = (plot.x.map(a), plot.x.map(b))
        {
            let area = plot.area;
            let (x0, x1) = (x0.max(area.x), x1.min(area.right()));
            svg.elem("g").attr("class", Role::Holdout.class()).open();
            svg.elem("rect")
                .attr("class", "gc-shade gc-holdout-region")
                .num("x", x0)
                .num("y", area.y)
                .num("width", (x1 - x0).max(0.0))
                .num("height", area.h)
                .attr("fill", "currentColor")
                .attr("fill-opacity", "0.1")
                .end();
            svg.elem("text")
                .attr("class", "gc-holdout-label")
                .num("x", 0.5 * (x0 + x1))
                .num("y", area.y + 14.0)
                .attr("text-anchor", "middle")
                .num("font-size", 11.0)
                .attr("fill", "currentColor")
                .text("holdout");
            svg.close("g");
        }
        plot.grid(&mut svg);
        svg.elem("g")
            .attr("clip-path", &plot.clip())
            .attr("class", "gc-data-layer")
            .open();
        if n > 0
            && !forecast.is_empty()
            && let Some(x) = plot.x.map(origin)
        {
            svg.elem("g").attr("class", Role::Muted.class()).open();
            svg.elem("line")
                .attr("class", "gc-origin")
                .num("x1", x)
                .num("y1", plot.area.y)
                .num("x2", x)
                .num("y2", plot.area.bottom())
                .attr("stroke", "currentColor")
                .attr("stroke-dasharray", "3 3")
                .end();
            svg.close("g");
        }
        if !band.is_empty() {
            let outline: Vec<(f64, f64)> = map(band).into_iter().flatten().collect();
            svg.elem("g").attr("class", Role::Forecast.class()).open();
            svg.elem("polygon")
                .attr("class", "gc-shade gc-interval-80")
                .points(&outline)
                .attr("fill", "currentColor")
                .attr("fill-opacity", "0.15")
                .end();
            svg.close("g");
        }
        if let Some(t) = self.threshold.filter(|t| t.is_finite())
            && let Some(y) = plot.y.map(t)
        {
            svg.elem("g").attr("class", Role::Muted.class()).open();
            svg.elem("line")
                .attr("class", "gc-threshold")
                .num("x1", plot.area.x)
                .num("y1", y)
                .num("x2", plot.area.right())
                .num("y2", y)
                .attr("stroke", "currentColor")
                .attr("stroke-dasharray", "8 3 2 3")
                .end();
            svg.close("g");
        }
        if !smoothed.is_empty() {
            svg.elem("g").attr("class", Role::Smoothed.class()).open();
            polyline(
                &mut svg,
                &runs(map(smoothed)),
                "gc-smoothed-line",
                2.0,
                Some("2 3"),
            );
            svg.close("g");
        }
        svg.elem("g").attr("class", Role::Data.class()).open();
        let hist_px = map(hist);
        polyline(
            &mut svg,
            &runs(hist_px.iter().copied()),
            "gc-history",
            1.2,
            None,
        );
        for (x, y) in hist_px.into_iter().flatten() {
            svg.marker(Shape::Dot, x, y, 2.6, "gc-point");
        }
        svg.close("g");
        if !fitted.is_empty() {
            svg.elem("g").attr("class", Role::Fitted.class()).open();
            polyline(&mut svg, &runs(map(fitted)), "gc-fitted-line", 2.0, None);
            svg.close("g");
        }
        if !forecast.is_empty() {
            // Joined to the last fitted value so the forecast continues it.
            let mut path = Vec::with_capacity(forecast.len() + 1);
            if let Some(&last) = fitted.last().filter(|_| fitted.len() == n) {
                path.push(last);
            }
            path.extend(forecast);
            svg.elem("g").attr("class", Role::Forecast.class()).open();
            polyline(
                &mut svg,
                &runs(map(&path)),
                "gc-forecast-line",
                2.0,
                Some("6 4"),
            );
            for (x, y) in map(forecast)
                .into_iter()
                .flatten()
                .filter(|_| forecast.len() <= 200)
            {
                svg.marker(Shape::Dot, x, y, 2.0, "gc-forecast-point");
            }
            svg.close("g");
        }
        if !predicted.is_empty() {
            svg.elem("g").attr("class", Role::Forecast.class()).open();
            for (x, y) in map(predicted).into_iter().flatten() {
                svg.marker(Shape::Ring, x, y, 4.0, "gc-predicted");
            }
            svg.close("g");
        }
        svg.close("g");
        plot.axes(&mut svg);
        legend.draw(&mut svg, Plot::legend_top(size, legend.height()));
        plot::end(svg)
    }

    fn legend_entries(&self, n: usize, n_train: usize, shown: Shown) -> Vec<Entry> {
        let mut e = vec![Entry::new(
            Swatch::LineMarker {
                role: Role::Data,
                shape: Shape::Dot,
            },
            format!("history ({n} points)"),
        )];
        if shown.smoothed {
            e.push(Entry::new(
                Swatch::Line {
                    role: Role::Smoothed,
                    width: 2.0,
                    dash: Some("2 3"),
                },
                "smoothed",
            ));
        }
        let model = match self.model.as_str() {
            "" => "GM(1,1)".to_string(),
            "linear" => "least-squares line".to_string(),
            "mean" => "training mean".to_string(),
            "last" => "last value".to_string(),
            "shift" => "level shift".to_string(),
            name => format!("{name} GM(1,1)"),
        };
        if shown.fitted {
            e.push(Entry::new(
                Swatch::Line {
                    role: Role::Fitted,
                    width: 2.0,
                    dash: None,
                },
                format!("fitted, {model}"),
            ));
        }
        if !self.forecast.is_empty() {
            let steps = self.forecast.len();
            e.push(Entry::new(
                Swatch::Line {
                    role: Role::Forecast,
                    width: 2.0,
                    dash: Some("6 4"),
                },
                format!(
                    "forecast ({steps} step{})",
                    if steps == 1 { "" } else { "s" }
                ),
            ));
        }
        if shown.band {
            e.push(Entry::new(
                Swatch::Area {
                    role: Role::Forecast,
                    opacity_class: "gc-shade",
                },
                "80 % prediction interval",
            ));
        }
        if let Some(t) = self.threshold.filter(|t| t.is_finite()) {
            e.push(Entry::new(
                Swatch::Line {
                    role: Role::Muted,
                    width: 1.0,
                    dash: Some("8 3 2 3"),
                },
                format!("threshold {}", with_unit(&significant(t, 3), &self.unit)),
            ));
        }
        if shown.predicted {
            e.push(Entry::new(
                Swatch::Marker {
                    role: Role::Forecast,
                    shape: Shape::Ring,
                },
                "holdout predicted",
            ));
        }
        if shown.holdout {
            e.push(Entry::new(
                Swatch::Area {
                    role: Role::Holdout,
                    opacity_class: "gc-shade",
                },
                format!("holdout ({} points)", n - n_train),
            ));
        }
        e.extend(
            self.accuracy
                .iter()
                .map(|a| Entry::new(Swatch::Note, a.text())),
        );
        e
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chart::test_support::*;
    use crate::grey::{ForecastRequest, Model, forecast};

    fn series() -> Vec<f64> {
        (0..24)
            .map(|k| 0.005 * (1.0 + 0.02 * k as f64) + 0.0001 * ((k * 7 % 5) as f64 - 2.0))
            .collect()
    }

    fn chart(model: Model, holdout: usize, horizon: usize) -> ForecastChart {
        let s = series();
        let req = ForecastRequest {
            model,
            horizon,
            holdout,
            ..ForecastRequest::default()
        };
        let report = forecast(&s, None, &req).expect("forecast");
        ForecastChart::from_report("SN-7 · x · N", Term::N, &s, &report)
    }

    #[test]
    fn legend_has_c_p_and_grade() {
        let c = chart(Model::Classic, 4, 10);
        let fit = &c.accuracy[0];
        let svg = c.render(Size::DEFAULT);
        let doc = parse(&svg);
        let texts = all_text(&doc);
        let want = format!(
            "fit: C = {}, P = {}, grade {}",
            significant(fit.c, 3),
            significant(fit.p, 3),
            fit.grade
        );
        assert!(
            texts.iter().any(|t| t.starts_with(&want)),
            "{want} not in {texts:?}"
        );
        assert!(
            texts.iter().any(|t| t.starts_with("holdout: C = ")),
            "{texts:?}"
        );
        assert!(texts.iter().any(|t| t == "N (deg/√h)"));
        assert!(texts.iter().any(|t| t == "frame"));
        assert!(texts.iter().any(|t| t == "fitted, classic GM(1,1)"));
        assert!(texts.iter().any(|t| t == "forecast (10 steps)"));
        assert!(texts.iter().any(|t| t == "holdout (4 points)"));
    }

    #[test]
    fn accuracy_text_shows_both_grades_when_they_differ() {
        let mut a = AccuracyNote {
            label: "fit".into(),
            c: 0.2134,
            p: 1.0,
            grade: 1,
            grade_p: Some(1),
        };
        assert_eq!(a.text(), "fit: C = 0.213, P = 1.00, grade 1");
        a.grade_p = Some(3);
        a.c = f64::INFINITY;
        assert_eq!(a.text(), "fit: C = ∞, P = 1.00, grade 1 (P grade 3)");
    }

    #[test]
    fn forecast_continues_past_the_history_and_the_holdout_is_shaded() {
        let c = chart(Model::Classic, 4, 10);
        let svg = c.render(Size::DEFAULT);
        let doc = parse(&svg);
        let area = plot_area(&doc);
        let hist: Vec<(f64, f64)> = by_class(&doc, "gc-point").map(circle_centre).collect();
        assert_eq!(hist.len(), 24);
        assert!(hist.iter().all(|&(x, y)| area.contains(x, y)));
        let fc: Vec<(f64, f64)> = by_class(&doc, "gc-forecast-point")
            .map(circle_centre)
            .collect();
        assert_eq!(fc.len(), 10);
        assert!(fc.iter().all(|&(x, y)| area.contains(x, y)));
        // Step 1 of the forecast is one step after the last history point.
        let step = hist[23].0 - hist[22].0;
        assert!(
            (fc[0].0 - (hist[23].0 + step)).abs() < 0.2,
            "{} {}",
            fc[0].0,
            hist[23].0
        );
        assert!(fc.iter().all(|p| p.0 > hist[23].0));
        let shade = by_class(&doc, "gc-holdout-region")
            .next()
            .expect("a holdout region");
        let x0: f64 = shade.attribute("x").unwrap().parse().unwrap();
        let w: f64 = shade.attribute("width").unwrap().parse().unwrap();
        assert!(x0 > hist[19].0 && x0 < hist[20].0 && x0 + w > hist[23].0);
        assert_eq!(by_class(&doc, "gc-predicted").count(), 4);
        // The forecast line starts at the last fitted point.
        let line = by_class(&doc, "gc-forecast-line").next().unwrap();
        assert_eq!(points(line).len(), 11);
    }

    #[test]
    fn the_interval_band_and_the_threshold_line_are_drawn() {
        let s = series();
        let req = ForecastRequest {
            horizon: 10,
            threshold: Some(0.0062),
            ..ForecastRequest::default()
        };
        let report = forecast(&s, None, &req).expect("forecast");
        let c = ForecastChart::from_report("t", Term::N, &s, &report);
        assert_eq!(c.interval_lo.len(), 10);
        assert!(c.interval_lo.iter().zip(&c.forecast).all(|(lo, f)| lo < f));
        let svg = c.render(Size::DEFAULT);
        let doc = parse(&svg);
        assert_eq!(by_class(&doc, "gc-interval-80").count(), 1);
        assert_eq!(by_class(&doc, "gc-threshold").count(), 1);
        let texts = all_text(&doc);
        assert!(
            texts.iter().any(|t| t == "80 % prediction interval"),
            "{texts:?}"
        );
        assert!(
            texts.iter().any(|t| t.starts_with("threshold 0.0062")),
            "{texts:?}"
        );
    }

    #[test]
    fn improved_model_draws_the_smoothed_series() {
        let c = chart(Model::Improved, 0, 5);
        assert_eq!(c.smoothed.len() + c.smoothed_from, 24);
        let svg = c.render(Size::DEFAULT);
        let doc = parse(&svg);
        assert_eq!(by_class(&doc, "gc-smoothed-line").count(), 1);
        assert!(all_text(&doc).iter().any(|t| t == "smoothed"));
        assert_eq!(by_class(&doc, "gc-holdout-region").count(), 0);
    }

    #[test]
    fn explicit_x_and_bad_values() {
        let mut c = chart(Model::Classic, 0, 3);
        c.x = (0..24).map(|i| 0.5 * i as f64).collect();
        c.x_label = "time since first frame (h)".into();
        c.history[5] = f64::NAN;
        c.fitted[6] = f64::INFINITY;
        let svg = c.render(Size::new(600, 400));
        let doc = parse(&svg);
        assert_eq!(by_class(&doc, "gc-point").count(), 23);
        let fc: Vec<(f64, f64)> = by_class(&doc, "gc-forecast-point")
            .map(circle_centre)
            .collect();
        let area = plot_area(&doc);
        let (d0, d1) = domain(&doc, "x");
        let x_at = |v: f64| area.x + (v - d0) / (d1 - d0) * area.w;
        assert!((fc[2].0 - x_at(11.5 + 1.5)).abs() < 0.2);
        assert_eq!(by_class(&doc, "gc-fitted-line").count(), 2);
    }

    #[test]
    fn empty_history_says_no_data_and_escapes() {
        let c = ForecastChart {
            title: "a<b&c\"".into(),
            ..ForecastChart::default()
        };
        let svg = c.render(Size::DEFAULT);
        let doc = parse(&svg);
        let texts = all_text(&doc);
        assert!(texts.iter().any(|t| t == "no data"));
        assert!(texts.iter().any(|t| t == "a<b&c\""));
    }
}
