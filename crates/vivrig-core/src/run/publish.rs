//! What other threads see of a running loop and ask of it, without a lock: its phase, a stop
//! request, and its timing published every `LIVE_EVERY` ticks.

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicU8, Ordering};

use super::outcome::Stats;
use super::phase::Phase;
use crate::hardware::BusCounters;

/// What another thread may see of a run and ask of it: its phase, and a stop.
#[derive(Debug, Default)]
pub struct Shared {
    pub(crate) phase: AtomicU8,
    pub(crate) stop: AtomicBool,
    pub(crate) estop: AtomicBool,
    // the loop's timing so far, published every `LIVE_EVERY` ticks as f64 bits (no lock)
    live: [AtomicU64; LIVE_FIELDS],
}

/// Ticks between two publications of the loop's timing to `Shared`.
pub const LIVE_EVERY: u64 = 256;
const LIVE_FIELDS: usize = 13;

/// The loop's timing while it runs, as the last publication left it.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, schemars::JsonSchema)]
pub struct LiveTiming {
    pub ticks: u64,
    pub overruns: u64,
    pub missed_deadlines: u64,
    /// Compute per tick, p50 and p99 [s] (upper bin edges, as the outcome's).
    #[serde(rename = "compute_p50_s")]
    pub compute_p50: f64,
    #[serde(rename = "compute_p99_s")]
    pub compute_p99: f64,
    /// Wake-up lateness, p99 and max [s].
    #[serde(rename = "lateness_p99_s")]
    pub lateness_p99: f64,
    #[serde(rename = "lateness_max_s")]
    pub lateness_max: f64,
    /// On a fieldbus, its counters at the same publication.
    #[serde(flatten)]
    pub bus: Option<BusCounters>,
}

impl Shared {
    pub fn phase(&self) -> Phase {
        Phase::from_code(self.phase.load(Ordering::Acquire))
    }

    /// The loop's timing as last published (every `LIVE_EVERY` ticks, and at the end).
    pub fn live_timing(&self) -> LiveTiming {
        let f = |i: usize| f64::from_bits(self.live[i].load(Ordering::Relaxed));
        LiveTiming {
            ticks: self.live[0].load(Ordering::Relaxed),
            overruns: self.live[1].load(Ordering::Relaxed),
            missed_deadlines: self.live[2].load(Ordering::Relaxed),
            compute_p50: f(3),
            compute_p99: f(4),
            lateness_p99: f(5),
            lateness_max: f(6),
            bus: (self.live[7].load(Ordering::Relaxed) == 1).then(|| BusCounters {
                frames: self.live[8].load(Ordering::Relaxed),
                lost: self.live[9].load(Ordering::Relaxed),
                wkc_errors: self.live[10].load(Ordering::Relaxed),
                emergencies: self.live[11].load(Ordering::Relaxed),
                last_emergency: u16::try_from(self.live[12].load(Ordering::Relaxed)).ok(),
            }),
        }
    }

    pub(crate) fn publish(&self, s: &Stats, bus: Option<BusCounters>) {
        let b = bus.unwrap_or_default();
        let bits = [
            s.ticks,
            s.overruns,
            s.missed_deadlines,
            s.compute.quantile(0.5).to_bits(),
            s.compute.quantile(0.99).to_bits(),
            s.lateness.quantile(0.99).to_bits(),
            s.lateness.max().to_bits(),
            u64::from(bus.is_some()),
            b.frames,
            b.lost,
            b.wkc_errors,
            b.emergencies,
            // no emergency yet: a value no 16-bit code has
            b.last_emergency.map_or(u64::MAX, u64::from),
        ];
        for (slot, v) in self.live.iter().zip(bits) {
            slot.store(v, Ordering::Relaxed);
        }
    }

    /// Ask for a controlled stop; the supervisor plans it on the next tick.
    pub fn request_stop(&self) {
        self.stop.store(true, Ordering::Release);
    }

    /// Ask for an e-stop (command zero at once, the drive's quick stop) on the next tick: an
    /// operator's second interrupt, when the controlled stop is not wanted.
    pub fn request_estop(&self) {
        self.stop.store(true, Ordering::Release);
        self.estop.store(true, Ordering::Release);
    }
}

impl Shared {
    pub(crate) fn set_phase(&self, p: Phase) {
        self.phase.store(p as u8, Ordering::Release);
    }

    /// Whether a stop has been asked for.
    #[inline]
    pub fn stop_requested(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }
}
