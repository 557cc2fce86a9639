//! The loop's clock: simulated time, where every tick is on time and waiting takes none, or
//! the wall clock with absolute deadlines (`rt::RtClock`). Late ticks for testing the
//! watchdog come from `faults::FaultyClock` around either.

/// Timing of one tick as the clock saw it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TickTiming {
    /// How late the tick started against its absolute deadline [s] (0 for simulated time).
    pub lateness: f64,
    /// Start-to-start interval minus the nominal period [s].
    pub period_error: f64,
}

pub trait Clock {
    /// Take now as the start of the first period (called when the run is enabled).
    fn start(&mut self) {}
    /// Wait until the next tick's absolute deadline and report how well it was met.
    fn wait_next(&mut self) -> TickTiming;
}

/// Simulated time: every tick is exactly on time and waiting takes no time.
#[derive(Clone, Copy, Debug, Default)]
pub struct SimClock;

impl Clock for SimClock {
    fn wait_next(&mut self) -> TickTiming {
        TickTiming::default()
    }
}
