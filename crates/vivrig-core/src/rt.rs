//! Wall-clock real time: absolute deadlines, SCHED_FIFO and mlockall where permitted, and an
//! honest report of what was obtained.
//!
//! On Linux with the `realtime` feature (the default) the clock sleeps on CLOCK_MONOTONIC with
//! `clock_nanosleep(TIMER_ABSTIME)` and the thread asks for SCHED_FIFO. Elsewhere (macOS,
//! Windows, or the feature off) the same clock sleeps to absolute `Instant` deadlines through
//! the standard library and asks for nothing: a run in real time still works and reports
//! `sched_fifo: false`, and everything in simulated time is unchanged.

use crate::clock::{Clock, TickTiming};

/// What the process obtained when it asked for real-time treatment.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct RtGrant {
    pub sched_fifo: bool,
    pub priority: i32,
    pub mlockall: bool,
}

/// A clock that sleeps to absolute deadlines `start + k·T` (never relative sleeps, so
/// lateness does not accumulate).
pub struct RtClock {
    period_ns: i64,
    period: f64,
    deadline: os::Instant,
    last_wake: os::Instant,
}

impl RtClock {
    pub fn new(period: f64) -> Self {
        let now = os::now();
        RtClock {
            period_ns: (period * 1e9).round() as i64,
            period,
            deadline: now,
            last_wake: now,
        }
    }
}

impl Clock for RtClock {
    fn start(&mut self) {
        self.deadline = os::now();
        self.last_wake = self.deadline;
    }

    fn wait_next(&mut self) -> TickTiming {
        self.deadline = os::add_ns(self.deadline, self.period_ns);
        os::sleep_until(&self.deadline);
        let woke = os::now();
        let t = TickTiming {
            lateness: os::diff_s(&woke, &self.deadline).max(0.0),
            period_error: os::diff_s(&woke, &self.last_wake) - self.period,
        };
        self.last_wake = woke;
        t
    }
}

pub use os::request_realtime;

#[cfg(all(feature = "realtime", target_os = "linux"))]
mod os {
    use super::RtGrant;

    pub type Instant = libc::timespec;

    /// Ask for SCHED_FIFO at `priority` for the calling thread and lock memory; report what
    /// was granted. Refusals are normal on shared machines and are not errors.
    pub fn request_realtime(priority: i32) -> RtGrant {
        // SAFETY: plain libc calls on the current thread with valid arguments.
        unsafe {
            let param = libc::sched_param {
                sched_priority: priority,
            };
            let fifo =
                libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) == 0;
            let locked = libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) == 0;
            RtGrant {
                sched_fifo: fifo,
                priority: if fifo { priority } else { 0 },
                mlockall: locked,
            }
        }
    }

    pub fn now() -> Instant {
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: valid pointer to a timespec.
        unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
        ts
    }

    pub fn add_ns(mut ts: Instant, ns: i64) -> Instant {
        let total = ts.tv_nsec + ns;
        ts.tv_sec += (total / 1_000_000_000) as libc::time_t;
        ts.tv_nsec = (total % 1_000_000_000) as libc::c_long;
        ts
    }

    pub fn diff_s(a: &Instant, b: &Instant) -> f64 {
        (a.tv_sec - b.tv_sec) as f64 + (a.tv_nsec - b.tv_nsec) as f64 * 1e-9
    }

    pub fn sleep_until(deadline: &Instant) {
        // SAFETY: valid timespec; TIMER_ABSTIME sleeps until the absolute deadline.
        unsafe {
            while libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                deadline,
                std::ptr::null_mut(),
            ) == libc::EINTR
            {}
        }
    }
}

#[cfg(not(all(feature = "realtime", target_os = "linux")))]
mod os {
    use super::RtGrant;

    pub type Instant = std::time::Instant;

    /// Nothing to ask for without the Linux real-time calls: the grant says so.
    pub fn request_realtime(_priority: i32) -> RtGrant {
        RtGrant::default()
    }

    pub fn now() -> Instant {
        Instant::now()
    }

    pub fn add_ns(t: Instant, ns: i64) -> Instant {
        t + std::time::Duration::from_nanos(ns.max(0) as u64)
    }

    pub fn diff_s(a: &Instant, b: &Instant) -> f64 {
        if a >= b {
            a.duration_since(*b).as_secs_f64()
        } else {
            -b.duration_since(*a).as_secs_f64()
        }
    }

    pub fn sleep_until(deadline: &Instant) {
        let now = Instant::now();
        if *deadline > now {
            std::thread::sleep(*deadline - now);
        }
    }
}

/// What a latency test measured: every wake-up's lateness against its absolute deadline.
pub struct Latency {
    pub lateness: crate::timing::Histogram,
    pub grant: RtGrant,
}

/// Wake at `period` for `duration` on a thread of its own at SCHED_FIFO `priority`, as the
/// loop would, and record how late each wake-up came (cyclictest's measurement).
pub fn latency_test(period: f64, duration: f64, priority: i32) -> std::io::Result<Latency> {
    std::thread::Builder::new()
        .name("vivrig-latency".into())
        .spawn(move || {
            let grant = request_realtime(priority);
            let mut clock = RtClock::new(period);
            let mut lateness = crate::timing::Histogram::default();
            let n = (duration / period).round().max(1.0) as u64;
            clock.start();
            for _ in 0..n {
                lateness.record(clock.wait_next().lateness);
            }
            Latency { lateness, grant }
        })?
        .join()
        .map_err(|_| std::io::Error::other("the latency thread panicked"))
}

/// A latency test's result as Python reads it: quantiles, maximum and the histogram's bins
/// [s], and what real-time scheduling was granted.
#[derive(serde::Serialize, schemars::JsonSchema)]
pub struct LatencyReport {
    pub period_s: f64,
    pub count: u64,
    pub p50_s: f64,
    pub p99_s: f64,
    pub p999_s: f64,
    pub max_s: f64,
    pub mean_s: f64,
    /// (lower edge, upper edge, count) of each bin that counted anything.
    pub bins: Vec<(f64, f64, u64)>,
    pub sched_fifo: bool,
    pub priority: i32,
    pub mlockall: bool,
}

/// `latency_test`, checked and summarised.
pub fn latency_report(period: f64, duration: f64, priority: i32) -> crate::Result<LatencyReport> {
    if !(period > 0.0 && duration >= period) {
        return Err(crate::Error::invalid(format!(
            "latency test: period {period} s, duration {duration} s: allowed 0 < period <= duration"
        )));
    }
    let l = latency_test(period, duration, priority)
        .map_err(|e| crate::Error::io("the latency test", e))?;
    let h = &l.lateness;
    Ok(LatencyReport {
        period_s: period,
        count: h.count(),
        p50_s: h.quantile(0.5),
        p99_s: h.quantile(0.99),
        p999_s: h.quantile(0.999),
        max_s: h.max(),
        mean_s: h.mean(),
        bins: h.bins().collect(),
        sched_fifo: l.grant.sched_fifo,
        priority: l.grant.priority,
        mlockall: l.grant.mlockall,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_latency_test_records_every_wake_up() {
        let l = latency_test(1e-3, 0.05, 10).unwrap();
        assert_eq!(l.lateness.count(), 50);
        assert!(l.lateness.max() >= l.lateness.quantile(0.5));
    }

    #[test]
    fn deadlines_advance_by_whole_periods_and_no_wake_up_comes_early() {
        // counted, not timed (shared machines): deadline k is start + k·T whatever the load,
        // and each wake-up comes at or after its deadline
        let mut c = RtClock::new(1e-3);
        c.start();
        let start = c.deadline;
        for k in 1..=50 {
            let t = c.wait_next();
            let since = os::diff_s(&c.deadline, &start);
            assert!(
                (since - k as f64 * 1e-3).abs() < 1e-9,
                "deadline {k} at {since} s"
            );
            assert!(os::diff_s(&os::now(), &c.deadline) >= 0.0 && t.lateness >= 0.0);
        }
        let g = request_realtime(10);
        assert_eq!(g.sched_fifo, g.priority == 10);
        if !cfg!(all(feature = "realtime", target_os = "linux")) {
            assert_eq!(g, RtGrant::default(), "a portable build asks for nothing");
        }
    }
}
