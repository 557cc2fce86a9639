//! A run: the fixed-rate loop with the lifecycle a hardware backend needs, the same for
//! simulated and wall-clock time and for any backend and clock. One room per job:
//!
//! - `phase`: the lifecycle's phases and the changes it allows
//! - `excitation`: the modes, their trajectories and envelopes, the carriage
//! - `publish`: what other threads see of a running loop (phase, stop request, timing)
//! - `outcome`: the statistics, the verdict and the outcome document
//! - `drivers`: simulated time (inline or on a thread) and real time
//!
//! Lifecycle (docs/runtime.md): `Configured` → `enable` (arms the drive) → `Enabled` →
//! first tick → `Running` → a controlled stop (`Stopping`) or an e-stop (`EStopped`) →
//! `Stopped`; or `Faulted` with a reason, when the drive refuses to arm or reports a fault.
//! Every change is recorded (time, from, to, why) and published to other threads.
//!
//! Each tick: read the sensors, form the force on each axis (load cells plus any software
//! force), step the control law (`law.rs`), let the supervisor check and possibly override
//! the command, write it, log, and let the period pass.

pub mod drivers;
pub mod excitation;
pub mod outcome;
pub mod phase;
pub mod publish;

use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Instant;

pub use drivers::{spawn_realtime, spawn_simulated, DriverConfig, Stepper};
pub use excitation::{
    envelope, envelope_integral, CarriageConfig, Mode, Prescribed, SpeedProfile, Trajectory,
};
pub use outcome::{ClockKind, Outcome, Stats, Verdict, VerdictThresholds};
pub use phase::{Phase, Transition, MAX_TRANSITIONS};
pub use publish::{LiveTiming, Shared, LIVE_EVERY};

use crate::channels::{idx, Sensors};
use crate::clock::{Clock, TickTiming};
use crate::error::{Error, Result};
use crate::hardware::{Backend, Hardware};
use crate::law::Law;
use crate::lti::SosCascade;
use crate::ring::{LogRecord, Ring};
use crate::supervision::Supervision;
use crate::supervisor::{Event, Limits, State, Trip};
use crate::Axes;

#[derive(Clone, Copy, Debug)]
pub struct RunSpec {
    pub period: f64,
    pub duration: f64,
    pub log_period: f64,
    pub mode: Mode,
    pub profile: SpeedProfile,
    pub limits: Limits,
    /// The in-line axis's limits: a two-axis run; None for cross-flow only.
    pub inline_limits: Option<Limits>,
    /// Time the loop keeps logging after a trip has stopped the motion [s].
    pub after_stop: f64,
    /// Measure compute time on every n-th tick (1 in real time).
    pub time_every: u64,
}

/// A run of the control law `L` on backend `B` with clock `C`. `L` is a type parameter so
/// that a known law is stepped inline; `Box<dyn Law>` takes any other.
pub struct Run<B: Backend, C: Clock, L: Law = Box<dyn Law>> {
    pub backend: B,
    /// The last sample read: a hardware fault keeps what it could still read.
    sensors: Sensors,
    pub clock: C,
    law: L,
    soft_filter: SosCascade,
    sup: Supervision,
    spec: RunSpec,
    k: u64,
    y_cmd: Axes,
    // this tick's record and the last one (for interpolation onto the log grid), in turn, so
    // that neither is copied
    recs: [LogRecord; 2],
    cur: usize,
    next_log: u64,
    stop_at: Option<f64>,
    done: bool,
    phase: Phase,
    transitions: [Option<Transition>; MAX_TRANSITIONS],
    n_transitions: usize,
    shared: Arc<Shared>,
    fault: Option<String>,
    pub stats: Stats,
}

impl<B: Backend, C: Clock, L: Law> Run<B, C, L> {
    /// A configured run. `law` is the controller (already at rest where the run starts);
    /// `y_cmd0` is where the drive's integrated command starts on each axis.
    pub fn new(
        backend: B,
        clock: C,
        law: L,
        soft_filter: SosCascade,
        spec: RunSpec,
        y_cmd0: Axes,
    ) -> Self {
        Run {
            backend,
            sensors: Sensors::default(),
            clock,
            law,
            soft_filter,
            sup: Supervision::new(spec.limits, spec.inline_limits, spec.period, y_cmd0),
            spec,
            k: 0,
            y_cmd: y_cmd0,
            recs: [LogRecord::default(); 2],
            cur: 0,
            next_log: 0,
            stop_at: None,
            done: false,
            phase: Phase::Configured,
            transitions: [None; MAX_TRANSITIONS],
            n_transitions: 0,
            shared: Arc::new(Shared::default()),
            fault: None,
            stats: Stats::default(),
        }
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    pub fn shared(&self) -> Arc<Shared> {
        self.shared.clone()
    }

    /// This run, publishing through `shared` instead of a handle of its own: a caller that
    /// handed out `shared` before the run was built (to a live view, to a stop button) keeps
    /// reading this run through it, and a stop asked meanwhile stops it on its first tick.
    pub fn sharing(mut self, shared: Arc<Shared>) -> Self {
        shared.set_phase(self.phase);
        self.shared = shared;
        self
    }

    pub fn transitions(&self) -> impl Iterator<Item = &Transition> {
        self.transitions[..self.n_transitions].iter().flatten()
    }

    fn go(&mut self, to: Phase, why: &'static str) {
        if self.phase == to || !self.phase.allows(to) {
            return;
        }
        if self.n_transitions < MAX_TRANSITIONS {
            self.transitions[self.n_transitions] = Some(Transition {
                t: self.k as f64 * self.spec.period,
                from: self.phase,
                to,
                why,
            });
            self.n_transitions += 1;
        }
        self.phase = to;
        self.shared.set_phase(to);
    }

    /// Bring the backend up (`Hardware::configure`: a bus to OP). A refusal leaves the run
    /// faulted with its reason.
    pub fn configure(&mut self) -> Result<()> {
        if self.phase != Phase::Configured {
            return Err(Error::Lifecycle(format!(
                "configure: the run is {}, not configured",
                self.phase.name()
            )));
        }
        self.backend.hw().configure().inspect_err(|why| {
            self.go(Phase::Faulted, "the backend could not be configured");
            self.fault = Some(why.to_string());
            self.done = true;
        })
    }

    /// Arm the backend and start the clock. A backend that refuses leaves the run faulted,
    /// with its reason, and nothing moves.
    pub fn enable(&mut self) -> Result<()> {
        if self.phase != Phase::Configured {
            return Err(Error::Lifecycle(format!(
                "enable: the run is {}, not configured",
                self.phase.name()
            )));
        }
        if let Err(why) = self.backend.hw().activate() {
            self.go(Phase::Faulted, "the backend refused to enable");
            self.fault = Some(why.to_string());
            self.done = true;
            return Err(why);
        }
        self.clock.start();
        self.go(Phase::Enabled, "drive armed");
        Ok(())
    }

    /// One control period. Returns false once the run is over (or was never enabled).
    pub fn tick(&mut self, ring: &Ring) -> bool {
        if self.done
            || !matches!(
                self.phase,
                Phase::Enabled | Phase::Running | Phase::Stopping | Phase::EStopped
            )
        {
            return false;
        }
        self.go(Phase::Running, "first tick");
        let (period, mode, time_every) = (self.spec.period, self.spec.mode, self.spec.time_every);
        let timing = if self.k == 0 {
            TickTiming::default()
        } else {
            self.clock.wait_next()
        };
        let t = self.k as f64 * period;
        let measure = self.k.is_multiple_of(time_every);
        let start = if measure { Some(Instant::now()) } else { None };

        let read = self.backend.hw().read(&mut self.sensors);
        let s = self.sensors;
        if self.k == 0 && read.is_ok() {
            // the slide is where it is (a rig's last run left it there): the following
            // error counts from its first reading, not from the configured start
            self.sup.start_at(&s);
            for (i, y) in self.y_cmd.iter_mut().enumerate().take(self.sup.axes()) {
                if s.position(i).is_finite() {
                    *y = s.position(i);
                }
            }
        }
        let ex = mode.excitation(t, &mut self.soft_filter);
        let lift = s.lift_a + s.lift_b;
        // in forced mode the law is the prescribed trajectory (`Prescribed`), blind to force
        let proposed = self
            .law
            .step(t, &[lift + ex.f_filtered + ex.hold[0], s.drag + ex.hold[1]]);
        if self.shared.stop.load(Ordering::Relaxed) && self.sup.tripped().is_none() {
            self.sup.request(t, Trip::Requested, 0.0);
        }
        if self.shared.estop.load(Ordering::Relaxed) && self.sup.state() != State::EStopped {
            self.sup.halt(t, Trip::Requested, 1.0);
        }
        if let Err(fault) = read {
            self.hardware_fault(t, fault);
        }
        // the speed the carriage was given over the last period, which is what it reads now
        let u_plan = self.spec.profile.at(t - period);
        // an axis the run does not move gets 0 from the supervision
        let v = self.sup.check(t, &s, &timing, &proposed, u_plan);
        if let Err(fault) = self.backend.hw().write(&v) {
            self.hardware_fault(t, fault);
        }
        for (y, v) in self.y_cmd.iter_mut().zip(v) {
            *y += v * period;
        }
        self.follow_supervisor();

        let truth = self.backend.truth().unwrap_or_default();
        let r = &mut self.recs[self.cur].0;
        r[idx::T] = t;
        s.log(r);
        truth.log(r);
        r[idx::Y_CMD] = self.y_cmd[0];
        r[idx::V_CMD] = v[0];
        r[idx::X_CMD] = self.y_cmd[1];
        r[idx::VX_CMD] = v[1];
        r[idx::LIFT] = lift;
        r[idx::F_EXT] = ex.f_ext;
        r[idx::F_EXT_FILTERED] = ex.f_filtered;
        r[idx::STATE] = self.phase as u8 as f64;
        r[idx::P_HARVEST] = self.law.harvested_power();
        self.log(ring, t);

        if let Some(st) = start {
            let c = st.elapsed().as_secs_f64();
            self.stats.compute.record(c);
            if c > period {
                self.stats.overruns += 1;
            }
        }
        if self.k > 0 {
            self.stats.lateness.record(timing.lateness);
            self.stats.period_error.record(timing.period_error);
            if timing.lateness > period {
                self.stats.overruns += 1;
            }
        }
        self.stats.ticks += 1;
        self.stats.missed_deadlines = self.sup.missed_total();
        if self.stats.ticks.is_multiple_of(LIVE_EVERY) {
            self.shared
                .publish(&self.stats, self.backend.hw_ref().live_counters());
        }

        self.backend.pass(self.spec.profile.at(t));
        self.k += 1;
        let t_next = self.k as f64 * period;
        if self.sup.stopped() && self.stop_at.is_none() {
            self.stop_at = Some(t_next);
        }
        // a run never ends in the middle of a stop: the supervisor finishes it first
        let stopping = self.sup.tripped().is_some() && !self.sup.stopped();
        let after = self
            .stop_at
            .is_some_and(|ts| t_next >= ts + self.spec.after_stop);
        if (t_next > self.spec.duration + 1e-12 && !stopping && self.stop_at.is_none()) || after {
            self.finish();
        }
        !self.done
    }

    /// The hardware failed this tick: the first fault is kept and e-stops the run.
    #[cold]
    fn hardware_fault(&mut self, t: f64, fault: crate::hardware::HardwareFault) {
        if self.fault.is_none() {
            self.fault = Some(fault.to_string());
            self.sup.request(t, Trip::BackendFault, 0.0);
        }
    }

    fn follow_supervisor(&mut self) {
        match self.sup.state() {
            State::Running => {}
            State::Stopping | State::EmergencyBraking => {
                let why = self.sup.tripped().map_or("stop", |(c, _, _)| c.name());
                self.go(Phase::Stopping, why);
            }
            State::EStopped => {
                if self.phase != Phase::EStopped {
                    self.backend.hw().quick_stop();
                }
                let why = self
                    .sup
                    .events()
                    .last()
                    .map_or("e-stop", |e| e.cause.name());
                self.go(Phase::EStopped, why);
            }
            State::Stopped => self.go(Phase::Stopping, "stopped within one tick"),
        }
    }

    fn finish(&mut self) {
        self.done = true;
        self.shared
            .publish(&self.stats, self.backend.hw_ref().live_counters());
        self.backend.hw().deactivate();
        if self.fault.is_some() {
            self.go(Phase::Faulted, "backend fault");
        } else if self.sup.tripped().is_some() {
            self.go(Phase::Stopped, "the stop is complete");
        } else {
            self.go(Phase::Stopped, "run complete");
        }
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
            ring.push_with(|out| {
                match prev {
                    Some(p) if tl < t - 1e-12 => {
                        LogRecord::lerp_into(out, p, rec, (tl - p.t()) / (t - p.t()))
                    }
                    _ => *out = *rec,
                }
                out.0[idx::T] = tl;
                // a phase is a code, not a quantity: the sample takes the tick's own; and the
                // lift is the sum of the two cells as logged, exactly
                out.0[idx::STATE] = rec.0[idx::STATE];
                out.0[idx::LIFT] = out.0[idx::LIFT_A] + out.0[idx::LIFT_B];
            });
            self.next_log += 1;
        }
        self.cur = 1 - self.cur;
    }

    pub fn outcome(&self, ring: &Ring) -> Outcome {
        Outcome {
            stats: self.stats.clone(),
            trip: self.sup.tripped(),
            events: {
                let mut e: Vec<Event> = self.sup.events().copied().collect();
                // in time order; at one tick, a trip before the other axis's stop it caused
                let peer = |e: &Event| e.cause == Trip::OtherAxis;
                e.sort_by(|a, b| a.t.total_cmp(&b.t).then(peer(a).cmp(&peer(b))));
                e
            },
            supervisor: self.sup.state(),
            dropped: ring.dropped(),
            sim_time: self.k as f64 * self.spec.period,
            phase: self.phase,
            transitions: self.transitions().copied().collect(),
            fault: self.fault.clone(),
            bus: self.backend.hw_ref().report(),
            clock: ClockKind::Simulated,
            grant: None,
            backend: "twin",
            step: None,
            wall: 0.0,
        }
    }
}

impl<B, C, L> Stepper for Run<B, C, L>
where
    B: Backend + Send,
    C: Clock + Send,
    L: Law,
{
    fn configure(&mut self) -> Result<()> {
        Run::configure(self)
    }

    fn enable(&mut self) -> Result<()> {
        Run::enable(self)
    }

    #[inline]
    fn tick(&mut self, ring: &Ring) -> bool {
        Run::tick(self, ring)
    }

    fn phase(&self) -> Phase {
        self.phase
    }

    fn outcome(&self, ring: &Ring) -> Outcome {
        Run::outcome(self, ring)
    }

    fn time_every_tick(&mut self) {
        self.spec.time_every = 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::channels::Truth;
    use crate::clock::SimClock;
    use crate::faults::{FaultList, FaultyHardware};
    use crate::hardware::{FaultKind, HardwareFault, Sim, Simulated};
    use crate::law::{Compensation, Controller};
    use crate::structure::Linear;

    /// A rigid drive that moves exactly as commanded, one period late, with a load cell
    /// reading a constant force: enough to exercise the lifecycle without the twin.
    struct Drive {
        y: f64,
        v: f64,
        seq: u64,
        force: f64,
        refuse: bool,
        fault_at: Option<u64>,
        enabled: bool,
        disabled: bool,
    }

    impl Drive {
        fn new(force: f64) -> Self {
            Drive {
                y: 0.0,
                v: 0.0,
                seq: 0,
                force,
                refuse: false,
                fault_at: None,
                enabled: false,
                disabled: false,
            }
        }
    }

    impl Hardware for Drive {
        fn activate(&mut self) -> Result<()> {
            if self.refuse {
                return Err(Error::Hardware(HardwareFault::with_code(
                    FaultKind::Refused,
                    0x7500,
                )));
            }
            self.enabled = true;
            Ok(())
        }
        fn deactivate(&mut self) {
            self.disabled = true;
        }
        fn read(&mut self, s: &mut Sensors) -> Result<(), HardwareFault> {
            self.seq += 1;
            *s = Sensors {
                seq: self.seq,
                y: self.y,
                lift_a: self.force,
                ..Default::default()
            };
            match self.fault_at {
                Some(k) if self.seq >= k => Err(HardwareFault::with_code(FaultKind::Drive, 0x2310)),
                _ => Ok(()),
            }
        }
        fn write(&mut self, v: &Axes) -> Result<(), HardwareFault> {
            self.v = v[0];
            Ok(())
        }
    }

    impl Simulated for Drive {
        fn advance(&mut self, _u: f64) {
            self.y += self.v * 1e-3;
        }
        fn truth(&self) -> Truth {
            Truth::default()
        }
    }

    fn limits() -> Limits {
        Limits {
            soft_travel: 0.25,
            hard_travel: 0.3,
            max_velocity: 1.5,
            max_accel: 30.0,
            emergency_decel: 60.0,
            max_force: 400.0,
            max_speed_error: 0.05,
            deadline_tolerance: 5e-4,
            max_missed: 20,
            max_stale: 10,
            // the runaways here drift the encoder; the following error is tested on its own
            max_following_error: 1.0,
            stop_time: 0.25,
            lag: 3e-3,
        }
    }

    fn spec(mode: Mode, duration: f64) -> RunSpec {
        RunSpec {
            period: 1e-3,
            duration,
            log_period: 2.5e-3,
            mode,
            profile: SpeedProfile::still(),
            limits: limits(),
            inline_limits: None,
            after_stop: 0.1,
            time_every: 64,
        }
    }

    fn law(m: f64, k: f64) -> Box<dyn Law> {
        let s = Linear::new(m, 2.0 * 0.01 * (k / m).sqrt() * m, k, 1e-3, (k / m).sqrt()).unwrap();
        Box::new(Controller::new(s, vec![Compensation::identity()]).unwrap())
    }

    /// A run of `law` on `backend` in simulated time, in `mode` for `duration` seconds.
    fn sim<H: Simulated>(
        backend: H,
        law: Box<dyn Law>,
        mode: Mode,
        duration: f64,
        y0: f64,
    ) -> Run<Sim<H>, SimClock> {
        Run::new(
            Sim(backend),
            SimClock,
            law,
            SosCascade::new(&[]).unwrap(),
            spec(mode, duration),
            [y0, 0.0],
        )
    }

    fn phases<B: Backend, C: Clock, L: Law>(r: &Run<B, C, L>) -> Vec<Phase> {
        let mut p = vec![Phase::Configured];
        p.extend(r.transitions().map(|t| t.to));
        p
    }

    #[test]
    fn a_run_goes_configured_enabled_running_stopped() {
        let ring = Ring::new(1 << 14);
        let mut r = sim(Drive::new(1.0), law(10.0, 250.0), Mode::Free, 1.0, 0.0);
        assert!(!r.tick(&ring), "a run that is not enabled does not tick");
        r.enable().unwrap();
        assert!(r.backend.0.enabled);
        while r.tick(&ring) {}
        use Phase::*;
        assert_eq!(phases(&r), vec![Configured, Enabled, Running, Stopped]);
        assert!(r.backend.0.disabled);
        assert_eq!(r.shared().phase(), Stopped);
        // the state channel logs the phase of every sample
        let mut buf = vec![LogRecord::default(); 1000];
        let n = ring.pop_into(&mut buf);
        assert_eq!(n, 401);
        assert!(buf[..n - 1]
            .iter()
            .all(|s| s.0[idx::STATE] == Running as u8 as f64));
        // a constant force F on the spring K: the structure moves towards F/K
        assert!(r.backend.0.y > 0.0 && r.backend.0.y < 2.0 / 250.0);
        assert!(
            r.enable().is_err(),
            "a finished run cannot be enabled again"
        );
    }

    #[test]
    fn the_loops_timing_is_published_while_it_runs_and_at_the_end() {
        let ring = Ring::new(1 << 14);
        let mut r = sim(Drive::new(1.0), law(10.0, 250.0), Mode::Free, 1.0, 0.0);
        let shared = r.shared();
        r.enable().unwrap();
        for _ in 0..600 {
            r.tick(&ring);
        }
        let mid = shared.live_timing();
        // published every LIVE_EVERY ticks: after 600 ticks, the 512th's figures
        assert_eq!(mid.ticks, 2 * LIVE_EVERY);
        assert!(mid.compute_p50 > 0.0 && mid.compute_p99 >= mid.compute_p50);
        while r.tick(&ring) {}
        let end = shared.live_timing();
        let out = r.outcome(&ring);
        assert_eq!(end.ticks, out.stats.ticks);
        assert_eq!(end.overruns, out.stats.overruns);
        assert_eq!(end.compute_p99, out.stats.compute.quantile(0.99));
    }

    #[test]
    fn a_drive_that_refuses_to_arm_faults_the_run_without_motion() {
        let ring = Ring::new(64);
        let mut d = Drive::new(1.0);
        d.refuse = true;
        let mut r = sim(d, law(10.0, 250.0), Mode::Free, 1.0, 0.0);
        let err = r.enable().unwrap_err();
        assert!(err.to_string().contains("0x7500"), "{err}");
        assert!(!r.tick(&ring));
        assert_eq!(r.phase(), Phase::Faulted);
        assert_eq!(
            r.outcome(&ring).fault.as_deref(),
            Some("the drive refused its device control (statusword 0x7500)")
        );
        assert_eq!((r.backend.0.y, ring.len()), (0.0, 0));
    }

    #[test]
    fn a_run_built_sharing_a_handle_answers_to_it_and_publishes_through_it() {
        let ring = Ring::new(1 << 16);
        let first = sim(Drive::new(20.0), law(10.0, 250.0), Mode::Free, 10.0, 0.0);
        let handle = first.shared();
        handle.request_stop(); // asked before the run that goes was built
        let mut r =
            sim(Drive::new(20.0), law(10.0, 250.0), Mode::Free, 10.0, 0.0).sharing(handle.clone());
        r.enable().unwrap();
        while r.tick(&ring) {}
        let out = r.outcome(&ring);
        assert_eq!(out.trip.map(|t| (t.0, t.1)), Some((Trip::Requested, 0.0)));
        assert_eq!(handle.phase(), Phase::Stopped);
        assert_eq!(handle.live_timing().ticks, out.stats.ticks);
    }

    #[test]
    fn a_requested_stop_is_a_controlled_stop_that_ends_stopped() {
        let ring = Ring::new(1 << 16);
        let mut r = sim(Drive::new(20.0), law(10.0, 250.0), Mode::Free, 10.0, 0.0);
        r.enable().unwrap();
        let shared = r.shared();
        for _ in 0..500 {
            r.tick(&ring);
        }
        shared.request_stop();
        while r.tick(&ring) {}
        use Phase::*;
        assert_eq!(
            phases(&r),
            vec![Configured, Enabled, Running, Stopping, Stopped]
        );
        let out = r.outcome(&ring);
        assert_eq!(out.trip.map(|t| t.0), Some(Trip::Requested));
        assert!(
            out.sim_time < 1.0,
            "the stop ends the run early: {}",
            out.sim_time
        );
        assert_eq!(r.transitions().nth(2).unwrap().why, "stop requested");
    }

    #[test]
    fn an_e_stop_request_during_a_controlled_stop_commands_zero_at_once() {
        let ring = Ring::new(1 << 16);
        let mut r = sim(Drive::new(20.0), law(10.0, 250.0), Mode::Free, 10.0, 0.0);
        r.enable().unwrap();
        let shared = r.shared();
        for _ in 0..500 {
            r.tick(&ring);
        }
        shared.request_stop();
        r.tick(&ring);
        shared.request_estop();
        while r.tick(&ring) {}
        use Phase::*;
        assert_eq!(
            phases(&r),
            vec![Configured, Enabled, Running, Stopping, EStopped, Stopped]
        );
        let out = r.outcome(&ring);
        assert_eq!(out.events.last().unwrap().action.name(), "e-stop");
    }

    #[test]
    fn a_backend_fault_e_stops_and_ends_faulted() {
        let ring = Ring::new(1 << 16);
        let mut d = Drive::new(20.0);
        d.fault_at = Some(300);
        let mut r = sim(d, law(10.0, 250.0), Mode::Free, 10.0, 0.0);
        r.enable().unwrap();
        while r.tick(&ring) {}
        use Phase::*;
        assert_eq!(
            phases(&r),
            vec![Configured, Enabled, Running, EStopped, Faulted]
        );
        let out = r.outcome(&ring);
        assert_eq!(out.events[0].action.name(), "e-stop");
        assert_eq!(
            out.fault.as_deref(),
            Some("drive fault 0x2310 (over-current) (CiA 402 statusword bit 3)")
        );
        assert_eq!(r.backend.0.v, 0.0);
    }

    #[test]
    fn forced_motion_ignores_the_force_and_a_travel_runaway_is_stopped_inside_the_hard_travel() {
        let ring = Ring::new(1 << 16);
        let trajectory = Trajectory {
            amplitude: 0.02,
            omega: 5.0,
            ramp: 1.0,
            t_end: 5.0,
            drift: 0.0,
            inline_amplitude: 0.0,
            inline_ratio: 0.0,
            inline_phase: 0.0,
        };
        let prescribed = Prescribed {
            trajectory,
            period: 1e-3,
        };
        // the law stepped statically here; through `Box<dyn Law>` in the other tests
        let mut r = Run::new(
            Sim(Drive::new(1.0)),
            SimClock,
            prescribed,
            SosCascade::new(&[]).unwrap(),
            spec(Mode::Forced(trajectory), 5.0),
            [0.0; 2],
        );
        r.enable().unwrap();
        let mut peak: f64 = 0.0;
        while r.tick(&ring) {
            peak = peak.max(r.backend.0.y.abs());
        }
        assert!((peak - 0.02).abs() < 1e-3, "forced amplitude {peak}");
        // a position drifting at 0.3 m/s: the soft limit trips, and the stop holds inside the hard
        let faults = FaultList::new(&[crate::faults::Fault {
            at: 0.0,
            kind: crate::faults::Kind::Drift {
                channel: crate::channels::SensorChannel::Y,
                rate: 0.3,
            },
        }])
        .unwrap();
        let b = FaultyHardware::new(Drive::new(0.0), faults, 1e-3);
        let mut r = sim(b, law(10.0, 250.0), Mode::Free, 5.0, 0.0);
        r.enable().unwrap();
        while r.tick(&ring) {}
        let out = r.outcome(&ring);
        assert_eq!(out.trip.map(|t| t.0), Some(Trip::SoftTravel));
        assert_eq!(r.phase(), Phase::Stopped);
    }

    #[test]
    fn a_pluck_holds_at_rest_then_decays_and_a_software_force_drives_freqresp() {
        // the law preloaded under the hold force K·y0 stays still until the release
        let (m, k) = (10.0, 250.0);
        let ring = Ring::new(1 << 16);
        let pluck = Mode::Pluck {
            hold: k * 0.02,
            hold_x: 0.0,
            t_release: 1.0,
            release: 0.05,
        };
        let mut held = law(m, k);
        held.settle(&[k * 0.02, 0.0]);
        let mut r = sim(Drive::new(0.0), held, pluck, 3.0, 0.02);
        r.backend.0.y = 0.02;
        r.enable().unwrap();
        for _ in 0..1000 {
            r.tick(&ring);
            assert!(
                r.backend.0.v.abs() < 1e-12,
                "held at rest: v = {}",
                r.backend.0.v
            );
        }
        let mut low: f64 = 0.02;
        while r.tick(&ring) {
            low = low.min(r.backend.0.y);
        }
        // released from +0.02 m, the light damping swings it nearly to −0.02 m
        assert!(low < -0.015, "swing {low}");
        // freqresp: F0 sin(ωt) through the filter model is the only force
        let fr = Mode::FreqResp {
            amplitude: 1.0,
            omega: 5.0,
            ramp: 1.0,
        };
        let mut r = sim(Drive::new(0.0), law(m, k), fr, 20.0, 0.0);
        r.enable().unwrap();
        let mut peak: f64 = 0.0;
        while r.tick(&ring) {
            if r.k as f64 * 1e-3 > 15.0 {
                peak = peak.max(r.backend.0.y.abs());
            }
        }
        // near resonance (ω = ω_n = 5 rad/s, ζ = 0.01) |y| = F0/(2ζK) = 0.2 m once settled;
        // after 15 s it has grown to 1 − e^(−ζ ω_n t) ≈ 50 % of that
        assert!(peak > 0.05 && peak < 0.2, "freqresp amplitude {peak}");
    }

    #[test]
    fn the_simulated_thread_waits_for_a_slow_drain_and_drops_nothing() {
        let ring = Arc::new(Ring::new(64));
        let r = sim(Drive::new(1.0), law(10.0, 250.0), Mode::Free, 2.0, 0.0);
        let h = spawn_simulated(r, ring.clone()).unwrap();
        let mut buf = vec![LogRecord::default(); 16];
        let mut t = Vec::new();
        while !h.is_finished() || !ring.is_empty() {
            std::thread::sleep(std::time::Duration::from_micros(300));
            let n = ring.pop_into(&mut buf);
            t.extend(buf[..n].iter().map(LogRecord::t));
        }
        let out = h.join().unwrap();
        assert_eq!(out.dropped, 0);
        assert_eq!(t.len(), 801, "every record of 2 s at 400 Hz");
        assert!(t.windows(2).all(|w| (w[1] - w[0] - 2.5e-3).abs() < 1e-12));
        assert_eq!(out.phase, Phase::Stopped);
    }
}
