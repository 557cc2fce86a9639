//! Fault injection for testing the supervisor, as wrappers: `FaultyBackend` corrupts what any
//! backend reads, `FaultyClock` makes any clock's ticks late, and `structure::FaultyLaw`
//! adds a runaway to the command before the supervisor sees it. With an empty list each
//! wrapper costs one branch per tick; the loop and the production law have no fault code,
//! and a hardware build need not wrap anything.
//!
//! Every fault starts at its time `at` [s] and acts on one sensor channel where it has one;
//! any number of faults of any kind may be scheduled (up to `MAX_FAULTS`).

use crate::channels::{SensorChannel, Sensors, Truth};
use crate::clock::{Clock, TickTiming};
use crate::error::{Error, Result};
use crate::hardware::{BusCounters, Hardware, HardwareFault, Simulated};
use crate::law::Law;
use crate::tagged::tagged_enum;
use crate::Axes;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// The channel reads NaN from `at` on.
    Nan(SensorChannel),
    /// The channel reads `value` from `at` until `until`.
    Spike {
        channel: SensorChannel,
        value: f64,
        until: f64,
    },
    /// The channel's reading drifts by `rate` per second from `at` on.
    Drift { channel: SensorChannel, rate: f64 },
    /// The A/D delivers no fresh sample from `at` on.
    Stale,
    /// Every tick from `at` on starts `lateness` seconds late.
    Late { lateness: f64 },
    /// The command gains `rate`·(t − at) [m/s] before the supervisor sees it.
    Command { rate: f64 },
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fault {
    pub at: f64,
    pub kind: Kind,
}

pub const MAX_FAULTS: usize = 16;

#[derive(Clone, Copy, Debug, Default)]
pub struct FaultList {
    faults: [Option<Fault>; MAX_FAULTS],
    n: usize,
}

impl FaultList {
    pub fn new(faults: &[Fault]) -> Result<Self> {
        if faults.len() > MAX_FAULTS {
            return Err(Error::config(
                "faults",
                format!(
                    "{} faults scheduled; allowed: at most {MAX_FAULTS}",
                    faults.len()
                ),
            ));
        }
        let mut l = FaultList::default();
        for f in faults {
            l.faults[l.n] = Some(*f);
            l.n += 1;
        }
        Ok(l)
    }

    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    fn active(&self, t: f64) -> impl Iterator<Item = &Fault> {
        self.faults[..self.n]
            .iter()
            .flatten()
            .filter(move |f| t >= f.at)
    }

    /// Corrupt one tick's readings; returns true if the A/D frame is stale.
    pub fn sensors(&self, t: f64, s: &mut Sensors) -> bool {
        let mut stale = false;
        for f in self.active(t) {
            match f.kind {
                Kind::Nan(c) => *c.slot(s) = f64::NAN,
                Kind::Spike {
                    channel,
                    value,
                    until,
                } if t < until => *channel.slot(s) = value,
                Kind::Drift { channel, rate } => *channel.slot(s) += rate * (t - f.at),
                Kind::Stale => stale = true,
                _ => {}
            }
        }
        stale
    }

    pub fn lateness(&self, t: f64) -> f64 {
        self.active(t)
            .map(|f| match f.kind {
                Kind::Late { lateness } => lateness,
                _ => 0.0,
            })
            .fold(0.0, f64::max)
    }

    /// The command with every active runaway added.
    pub fn command(&self, t: f64, v: f64) -> f64 {
        self.active(t).fold(v, |v, f| match f.kind {
            Kind::Command { rate } => v + rate * (t - f.at),
            _ => v,
        })
    }
}

/// One fault as the run configuration schedules it (`{"kind": "drift", "at": 3.0, ...}`),
/// each from its time `at` [s].
#[derive(Debug, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum FaultConfig {
    /// The channel reads NaN.
    Nan(OnChannel),
    /// The channel reads `value` until `until`.
    Spike(SpikeFault),
    /// The channel's reading drifts by `rate` per second.
    Drift(DriftFault),
    /// The A/D delivers no fresh sample.
    Stale(At),
    /// Every tick starts `lateness` seconds late.
    Late(LateFault),
    /// The command gains `rate`·(t − at) [m/s] before the supervisor sees it.
    Command(CommandFault),
}

tagged_enum!(FaultConfig {
    "nan" => Nan(OnChannel),
    "spike" => Spike(SpikeFault),
    "drift" => Drift(DriftFault),
    "stale" => Stale(At),
    "late" => Late(LateFault),
    "command" => Command(CommandFault),
});

#[derive(Debug, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct At {
    pub at: f64,
}

#[derive(Debug, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct OnChannel {
    pub at: f64,
    pub channel: SensorChannel,
}

#[derive(Debug, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SpikeFault {
    pub at: f64,
    pub channel: SensorChannel,
    pub value: f64,
    pub until: f64,
}

#[derive(Debug, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DriftFault {
    pub at: f64,
    pub channel: SensorChannel,
    pub rate: f64,
}

#[derive(Debug, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LateFault {
    pub at: f64,
    pub lateness: f64,
}

#[derive(Debug, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CommandFault {
    pub at: f64,
    pub rate: f64,
}

/// The configured faults split by what they wrap: the hardware and the clock (sensor and
/// timing faults), and the law (command runaways).
pub fn split(faults: &[FaultConfig]) -> Result<(FaultList, FaultList)> {
    let (mut outer, mut command) = (Vec::new(), Vec::new());
    for f in faults {
        let (at, kind) = match f {
            FaultConfig::Nan(c) => (c.at, Kind::Nan(c.channel)),
            FaultConfig::Spike(c) => (
                c.at,
                Kind::Spike {
                    channel: c.channel,
                    value: c.value,
                    until: c.until,
                },
            ),
            FaultConfig::Drift(c) => (
                c.at,
                Kind::Drift {
                    channel: c.channel,
                    rate: c.rate,
                },
            ),
            FaultConfig::Stale(c) => (c.at, Kind::Stale),
            FaultConfig::Late(c) => (
                c.at,
                Kind::Late {
                    lateness: c.lateness,
                },
            ),
            FaultConfig::Command(c) => {
                command.push(Fault {
                    at: c.at,
                    kind: Kind::Command { rate: c.rate },
                });
                continue;
            }
        };
        outer.push(Fault { at, kind });
    }
    Ok((FaultList::new(&outer)?, FaultList::new(&command)?))
}

/// Any hardware, with its readings corrupted by a fault list (and, around a simulation, its
/// plant stepped and its truth reported as the simulation's own).
pub struct FaultyHardware<H: Hardware> {
    pub inner: H,
    faults: FaultList,
    period: f64,
    k: u64,
    last: Sensors,
}

impl<H: Hardware> FaultyHardware<H> {
    pub fn new(inner: H, faults: FaultList, period: f64) -> Self {
        FaultyHardware {
            inner,
            faults,
            period,
            k: 0,
            last: Sensors::default(),
        }
    }
}

impl<H: Hardware> Hardware for FaultyHardware<H> {
    fn configure(&mut self) -> Result<()> {
        self.inner.configure()
    }

    fn activate(&mut self) -> Result<()> {
        self.inner.activate()
    }

    #[inline]
    fn read(&mut self, s: &mut Sensors) -> Result<(), HardwareFault> {
        let r = self.inner.read(s);
        if self.faults.is_empty() {
            return r;
        }
        let t = self.k as f64 * self.period;
        self.k += 1;
        if self.faults.sensors(t, s) && self.last.seq > 0 {
            *s = self.last;
            return r;
        }
        self.last = *s;
        r
    }

    #[inline]
    fn write(&mut self, v_cmd: &Axes) -> Result<(), HardwareFault> {
        self.inner.write(v_cmd)
    }

    fn quick_stop(&mut self) {
        self.inner.quick_stop()
    }

    fn deactivate(&mut self) {
        self.inner.deactivate()
    }

    fn report(&self) -> Option<serde_json::Value> {
        self.inner.report()
    }

    fn live_counters(&self) -> Option<BusCounters> {
        self.inner.live_counters()
    }
}

impl<S: Simulated> Simulated for FaultyHardware<S> {
    #[inline]
    fn advance(&mut self, carriage_speed: f64) {
        self.inner.advance(carriage_speed)
    }

    #[inline]
    fn truth(&self) -> Truth {
        self.inner.truth()
    }
}

/// Any clock, with ticks made late by a fault list.
pub struct FaultyClock<C: Clock> {
    pub inner: C,
    faults: FaultList,
    period: f64,
    k: u64,
}

impl<C: Clock> FaultyClock<C> {
    pub fn new(inner: C, faults: FaultList, period: f64) -> Self {
        FaultyClock {
            inner,
            faults,
            period,
            k: 0,
        }
    }
}

impl<C: Clock> Clock for FaultyClock<C> {
    fn start(&mut self) {
        self.inner.start()
    }

    fn wait_next(&mut self) -> TickTiming {
        let mut tm = self.inner.wait_next();
        if self.faults.is_empty() {
            return tm;
        }
        self.k += 1;
        tm.lateness = tm
            .lateness
            .max(self.faults.lateness(self.k as f64 * self.period));
        tm
    }
}

/// Runaways added to a law's command before the supervisor sees it (supervisor tests): the
/// wrapper that keeps command faults out of the loop and out of the production law.
pub struct FaultyLaw<L: Law> {
    inner: L,
    faults: FaultList,
}

impl<L: Law> FaultyLaw<L> {
    pub fn new(inner: L, faults: FaultList) -> Self {
        FaultyLaw { inner, faults }
    }
}

impl<L: Law> Law for FaultyLaw<L> {
    fn step(&mut self, t: f64, force: &Axes) -> Axes {
        let mut v = self.inner.step(t, force);
        v[0] = self.faults.command(t, v[0]);
        v
    }

    fn settle(&mut self, force: &Axes) {
        self.inner.settle(force);
    }

    fn harvested_power(&self) -> f64 {
        self.inner.harvested_power()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Constant(u64);

    impl Hardware for Constant {
        fn read(&mut self, s: &mut Sensors) -> Result<(), HardwareFault> {
            self.0 += 1;
            *s = Sensors {
                seq: self.0,
                y: 0.01,
                x: 0.0,
                lift_a: 1.0,
                lift_b: 2.0,
                drag: 3.0,
                u: 0.25,
            };
            Ok(())
        }
        fn write(&mut self, _v: &Axes) -> Result<(), HardwareFault> {
            Ok(())
        }
    }

    #[test]
    fn faults_act_on_their_channel_from_their_time_and_several_combine() {
        let faults = FaultList::new(&[
            Fault {
                at: 0.002,
                kind: Kind::Nan(SensorChannel::LIFT_B),
            },
            Fault {
                at: 0.001,
                kind: Kind::Spike {
                    channel: SensorChannel::DRAG,
                    value: 900.0,
                    until: 0.003,
                },
            },
            Fault {
                at: 0.0,
                kind: Kind::Drift {
                    channel: SensorChannel::Y,
                    rate: 1.0,
                },
            },
            Fault {
                at: 0.0,
                kind: Kind::Drift {
                    channel: SensorChannel::Y,
                    rate: 2.0,
                },
            },
            Fault {
                at: 0.004,
                kind: Kind::Stale,
            },
        ])
        .unwrap();
        let mut b = FaultyHardware::new(Constant(0), faults, 1e-3);
        let r: Vec<Sensors> = (0..6)
            .map(|_| {
                let mut s = Sensors::default();
                b.read(&mut s).unwrap();
                s
            })
            .collect();
        assert_eq!(r[0].drag, 3.0);
        assert_eq!(r[1].drag, 900.0);
        assert_eq!(r[3].drag, 3.0);
        assert!(r[1].lift_b.is_finite() && r[2].lift_b.is_nan());
        assert!((r[3].y - (0.01 + 3.0 * 0.003)).abs() < 1e-12);
        assert_eq!((r[4].seq, r[4].y, r[4].drag), (r[3].seq, r[3].y, r[3].drag)); // stale: the last frame
        assert_eq!(r[5].seq, r[3].seq);
        assert_eq!((r[0].lift_a, r[0].u), (1.0, 0.25));
    }

    #[test]
    fn late_ticks_and_command_runaways() {
        let l = FaultList::new(&[
            Fault {
                at: 0.5,
                kind: Kind::Late { lateness: 2e-3 },
            },
            Fault {
                at: 1.0,
                kind: Kind::Command { rate: 3.0 },
            },
        ])
        .unwrap();
        assert_eq!(l.lateness(0.4), 0.0);
        assert_eq!(l.lateness(0.5), 2e-3);
        assert_eq!(l.command(0.9, 0.1), 0.1);
        assert!((l.command(1.5, 0.1) - 1.6).abs() < 1e-12);
        let too_many = vec![
            Fault {
                at: 0.0,
                kind: Kind::Stale
            };
            MAX_FAULTS + 1
        ];
        assert!(FaultList::new(&too_many).is_err());
    }
}
