//! Rig-free: the fluid model acting on an ideal structure, with no drive, controller or load
//! cells (docs/fluid-models.md, "Rig-free"). It is for studying the fluid, and for checking
//! the water model where the reference rig's controller cannot go (low m*). It is one kind of
//! run (`runner.rs`): the same drivers, ring, phases and outcome as the loop's.
//!
//! ```text
//!   (M + m_a) ÿ + d(ẏ) + r(y) = F_wake(y, ẏ, U)
//! ```
//!
//! The potential-flow added mass m_a = C_A ρ∇ is linear in ÿ and sits on the left, so a mass
//! ratio far below one stays stable. The wake's force is taken from the state at the start
//! of each step of h and held over it; the structure is the loop's own integrator
//! (`structure/nonlinear.rs`, second order). The force lags by h, a phase of ωh (5e-4 rad at
//! 5 rad/s and the default h = 0.1 ms). One step of h is one tick; nothing here waits.

use std::sync::Arc;

use crate::channels::idx;
use crate::error::Result;
use crate::fluid::{Fluid, FluidConfig, FluidModel};
use crate::ring::Ring;
use crate::run::{ClockKind, Outcome, Phase, Shared, SpeedProfile, Stats, Stepper, Transition};
use crate::structure::{Nonlinear, Structure, StructureConfig};
use crate::supervisor::{State, Trip};

/// A rig-free run's backend section.
#[derive(Debug, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RigFreeConfig {
    /// Integration step h [s].
    pub step: f64,
    /// The potential added mass m_a [kg], added to the structure's own on the left.
    pub added_mass: f64,
    /// Where the structure starts, at rest [m].
    pub y0: f64,
    pub fluid: FluidConfig,
}

pub struct RigFree {
    structure: Nonlinear,
    fluid: Fluid,
    profile: SpeedProfile,
    step: f64,
    added_mass: f64,
    n_steps: u64,
    log_every: u64,
    k: u64,
    state: (f64, f64, f64), // y, v, a
    phase: Phase,
    transitions: Vec<Transition>,
    fault: Option<String>,
    shared: Arc<Shared>,
    stats: Stats,
    started: Option<std::time::Instant>,
    wall: f64,
    /// When a stop was asked for: an ideal structure has no drive to brake, so it ends there.
    stopped_at: Option<f64>,
}

impl RigFree {
    /// The run of `structure` (its own mass; `cfg.added_mass` is added) over `duration`,
    /// logging every `log_period`, pre-warped at `prewarp`, with the carriage `profile`.
    pub fn new(
        cfg: &RigFreeConfig,
        structure: &StructureConfig,
        prewarp: f64,
        duration: f64,
        log_period: f64,
        profile: SpeedProfile,
        shared: Arc<Shared>,
    ) -> Result<Self> {
        if !(cfg.step > 0.0 && log_period >= cfg.step && duration > 0.0) {
            return Err(crate::Error::config(
                "backend.step",
                format!(
                    "step {} s, log_period {log_period} s, duration {duration} s: allowed 0 < \
                     step <= log_period, duration > 0",
                    cfg.step
                ),
            ));
        }
        let (spring, damper) = structure.laws().map_err(|e| e.at("law.structure"))?;
        let mass = structure.mass() + cfg.added_mass;
        let mut s = Nonlinear::new(mass, spring, damper, cfg.step, prewarp)
            .map_err(|e| e.at("law.structure"))?;
        s.release(cfg.y0);
        let (y, v) = s.state();
        let a = s.acceleration();
        Ok(RigFree {
            structure: s,
            fluid: cfg.fluid.build().map_err(|e| e.at("backend.fluid"))?,
            profile,
            step: cfg.step,
            added_mass: cfg.added_mass,
            n_steps: (duration / cfg.step).round() as u64,
            log_every: ((log_period / cfg.step).round() as u64).max(1),
            k: 0,
            state: (y, v, a),
            phase: Phase::Configured,
            transitions: Vec::with_capacity(4),
            fault: None,
            shared,
            stats: Stats::default(),
            started: None,
            wall: 0.0,
            stopped_at: None,
        })
    }

    fn go(&mut self, to: Phase, why: &'static str) {
        if self.phase.allows(to) {
            self.transitions.push(Transition {
                t: self.k as f64 * self.step,
                from: self.phase,
                to,
                why,
            });
            self.phase = to;
            self.shared.set_phase(to);
        }
    }

    fn finish(&mut self, to: Phase, why: &'static str) {
        self.go(to, why);
        self.wall = self.started.map_or(0.0, |s| s.elapsed().as_secs_f64());
        self.shared.publish(&self.stats, None);
    }
}

impl Stepper for RigFree {
    fn enable(&mut self) -> Result<()> {
        self.started = Some(std::time::Instant::now());
        self.go(Phase::Enabled, "ideal structure at rest");
        Ok(())
    }

    fn tick(&mut self, ring: &Ring) -> bool {
        if !matches!(self.phase, Phase::Enabled | Phase::Running) {
            return false;
        }
        self.go(Phase::Running, "first step");
        let t = self.k as f64 * self.step;
        if self.shared.stop_requested() {
            self.stopped_at = Some(t);
            self.go(Phase::Stopping, "stop requested");
            self.finish(Phase::Stopped, "stop requested");
            return false;
        }
        let u = self.profile.at(t);
        let (y, v, a) = self.state;
        let (fa, fb, drag) = self.fluid.force(t, self.step, &[y, 0.0], &[v, 0.0], u);
        if !(y.is_finite() && v.is_finite()) {
            self.fault = Some(format!(
                "rig-free run: the structure's motion diverged at t = {t:.4} s (y = {y:e} m)"
            ));
            self.finish(Phase::Faulted, "the structure's motion diverged");
            return false;
        }
        if self.k.is_multiple_of(self.log_every) {
            // what a load cell at each end of a massless rig would read: its half of the wake's
            // force and of the potential flow's
            let potential = -0.5 * self.added_mass * a;
            let harvest = self.structure.harvested_power();
            ring.push_with(|out| {
                let r = &mut out.0;
                r.fill(0.0);
                r[idx::T] = t;
                r[idx::Y] = y;
                r[idx::Y_CMD] = y;
                r[idx::V_CMD] = v;
                r[idx::LIFT_A] = fa + potential;
                r[idx::LIFT_B] = fb + potential;
                r[idx::LIFT] = r[idx::LIFT_A] + r[idx::LIFT_B];
                r[idx::DRAG] = drag;
                r[idx::U] = u;
                r[idx::STATE] = Phase::Running as u8 as f64;
                r[idx::P_HARVEST] = harvest;
                r[idx::Y_TRUE] = y;
                r[idx::Y_C_TRUE] = y;
                r[idx::FLUID_LIFT_TRUE] = fa + fb;
                r[idx::FLUID_DRAG_TRUE] = drag;
            });
        }
        let (vel, acc) = self.structure.step(&[fa + fb, 0.0]);
        self.state = (self.structure.state().0, vel[0], acc[0]);
        self.k += 1;
        self.stats.ticks = self.k;
        if self.k > self.n_steps {
            self.finish(Phase::Stopped, "run complete");
            return false;
        }
        true
    }

    fn phase(&self) -> Phase {
        self.phase
    }

    fn outcome(&self, ring: &Ring) -> Outcome {
        Outcome {
            stats: self.stats.clone(),
            trip: self.stopped_at.map(|t| (Trip::Requested, t, 0.0)),
            events: Vec::new(),
            supervisor: State::Running,
            dropped: ring.dropped(),
            sim_time: self.k as f64 * self.step,
            phase: self.phase,
            transitions: self.transitions.clone(),
            fault: self.fault.clone(),
            bus: None,
            clock: ClockKind::Simulated,
            grant: None,
            backend: "rig_free",
            step: Some(self.step),
            wall: self.wall,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::channels::N_CHANNELS;
    use crate::ring::LogRecord;
    use crate::structure::LinearConfig;

    fn run(y0: f64, zeta: f64, step: f64) -> Result<(Vec<[f64; N_CHANNELS]>, Outcome)> {
        let (m, w) = (2.0, 5.0);
        let structure = StructureConfig::Linear(LinearConfig {
            mass: m,
            damping: 2.0 * zeta * w * m,
            stiffness: m * w * w,
        });
        let cfg = RigFreeConfig {
            step,
            added_mass: 0.0,
            y0,
            fluid: FluidConfig::Air,
        };
        let shared = Arc::new(Shared::default());
        let mut r = RigFree::new(
            &cfg,
            &structure,
            w,
            20.0,
            2.5e-3,
            SpeedProfile::still(),
            shared,
        )?;
        let ring = Ring::new(1 << 14);
        r.enable()?;
        let mut rows = Vec::new();
        let mut buf = vec![LogRecord::default(); 1024];
        while r.tick(&ring) {
            let n = ring.pop_into(&mut buf);
            rows.extend(buf[..n].iter().map(|b| b.0));
        }
        let n = ring.pop_into(&mut buf);
        rows.extend(buf[..n].iter().map(|b| b.0));
        Ok((rows, r.outcome(&ring)))
    }

    #[test]
    fn a_stop_request_ends_a_rig_free_run_stopped_with_its_reason() {
        let structure = StructureConfig::Linear(LinearConfig {
            mass: 2.0,
            damping: 0.4,
            stiffness: 50.0,
        });
        let cfg = RigFreeConfig {
            step: 1e-3,
            added_mass: 0.0,
            y0: 0.01,
            fluid: FluidConfig::Air,
        };
        let shared = Arc::new(Shared::default());
        let mut r = RigFree::new(
            &cfg,
            &structure,
            5.0,
            10.0,
            1e-3,
            SpeedProfile::still(),
            shared.clone(),
        )
        .unwrap();
        let ring = Ring::new(1 << 16);
        r.enable().unwrap();
        for _ in 0..100 {
            assert!(r.tick(&ring));
        }
        shared.request_stop();
        assert!(!r.tick(&ring));
        let out = r.outcome(&ring);
        assert_eq!(out.phase, Phase::Stopped);
        assert_eq!(out.trip.map(|t| (t.0, t.1)), Some((Trip::Requested, 0.1)));
    }

    #[test]
    fn a_displaced_structure_in_still_air_decays_at_its_own_damping() {
        let (rows, out) = run(0.02, 0.01, 1e-4).unwrap();
        assert_eq!(rows.len(), 8001);
        assert_eq!(out.phase, Phase::Stopped);
        let peaks: Vec<(f64, f64)> = rows
            .windows(3)
            .filter(|w| w[1][idx::Y] > w[0][idx::Y] && w[1][idx::Y] >= w[2][idx::Y])
            .map(|w| (w[1][idx::T], w[1][idx::Y]))
            .collect();
        let (first, last) = (peaks[0], peaks[peaks.len() - 1]);
        let rate = (first.1 / last.1).ln() / (last.0 - first.0);
        assert!(
            (rate / (0.01 * 5.0) - 1.0).abs() < 0.01,
            "decay rate {rate}"
        );
        let period = (last.0 - first.0) / (peaks.len() - 1) as f64;
        let exact = 2.0 * std::f64::consts::PI / (5.0 * (1.0f64 - 1e-4).sqrt());
        assert!((period / exact - 1.0).abs() < 1e-3, "period {period}");
    }

    #[test]
    fn a_bad_step_is_refused_naming_it() {
        let e = run(0.0, 0.01, 0.0).err().unwrap();
        assert!(e.to_string().contains("backend.step: step 0 s"), "{e}");
    }
}
