//! Real-time priority for the MainDevice's receive thread where the process may have it, so
//! a returning frame wakes the loop without waiting behind ordinary threads.
//!
//! The kernel's network softirq threads (ksoftirqd) must run above both, or a frame waits
//! behind them; `vivrig bus tune` raises them (docs/bus.md, Timing). The emulator stays at
//! ordinary priority: it stands in for hardware, and does not need more once ksoftirqd is
//! raised.

/// SCHED_FIFO at `priority` for the calling thread; true if granted. Without CAP_SYS_NICE
/// the thread keeps its ordinary scheduling.
pub fn raise_priority(priority: i32) -> bool {
    // SAFETY: sets this thread's own scheduling policy; a refusal changes nothing.
    unsafe {
        let p = libc::sched_param {
            sched_priority: priority,
        };
        libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &p) == 0
    }
}
