//! Helpers for the chart tests: parse the SVG as XML (a failed parse fails
//! the test) and find elements, text and geometry in it.

use roxmltree::{Document, Node};

use super::plot::Rect;

/// Parses `svg`, panicking with the parser's message if it is not
/// well-formed XML or its root is not an `<svg>` in the SVG namespace.
pub fn parse(svg: &str) -> Document<'_> {
    let doc = Document::parse(svg).unwrap_or_else(|e| panic!("not well-formed XML: {e}\n{svg}"));
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    assert_eq!(
        root.tag_name().namespace(),
        Some("http://www.w3.org/2000/svg")
    );
    doc
}

/// The text content of every `<text>` and `<title>` element.
pub fn all_text(doc: &Document) -> Vec<String> {
    doc.descendants()
        .filter(|n| matches!(n.tag_name().name(), "text" | "title"))
        .map(|n| {
            n.descendants()
                .filter(|d| d.is_text())
                .filter_map(|d| d.text())
                .collect::<String>()
        })
        .collect()
}

/// Elements whose `class` list contains `class`.
pub fn by_class<'a, 'i>(
    doc: &'a Document<'i>,
    class: &str,
) -> impl Iterator<Item = Node<'a, 'i>> + 'a {
    let class = class.to_string();
    doc.descendants().filter(move |n| {
        n.attribute("class")
            .is_some_and(|c| c.split_whitespace().any(|c| c == class))
    })
}

fn num(n: Node, key: &str) -> f64 {
    n.attribute(key)
        .unwrap_or_else(|| panic!("no {key} on {n:?}"))
        .parse()
        .unwrap_or_else(|e| panic!("{key} on {n:?}: {e}"))
}

/// The plot area rectangle.
pub fn plot_area(doc: &Document) -> Rect {
    let r = by_class(doc, "gc-plot-area").next().expect("a plot area");
    Rect {
        x: num(r, "x"),
        y: num(r, "y"),
        w: num(r, "width"),
        h: num(r, "height"),
    }
}

/// (min, max) of an axis' data domain.
pub fn domain(doc: &Document, axis: &str) -> (f64, f64) {
    let r = by_class(doc, "gc-plot-area").next().expect("a plot area");
    let d = r
        .attribute(format!("data-{axis}-domain").as_str())
        .expect("a domain");
    let v: Vec<f64> = d.split(' ').map(|s| s.parse().unwrap()).collect();
    (v[0], v[1])
}

/// Decades spanned by a log axis.
pub fn decades(doc: &Document, axis: &str) -> f64 {
    let (a, b) = domain(doc, axis);
    (b / a).log10().round()
}

pub fn circle_centre(n: Node) -> (f64, f64) {
    (num(n, "cx"), num(n, "cy"))
}

/// Mean of a polygon's or polyline's points.
pub fn points(n: Node) -> Vec<(f64, f64)> {
    n.attribute("points")
        .expect("points")
        .split(' ')
        .map(|p| {
            let (x, y) = p.split_once(',').expect("x,y");
            (x.parse().unwrap(), y.parse().unwrap())
        })
        .collect()
}

pub fn polygon_centre(n: Node) -> (f64, f64) {
    let p = points(n);
    let k = p.len() as f64;
    (
        p.iter().map(|q| q.0).sum::<f64>() / k,
        p.iter().map(|q| q.1).sum::<f64>() / k,
    )
}
