//! The fixed-rate control loop, the same for simulated and wall-clock time and for any
//! backend. Each tick: read the sensors, form the controller input (load cells plus any
//! software force), run the discrete controller, let the supervisor check and possibly
//! override the command, write it, log, and let the period pass.

use std::f64::consts::PI;
use std::time::Instant;

use crate::faults::FaultList;
use crate::io::{Backend, Clock, TickTiming};
use crate::lti::SosCascade;
use crate::ring::{LogRecord, Ring};
use crate::supervisor::{Event, Limits, State, Supervisor, Trip};
use crate::timing::Histogram;

/// Raised-cosine envelope: 0 → 1 over `ramp` seconds from `t0`, 1 → 0 over the last `ramp`
/// seconds before `t1`.
pub fn envelope(t: f64, t0: f64, t1: f64, ramp: f64) -> f64 {
    if ramp <= 0.0 {
        return if t >= t0 && t <= t1 { 1.0 } else { 0.0 };
    }
    if t <= t0 || t >= t1 {
        0.0
    } else if t < t0 + ramp {
        0.5 * (1.0 - (PI * (t - t0) / ramp).cos())
    } else if t > t1 - ramp {
        0.5 * (1.0 - (PI * (t1 - t) / ramp).cos())
    } else {
        1.0
    }
}

/// ∫ envelope from t0 to t: the position of a drift whose velocity follows the envelope.
pub fn envelope_integral(t: f64, t0: f64, t1: f64, ramp: f64) -> f64 {
    let g = |s: f64| 0.5 * (s - ramp / PI * (PI * s / ramp).sin());
    let total = (t1 - t0) - ramp.max(0.0);
    if t <= t0 {
        0.0
    } else if t >= t1 {
        total
    } else if ramp <= 0.0 {
        t - t0
    } else if t < t0 + ramp {
        g(t - t0)
    } else if t > t1 - ramp {
        total - g(t1 - t)
    } else {
        0.5 * ramp + (t - t0 - ramp)
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mode {
    /// Free vibration: the measured force drives the controller.
    Free,
    /// Prescribed y = A sin(ωt) with raised-cosine ramps over `ramp` seconds, commanded to
    /// the motion board as velocity; the controller is bypassed. An optional `drift` [m/s],
    /// ramped the same way, keeps the velocity of one sign so that backlash never reverses.
    Forced {
        amplitude: f64,
        omega: f64,
        ramp: f64,
        t_end: f64,
        drift: f64,
    },
    /// Software force F0 sin(ωt) through the digital filter model, added to the measured force.
    FreqResp {
        amplitude: f64,
        omega: f64,
        ramp: f64,
    },
    /// Hold at a displacement with a constant force `hold` (the controller preloaded to rest
    /// there), release from `t_release` into free vibration, the force falling to zero as a
    /// half cosine over `release` seconds (a step would ask a biproper controller for an
    /// instant jump in velocity).
    Pluck {
        hold: f64,
        t_release: f64,
        release: f64,
    },
}

/// Carriage speed: accelerate at `accel` to `speed`, hold, decelerate to stop at `t_stop`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedProfile {
    pub speed: f64,
    pub accel: f64,
    pub t_stop: f64,
}

impl SpeedProfile {
    pub fn still() -> Self {
        SpeedProfile {
            speed: 0.0,
            accel: 1.0,
            t_stop: f64::INFINITY,
        }
    }

    pub fn at(&self, t: f64) -> f64 {
        if self.speed == 0.0 {
            return 0.0;
        }
        let up = self.accel * t;
        let down = self.accel * (self.t_stop - t);
        up.min(down).clamp(0.0, self.speed)
    }
}

#[derive(Clone, Copy, Debug)]
pub struct RunSpec {
    pub period: f64,
    pub duration: f64,
    pub log_period: f64,
    pub mode: Mode,
    pub profile: SpeedProfile,
    pub limits: Limits,
    /// Time the loop keeps logging after a trip has stopped the motion [s].
    pub after_stop: f64,
    /// Measure compute time on every n-th tick (1 in real time).
    pub time_every: u64,
    /// Runaways added to the command before the supervisor sees it (supervisor tests);
    /// sensor and clock faults wrap the backend and clock instead (`faults.rs`).
    pub command_faults: FaultList,
}

#[derive(Clone, Debug, Default)]
pub struct Stats {
    pub ticks: u64,
    pub compute: Histogram,
    pub lateness: Histogram,
    pub period_error: Histogram,
    pub overruns: u64,
    pub missed_deadlines: u64,
}

#[derive(Clone, Debug)]
pub struct Outcome {
    pub stats: Stats,
    pub trip: Option<(Trip, f64, f64)>,
    pub events: Vec<Event>,
    /// Where the supervisor ended: running (no trip), stopped, or e-stopped.
    pub supervisor: State,
    pub dropped: u64,
    pub sim_time: f64,
}

#[derive(Clone, Copy)]
struct TickSpec {
    period: f64,
    mode: Mode,
    time_every: u64,
}

pub struct Runner<B: Backend, C: Clock> {
    pub backend: B,
    pub clock: C,
    controller: SosCascade,
    soft_filter: SosCascade,
    sup: Supervisor,
    spec: RunSpec,
    k: u64,
    y_cmd: f64,
    // this tick's record and the last one (for interpolation onto the log grid), in turn, so
    // that neither is copied
    recs: [LogRecord; 2],
    cur: usize,
    next_log: u64,
    stop_at: Option<f64>,
    done: bool,
    pub stats: Stats,
}

impl<B: Backend, C: Clock> Runner<B, C> {
    pub fn new(
        backend: B,
        clock: C,
        controller: SosCascade,
        soft_filter: SosCascade,
        spec: RunSpec,
        y_cmd0: f64,
    ) -> Self {
        Runner {
            backend,
            clock,
            controller,
            soft_filter,
            sup: Supervisor::new(spec.limits, spec.period, y_cmd0),
            spec,
            k: 0,
            y_cmd: y_cmd0,
            recs: [LogRecord::default(); 2],
            cur: 0,
            next_log: 0,
            stop_at: None,
            done: false,
            stats: Stats::default(),
        }
    }

    fn trajectory(&self, t: f64) -> f64 {
        match self.spec.mode {
            Mode::Forced {
                amplitude,
                omega,
                ramp,
                t_end,
                drift,
            } => {
                amplitude * envelope(t, 0.0, t_end, ramp) * (omega * t).sin()
                    + drift * envelope_integral(t, 0.0, t_end, ramp)
            }
            _ => 0.0,
        }
    }

    /// One control period. Returns false once the run is over.
    pub fn tick(&mut self, ring: &Ring) -> bool {
        if self.done {
            return false;
        }
        // the fields this tick reads, not the whole spec (limits and all) copied every tick
        let sp = TickSpec {
            period: self.spec.period,
            mode: self.spec.mode,
            time_every: self.spec.time_every,
        };
        let timing = if self.k == 0 {
            TickTiming::default()
        } else {
            self.clock.wait_next()
        };
        let t = self.k as f64 * sp.period;
        let measure = self.k.is_multiple_of(sp.time_every);
        let start = if measure { Some(Instant::now()) } else { None };

        let s = self.backend.read();
        let (f_ext, hold) = match sp.mode {
            Mode::FreqResp {
                amplitude,
                omega,
                ramp,
            } => (
                amplitude * envelope(t, 0.0, f64::INFINITY, ramp) * (omega * t).sin(),
                0.0,
            ),
            Mode::Pluck {
                hold,
                t_release,
                release,
            } if t < t_release + release => {
                let fall = if t <= t_release {
                    1.0
                } else {
                    0.5 * (1.0 + (PI * (t - t_release) / release).cos())
                };
                (0.0, hold * fall)
            }
            _ => (0.0, 0.0),
        };
        let f_filt = if matches!(sp.mode, Mode::FreqResp { .. }) {
            self.soft_filter.step(f_ext)
        } else {
            0.0
        };
        let u_in = s.lift_a + s.lift_b + f_filt + hold;
        let mut v = match sp.mode {
            Mode::Forced { .. } => {
                (self.trajectory(t + sp.period) - self.trajectory(t)) / sp.period
            }
            _ => self.controller.step(u_in),
        };
        if !self.spec.command_faults.is_empty() {
            v = self.spec.command_faults.command(t, v);
        }
        // the speed the carriage was given over the last period, which is what it reads now
        let u_plan = self.spec.profile.at(t - sp.period);
        let v_out = self.sup.check(t, &s, &timing, v, u_plan);
        self.backend.write(v_out);
        self.y_cmd += v_out * sp.period;

        let truth = self.backend.truth().unwrap_or_default();
        self.recs[self.cur] = LogRecord {
            t,
            y: s.y,
            y_cmd: self.y_cmd,
            v_cmd: v_out,
            lift_a: s.lift_a,
            lift_b: s.lift_b,
            drag: s.drag,
            f_ext,
            f_ext_filtered: f_filt,
            u: s.u,
            y_true: truth.y,
            y_c_true: truth.y_c,
            fluid_lift_true: truth.fluid_lift,
            fluid_drag_true: truth.fluid_drag,
        };
        self.log(ring, t);

        if let Some(st) = start {
            let c = st.elapsed().as_secs_f64();
            self.stats.compute.record(c);
            if c > sp.period {
                self.stats.overruns += 1;
            }
        }
        if self.k > 0 {
            self.stats.lateness.record(timing.lateness);
            self.stats.period_error.record(timing.period_error);
            if timing.lateness > sp.period {
                self.stats.overruns += 1;
            }
        }
        self.stats.ticks += 1;
        self.stats.missed_deadlines = self.sup.missed_total;

        self.backend.advance(self.spec.profile.at(t));
        self.k += 1;
        let t_next = self.k as f64 * sp.period;
        if self.sup.stopped() && self.stop_at.is_none() {
            self.stop_at = Some(t_next);
        }
        // a run never ends in the middle of a stop: the supervisor finishes it first
        let stopping = self.sup.tripped().is_some() && !self.sup.stopped();
        let after = self
            .stop_at
            .is_some_and(|ts| t_next >= ts + self.spec.after_stop);
        if (t_next > self.spec.duration + 1e-12 && !stopping && self.stop_at.is_none()) || after {
            self.done = true;
        }
        !self.done
    }

    fn log(&mut self, ring: &Ring, t: f64) {
        let lp = self.spec.log_period;
        let rec = &self.recs[self.cur];
        let prev = (self.k > 0).then(|| &self.recs[1 - self.cur]);
        loop {
            let tl = self.next_log as f64 * lp;
            if tl > t + 1e-12 {
                break;
            }
            let mut out = match prev {
                Some(p) if tl < t - 1e-12 => LogRecord::lerp(p, rec, (tl - p.t) / (t - p.t)),
                _ => *rec,
            };
            out.t = tl;
            ring.push(out);
            self.next_log += 1;
        }
        self.cur = 1 - self.cur;
    }

    /// Run in simulated time until done or until `ring` holds `chunk` records.
    pub fn run_chunk(&mut self, ring: &Ring, chunk: usize) -> bool {
        while ring.len() < chunk && self.tick(ring) {}
        !self.done
    }

    pub fn outcome(&self, ring: &Ring) -> Outcome {
        Outcome {
            stats: self.stats.clone(),
            trip: self.sup.tripped(),
            events: self.sup.events().copied().collect(),
            supervisor: self.sup.state(),
            dropped: ring.dropped(),
            sim_time: self.k as f64 * self.spec.period,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn envelope_ramps_smoothly_and_speed_profile_is_trapezoidal() {
        assert_eq!(envelope(0.0, 0.0, 10.0, 2.0), 0.0);
        assert!((envelope(1.0, 0.0, 10.0, 2.0) - 0.5).abs() < 1e-12);
        assert_eq!(envelope(5.0, 0.0, 10.0, 2.0), 1.0);
        assert!((envelope(9.0, 0.0, 10.0, 2.0) - 0.5).abs() < 1e-12);
        let p = SpeedProfile {
            speed: 0.25,
            accel: 0.5,
            t_stop: 10.0,
        };
        assert_eq!(p.at(0.25), 0.125);
        assert_eq!(p.at(5.0), 0.25);
        assert!((p.at(9.75) - 0.125).abs() < 1e-12);
        assert_eq!(p.at(11.0), 0.0);
    }

    #[test]
    fn envelope_integral_is_the_integral_of_the_envelope() {
        let (t1, ramp) = (10.0, 2.0);
        let h = 1e-4;
        let mut sum = 0.0;
        for k in 0..(t1 / h) as usize {
            let t = (k as f64 + 0.5) * h;
            sum += envelope(t, 0.0, t1, ramp) * h;
            if k % 5000 == 0 {
                assert!((envelope_integral(t + 0.5 * h, 0.0, t1, ramp) - sum).abs() < 1e-6);
            }
        }
        assert!((envelope_integral(t1, 0.0, t1, ramp) - (t1 - ramp)).abs() < 1e-12);
        assert!((sum - (t1 - ramp)).abs() < 1e-6);
    }
}
