//! The safety supervisor, run inside the loop every tick.
//!
//! Checks: non-finite inputs or command; hard travel (emergency: velocity to zero at once);
//! soft travel, velocity, acceleration, force overload, missed deadlines and stale inputs
//! (controlled stop: the velocity ramps to zero within `stop_time`). A trip is latched
//! with its reason and time; the run continues only to stop and log.

use crate::io::{Sensors, TickTiming};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    pub soft_travel: f64,
    pub hard_travel: f64,
    pub max_velocity: f64,
    pub max_accel: f64,
    pub max_force: f64,
    /// A tick later than this against its deadline counts as missed [s].
    pub deadline_tolerance: f64,
    /// Trip after this many consecutive missed deadlines.
    pub max_missed: u32,
    /// Trip after this many consecutive ticks without a fresh A/D sample.
    pub max_stale: u32,
    /// Time to ramp the velocity to zero after a trip [s].
    pub stop_time: f64,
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
        }
    }

    pub fn code(self) -> u8 {
        self as u8 + 1
    }
}

#[derive(Clone, Debug)]
pub struct Supervisor {
    lim: Limits,
    period: f64,
    last_seq: u64,
    stale: u32,
    missed: u32,
    pub missed_total: u64,
    last_v: f64,
    tripped: Option<(Trip, f64, f64)>, // reason, time, detail value
    stop_rate: f64,
    v_stop: f64,
}

impl Supervisor {
    pub fn new(lim: Limits, period: f64) -> Self {
        Supervisor {
            lim,
            period,
            last_seq: 0,
            stale: 0,
            missed: 0,
            missed_total: 0,
            last_v: 0.0,
            tripped: None,
            stop_rate: 0.0,
            v_stop: 0.0,
        }
    }

    pub fn tripped(&self) -> Option<(Trip, f64, f64)> {
        self.tripped
    }

    fn trip(&mut self, why: Trip, t: f64, value: f64) {
        if self.tripped.is_none() {
            self.tripped = Some((why, t, value));
            self.v_stop = if why == Trip::HardTravel || !self.last_v.is_finite() {
                0.0
            } else {
                self.last_v
            };
            self.stop_rate = self.v_stop.abs() / self.lim.stop_time.max(self.period);
        }
    }

    /// Check this tick; returns the velocity command that may go out.
    pub fn check(&mut self, t: f64, s: &Sensors, timing: &TickTiming, v_proposed: f64) -> f64 {
        if self.tripped.is_none() {
            self.check_inputs(t, s, timing, v_proposed);
        }
        let v = match self.tripped {
            None => v_proposed,
            Some(_) => {
                // controlled stop: ramp toward zero at the stated rate
                let step = self.stop_rate * self.period;
                self.v_stop = if self.v_stop > step {
                    self.v_stop - step
                } else if self.v_stop < -step {
                    self.v_stop + step
                } else {
                    0.0
                };
                self.v_stop
            }
        };
        self.last_v = v;
        v
    }

    fn check_inputs(&mut self, t: f64, s: &Sensors, timing: &TickTiming, v: f64) {
        let l = self.lim;
        for (val, _) in [(s.y, 0), (s.lift_a, 1), (s.lift_b, 2), (v, 3)] {
            if !val.is_finite() {
                return self.trip(Trip::NonFinite, t, val);
            }
        }
        if s.y.abs() > l.hard_travel {
            return self.trip(Trip::HardTravel, t, s.y);
        }
        if s.y.abs() > l.soft_travel {
            return self.trip(Trip::SoftTravel, t, s.y);
        }
        let f = s.lift_a.abs().max(s.lift_b.abs());
        if f > l.max_force {
            return self.trip(Trip::Force, t, f);
        }
        if v.abs() > l.max_velocity {
            return self.trip(Trip::Velocity, t, v);
        }
        let a = (v - self.last_v) / self.period;
        if a.abs() > l.max_accel {
            return self.trip(Trip::Acceleration, t, a);
        }
        if timing.lateness > l.deadline_tolerance {
            self.missed += 1;
            self.missed_total += 1;
            if self.missed > l.max_missed {
                return self.trip(Trip::Deadline, t, self.missed as f64);
            }
        } else {
            self.missed = 0;
        }
        if s.seq == self.last_seq {
            self.stale += 1;
            if self.stale > l.max_stale {
                self.trip(Trip::StaleInput, t, self.stale as f64);
            }
        } else {
            self.stale = 0;
            self.last_seq = s.seq;
        }
    }

    /// True once a trip has ramped the command to zero.
    pub fn stopped(&self) -> bool {
        self.tripped.is_some() && self.v_stop == 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lim() -> Limits {
        Limits {
            soft_travel: 0.1,
            hard_travel: 0.15,
            max_velocity: 1.0,
            max_accel: 50.0,
            max_force: 100.0,
            deadline_tolerance: 5e-4,
            max_missed: 3,
            max_stale: 3,
            stop_time: 0.1,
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

    #[test]
    fn soft_travel_trip_ramps_velocity_to_zero_within_stop_time() {
        let mut s = Supervisor::new(lim(), 1e-3);
        let ok = TickTiming::default();
        assert_eq!(s.check(0.0, &sensors(1, 0.0, 0.0), &ok, 0.04), 0.04);
        let mut v = s.check(0.001, &sensors(2, 0.11, 0.0), &ok, 0.05);
        assert_eq!(s.tripped().unwrap().0, Trip::SoftTravel);
        let mut ticks = 0;
        while v != 0.0 {
            v = s.check(0.002, &sensors(3 + ticks, 0.11, 0.0), &ok, 0.5);
            ticks += 1;
            assert!(v.abs() <= 0.04);
        }
        assert!(ticks as f64 * 1e-3 <= 0.1 + 1e-9 && s.stopped());
    }

    #[test]
    fn every_check_trips_for_its_own_fault() {
        let ok = TickTiming::default();
        let late = TickTiming {
            lateness: 1e-3,
            period_error: 0.0,
        };
        type Case<'a> = (Trip, Box<dyn Fn(&mut Supervisor) + 'a>);
        let cases: Vec<Case> = vec![
            (
                Trip::NonFinite,
                Box::new(|s: &mut Supervisor| {
                    s.check(0.0, &sensors(1, 0.0, f64::NAN), &ok, 0.0);
                }),
            ),
            (
                Trip::HardTravel,
                Box::new(|s: &mut Supervisor| {
                    s.check(0.0, &sensors(1, -0.2, 0.0), &ok, 0.0);
                }),
            ),
            (
                Trip::Force,
                Box::new(|s: &mut Supervisor| {
                    s.check(0.0, &sensors(1, 0.0, 150.0), &ok, 0.0);
                }),
            ),
            (
                Trip::Velocity,
                Box::new(|s: &mut Supervisor| {
                    for k in 0..100 {
                        s.check(0.0, &sensors(k + 1, 0.0, 0.0), &ok, 0.03 * k as f64);
                    }
                }),
            ),
            (
                Trip::Acceleration,
                Box::new(|s: &mut Supervisor| {
                    s.check(0.0, &sensors(1, 0.0, 0.0), &ok, 0.5);
                }),
            ),
            (
                Trip::Deadline,
                Box::new(|s: &mut Supervisor| {
                    for k in 0..5 {
                        s.check(0.0, &sensors(k + 1, 0.0, 0.0), &late, 0.0);
                    }
                }),
            ),
            (
                Trip::StaleInput,
                Box::new(|s: &mut Supervisor| {
                    for _ in 0..5 {
                        s.check(0.0, &sensors(1, 0.0, 0.0), &ok, 0.0);
                    }
                }),
            ),
        ];
        for (want, f) in cases {
            let mut s = Supervisor::new(lim(), 1e-3);
            f(&mut s);
            assert_eq!(s.tripped().map(|t| t.0), Some(want));
        }
    }
}
