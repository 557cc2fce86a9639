//! The supervision of a run's axes: one supervisor per moving axis (`supervisor.rs`), each
//! with its own travel, and a trip on either stops both.
//!
//! Each axis plans its own stop inside its own hard travel from whatever command it had when
//! it was asked to stop, so the stop rule's guarantee holds per axis. A trip on one axis asks
//! the other for a controlled stop (`Trip::OtherAxis`) before the other's check on the same
//! tick where the order allows (in-line after cross-flow), else on the next; an e-stop on one
//! is an e-stop on both, because the drive's quick stop halts every axis. What belongs to the
//! run as a whole (load cells, carriage, deadlines, fresh input) is checked once, by the
//! cross-flow axis.

use crate::channels::Sensors;
use crate::clock::TickTiming;
use crate::supervisor::{Event, Limits, State, Supervisor, Trip};
use crate::{Axes, AXES};

#[derive(Clone, Debug)]
pub struct Supervision {
    axes: [Supervisor; AXES],
    moving: usize,
}

impl Supervision {
    /// `inline` limits make a two-axis run; `start` is where each axis's integrated command
    /// starts.
    pub fn new(cross: Limits, inline: Option<Limits>, period: f64, start: Axes) -> Self {
        let x = inline.unwrap_or(cross);
        Supervision {
            axes: [
                Supervisor::for_axis(cross, period, start[0], 0),
                Supervisor::for_axis(x, period, start[1], 1),
            ],
            moving: if inline.is_some() { 2 } else { 1 },
        }
    }

    pub fn axes(&self) -> usize {
        self.moving
    }

    /// Hand a trip on one axis to the others: an e-stop as an e-stop, anything else as a
    /// controlled stop of their own.
    fn spread(&mut self, t: f64) {
        if self.moving < 2 {
            return;
        }
        for i in 0..self.moving {
            let other = &self.axes[1 - i];
            if other.tripped().is_none() {
                continue;
            }
            let estopped = other.state() == State::EStopped;
            let me = &mut self.axes[i];
            if estopped && me.state() != State::EStopped {
                me.halt(t, Trip::OtherAxis, (1 - i) as f64);
            } else if me.tripped().is_none() {
                me.request(t, Trip::OtherAxis, (1 - i) as f64);
            }
        }
    }

    /// A stop from outside the checks, on every axis.
    pub fn request(&mut self, t: f64, cause: Trip, value: f64) {
        for s in &mut self.axes[..self.moving] {
            s.request(t, cause, value);
        }
    }

    /// Start each moving axis's integrated command at its measured position (`Supervisor::start_at`).
    pub fn start_at(&mut self, s: &Sensors) {
        for (i, sup) in self.axes[..self.moving].iter_mut().enumerate() {
            let y = s.position(i);
            if y.is_finite() {
                sup.start_at(y);
            }
        }
    }

    /// Command zero at once on every axis: an operator's second interrupt.
    pub fn halt(&mut self, t: f64, cause: Trip, value: f64) {
        for s in &mut self.axes[..self.moving] {
            s.halt(t, cause, value);
        }
    }

    /// Check this tick; returns the commands that may go out (0 on an axis that does not move).
    #[inline]
    pub fn check(
        &mut self,
        t: f64,
        s: &Sensors,
        timing: &TickTiming,
        v: &Axes,
        u_plan: f64,
    ) -> Axes {
        let mut out = [0.0; AXES];
        if self.moving == 1 {
            // one axis, the common case: nothing to spread
            out[0] = self.axes[0].check(t, s, timing, v[0], u_plan);
            return out;
        }
        for i in 0..self.moving {
            self.spread(t);
            out[i] = self.axes[i].check(t, s, timing, v[i], u_plan);
        }
        self.spread(t);
        out
    }

    /// The first trip of the run, on whichever axis it came first: (reason, time, value).
    pub fn tripped(&self) -> Option<(Trip, f64, f64)> {
        if self.moving == 1 {
            return self.axes[0].tripped();
        }
        self.axes[..self.moving]
            .iter()
            .filter_map(Supervisor::tripped)
            .filter(|t| t.0 != Trip::OtherAxis)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .or_else(|| self.axes[0].tripped())
    }

    /// Every event on every axis, cross-flow first (`Event::axis` tells them apart).
    pub fn events(&self) -> impl Iterator<Item = &Event> {
        self.axes[..self.moving].iter().flat_map(Supervisor::events)
    }

    /// The worst of the axes' states: an e-stop anywhere, else braking, else stopping; stopped
    /// once every axis is.
    pub fn state(&self) -> State {
        if self.moving == 1 {
            return self.axes[0].state();
        }
        let states = self.axes[..self.moving].iter().map(Supervisor::state);
        let rank = |s: State| match s {
            State::Running => 0,
            State::Stopped => 1,
            State::Stopping => 2,
            State::EmergencyBraking => 3,
            State::EStopped => 4,
        };
        let worst = states
            .clone()
            .max_by_key(|s| rank(*s))
            .unwrap_or(State::Running);
        if worst == State::Stopped && states.clone().any(|s| s == State::Running) {
            State::Stopping
        } else {
            worst
        }
    }

    /// True once a trip has brought every axis's command to zero.
    pub fn stopped(&self) -> bool {
        self.axes[..self.moving].iter().all(Supervisor::stopped)
    }

    pub fn missed_total(&self) -> u64 {
        self.axes[0].missed_total
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;
    use crate::supervisor::{stop_distance, Action};

    fn lim(soft: f64, hard: f64) -> Limits {
        Limits {
            soft_travel: soft,
            hard_travel: hard,
            ..crate::supervisor::tests::lim()
        }
    }

    /// Both axes: each makes its command `lag_ticks` later, exactly.
    struct Drive {
        line: Vec<Axes>,
        pos: usize,
        at: Axes,
    }

    impl Drive {
        fn step(&mut self, v: Axes, period: f64) {
            self.line[self.pos] = v;
            self.pos = (self.pos + 1) % self.line.len();
            for (p, v) in self.at.iter_mut().zip(self.line[self.pos]) {
                *p += v * period;
            }
        }
    }

    #[test]
    fn a_runaway_on_either_axis_stops_both_inside_their_own_hard_travel() {
        // random limits per axis, a runaway on one axis and motion on the other: the runaway
        // trips at its soft limit, the other axis stops too, and neither leaves its hard travel
        let period = 1e-3;
        let mut rng = Rng::new(11);
        for case in 0..400 {
            let mut l = [lim(0.0, 0.0), lim(0.0, 0.0)];
            let lag_ticks = 1 + (rng.uniform() * 6.0) as usize;
            for li in &mut l {
                li.max_velocity = 0.1 + 1.9 * rng.uniform();
                li.max_accel = 5.0 + 95.0 * rng.uniform();
                li.emergency_decel = li.max_accel * (1.0 + rng.uniform());
                li.stop_time = li.max_velocity / li.max_accel * (1.0 + 5.0 * rng.uniform());
                li.lag = (lag_ticks + 1) as f64 * period;
                li.soft_travel = 0.05 + 0.25 * rng.uniform();
                let margin = stop_distance(li.max_velocity, li.max_accel, li.lag, period);
                li.hard_travel = li.soft_travel + margin * (1.0 + 0.2 * rng.uniform());
            }
            let runaway = case % 2;
            let mut sup = Supervision::new(l[0], Some(l[1]), period, [0.0; 2]);
            let mut drive = Drive {
                line: vec![[0.0; 2]; lag_ticks + 1],
                pos: 0,
                at: [0.0; 2],
            };
            let speed = [
                l[0].max_velocity * (0.2 + 0.8 * rng.uniform()),
                l[1].max_velocity * (0.2 + 0.8 * rng.uniform()),
            ];
            let omega = 2.0 + 8.0 * rng.uniform();
            let mut peak = [0.0f64; 2];
            for k in 0..20_000u64 {
                let t = k as f64 * period;
                let mut v = [0.0; 2];
                v[runaway] = speed[runaway].min(l[runaway].max_accel * 0.5 * t);
                let other = 1 - runaway;
                // the other axis oscillates well inside its limits
                let a = 0.3 * l[other].soft_travel;
                let top = (a * omega)
                    .min(0.5 * speed[other])
                    .min(0.5 * l[other].max_accel / omega);
                v[other] = top * (omega * t).sin();
                let s = Sensors {
                    seq: k + 1,
                    y: drive.at[0],
                    x: drive.at[1],
                    ..Default::default()
                };
                let out = sup.check(t, &s, &TickTiming::default(), &v, 0.0);
                drive.step(out, period);
                for (p, y) in peak.iter_mut().zip(drive.at) {
                    *p = p.max(y.abs());
                }
                if sup.stopped() {
                    break;
                }
            }
            assert!(sup.stopped(), "case {case}: not stopped");
            let (cause, _, _) = sup.tripped().unwrap();
            assert_eq!(cause, Trip::SoftTravel, "case {case}");
            let first = sup.events().find(|e| e.cause == Trip::SoftTravel).unwrap();
            assert_eq!(first.axis, runaway);
            for i in 0..2 {
                assert!(
                    peak[i] <= l[i].hard_travel,
                    "case {case} axis {i}: {peak:?} {l:?}"
                );
            }
            assert!(
                sup.events().all(|e| e.action != Action::EStop),
                "case {case}"
            );
            let peer = sup.events().find(|e| e.cause == Trip::OtherAxis).unwrap();
            assert_eq!(peer.axis, 1 - runaway);
            assert!(
                peer.t - first.t <= period + 1e-12,
                "the other axis stops within a tick"
            );
        }
    }

    #[test]
    fn an_e_stop_on_one_axis_is_an_e_stop_on_both() {
        let mut sup = Supervision::new(lim(0.1, 0.15), Some(lim(0.05, 0.08)), 1e-3, [0.0; 2]);
        let s = Sensors {
            seq: 1,
            x: 0.09, // past the in-line hard travel
            ..Default::default()
        };
        let out = sup.check(0.0, &s, &TickTiming::default(), &[0.0, 0.0], 0.0);
        assert_eq!(sup.state(), State::EStopped);
        assert_eq!(out, [0.0, 0.0]);
        let acts: Vec<(usize, Trip, Action)> =
            sup.events().map(|e| (e.axis, e.cause, e.action)).collect();
        assert!(
            acts.contains(&(1, Trip::HardTravel, Action::EStop)),
            "{acts:?}"
        );
        assert!(
            acts.contains(&(0, Trip::OtherAxis, Action::EStop)),
            "{acts:?}"
        );
        assert_eq!(sup.tripped().unwrap().0, Trip::HardTravel);
    }

    #[test]
    fn one_axis_supervision_never_moves_the_in_line_axis() {
        let mut sup = Supervision::new(lim(0.1, 0.15), None, 1e-3, [0.0; 2]);
        let s = Sensors {
            seq: 1,
            x: 1.0, // an in-line reading a one-axis run does not watch
            ..Default::default()
        };
        let out = sup.check(0.0, &s, &TickTiming::default(), &[0.01, 0.3], 0.0);
        assert_eq!(out, [0.01, 0.0]);
        assert!(sup.tripped().is_none());
    }
}
