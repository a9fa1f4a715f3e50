//! Label text: numbers to significant digits or powers of ten with
//! superscript exponents, tick labels, the crate's ASCII units in
//! typographic form ("deg/sqrt(h)" -> "deg/√h"), and an estimate of how
//! wide a label is (there is no font metrics on the server).

/// Typographic minus sign (U+2212), used in every label.
pub const MINUS: char = '\u{2212}';

/// What a chart or table shows for a coefficient that is not resolved.
pub const DASH: &str = "-";

/// `e` in superscript digits, e.g. -3 -> "⁻³".
pub fn superscript(e: i32) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::new();
    if e < 0 {
        s.push('⁻');
    }
    for d in e.unsigned_abs().to_string().bytes() {
        s.push(DIGITS[(d - b'0') as usize]);
    }
    s
}

/// Replaces ASCII hyphen-minus signs with [`MINUS`].
fn typographic_minus(s: String) -> String {
    if s.contains('-') {
        s.replace('-', &MINUS.to_string())
    } else {
        s
    }
}

/// `10^e` as a label: plain ("0.01", "1", "1000") when `plain`, else
/// "10⁻²".
pub fn decade_label(e: i32, plain: bool) -> String {
    if plain {
        if e >= 0 {
            format!("1{}", "0".repeat(e as usize))
        } else {
            format!("0.{}1", "0".repeat((-e - 1) as usize))
        }
    } else {
        format!("10{}", superscript(e))
    }
}

/// Decimal exponent of a finite non-zero `v`, robust to `log10` rounding
/// (1000 -> 3, not 2).
fn exponent(v: f64) -> i32 {
    let l = v.abs().log10();
    let r = l.round();
    if (l - r).abs() < 1e-9 {
        r as i32
    } else {
        l.floor() as i32
    }
}

/// `v` to `digits` significant digits: plain decimals for 1e-3 <= |v| < 1e5,
/// otherwise "1.23×10⁻⁴". "0" for zero, "∞"/"−∞" for infinities, "n/a"
/// for NaN.
pub fn significant(v: f64, digits: usize) -> String {
    let digits = digits.max(1);
    if v.is_nan() {
        return "n/a".into();
    }
    if v.is_infinite() {
        return if v > 0.0 {
            "∞".into()
        } else {
            format!("{MINUS}∞")
        };
    }
    if v == 0.0 {
        return "0".into();
    }
    // Round to the digits first: 9.996 at 3 digits is 10.0, exponent 1.
    let e0 = exponent(v);
    let unit = 10f64.powi(e0 - digits as i32 + 1);
    let rounded = (v / unit).round() * unit;
    let e = exponent(rounded);
    let decimals = (digits as i32 - 1 - e).max(0) as usize;
    let s = if (-3..5).contains(&e) {
        format!("{rounded:.decimals$}")
    } else {
        let m = rounded / 10f64.powi(e);
        format!("{m:.0$}×10{1}", digits - 1, superscript(e))
    };
    typographic_minus(s)
}

/// [`significant`] without trailing zeros after the decimal point
/// ("1.00" -> "1", "12.50" -> "12.5"); for values that are not measured
/// to that many digits, such as a tau.
pub fn compact(v: f64, digits: usize) -> String {
    let s = significant(v, digits);
    if s.contains('.') && !s.contains('×') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Label of the linear tick `v` on an axis whose ticks are `step` apart and
/// whose largest magnitude is `max_abs`: as many decimals as the step
/// needs; a power-of-ten mantissa when the numbers are very large or small.
pub fn tick_label(v: f64, step: f64, max_abs: f64) -> String {
    if !(v.is_finite() && step.is_finite() && step > 0.0) {
        return String::new();
    }
    let v = if v.abs() < step * 1e-6 { 0.0 } else { v };
    let scientific = max_abs >= 1e6 || (max_abs > 0.0 && max_abs < 1e-3);
    let s = if scientific {
        let e = exponent(max_abs);
        let scale = 10f64.powi(e);
        let decimals = (-exponent(step / scale)).max(0) as usize;
        if v == 0.0 {
            "0".to_string()
        } else {
            format!("{:.decimals$}×10{}", v / scale, superscript(e))
        }
    } else {
        let decimals = (-exponent(step)).max(0) as usize;
        format!("{v:.decimals$}")
    };
    typographic_minus(s)
}

/// The crate's ASCII unit in typographic form: "sqrt(h)" -> "√h",
/// "^2" -> "²", "^3" -> "³"; anything else unchanged.
pub fn pretty_unit(unit: &str) -> String {
    let mut s = unit.trim().to_string();
    while let Some(start) = s.find("sqrt(") {
        let Some(len) = s[start..].find(')') else {
            break;
        };
        let inner = s[start + 5..start + len].to_string();
        let simple = inner.chars().all(char::is_alphanumeric);
        let replacement = if simple {
            format!("√{inner}")
        } else {
            format!("√({inner})")
        };
        s.replace_range(start..start + len + 1, &replacement);
    }
    s.replace("^2", "²").replace("^3", "³")
}

/// "name (unit)", or just the name when there is no unit.
pub fn with_unit(name: &str, unit: &str) -> String {
    let unit = pretty_unit(unit);
    if unit.is_empty() {
        name.to_string()
    } else {
        format!("{name} ({unit})")
    }
}

/// Estimated width in px of `s` set at `font_px` in a sans-serif face
/// (average advance 0.6 em; conservative so that layouts leave room).
pub fn text_width(s: &str, font_px: f64) -> f64 {
    s.chars().count() as f64 * font_px * 0.6
}

/// `s` shortened with "…" to at most `max_chars` characters.
pub fn truncate(s: &str, max_chars: usize) -> String {
    if s.chars().count() <= max_chars {
        return s.to_string();
    }
    let keep = max_chars.saturating_sub(1);
    let mut out: String = s.chars().take(keep).collect();
    out.push('…');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn superscripts() {
        assert_eq!(superscript(-12), "⁻¹²");
        assert_eq!(superscript(0), "⁰");
        assert_eq!(superscript(5), "⁵");
    }

    #[test]
    fn decades() {
        assert_eq!(decade_label(-2, true), "0.01");
        assert_eq!(decade_label(0, true), "1");
        assert_eq!(decade_label(3, true), "1000");
        assert_eq!(decade_label(-2, false), "10⁻²");
        assert_eq!(decade_label(0, false), "10⁰");
    }

    #[test]
    fn significant_digits() {
        assert_eq!(significant(0.005, 3), "0.00500");
        assert_eq!(significant(0.5, 3), "0.500");
        assert_eq!(significant(1234.5, 3), "1230");
        assert_eq!(significant(9.996, 3), "10.0");
        assert_eq!(significant(1.0e-4, 3), "1.00×10⁻⁴");
        assert_eq!(significant(-2.5e-7, 2), "−2.5×10⁻⁷");
        assert_eq!(significant(123_456.0, 3), "1.23×10⁵");
        assert_eq!(significant(0.0, 3), "0");
        assert_eq!(significant(f64::INFINITY, 3), "∞");
        assert_eq!(significant(f64::NAN, 3), "n/a");
        assert_eq!(significant(1000.0, 3), "1000");
    }

    #[test]
    fn compact_numbers() {
        assert_eq!(compact(1.0, 3), "1");
        assert_eq!(compact(12.5, 3), "12.5");
        assert_eq!(compact(1000.0, 3), "1000");
        assert_eq!(compact(2.0e-6, 3), "2.00×10⁻⁶");
    }

    #[test]
    fn tick_labels() {
        assert_eq!(tick_label(20.0, 20.0, 100.0), "20");
        assert_eq!(tick_label(0.0049, 0.0001, 0.0052), "0.0049");
        assert_eq!(tick_label(-0.5, 0.5, 2.0), "−0.5");
        assert_eq!(tick_label(1e-17, 0.1, 1.0), "0.0");
        assert_eq!(tick_label(2.0e-5, 5.0e-6, 4.0e-5), "2.0×10⁻⁵");
        assert_eq!(tick_label(3.0e6, 1.0e6, 5.0e6), "3×10⁶");
    }

    #[test]
    fn units() {
        assert_eq!(pretty_unit("deg/sqrt(h)"), "deg/√h");
        assert_eq!(pretty_unit("deg/h/sqrt(h)"), "deg/h/√h");
        assert_eq!(pretty_unit("deg/h^2"), "deg/h²");
        assert_eq!(pretty_unit("sqrt(Hz s)"), "√(Hz s)");
        assert_eq!(pretty_unit("sqrt(h"), "sqrt(h");
        assert_eq!(with_unit("N", "deg/sqrt(h)"), "N (deg/√h)");
        assert_eq!(with_unit("frame", ""), "frame");
    }

    #[test]
    fn truncation() {
        assert_eq!(truncate("abcdef", 4), "abc…");
        assert_eq!(truncate("abc", 4), "abc");
    }
}
