//! The one typed run configuration that crosses from Python (`vivrig.runtime.core_config`,
//! pydantic models dumped to a dict) and the laws it builds. Every structure refuses unknown
//! fields and missing ones; an error names the field by its path (`limits.max_accel`). Its
//! JSON Schema (`schema()`, generated from these types by schemars) is what Python's models
//! and the docs' key tables are checked against.
//!
//! - `RunConfig`: the run as a whole, with its `backend` (twin, rig-free or EtherCAT), its
//!   driver and its verdict's thresholds
//! - `ethercat`: the `[backend]` of a rig on EtherCAT, as the MainDevice and the emulator read it

pub mod ethercat;

use serde::Deserialize;

use crate::error::{Error, Result};
use crate::faults::{FaultConfig, FaultList, FaultyLaw};
use crate::law::{CompensationConfig, Controller, Law};
use crate::rigfree::RigFreeConfig;
use crate::run::{CarriageConfig, DriverConfig, Mode, Prescribed, RunSpec, VerdictThresholds};
use crate::structure::{Linear, Nonlinear, Structure, StructureConfig, TwoAxis};
use crate::supervisor::Limits;
use crate::tagged::{self, tagged_enum};
use crate::twin::TwinConfig;
use crate::Axes;

pub use ethercat::EthercatConfig;

/// A run, whole: its timing, what drives it, the law, the supervisor's limits, the faults to
/// inject, and where it runs.
#[derive(Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// Control period T [s].
    pub period: f64,
    /// How long the run lasts [s].
    pub duration: f64,
    /// Interval of the logged record [s].
    pub log_period: f64,
    /// Time the loop keeps logging after a stop is complete [s].
    pub after_stop: f64,
    /// Measure compute time on every n-th tick in simulated time (every tick in real time).
    pub time_every: u64,
    /// Log records the ring between the loop and the drain holds.
    pub ring_capacity: usize,
    /// How time passes: simulated (inline or on a thread) or real time.
    pub driver: DriverConfig,
    /// SCHED_FIFO priority of a real-time loop (the rig file's `loop.priority`); 0 for
    /// ordinary scheduling.
    pub priority: i32,
    /// What a real-time run must meet to be valid.
    pub verdict: VerdictThresholds,
    pub mode: Mode,
    pub carriage: CarriageConfig,
    pub limits: Limits,
    /// The in-line axis's limits: present on a two-axis run, with `law.inline`.
    #[serde(default)]
    pub inline_limits: Option<Limits>,
    pub law: LawConfig,
    /// The amplifier's filter model the software force of a frequency-response test runs
    /// through.
    pub soft_filter_sos: Vec<[f64; 6]>,
    /// Where the drive's integrated command starts on each axis [m].
    pub y_cmd0: f64,
    #[serde(default)]
    pub x_cmd0: f64,
    pub faults: Vec<FaultConfig>,
    /// Where the run happens.
    pub backend: BackendConfig,
}

/// Where a run happens (`{"kind": "twin", ...}`): adding a backend is a variant here and its
/// arm in `Runner::new` (docs/architecture.md).
#[derive(Debug, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum BackendConfig {
    /// The digital twin: the rig's plant and sensors, with the fluid.
    Twin(TwinConfig),
    /// The fluid on an ideal structure, with no rig at all.
    RigFree(RigFreeConfig),
    /// A rig on an EtherCAT bus.
    Ethercat(EthercatConfig),
}

tagged_enum!(BackendConfig {
    "twin" => Twin(TwinConfig),
    "rig_free" => RigFree(RigFreeConfig),
    "ethercat" => Ethercat(EthercatConfig),
});

impl BackendConfig {
    pub fn name(&self) -> &'static str {
        match self {
            BackendConfig::Twin(_) => "twin",
            BackendConfig::RigFree(_) => "rig_free",
            BackendConfig::Ethercat(_) => "ethercat",
        }
    }
}

/// Parse one configuration document from its JSON text; an error names `what`, the field by
/// its path, and what was wrong with it.
pub fn parse_json<T: serde::de::DeserializeOwned>(text: &str, what: &str) -> Result<T> {
    let de = &mut serde_json::Deserializer::from_str(text);
    parse(de, what)
}

/// Parse one configuration document from a JSON value (what the binding hands over).
pub fn parse_value<T: serde::de::DeserializeOwned>(
    value: serde_json::Value,
    what: &str,
) -> Result<T> {
    parse(value, what)
}

fn parse<'de, T: Deserialize<'de>, D: serde::Deserializer<'de>>(de: D, what: &str) -> Result<T>
where
    D::Error: std::fmt::Display,
{
    serde_path_to_error::deserialize(de).map_err(|e| {
        let outer = e.path().to_string();
        // the field's path names the place; a position in the JSON text would only confuse
        let text = e.into_inner().to_string();
        let text = text.split(" at line ").next().unwrap_or(&text);
        let (path, inner) = match tagged::split(text) {
            Some((inner_path, msg)) => (tagged::join(&outer, inner_path), msg),
            None => (tagged::join(&outer, ""), text),
        };
        if path.is_empty() {
            Error::config(what, inner)
        } else {
            Error::config(format!("{what}: {path}"), inner)
        }
    })
}

impl RunConfig {
    /// Parse JSON text; an error names the field by its path and says what was wrong.
    pub fn from_json(text: &str) -> Result<Self> {
        parse_json(text, "run configuration")
    }

    /// The configuration from a JSON value, checked as `from_json` checks it.
    pub fn from_value(value: serde_json::Value) -> Result<Self> {
        parse_value(value, "run configuration")
    }

    pub fn spec(&self) -> RunSpec {
        RunSpec {
            period: self.period,
            duration: self.duration,
            log_period: self.log_period,
            mode: self.mode,
            profile: self.carriage.profile(),
            limits: self.limits,
            inline_limits: self.inline_limits,
            after_stop: self.after_stop,
            time_every: self.time_every.max(1),
        }
    }

    /// The timing and the axes agree: 0 < period <= log_period, duration > 0, and a two-axis
    /// law with the in-line axis's limits.
    pub fn check(&self) -> Result<()> {
        if !(self.period > 0.0 && self.log_period >= self.period && self.duration > 0.0) {
            return Err(Error::config(
                "run configuration",
                format!(
                    "period {} s, log_period {} s, duration {} s: allowed 0 < period <= \
                     log_period, duration > 0",
                    self.period, self.log_period, self.duration
                ),
            ));
        }
        if self.law.inline.is_some() != self.inline_limits.is_some() {
            return Err(Error::config(
                "run configuration: inline_limits",
                "a two-axis run needs both law.inline and inline_limits, a one-axis run neither",
            ));
        }
        Ok(())
    }

    /// The twin this configuration runs on (as the bus emulator runs it behind its drive).
    pub fn twin(&self) -> Result<crate::twin::Twin<crate::fluid::Fluid>> {
        match &self.backend {
            BackendConfig::Twin(t) => t
                .build(self.period, self.law.inline.is_some())
                .map_err(|e| e.at("run configuration: backend")),
            other => Err(Error::config(
                "run configuration: backend.kind",
                format!("'{}' has no twin; allowed here: twin", other.name()),
            )),
        }
    }
}

/// The law the run configuration gives: the structure and its compensation, and on a
/// two-axis run the in-line axis's.
#[derive(Debug, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LawConfig {
    pub structure: StructureConfig,
    /// Tustin pre-warp frequency of every discretized part [rad/s].
    pub prewarp: f64,
    pub compensation: CompensationConfig,
    /// The in-line axis's structure and compensation, on a two-axis run.
    #[serde(default)]
    pub inline: Option<AxisLawConfig>,
}

/// One more axis's structure, driven by that axis's force, and its compensation.
#[derive(Debug, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AxisLawConfig {
    pub structure: StructureConfig,
    pub prewarp: f64,
    pub compensation: CompensationConfig,
}

/// The laws a configuration builds, chosen at run time and stepped without a virtual call.
// one per run, never in a collection: its size costs nothing, and boxing the largest would
// put a pointer chase in every tick
#[allow(clippy::large_enum_variant)]
pub enum RunLaw {
    Linear(Controller<Linear>),
    Nonlinear(Controller<Nonlinear>),
    TwoAxis(Controller<TwoAxis<Box<dyn Structure>, Box<dyn Structure>>>),
    Prescribed(Prescribed),
    Faulty(Box<FaultyLaw<RunLaw>>),
}

impl Law for RunLaw {
    #[inline]
    fn step(&mut self, t: f64, force: &Axes) -> Axes {
        match self {
            RunLaw::Linear(c) => c.step(t, force),
            RunLaw::Nonlinear(c) => c.step(t, force),
            RunLaw::TwoAxis(c) => c.step(t, force),
            RunLaw::Prescribed(p) => p.step(t, force),
            RunLaw::Faulty(f) => f.step(t, force),
        }
    }

    fn settle(&mut self, force: &Axes) {
        match self {
            RunLaw::Linear(c) => c.settle(force),
            RunLaw::Nonlinear(c) => c.settle(force),
            RunLaw::TwoAxis(c) => c.settle(force),
            RunLaw::Prescribed(p) => p.settle(force),
            RunLaw::Faulty(f) => f.settle(force),
        }
    }

    fn harvested_power(&self) -> f64 {
        match self {
            RunLaw::Nonlinear(c) => c.harvested_power(),
            RunLaw::TwoAxis(c) => c.harvested_power(),
            RunLaw::Faulty(f) => f.harvested_power(),
            RunLaw::Linear(_) | RunLaw::Prescribed(_) => 0.0,
        }
    }
}

impl LawConfig {
    /// The control law at `period`, at rest where the run starts (a pluck: under its hold
    /// force); for forced motion, the prescribed trajectory; with `command_faults`, wrapped
    /// in the runaways they schedule.
    pub fn build(&self, mode: &Mode, period: f64, command_faults: FaultList) -> Result<RunLaw> {
        let wrap = |law: RunLaw| {
            if command_faults.is_empty() {
                law
            } else {
                RunLaw::Faulty(Box::new(FaultyLaw::new(law, command_faults)))
            }
        };
        if let Mode::Forced(trajectory) = *mode {
            return Ok(wrap(RunLaw::Prescribed(Prescribed { trajectory, period })));
        }
        let comp = self
            .compensation
            .build()
            .map_err(|e| e.at("law.compensation"))?;
        let at = |e: Error| e.at("law.structure");
        let mut law = match (&self.inline, &self.structure) {
            (Some(x), y) => {
                let pair = TwoAxis::build(y, &x.structure, period, (self.prewarp, x.prewarp))?;
                let comp_x = x
                    .compensation
                    .build()
                    .map_err(|e| e.at("law.inline.compensation"))?;
                RunLaw::TwoAxis(Controller::new(pair, vec![comp, comp_x])?)
            }
            (None, StructureConfig::Linear(c)) => RunLaw::Linear(Controller::new(
                c.build(period, self.prewarp).map_err(at)?,
                vec![comp],
            )?),
            (None, StructureConfig::Nonlinear(c)) => RunLaw::Nonlinear(Controller::new(
                c.build(period, self.prewarp).map_err(at)?,
                vec![comp],
            )?),
        };
        if let Mode::Pluck { hold, hold_x, .. } = *mode {
            law.settle(&[hold, hold_x]);
        }
        Ok(wrap(law))
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    pub(crate) fn minimal() -> serde_json::Value {
        serde_json::json!({
            "period": 1e-3, "duration": 1.0, "log_period": 2.5e-3, "after_stop": 0.5,
            "time_every": 64, "ring_capacity": 1024,
            "driver": "inline", "priority": 0,
            "verdict": {"max_period_jitter_p99": 2e-4, "max_overruns": 0, "max_missed_deadlines": 0},
            "mode": {"kind": "free"},
            "carriage": {"speed": 0.0, "accel": 1.0, "t_stop": 0.0},
            "limits": {"soft_travel": 0.25, "hard_travel": 0.3, "max_velocity": 1.5,
                       "max_accel": 30.0, "emergency_decel": 60.0, "max_force": 400.0,
                       "max_speed_error": 0.05, "deadline_tolerance": 5e-4, "max_missed": 20,
                       "max_stale": 10, "max_following_error": 0.008, "stop_time": 0.25,
                       "lag": 5.5e-3},
            "law": {"structure": {"kind": "linear", "mass": 2.8, "damping": 0.28, "stiffness": 70.0},
                    "prewarp": 5.0,
                    "compensation": {"output_sos": [], "d1": 0.0, "inertia_sos": []}},
            "soft_filter_sos": [[1.0, 0.0, 0.0, 1.0, 0.0, 0.0]],
            "y_cmd0": 0.0,
            "faults": [{"kind": "command", "at": 0.5, "rate": 3.0}],
            "backend": {"kind": "twin", "phi": [[1.0]], "gamma": [[0.0, 0.0, 0.0, 0.0]],
                     "c": [[1.0], [1.0], [1.0], [1.0]], "d": [[0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]],
                     "x0": [0.0], "substeps": 1, "delay_substeps": 0,
                     "sensors": {"encoder_step": 0.0, "adc_range": 1e12,
                                 "adc_step": 0.0, "adc_noise": 0.0},
                     "seed": 1, "fluid": {"kind": "air"}}
        })
    }

    #[test]
    fn unknown_missing_and_mistyped_fields_are_named_by_their_path() {
        let mut v = minimal();
        v["limits"]["max_acel"] = 30.0.into();
        let e = RunConfig::from_value(v).unwrap_err().to_string();
        assert!(
            e.contains("limits") && e.contains("unknown field `max_acel`"),
            "{e}"
        );
        let mut v = minimal();
        v["limits"].as_object_mut().unwrap().remove("lag");
        let e = RunConfig::from_value(v).unwrap_err().to_string();
        assert!(e.contains("missing field `lag`"), "{e}");
        let mut v = minimal();
        v["backend"]["seed"] = "one".into();
        let e = RunConfig::from_value(v).unwrap_err().to_string();
        assert!(e.contains("backend.seed"), "{e}");
        let mut v = minimal();
        v["mode"] = serde_json::json!({"kind": "sweep"});
        let e = RunConfig::from_value(v).unwrap_err().to_string();
        assert!(e.contains("mode") && e.contains("sweep"), "{e}");
        let mut v = minimal();
        v["faults"][0] = serde_json::json!({"kind": "nan", "at": 0.1, "channel": "lift_c"});
        let e = RunConfig::from_value(v).unwrap_err().to_string();
        assert!(
            e.contains("faults[0].channel") && e.contains("lift_c") && e.contains("allowed: y"),
            "{e}"
        );
        let mut v = minimal();
        v["backend"]["kind"] = "tank".into();
        let e = RunConfig::from_value(v).unwrap_err().to_string();
        assert!(e.contains("tank") && e.contains("rig_free"), "{e}");
    }

    #[test]
    fn the_schema_names_every_field_and_each_backend() {
        let s = crate::schemas()["RunConfig"].to_string();
        for key in [
            "ring_capacity",
            "max_period_jitter_p99",
            "delay_substeps",
            "rig_free",
            "ethercat",
            "sync_end_v",
            "soft_travel",
        ] {
            assert!(s.contains(key), "{key} not in the schema");
        }
    }
}
