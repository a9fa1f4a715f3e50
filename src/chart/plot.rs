//! The frame every chart shares: the SVG document around it (root element,
//! stylesheet, opaque background, title), the "no data" document, the
//! layout of the plot area from the tick labels and the legend below it,
//! the data-to-pixel map, and the axes (grid, ticks, tick labels, axis
//! titles with units).

use super::Size;
use super::format::{text_width, truncate};
use super::scale::{Scale, ScaleKind, Tick, linear_axis, log_decades, log_ticks};
use super::svg::Svg;
use super::theme::{LIGHT_BACKGROUND, LIGHT_FOREGROUND, Role, stylesheet};

/// Outer padding, px.
pub const PAD: f64 = 12.0;
pub const TITLE_FONT: f64 = 15.0;
pub const LABEL_FONT: f64 = 13.0;
pub const TICK_FONT: f64 = 11.0;
const TICK_LEN: f64 = 5.0;
const FONT_FAMILY: &str = "system-ui, -apple-system, 'Segoe UI', Roboto, 'Helvetica Neue', 'DejaVu Sans', Arial, sans-serif";

/// A rectangle in pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    pub x: f64,
    pub y: f64,
    pub w: f64,
    pub h: f64,
}

impl Rect {
    pub fn right(&self) -> f64 {
        self.x + self.w
    }
    pub fn bottom(&self) -> f64 {
        self.y + self.h
    }
    /// Whether (x, y) lies inside or on the edge.
    #[cfg(test)]
    pub fn contains(&self, x: f64, y: f64) -> bool {
        x >= self.x - 1e-6
            && x <= self.right() + 1e-6
            && y >= self.y - 1e-6
            && y <= self.bottom() + 1e-6
    }
}

/// Starts a chart document: root element, stylesheet, background and the
/// visible title. `kind` names the chart ("allan", "frames", "forecast").
pub fn begin(size: Size, kind: &str, title: &str) -> Svg {
    let (w, h) = (size.width as f64, size.height as f64);
    let mut svg = Svg::new();
    svg.elem("svg")
        .attr("xmlns", "http://www.w3.org/2000/svg")
        .attr("class", &format!("gc gc-{kind}"))
        .num("width", w)
        .num("height", h)
        .attr("viewBox", &format!("0 0 {} {}", size.width, size.height))
        .attr("role", "img")
        .attr("font-family", FONT_FAMILY)
        .attr("color", LIGHT_FOREGROUND)
        .open();
    svg.elem("title")
        .text(if title.is_empty() { kind } else { title });
    svg.raw("<style>");
    // The stylesheet is a constant of this module: no user text, and no
    // character that needs escaping in element content.
    svg.raw(&stylesheet());
    svg.raw("</style>");
    svg.elem("rect")
        .attr("class", "gc-bg")
        .num("width", w)
        .num("height", h)
        .attr("fill", LIGHT_BACKGROUND)
        .end();
    if !title.is_empty() {
        let max_chars = ((w - 2.0 * PAD) / (TITLE_FONT * 0.6)).max(4.0) as usize;
        svg.elem("text")
            .attr("class", "gc-title")
            .num("x", PAD)
            .num("y", PAD + TITLE_FONT)
            .num("font-size", TITLE_FONT)
            .attr("font-weight", "600")
            .attr("fill", "currentColor")
            .text(&truncate(title, max_chars));
    }
    svg
}

/// Closes a document started by [`begin`].
pub fn end(mut svg: Svg) -> String {
    svg.close("svg");
    svg.finish()
}

/// A complete document with the title and a centred "no data" note
/// (`detail`, if any, on a second line).
pub fn no_data(size: Size, kind: &str, title: &str, detail: &str) -> String {
    let mut svg = begin(size, kind, title);
    let (cx, cy) = (size.width as f64 / 2.0, size.height as f64 / 2.0);
    svg.elem("g").attr("class", Role::Muted.class()).open();
    svg.elem("text")
        .attr("class", "gc-no-data")
        .num("x", cx)
        .num("y", cy)
        .attr("text-anchor", "middle")
        .num("font-size", 16.0)
        .attr("fill", "currentColor")
        .text("no data");
    if !detail.is_empty() {
        let max_chars = ((size.width as f64 - 2.0 * PAD) / (LABEL_FONT * 0.6)) as usize;
        svg.elem("text")
            .num("x", cx)
            .num("y", cy + 22.0)
            .attr("text-anchor", "middle")
            .num("font-size", LABEL_FONT)
            .attr("fill", "currentColor")
            .text(&truncate(detail, max_chars));
    }
    svg.close("g");
    end(svg)
}

/// What an axis shows: how it maps, the data extent it must cover and its
/// title (with the unit).
#[derive(Debug, Clone, PartialEq)]
pub struct AxisSpec {
    pub kind: ScaleKind,
    pub extent: (f64, f64),
    pub label: String,
}

/// The laid-out plot: area, scales, ticks and axis titles.
#[derive(Debug, Clone)]
pub struct Plot {
    pub area: Rect,
    pub x: Scale,
    pub y: Scale,
    x_ticks: Vec<Tick>,
    y_ticks: Vec<Tick>,
    x_label: String,
    y_label: String,
    clip_id: String,
}

/// Domain and ticks of one axis spanning `length` px.
fn axis_ticks(spec: &AxisSpec, length: f64, px_per_label: f64) -> ((f64, f64), Vec<Tick>) {
    let (min, max) = spec.extent;
    let labels = (length / px_per_label).floor().clamp(2.0, 12.0) as usize;
    match spec.kind {
        ScaleKind::Log10 => {
            let (lo, hi) = log_decades(min, max);
            (
                (10f64.powi(lo), 10f64.powi(hi)),
                log_ticks(lo, hi, labels.max(3)),
            )
        }
        ScaleKind::Linear => linear_axis(min, max, labels.clamp(3, 10)),
    }
}

fn widest_label(ticks: &[Tick], font: f64) -> f64 {
    ticks
        .iter()
        .map(|t| text_width(&t.label, font))
        .fold(0.0, f64::max)
}

impl Plot {
    /// Lays out a plot on a chart of `size` with a title row when
    /// `has_title` and `legend_height` px of legend at the bottom.
    pub fn new(
        size: Size,
        kind: &str,
        has_title: bool,
        x: &AxisSpec,
        y: &AxisSpec,
        legend_height: f64,
    ) -> Plot {
        let (w, h) = (size.width as f64, size.height as f64);
        let top = PAD + if has_title { TITLE_FONT + 12.0 } else { 6.0 };
        let bottom = PAD + legend_height + LABEL_FONT + 10.0 + TICK_FONT + 4.0 + TICK_LEN;
        let plot_h = (h - top - bottom).max(40.0);
        let (y_domain, y_ticks) = axis_ticks(y, plot_h, 36.0);
        let left = PAD + LABEL_FONT + 10.0 + widest_label(&y_ticks, TICK_FONT) + 4.0 + TICK_LEN;
        let right = PAD + 18.0;
        let plot_w = (w - left - right).max(60.0);
        // Linear x labels can be wide ("0.00495"): fewer of them until they
        // fit with room between.
        let mut px_per_label = 80.0;
        let (x_domain, x_ticks) = loop {
            let (d, t) = axis_ticks(x, plot_w, px_per_label);
            let labelled = t.iter().filter(|t| !t.label.is_empty()).count().max(1) as f64;
            let need = labelled * (widest_label(&t, TICK_FONT) + 12.0);
            if need <= plot_w || px_per_label > plot_w {
                break (d, t);
            }
            px_per_label *= 1.4;
        };
        let area = Rect {
            x: left,
            y: top,
            w: plot_w,
            h: plot_h,
        };
        Plot {
            area,
            x: Scale::new(x.kind, x_domain, (area.x, area.right())),
            y: Scale::new(y.kind, y_domain, (area.bottom(), area.y)),
            x_ticks,
            y_ticks,
            x_label: x.label.clone(),
            y_label: y.label.clone(),
            clip_id: format!("gc-clip-{kind}-{}x{}", size.width, size.height),
        }
    }

    /// Pixel position of the data point (x, y), `None` if an axis cannot
    /// place it (it may still lie outside the area: callers clip).
    pub fn px(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        Some((self.x.map(x)?, self.y.map(y)?))
    }

    /// The `clip-path` attribute value confining drawing to the area.
    pub fn clip(&self) -> String {
        format!("url(#{})", self.clip_id)
    }

    /// Writes the clip path definition; call once before drawing data.
    pub fn defs(&self, svg: &mut Svg) {
        svg.raw("<defs>");
        svg.elem("clipPath").attr("id", &self.clip_id).open();
        svg.elem("rect")
            .num("x", self.area.x)
            .num("y", self.area.y)
            .num("width", self.area.w)
            .num("height", self.area.h)
            .end();
        svg.close("clipPath");
        svg.raw("</defs>");
    }

    /// Grid lines under the data.
    pub fn grid(&self, svg: &mut Svg) {
        let a = self.area;
        svg.elem("g")
            .attr("class", &format!("{} gc-gridlines", Role::Grid.class()))
            .attr("stroke", "currentColor")
            .num("stroke-width", 1.0)
            .open();
        for t in &self.x_ticks {
            if let Some(x) = self.x.map(t.value).filter(|_| self.x.contains(t.value)) {
                let e = svg
                    .elem("line")
                    .num("x1", x)
                    .num("y1", a.y)
                    .num("x2", x)
                    .num("y2", a.bottom());
                if t.major {
                    e.end()
                } else {
                    e.attr("stroke-opacity", "0.45").end()
                }
            }
        }
        for t in &self.y_ticks {
            if let Some(y) = self.y.map(t.value).filter(|_| self.y.contains(t.value)) {
                let e = svg
                    .elem("line")
                    .num("x1", a.x)
                    .num("y1", y)
                    .num("x2", a.right())
                    .num("y2", y);
                if t.major {
                    e.end()
                } else {
                    e.attr("stroke-opacity", "0.45").end()
                }
            }
        }
        svg.close("g");
    }

    /// The frame, ticks, tick labels and axis titles, over the data.
    pub fn axes(&self, svg: &mut Svg) {
        let a = self.area;
        svg.elem("g").attr("class", Role::Muted.class()).open();
        svg.elem("rect")
            .attr("class", "gc-plot-area")
            .attr(
                "data-x-domain",
                &format!("{:e} {:e}", self.x.domain.0, self.x.domain.1),
            )
            .attr(
                "data-y-domain",
                &format!("{:e} {:e}", self.y.domain.0, self.y.domain.1),
            )
            .num("x", a.x)
            .num("y", a.y)
            .num("width", a.w)
            .num("height", a.h)
            .attr("fill", "none")
            .attr("stroke", "currentColor")
            .end();
        svg.elem("g")
            .attr("stroke", "currentColor")
            .attr("class", "gc-ticks")
            .open();
        for t in &self.x_ticks {
            if let Some(x) = self.x.map(t.value).filter(|_| self.x.contains(t.value)) {
                let len = if t.major { TICK_LEN } else { TICK_LEN * 0.6 };
                svg.elem("line")
                    .num("x1", x)
                    .num("y1", a.bottom())
                    .num("x2", x)
                    .num("y2", a.bottom() + len)
                    .end();
            }
        }
        for t in &self.y_ticks {
            if let Some(y) = self.y.map(t.value).filter(|_| self.y.contains(t.value)) {
                let len = if t.major { TICK_LEN } else { TICK_LEN * 0.6 };
                svg.elem("line")
                    .num("x1", a.x - len)
                    .num("y1", y)
                    .num("x2", a.x)
                    .num("y2", y)
                    .end();
            }
        }
        svg.close("g");
        svg.elem("g")
            .attr("class", "gc-tick-labels")
            .attr("fill", "currentColor")
            .num("font-size", TICK_FONT)
            .open();
        for t in self.x_ticks.iter().filter(|t| !t.label.is_empty()) {
            if let Some(x) = self.x.map(t.value).filter(|_| self.x.contains(t.value)) {
                svg.elem("text")
                    .attr("class", "gc-xtick")
                    .num("x", x)
                    .num("y", a.bottom() + TICK_LEN + 3.0 + TICK_FONT)
                    .attr("text-anchor", "middle")
                    .text(&t.label);
            }
        }
        for t in self.y_ticks.iter().filter(|t| !t.label.is_empty()) {
            if let Some(y) = self.y.map(t.value).filter(|_| self.y.contains(t.value)) {
                svg.elem("text")
                    .attr("class", "gc-ytick")
                    .num("x", a.x - TICK_LEN - 4.0)
                    .num("y", y + TICK_FONT * 0.35)
                    .attr("text-anchor", "end")
                    .text(&t.label);
            }
        }
        svg.close("g");
        svg.close("g");
        let x_title_y = a.bottom() + TICK_LEN + 4.0 + TICK_FONT + 6.0 + LABEL_FONT;
        svg.elem("text")
            .attr("class", "gc-axis-label gc-x-label")
            .num("x", a.x + a.w / 2.0)
            .num("y", x_title_y)
            .attr("text-anchor", "middle")
            .num("font-size", LABEL_FONT)
            .attr("fill", "currentColor")
            .text(&self.x_label);
        let (yx, yy) = (PAD + LABEL_FONT, a.y + a.h / 2.0);
        svg.elem("text")
            .attr("class", "gc-axis-label gc-y-label")
            .num("x", yx)
            .num("y", yy)
            .attr("text-anchor", "middle")
            .attr("transform", &format!("rotate(-90 {yx:.1} {yy:.1})"))
            .num("font-size", LABEL_FONT)
            .attr("fill", "currentColor")
            .text(&self.y_label);
    }

    /// Top of the legend block, given its height.
    pub fn legend_top(size: Size, legend_height: f64) -> f64 {
        size.height as f64 - PAD - legend_height
    }

    /// Labelled ticks of the x axis (tests).
    #[cfg(test)]
    pub fn x_tick_labels(&self) -> Vec<String> {
        self.x_ticks
            .iter()
            .filter(|t| !t.label.is_empty())
            .map(|t| t.label.clone())
            .collect()
    }
}

/// Splits `points` (already mapped to pixels, `None` where a value could
/// not be placed) into the runs a polyline can draw: a gap breaks the line.
pub fn runs(points: impl IntoIterator<Item = Option<(f64, f64)>>) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    for p in points {
        match p {
            Some(p) => out.last_mut().expect("never empty").push(p),
            None => {
                if !out.last().expect("never empty").is_empty() {
                    out.push(Vec::new());
                }
            }
        }
    }
    out.retain(|r| !r.is_empty());
    out
}

/// Draws each run of `runs` as a polyline in `currentColor` (the enclosing
/// group's role), tagged with `class`; a run of one point becomes a dot so
/// that it still shows.
pub fn polyline(
    svg: &mut Svg,
    runs: &[Vec<(f64, f64)>],
    class: &str,
    width: f64,
    dash: Option<&str>,
) {
    for run in runs {
        if run.len() == 1 {
            let (x, y) = run[0];
            svg.marker(super::svg::Shape::Dot, x, y, width.max(1.5), class);
            continue;
        }
        let e = svg
            .elem("polyline")
            .attr("class", class)
            .points(run)
            .attr("fill", "none")
            .attr("stroke", "currentColor")
            .num("stroke-width", width)
            .attr("stroke-linejoin", "round")
            .attr("stroke-linecap", "round");
        match dash {
            Some(d) => e.attr("stroke-dasharray", d).end(),
            None => e.end(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_break_at_gaps() {
        let r = runs([
            Some((0.0, 0.0)),
            None,
            None,
            Some((1.0, 1.0)),
            Some((2.0, 2.0)),
            None,
        ]);
        assert_eq!(r, vec![vec![(0.0, 0.0)], vec![(1.0, 1.0), (2.0, 2.0)]]);
        assert!(runs([None, None]).is_empty());
    }

    #[test]
    fn layout_leaves_room_and_maps_the_domain_onto_the_area() {
        let x = AxisSpec {
            kind: ScaleKind::Log10,
            extent: (0.01, 870.0),
            label: "τ (s)".into(),
        };
        let y = AxisSpec {
            kind: ScaleKind::Linear,
            extent: (0.0, 97.0),
            label: "y".into(),
        };
        let p = Plot::new(Size::DEFAULT, "t", true, &x, &y, 40.0);
        assert!(p.area.x > 30.0 && p.area.right() < 800.0 && p.area.y > 20.0);
        assert!(p.area.bottom() + 40.0 < 500.0);
        assert_eq!(p.px(0.01, 0.0).unwrap().0, p.area.x);
        assert!((p.px(1000.0, p.y.domain.1).unwrap().1 - p.area.y).abs() < 1e-9);
        assert_eq!(p.x_tick_labels(), ["0.01", "0.1", "1", "10", "100", "1000"]);
        assert_eq!(p.px(0.0, 1.0), None);
    }
}
