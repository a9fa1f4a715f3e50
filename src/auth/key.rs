//! The key format `gyc_<id>_<64 hex digits>`: 256 random bits from the
//! operating system, plus the row id so that a presented key is checked
//! against exactly one stored digest. Only `SHA-256(key)` is stored, and the
//! digests are compared in constant time, so neither the database nor the
//! answer time gives a key away.

use std::fmt::Write as _;

use rand::TryRng;
use rand::rngs::SysRng;
use sha2::{Digest, Sha256};
use subtle::ConstantTimeEq;
use thiserror::Error;

const PREFIX: &str = "gyc_";
const SECRET_BYTES: usize = 32;

#[derive(Debug, Error, PartialEq, Eq)]
pub enum KeyError {
    #[error("the operating system's random source failed: {0}")]
    Random(String),
    #[error("not a gyrocast key (expected gyc_<id>_<64 hex digits>)")]
    Malformed,
}

/// A newly made key: shown once, then only its digest is kept.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ApiKey {
    pub id: i64,
    text: String,
}

impl ApiKey {
    /// A fresh key for row `id`.
    pub fn generate(id: i64) -> Result<Self, KeyError> {
        let mut secret = [0u8; SECRET_BYTES];
        SysRng
            .try_fill_bytes(&mut secret)
            .map_err(|e| KeyError::Random(e.to_string()))?;
        let mut text = format!("{PREFIX}{id}_");
        for b in secret {
            let _ = write!(text, "{b:02x}");
        }
        Ok(ApiKey { id, text })
    }

    /// The key as the client sends it.
    pub fn text(&self) -> &str {
        &self.text
    }

    pub fn digest(&self) -> [u8; 32] {
        digest(&self.text)
    }
}

/// SHA-256 of a key's text: what the database holds.
pub fn digest(text: &str) -> [u8; 32] {
    Sha256::digest(text.as_bytes()).into()
}

/// A key taken from an `Authorization` header, not yet checked.
#[derive(Debug, Clone)]
pub struct PresentedKey {
    pub id: i64,
    digest: [u8; 32],
}

impl PresentedKey {
    /// Reads the id out of a key's text. The secret part must have the
    /// right shape too, so that garbage is told apart from a wrong key.
    pub fn parse(text: &str) -> Result<Self, KeyError> {
        let rest = text.strip_prefix(PREFIX).ok_or(KeyError::Malformed)?;
        let (id, secret) = rest.split_once('_').ok_or(KeyError::Malformed)?;
        let id: i64 = id.parse().map_err(|_| KeyError::Malformed)?;
        if id <= 0
            || secret.len() != 2 * SECRET_BYTES
            || !secret.bytes().all(|b| b.is_ascii_hexdigit())
        {
            return Err(KeyError::Malformed);
        }
        Ok(PresentedKey {
            id,
            digest: digest(text),
        })
    }

    /// Constant-time comparison with a stored digest.
    pub fn matches(&self, stored: &[u8]) -> bool {
        stored.len() == self.digest.len() && bool::from(self.digest.ct_eq(stored))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_generated_key_parses_and_matches_its_digest() {
        let key = ApiKey::generate(42).unwrap();
        assert!(key.text().starts_with("gyc_42_"));
        assert_eq!(key.text().len(), "gyc_42_".len() + 64);
        let presented = PresentedKey::parse(key.text()).unwrap();
        assert_eq!(presented.id, 42);
        assert!(presented.matches(&key.digest()));
    }

    #[test]
    fn keys_are_random() {
        let a = ApiKey::generate(1).unwrap();
        let b = ApiKey::generate(1).unwrap();
        assert_ne!(a.text(), b.text());
        assert!(!PresentedKey::parse(a.text()).unwrap().matches(&b.digest()));
    }

    #[test]
    fn a_changed_secret_does_not_match() {
        let key = ApiKey::generate(7).unwrap();
        let mut text = key.text().to_string();
        let last = if text.ends_with('0') { '1' } else { '0' };
        text.pop();
        text.push(last);
        assert!(!PresentedKey::parse(&text).unwrap().matches(&key.digest()));
        // A digest of the wrong length never matches.
        assert!(!PresentedKey::parse(key.text()).unwrap().matches(&[0u8; 16]));
    }

    #[test]
    fn malformed_keys_are_told_apart() {
        for bad in [
            "",
            "Bearer",
            "gyc_",
            "gyc_1",
            "gyc_x_00",
            "gyc_0_0000000000000000000000000000000000000000000000000000000000000000",
            "gyc_-3_0000000000000000000000000000000000000000000000000000000000000000",
            "gyc_1_zz00000000000000000000000000000000000000000000000000000000000000",
            "gyc_1_00",
            "abc_1_0000000000000000000000000000000000000000000000000000000000000000",
        ] {
            assert_eq!(
                PresentedKey::parse(bad).unwrap_err(),
                KeyError::Malformed,
                "{bad}"
            );
        }
    }
}
