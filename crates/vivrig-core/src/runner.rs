//! The run as a whole, from its configuration to its outcome: which backend (from the
//! configuration's `backend`), which driver (simulated on the caller's thread or its own, or
//! real time at a priority), the ring between the loop and the drain, the join, the verdict
//! against the configuration's thresholds and a typed outcome. The binding registers this type
//! and nothing more: `Runner::new(config)`, `start`, `fill`/`pop` (the drain), `request_stop`,
//! `live`, `outcome`.
//!
//! Every call takes `&self`: what other threads read while the run goes (its phase, its
//! timing, a stop) goes through `Shared` and never waits; the driver's state sits behind a
//! lock that only start, drain and outcome take.

use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;

use crate::clock::{Clock, SimClock};
use crate::config::RunLaw;
use crate::config::{BackendConfig, EthercatConfig, RunConfig};
use crate::error::{Error, Result};
use crate::faults::{self, FaultyClock, FaultyHardware};
use crate::fluid::Fluid;
use crate::hardware::{Backend, Hardware, Real, Sim};
use crate::rigfree::RigFree;
use crate::ring::{LogRecord, Ring};
use crate::rt::{RtClock, RtGrant};
use crate::run::outcome::OutcomeRecord;
use crate::run::{
    spawn_realtime, spawn_simulated, ClockKind, DriverConfig, LiveTiming, Outcome, Phase, Run,
    Shared, Stepper, VerdictThresholds,
};
use crate::twin::Twin;
use crate::SosCascade;

/// Opens the hardware a backend section names. The crates that drive hardware provide it
/// (`vivrig-ethercat`); the core knows only the interface.
pub trait HardwareOpener {
    /// The EtherCAT rig described by `cfg`, not yet brought up (`Hardware::configure` does
    /// that), for a loop at `period` [s] whose thread runs at `priority`.
    fn ethercat(
        &self,
        cfg: &EthercatConfig,
        period: f64,
        priority: i32,
    ) -> Result<Box<dyn Hardware + Send>>;
}

/// For builds and tests with no hardware: every hardware backend is refused by name.
pub struct NoHardware;

impl HardwareOpener for NoHardware {
    fn ethercat(&self, cfg: &EthercatConfig, _: f64, _: i32) -> Result<Box<dyn Hardware + Send>> {
        Err(Error::config(
            "backend.kind",
            format!(
                "'ethercat' (on {}) needs a build with the EtherCAT MainDevice",
                cfg.interface
            ),
        ))
    }
}

type TwinHw = FaultyHardware<Twin<Fluid>>;
type LoopRun<B, C> = Run<B, FaultyClock<C>, RunLaw>;

/// The runs a configuration builds, one type each, so that a chunk of ticks is stepped
/// without a virtual call.
enum AnyRun {
    Twin(LoopRun<Sim<TwinHw>, SimClock>),
    TwinRealtime(LoopRun<Sim<TwinHw>, RtClock>),
    Hardware(LoopRun<Real<FaultyHardware<Box<dyn Hardware + Send>>>, RtClock>),
    RigFree(RigFree),
}

/// `$body` with `$r` bound to the run inside any variant.
macro_rules! with_run {
    ($run:expr, $r:ident => $body:expr) => {
        match $run {
            AnyRun::Twin($r) => $body,
            AnyRun::TwinRealtime($r) => $body,
            AnyRun::Hardware($r) => $body,
            AnyRun::RigFree($r) => $body,
        }
    };
}

enum State {
    /// Built, not started.
    Ready(Box<AnyRun>),
    /// Simulated time on the caller's thread: each drain steps it.
    Inline(Box<AnyRun>),
    Thread(JoinHandle<Outcome>),
    Realtime(JoinHandle<(Outcome, RtGrant)>),
    Finished(Box<Outcome>),
    /// Between two of the above, or after the run's thread panicked.
    Taken,
}

pub struct Runner {
    ring: Arc<Ring>,
    shared: Arc<Shared>,
    driver: DriverConfig,
    priority: i32,
    thresholds: VerdictThresholds,
    backend: &'static str,
    state: Mutex<State>,
}

fn loop_run<B: Backend, C: Clock>(
    cfg: &RunConfig,
    backend: impl FnOnce(faults::FaultList) -> B,
    clock: C,
    shared: &Arc<Shared>,
) -> Result<LoopRun<B, C>> {
    let (outer, command) = faults::split(&cfg.faults)?;
    let law = cfg.law.build(&cfg.mode, cfg.period, command)?;
    let soft = SosCascade::new(&cfg.soft_filter_sos)
        .map_err(|e| Error::config("run configuration: soft_filter_sos", e.to_string()))?;
    let clock = FaultyClock::new(clock, outer, cfg.period);
    Ok(Run::new(
        backend(outer),
        clock,
        law,
        soft,
        cfg.spec(),
        [cfg.y_cmd0, cfg.x_cmd0],
    )
    .sharing(shared.clone()))
}

impl Runner {
    /// The run `cfg` configures, built and checked; hardware it names comes from `hardware`.
    /// Nothing moves and no bus is touched until `start`.
    pub fn new(cfg: RunConfig, hardware: &dyn HardwareOpener) -> Result<Self> {
        cfg.check()?;
        let shared = Arc::new(Shared::default());
        // a rig's time passes by itself: on hardware the run is in real time whatever is named
        let driver = match cfg.backend {
            BackendConfig::Ethercat(_) => DriverConfig::Realtime,
            _ => cfg.driver,
        };
        let run = match (&cfg.backend, driver) {
            (BackendConfig::Twin(t), driver) => {
                let twin = t
                    .build(cfg.period, cfg.law.inline.is_some())
                    .map_err(|e| e.at("run configuration: backend"))?;
                let hw = |f| Sim(FaultyHardware::new(twin, f, cfg.period));
                if driver == DriverConfig::Realtime {
                    AnyRun::TwinRealtime(loop_run(&cfg, hw, RtClock::new(cfg.period), &shared)?)
                } else {
                    AnyRun::Twin(loop_run(&cfg, hw, SimClock, &shared)?)
                }
            }
            (BackendConfig::Ethercat(e), _) => {
                let bus = hardware.ethercat(e, cfg.period, cfg.priority)?;
                let hw = |f| Real(FaultyHardware::new(bus, f, cfg.period));
                AnyRun::Hardware(loop_run(&cfg, hw, RtClock::new(cfg.period), &shared)?)
            }
            (BackendConfig::RigFree(_), DriverConfig::Realtime) => {
                return Err(Error::config(
                    "run configuration: driver",
                    "a rig-free run has no rig to run in real time; allowed: inline, thread",
                ))
            }
            (BackendConfig::RigFree(r), _) => AnyRun::RigFree(RigFree::new(
                r,
                &cfg.law.structure,
                cfg.law.prewarp,
                cfg.duration,
                cfg.log_period,
                cfg.carriage.profile(),
                shared.clone(),
            )?),
        };
        Ok(Runner {
            ring: Arc::new(Ring::new(cfg.ring_capacity)),
            shared,
            driver,
            priority: cfg.priority,
            thresholds: cfg.verdict,
            backend: cfg.backend.name(),
            state: Mutex::new(State::Ready(Box::new(run))),
        })
    }

    fn state(&self) -> MutexGuard<'_, State> {
        // a panic while it was held left a state still whole (each change is one assignment)
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Bring the backend up (on the caller's thread: a bus's errors come back here) and start
    /// the driver. A refusal leaves the run faulted, with its reason in the outcome.
    pub fn start(&self) -> Result<()> {
        let mut st = self.state();
        if !matches!(*st, State::Ready(_)) {
            return Err(Error::Lifecycle(
                "start: the run has already started".into(),
            ));
        }
        let State::Ready(mut run) = std::mem::replace(&mut *st, State::Taken) else {
            unreachable!("matched just above")
        };
        if let Err(e) = with_run!(&mut *run, r => r.configure()) {
            *st = State::Finished(Box::new(with_run!(&*run, r => r.outcome(&self.ring))));
            return Err(e);
        }
        let ring = self.ring.clone();
        *st = match (self.driver, *run) {
            (DriverConfig::Inline, mut run) => {
                // a refusal leaves the run faulted with its reason, reported in `outcome`
                let _ = with_run!(&mut run, r => r.enable());
                State::Inline(Box::new(run))
            }
            (DriverConfig::Thread, run) => {
                State::Thread(with_run!(run, r => spawn_simulated(r, ring))?)
            }
            (DriverConfig::Realtime, run) => {
                State::Realtime(with_run!(run, r => spawn_realtime(r, ring, self.priority))?)
            }
        };
        Ok(())
    }

    /// The drain's first half: how many records wait, at most `max` (inline, the run is
    /// stepped until that many wait or it ends).
    pub fn fill(&self, max: usize) -> usize {
        let mut st = self.state();
        if let State::Inline(run) = &mut *st {
            let more = with_run!(&mut **run, r => r.run_chunk(&self.ring, max));
            if !more {
                let out = with_run!(&**run, r => r.outcome(&self.ring));
                *st = State::Finished(Box::new(out));
            }
        }
        self.ring.len().min(max)
    }

    /// The drain's second half: move records into `out` (whole records, row by row in the
    /// channel table's order); returns how many. The ring has one consumer: the drain.
    pub fn pop(&self, out: &mut [f64]) -> usize {
        self.ring.pop_values(out)
    }

    /// Values in one record.
    pub const FIELDS: usize = LogRecord::FIELDS;

    pub fn is_done(&self) -> bool {
        match &*self.state() {
            State::Finished(_) => true,
            State::Thread(h) => h.is_finished(),
            State::Realtime(h) => h.is_finished(),
            State::Ready(_) | State::Inline(_) | State::Taken => false,
        }
    }

    /// How time passes in this run.
    pub fn clock(&self) -> ClockKind {
        match self.driver {
            DriverConfig::Realtime => ClockKind::Realtime,
            _ => ClockKind::Simulated,
        }
    }

    /// The backend it runs on: twin, rig_free or ethercat.
    pub fn backend(&self) -> &'static str {
        self.backend
    }

    /// The run's phase now (docs/runtime.md, "Lifecycle").
    pub fn phase(&self) -> Phase {
        self.shared.phase()
    }

    /// Ask for a controlled stop; the supervisor plans it on the next tick.
    pub fn request_stop(&self) {
        self.shared.request_stop();
    }

    /// Ask for an e-stop: command zero at once, through the supervisor.
    pub fn request_estop(&self) {
        self.shared.request_estop();
    }

    /// The loop's timing so far, as it last published it (every 256 ticks).
    pub fn live(&self) -> LiveTiming {
        self.shared.live_timing()
    }

    /// The run's outcome, judged, once it is done (joining its thread).
    pub fn outcome(&self) -> Result<OutcomeRecord> {
        let mut st = self.state();
        let (mut out, grant) = match std::mem::replace(&mut *st, State::Taken) {
            State::Thread(h) => (h.join().map_err(|_| panicked())?, None),
            State::Realtime(h) => {
                let (o, g) = h.join().map_err(|_| panicked())?;
                (o, Some(g))
            }
            State::Finished(o) => (*o, None),
            other => {
                *st = other;
                return Err(Error::Lifecycle("outcome: the run has not finished".into()));
            }
        };
        if let Some(g) = grant {
            out.grant = Some(g);
        }
        out.backend = self.backend;
        out.clock = self.clock();
        let record = out.record(&self.thresholds);
        *st = State::Finished(Box::new(out));
        Ok(record)
    }
}

fn panicked() -> Error {
    Error::Lifecycle("the run's thread panicked".into())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::tests::minimal;
    use crate::run::Verdict;

    fn runner(change: impl FnOnce(&mut serde_json::Value)) -> Result<Runner> {
        let mut v = minimal();
        v["faults"] = serde_json::json!([]);
        change(&mut v);
        Runner::new(RunConfig::from_value(v)?, &NoHardware)
    }

    /// Every record a runner gives, drained as Python drains it: done is asked before the
    /// last drain, so that nothing logged after an empty drain is left behind.
    fn drain_all(r: &Runner) -> Vec<f64> {
        let mut all = Vec::new();
        loop {
            let done = r.is_done();
            let n = r.fill(512);
            let mut buf = vec![0.0; n * Runner::FIELDS];
            assert_eq!(r.pop(&mut buf), n);
            all.extend(buf);
            if n == 0 && done {
                return all;
            }
        }
    }

    #[test]
    fn a_run_goes_from_its_configuration_to_a_judged_outcome_on_either_simulated_driver() {
        let inline = runner(|_| {}).unwrap();
        assert!(inline.outcome().is_err(), "no outcome before the run");
        inline.start().unwrap();
        assert!(matches!(inline.start(), Err(Error::Lifecycle(_))));
        let a = drain_all(&inline);
        let out = inline.outcome().unwrap();
        assert_eq!(
            (out.ticks, out.verdict, out.phase),
            (1001, Verdict::Valid, "stopped")
        );
        assert_eq!((out.backend, out.clock), ("twin", ClockKind::Simulated));
        assert_eq!(a.len(), 401 * Runner::FIELDS, "1 s at 400 Hz");
        // the same run on a thread of its own gives the same records, bit for bit
        let thread = runner(|v| v["driver"] = "thread".into()).unwrap();
        thread.start().unwrap();
        let b = drain_all(&thread);
        let first = a
            .iter()
            .zip(&b)
            .position(|(x, y)| x.to_bits() != y.to_bits());
        assert!(
            a.len() == b.len() && first.is_none(),
            "{} vs {} values, first differing {first:?}",
            a.len(),
            b.len()
        );
        assert_eq!(thread.outcome().unwrap().ticks, 1001);
    }

    #[test]
    fn a_rig_free_run_is_a_run_of_its_own_kind() {
        let r = runner(|v| {
            v["backend"] = serde_json::json!({"kind": "rig_free", "step": 1e-4, "added_mass": 0.5,
                                               "y0": 0.01, "fluid": {"kind": "air"}});
        })
        .unwrap();
        r.start().unwrap();
        let recs = drain_all(&r);
        let out = r.outcome().unwrap();
        assert_eq!(
            (out.backend, out.verdict, out.step_s),
            ("rig_free", Verdict::Valid, Some(1e-4))
        );
        assert_eq!(out.ticks, 10_001);
        assert_eq!(recs.len(), 401 * Runner::FIELDS);
        assert_eq!(
            recs[crate::channels::idx::Y],
            0.01,
            "it starts where it was put"
        );
        let rt = runner(|v| {
            v["driver"] = "realtime".into();
            v["backend"] = serde_json::json!({"kind": "rig_free", "step": 1e-4, "added_mass": 0.0,
                                               "y0": 0.0, "fluid": {"kind": "air"}});
        });
        assert!(rt
            .err()
            .unwrap()
            .to_string()
            .contains("no rig to run in real time"));
    }

    #[test]
    fn hardware_comes_from_the_opener_and_a_build_without_one_refuses_it_by_name() {
        let e = runner(|v| {
            v["backend"] = serde_json::json!({"kind": "ethercat", "interface": "eth9",
                "drive": {"position": 0, "vendor": 1, "product": 2},
                "analog": {"position": 1, "vendor": 1, "product": 3},
                "scaling": {"counts_per_metre": 1e6, "velocity_counts_per_metre_per_second": 1e6,
                            "channels": ["lift_a", "lift_b", "drag", "u"],
                            "volts_per_unit": [0.02, 0.02, 0.02, 2.0]},
                "max_velocity": 1.5, "quick_stop_decel": 60.0, "watchdog": 0.1, "wkc_limit": 3,
                "frame_timeout": 0.002, "following_window": 0.005, "delay": 0.0045,
                "lockstep": false, "distributed_clocks": true});
        })
        .err()
        .unwrap();
        assert!(
            e.to_string()
                .contains("'ethercat' (on eth9) needs a build with the EtherCAT"),
            "{e}"
        );
    }
}
