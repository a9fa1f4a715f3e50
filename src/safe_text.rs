//! What user-supplied names and labels may hold: printable text only. A
//! control character breaks logs and CSV rows; a bidirectional control
//! (U+202E RIGHT-TO-LEFT OVERRIDE and its kin) or an invisible format
//! character makes a name display as something it is not ("Trojan
//! Source", CVE-2021-42574). Both are refused where the text enters.

/// A character that is not allowed in names and labels: a control
/// character, a bidirectional control, or an invisible format character.
pub fn is_forbidden(c: char) -> bool {
    c.is_control()
        || matches!(
            c,
            // Arabic letter mark; zero-width space, joiners, LRM, RLM.
            '\u{061C}' | '\u{200B}'..='\u{200F}'
            // Line and paragraph separators; LRE, RLE, PDF, LRO, RLO.
            | '\u{2028}'..='\u{202E}'
            // Word joiner .. invisible operators; LRI, RLI, FSI, PDI.
            | '\u{2060}'..='\u{206F}'
            // Byte order mark / zero-width no-break space.
            | '\u{FEFF}'
        )
}

/// The first forbidden character of `text`, if any, for error messages.
pub fn first_forbidden(text: &str) -> Option<char> {
    text.chars().find(|c| is_forbidden(*c))
}

/// How a forbidden character is named in an error: `U+202E`.
pub fn describe(c: char) -> String {
    format!("U+{:04X}", c as u32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_controls_and_bidi_but_not_text() {
        for bad in [
            '\n', '\u{0}', '\u{7f}', '\u{202E}', '\u{2066}', '\u{200F}', '\u{FEFF}',
        ] {
            assert!(is_forbidden(bad), "{}", describe(bad));
        }
        for ok in ['a', 'é', 'Ω', '°', '√', '中', ' ', '=', '\u{00B5}'] {
            assert!(!is_forbidden(ok), "{}", describe(ok));
        }
        assert_eq!(first_forbidden("gx\u{202E}zy"), Some('\u{202E}'));
        assert_eq!(describe('\u{202E}'), "U+202E");
    }
}
