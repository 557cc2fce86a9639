//! Python bindings: `vivrig._core`.
//!
//! Only plain numbers cross this boundary (ARCHITECTURE.md): Python hands over
//! second-order sections, discretized matrices, limits and schedules; Rust hands back
//! arrays and timing figures. No Python runs inside the loop.

use std::sync::Arc;
use std::thread::JoinHandle;

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use pyo3::types::PyList;
use vivrig_core::faults::{Channel, Fault, FaultList, FaultyBackend, FaultyClock, Kind};
use vivrig_core::io::SimClock;
use vivrig_core::ring::{LogRecord, Ring};
use vivrig_core::rt::{request_realtime, RtClock, RtGrant};
use vivrig_core::runner::{Mode, Outcome, RunSpec, Runner, SpeedProfile};
use vivrig_core::supervisor::Limits;
use vivrig_core::timing::Histogram;
use vivrig_core::twin::{Air, Fluid, SensorSpec, Twin};
use vivrig_core::water::{Water, WaterParams};
use vivrig_core::{DiscreteSs, SosCascade};

fn rows_from(sos: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<[f64; 6]>> {
    let view = sos.as_array();
    if view.ncols() != 6 || view.nrows() == 0 {
        return Err(PyValueError::new_err(format!(
            "sos must have shape (n_sections, 6) with n_sections >= 1, got {:?}",
            view.shape()
        )));
    }
    Ok(view
        .rows()
        .into_iter()
        .map(|r| [r[0], r[1], r[2], r[3], r[4], r[5]])
        .collect())
}

fn cascade_from(sos: &PyReadonlyArray2<'_, f64>) -> PyResult<SosCascade> {
    SosCascade::new(&rows_from(sos)?).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// A discrete controller realised as a cascade of second-order sections.
#[pyclass(name = "SosCascade", module = "vivrig._core")]
struct PySosCascade {
    inner: SosCascade,
}

#[pymethods]
impl PySosCascade {
    #[new]
    fn new(sos: PyReadonlyArray2<'_, f64>) -> PyResult<Self> {
        Ok(PySosCascade {
            inner: cascade_from(&sos)?,
        })
    }

    /// Advance one sample.
    fn step(&mut self, x: f64) -> f64 {
        self.inner.step(x)
    }

    /// Filter a block, carrying state across calls.
    fn process<'py>(
        &mut self,
        py: Python<'py>,
        x: PyReadonlyArray1<'py, f64>,
    ) -> Bound<'py, PyArray1<f64>> {
        let mut out = x.as_array().to_vec();
        self.inner.process_in_place(&mut out);
        out.into_pyarray(py)
    }

    fn reset(&mut self) {
        self.inner.reset();
    }

    /// Put the cascade at rest under a constant input; returns the steady output.
    fn settle(&mut self, x: f64) -> f64 {
        self.inner.settle(x)
    }

    /// Raise ValueError unless every pole is strictly inside the unit circle.
    fn require_stable(&self) -> PyResult<()> {
        self.inner
            .require_stable()
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }

    #[getter]
    fn n_sections(&self) -> usize {
        self.inner.len()
    }

    #[getter]
    fn feedthrough(&self) -> f64 {
        self.inner.feedthrough()
    }
}

/// Filter `x` through the cascade `sos` from rest; the counterpart of `scipy.signal.sosfilt`.
#[pyfunction]
fn sosfilt<'py>(
    py: Python<'py>,
    sos: PyReadonlyArray2<'py, f64>,
    x: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let mut cascade = cascade_from(&sos)?;
    let mut out = x.as_array().to_vec();
    py.allow_threads(|| cascade.process_in_place(&mut out));
    Ok(out.into_pyarray(py))
}

/// Travel a stop from velocity `v` [m/s] at deceleration `decel` [m/s²] needs beyond the
/// soft limit, with `lag` [s] of motion in flight and loop period `period` [s]: the
/// supervisor's own rule, so that the set check of the limits and the planner agree.
#[pyfunction]
fn stop_distance(v: f64, decel: f64, lag: f64, period: f64) -> f64 {
    vivrig_core::supervisor::stop_distance(v, decel, lag, period)
}

fn get(d: &Bound<'_, PyDict>, key: &str) -> PyResult<f64> {
    d.get_item(key)?
        .ok_or_else(|| PyValueError::new_err(format!("missing key '{key}'")))?
        .extract::<f64>()
}

fn get_opt(d: &Bound<'_, PyDict>, key: &str) -> PyResult<Option<f64>> {
    match d.get_item(key)? {
        None => Ok(None),
        Some(v) if v.is_none() => Ok(None),
        Some(v) => Ok(Some(v.extract::<f64>()?)),
    }
}

fn matrix(a: &PyReadonlyArray2<'_, f64>) -> (usize, usize, Vec<f64>) {
    let v = a.as_array();
    (v.nrows(), v.ncols(), v.iter().copied().collect())
}

type SimRunner = Runner<FaultyBackend<Twin<Fluid>>, FaultyClock<SimClock>>;

struct Parts {
    twin: FaultyBackend<Twin<Fluid>>,
    controller: SosCascade,
    soft: SosCascade,
    spec: RunSpec,
    y_cmd0: f64,
    faults: FaultList,
}

enum State {
    Ready(Box<Parts>),
    Sim(Box<SimRunner>),
    Realtime(JoinHandle<(Outcome, RtGrant)>),
    Finished(Box<Outcome>, Option<RtGrant>),
    Taken,
}

/// One run of the digital twin through the fixed-rate loop, in simulated or wall-clock time.
#[pyclass(name = "TwinRun", module = "vivrig._core")]
struct PyTwinRun {
    ring: Arc<Ring>,
    state: State,
    period: f64,
}

fn mode_from(spec: &Bound<'_, PyDict>) -> PyResult<Mode> {
    let name: String = spec
        .get_item("mode")?
        .ok_or_else(|| PyValueError::new_err("missing key 'mode'"))?
        .extract()?;
    Ok(match name.as_str() {
        "free" | "tow" => Mode::Free,
        "forced" => Mode::Forced {
            amplitude: get(spec, "amplitude")?,
            omega: get(spec, "omega")?,
            ramp: get(spec, "ramp")?,
            t_end: get(spec, "t_end")?,
            drift: get_opt(spec, "drift")?.unwrap_or(0.0),
        },
        "freqresp" => Mode::FreqResp {
            amplitude: get(spec, "amplitude")?,
            omega: get(spec, "omega")?,
            ramp: get(spec, "ramp")?,
        },
        "pluck" => Mode::Pluck {
            hold: get(spec, "hold")?,
            t_release: get(spec, "t_release")?,
            release: get(spec, "release")?,
        },
        other => return Err(PyValueError::new_err(format!("unknown mode '{other}'"))),
    })
}

fn fluid_from(d: &Bound<'_, PyDict>) -> PyResult<Fluid> {
    let kind: String = d
        .get_item("kind")?
        .ok_or_else(|| PyValueError::new_err("fluid: missing key 'kind'"))?
        .extract()?;
    match kind.as_str() {
        "air" => Ok(Fluid::Air(Air)),
        "water" => {
            let p = WaterParams {
                rho: get(d, "rho")?,
                d: get(d, "d")?,
                span: get(d, "span")?,
                nu: get(d, "nu")?,
                strouhal: get(d, "strouhal")?,
                cl0: get(d, "cl0")?,
                excitation_scale: get(d, "excitation_scale")?,
                excitation_small: get(d, "excitation_small")?,
                amplitude_scale: get(d, "amplitude_scale")?,
                sync_band_slow: get(d, "sync_band_slow")?,
                sync_band_fast: get(d, "sync_band_fast")?,
                wake_added_mass: get(d, "wake_added_mass")?,
                wake_added_mass_low: get(d, "wake_added_mass_low")?,
                limit_v: (get(d, "limit_v_start")?, get(d, "limit_v_full")?),
                limit_floor: get(d, "limit_floor")?,
                wake_added_mass_v: (
                    get(d, "wake_added_mass_v_start")?,
                    get(d, "wake_added_mass_v_end")?,
                ),
                sync_amplitude: get(d, "sync_amplitude")?,
                flow_damping: get(d, "flow_damping")?,
                cd0: get(d, "cd0")?,
                phase_diffusion: get(d, "phase_diffusion")?,
                span_coupling: get(d, "span_coupling")?,
                amplitude_noise: get(d, "amplitude_noise")?,
                seed: get(d, "seed")? as u64,
            };
            Ok(Fluid::Water(Box::new(
                Water::new(p).map_err(PyValueError::new_err)?,
            )))
        }
        other => Err(PyValueError::new_err(format!(
            "fluid: unknown kind '{other}'; allowed: air, water"
        ))),
    }
}

fn get_str(d: &Bound<'_, PyDict>, key: &str) -> PyResult<String> {
    d.get_item(key)?
        .ok_or_else(|| PyValueError::new_err(format!("missing key '{key}'")))?
        .extract::<String>()
}

fn fault_from(d: &Bound<'_, PyDict>) -> PyResult<Fault> {
    let channel = || -> PyResult<Channel> {
        Channel::from_name(&get_str(d, "channel")?).map_err(PyValueError::new_err)
    };
    let kind = match get_str(d, "kind")?.as_str() {
        "nan" => Kind::Nan(channel()?),
        "spike" => Kind::Spike {
            channel: channel()?,
            value: get(d, "value")?,
            until: get(d, "until")?,
        },
        "drift" => Kind::Drift {
            channel: channel()?,
            rate: get(d, "rate")?,
        },
        "stale" => Kind::Stale,
        "late" => Kind::Late {
            lateness: get(d, "lateness")?,
        },
        "command" => Kind::Command {
            rate: get(d, "rate")?,
        },
        other => {
            return Err(PyValueError::new_err(format!(
                "unknown fault kind '{other}'; allowed: nan, spike, drift, stale, late, command"
            )))
        }
    };
    Ok(Fault {
        at: get(d, "at")?,
        kind,
    })
}

fn faults_from(list: &Bound<'_, PyList>) -> PyResult<(FaultList, FaultList)> {
    // sensor and clock faults wrap the backend and clock; command runaways go to the loop
    let (mut outer, mut command) = (Vec::new(), Vec::new());
    for item in list.iter() {
        let f = fault_from(item.downcast::<PyDict>()?)?;
        if matches!(f.kind, Kind::Command { .. }) {
            command.push(f);
        } else {
            outer.push(f);
        }
    }
    let mk = |v: &[Fault]| FaultList::new(v).map_err(PyValueError::new_err);
    Ok((mk(&outer)?, mk(&command)?))
}

fn hist_dict<'py>(py: Python<'py>, h: &Histogram) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("count", h.count())?;
    d.set_item("p50", h.quantile(0.5))?;
    d.set_item("p99", h.quantile(0.99))?;
    d.set_item("p999", h.quantile(0.999))?;
    d.set_item("max", h.max())?;
    d.set_item("mean", h.mean())?;
    Ok(d)
}

#[pymethods]
impl PyTwinRun {
    #[new]
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (phi, gamma, c, d, x0, substeps, period, delay_substeps, sensors, seed, faults, controller_sos, soft_filter_sos, hold_input, spec, limits, y_cmd0, ring_capacity, fluid))]
    fn new(
        phi: PyReadonlyArray2<'_, f64>,
        gamma: PyReadonlyArray2<'_, f64>,
        c: PyReadonlyArray2<'_, f64>,
        d: PyReadonlyArray2<'_, f64>,
        x0: PyReadonlyArray1<'_, f64>,
        substeps: usize,
        period: f64,
        delay_substeps: usize,
        sensors: &Bound<'_, PyDict>,
        seed: u64,
        faults: &Bound<'_, PyList>,
        controller_sos: PyReadonlyArray2<'_, f64>,
        soft_filter_sos: PyReadonlyArray2<'_, f64>,
        hold_input: f64,
        spec: &Bound<'_, PyDict>,
        limits: &Bound<'_, PyDict>,
        y_cmd0: f64,
        ring_capacity: usize,
        fluid: &Bound<'_, PyDict>,
    ) -> PyResult<Self> {
        let (n, n2, phi_v) = matrix(&phi);
        let (gn, m, gamma_v) = matrix(&gamma);
        if n != n2 || gn != n {
            return Err(PyValueError::new_err("phi must be n×n and gamma n×m"));
        }
        let plant = DiscreteSs::new(n, m, phi_v, gamma_v).map_err(PyValueError::new_err)?;
        let spec_s = SensorSpec {
            encoder_step: get(sensors, "encoder_step")?,
            backlash: get(sensors, "backlash")?,
            adc_range: get(sensors, "adc_range")?,
            adc_step: get(sensors, "adc_step")?,
            adc_noise: get(sensors, "adc_noise")?,
        };
        let (sensor_faults, command_faults) = faults_from(faults)?;
        let twin = Twin::new(
            plant,
            matrix(&c).2,
            matrix(&d).2,
            x0.as_array().to_vec(),
            substeps,
            period,
            delay_substeps,
            spec_s,
            seed,
            fluid_from(fluid)?,
        )
        .map_err(PyValueError::new_err)?;
        let twin = FaultyBackend::new(twin, sensor_faults, period);
        let mut controller = cascade_from(&controller_sos)?;
        if hold_input != 0.0 {
            controller.settle(hold_input);
        }
        let soft = cascade_from(&soft_filter_sos)?;
        let lim = Limits {
            soft_travel: get(limits, "soft_travel")?,
            hard_travel: get(limits, "hard_travel")?,
            max_velocity: get(limits, "max_velocity")?,
            max_accel: get(limits, "max_accel")?,
            emergency_decel: get(limits, "emergency_decel")?,
            max_force: get(limits, "max_force")?,
            max_speed_error: get(limits, "max_speed_error")?,
            deadline_tolerance: get(limits, "deadline_tolerance")?,
            max_missed: get(limits, "max_missed")? as u32,
            max_stale: get(limits, "max_stale")? as u32,
            stop_time: get(limits, "stop_time")?,
            lag: get(limits, "lag")?,
        };
        let run_spec = RunSpec {
            period,
            duration: get(spec, "duration")?,
            log_period: get(spec, "log_period")?,
            mode: mode_from(spec)?,
            profile: match get_opt(spec, "speed")? {
                Some(s) if s > 0.0 => SpeedProfile {
                    speed: s,
                    accel: get(spec, "accel")?,
                    t_stop: get(spec, "t_stop")?,
                },
                _ => SpeedProfile::still(),
            },
            limits: lim,
            after_stop: get(spec, "after_stop")?,
            time_every: get(spec, "time_every")? as u64,
            command_faults,
        };
        Ok(PyTwinRun {
            ring: Arc::new(Ring::new(ring_capacity)),
            state: State::Ready(Box::new(Parts {
                twin,
                controller,
                soft,
                spec: run_spec,
                y_cmd0,
                faults: sensor_faults,
            })),
            period,
        })
    }

    /// Simulated time: run until done or until `chunk` log records wait in the ring.
    /// Returns True while the run goes on.
    fn run_chunk(&mut self, py: Python<'_>, chunk: usize) -> PyResult<bool> {
        if let State::Ready(_) = self.state {
            let State::Ready(p) = std::mem::replace(&mut self.state, State::Taken) else {
                unreachable!()
            };
            let clock = FaultyClock::new(SimClock, p.faults, self.period);
            self.state = State::Sim(Box::new(Runner::new(
                p.twin,
                clock,
                p.controller,
                p.soft,
                p.spec,
                p.y_cmd0,
            )));
        }
        let ring = self.ring.clone();
        match &mut self.state {
            State::Sim(r) => {
                let more = py.allow_threads(|| r.run_chunk(&ring, chunk));
                if !more {
                    let out = r.outcome(&ring);
                    self.state = State::Finished(Box::new(out), None);
                }
                Ok(more)
            }
            State::Finished(..) => Ok(false),
            _ => Err(PyRuntimeError::new_err(
                "run_chunk: this run is a real-time run",
            )),
        }
    }

    /// Wall-clock real time: start the loop on its own thread (SCHED_FIFO and mlockall where
    /// permitted). Drain the ring with `drain` while it runs.
    fn start_realtime(&mut self, priority: i32) -> PyResult<()> {
        let State::Ready(_) = self.state else {
            return Err(PyRuntimeError::new_err(
                "start_realtime: the run has already started",
            ));
        };
        let State::Ready(mut p) = std::mem::replace(&mut self.state, State::Taken) else {
            unreachable!()
        };
        // on the wall clock every tick's compute time is measured and can overrun
        p.spec.time_every = 1;
        let ring = self.ring.clone();
        let period = self.period;
        let handle = std::thread::Builder::new()
            .name("vivrig-rt".into())
            .spawn(move || {
                let grant = request_realtime(priority);
                let mut r = Runner::new(
                    p.twin,
                    FaultyClock::new(RtClock::new(period), p.faults, period),
                    p.controller,
                    p.soft,
                    p.spec,
                    p.y_cmd0,
                );
                while r.tick(&ring) {}
                (r.outcome(&ring), grant)
            })
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        self.state = State::Realtime(handle);
        Ok(())
    }

    /// True once the loop has finished (simulated or real time).
    fn is_done(&mut self) -> bool {
        match &self.state {
            State::Finished(..) => true,
            State::Realtime(h) => h.is_finished(),
            _ => false,
        }
    }

    /// Move up to `max_records` log records out of the ring, as an array (k, 14).
    fn drain<'py>(&self, py: Python<'py>, max_records: usize) -> Bound<'py, PyArray2<f64>> {
        // size the buffer by what waits, not by the limit: a drain of an empty ring is free
        let mut buf = vec![LogRecord::default(); self.ring.len().min(max_records)];
        let n = self.ring.pop_into(&mut buf);
        let flat: Vec<f64> = buf[..n].iter().flat_map(|r| r.as_array()).collect();
        Array2::from_shape_vec((n, LogRecord::FIELDS), flat)
            .expect("n records of FIELDS values each")
            .into_pyarray(py)
    }

    /// Timing, trip and counts once the run is done.
    fn outcome<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        if let State::Realtime(_) = self.state {
            let State::Realtime(h) = std::mem::replace(&mut self.state, State::Taken) else {
                unreachable!()
            };
            let (out, grant) = py
                .allow_threads(|| h.join())
                .map_err(|_| PyRuntimeError::new_err("real-time thread panicked"))?;
            self.state = State::Finished(Box::new(out), Some(grant));
        }
        let State::Finished(out, grant) = &self.state else {
            return Err(PyRuntimeError::new_err("outcome: the run has not finished"));
        };
        let d = PyDict::new(py);
        d.set_item("ticks", out.stats.ticks)?;
        d.set_item("sim_time", out.sim_time)?;
        d.set_item("overruns", out.stats.overruns)?;
        d.set_item("missed_deadlines", out.stats.missed_deadlines)?;
        d.set_item("dropped_records", out.dropped)?;
        d.set_item("compute_s", hist_dict(py, &out.stats.compute)?)?;
        d.set_item("lateness_s", hist_dict(py, &out.stats.lateness)?)?;
        d.set_item("period_jitter_s", hist_dict(py, &out.stats.period_error)?)?;
        match out.trip {
            Some((why, t, v)) => {
                d.set_item("trip", why.name())?;
                d.set_item("trip_time", t)?;
                d.set_item("trip_value", v)?;
            }
            None => d.set_item("trip", py.None())?,
        }
        let events = PyList::empty(py);
        for e in &out.events {
            let ed = PyDict::new(py);
            ed.set_item("t", e.t)?;
            ed.set_item("cause", e.cause.name())?;
            ed.set_item("action", e.action.name())?;
            ed.set_item("value", e.value)?;
            ed.set_item("v_cmd", e.v_cmd)?;
            events.append(ed)?;
        }
        d.set_item("supervisor_events", events)?;
        d.set_item("supervisor_state", out.supervisor.name())?;
        if let Some(g) = grant {
            d.set_item("sched_fifo", g.sched_fifo)?;
            d.set_item("priority", g.priority)?;
            d.set_item("mlockall", g.mlockall)?;
        }
        Ok(d)
    }
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add(
        "LOG_FIELDS",
        [
            "t",
            "y",
            "y_cmd",
            "v_cmd",
            "lift_a",
            "lift_b",
            "drag",
            "f_ext",
            "f_ext_filtered",
            "u",
            "y_true",
            "y_c_true",
            "fluid_lift_true",
            "fluid_drag_true",
        ],
    )?;
    m.add_class::<PySosCascade>()?;
    m.add_class::<PyTwinRun>()?;
    m.add_function(wrap_pyfunction!(sosfilt, m)?)?;
    m.add_function(wrap_pyfunction!(stop_distance, m)?)?;
    Ok(())
}
