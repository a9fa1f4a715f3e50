//! A gyro's serial number, checked once where it enters (a path, a query,
//! the CLI) and then passed on as a [`Serial`].

use std::fmt;
use std::str::FromStr;

/// A serial: a letter or digit, then up to 63 of letters, digits, `.`, `_`
/// and `-`. Safe in paths, file names and log lines.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Serial(String);

/// The pattern every serial matches, as the error and openapi.yaml say it.
pub const SERIAL_PATTERN: &str = "^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$";

/// A text that is not a serial.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("must match {SERIAL_PATTERN}")]
pub struct BadSerial;

impl Serial {
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl FromStr for Serial {
    type Err = BadSerial;

    fn from_str(s: &str) -> Result<Self, BadSerial> {
        let mut chars = s.chars();
        let first_ok = chars.next().is_some_and(|c| c.is_ascii_alphanumeric());
        let rest_ok = chars.all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-'));
        if first_ok && rest_ok && s.len() <= 64 {
            Ok(Serial(s.to_string()))
        } else {
            Err(BadSerial)
        }
    }
}

impl AsRef<str> for Serial {
    fn as_ref(&self) -> &str {
        &self.0
    }
}

impl std::ops::Deref for Serial {
    type Target = str;
    fn deref(&self) -> &str {
        &self.0
    }
}

impl fmt::Display for Serial {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl serde::Serialize for Serial {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn serials_are_checked() {
        for ok in ["SN-0042", "a", "0.b_c-d", &"x".repeat(64)] {
            assert_eq!(ok.parse::<Serial>().unwrap().as_str(), ok);
        }
        for bad in ["", "-a", ".a", "a b", "a/b", "é", &"x".repeat(65)] {
            assert_eq!(bad.parse::<Serial>(), Err(BadSerial), "{bad:?}");
        }
        assert!(BadSerial.to_string().contains(SERIAL_PATTERN));
    }
}
