//! Which representation a GET answers with, from its `Accept` header: CSV
//! when `text/csv` is acceptable and preferred over `application/json`,
//! else JSON (also for a missing header, `*/*`, or an `Accept` that
//! nothing satisfies: the server never answers 406). At equal q, an
//! explicit `text/csv` beats a JSON reached only through a wildcard.

use axum::http::{HeaderMap, HeaderValue, header};
use axum::response::Response;

use crate::export::csv;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Representation {
    Json,
    Csv,
}

impl Representation {
    /// The representation `headers` ask for.
    pub fn of(headers: &HeaderMap) -> Self {
        let mut csv_q: Option<(f64, u8)> = None;
        let mut json_q: Option<(f64, u8)> = None;
        for value in headers.get_all(header::ACCEPT) {
            let Ok(text) = value.to_str() else { continue };
            for range in text.split(',') {
                let mut parts = range.split(';');
                let media = parts.next().unwrap_or("").trim().to_ascii_lowercase();
                let q = parts
                    .filter_map(|p| p.split_once('='))
                    .find(|(k, _)| k.trim().eq_ignore_ascii_case("q"))
                    .and_then(|(_, v)| v.trim().parse::<f64>().ok())
                    .filter(|q| q.is_finite())
                    .map_or(1.0, |q| q.clamp(0.0, 1.0));
                // Specificity: 2 for the exact type, 1 for type/*, 0 for */*.
                let (csv_spec, json_spec) = match media.as_str() {
                    "text/csv" => (Some(2), None),
                    "text/*" => (Some(1), None),
                    "application/json" => (None, Some(2)),
                    "application/*" => (None, Some(1)),
                    "*/*" => (None, Some(0)),
                    _ => (None, None),
                };
                keep_most_specific(&mut csv_q, csv_spec, q);
                keep_most_specific(&mut json_q, json_spec, q);
            }
        }
        match (csv_q, json_q) {
            (Some((c, _)), _) if c <= 0.0 => Representation::Json,
            (Some(_), None) => Representation::Csv,
            (Some((c, cs)), Some((j, js))) if c > j || (c == j && cs > js) => Representation::Csv,
            _ => Representation::Json,
        }
    }

    /// A short name for cache keys.
    pub fn tag(self) -> &'static str {
        match self {
            Representation::Json => "json",
            Representation::Csv => "csv",
        }
    }
}

/// The most specific matching range decides a type's q (RFC 9110 §12.5.1).
fn keep_most_specific(slot: &mut Option<(f64, u8)>, spec: Option<u8>, q: f64) {
    if let Some(s) = spec
        && slot.is_none_or(|(_, old)| s > old)
    {
        *slot = Some((q, s));
    }
}

/// Marks an answer as varying by `Accept`, and a CSV one as a download
/// named `filename` (which must already be safe, see
/// [`csv::safe_filename`]).
pub fn finish(mut resp: Response, rep: Representation, filename: &str) -> Response {
    let headers = resp.headers_mut();
    headers.insert(header::VARY, HeaderValue::from_static("accept"));
    if rep == Representation::Csv {
        headers.insert(
            header::CONTENT_TYPE,
            HeaderValue::from_static(csv::CONTENT_TYPE),
        );
        if let Ok(v) = HeaderValue::from_str(&format!("attachment; filename=\"{filename}\"")) {
            headers.insert(header::CONTENT_DISPOSITION, v);
        }
    }
    resp
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rep(accept: &[&str]) -> Representation {
        let mut h = HeaderMap::new();
        for a in accept {
            h.append(header::ACCEPT, HeaderValue::from_str(a).unwrap());
        }
        Representation::of(&h)
    }

    #[test]
    fn csv_only_when_preferred() {
        use Representation::{Csv, Json};
        assert_eq!(rep(&[]), Json);
        assert_eq!(rep(&["*/*"]), Json);
        assert_eq!(rep(&["application/json"]), Json);
        assert_eq!(rep(&["text/csv"]), Csv);
        assert_eq!(rep(&["Text/CSV; charset=utf-8"]), Csv);
        assert_eq!(rep(&["text/csv, */*;q=0.8"]), Csv);
        assert_eq!(rep(&["text/csv, */*"]), Csv);
        assert_eq!(rep(&["text/csv, application/json"]), Json);
        assert_eq!(rep(&["text/csv;q=0.5, application/json"]), Json);
        assert_eq!(rep(&["text/csv, application/json;q=0.9"]), Csv);
        assert_eq!(rep(&["application/json;q=0.1", "text/csv"]), Csv);
        assert_eq!(rep(&["text/csv;q=0"]), Json);
        assert_eq!(rep(&["image/png"]), Json);
        assert_eq!(rep(&["text/*"]), Csv);
        assert_eq!(rep(&["text/csv;q=abc"]), Csv);
    }
}
