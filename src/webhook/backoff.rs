//! The retry schedule of a delivery: exponential from a base delay,
//! capped, with a bound on the number of attempts.

use std::time::Duration;

/// Delay after the n-th failed attempt: `base * 2^(n-1)`, at most `cap`;
/// after `max_attempts` failures, no more attempts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Backoff {
    pub base: Duration,
    pub cap: Duration,
    pub max_attempts: u32,
}

impl Default for Backoff {
    /// 1 s, 2 s, 4 s ... capped at 5 min, 10 attempts in all.
    fn default() -> Self {
        Backoff {
            base: Duration::from_secs(1),
            cap: Duration::from_secs(300),
            max_attempts: 10,
        }
    }
}

impl Backoff {
    /// How long to wait after `failed` attempts have failed (1 for the
    /// first), or `None` when that was the last one allowed.
    pub fn after(&self, failed: u32) -> Option<Duration> {
        if failed == 0 {
            return Some(Duration::ZERO);
        }
        if failed >= self.max_attempts {
            return None;
        }
        let factor = 1u32.checked_shl(failed - 1).unwrap_or(u32::MAX);
        Some(self.base.saturating_mul(factor).min(self.cap))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn doubles_then_caps_then_gives_up() {
        let b = Backoff::default();
        let secs: Vec<u64> = (1..10).map(|n| b.after(n).unwrap().as_secs()).collect();
        assert_eq!(secs, [1, 2, 4, 8, 16, 32, 64, 128, 256]);
        assert_eq!(b.after(10), None);
        let long = Backoff {
            max_attempts: 100,
            ..b
        };
        assert_eq!(long.after(9).unwrap(), Duration::from_secs(256));
        assert_eq!(long.after(10).unwrap(), Duration::from_secs(300));
        assert_eq!(long.after(60).unwrap(), Duration::from_secs(300));
        assert_eq!(b.after(0), Some(Duration::ZERO));
    }
}
