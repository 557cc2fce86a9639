//! How a run went: its timing, trips, phases and counts, the verdict on it against stated
//! thresholds, and the one document the run record's `timing` attribute holds
//! (docs/run-format.md), typed (`OutcomeRecord`, whose JSON Schema gives Python its TypedDict).

use serde::Serialize;

use super::phase::{Phase, Transition};
use crate::rt::RtGrant;
use crate::supervisor::{Event, State, Trip};
use crate::timing::Histogram;

#[derive(Clone, Debug, Default)]
pub struct Stats {
    pub ticks: u64,
    pub compute: Histogram,
    pub lateness: Histogram,
    pub period_error: Histogram,
    pub overruns: u64,
    pub missed_deadlines: u64,
}

/// How time passed in a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum ClockKind {
    Simulated,
    Realtime,
}

impl ClockKind {
    pub fn name(self) -> &'static str {
        match self {
            ClockKind::Simulated => "simulated",
            ClockKind::Realtime => "realtime",
        }
    }
}

/// What a run's data is worth.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    /// Complete, and (in real time) within the timing thresholds.
    Valid,
    /// Complete, but a threshold was missed, a record dropped or the backend faulted.
    Invalid,
    /// The supervisor stopped it: its data ends at the stop.
    Aborted,
    /// It could not run to the end: the hardware refused or the simulation diverged.
    Failed,
}

/// The thresholds a real-time run is judged valid against (simulated time is valid by
/// construction).
#[derive(Clone, Copy, Debug, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct VerdictThresholds {
    /// Largest allowed p99 of the period's error [s].
    pub max_period_jitter_p99: f64,
    pub max_overruns: u64,
    pub max_missed_deadlines: u64,
}

/// Everything a finished run reports.
#[derive(Clone, Debug)]
pub struct Outcome {
    pub stats: Stats,
    pub trip: Option<(Trip, f64, f64)>,
    pub events: Vec<Event>,
    /// Where the supervisor ended: running (no trip), stopped, or e-stopped.
    pub supervisor: State,
    pub dropped: u64,
    pub sim_time: f64,
    pub phase: Phase,
    pub transitions: Vec<Transition>,
    /// Why the run faulted or failed, where it did.
    pub fault: Option<String>,
    /// The hardware's own report (`Hardware::report`), if it gives one.
    pub bus: Option<serde_json::Value>,
    pub clock: ClockKind,
    /// What real-time scheduling was granted, on a real-time run.
    pub grant: Option<RtGrant>,
    /// The backend the run ran on: twin, rig_free or ethercat.
    pub backend: &'static str,
    /// A rig-free run's integration step [s].
    pub step: Option<f64>,
    /// Wall-clock time the run took [s].
    pub wall: f64,
}

/// A histogram's summary in the outcome.
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct HistogramSummary {
    pub count: u64,
    pub p50: f64,
    pub p99: f64,
    pub p999: f64,
    pub max: f64,
    pub mean: f64,
}

impl From<&Histogram> for HistogramSummary {
    fn from(h: &Histogram) -> Self {
        HistogramSummary {
            count: h.count(),
            p50: h.quantile(0.5),
            p99: h.quantile(0.99),
            p999: h.quantile(0.999),
            max: h.max(),
            mean: h.mean(),
        }
    }
}

/// One supervisor event in the outcome.
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct EventRecord {
    pub t: f64,
    pub cause: &'static str,
    pub action: &'static str,
    /// The reading that caused it (null where it was not finite).
    pub value: Option<f64>,
    pub v_cmd: f64,
    /// "y" cross-flow, "x" in-line.
    pub axis: &'static str,
}

/// One change of phase in the outcome.
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct TransitionRecord {
    pub t: f64,
    pub from: &'static str,
    pub to: &'static str,
    pub why: &'static str,
}

/// The outcome as it crosses to Python and into the record's `timing` attribute.
#[derive(Clone, Debug, Serialize, schemars::JsonSchema)]
pub struct OutcomeRecord {
    pub ticks: u64,
    pub sim_time: f64,
    pub overruns: u64,
    pub missed_deadlines: u64,
    pub dropped_records: u64,
    pub compute_s: HistogramSummary,
    pub lateness_s: HistogramSummary,
    pub period_jitter_s: HistogramSummary,
    /// The first trip's cause, or null.
    pub trip: Option<&'static str>,
    pub trip_time: Option<f64>,
    /// The reading that tripped (null where it was not finite, or there was no trip).
    pub trip_value: Option<f64>,
    pub supervisor_events: Vec<EventRecord>,
    pub supervisor_state: &'static str,
    pub phase: &'static str,
    pub transitions: Vec<TransitionRecord>,
    pub fault: Option<String>,
    /// The EtherCAT bus's own report (frames, round trips, distributed clocks).
    pub bus: Option<serde_json::Value>,
    pub clock: ClockKind,
    pub backend: &'static str,
    pub sched_fifo: Option<bool>,
    pub priority: Option<i32>,
    pub mlockall: Option<bool>,
    pub step_s: Option<f64>,
    pub wall_s: f64,
    pub verdict: Verdict,
    /// Why the verdict is not valid ("" where it is).
    pub reason: String,
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// A number as Python's `format(v, ".{digits}g")` writes it, for reasons that read the same
/// whichever side wrote them.
pub fn fmt_g(v: f64, digits: usize) -> String {
    if v.is_nan() {
        return "nan".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf" } else { "-inf" }.into();
    }
    if v == 0.0 {
        return "0".into();
    }
    let p = digits.max(1);
    let sci = format!("{:.*e}", p - 1, v);
    let (mant, exp) = sci.split_once('e').expect("exponent");
    let exp: i32 = exp.parse().expect("integer exponent");
    let trim = |s: &str| -> String {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s.to_string()
        }
    };
    if exp < -4 || exp >= p as i32 {
        let sign = if exp < 0 { '-' } else { '+' };
        format!("{}e{sign}{:02}", trim(mant), exp.abs())
    } else {
        let decimals = (p as i32 - 1 - exp).max(0) as usize;
        trim(&format!("{v:.decimals$}"))
    }
}

impl Outcome {
    /// The verdict and its reason: aborted on a trip, failed where the run could not go on,
    /// invalid where a record was dropped, the backend faulted, or (in real time) a timing
    /// threshold was missed.
    pub fn verdict(&self, limits: &VerdictThresholds) -> (Verdict, String) {
        if let Some((why, t, value)) = self.trip {
            let events = &self.events;
            let mut reason = format!("{} at t = {t:.4} s (value {})", why.name(), fmt_g(value, 6));
            if let Some(first) = events.first() {
                reason.push_str(&format!("; {}", first.action.name()));
            }
            for e in events.iter().skip(1) {
                reason.push_str(&format!(
                    "; then {} ({}) at t = {:.4} s",
                    e.action.name(),
                    e.cause.name(),
                    e.t
                ));
            }
            return (Verdict::Aborted, reason);
        }
        if self.phase == Phase::Faulted {
            let why = self.fault.clone().unwrap_or_else(|| "faulted".into());
            return (Verdict::Failed, why);
        }
        let mut problems = Vec::new();
        if let Some(f) = &self.fault {
            problems.push(format!("backend fault: {f}"));
        }
        if self.dropped > 0 {
            problems.push(format!("{} log records dropped", self.dropped));
        }
        if self.clock == ClockKind::Realtime {
            let j = self.stats.period_error.quantile(0.99);
            if j > limits.max_period_jitter_p99 {
                problems.push(format!(
                    "period jitter p99 {} s > {} s",
                    fmt_g(j, 3),
                    fmt_g(limits.max_period_jitter_p99, 6)
                ));
            }
            if self.stats.overruns > limits.max_overruns {
                problems.push(format!(
                    "{} overruns > {}",
                    self.stats.overruns, limits.max_overruns
                ));
            }
            if self.stats.missed_deadlines > limits.max_missed_deadlines {
                problems.push(format!(
                    "{} missed deadlines > {}",
                    self.stats.missed_deadlines, limits.max_missed_deadlines
                ));
            }
        }
        if problems.is_empty() {
            (Verdict::Valid, String::new())
        } else {
            (Verdict::Invalid, problems.join("; "))
        }
    }

    /// The document Python and the record get, judged against `limits`.
    pub fn record(&self, limits: &VerdictThresholds) -> OutcomeRecord {
        let (verdict, reason) = self.verdict(limits);
        OutcomeRecord {
            ticks: self.stats.ticks,
            sim_time: self.sim_time,
            overruns: self.stats.overruns,
            missed_deadlines: self.stats.missed_deadlines,
            dropped_records: self.dropped,
            compute_s: (&self.stats.compute).into(),
            lateness_s: (&self.stats.lateness).into(),
            period_jitter_s: (&self.stats.period_error).into(),
            trip: self.trip.map(|t| t.0.name()),
            trip_time: self.trip.map(|t| t.1),
            trip_value: self.trip.and_then(|t| finite(t.2)),
            supervisor_events: self
                .events
                .iter()
                .map(|e| EventRecord {
                    t: e.t,
                    cause: e.cause.name(),
                    action: e.action.name(),
                    value: finite(e.value),
                    v_cmd: e.v_cmd,
                    axis: if e.axis == 0 { "y" } else { "x" },
                })
                .collect(),
            supervisor_state: self.supervisor.name(),
            phase: self.phase.name(),
            transitions: self
                .transitions
                .iter()
                .map(|x| TransitionRecord {
                    t: x.t,
                    from: x.from.name(),
                    to: x.to.name(),
                    why: x.why,
                })
                .collect(),
            fault: self.fault.clone(),
            bus: self.bus.clone(),
            clock: self.clock,
            backend: self.backend,
            sched_fifo: self.grant.map(|g| g.sched_fifo),
            priority: self.grant.map(|g| g.priority),
            mlockall: self.grant.map(|g| g.mlockall),
            step_s: self.step,
            wall_s: self.wall,
            verdict,
            reason,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_as_python_writes_them() {
        for (v, d, want) in [
            (0.3000000001, 6, "0.3"),
            (1.2e-5, 6, "1.2e-05"),
            (2e-4, 6, "0.0002"),
            (123456.0, 6, "123456"),
            (1234567.0, 6, "1.23457e+06"),
            (0.000123456, 3, "0.000123"),
            (-0.26, 6, "-0.26"),
            (f64::NAN, 6, "nan"),
            (0.0, 6, "0"),
        ] {
            assert_eq!(fmt_g(v, d), want, "{v} to {d} digits");
        }
    }
}
