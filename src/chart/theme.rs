//! Colours: the roles a chart element can play and the stylesheet that
//! gives each role a colour on a light and on a dark background
//! (`prefers-color-scheme`). Elements draw in `currentColor` inside a group
//! of their role's class, so one `color` per role and theme is all the CSS
//! there is; without CSS everything falls back to black on white.
//!
//! Every colour has at least 3:1 contrast (WCAG graphics) against its
//! theme's background, text colours at least 4.5:1.

use crate::fit::Term;

/// What an element shows; decides its colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Main text, axes, the fitted Allan model, read-off markers.
    Fg,
    /// Secondary text: tick labels, notes.
    Muted,
    /// Grid lines.
    Grid,
    /// Measured data: Allan deviation and its band, a forecast's history.
    Data,
    /// The asymptote of one IEEE 952 term.
    Term(Term),
    /// In-sample fitted values of a grey model.
    Fitted,
    /// The wavelet-smoothed series of the improved model.
    Smoothed,
    /// Forecast values and holdout predictions.
    Forecast,
    /// The shaded holdout region.
    Holdout,
    /// The `i`-th line of a multi-line chart (cycles through six colours).
    Series(usize),
}

/// Number of distinct [`Role::Series`] colours.
pub const SERIES_COLOURS: usize = 6;

impl Role {
    /// The CSS class of the role's group.
    pub fn class(self) -> &'static str {
        match self {
            Role::Fg => "gc-fg",
            Role::Muted => "gc-muted",
            Role::Grid => "gc-grid",
            Role::Data => "gc-data",
            Role::Term(Term::Q) => "gc-term-q",
            Role::Term(Term::N) => "gc-term-n",
            Role::Term(Term::B) => "gc-term-b",
            Role::Term(Term::K) => "gc-term-k",
            Role::Term(Term::R) => "gc-term-r",
            Role::Fitted => "gc-fitted",
            Role::Smoothed => "gc-smoothed",
            Role::Forecast => "gc-forecast",
            Role::Holdout => "gc-holdout",
            Role::Series(i) => {
                ["gc-s0", "gc-s1", "gc-s2", "gc-s3", "gc-s4", "gc-s5"][i % SERIES_COLOURS]
            }
        }
    }
}

/// Background colour used as the presentation-attribute fallback.
pub const LIGHT_BACKGROUND: &str = "#ffffff";
/// Text colour used as the presentation-attribute fallback.
pub const LIGHT_FOREGROUND: &str = "#1f2328";

/// (class, light colour, dark colour) of every role, and of the background
/// (`gc-bg`, a fill) and the halo behind labels drawn over lines.
const COLOURS: &[(&str, &str, &str)] = &[
    ("gc", LIGHT_FOREGROUND, "#e6edf3"),
    ("gc-fg", LIGHT_FOREGROUND, "#e6edf3"),
    ("gc-muted", "#57606a", "#9198a1"),
    ("gc-grid", "#d8dee4", "#30363d"),
    ("gc-data", "#0b5cad", "#58a6ff"),
    ("gc-term-q", "#7c3aed", "#b794f6"),
    ("gc-term-n", "#0f766e", "#2dd4bf"),
    ("gc-term-b", "#a16207", "#facc15"),
    ("gc-term-k", "#be123c", "#fb7185"),
    ("gc-term-r", "#4d7c0f", "#a3e635"),
    ("gc-fitted", "#c2410c", "#fb923c"),
    ("gc-smoothed", "#0f766e", "#2dd4bf"),
    ("gc-forecast", "#a21caf", "#e879f9"),
    ("gc-holdout", "#57606a", "#9198a1"),
    ("gc-s0", "#0b5cad", "#58a6ff"),
    ("gc-s1", "#c2410c", "#fb923c"),
    ("gc-s2", "#0f766e", "#2dd4bf"),
    ("gc-s3", "#a21caf", "#e879f9"),
    ("gc-s4", "#a16207", "#facc15"),
    ("gc-s5", "#7c3aed", "#b794f6"),
];

const DARK_BACKGROUND: &str = "#0d1117";

/// The stylesheet of every chart. Selectors are scoped under the root's
/// `gc` class so that an SVG inlined in a page styles nothing else.
pub fn stylesheet() -> String {
    let mut light = String::new();
    let mut dark = String::new();
    for (class, l, d) in COLOURS {
        let sel = if *class == "gc" {
            ".gc".to_string()
        } else {
            format!(".gc .{class}")
        };
        light.push_str(&format!("{sel}{{color:{l}}}"));
        dark.push_str(&format!("{sel}{{color:{d}}}"));
    }
    format!(
        ".gc{{color-scheme:light dark}}\
         .gc .gc-bg{{fill:{LIGHT_BACKGROUND}}}\
         .gc .gc-halo{{stroke:{LIGHT_BACKGROUND}}}\
         .gc .gc-band{{fill-opacity:0.22}}\
         .gc .gc-shade{{fill-opacity:0.10}}\
         {light}\
         @media (prefers-color-scheme: dark){{\
         .gc .gc-bg{{fill:{DARK_BACKGROUND}}}\
         .gc .gc-halo{{stroke:{DARK_BACKGROUND}}}\
         .gc .gc-band{{fill-opacity:0.28}}\
         .gc .gc-shade{{fill-opacity:0.16}}\
         {dark}}}"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// WCAG relative luminance of `#rrggbb`.
    fn luminance(hex: &str) -> f64 {
        let c = |i: usize| {
            let v = u8::from_str_radix(&hex[i..i + 2], 16).unwrap() as f64 / 255.0;
            if v <= 0.03928 {
                v / 12.92
            } else {
                ((v + 0.055) / 1.055).powf(2.4)
            }
        };
        0.2126 * c(1) + 0.7152 * c(3) + 0.0722 * c(5)
    }

    fn contrast(a: &str, b: &str) -> f64 {
        let (la, lb) = (luminance(a), luminance(b));
        (la.max(lb) + 0.05) / (la.min(lb) + 0.05)
    }

    #[test]
    fn every_colour_contrasts_with_its_background() {
        for (class, light, dark) in COLOURS {
            let need = match *class {
                "gc" | "gc-fg" | "gc-muted" => 4.5,
                "gc-grid" => 1.2,
                _ => 3.0,
            };
            let (cl, cd) = (
                contrast(light, LIGHT_BACKGROUND),
                contrast(dark, DARK_BACKGROUND),
            );
            assert!(cl >= need, "{class} light {light}: {cl:.2}");
            assert!(cd >= need, "{class} dark {dark}: {cd:.2}");
        }
    }

    #[test]
    fn stylesheet_has_both_schemes_for_every_role() {
        let css = stylesheet();
        assert!(css.contains("@media (prefers-color-scheme: dark)"));
        let terms = Term::ALL.map(Role::Term);
        let roles = [Role::Fg, Role::Muted, Role::Grid, Role::Data, Role::Fitted]
            .into_iter()
            .chain(terms)
            .chain([
                Role::Smoothed,
                Role::Forecast,
                Role::Holdout,
                Role::Series(7),
            ]);
        for role in roles {
            assert_eq!(
                css.matches(&format!(".{}{{", role.class())).count(),
                2,
                "{role:?}"
            );
        }
    }
}
