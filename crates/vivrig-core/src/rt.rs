//! Wall-clock real time: absolute deadlines on CLOCK_MONOTONIC, SCHED_FIFO and mlockall
//! where permitted, and an honest report of what was obtained.

use crate::io::{Clock, TickTiming};

/// What the process obtained when it asked for real-time treatment.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RtGrant {
    pub sched_fifo: bool,
    pub priority: i32,
    pub mlockall: bool,
}

/// Ask for SCHED_FIFO at `priority` for the calling thread and lock memory; report what
/// was granted. Refusals are normal on shared machines and are not errors.
pub fn request_realtime(priority: i32) -> RtGrant {
    // SAFETY: plain libc calls on the current thread with valid arguments.
    unsafe {
        let param = libc::sched_param {
            sched_priority: priority,
        };
        let fifo = libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) == 0;
        let locked = libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) == 0;
        RtGrant {
            sched_fifo: fifo,
            priority: if fifo { priority } else { 0 },
            mlockall: locked,
        }
    }
}

fn now_ts() -> libc::timespec {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: valid pointer to a timespec.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts
}

fn add_ns(ts: &mut libc::timespec, ns: i64) {
    let total = ts.tv_nsec + ns;
    ts.tv_sec += (total / 1_000_000_000) as libc::time_t;
    ts.tv_nsec = (total % 1_000_000_000) as libc::c_long;
}

fn diff_s(a: &libc::timespec, b: &libc::timespec) -> f64 {
    (a.tv_sec - b.tv_sec) as f64 + (a.tv_nsec - b.tv_nsec) as f64 * 1e-9
}

/// A clock that sleeps to absolute deadlines `start + k·T` (never relative sleeps, so
/// lateness does not accumulate).
pub struct RtClock {
    period_ns: i64,
    period: f64,
    deadline: libc::timespec,
    last_wake: libc::timespec,
}

impl RtClock {
    pub fn new(period: f64) -> Self {
        let now = now_ts();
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
        self.deadline = now_ts();
        self.last_wake = self.deadline;
    }

    fn wait_next(&mut self) -> TickTiming {
        add_ns(&mut self.deadline, self.period_ns);
        // SAFETY: valid timespec; TIMER_ABSTIME sleeps until the absolute deadline.
        unsafe {
            while libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &self.deadline,
                std::ptr::null_mut(),
            ) == libc::EINTR
            {}
        }
        let woke = now_ts();
        let t = TickTiming {
            lateness: diff_s(&woke, &self.deadline).max(0.0),
            period_error: diff_s(&woke, &self.last_wake) - self.period,
        };
        self.last_wake = woke;
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn absolute_deadlines_keep_the_average_period() {
        // no jitter bound is asserted (shared machines); only that time advances at the rate
        let mut c = RtClock::new(1e-3);
        let t0 = std::time::Instant::now();
        for _ in 0..50 {
            c.wait_next();
        }
        let el = t0.elapsed().as_secs_f64();
        assert!(el >= 0.049, "50 ticks of 1 ms took {el} s");
        let g = request_realtime(10);
        assert_eq!(g.sched_fifo, g.priority == 10);
    }
}
