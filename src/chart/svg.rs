//! The low-level SVG writer: XML escaping of user text, and an element
//! builder that writes straight into one `String` with every attribute
//! value escaped and every coordinate finite.

use std::fmt::Write;

/// XML-escapes `s` for text content and attribute values: `& < > " '`
/// become entities, and characters XML 1.0 does not allow at all (C0
/// controls other than tab, line feed and carriage return, and U+FFFE/FFFF)
/// become U+FFFD, so any user string yields a well-formed document.
/// The writer escapes through `escape_into`; this form is for tests.
#[cfg(test)]
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    escape_into(&mut out, s);
    out
}

fn escape_into(out: &mut String, s: &str) {
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' | '\n' | '\r' => out.push(c),
            c if (c as u32) < 0x20 || c == '\u{FFFE}' || c == '\u{FFFF}' => out.push('\u{FFFD}'),
            c => out.push(c),
        }
    }
}

/// Largest coordinate magnitude written: anything beyond is far outside any
/// chart and is clamped so that the number stays short and finite.
const MAX_COORD: f64 = 1.0e6;

/// Writes a coordinate or length with one decimal (NaN is written as 0;
/// callers skip non-finite data before it gets here).
fn push_num(out: &mut String, v: f64) {
    let v = if v.is_nan() {
        0.0
    } else {
        v.clamp(-MAX_COORD, MAX_COORD)
    };
    let r = (v * 10.0).round() / 10.0;
    if r == r.trunc() {
        let _ = write!(out, "{}", r as i64);
    } else {
        let _ = write!(out, "{r:.1}");
    }
}

/// A document being written.
#[derive(Debug, Default)]
pub struct Svg {
    buf: String,
}

impl Svg {
    /// An empty buffer (the caller writes the root element).
    pub fn new() -> Self {
        Svg {
            buf: String::with_capacity(16 * 1024),
        }
    }

    /// Starts an element `<name`; finish it with [`Elem::end`] (empty
    /// element), [`Elem::text`] (text content) or [`Elem::open`] (children
    /// follow, closed by [`Svg::close`]).
    pub fn elem(&mut self, name: &'static str) -> Elem<'_> {
        self.buf.push('<');
        self.buf.push_str(name);
        Elem { svg: self, name }
    }

    /// Closes an element opened with [`Elem::open`].
    pub fn close(&mut self, name: &'static str) {
        self.buf.push_str("</");
        self.buf.push_str(name);
        self.buf.push('>');
    }

    /// Appends trusted markup (constant strings of this module only).
    pub fn raw(&mut self, markup: &str) {
        self.buf.push_str(markup);
    }

    /// The document so far.
    pub fn finish(self) -> String {
        self.buf
    }
}

/// An element whose start tag is being written.
pub struct Elem<'a> {
    svg: &'a mut Svg,
    name: &'static str,
}

impl Elem<'_> {
    /// A text attribute, escaped.
    pub fn attr(self, key: &str, value: &str) -> Self {
        let b = &mut self.svg.buf;
        b.push(' ');
        b.push_str(key);
        b.push_str("=\"");
        escape_into(b, value);
        b.push('"');
        self
    }

    /// A numeric attribute (coordinate or length).
    pub fn num(self, key: &str, value: f64) -> Self {
        let b = &mut self.svg.buf;
        b.push(' ');
        b.push_str(key);
        b.push_str("=\"");
        push_num(b, value);
        b.push('"');
        self
    }

    /// A `points` attribute of a polyline or polygon.
    pub fn points(self, points: &[(f64, f64)]) -> Self {
        let b = &mut self.svg.buf;
        b.push_str(" points=\"");
        for (i, &(x, y)) in points.iter().enumerate() {
            if i > 0 {
                b.push(' ');
            }
            push_num(b, x);
            b.push(',');
            push_num(b, y);
        }
        b.push('"');
        self
    }

    /// Ends an empty element: `/>`.
    pub fn end(self) {
        self.svg.buf.push_str("/>");
    }

    /// Ends the start tag; children follow until [`Svg::close`].
    pub fn open(self) {
        self.svg.buf.push('>');
    }

    /// Writes escaped text content and the end tag.
    pub fn text(self, content: &str) {
        let b = &mut self.svg.buf;
        b.push('>');
        escape_into(b, content);
        b.push_str("</");
        b.push_str(self.name);
        b.push('>');
    }
}

/// A point marker's shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// Filled disc.
    Dot,
    /// Outlined circle.
    Ring,
    /// Outlined diamond (read-off points).
    Diamond,
}

impl Svg {
    /// A marker of radius `r` centred on (x, y), drawn in `currentColor`,
    /// with `class` naming what it marks (tests and styling find it).
    pub fn marker(&mut self, shape: Shape, x: f64, y: f64, r: f64, class: &str) {
        match shape {
            Shape::Dot => self
                .elem("circle")
                .attr("class", class)
                .num("cx", x)
                .num("cy", y)
                .num("r", r)
                .attr("fill", "currentColor")
                .end(),
            Shape::Ring => self
                .elem("circle")
                .attr("class", class)
                .num("cx", x)
                .num("cy", y)
                .num("r", r)
                .attr("fill", "none")
                .attr("stroke", "currentColor")
                .num("stroke-width", 1.5)
                .end(),
            Shape::Diamond => {
                let d = r * 1.3;
                self.elem("polygon")
                    .attr("class", class)
                    .points(&[(x, y - d), (x + d, y), (x, y + d), (x - d, y)])
                    .attr("fill", "none")
                    .attr("stroke", "currentColor")
                    .num("stroke-width", 1.8)
                    .end()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_markup_and_quotes() {
        assert_eq!(
            escape(r#"<a href="x">&'</a>"#),
            "&lt;a href=&quot;x&quot;&gt;&amp;&apos;&lt;/a&gt;"
        );
        assert_eq!(escape("τ σ √h ²"), "τ σ √h ²");
    }

    #[test]
    fn replaces_characters_xml_forbids() {
        assert_eq!(
            escape("a\u{0}b\u{1b}c\td\u{FFFF}"),
            "a\u{FFFD}b\u{FFFD}c\td\u{FFFD}"
        );
    }

    #[test]
    fn numbers_are_short_and_finite() {
        let mut svg = Svg::new();
        svg.elem("line")
            .num("x1", 1.0)
            .num("y1", 2.25)
            .num("x2", f64::NAN)
            .num("y2", -1e300)
            .end();
        assert_eq!(
            svg.finish(),
            r#"<line x1="1" y1="2.3" x2="0" y2="-1000000"/>"#
        );
    }

    #[test]
    fn elements_nest_and_escape_attributes() {
        let mut svg = Svg::new();
        svg.elem("g").attr("class", "a\"b").open();
        svg.elem("text").num("x", 3.0).text("1 < 2");
        svg.elem("polyline").points(&[(0.0, 1.0), (2.5, 3.0)]).end();
        svg.close("g");
        assert_eq!(
            svg.finish(),
            r#"<g class="a&quot;b"><text x="3">1 &lt; 2</text><polyline points="0,1 2.5,3"/></g>"#
        );
    }
}
