//! Which columns of a CSV header are time and which are axes: recognised
//! by name and unit, or chosen by the caller ([`ColumnChoice`]).
//!
//! A time column is named `t`, `time` or `timestamp` (any case), with an
//! optional unit as a suffix (`time_s`, `timestamp_ns`) or in brackets
//! (`Time (s)`, `t [ms]`). `%time` and `field.header.stamp`, as
//! `rostopic echo -p` writes them, are nanoseconds. Every time-named column
//! is left out of the axes; the first one is the time.

use super::RecordingError;

/// The caller's choice of columns, validated against the header once it
/// is read.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ColumnChoice {
    /// The time column; `None` recognises it by name.
    pub time: Option<String>,
    /// The axis columns, in this order; `None` takes every column that is
    /// not time.
    pub axes: Option<Vec<String>>,
}

impl ColumnChoice {
    /// Whether the caller chose anything (binary input has no names to
    /// choose from).
    pub fn is_default(&self) -> bool {
        self.time.is_none() && self.axes.is_none()
    }

    /// Parses a comma-separated axis list such as `gx,gy,gz`.
    pub fn parse_axes(list: &str) -> Result<Vec<String>, String> {
        let names: Vec<String> = list.split(',').map(|s| s.trim().to_string()).collect();
        if names.iter().any(String::is_empty) {
            return Err(format!(
                "{list:?} has an empty name; give column names separated by commas, e.g. gx,gy,gz"
            ));
        }
        if let Some(dup) = names
            .iter()
            .enumerate()
            .find(|(i, n)| names[..*i].contains(n))
        {
            return Err(format!("column {:?} is listed twice", dup.1));
        }
        Ok(names)
    }
}

/// Where each column of a header goes.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// Index of the time column, with the factor that turns its values
    /// into seconds.
    pub time: Option<(usize, f64)>,
    /// For every column of the file, the axis it fills (`None`: not read).
    pub axis_of: Vec<Option<usize>>,
    /// Names of the axes, in axis order.
    pub axis_names: Vec<String>,
}

/// Seconds per unit of the units a time column may name.
const TIME_UNITS: [(&[&str], f64); 6] = [
    (&["s", "sec", "secs", "second", "seconds"], 1.0),
    (&["ms"], 1e-3),
    (&["us", "\u{b5}s", "\u{3bc}s"], 1e-6),
    (&["ns"], 1e-9),
    (&["min"], 60.0),
    (&["h"], 3600.0),
];

const TIME_NAMES: [&str; 3] = ["t", "time", "timestamp"];

/// How a column name reads as time.
#[derive(Debug, Clone, PartialEq)]
enum TimeName {
    /// Not a time column.
    No,
    /// Time, with seconds per unit.
    Seconds(f64),
    /// Named time, in a unit not understood.
    UnknownUnit(String),
}

fn seconds_per(unit: &str) -> Option<f64> {
    TIME_UNITS
        .iter()
        .find(|(names, _)| names.contains(&unit))
        .map(|(_, s)| *s)
}

fn time_name(name: &str) -> TimeName {
    let lower = name.trim().to_lowercase();
    if lower == "%time" || lower == "field.header.stamp" {
        return TimeName::Seconds(1e-9);
    }
    let bracketed = [('(', ')'), ('[', ']')]
        .into_iter()
        .find_map(|(open, close)| {
            let inner = lower.strip_suffix(close)?;
            let (base, unit) = inner.rsplit_once(open)?;
            Some((base.trim().to_string(), unit.trim().to_string()))
        });
    if let Some((base, unit)) = bracketed {
        if !TIME_NAMES.contains(&base.as_str()) {
            return TimeName::No;
        }
        return match seconds_per(&unit) {
            Some(s) => TimeName::Seconds(s),
            None => TimeName::UnknownUnit(unit),
        };
    }
    if TIME_NAMES.contains(&lower.as_str()) {
        return TimeName::Seconds(1.0);
    }
    // A suffix counts only when it is a unit: `t_imu` is not time.
    match lower.rsplit_once('_') {
        Some((base, unit)) if TIME_NAMES.contains(&base) => {
            seconds_per(unit).map_or(TimeName::No, TimeName::Seconds)
        }
        _ => TimeName::No,
    }
}

/// Lays out the columns `names` of the header on `line` as `choice` asks.
/// `recognise_time` is false for a file without a header, whose names are
/// made up.
pub fn layout(
    names: &[String],
    choice: &ColumnChoice,
    recognise_time: bool,
    line: usize,
) -> Result<Layout, RecordingError> {
    let unknown = |name: &str, parameter: &'static str| RecordingError::UnknownColumn {
        parameter,
        name: name.to_string(),
        available: names.to_vec(),
    };
    let reading: Vec<TimeName> = names
        .iter()
        .map(|n| {
            if recognise_time {
                time_name(n)
            } else {
                TimeName::No
            }
        })
        .collect();
    let time = match &choice.time {
        Some(wanted) => {
            let i = names
                .iter()
                .position(|n| n == wanted)
                .ok_or_else(|| unknown(wanted, "time_column"))?;
            let seconds = match time_name(wanted) {
                TimeName::Seconds(s) => s,
                _ => 1.0,
            };
            Some((i, seconds))
        }
        None => {
            if let Some((i, TimeName::UnknownUnit(unit))) = reading
                .iter()
                .enumerate()
                .find(|(_, r)| matches!(r, TimeName::UnknownUnit(_)))
            {
                let units: Vec<&str> = TIME_UNITS.iter().map(|(n, _)| n[0]).collect();
                return Err(RecordingError::BadHeader {
                    line,
                    message: format!(
                        "column {:?} looks like time, in {unit:?}, which is not one of {}; \
                         rename it or name the time column with time_column",
                        names[i],
                        units.join(", ")
                    ),
                });
            }
            reading.iter().enumerate().find_map(|(i, r)| match r {
                TimeName::Seconds(s) => Some((i, *s)),
                _ => None,
            })
        }
    };
    let time_index = time.map(|(i, _)| i);
    let mut axis_of = vec![None; names.len()];
    let axis_names: Vec<String> = match &choice.axes {
        Some(wanted) => {
            for (slot, w) in wanted.iter().enumerate() {
                let i = names
                    .iter()
                    .position(|n| n == w)
                    .ok_or_else(|| unknown(w, "columns"))?;
                if Some(i) == time_index {
                    return Err(RecordingError::BadHeader {
                        line,
                        message: format!("column {w:?} is the time column and cannot be an axis"),
                    });
                }
                axis_of[i] = Some(slot);
            }
            wanted.clone()
        }
        None => {
            let mut out = Vec::new();
            for (i, n) in names.iter().enumerate() {
                if Some(i) != time_index && reading[i] == TimeName::No {
                    axis_of[i] = Some(out.len());
                    out.push(n.clone());
                }
            }
            out
        }
    };
    if axis_names.is_empty() {
        return Err(RecordingError::NoAxisColumn { line });
    }
    Ok(Layout {
        time,
        axis_of,
        axis_names,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn time_columns_are_recognised_by_name_and_unit() {
        for (name, seconds) in [
            ("t", 1.0),
            ("Time", 1.0),
            ("TIMESTAMP", 1.0),
            ("time_s", 1.0),
            ("Time (s)", 1.0),
            ("t [s]", 1.0),
            ("t [ms]", 1e-3),
            ("time_us", 1e-6),
            ("Time (\u{b5}s)", 1e-6),
            ("timestamp_ns", 1e-9),
            ("%time", 1e-9),
            ("field.header.stamp", 1e-9),
            ("time (min)", 60.0),
        ] {
            assert_eq!(time_name(name), TimeName::Seconds(seconds), "{name}");
        }
        for name in ["gx", "t_imu", "temp", "time_x", "x (s)", "timer", "dt"] {
            assert_eq!(time_name(name), TimeName::No, "{name}");
        }
        assert_eq!(
            time_name("Time (fortnights)"),
            TimeName::UnknownUnit("fortnights".into())
        );
    }

    #[test]
    fn every_time_column_is_left_out_of_the_axes_and_the_first_is_the_time() {
        let l = layout(
            &names(&["time_s", "gx", "timestamp_ns", "gy"]),
            &ColumnChoice::default(),
            true,
            1,
        )
        .unwrap();
        assert_eq!(l.time, Some((0, 1.0)));
        assert_eq!(l.axis_names, names(&["gx", "gy"]));
        assert_eq!(l.axis_of, vec![None, Some(0), None, Some(1)]);
    }

    #[test]
    fn chosen_columns_pick_the_axes_in_their_order_and_skip_the_rest() {
        let header = names(&["Time (s)", "gx", "gy", "gz", "temp"]);
        let choice = ColumnChoice {
            time: None,
            axes: Some(names(&["gz", "gx"])),
        };
        let l = layout(&header, &choice, true, 1).unwrap();
        assert_eq!(l.time, Some((0, 1.0)));
        assert_eq!(l.axis_names, names(&["gz", "gx"]));
        assert_eq!(l.axis_of, vec![None, Some(1), None, Some(0), None]);
        // An explicit time column, in a unit its name does not say.
        let choice = ColumnChoice {
            time: Some("temp".into()),
            axes: Some(names(&["gx"])),
        };
        assert_eq!(
            layout(&header, &choice, true, 1).unwrap().time,
            Some((4, 1.0))
        );
    }

    #[test]
    fn a_bad_choice_names_the_parameter_and_the_columns_there_are() {
        let header = names(&["t", "gx", "gy"]);
        let choice = ColumnChoice {
            time: None,
            axes: Some(names(&["gx", "gq"])),
        };
        let err = layout(&header, &choice, true, 1).unwrap_err();
        assert_eq!(
            err.to_string(),
            "columns: there is no column \"gq\"; the header has \"t\", \"gx\", \"gy\""
        );
        let choice = ColumnChoice {
            time: Some("clock".into()),
            axes: None,
        };
        let err = layout(&header, &choice, true, 1).unwrap_err();
        assert!(err.to_string().starts_with("time_column: "), "{err}");
        let choice = ColumnChoice {
            time: None,
            axes: Some(names(&["t"])),
        };
        let err = layout(&header, &choice, true, 1).unwrap_err();
        assert!(err.to_string().contains("is the time column"), "{err}");
        let err = layout(
            &names(&["Time (fortnights)", "gx"]),
            &ColumnChoice::default(),
            true,
            1,
        )
        .unwrap_err();
        assert!(err.to_string().contains("\"fortnights\""), "{err}");
        assert_eq!(
            ColumnChoice::parse_axes("gx,,gz").unwrap_err(),
            "\"gx,,gz\" has an empty name; give column names separated by commas, e.g. gx,gy,gz"
        );
        assert!(ColumnChoice::parse_axes("gx,gx").is_err());
        assert_eq!(
            ColumnChoice::parse_axes(" gx, gy ").unwrap(),
            names(&["gx", "gy"])
        );
    }

    #[test]
    fn a_file_without_a_header_has_no_time_column_unless_chosen() {
        let header = names(&["x", "y"]);
        let l = layout(&header, &ColumnChoice::default(), false, 1).unwrap();
        assert_eq!(l.time, None);
        assert_eq!(l.axis_names, header);
    }
}
