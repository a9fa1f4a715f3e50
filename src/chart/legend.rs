//! Legends: entries (a swatch in a role's colour and escaped text) flowed
//! into rows under the plot, wrapping at the chart width.

use super::format::{text_width, truncate};
use super::plot::PAD;
use super::svg::{Shape, Svg};
use super::theme::Role;

pub const LEGEND_FONT: f64 = 12.0;
const ROW_HEIGHT: f64 = 18.0;
const SWATCH_W: f64 = 22.0;
const GAP_AFTER_SWATCH: f64 = 6.0;
const GAP_BETWEEN: f64 = 18.0;

/// What an entry's swatch looks like.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Swatch {
    /// A line, dashed by the given `stroke-dasharray`.
    Line {
        role: Role,
        width: f64,
        dash: Option<&'static str>,
    },
    /// A line with a marker on it.
    LineMarker { role: Role, shape: Shape },
    /// A filled box (`opacity_class` gives its fill opacity).
    Area {
        role: Role,
        opacity_class: &'static str,
    },
    /// A marker alone.
    Marker { role: Role, shape: Shape },
    /// No swatch: a text note (e.g. accuracy figures).
    Note,
}

/// One legend entry.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    pub swatch: Swatch,
    pub text: String,
}

impl Entry {
    pub fn new(swatch: Swatch, text: impl Into<String>) -> Self {
        Entry {
            swatch,
            text: text.into(),
        }
    }

    fn width(&self) -> f64 {
        let swatch = match self.swatch {
            Swatch::Note => 0.0,
            _ => SWATCH_W + GAP_AFTER_SWATCH,
        };
        swatch + text_width(&self.text, LEGEND_FONT)
    }
}

/// Entries placed in rows: (entry, x offset) per row.
#[derive(Debug, Clone)]
pub struct Legend {
    entries: Vec<Entry>,
    rows: Vec<Vec<(usize, f64)>>,
}

impl Legend {
    /// Flows `entries` into rows at most `width` px wide (an entry wider
    /// than a row is shortened with "…").
    pub fn layout(mut entries: Vec<Entry>, width: f64) -> Legend {
        let max_chars = (width / (LEGEND_FONT * 0.6)).max(8.0) as usize;
        for e in &mut entries {
            let swatch_chars =
                ((SWATCH_W + GAP_AFTER_SWATCH) / (LEGEND_FONT * 0.6)).ceil() as usize;
            e.text = truncate(&e.text, max_chars.saturating_sub(swatch_chars));
        }
        let mut rows: Vec<Vec<(usize, f64)>> = Vec::new();
        let mut x = 0.0;
        for (i, e) in entries.iter().enumerate() {
            let w = e.width();
            match rows.last_mut() {
                Some(row) if x + w <= width => {
                    row.push((i, x));
                    x += w + GAP_BETWEEN;
                }
                _ => {
                    rows.push(vec![(i, 0.0)]);
                    x = w + GAP_BETWEEN;
                }
            }
        }
        Legend { entries, rows }
    }

    /// Height of the block, px (0 without entries).
    pub fn height(&self) -> f64 {
        if self.rows.is_empty() {
            0.0
        } else {
            self.rows.len() as f64 * ROW_HEIGHT + 4.0
        }
    }

    /// Draws the legend with its top-left corner at (`PAD`, `top`).
    pub fn draw(&self, svg: &mut Svg, top: f64) {
        if self.rows.is_empty() {
            return;
        }
        svg.elem("g")
            .attr("class", "gc-legend")
            .num("font-size", LEGEND_FONT)
            .open();
        for (r, row) in self.rows.iter().enumerate() {
            let mid = top + 4.0 + r as f64 * ROW_HEIGHT + ROW_HEIGHT / 2.0;
            for &(i, dx) in row {
                let e = &self.entries[i];
                let x = PAD + dx;
                let text_x = match e.swatch {
                    Swatch::Note => x,
                    s => {
                        swatch(svg, s, x, mid);
                        x + SWATCH_W + GAP_AFTER_SWATCH
                    }
                };
                svg.elem("text")
                    .attr("class", "gc-legend-text")
                    .num("x", text_x)
                    .num("y", mid + LEGEND_FONT * 0.35)
                    .attr("fill", "currentColor")
                    .text(&e.text);
            }
        }
        svg.close("g");
    }
}

fn swatch(svg: &mut Svg, s: Swatch, x: f64, mid: f64) {
    let role = match s {
        Swatch::Line { role, .. }
        | Swatch::LineMarker { role, .. }
        | Swatch::Area { role, .. }
        | Swatch::Marker { role, .. } => role,
        Swatch::Note => return,
    };
    svg.elem("g").attr("class", role.class()).open();
    match s {
        Swatch::Line { width, dash, .. } => {
            let e = svg
                .elem("line")
                .num("x1", x)
                .num("y1", mid)
                .num("x2", x + SWATCH_W)
                .num("y2", mid)
                .attr("stroke", "currentColor")
                .num("stroke-width", width);
            match dash {
                Some(d) => e.attr("stroke-dasharray", d).end(),
                None => e.end(),
            }
        }
        Swatch::LineMarker { shape, .. } => {
            svg.elem("line")
                .num("x1", x)
                .num("y1", mid)
                .num("x2", x + SWATCH_W)
                .num("y2", mid)
                .attr("stroke", "currentColor")
                .num("stroke-width", 1.5)
                .end();
            svg.marker(shape, x + SWATCH_W / 2.0, mid, 3.0, "gc-swatch");
        }
        Swatch::Area { opacity_class, .. } => {
            svg.elem("rect")
                .attr("class", opacity_class)
                .num("x", x)
                .num("y", mid - 6.0)
                .num("width", SWATCH_W)
                .num("height", 12.0)
                .attr("fill", "currentColor")
                .attr("fill-opacity", "0.2")
                .end();
        }
        Swatch::Marker { shape, .. } => {
            svg.marker(shape, x + SWATCH_W / 2.0, mid, 3.5, "gc-swatch");
        }
        Swatch::Note => {}
    }
    svg.close("g");
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line() -> Swatch {
        Swatch::Line {
            role: Role::Data,
            width: 1.5,
            dash: None,
        }
    }

    #[test]
    fn entries_wrap_into_rows() {
        let entries: Vec<Entry> = (0..6)
            .map(|i| Entry::new(line(), format!("entry number {i}")))
            .collect();
        // Each entry is 28 + 14 * 7.2 = 128.8 px wide, plus 18 between.
        let legend = Legend::layout(entries, 400.0);
        assert_eq!(legend.rows.len(), 3);
        assert_eq!(legend.rows[0].len(), 2);
        assert!(legend.height() > 3.0 * ROW_HEIGHT);
        assert_eq!(Legend::layout(Vec::new(), 400.0).height(), 0.0);
    }

    #[test]
    fn over_long_entries_are_shortened() {
        let legend = Legend::layout(vec![Entry::new(Swatch::Note, "x".repeat(500))], 200.0);
        assert!(legend.entries[0].text.ends_with('…'));
        assert!(legend.entries[0].width() <= 200.0 + 1.0);
    }
}
