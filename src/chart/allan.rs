//! The Allan deviation chart of a whole run: log-log overlapping Allan
//! deviation with its 68.3 % confidence band, the fitted IEEE Std 952
//! model, its five term asymptotes and the classic slope read-off points.
//!
//! The model is IEEE Std 952-1997 Annex C (see [`crate::fit::model`]):
//!
//! sigma^2(tau) = 3Q^2/tau^2 + N^2/tau + (2 ln2/pi) B^2 + K^2 tau/3 + R^2 tau^2/2
//!
//! in (deg/h, s) units. Each term alone is a straight line on log-log axes,
//! its asymptote: Q (quantization) slope -1, sigma = sqrt(3) Q / tau;
//! N (angle random walk) slope -1/2, sigma = N / sqrt(tau), so it reads N
//! at tau = 1 s; B (bias instability) flat at sqrt(2 ln2/pi) B = 0.664 B;
//! K (rate random walk) slope +1/2, sigma = K sqrt(tau/3), so it reads K at
//! tau = 3 s; R (rate ramp) slope +1, sigma = R tau / sqrt(2). Every value
//! drawn comes from the crate's own [`model::contributions`] and
//! [`model::adev`], and the read-offs from [`read_off`], in practical units
//! (the conversions are [`model::to_internal_factor`]).

use serde::{Deserialize, Serialize};

use super::Size;
use super::format::{DASH, compact, pretty_unit, significant, with_unit};
use super::legend::{Entry, Legend, Swatch};
use super::plot::{self, AxisSpec, PAD, Plot, polyline, runs};
use super::scale::{ScaleKind, extent, union};
use super::svg::{Shape, Svg};
use super::theme::Role;
use crate::allan::AllanCurve;
use crate::analysis::AxisReport;
use crate::fit::model;
use crate::fit::{Coefficients, ReadOff, Term, read_off};

/// Input of the Allan chart. `adev_lo`/`adev_hi` may be shorter than
/// `tau_s` (or empty): the band is drawn where both bounds exist.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct AllanChart {
    /// Shown at the top (escaped); e.g. "SN-0042 · run 17 · axis x".
    pub title: String,
    /// Averaging times, s, increasing.
    pub tau_s: Vec<f64>,
    /// Overlapping Allan deviation at each tau.
    pub adev: Vec<f64>,
    /// Lower 68.3 % bound.
    pub adev_lo: Vec<f64>,
    /// Upper 68.3 % bound.
    pub adev_hi: Vec<f64>,
    /// Unit of the deviation, for the axis title only: the model, the
    /// read-offs and the coefficient units assume deg/h over tau in s, as
    /// everywhere in the crate.
    pub adev_unit: String,
    /// IEEE 952 coefficients in practical units; `None`: no model curve,
    /// asymptotes or coefficient labels.
    pub coefficients: Option<Coefficients>,
}

impl Default for AllanChart {
    fn default() -> Self {
        AllanChart {
            title: String::new(),
            tau_s: Vec::new(),
            adev: Vec::new(),
            adev_lo: Vec::new(),
            adev_hi: Vec::new(),
            adev_unit: "deg/h".into(),
            coefficients: None,
        }
    }
}

/// The slope of `term`'s asymptote on log-log axes: -1, -1/2, 0, 1/2, 1.
pub fn asymptote_slope(term: Term) -> f64 {
    match term {
        Term::Q => -1.0,
        Term::N => -0.5,
        Term::B => 0.0,
        Term::K => 0.5,
        Term::R => 1.0,
    }
}

fn slope_text(term: Term) -> &'static str {
    match term {
        Term::Q => "−1",
        Term::N => "−½",
        Term::B => "0",
        Term::K => "+½",
        Term::R => "+1",
    }
}

/// Allan deviation (deg/h) of `term` alone at `tau` (s): the asymptote.
pub fn term_adev(c: &Coefficients, term: Term, tau: f64) -> f64 {
    model::contributions(&model::squared_internal(c), tau)[term.index()].sqrt()
}

/// Where a read-off was made and what it gave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReadOffPoint {
    pub term: Term,
    /// tau of the read-off, s.
    pub tau_s: f64,
    /// Allan deviation there, deg/h (on the slope line, or the minimum).
    pub adev: f64,
    /// The coefficient read, practical units.
    pub value: f64,
}

/// The read-off points of the crate's slope read-off: N on the slope -1/2
/// tangent at 1 s, K on the slope +1/2 tangent at 3 s, B at the flat
/// minimum. The literal readings of the curve at 1 s and 3 s are not
/// marked: without a tangent (no falling or rising part) they do not
/// measure N or K.
pub fn readoff_points(r: &ReadOff) -> Vec<ReadOffPoint> {
    let on_line = |term: Term, value: f64, tau: f64| ReadOffPoint {
        term,
        tau_s: tau,
        adev: term_adev(&only(term, value), term, tau),
        value,
    };
    let mut out = Vec::new();
    if let Some(n) = r.n_tangent {
        out.push(on_line(Term::N, n, 1.0));
    }
    if let Some(k) = r.k_tangent {
        out.push(on_line(Term::K, k, 3.0));
    }
    if let (Some(b), Some(tau)) = (r.b_flat_min, r.tau_at_min_s) {
        out.push(on_line(Term::B, b, tau));
    }
    out.retain(|p| p.adev.is_finite() && p.adev > 0.0 && p.value.is_finite());
    out
}

/// Coefficients with only `term` set.
fn only(term: Term, value: f64) -> Coefficients {
    let mut c = Coefficients::default();
    c.set(term, value);
    c
}

const ASYMPTOTE_DASH: &str = "7 4";
const TANGENT_DASH: &str = "2 3";

impl AllanChart {
    /// A chart of `curve` with the fitted `coefficients`, if any.
    pub fn new(
        title: impl Into<String>,
        curve: &AllanCurve,
        coefficients: Option<Coefficients>,
    ) -> Self {
        AllanChart {
            title: title.into(),
            tau_s: curve.tau_s.clone(),
            adev: curve.adev.clone(),
            adev_lo: curve.adev_lo.clone(),
            adev_hi: curve.adev_hi.clone(),
            coefficients,
            ..AllanChart::default()
        }
    }

    /// The whole-run chart of one axis of an analysis report.
    pub fn from_axis(title: impl Into<String>, axis: &AxisReport) -> Self {
        Self::new(title, &axis.allan, Some(axis.coefficients))
    }

    /// Indices of the drawable points: tau and deviation finite and
    /// positive, tau strictly increasing.
    fn valid(&self) -> Vec<usize> {
        let mut out = Vec::new();
        let mut last = 0.0;
        for (i, (&t, &s)) in self.tau_s.iter().zip(&self.adev).enumerate() {
            if t.is_finite() && t > last && s.is_finite() && s > 0.0 {
                out.push(i);
                last = t;
            }
        }
        out
    }

    fn bound(v: &[f64], i: usize) -> Option<f64> {
        v.get(i).copied().filter(|b| b.is_finite() && *b > 0.0)
    }

    /// The fitted terms (coefficient finite and positive).
    fn drawn_terms(&self) -> Vec<Term> {
        match &self.coefficients {
            Some(c) => Term::ALL
                .into_iter()
                .filter(|&t| c.get(t).is_finite() && c.get(t) > 0.0)
                .collect(),
            None => Vec::new(),
        }
    }

    /// Renders the chart as a standalone SVG document.
    pub fn render(&self, size: Size) -> String {
        let size = Size::new(size.width, size.height);
        let valid = self.valid();
        if valid.is_empty() {
            return plot::no_data(
                size,
                "allan",
                &self.title,
                "no Allan deviation points to draw",
            );
        }
        let taus: Vec<f64> = valid.iter().map(|&i| self.tau_s[i]).collect();
        let devs: Vec<f64> = valid.iter().map(|&i| self.adev[i]).collect();
        let band: Vec<Option<(f64, f64, f64)>> = valid
            .iter()
            .map(|&i| {
                let (lo, hi) = (
                    Self::bound(&self.adev_lo, i)?,
                    Self::bound(&self.adev_hi, i)?,
                );
                (lo <= hi).then_some((self.tau_s[i], lo, hi))
            })
            .collect();
        let readoff = readoff_points(&read_off(&taus, &devs));
        let terms = self.drawn_terms();
        // Only the drawn terms enter the model curve.
        let coefs = self.coefficients.map_or_else(Coefficients::default, |c| {
            Coefficients::from_array(
                Term::ALL.map(|t| if terms.contains(&t) { c.get(t) } else { 0.0 }),
            )
        });

        let log = ScaleKind::Log10;
        let x_extent = union(
            extent(log, &taus),
            extent(log, readoff.iter().map(|p| &p.tau_s)),
        );
        let band_values: Vec<f64> = band
            .iter()
            .flatten()
            .flat_map(|&(_, lo, hi)| [lo, hi])
            .collect();
        let y_extent = union(
            union(extent(log, &devs), extent(log, &band_values)),
            extent(log, readoff.iter().map(|p| &p.adev)),
        );
        let (Some(x_extent), Some(y_extent)) = (x_extent, y_extent) else {
            return plot::no_data(
                size,
                "allan",
                &self.title,
                "no Allan deviation points to draw",
            );
        };

        let legend = Legend::layout(
            self.legend_entries(&terms, &readoff, band.iter().any(Option::is_some)),
            size.width as f64 - 2.0 * PAD,
        );
        let plot = Plot::new(
            size,
            "allan",
            !self.title.is_empty(),
            &AxisSpec {
                kind: log,
                extent: x_extent,
                label: "τ (s)".into(),
            },
            &AxisSpec {
                kind: log,
                extent: y_extent,
                label: with_unit("σ(τ)", &self.adev_unit),
            },
            legend.height(),
        );

        let mut svg = plot::begin(size, "allan", &self.title);
        plot.defs(&mut svg);
        plot.grid(&mut svg);
        svg.elem("g")
            .attr("clip-path", &plot.clip())
            .attr("class", "gc-data-layer")
            .open();
        draw_band(&mut svg, &plot, &band);
        for &t in &terms {
            draw_asymptote(&mut svg, &plot, &coefs, t);
        }
        if !terms.is_empty() {
            draw_model(&mut svg, &plot, &coefs);
        }
        draw_measured(&mut svg, &plot, &taus, &devs);
        draw_readoffs(&mut svg, &plot, &readoff, &taus, &devs);
        svg.close("g");
        draw_term_tags(&mut svg, &plot, &coefs, &terms);
        plot.axes(&mut svg);
        legend.draw(&mut svg, Plot::legend_top(size, legend.height()));
        plot::end(svg)
    }

    fn legend_entries(&self, terms: &[Term], readoff: &[ReadOffPoint], band: bool) -> Vec<Entry> {
        let mut e = vec![Entry::new(
            Swatch::LineMarker {
                role: Role::Data,
                shape: Shape::Dot,
            },
            "σ(τ) measured",
        )];
        if band {
            e.push(Entry::new(
                Swatch::Area {
                    role: Role::Data,
                    opacity_class: "gc-band",
                },
                "68.3 % confidence",
            ));
        }
        if !terms.is_empty() {
            e.push(Entry::new(
                Swatch::Line {
                    role: Role::Fg,
                    width: 2.0,
                    dash: None,
                },
                "IEEE 952 fit (the coefficients to quote)",
            ));
        }
        if let Some(c) = &self.coefficients {
            for &t in terms {
                e.push(Entry::new(
                    Swatch::Line {
                        role: Role::Term(t),
                        width: 1.5,
                        dash: Some(ASYMPTOTE_DASH),
                    },
                    coefficient_text(t, c.get(t)),
                ));
            }
            let unresolved: Vec<String> = Term::ALL
                .into_iter()
                .filter(|t| !terms.contains(t))
                .map(|t| coefficient_text(t, f64::NAN))
                .collect();
            if !unresolved.is_empty() {
                e.push(Entry::new(
                    Swatch::Note,
                    format!("not resolved: {}", unresolved.join(", ")),
                ));
            }
        }
        for p in readoff {
            let at = match p.term {
                Term::B => format!("minimum, τ = {} s", compact(p.tau_s, 3)),
                _ => format!("τ = {} s", compact(p.tau_s, 3)),
            };
            e.push(Entry::new(
                Swatch::Marker {
                    role: Role::Fg,
                    shape: Shape::Diamond,
                },
                format!(
                    "slope read-off {} ({at}; a cross-check)",
                    coefficient_text(p.term, p.value)
                ),
            ));
        }
        e
    }
}

/// "N = 0.00500 deg/√h"; "N = -" when it is not resolved (not finite).
pub fn coefficient_text(term: Term, value: f64) -> String {
    if !value.is_finite() {
        return format!("{} = {DASH}", term.name());
    }
    format!(
        "{} = {} {}",
        term.name(),
        significant(value, 3),
        pretty_unit(term.unit())
    )
}

fn draw_band(svg: &mut Svg, plot: &Plot, band: &[Option<(f64, f64, f64)>]) {
    let mut upper: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    let mut lower: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    for b in band {
        let mapped = b.and_then(|(t, lo, hi)| Some((plot.px(t, hi)?, plot.px(t, lo)?)));
        match mapped {
            Some((u, l)) => {
                upper.last_mut().expect("never empty").push(u);
                lower.last_mut().expect("never empty").push(l);
            }
            None => {
                upper.push(Vec::new());
                lower.push(Vec::new());
            }
        }
    }
    svg.elem("g").attr("class", Role::Data.class()).open();
    for (u, l) in upper.iter().zip(&lower).filter(|(u, _)| u.len() >= 2) {
        let mut pts = u.clone();
        pts.extend(l.iter().rev());
        svg.elem("polygon")
            .attr("class", "gc-band")
            .points(&pts)
            .attr("fill", "currentColor")
            .attr("fill-opacity", "0.2")
            .attr("stroke", "none")
            .end();
    }
    svg.close("g");
}

fn draw_asymptote(svg: &mut Svg, plot: &Plot, c: &Coefficients, term: Term) {
    let (t0, t1) = plot.x.domain;
    let (Some(a), Some(b)) = (
        plot.px(t0, term_adev(c, term, t0)),
        plot.px(t1, term_adev(c, term, t1)),
    ) else {
        return;
    };
    svg.elem("g").attr("class", Role::Term(term).class()).open();
    svg.elem("line")
        .attr("class", "gc-asymptote")
        .attr("data-term", term.name())
        .num("x1", a.0)
        .num("y1", a.1)
        .num("x2", b.0)
        .num("y2", b.1)
        .attr("stroke", "currentColor")
        .num("stroke-width", 1.5)
        .attr("stroke-dasharray", ASYMPTOTE_DASH)
        .end();
    svg.close("g");
}

/// `n` taus log-spaced over the x domain.
fn tau_grid(plot: &Plot, n: usize) -> impl Iterator<Item = f64> {
    let (l0, l1) = (plot.x.domain.0.log10(), plot.x.domain.1.log10());
    (0..n).map(move |i| 10f64.powf(l0 + (l1 - l0) * i as f64 / (n - 1) as f64))
}

fn draw_model(svg: &mut Svg, plot: &Plot, c: &Coefficients) {
    let points = tau_grid(plot, 241).map(|t| plot.px(t, model::adev(c, t)));
    svg.elem("g").attr("class", Role::Fg.class()).open();
    polyline(svg, &runs(points), "gc-model", 2.0, None);
    svg.close("g");
}

fn draw_measured(svg: &mut Svg, plot: &Plot, taus: &[f64], devs: &[f64]) {
    let points: Vec<Option<(f64, f64)>> = taus
        .iter()
        .zip(devs)
        .map(|(&t, &s)| plot.px(t, s))
        .collect();
    svg.elem("g").attr("class", Role::Data.class()).open();
    polyline(svg, &runs(points.iter().copied()), "gc-measured", 1.5, None);
    if points.len() <= 400 {
        for (x, y) in points.into_iter().flatten() {
            svg.marker(Shape::Dot, x, y, 2.4, "gc-point");
        }
    }
    svg.close("g");
}

/// The tau at which the slope line through `p` touches the measured curve
/// from below (the point of the curve closest to the line in ratio).
fn touch_tau(p: &ReadOffPoint, taus: &[f64], devs: &[f64]) -> Option<f64> {
    let slope = asymptote_slope(p.term);
    taus.iter()
        .zip(devs)
        .map(|(&t, &s)| (t, s / (p.adev * (t / p.tau_s).powf(slope))))
        .filter(|(_, r)| r.is_finite())
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(t, _)| t)
}

fn draw_readoffs(svg: &mut Svg, plot: &Plot, readoff: &[ReadOffPoint], taus: &[f64], devs: &[f64]) {
    svg.elem("g").attr("class", Role::Fg.class()).open();
    for p in readoff {
        // The slope line the value was read on, from the read-off tau to
        // where it touches the curve, a little past both.
        let slope = asymptote_slope(p.term);
        let touch = touch_tau(p, taus, devs).unwrap_or(p.tau_s);
        let beyond = 10f64.powf(0.3);
        let seg = [p.tau_s.min(touch) / beyond, p.tau_s.max(touch) * beyond]
            .map(|t| plot.px(t, p.adev * (t / p.tau_s).powf(slope)));
        if let [Some(a), Some(b)] = seg {
            svg.elem("line")
                .attr("class", "gc-readoff-line")
                .attr("data-term", p.term.name())
                .num("x1", a.0)
                .num("y1", a.1)
                .num("x2", b.0)
                .num("y2", b.1)
                .attr("stroke", "currentColor")
                .num("stroke-width", 1.2)
                .attr("stroke-dasharray", TANGENT_DASH)
                .end();
        }
        if let Some((x, y)) = plot.px(p.tau_s, p.adev) {
            svg.marker(
                Shape::Diamond,
                x,
                y,
                4.0,
                &format!("gc-readoff gc-readoff-{}", p.term.name().to_lowercase()),
            );
        }
    }
    svg.close("g");
}

/// A letter tag ("N −½") on each visible asymptote, where that term
/// contributes most of the model within the plot, avoiding other tags.
fn draw_term_tags(svg: &mut Svg, plot: &Plot, c: &Coefficients, terms: &[Term]) {
    let x = model::squared_internal(c);
    let a = plot.area;
    let mut placed: Vec<(f64, f64)> = Vec::new();
    let (tag_w, tag_h) = (34.0, 16.0);
    for &term in terms {
        let mut candidates: Vec<(f64, f64, f64)> = tau_grid(plot, 61)
            .filter_map(|t| {
                let contrib = model::contributions(&x, t);
                let total: f64 = contrib.iter().sum();
                let share = contrib[term.index()] / total;
                let (px, py) = plot.px(t, contrib[term.index()].sqrt())?;
                let inside = px >= a.x + tag_w / 2.0 + 2.0
                    && px <= a.right() - tag_w / 2.0 - 2.0
                    && py >= a.y + tag_h + 4.0
                    && py <= a.bottom() - 4.0;
                (inside && share.is_finite()).then_some((share, px, py))
            })
            .collect();
        candidates.sort_by(|p, q| q.0.total_cmp(&p.0));
        let free = |px: f64, py: f64| {
            placed
                .iter()
                .all(|&(qx, qy)| (qx - px).abs() > tag_w || (qy - py).abs() > tag_h)
        };
        let Some(&(_, px, py)) = candidates.iter().find(|&&(_, px, py)| free(px, py - 6.0)) else {
            continue;
        };
        placed.push((px, py - 6.0));
        svg.elem("g").attr("class", Role::Term(term).class()).open();
        svg.elem("text")
            .attr("class", "gc-term-tag gc-halo")
            .attr("data-term", term.name())
            .num("x", px)
            .num("y", py - 6.0)
            .attr("text-anchor", "middle")
            .num("font-size", 12.0)
            .attr("font-weight", "700")
            .attr("fill", "currentColor")
            .attr("stroke", "#ffffff")
            .num("stroke-width", 3.0)
            .attr("paint-order", "stroke")
            .attr("stroke-linejoin", "round")
            .text(&format!("{} {}", term.name(), slope_text(term)));
        svg.close("g");
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chart::test_support::*;

    fn coefs() -> Coefficients {
        Coefficients {
            q: 0.5,
            n: 0.005,
            b: 0.003,
            k: 0.05,
            r: 0.0,
        }
    }

    /// A curve that follows the model exactly, with a +-10 % band.
    fn model_chart() -> AllanChart {
        let c = coefs();
        let tau_s: Vec<f64> = (0..=50)
            .map(|i| 10f64.powf(-2.0 + 5.0 * i as f64 / 50.0))
            .collect();
        let adev: Vec<f64> = tau_s.iter().map(|&t| model::adev(&c, t)).collect();
        AllanChart {
            title: "SN-1 run 2 axis x".into(),
            adev_lo: adev.iter().map(|s| s * 0.9).collect(),
            adev_hi: adev.iter().map(|s| s * 1.1).collect(),
            tau_s,
            adev,
            coefficients: Some(c),
            ..AllanChart::default()
        }
    }

    #[test]
    fn asymptotes_have_the_ieee952_slopes_and_values() {
        let c = coefs();
        for t in [Term::Q, Term::N, Term::B, Term::K] {
            let (s1, s10) = (term_adev(&c, t, 1.0), term_adev(&c, t, 10.0));
            assert!(
                ((s10 / s1).log10() - asymptote_slope(t)).abs() < 1e-12,
                "{t:?}"
            );
        }
        // The classic readings: N at 1 s (deg/h = 60 deg/sqrt(h) * ...),
        // K at 3 s, B flat at 0.664 B, Q sqrt(3) Q / tau.
        assert!((term_adev(&c, Term::N, 1.0) - 60.0 * c.n).abs() < 1e-12);
        assert!((term_adev(&c, Term::K, 3.0) - c.k / 60.0).abs() < 1e-15);
        assert!((term_adev(&c, Term::B, 123.0) - 0.6643 * c.b).abs() < 1e-6);
        assert!((term_adev(&c, Term::Q, 2.0) - 3f64.sqrt() * c.q / 2.0).abs() < 1e-12);
        let r = Coefficients {
            r: 0.01,
            ..Coefficients::default()
        };
        assert!(
            (term_adev(&r, Term::R, 7200.0) - 0.01 / 3600.0 * 7200.0 / 2f64.sqrt()).abs() < 1e-12
        );
    }

    #[test]
    fn renders_well_formed_with_units_and_labelled_asymptotes() {
        let svg = model_chart().render(Size::DEFAULT);
        let doc = parse(&svg);
        let texts = all_text(&doc);
        assert!(texts.iter().any(|t| t == "τ (s)"), "{texts:?}");
        assert!(texts.iter().any(|t| t == "σ(τ) (deg/h)"));
        for label in [
            "Q = 0.500 arcsec",
            "N = 0.00500 deg/√h",
            "B = 0.00300 deg/h",
            "K = 0.0500 deg/h/√h",
            "not resolved: R = -",
            "68.3 % confidence",
            "IEEE 952 fit (the coefficients to quote)",
        ] {
            assert!(texts.iter().any(|t| t == label), "{label} not in {texts:?}");
        }
        let asymptotes: Vec<_> = by_class(&doc, "gc-asymptote").collect();
        assert_eq!(asymptotes.len(), 4);
        assert!(
            asymptotes
                .iter()
                .all(|n| n.attribute("data-term") != Some("R"))
        );
        assert!(by_class(&doc, "gc-term-tag").count() >= 3);
        assert_eq!(by_class(&doc, "gc-model").count(), 1);
        assert_eq!(
            by_class(&doc, "gc-band")
                .filter(|n| n.tag_name().name() == "polygon")
                .count(),
            1
        );
        assert_eq!(doc.root_element().attribute("width"), Some("800"));
    }

    #[test]
    fn asymptote_lines_rise_at_their_slopes_in_pixels() {
        let svg = model_chart().render(Size::DEFAULT);
        let doc = parse(&svg);
        let area = plot_area(&doc);
        // Both axes span whole decades; x: 1e-2..1e3 (5), y: decades of
        // the data and band.
        let (x_dec, y_dec) = (decades(&doc, "x"), decades(&doc, "y"));
        assert_eq!(x_dec, 5.0);
        for line in by_class(&doc, "gc-asymptote") {
            let term: Term = line.attribute("data-term").unwrap().parse().unwrap();
            let f = |k| line.attribute(k).unwrap().parse::<f64>().unwrap();
            let dx = (f("x2") - f("x1")) / area.w * x_dec;
            let dy = -(f("y2") - f("y1")) / area.h * y_dec;
            assert!(
                (dy / dx - asymptote_slope(term)).abs() < 0.01,
                "{term:?}: {}",
                dy / dx
            );
        }
    }

    #[test]
    fn points_and_readoffs_map_inside_the_plot_area() {
        let svg = model_chart().render(Size::DEFAULT);
        let doc = parse(&svg);
        let area = plot_area(&doc);
        let points: Vec<(f64, f64)> = by_class(&doc, "gc-point").map(circle_centre).collect();
        assert_eq!(points.len(), 51);
        assert!(
            points.iter().all(|&(x, y)| area.contains(x, y)),
            "{points:?} {area:?}"
        );
        // Leftmost point on the left edge, rightmost on the right edge.
        assert!((points[0].0 - area.x).abs() < 0.11);
        assert!((points[50].0 - area.right()).abs() < 0.11);
        for term in ["n", "k", "b"] {
            let d = by_class(&doc, &format!("gc-readoff-{term}"))
                .next()
                .unwrap_or_else(|| panic!("no {term} read-off"));
            let (x, y) = polygon_centre(d);
            assert!(area.contains(x, y), "{term}: {x},{y}");
        }
        let texts = all_text(&doc);
        assert!(
            texts.iter().any(|t| t.starts_with("slope read-off N = ")
                && t.ends_with("deg/√h (τ = 1 s; a cross-check)")),
            "{texts:?}"
        );
        assert!(
            texts
                .iter()
                .any(|t| t.starts_with("slope read-off K = ") && t.contains("(τ = 3 s;"))
        );
        assert!(
            texts
                .iter()
                .any(|t| t.starts_with("slope read-off B = ") && t.contains("minimum"))
        );
    }

    #[test]
    fn readoff_points_sit_on_their_slope_lines() {
        let r = ReadOff {
            n_tangent: Some(0.005),
            n_at_1s: Some(0.006),
            k_tangent: Some(0.0004),
            b_flat_min: Some(0.003),
            tau_at_min_s: Some(40.0),
            ..ReadOff::default()
        };
        let p = readoff_points(&r);
        assert_eq!(p.len(), 3);
        assert_eq!((p[0].term, p[0].tau_s), (Term::N, 1.0));
        assert!((p[0].adev - 0.3).abs() < 1e-12);
        assert_eq!((p[1].term, p[1].tau_s), (Term::K, 3.0));
        assert!((p[1].adev - 0.0004 / 60.0).abs() < 1e-15);
        assert!((p[2].adev - 0.003 * model::FLICKER_FACTOR.sqrt()).abs() < 1e-15);
        assert!(readoff_points(&ReadOff::default()).is_empty());
        let literal_only = ReadOff {
            n_at_1s: Some(0.006),
            k_at_3s: Some(20.0),
            ..ReadOff::default()
        };
        assert!(readoff_points(&literal_only).is_empty());
    }

    #[test]
    fn tangent_lines_reach_the_curve_where_they_touch_it() {
        let c = model_chart();
        let r = read_off(&c.tau_s, &c.adev);
        let p = readoff_points(&r);
        let n = p.iter().find(|p| p.term == Term::N).unwrap();
        let k = p.iter().find(|p| p.term == Term::K).unwrap();
        let tn = touch_tau(n, &c.tau_s, &c.adev).unwrap();
        let tk = touch_tau(k, &c.tau_s, &c.adev).unwrap();
        // The -1/2 tangent touches where N dominates, the +1/2 one where K
        // does, on either side of the minimum.
        let tau_min = r.tau_at_min_s.unwrap();
        assert!(
            tn > 1.0 && tn < tau_min && tk > tau_min,
            "{tn} {tau_min} {tk}"
        );
        let i = c.tau_s.iter().position(|&t| t == tn).unwrap();
        assert!((c.adev[i] - n.adev / tn.sqrt()).abs() < 1e-12 * c.adev[i].max(1.0));
        let svg = c.render(Size::DEFAULT);
        let doc = parse(&svg);
        assert_eq!(by_class(&doc, "gc-readoff-line").count(), 3);
    }

    #[test]
    fn bad_values_are_skipped_and_empty_input_says_no_data() {
        let mut c = model_chart();
        c.tau_s[3] = 0.0;
        c.tau_s[4] = -1.0;
        c.adev[5] = f64::NAN;
        c.adev[6] = 0.0;
        c.adev[7] = f64::INFINITY;
        c.adev_lo[10] = -1.0;
        c.adev_hi[11] = f64::NAN;
        c.adev_lo.truncate(30);
        let doc_text = c.render(Size::new(640, 400));
        let doc = parse(&doc_text);
        assert_eq!(by_class(&doc, "gc-point").count(), 51 - 5);
        // The band breaks at 10 and 11 and stops at 30: two polygons.
        assert_eq!(
            by_class(&doc, "gc-band")
                .filter(|n| n.tag_name().name() == "polygon")
                .count(),
            2
        );

        for empty in [
            AllanChart::default(),
            AllanChart {
                tau_s: vec![0.0, -1.0, f64::NAN],
                adev: vec![1.0, 1.0, 1.0],
                coefficients: Some(coefs()),
                ..AllanChart::default()
            },
        ] {
            let svg = empty.render(Size::DEFAULT);
            let doc = parse(&svg);
            assert!(all_text(&doc).iter().any(|t| t == "no data"), "{svg}");
        }
    }

    #[test]
    fn a_single_point_and_no_fit_still_render() {
        let c = AllanChart {
            tau_s: vec![1.0],
            adev: vec![0.3],
            ..AllanChart::default()
        };
        let doc_text = c.render(Size::DEFAULT);
        let doc = parse(&doc_text);
        assert_eq!(by_class(&doc, "gc-point").count(), 1);
        assert_eq!(by_class(&doc, "gc-asymptote").count(), 0);
    }

    #[test]
    fn titles_are_escaped() {
        let c = AllanChart {
            title: r#"SN <x> & "y" ' "#.into(),
            ..model_chart()
        };
        let svg = c.render(Size::DEFAULT);
        assert!(svg.contains("SN &lt;x&gt; &amp; &quot;y&quot; &apos;"));
        let doc = parse(&svg);
        let texts = all_text(&doc);
        assert_eq!(
            texts.iter().filter(|t| *t == r#"SN <x> & "y" ' "#).count(),
            2,
            "{texts:?}"
        );
    }

    #[test]
    fn builds_from_a_curve() {
        let curve = AllanCurve {
            tau_s: vec![0.1, 1.0, 10.0],
            m: vec![1, 10, 100],
            adev: vec![3.0, 1.0, 0.4],
            adev_lo: vec![2.9, 0.9, 0.3],
            adev_hi: vec![3.1, 1.1, 0.6],
            n_terms: vec![100, 10, 1],
            alpha: vec![0, 0, 0],
            edf: vec![100.0, 10.0, 1.0],
            n_phase: 1001,
        };
        let c = AllanChart::new("t", &curve, Some(coefs()));
        assert_eq!(c.tau_s, curve.tau_s);
        assert_eq!(c.adev_hi, curve.adev_hi);
        assert_eq!(c.adev_unit, "deg/h");
        parse(&c.render(Size::DEFAULT));
    }
}
