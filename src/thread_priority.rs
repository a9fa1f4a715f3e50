//! The scheduling classes of gyrocast's own threads, so that a GET is
//! answered promptly while the machine is busy with bulk work:
//!
//! - analysis threads run under Linux's `SCHED_IDLE` policy ([`idle`]):
//!   they get a core only when no other thread wants it;
//! - the parsers of uploads run at nice 10 ([`background`]): ahead of
//!   analyses, behind HTTP handlers and the database.
//!
//! No privilege is needed to lower one's own priority. Where it fails (or
//! on other systems) the thread keeps its priority; nothing else changes.

/// Moves the calling thread to `SCHED_IDLE`.
pub fn idle() {
    #[cfg(target_os = "linux")]
    // SAFETY: sched_setscheduler reads the param struct we pass by
    // reference and nothing else; pid 0 is the calling thread.
    unsafe {
        let param = libc::sched_param { sched_priority: 0 };
        if libc::sched_setscheduler(0, libc::SCHED_IDLE, &param) != 0 {
            tracing::debug!("could not move an analysis thread to SCHED_IDLE");
        }
    }
}

/// Lowers the calling thread to nice 10. On Linux the nice value belongs
/// to each thread (`setpriority(PRIO_PROCESS, 0, ..)` names the caller),
/// so the rest of the process keeps its own.
pub fn background() {
    #[cfg(target_os = "linux")]
    // SAFETY: setpriority takes plain integers and touches no memory of
    // ours.
    unsafe {
        if libc::setpriority(libc::PRIO_PROCESS, 0, 10) != 0 {
            tracing::debug!("could not lower an ingest thread's priority");
        }
    }
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    /// The nice value of the calling thread.
    fn nice() -> i32 {
        // SAFETY: getpriority takes plain integers.
        unsafe { libc::getpriority(libc::PRIO_PROCESS, 0) }
    }

    #[test]
    fn background_lowers_only_the_calling_thread() {
        let before = nice();
        let inside = std::thread::spawn(|| {
            super::background();
            nice()
        })
        .join()
        .unwrap();
        // 10, or the caller's own value if it was niced further already
        // (an unprivileged thread cannot raise its priority).
        assert!(inside >= 10, "the background thread runs at nice {inside}");
        assert_eq!(nice(), before, "the spawning thread keeps its nice value");
    }

    #[test]
    fn idle_moves_the_calling_thread_to_sched_idle() {
        let policy = std::thread::spawn(|| {
            super::idle();
            // SAFETY: sched_getscheduler takes a pid; 0 is the caller.
            unsafe { libc::sched_getscheduler(0) }
        })
        .join()
        .unwrap();
        assert_eq!(policy, libc::SCHED_IDLE);
        // SAFETY: as above.
        assert_ne!(unsafe { libc::sched_getscheduler(0) }, libc::SCHED_IDLE);
    }
}
