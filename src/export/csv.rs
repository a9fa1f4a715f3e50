//! CSV (RFC 4180) exports of coefficient histories, the fleet ranking and a
//! run's per-frame analysis. Fields are quoted when they hold a comma, a
//! quote, CR or LF (quotes doubled); numbers are written with Rust's
//! shortest round-trip `Display`, so parsing them back gives the same
//! `f64`; a missing or non-finite number is an empty field (JSON's `null`).
//! Lines end in CRLF; units are part of the header names.
//!
//! Text fields come from users (axis names from a CSV header, labels), so
//! they are neutralised against formula injection as OWASP recommends: a
//! text cell that starts with `=`, `+`, `-`, `@`, a tab or a CR gets a
//! leading `'`, which spreadsheets show as text instead of running it.
//! Numbers never pass through that rule, so `-0.5` stays a number.

use crate::analysis::StoredReport;
use crate::fit::Term;

/// The media type of every export.
pub const CONTENT_TYPE: &str = "text/csv; charset=utf-8";

/// First characters that make a spreadsheet evaluate a cell (OWASP, "CSV
/// Injection").
const FORMULA_TRIGGERS: [char; 6] = ['=', '+', '-', '@', '\t', '\r'];

/// Builds one CSV document row by row.
#[derive(Debug, Default)]
pub struct CsvWriter {
    out: String,
    fields_in_row: usize,
}

impl CsvWriter {
    pub fn new() -> Self {
        Self::default()
    }

    fn sep(&mut self) {
        if self.fields_in_row > 0 {
            self.out.push(',');
        }
        self.fields_in_row += 1;
    }

    /// A text field, neutralised when a spreadsheet would read it as a
    /// formula, and quoted when it needs to be.
    pub fn text(&mut self, value: &str) -> &mut Self {
        self.sep();
        let neutral;
        let value = if value.starts_with(FORMULA_TRIGGERS) {
            neutral = format!("'{value}");
            neutral.as_str()
        } else {
            value
        };
        if value.contains([',', '"', '\r', '\n']) {
            self.out.push('"');
            self.out.push_str(&value.replace('"', "\"\""));
            self.out.push('"');
        } else {
            self.out.push_str(value);
        }
        self
    }

    /// A number at full round-trip precision; empty when not finite.
    pub fn number(&mut self, value: f64) -> &mut Self {
        self.sep();
        if value.is_finite() {
            self.out.push_str(&value.to_string());
        }
        self
    }

    /// An optional number; empty when absent or not finite.
    pub fn opt_number(&mut self, value: Option<f64>) -> &mut Self {
        match value {
            Some(v) => self.number(v),
            None => {
                self.sep();
                self
            }
        }
    }

    /// A whole number.
    pub fn integer(&mut self, value: i64) -> &mut Self {
        self.sep();
        self.out.push_str(&value.to_string());
        self
    }

    /// An optional whole number; empty when absent.
    pub fn opt_integer(&mut self, value: Option<i64>) -> &mut Self {
        match value {
            Some(v) => self.integer(v),
            None => {
                self.sep();
                self
            }
        }
    }

    /// Ends the current row.
    pub fn end_row(&mut self) -> &mut Self {
        self.out.push_str("\r\n");
        self.fields_in_row = 0;
        self
    }

    /// A whole row of text fields (a header).
    pub fn row<S: AsRef<str>>(&mut self, fields: &[S]) -> &mut Self {
        for f in fields {
            self.text(f.as_ref());
        }
        self.end_row()
    }

    pub fn finish(self) -> String {
        self.out
    }
}

/// A unit as it appears in a header name: `deg/sqrt(h)` is
/// `deg_per_sqrt_h`, `deg/h^2` is `deg_per_h2`.
pub fn unit_slug(term: Term) -> &'static str {
    match term {
        Term::Q => "arcsec",
        Term::N => "deg_per_sqrt_h",
        Term::B => "deg_per_h",
        Term::K => "deg_per_h_per_sqrt_h",
        Term::R => "deg_per_h2",
    }
}

/// One point of a coefficient history, its time already in RFC 3339.
#[derive(Debug, Clone, PartialEq)]
pub struct HistoryPoint {
    pub t: String,
    pub value: f64,
    /// Its standard error; an empty cell when the frame has none.
    pub std_error: Option<f64>,
    pub run_id: i64,
    pub frame: i64,
}

/// `t,value_<unit>,std_error_<unit>,run_id,frame`, one row per point.
pub fn history_csv(term: Term, points: &[HistoryPoint]) -> String {
    let mut w = CsvWriter::new();
    w.row(&[
        "t".to_string(),
        format!("value_{}", unit_slug(term)),
        format!("std_error_{}", unit_slug(term)),
        "run_id".to_string(),
        "frame".to_string(),
    ]);
    for p in points {
        w.text(&p.t)
            .number(p.value)
            .opt_number(p.std_error)
            .integer(p.run_id)
            .integer(p.frame)
            .end_row();
    }
    w.finish()
}

/// One row of the fleet ranking, as `GET /v1/fleet` serves it.
#[derive(Debug, Clone, PartialEq)]
pub struct FleetLine {
    pub serial: String,
    pub axis: String,
    pub latest: f64,
    pub forecast_at_horizon: f64,
    pub grade: Option<i64>,
    pub trend_a: Option<f64>,
    pub first_step_over_threshold: Option<i64>,
    pub risk: f64,
    pub p_exceed: Option<f64>,
    /// The model that made the forecast (auto's choice); empty when the
    /// cached row predates it.
    pub chosen_model: Option<String>,
}

/// One row per fleet row, riskiest first, with the coefficient's unit in
/// the names of the value columns.
pub fn fleet_csv(term: Term, rows: &[FleetLine]) -> String {
    let unit = unit_slug(term);
    let mut w = CsvWriter::new();
    w.row(&[
        "serial".to_string(),
        "axis".to_string(),
        format!("latest_{unit}"),
        format!("forecast_at_horizon_{unit}"),
        "grade".to_string(),
        "trend_a".to_string(),
        "first_step_over_threshold".to_string(),
        "risk".to_string(),
        "p_exceed".to_string(),
        "chosen_model".to_string(),
    ]);
    for r in rows {
        w.text(&r.serial)
            .text(&r.axis)
            .number(r.latest)
            .number(r.forecast_at_horizon)
            .opt_integer(r.grade)
            .opt_number(r.trend_a)
            .opt_integer(r.first_step_over_threshold)
            .number(r.risk)
            .opt_number(r.p_exceed)
            .text(r.chosen_model.as_deref().unwrap_or(""))
            .end_row();
    }
    w.finish()
}

/// One row per frame and axis: `axis,frame,start_s,end_s,t,Q_arcsec,...`.
/// `t` is the frame's centre time, formatted by `time_of(centre_s)`.
pub fn analysis_csv(report: &StoredReport, time_of: impl Fn(f64) -> String) -> String {
    let mut w = CsvWriter::new();
    let mut header = vec![
        "axis".to_string(),
        "frame".to_string(),
        "start_s".to_string(),
        "end_s".to_string(),
        "t".to_string(),
    ];
    header.extend(
        Term::ALL
            .iter()
            .map(|t| format!("{}_{}", t.name(), unit_slug(*t))),
    );
    w.row(&header);
    for axis in &report.axes {
        for f in &axis.frames {
            let c = f.coefficients;
            w.text(&axis.name)
                .integer(f.index)
                .number(f.start_s)
                .number(f.end_s)
                .text(&time_of(f.centre_s))
                .opt_number(c.q)
                .opt_number(c.n)
                .opt_number(c.b)
                .opt_number(c.k)
                .opt_number(c.r)
                .end_row();
        }
    }
    w.finish()
}

/// One axis's Allan curve, or another deviation of it, as a table: every
/// column of one length, one row per tau.
#[derive(Debug, Clone, Copy)]
pub struct AllanTable<'a> {
    pub axis: &'a str,
    /// Name and unit of the value columns: `adev` and `deg_h` name them
    /// `adev_deg_h`, `adev_lo_deg_h` and `adev_hi_deg_h`.
    pub value: (&'static str, &'static str),
    pub tau_s: &'a [f64],
    pub m: &'a [usize],
    pub n_terms: &'a [usize],
    pub alpha: &'a [i32],
    pub edf: &'a [f64],
    pub adev: &'a [f64],
    pub adev_lo: &'a [f64],
    pub adev_hi: &'a [f64],
}

/// The Allan tables of `axes`, as Stable32 shows one (tau, averaging
/// factor, number of terms, noise type alpha, EDF, and the deviation
/// between its 68.3 % bounds), one row per tau and axis:
/// `axis,tau_s,m,n,alpha,edf,adev_deg_h,adev_lo_deg_h,adev_hi_deg_h`. The
/// value columns are named after the first table's `value`.
pub fn allan_csv(axes: &[AllanTable]) -> String {
    let (name, unit) = axes.first().map_or(ADEV_COLUMNS, |t| t.value);
    let mut w = CsvWriter::new();
    w.row(&[
        "axis",
        "tau_s",
        "m",
        "n",
        "alpha",
        "edf",
        format!("{name}_{unit}").as_str(),
        format!("{name}_lo_{unit}").as_str(),
        format!("{name}_hi_{unit}").as_str(),
    ]);
    for t in axes {
        for i in 0..t.tau_s.len() {
            let int = |v: &[usize]| v.get(i).map(|&x| x as i64);
            w.text(t.axis)
                .number(t.tau_s[i])
                .opt_integer(int(t.m))
                .opt_integer(int(t.n_terms))
                .opt_integer(t.alpha.get(i).map(|&a| i64::from(a)))
                .opt_number(t.edf.get(i).copied())
                .opt_number(t.adev.get(i).copied())
                .opt_number(t.adev_lo.get(i).copied())
                .opt_number(t.adev_hi.get(i).copied())
                .end_row();
        }
    }
    w.finish()
}

/// Both curve types name their columns alike.
/// The value columns of an overlapping Allan deviation in deg/h.
const ADEV_COLUMNS: (&str, &str) = ("adev", "deg_h");

macro_rules! table_of {
    ($axis:expr, $c:expr) => {
        AllanTable {
            axis: $axis,
            value: ADEV_COLUMNS,
            tau_s: &$c.tau_s,
            m: &$c.m,
            n_terms: &$c.n_terms,
            alpha: &$c.alpha,
            edf: &$c.edf,
            adev: &$c.adev,
            adev_lo: &$c.adev_lo,
            adev_hi: &$c.adev_hi,
        }
    };
}

impl<'a> AllanTable<'a> {
    /// The table of a curve as the analysis computed it.
    pub fn of_curve(axis: &'a str, c: &'a crate::allan::AllanCurve) -> Self {
        table_of!(axis, c)
    }

    /// The table of a curve as stored.
    pub fn of_stored(axis: &'a str, c: &'a crate::analysis::StoredCurve) -> Self {
        table_of!(axis, c)
    }

    /// The table of a deviation asked for with `--deviation`.
    pub fn of_deviation(axis: &'a str, d: &'a crate::analysis::DeviationReport) -> Self {
        let c = &d.curve;
        let unit = if c.deviation.is_of_phase() {
            "arcsec"
        } else {
            "deg_h"
        };
        AllanTable {
            axis,
            value: (c.deviation.as_str(), unit),
            tau_s: &c.tau_s,
            m: &c.m,
            n_terms: &c.n_terms,
            alpha: &c.alpha,
            edf: &c.edf,
            adev: &c.dev,
            adev_lo: &c.lo,
            adev_hi: &c.hi,
        }
    }
}

/// A file name made of letters, digits, `.`, `_` and `-` only (anything
/// else becomes `_`), safe inside a quoted `Content-Disposition` value.
pub fn safe_filename(stem: &str) -> String {
    let clean: String = stem
        .chars()
        .take(120)
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-') {
                c
            } else {
                '_'
            }
        })
        .collect();
    let clean = clean.trim_start_matches('.');
    if clean.is_empty() {
        "export.csv".to_string()
    } else {
        format!("{clean}.csv")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_are_quoted_only_when_needed() {
        let mut w = CsvWriter::new();
        w.text("plain")
            .text("a,b")
            .text("say \"hi\"")
            .text("two\nlines")
            .text("")
            .end_row();
        assert_eq!(
            w.finish(),
            "plain,\"a,b\",\"say \"\"hi\"\"\",\"two\nlines\",\r\n"
        );
    }

    #[test]
    fn formula_cells_are_neutralised_and_numbers_are_not() {
        let header = [
            "=HYPERLINK(\"http://x\")",
            "=cmd|' /C calc'!A0",
            "+SUM(1+1)",
            "@SUM(1)",
            "-2+3",
            "\tx",
            "\rx",
            "x=1",
        ];
        let mut w = CsvWriter::new();
        w.row(&header);
        w.number(-0.5).integer(-3).end_row();
        assert_eq!(
            w.finish(),
            "\"'=HYPERLINK(\"\"http://x\"\")\",'=cmd|' /C calc'!A0,'+SUM(1+1),'@SUM(1),'-2+3,'\tx,\"'\rx\",x=1\r\n-0.5,-3\r\n"
        );
    }

    #[test]
    fn numbers_round_trip_and_non_finite_is_empty() {
        for v in [
            0.1 + 0.2,
            1e-300,
            -2.5e17,
            0.007_123_456_789_012_345,
            5e-324,
        ] {
            let mut w = CsvWriter::new();
            w.number(v);
            assert_eq!(w.finish().parse::<f64>().unwrap(), v);
        }
        let mut w = CsvWriter::new();
        w.number(f64::NAN)
            .number(f64::INFINITY)
            .opt_number(None)
            .end_row();
        assert_eq!(w.finish(), ",,\r\n");
    }

    #[test]
    fn history_header_has_the_unit() {
        let csv = history_csv(
            Term::N,
            &[HistoryPoint {
                t: "2026-01-01T00:00:10Z".into(),
                value: 0.25,
                std_error: Some(0.03),
                run_id: 3,
                frame: 0,
            }],
        );
        assert_eq!(
            csv,
            "t,value_deg_per_sqrt_h,std_error_deg_per_sqrt_h,run_id,frame\r\n2026-01-01T00:00:10Z,0.25,0.03,3,0\r\n"
        );
    }

    #[test]
    fn analysis_rows_per_frame_and_axis_with_user_axis_names_quoted() {
        let json = r#"{"sample_rate_hz":1,"axes":[{"name":"x,1","allan":{},"frames":[
            {"index":0,"start_s":0,"end_s":20,"centre_s":10,"coefficients":{"Q":1,"N":0.5,"B":null,"K":2,"R":0}},
            {"index":1,"start_s":20,"end_s":40,"centre_s":30,"coefficients":{"Q":1,"N":0.5,"B":3,"K":2,"R":0}}]},
            {"name":"y","frames":[]}]}"#;
        let frames = StoredReport::from_json(json).unwrap();
        let csv = analysis_csv(&frames, |c| format!("t{c}"));
        let lines: Vec<&str> = csv.split("\r\n").collect();
        assert_eq!(
            lines[0],
            "axis,frame,start_s,end_s,t,Q_arcsec,N_deg_per_sqrt_h,B_deg_per_h,K_deg_per_h_per_sqrt_h,R_deg_per_h2"
        );
        assert_eq!(lines[1], "\"x,1\",0,0,20,t10,1,0.5,,2,0");
        assert_eq!(lines[2], "\"x,1\",1,20,40,t30,1,0.5,3,2,0");
        assert_eq!(lines.len(), 4);
    }

    #[test]
    fn filenames_are_safe() {
        assert_eq!(safe_filename("SN-1_x_N"), "SN-1_x_N.csv");
        assert_eq!(safe_filename("a\"b/c\r\n"), "a_b_c__.csv");
        assert_eq!(safe_filename("../.."), "_...csv");
        assert_eq!(safe_filename(""), "export.csv");
    }
}
