//! Data generations: counters that change whenever the runs or frames a
//! GET could show change, so the HTTP layer can keep answers until then.
//! One counter covers the whole store; each serial also remembers the
//! counter's value at its own last change, so an upload for one gyro does
//! not throw away the cached answers about every other gyro.

use std::collections::HashMap;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

#[derive(Debug, Default)]
pub(super) struct Generations {
    global: AtomicU64,
    serials: Mutex<HashMap<String, u64>>,
}

impl Generations {
    pub(super) fn global(&self) -> u64 {
        self.global.load(Ordering::Acquire)
    }

    /// The generation of one serial's data (0 until it first changes).
    pub(super) fn of(&self, serial: &str) -> u64 {
        self.lock().get(serial).copied().unwrap_or(0)
    }

    /// Marks a committed change to `serial`'s runs or frames. Call it after
    /// the commit: a reader that saw the old generation then keeps an
    /// answer that is merely stale, never one filed under the new one.
    pub(super) fn bump(&self, serial: &str) {
        let mut serials = self.lock();
        let g = self.global.fetch_add(1, Ordering::AcqRel) + 1;
        serials.insert(serial.to_string(), g);
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, HashMap<String, u64>> {
        // A panic elsewhere cannot leave the map half-written.
        self.serials.lock().unwrap_or_else(|p| p.into_inner())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_change_moves_its_serial_and_the_whole_store_but_no_other_serial() {
        let g = Generations::default();
        let (a0, b0, all0) = (g.of("A"), g.of("B"), g.global());
        g.bump("A");
        assert_ne!(g.of("A"), a0);
        assert_eq!(g.of("B"), b0);
        assert_ne!(g.global(), all0);
        let a1 = g.of("A");
        g.bump("B");
        assert_eq!(g.of("A"), a1);
        g.bump("A");
        assert_ne!(g.of("A"), a1, "every change moves it again");
    }
}
