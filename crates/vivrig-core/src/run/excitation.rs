//! What drives a run besides the measured force: the mode (free, forced, frequency
//! response, pluck), its trajectories and envelopes, and the carriage's speed profile.

use std::f64::consts::PI;

use crate::law::Law;
use crate::lti::SosCascade;
use crate::{Axes, AXES};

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

/// What a run does; as the run configuration names it (`{"kind": "pluck", ...}`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum Mode {
    /// Free vibration: the measured force drives the controller.
    Free,
    /// Prescribed motion: the run's law is this trajectory (`Prescribed`), blind to force.
    Forced(Trajectory),
    /// Software force F0 sin(ωt) through the digital filter model, added to the measured force.
    FreqResp {
        amplitude: f64,
        omega: f64,
        ramp: f64,
    },
    /// Hold at a displacement with a constant force `hold` (the controller preloaded to rest
    /// there), release from `t_release` into free vibration, the force falling to zero as a
    /// half cosine over `release` seconds (a step would ask a biproper controller for an
    /// instant jump in velocity). `hold_x` holds the in-line axis the same way.
    Pluck {
        hold: f64,
        #[serde(default)]
        hold_x: f64,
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

/// Forced motion: y = A sin(ωt) with raised-cosine ramps over `ramp` seconds, ending at
/// `t_end`, and an optional ramped `drift` [m/s] that keeps the velocity of one sign so that
/// backlash never reverses. On a two-axis run the in-line axis follows
/// x = A_x sin(r ωt + θ) under the same envelope: r = 2, θ = 0 draws the figure-eight of
/// cross-flow VIV with in-line motion.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Trajectory {
    pub amplitude: f64,
    pub omega: f64,
    pub ramp: f64,
    pub t_end: f64,
    pub drift: f64,
    #[serde(default)]
    pub inline_amplitude: f64,
    #[serde(default)]
    pub inline_ratio: f64,
    #[serde(default)]
    pub inline_phase: f64,
}

impl Trajectory {
    pub fn position(&self, t: f64) -> f64 {
        self.amplitude * envelope(t, 0.0, self.t_end, self.ramp) * (self.omega * t).sin()
            + self.drift * envelope_integral(t, 0.0, self.t_end, self.ramp)
    }

    /// The in-line position x(t) (0 without an in-line amplitude).
    pub fn inline_position(&self, t: f64) -> f64 {
        if self.inline_amplitude == 0.0 {
            return 0.0;
        }
        let phase = self.inline_ratio * self.omega * t + self.inline_phase;
        self.inline_amplitude * envelope(t, 0.0, self.t_end, self.ramp) * phase.sin()
    }
}

/// Forced motion as a control law: the trajectory commanded as the exact per-period velocity,
/// so that the board's integral equals it at every tick. It ignores the force.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prescribed {
    pub trajectory: Trajectory,
    pub period: f64,
}

impl Law for Prescribed {
    fn step(&mut self, t: f64, _force: &Axes) -> Axes {
        let (tr, p) = (&self.trajectory, self.period);
        [
            (tr.position(t + p) - tr.position(t)) / p,
            (tr.inline_position(t + p) - tr.inline_position(t)) / p,
        ]
    }

    fn settle(&mut self, _force: &Axes) {}
}

/// This tick's excitation besides the measured force: the software force F0 sin(ωt) of a
/// frequency response (unfiltered, and through the amplifier's filter model) and a pluck's
/// hold force on each axis.
pub struct Excitation {
    pub f_ext: f64,
    pub f_filtered: f64,
    pub hold: Axes,
}

impl Mode {
    /// The excitation at time `t`; the frequency response's software force steps `filter`.
    #[inline]
    pub fn excitation(&self, t: f64, filter: &mut SosCascade) -> Excitation {
        match *self {
            Mode::FreqResp {
                amplitude,
                omega,
                ramp,
            } => {
                let f_ext = amplitude * envelope(t, 0.0, f64::INFINITY, ramp) * (omega * t).sin();
                Excitation {
                    f_ext,
                    f_filtered: filter.step(f_ext),
                    hold: [0.0; AXES],
                }
            }
            Mode::Pluck {
                hold,
                hold_x,
                t_release,
                release,
            } if t < t_release + release => {
                let fall = if t <= t_release {
                    1.0
                } else {
                    0.5 * (1.0 + (PI * (t - t_release) / release).cos())
                };
                Excitation {
                    f_ext: 0.0,
                    f_filtered: 0.0,
                    hold: [hold * fall, hold_x * fall],
                }
            }
            _ => Excitation {
                f_ext: 0.0,
                f_filtered: 0.0,
                hold: [0.0; AXES],
            },
        }
    }
}

/// The carriage as the run configuration gives it; `speed` 0 for a carriage at rest.
#[derive(Debug, Clone, Copy, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CarriageConfig {
    /// Steady towing speed U [m/s].
    pub speed: f64,
    /// Acceleration and braking [m/s²].
    pub accel: f64,
    /// When the carriage has braked to rest [s].
    pub t_stop: f64,
}

impl CarriageConfig {
    /// The carriage's speed over the run; still where it has no speed.
    pub fn profile(&self) -> SpeedProfile {
        if self.speed > 0.0 {
            SpeedProfile {
                speed: self.speed,
                accel: self.accel,
                t_stop: self.t_stop,
            }
        } else {
            SpeedProfile::still()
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
