//! The safety supervisor, run inside the loop on every tick, before and through a stop.
//!
//! Before a trip it checks: non-finite readings or command; hard travel |y|; soft travel;
//! commanded velocity and acceleration; force overload on either load cell or the drag cell;
//! carriage speed against its planned profile; missed deadlines; stale inputs.
//!
//! After the first trip the command comes from the stop planner, and the supervisor keeps
//! watching everything that could make the stop worse:
//! - a hard-travel breach, or a position it can no longer read, is an e-stop (command zero at
//!   once) with its own reason;
//! - every tick the planner predicts where the drive will come to rest: the measured position,
//!   plus the motion already commanded but not yet made, plus the braking distance of a
//!   discrete ramp, v²/(2a) + vT/2. The motion in flight is the larger of what the rig model
//!   says (`lag` seconds of commands) and what the drive shows (the integrated command ahead
//!   of the measured position), so a drive slower than its model is braked for as it is,
//!   not as it was designed. It decelerates at the largest of |v₀|/stop_time, what resting
//!   in the middle of the soft-to-hard margin needs (up to the drive's limit `max_accel`),
//!   and what resting inside the hard travel needs; beyond `max_accel` it is recorded as
//!   emergency braking, allowed up to `emergency_decel`; if even that cannot hold inside the
//!   hard travel it e-stops (recorded as such).
//!
//! The command's magnitude never grows after a trip, and the planned deceleration never falls,
//! so zero velocity comes within `stop_time` of the trip. Each event (trip, emergency braking,
//! e-stop) is kept in a fixed-size list with its time and value: no allocation in the loop.

use crate::channels::Sensors;
use crate::clock::TickTiming;

/// The supervisor's limits on one axis [SI units].
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Limits {
    pub soft_travel: f64,
    pub hard_travel: f64,
    pub max_velocity: f64,
    /// The drive's acceleration limit: the command is checked against it, and a controlled
    /// stop decelerates within it [m/s²].
    pub max_accel: f64,
    /// The hardest braking the planner may ask for when the margin needs it [m/s²].
    pub emergency_decel: f64,
    pub max_force: f64,
    /// Largest allowed |measured − planned| carriage speed [m/s].
    pub max_speed_error: f64,
    /// A tick later than this against its deadline counts as missed [s].
    pub deadline_tolerance: f64,
    /// Trip after this many consecutive missed deadlines.
    pub max_missed: u32,
    /// Trip after this many consecutive ticks without a fresh A/D sample.
    pub max_stale: u32,
    /// Largest |integrated command − measured position| while running [m]: it bounds the
    /// motion in flight whatever the drive's true delay, so a stop's length does not depend
    /// on the drive being as fast as its rig file says.
    pub max_following_error: f64,
    /// Longest time from a trip to zero commanded velocity [s].
    pub stop_time: f64,
    /// Time from a command to the motion it makes: loop delay, one tick of measurement age,
    /// one tick of command hold, servo lag [s].
    pub lag: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Trip {
    NonFinite,
    HardTravel,
    SoftTravel,
    Velocity,
    Acceleration,
    Force,
    Deadline,
    StaleInput,
    CarriageSpeed,
    /// The drive fell further behind its integrated command than the rig allows.
    FollowingError,
    /// The stop could not be held inside the hard travel even at the emergency deceleration.
    StopOverrun,
    /// Someone asked the run to stop (an operator, a monitor, the caller).
    Requested,
    /// The backend reported a fault of its own (a drive's fault state, a lost link).
    BackendFault,
    /// The other axis of a two-axis run tripped: one axis never moves on alone.
    OtherAxis,
}

impl Trip {
    pub fn name(self) -> &'static str {
        match self {
            Trip::NonFinite => "non-finite value",
            Trip::HardTravel => "hard travel limit",
            Trip::SoftTravel => "soft travel limit",
            Trip::Velocity => "velocity limit",
            Trip::Acceleration => "acceleration limit",
            Trip::Force => "force overload",
            Trip::Deadline => "missed deadlines",
            Trip::StaleInput => "stale input",
            Trip::CarriageSpeed => "carriage speed",
            Trip::FollowingError => "following error",
            Trip::StopOverrun => "stop cannot hold inside the hard travel",
            Trip::Requested => "stop requested",
            Trip::BackendFault => "backend fault",
            Trip::OtherAxis => "the other axis stopped",
        }
    }
}

/// What the supervisor did about an event.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Action {
    /// Ramp the velocity to zero within the stop time and the drive's limit.
    ControlledStop,
    /// Brake harder than the drive's limit, up to the emergency deceleration.
    EmergencyBraking,
    /// Command zero at once.
    EStop,
}

impl Action {
    pub fn name(self) -> &'static str {
        match self {
            Action::ControlledStop => "controlled stop",
            Action::EmergencyBraking => "emergency braking",
            Action::EStop => "e-stop",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Event {
    pub t: f64,
    pub cause: Trip,
    pub action: Action,
    /// The reading or quantity that caused it (position, force, speed, count, deceleration).
    pub value: f64,
    /// The command when it happened [m/s]: after it, the command's magnitude never exceeds this.
    pub v_cmd: f64,
    /// The axis it happened on: 0 cross-flow, 1 in-line.
    pub axis: usize,
}

/// The supervisor's state, as a small code for logs and monitors.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State {
    Running,
    Stopping,
    EmergencyBraking,
    EStopped,
    Stopped,
}

impl State {
    pub fn name(self) -> &'static str {
        match self {
            State::Running => "running",
            State::Stopping => "stopping",
            State::EmergencyBraking => "emergency braking",
            State::EStopped => "e-stopped",
            State::Stopped => "stopped",
        }
    }
}

pub const MAX_EVENTS: usize = 8;

#[derive(Clone, Debug)]
pub struct Supervisor {
    lim: Limits,
    period: f64,
    /// The axis whose position and command this one guards; axis 0's also checks what
    /// belongs to the run as a whole (forces, carriage, deadlines, fresh input).
    axis: usize,
    last_seq: u64,
    stale: u32,
    missed: u32,
    pub missed_total: u64,
    last_v: f64,
    /// The integrated command: where the drive has been told to be [m].
    y_cmd: f64,
    events: [Option<Event>; MAX_EVENTS],
    n_events: usize,
    /// Commanded velocity during the stop; its magnitude only falls.
    v_stop: f64,
    /// Planned deceleration [m/s²]; only rises.
    decel: f64,
    emergency: bool,
    estopped: bool,
}

impl Supervisor {
    /// `y_cmd0` is where the drive's integrated command starts (its position at rest).
    pub fn new(lim: Limits, period: f64, y_cmd0: f64) -> Self {
        Self::for_axis(lim, period, y_cmd0, 0)
    }

    /// The supervisor of one axis (0 cross-flow, 1 in-line), its command starting at `y_cmd0`.
    pub fn for_axis(lim: Limits, period: f64, y_cmd0: f64, axis: usize) -> Self {
        Supervisor {
            lim,
            period,
            axis,
            last_seq: 0,
            stale: 0,
            missed: 0,
            missed_total: 0,
            last_v: 0.0,
            y_cmd: y_cmd0,
            events: [None; MAX_EVENTS],
            n_events: 0,
            v_stop: 0.0,
            decel: 0.0,
            emergency: false,
            estopped: false,
        }
    }

    /// Start the integrated command at the drive's first measured position: a slide is where
    /// its last run left it, and its following error counts from there.
    pub fn start_at(&mut self, y: f64) {
        self.y_cmd = y;
    }

    /// The first trip: (reason, time, value).
    pub fn tripped(&self) -> Option<(Trip, f64, f64)> {
        self.events[0].map(|e| (e.cause, e.t, e.value))
    }

    /// Every event so far, in order.
    pub fn events(&self) -> impl Iterator<Item = &Event> {
        self.events[..self.n_events].iter().flatten()
    }

    pub fn state(&self) -> State {
        if self.n_events == 0 {
            State::Running
        } else if self.estopped {
            State::EStopped
        } else if self.v_stop == 0.0 {
            State::Stopped
        } else if self.emergency {
            State::EmergencyBraking
        } else {
            State::Stopping
        }
    }

    /// True once a trip has brought the command to zero.
    pub fn stopped(&self) -> bool {
        self.n_events > 0 && self.v_stop == 0.0
    }

    fn record(&mut self, e: Event) {
        if self.n_events < MAX_EVENTS {
            self.events[self.n_events] = Some(e);
            self.n_events += 1;
        }
    }

    fn estop(&mut self, t: f64, cause: Trip, value: f64) {
        if !self.estopped {
            self.estopped = true;
            let v_cmd = if self.n_events == 0 {
                self.last_v
            } else {
                self.v_stop
            };
            self.v_stop = 0.0;
            self.record(Event {
                t,
                cause,
                action: Action::EStop,
                value,
                v_cmd,
                axis: self.axis,
            });
        }
    }

    fn trip(&mut self, t: f64, cause: Trip, value: f64) {
        if self.n_events > 0 {
            return;
        }
        if cause == Trip::HardTravel || !self.last_v.is_finite() {
            return self.estop(t, cause, value);
        }
        self.v_stop = self.last_v;
        self.decel = self.v_stop.abs() / self.lim.stop_time.max(self.period);
        self.record(Event {
            t,
            cause,
            action: Action::ControlledStop,
            value,
            v_cmd: self.v_stop,
            axis: self.axis,
        });
    }

    /// A stop from outside the checks: a request is a controlled stop, a backend fault an
    /// e-stop. Takes effect in this tick's `check`, which must follow.
    pub fn request(&mut self, t: f64, cause: Trip, value: f64) {
        if cause == Trip::BackendFault {
            self.estop(t, cause, value);
        } else {
            self.trip(t, cause, value);
        }
    }

    /// Command zero at once for `cause` (the other axis e-stopped: the drive's quick stop
    /// halts both). Takes effect in this tick's `check`.
    pub fn halt(&mut self, t: f64, cause: Trip, value: f64) {
        self.estop(t, cause, value);
    }

    /// Check this tick; returns the velocity command that may go out. `u_plan` is the
    /// carriage speed the run's profile plans for this tick.
    pub fn check(
        &mut self,
        t: f64,
        s: &Sensors,
        timing: &TickTiming,
        v_proposed: f64,
        u_plan: f64,
    ) -> f64 {
        self.count_deadline(timing);
        if self.n_events == 0 {
            self.check_running(t, s, v_proposed, u_plan);
        }
        let v = if self.n_events == 0 {
            v_proposed
        } else {
            self.watch_stop(t, s);
            self.v_stop
        };
        self.last_v = v;
        self.y_cmd += v * self.period;
        v
    }

    fn count_deadline(&mut self, timing: &TickTiming) {
        if self.axis != 0 {
            return;
        }
        if timing.lateness > self.lim.deadline_tolerance {
            self.missed += 1;
            self.missed_total += 1;
        } else {
            self.missed = 0;
        }
    }

    fn check_running(&mut self, t: f64, s: &Sensors, v: f64, u_plan: f64) {
        let l = self.lim;
        let y = s.position(self.axis);
        if !y.is_finite() {
            // no position, no planned stop: stop at once
            return self.estop(t, Trip::NonFinite, y);
        }
        if !v.is_finite() {
            return self.trip(t, Trip::NonFinite, v);
        }
        if self.axis == 0 {
            for val in [s.lift_a, s.lift_b, s.drag, s.u] {
                if !val.is_finite() {
                    return self.trip(t, Trip::NonFinite, val);
                }
            }
        }
        if y.abs() > l.hard_travel {
            return self.trip(t, Trip::HardTravel, y);
        }
        if y.abs() > l.soft_travel {
            return self.trip(t, Trip::SoftTravel, y);
        }
        let following = self.y_cmd - y;
        if following.abs() > l.max_following_error {
            return self.trip(t, Trip::FollowingError, following);
        }
        if self.axis == 0 {
            self.check_run(t, s, u_plan);
            if self.n_events > 0 {
                return;
            }
        }
        if v.abs() > l.max_velocity {
            return self.trip(t, Trip::Velocity, v);
        }
        let a = (v - self.last_v) / self.period;
        if a.abs() > l.max_accel {
            self.trip(t, Trip::Acceleration, a);
        }
    }

    /// What belongs to the run as a whole, not to an axis: the load cells, the carriage, the
    /// deadlines and the input's freshness.
    fn check_run(&mut self, t: f64, s: &Sensors, u_plan: f64) {
        let l = self.lim;
        let f = s.lift_a.abs().max(s.lift_b.abs()).max(s.drag.abs());
        if f > l.max_force {
            return self.trip(t, Trip::Force, f);
        }
        if (s.u - u_plan).abs() > l.max_speed_error {
            return self.trip(t, Trip::CarriageSpeed, s.u);
        }
        if self.missed > l.max_missed {
            return self.trip(t, Trip::Deadline, self.missed as f64);
        }
        if s.seq == self.last_seq {
            self.stale += 1;
            if self.stale > l.max_stale {
                self.trip(t, Trip::StaleInput, self.stale as f64);
            }
        } else {
            self.stale = 0;
            self.last_seq = s.seq;
        }
    }

    /// One tick of the stop: hard checks, then the planner.
    fn watch_stop(&mut self, t: f64, s: &Sensors) {
        if self.estopped {
            return;
        }
        let y = s.position(self.axis);
        if !y.is_finite() {
            return self.estop(t, Trip::NonFinite, y);
        }
        if y.abs() > self.lim.hard_travel {
            return self.estop(t, Trip::HardTravel, y);
        }
        let v = self.v_stop;
        if v == 0.0 {
            return;
        }
        // aim to rest in the middle of the soft-to-hard margin where the drive's limit allows,
        // and brake harder only for what the hard travel itself demands
        let following = self.y_cmd - y;
        let middle = 0.5 * (self.lim.soft_travel + self.lim.hard_travel);
        let want = self
            .decel_needed(y, v, following, middle)
            .min(self.lim.max_accel);
        let need = self.decel_needed(y, v, following, self.lim.hard_travel);
        self.decel = self.decel.max(want).max(need);
        if self.decel > self.lim.emergency_decel {
            return self.estop(t, Trip::StopOverrun, self.decel);
        }
        if self.decel > self.lim.max_accel && !self.emergency {
            self.emergency = true;
            self.record(Event {
                t,
                cause: self.events[0].map_or(Trip::StopOverrun, |e| e.cause),
                action: Action::EmergencyBraking,
                value: self.decel,
                v_cmd: v,
                axis: self.axis,
            });
        }
        let step = self.decel * self.period;
        self.v_stop = if v > step {
            v - step
        } else if v < -step {
            v + step
        } else {
            0.0
        };
    }

    /// Deceleration that brings the drive to rest inside |y| ≤ `wall` from position `y` at
    /// commanded velocity `v`, with the integrated command `following` ahead of `y`;
    /// infinite if no deceleration can.
    ///
    /// By the model, the motion still in flight after a tick is the last `lag` seconds of
    /// commands, which, braking at `a`, is v·lag + a·lag²/2; the least `a` with
    /// v²/(2a) + a·lag²/2 ≤ R = room − v·lag − vT/2 is the smaller root, written so that it
    /// stays exact as lag → 0. As observed, it is the following error plus this tick's
    /// command. The braking itself takes v²/(2a) + vT/2. The larger need wins.
    pub fn decel_needed(&self, y: f64, v: f64, following: f64, wall: f64) -> f64 {
        let speed = v.abs();
        let lag = self.lim.lag;
        let ahead = wall - v.signum() * y;
        let r = ahead - speed * lag - 0.5 * speed * self.period;
        let disc = r * r - (speed * lag) * (speed * lag);
        let r_seen = ahead - v.signum() * following - 1.5 * speed * self.period;
        if r <= 0.0 || disc < 0.0 || r_seen <= 0.0 {
            return f64::INFINITY;
        }
        let by_model = speed * speed / (r + disc.sqrt());
        let seen = speed * speed / (2.0 * r_seen);
        by_model.max(seen)
    }
}

/// The travel a stop from `v` needs at deceleration `decel`, counted from the soft limit:
/// one tick of motion before the trip is seen, the motion in flight, and the braking ramp.
/// A set of limits is sound when this fits in the soft-to-hard margin at the velocity limit
/// and the drive's acceleration limit (docs/runtime.md).
pub fn stop_distance(v: f64, decel: f64, lag: f64, period: f64) -> f64 {
    v * period + v * lag + 0.5 * decel * lag * lag + 0.5 * v * period + v * v / (2.0 * decel)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::rng::Rng;

    /// Limits for the tests here and in `supervision.rs`.
    pub(crate) fn lim() -> Limits {
        Limits {
            soft_travel: 0.1,
            hard_travel: 0.15,
            max_velocity: 1.0,
            max_accel: 50.0,
            emergency_decel: 100.0,
            max_force: 100.0,
            max_speed_error: 0.05,
            deadline_tolerance: 5e-4,
            max_missed: 3,
            max_stale: 3,
            // the runaways here are positions fed in by hand, not a drive behind its command
            max_following_error: 1.0,
            stop_time: 0.1,
            lag: 0.005,
        }
    }

    fn sensors(seq: u64, y: f64, f: f64) -> Sensors {
        Sensors {
            seq,
            y,
            lift_a: f,
            lift_b: 0.0,
            ..Default::default()
        }
    }

    fn check(s: &mut Supervisor, t: f64, sn: &Sensors, v: f64) -> f64 {
        s.check(t, sn, &TickTiming::default(), v, 0.0)
    }

    #[test]
    fn soft_travel_trip_ramps_velocity_to_zero_within_stop_time() {
        let mut s = Supervisor::new(lim(), 1e-3, 0.0);
        assert_eq!(check(&mut s, 0.0, &sensors(1, 0.0, 0.0), 0.04), 0.04);
        let mut v = check(&mut s, 0.001, &sensors(2, 0.11, 0.0), 0.05);
        assert_eq!(s.tripped().unwrap().0, Trip::SoftTravel);
        let mut ticks = 0;
        while v != 0.0 {
            v = check(&mut s, 0.002, &sensors(3 + ticks, 0.11, 0.0), 0.5);
            ticks += 1;
            assert!(v.abs() <= 0.04);
        }
        assert!(ticks as f64 * 1e-3 <= 0.1 + 1e-9 && s.stopped());
        assert_eq!(s.state(), State::Stopped);
    }

    #[test]
    fn a_drive_falling_behind_its_command_trips_on_the_following_error() {
        // commanding 0.04 m/s while the drive stays at 0: after 250 ticks the command is
        // 10 mm ahead, the limit, and a tick later it is past it
        let lim = Limits {
            max_following_error: 0.01,
            ..lim()
        };
        let mut s = Supervisor::new(lim, 1e-3, 0.0);
        let mut k = 0;
        while s.tripped().is_none() {
            check(&mut s, k as f64 * 1e-3, &sensors(k + 1, 0.0, 0.0), 0.04);
            k += 1;
        }
        let (cause, _, value) = s.tripped().unwrap();
        assert_eq!(cause, Trip::FollowingError);
        assert!(value > 0.01 && value <= 0.01 + 0.04e-3 + 1e-12, "{value}");
        assert!((251..=252).contains(&k), "{k}");
    }

    #[test]
    fn a_halt_after_a_controlled_stop_e_stops_at_once() {
        let mut s = Supervisor::new(lim(), 1e-3, 0.0);
        check(&mut s, 0.0, &sensors(1, 0.0, 0.0), 0.04);
        s.request(0.001, Trip::Requested, 0.0);
        let v = check(&mut s, 0.001, &sensors(2, 0.0, 0.0), 0.04);
        assert!(v > 0.0 && s.state() == State::Stopping);
        s.halt(0.002, Trip::Requested, 1.0);
        assert_eq!(check(&mut s, 0.002, &sensors(3, 0.0, 0.0), 0.04), 0.0);
        assert_eq!(s.state(), State::EStopped);
        assert_eq!(s.events().last().unwrap().action, Action::EStop);
    }

    #[test]
    fn every_check_trips_for_its_own_fault() {
        let ok = TickTiming::default();
        let late = TickTiming {
            lateness: 1e-3,
            period_error: 0.0,
        };
        type Case<'a> = (Trip, Action, Box<dyn Fn(&mut Supervisor) + 'a>);
        let cases: Vec<Case> = vec![
            (
                Trip::NonFinite,
                Action::ControlledStop,
                Box::new(|s: &mut Supervisor| {
                    check(s, 0.0, &sensors(1, 0.0, f64::NAN), 0.0);
                }),
            ),
            (
                Trip::HardTravel,
                Action::EStop,
                Box::new(|s: &mut Supervisor| {
                    check(s, 0.0, &sensors(1, -0.2, 0.0), 0.0);
                }),
            ),
            (
                Trip::Force,
                Action::ControlledStop,
                Box::new(|s: &mut Supervisor| {
                    check(s, 0.0, &sensors(1, 0.0, 150.0), 0.0);
                }),
            ),
            (
                Trip::Force,
                Action::ControlledStop,
                Box::new(|s: &mut Supervisor| {
                    let mut sn = sensors(1, 0.0, 0.0);
                    sn.drag = -150.0;
                    check(s, 0.0, &sn, 0.0);
                }),
            ),
            (
                Trip::CarriageSpeed,
                Action::ControlledStop,
                Box::new(|s: &mut Supervisor| {
                    let mut sn = sensors(1, 0.0, 0.0);
                    sn.u = 0.31;
                    s.check(0.0, &sn, &ok, 0.0, 0.25);
                }),
            ),
            (
                Trip::Velocity,
                Action::ControlledStop,
                Box::new(|s: &mut Supervisor| {
                    for k in 0..100 {
                        check(s, 0.0, &sensors(k + 1, 0.0, 0.0), 0.03 * k as f64);
                    }
                }),
            ),
            (
                Trip::Acceleration,
                Action::ControlledStop,
                Box::new(|s: &mut Supervisor| {
                    check(s, 0.0, &sensors(1, 0.0, 0.0), 0.5);
                }),
            ),
            (
                Trip::Deadline,
                Action::ControlledStop,
                Box::new(|s: &mut Supervisor| {
                    for k in 0..5 {
                        s.check(0.0, &sensors(k + 1, 0.0, 0.0), &late, 0.0, 0.0);
                    }
                }),
            ),
            (
                Trip::StaleInput,
                Action::ControlledStop,
                Box::new(|s: &mut Supervisor| {
                    for _ in 0..5 {
                        check(s, 0.0, &sensors(1, 0.0, 0.0), 0.0);
                    }
                }),
            ),
        ];
        for (want, action, f) in cases {
            let mut s = Supervisor::new(lim(), 1e-3, 0.0);
            f(&mut s);
            assert_eq!(s.tripped().map(|t| t.0), Some(want));
            assert_eq!(s.events().next().unwrap().action, action, "{want:?}");
        }
    }

    /// A drive that makes the command after `lag` seconds, exactly: the kinematics the
    /// planner is written for.
    struct LaggedDrive {
        line: Vec<f64>,
        pos: usize,
        y: f64,
    }

    impl LaggedDrive {
        fn new(lag_ticks: usize, y: f64) -> Self {
            LaggedDrive {
                line: vec![0.0; lag_ticks + 1],
                pos: 0,
                y,
            }
        }
        fn step(&mut self, v: f64, period: f64) {
            self.line[self.pos] = v;
            self.pos = (self.pos + 1) % self.line.len();
            self.y += self.line[self.pos] * period;
        }
    }

    #[test]
    fn a_runaway_tripped_at_the_soft_limit_stops_inside_the_hard_travel() {
        // random limits and speeds, each tripped at the soft limit at full speed: with the
        // margin the set check asks for, the stop never leaves the hard travel, the command
        // never grows and reaches zero within the stop time
        let period = 1e-3;
        let mut rng = Rng::new(3);
        for _ in 0..500 {
            let mut l = lim();
            l.max_velocity = 0.1 + 2.9 * rng.uniform();
            l.max_accel = 5.0 + 95.0 * rng.uniform();
            l.emergency_decel = l.max_accel * (1.0 + rng.uniform());
            l.stop_time = l.max_velocity / l.max_accel * (1.0 + 10.0 * rng.uniform());
            let lag_ticks = 1 + (rng.uniform() * 8.0) as usize;
            l.lag = (lag_ticks + 1) as f64 * period;
            l.soft_travel = 0.05 + 0.3 * rng.uniform();
            let margin = stop_distance(l.max_velocity, l.max_accel, l.lag, period);
            l.hard_travel = l.soft_travel + margin * (1.0 + 0.2 * rng.uniform());
            let v_run = l.max_velocity * (0.2 + 0.8 * rng.uniform());
            let mut sup = Supervisor::new(l, period, 0.0);
            let mut drive = LaggedDrive::new(lag_ticks, 0.0);
            let (mut peak_y, mut v_at_trip, mut t_trip) = (0.0f64, 0.0, None);
            for k in 0..20_000u64 {
                let t = k as f64 * period;
                // a runaway that the velocity check does not catch
                let v_prop = v_run.min(l.max_accel * 0.5 * t);
                let v = check(&mut sup, t, &sensors(k + 1, drive.y, 0.0), v_prop);
                if t_trip.is_none() && sup.tripped().is_some() {
                    t_trip = Some(t);
                    v_at_trip = sup.last_v.abs().max(v.abs());
                }
                if t_trip.is_some() {
                    assert!(v.abs() <= v_at_trip + 1e-12);
                }
                drive.step(v, period);
                peak_y = peak_y.max(drive.y.abs());
                if sup.stopped() && t > t_trip.unwrap() + 0.1 {
                    break;
                }
            }
            let ts = t_trip.expect("the runaway reaches the soft limit");
            assert_eq!(sup.tripped().unwrap().0, Trip::SoftTravel);
            assert!(
                peak_y <= l.hard_travel,
                "{peak_y} > {} with {l:?}",
                l.hard_travel
            );
            assert!(sup.events().all(|e| e.action != Action::EStop), "{l:?}");
            let stop_at = sup.events().next().unwrap().t;
            assert!(stop_at - ts < period);
        }
    }

    #[test]
    fn too_little_margin_brakes_harder_then_e_stops() {
        let period = 1e-3;
        // a trip at 0.145 m at 1 m/s: 5 mm to go needs far more than the drive's 50 m/s²
        let mut s = Supervisor::new(lim(), period, 0.0);
        for k in 0..40 {
            check(&mut s, 0.0, &sensors(k + 1, 0.0, 0.0), 0.025 * k as f64);
        }
        let v = check(&mut s, 0.04, &sensors(100, 0.125, 0.0), 1.0);
        assert_eq!(s.tripped().unwrap().0, Trip::SoftTravel);
        assert!(v < 0.975 && v > 0.0);
        let v2 = check(&mut s, 0.041, &sensors(101, 0.14, 0.0), 1.0);
        assert_eq!(v2, 0.0);
        let acts: Vec<Action> = s.events().map(|e| e.action).collect();
        assert_eq!(acts.first(), Some(&Action::ControlledStop));
        assert_eq!(acts.last(), Some(&Action::EStop));
        assert_eq!(s.events().last().unwrap().cause, Trip::StopOverrun);
        assert_eq!(s.state(), State::EStopped);
        // emergency braking between the two
        let mut s = Supervisor::new(lim(), period, 0.0);
        for k in 0..30 {
            check(&mut s, 0.0, &sensors(k + 1, 0.0, 0.0), 0.025 * k as f64);
        }
        for k in 30..40 {
            check(&mut s, 0.0, &sensors(k + 1, 0.0, 0.0), 0.025 * k as f64);
        }
        check(&mut s, 0.04, &sensors(100, 0.1375, 0.0), 1.0); // needs ≈ 77 m/s²
        let acts: Vec<Action> = s.events().map(|e| e.action).collect();
        assert_eq!(acts, vec![Action::ControlledStop, Action::EmergencyBraking]);
        assert_eq!(s.state(), State::EmergencyBraking);
    }

    #[test]
    fn the_supervisor_keeps_watching_after_a_trip() {
        let mut s = Supervisor::new(lim(), 1e-3, 0.0);
        check(&mut s, 0.0, &sensors(1, 0.0, 150.0), 0.0); // force trip at rest
        assert_eq!(s.tripped().unwrap().0, Trip::Force);
        check(&mut s, 0.001, &sensors(2, 0.16, 0.0), 0.0); // then past the hard travel
        let last = *s.events().last().unwrap();
        assert_eq!((last.cause, last.action), (Trip::HardTravel, Action::EStop));
        let mut s = Supervisor::new(lim(), 1e-3, 0.0);
        check(&mut s, 0.0, &sensors(1, 0.0, 150.0), 0.0);
        check(&mut s, 0.001, &sensors(2, f64::NAN, 0.0), 0.0); // position lost during the stop
        let last = *s.events().last().unwrap();
        assert_eq!((last.cause, last.action), (Trip::NonFinite, Action::EStop));
    }
}
