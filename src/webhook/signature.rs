//! The delivery signature: HMAC-SHA256 over the exact body bytes with the
//! deployment's secret, sent as `X-Gyrocast-Signature: sha256=<hex>`.

use hmac::{Hmac, KeyInit, Mac};
use sha2::Sha256;

/// What the signature header value starts with.
pub const SIGNATURE_PREFIX: &str = "sha256=";

type HmacSha256 = Hmac<Sha256>;

/// `sha256=<lower-case hex of HMAC-SHA256(secret, body)>`.
pub fn sign(secret: &[u8], body: &[u8]) -> String {
    // HMAC takes keys of any length, so this cannot fail.
    let mut mac = HmacSha256::new_from_slice(secret).expect("HMAC accepts any key length");
    mac.update(body);
    let tag = mac.finalize().into_bytes();
    let mut out = String::with_capacity(SIGNATURE_PREFIX.len() + 64);
    out.push_str(SIGNATURE_PREFIX);
    for b in tag.iter() {
        out.push_str(&format!("{b:02x}"));
    }
    out
}

/// True when `header` is the signature of `body` under `secret`
/// (compared in constant time).
pub fn verify(secret: &[u8], body: &[u8], header: &str) -> bool {
    use subtle::ConstantTimeEq;
    let expected = sign(secret, body);
    expected.as_bytes().ct_eq(header.trim().as_bytes()).into()
}

/// A new secret from 32 random bytes, as 64 hex characters; `None` if the
/// system has no randomness to give.
pub fn generate_secret(random: impl FnOnce(&mut [u8; 32]) -> bool) -> Option<String> {
    let mut bytes = [0u8; 32];
    if !random(&mut bytes) {
        return None;
    }
    Some(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rfc4231_test_case_2() {
        // RFC 4231, test case 2: key "Jefe".
        let sig = sign(b"Jefe", b"what do ya want for nothing?");
        assert_eq!(
            sig,
            "sha256=5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843"
        );
        assert!(verify(b"Jefe", b"what do ya want for nothing?", &sig));
        assert!(!verify(b"Jefe", b"what do ya want for nothing!", &sig));
        assert!(!verify(b"jefe", b"what do ya want for nothing?", &sig));
    }

    #[test]
    fn secrets_are_hex() {
        let s = generate_secret(|b| {
            b.fill(0xab);
            true
        })
        .unwrap();
        assert_eq!(s.len(), 64);
        assert!(s.chars().all(|c| c.is_ascii_hexdigit()));
        assert!(generate_secret(|_| false).is_none());
    }
}
