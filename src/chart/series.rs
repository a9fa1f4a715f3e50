//! The per-frame coefficient chart of a run: one IEEE 952 coefficient of
//! each frame against the frame's centre time since the start of the run,
//! points joined by lines, one line per axis, on linear axes.

use serde::{Deserialize, Serialize};

use super::Size;
use super::format::with_unit;
use super::legend::{Entry, Legend, Swatch};
use super::plot::{self, AxisSpec, PAD, Plot, polyline, runs};
use super::scale::{ScaleKind, extent};
use super::svg::Shape;
use super::theme::Role;
use crate::analysis::{AxisReport, FrameReport};
use crate::fit::Term;

/// One line: `y[i]` at `x[i]` (extra values of the longer one are ignored).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SeriesLine {
    /// Legend text (e.g. the axis name); lines without names get no legend
    /// entry when there is only one.
    pub name: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
}

/// Input of the series chart.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SeriesChart {
    pub title: String,
    /// Quantity on x, e.g. "time since start of run".
    pub x_name: String,
    /// Unit of x, e.g. "s"; the axis title reads "x_name (x_unit)".
    pub x_unit: String,
    /// Quantity on y, e.g. "N".
    pub y_name: String,
    /// Unit of y in the crate's ASCII form ("deg/sqrt(h)"); shown
    /// typographically ("deg/√h").
    pub y_unit: String,
    pub lines: Vec<SeriesLine>,
}

impl Default for SeriesChart {
    fn default() -> Self {
        SeriesChart {
            title: String::new(),
            x_name: "time since start of run".into(),
            x_unit: "s".into(),
            y_name: String::new(),
            y_unit: String::new(),
            lines: Vec::new(),
        }
    }
}

/// Most markers drawn on one chart; above it only the lines show.
const MAX_MARKERS: usize = 400;

impl SeriesChart {
    /// An empty chart of coefficient `term` against time since the start of
    /// the run (s), ready for [`SeriesChart::push_frames`].
    pub fn for_term(title: impl Into<String>, term: Term) -> Self {
        SeriesChart {
            title: title.into(),
            y_name: term.name().into(),
            y_unit: term.unit().into(),
            ..SeriesChart::default()
        }
    }

    /// Adds the line of `term` over `frames` (x = frame centre, s).
    pub fn push_frames(&mut self, name: impl Into<String>, frames: &[FrameReport], term: Term) {
        self.lines.push(SeriesLine {
            name: name.into(),
            x: frames.iter().map(|f| f.centre_s).collect(),
            y: frames.iter().map(|f| f.coefficients.get(term)).collect(),
        });
    }

    /// The chart of `term` over the frames of every axis of a report.
    pub fn from_axes(title: impl Into<String>, term: Term, axes: &[AxisReport]) -> Self {
        let mut chart = Self::for_term(title, term);
        for a in axes {
            chart.push_frames(a.name.clone(), &a.frames, term);
        }
        chart
    }

    /// Renders the chart as a standalone SVG document.
    pub fn render(&self, size: Size) -> String {
        let size = Size::new(size.width, size.height);
        let lin = ScaleKind::Linear;
        let placeable = |x: f64, y: f64| x.is_finite() && y.is_finite();
        let pairs: Vec<Vec<(f64, f64)>> = self
            .lines
            .iter()
            .map(|l| l.x.iter().copied().zip(l.y.iter().copied()).collect())
            .collect();
        let good: Vec<(f64, f64)> = pairs
            .iter()
            .flatten()
            .copied()
            .filter(|&(x, y)| placeable(x, y))
            .collect();
        let (Some(xe), Some(ye)) = (
            extent(lin, good.iter().map(|p| &p.0)),
            extent(lin, good.iter().map(|p| &p.1)),
        ) else {
            return plot::no_data(size, "frames", &self.title, "no frame coefficients to draw");
        };
        let named = self.lines.iter().filter(|l| !l.name.is_empty()).count();
        let entries: Vec<Entry> = if self.lines.len() > 1 || named > 0 {
            self.lines
                .iter()
                .enumerate()
                .map(|(i, l)| {
                    Entry::new(
                        Swatch::LineMarker {
                            role: Role::Series(i),
                            shape: Shape::Dot,
                        },
                        if l.name.is_empty() {
                            format!("series {}", i + 1)
                        } else {
                            l.name.clone()
                        },
                    )
                })
                .collect()
        } else {
            Vec::new()
        };
        let legend = Legend::layout(entries, size.width as f64 - 2.0 * PAD);
        let y_name = if self.y_name.is_empty() {
            "value"
        } else {
            &self.y_name
        };
        let plot = Plot::new(
            size,
            "frames",
            !self.title.is_empty(),
            &AxisSpec {
                kind: lin,
                extent: xe,
                label: with_unit(&self.x_name, &self.x_unit),
            },
            &AxisSpec {
                kind: lin,
                extent: ye,
                label: with_unit(y_name, &self.y_unit),
            },
            legend.height(),
        );
        let mut svg = plot::begin(size, "frames", &self.title);
        plot.defs(&mut svg);
        plot.grid(&mut svg);
        svg.elem("g")
            .attr("clip-path", &plot.clip())
            .attr("class", "gc-data-layer")
            .open();
        let markers = good.len() <= MAX_MARKERS;
        for (i, line) in pairs.iter().enumerate() {
            let mapped: Vec<Option<(f64, f64)>> = line
                .iter()
                .map(|&(x, y)| placeable(x, y).then(|| plot.px(x, y)).flatten())
                .collect();
            svg.elem("g")
                .attr("class", &format!("{} gc-series", Role::Series(i).class()))
                .open();
            polyline(
                &mut svg,
                &runs(mapped.iter().copied()),
                "gc-line",
                1.6,
                None,
            );
            if markers {
                for (x, y) in mapped.into_iter().flatten() {
                    svg.marker(Shape::Dot, x, y, 2.6, "gc-point");
                }
            }
            svg.close("g");
        }
        svg.close("g");
        plot.axes(&mut svg);
        legend.draw(&mut svg, Plot::legend_top(size, legend.height()));
        plot::end(svg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chart::test_support::*;
    use crate::fit::Coefficients;

    fn frames(n: usize) -> Vec<FrameReport> {
        (0..n)
            .map(|i| FrameReport {
                index: i,
                start_s: 20.0 * i as f64,
                end_s: 20.0 * (i + 1) as f64,
                centre_s: 20.0 * i as f64 + 10.0,
                coefficients: Coefficients {
                    n: 0.005 + 0.0001 * i as f64,
                    ..Coefficients::default()
                },
                ..FrameReport::default()
            })
            .collect()
    }

    #[test]
    fn renders_units_and_points_inside_the_area() {
        let mut c = SeriesChart::for_term("SN-9 run 4", Term::N);
        c.push_frames("x", &frames(30), Term::N);
        let svg = c.render(Size::DEFAULT);
        let doc = parse(&svg);
        let texts = all_text(&doc);
        assert!(texts.iter().any(|t| t == "N (deg/√h)"), "{texts:?}");
        assert!(texts.iter().any(|t| t == "time since start of run (s)"));
        assert!(texts.iter().any(|t| t == "x"), "the line's legend entry");
        let area = plot_area(&doc);
        let pts: Vec<(f64, f64)> = by_class(&doc, "gc-point").map(circle_centre).collect();
        assert_eq!(pts.len(), 30);
        assert!(pts.iter().all(|&(x, y)| area.contains(x, y)), "{pts:?}");
        // Increasing time left to right, increasing N bottom to top.
        assert!(pts.windows(2).all(|w| w[1].0 > w[0].0 && w[1].1 < w[0].1));
        assert_eq!(by_class(&doc, "gc-line").count(), 1);
        // Linear x ticks are round numbers of seconds.
        let xt: Vec<String> = by_class(&doc, "gc-xtick")
            .map(|n| n.text().unwrap_or_default().to_string())
            .collect();
        assert!(
            xt.contains(&"200".to_string()) || xt.contains(&"100".to_string()),
            "{xt:?}"
        );
    }

    #[test]
    fn several_axes_get_their_own_lines_and_gaps_break_lines() {
        let mut f = frames(10);
        f[4].coefficients.n = f64::NAN;
        let axes: Vec<AxisReport> = Vec::new();
        let mut c = SeriesChart::from_axes("", Term::N, &axes);
        c.push_frames("x", &f, Term::N);
        c.push_frames("y", &frames(10), Term::N);
        c.lines[1].y[0] = f64::INFINITY;
        let svg = c.render(Size::new(500, 300));
        let doc = parse(&svg);
        assert_eq!(by_class(&doc, "gc-point").count(), 18);
        assert_eq!(by_class(&doc, "gc-line").count(), 3);
        assert!(all_text(&doc).iter().any(|t| t == "y"));
    }

    #[test]
    fn empty_or_unplottable_input_says_no_data() {
        let mut c = SeriesChart::for_term("<run>", Term::B);
        let doc_text = c.render(Size::DEFAULT);
        assert!(all_text(&parse(&doc_text)).iter().any(|t| t == "no data"));
        c.lines.push(SeriesLine {
            name: "x".into(),
            x: vec![f64::NAN, 1.0],
            y: vec![1.0, f64::NEG_INFINITY],
        });
        let doc_text = c.render(Size::DEFAULT);
        let doc = parse(&doc_text);
        assert!(all_text(&doc).iter().any(|t| t == "no data"));
        assert!(all_text(&doc).iter().any(|t| t == "<run>"));
    }

    #[test]
    fn a_constant_series_gets_a_usable_axis() {
        let mut c = SeriesChart::for_term("", Term::Q);
        c.lines.push(SeriesLine {
            name: String::new(),
            x: vec![10.0, 30.0, 50.0],
            y: vec![0.5, 0.5, 0.5],
        });
        let doc_text = c.render(Size::DEFAULT);
        let doc = parse(&doc_text);
        let area = plot_area(&doc);
        let pts: Vec<(f64, f64)> = by_class(&doc, "gc-point").map(circle_centre).collect();
        assert_eq!(pts.len(), 3);
        assert!(
            pts.iter()
                .all(|&(x, y)| area.contains(x, y) && (y - pts[0].1).abs() < 1e-9)
        );
        assert!(all_text(&doc).iter().any(|t| t == "Q (arcsec)"));
    }
}
