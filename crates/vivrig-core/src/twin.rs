//! The digital twin: the continuous rig (motion board, delay, PD servo, motor, gear,
//! three-mass structure on its spring, inertial pickup, two load cells with analog
//! Butterworth amplifiers) stepped exactly for held inputs at `substeps` per control period,
//! with the sensors a real rig has: encoder resolution, backlash, A/D range, resolution
//! and noise.
//!
//! The drive's backlash is the lost motion δ = y_motor − y, a state of the plant in two linear
//! modes (vivrig.twin.backlash): engaged on a flank (δ = ±b/2, δ̇ = 0) or open, the motor's
//! force passed to the slide by the drive train's damping across the gap (δ̇ = F_m / c_g).
//! Each mode arrives discretized; the axis switches between them at internal-step boundaries.
//!
//! The linear part arrives from Python already discretized (Φ, Γ by the matrix
//! exponential), with inputs in this order:
//!   0  v      velocity command reaching the motion board (after the delay) [m/s]
//!   1  e_enc  encoder error seen by the PD servo [m]: y_enc − y without backlash; with it
//!             the quantization error alone, δ being added inside the plant
//!   2  F_a    fluid lift on end a of the cylinder [N]
//!   3  F_b    fluid lift on end b [N]
//! and output rows y, y_c, F_k,a (filtered), F_k,b (filtered), all functions of the state
//! alone (D = 0).
//!
//! A two-axis twin adds the in-line axis as a plant of the same form (its own drive, slide,
//! backlash and drag cells at the two ends): its inputs are its command, its encoder error
//! and half the fluid's in-line force at each end; its outputs x, x_c and the two drag
//! cells. The fluid sees both axes' motion, and is all that couples them.

use crate::channels::{Sensors, Truth};
use crate::error::{Error, Result};
use crate::fluid::{Fluid, FluidConfig, FluidModel};
use crate::hardware::{Hardware, HardwareFault, Simulated};
use crate::lti::DiscreteSs;
use crate::rng::NormalTable;
use crate::Axes;

pub const N_INPUTS: usize = 4;
pub const N_OUTPUTS: usize = 4;

/// The sensors a real rig has, as the twin reads its truth through them.
#[derive(Clone, Copy, Debug, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// Encoder resolution [m]; 0 for an ideal encoder.
    pub encoder_step: f64,
    /// A/D full-scale range ± [N]; readings clip there.
    pub adc_range: f64,
    /// A/D resolution [N]; 0 for an ideal converter.
    pub adc_step: f64,
    /// Gaussian noise at the A/D input, standard deviation [N].
    pub adc_noise: f64,
}

/// One axis of the rig: its discretized plant, the delay of its commands, its encoder.
struct Axis {
    plant: DiscreteSs,
    c_cols: Vec<f64>, // column-major N_OUTPUTS × n
    /// Where every output row of C has a single non-zero entry (the twin's do), its index
    /// and weight, so that outputs cost one multiply each instead of a dot product.
    c_sparse: Option<[(usize, f64); N_OUTPUTS]>,
    y_out: [f64; N_OUTPUTS],
    u: [f64; N_INPUTS],
    delay: Vec<f64>, // ring of commands, length = delay_substeps + 1
    delay_pos: usize,
    v_now: f64,
    gap: Option<Gap>,
    /// The encoder's error against the slide, backlash and quantization [m].
    enc_err: f64,
    encoder_step: f64,
    inv_enc: f64,
    /// The cylinder's position at the last fluid evaluation, for its velocity.
    c_prev: f64,
}

impl Axis {
    fn new(
        mut plant: DiscreteSs,
        c: &[f64],
        d: &[f64],
        x0: &[f64],
        delay_substeps: usize,
        encoder_step: f64,
        gap: Option<Gap>,
    ) -> Result<Self> {
        let n = plant.states();
        if let Some(g) = &gap {
            g.check(n)?;
        }
        if plant.inputs() != N_INPUTS {
            return Err(Error::invalid(format!(
                "the twin plant needs {N_INPUTS} inputs, got {}",
                plant.inputs()
            )));
        }
        if c.len() != N_OUTPUTS * n || d.len() != N_OUTPUTS * N_INPUTS || x0.len() != n {
            return Err(Error::invalid(
                "twin output matrices or initial state have the wrong size",
            ));
        }
        if d.iter().any(|v| *v != 0.0) {
            // the rig's outputs (positions, filtered forces) are states: no feed-through
            return Err(Error::invalid(
                "the twin plant must be strictly proper (D = 0)",
            ));
        }
        let mut sparse = [(0usize, 0.0f64); N_OUTPUTS];
        let mut is_sparse = true;
        for (i, slot) in sparse.iter_mut().enumerate() {
            let nz: Vec<usize> = (0..n).filter(|&j| c[i * n + j] != 0.0).collect();
            match nz.as_slice() {
                [j] => *slot = (*j, c[i * n + j]),
                _ => is_sparse = false,
            }
        }
        let mut c_cols = vec![0.0; N_OUTPUTS * n];
        for i in 0..N_OUTPUTS {
            for j in 0..n {
                c_cols[j * N_OUTPUTS + i] = c[i * n + j];
            }
        }
        plant.set_state(x0)?;
        let mut a = Axis {
            plant,
            c_cols,
            c_sparse: if is_sparse { Some(sparse) } else { None },
            y_out: [0.0; N_OUTPUTS],
            u: [0.0; N_INPUTS],
            delay: vec![0.0; delay_substeps + 1],
            delay_pos: 0,
            v_now: 0.0,
            gap,
            enc_err: 0.0,
            encoder_step,
            inv_enc: if encoder_step > 0.0 {
                1.0 / encoder_step
            } else {
                0.0
            },
            c_prev: 0.0,
        };
        if let Some(g) = &mut a.gap {
            g.open.set_state(x0)?;
        }
        a.update_outputs();
        a.c_prev = a.out(1);
        a.update_encoder_error();
        Ok(a)
    }

    #[inline]
    fn out(&self, row: usize) -> f64 {
        self.y_out[row]
    }

    /// The plant's state, in whichever backlash mode steps it.
    #[inline]
    fn state(&self) -> &[f64] {
        match &self.gap {
            Some(g) if g.is_open => g.open.state(),
            _ => self.plant.state(),
        }
    }

    /// Outputs C x for the current state, all four at once (one vector multiply-add per
    /// state), cached until the state changes.
    #[inline]
    fn update_outputs(&mut self) {
        if let Some(sp) = &self.c_sparse {
            let x = self.state();
            let mut y = [0.0; N_OUTPUTS];
            for (y, (j, w)) in y.iter_mut().zip(sp) {
                *y = w * x[*j];
            }
            self.y_out = y;
            return;
        }
        let mut y = [0.0; N_OUTPUTS];
        for (col, xj) in self.c_cols.chunks_exact(N_OUTPUTS).zip(self.state()) {
            for (a, c) in y.iter_mut().zip(col) {
                *a += c * xj;
            }
        }
        self.y_out = y;
    }

    /// The encoder error of the true bracket position: the motor leads the slide by the lost
    /// motion δ, and its count is quantized. With a backlash the plant adds δ itself and
    /// takes the quantization error alone.
    #[inline]
    fn update_encoder_error(&mut self) {
        let y = self.out(0);
        let delta = match &self.gap {
            Some(_) => *self.state().last().unwrap_or(&0.0),
            None => 0.0,
        };
        let motor = y + delta;
        let q = quantize(motor, self.encoder_step, self.inv_enc) - motor;
        self.enc_err = delta + q;
        self.u[1] = if self.gap.is_some() { q } else { self.enc_err };
    }

    /// The encoder's reading.
    #[inline]
    fn encoder(&self) -> f64 {
        self.out(0) + self.enc_err
    }

    /// The command written `delay_substeps` ago reaches the board now.
    #[inline]
    fn pass_command(&mut self) {
        let len = self.delay.len();
        self.delay[self.delay_pos] = self.v_now;
        let oldest = if self.delay_pos + 1 == len {
            0
        } else {
            self.delay_pos + 1
        };
        self.u[0] = self.delay[oldest];
        self.delay_pos = oldest;
    }

    /// The cylinder's position and its velocity over the last control period.
    #[inline]
    fn cylinder(&mut self, inv_period: f64) -> (f64, f64) {
        let c = self.out(1);
        let v = (c - self.c_prev) * inv_period;
        self.c_prev = c;
        (c, v)
    }

    // always inlined into the cross-flow axis's substep loop, where the plant's step is most
    // of a tick (left to itself the compiler stopped inlining it once there were two axes)
    #[inline(always)]
    fn step(&mut self) {
        self.update_encoder_error();
        match &mut self.gap {
            None => self.plant.step(&self.u),
            Some(g) => g.step(&mut self.plant, &self.u),
        }
        self.update_outputs();
    }

    /// The in-line axis's step, out of line so that it does not cost the cross-flow one its
    /// inlining.
    #[inline(never)]
    fn step_inline(&mut self) {
        self.step();
    }
}

/// The backlash's open mode and the switching between it and the engaged mode (the axis's
/// own plant), both over the state (x, δ).
pub struct Gap {
    open: DiscreteSs,
    /// δ̇ of the open mode, F_m / c_g, as weights on the state and on the inputs.
    rate_x: Vec<f64>,
    rate_u: [f64; N_INPUTS],
    half: f64,
    is_open: bool,
}

impl Gap {
    pub fn new(
        open: DiscreteSs,
        rate_x: Vec<f64>,
        rate_u: [f64; N_INPUTS],
        half: f64,
        delta0: f64,
    ) -> Result<Self> {
        if !(half > 0.0 && half.is_finite()) {
            return Err(Error::config(
                "gap.half_gap",
                format!("the half gap must be above 0 m, got {half}"),
            ));
        }
        if rate_x.iter().chain(rate_u.iter()).any(|v| !v.is_finite()) {
            return Err(Error::config(
                "gap.rate_x",
                "the gap's rates must be finite",
            ));
        }
        Ok(Gap {
            open,
            rate_x,
            rate_u,
            half,
            is_open: delta0.abs() < half,
        })
    }

    fn check(&self, n: usize) -> Result<()> {
        if self.open.states() != n || self.rate_x.len() != n || self.open.inputs() != N_INPUTS {
            return Err(Error::config(
                "gap",
                format!("the open mode needs the engaged plant's {n} states and {N_INPUTS} inputs"),
            ));
        }
        Ok(())
    }

    /// One internal step in the mode the gap is in, then the switch it calls for: an open gap
    /// whose δ reached a flank engages there; an engaged one opens where the motor's force
    /// turns to pull it off its flank.
    #[inline]
    fn step(&mut self, engaged: &mut DiscreteSs, u: &[f64; N_INPUTS]) {
        if self.is_open {
            self.open.step(u);
            let x = self.open.state();
            let delta = x[x.len() - 1];
            if delta.abs() >= self.half {
                engaged.copy_state_from(&self.open);
                engaged.set_last(self.half.copysign(delta));
                self.is_open = false;
            }
        } else {
            engaged.step(u);
            let x = engaged.state();
            let rate = dot(&self.rate_x, x) + dot(&self.rate_u, u);
            if rate * x[x.len() - 1] < 0.0 {
                self.open.copy_state_from(engaged);
                self.is_open = true;
            }
        }
    }
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(p, q)| p * q).sum()
}

/// Round to a multiple of `step`, given also 1/step (no division in the loop).
#[inline]
fn quantize(v: f64, step: f64, inv_step: f64) -> f64 {
    if step > 0.0 {
        (v * inv_step).round() * step
    } else {
        v
    }
}

pub struct Twin<F: FluidModel> {
    y: Axis,
    x: Option<Axis>,
    substeps: usize,
    h: f64,
    period: f64,
    inv_period: f64,
    inv_adc: f64,
    t: f64,
    spec: SensorSpec,
    rng: NormalTable,
    fluid: F,
    seq: u64,
    last: Sensors,
    truth: Truth,
}

impl<F: FluidModel> Twin<F> {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        plant: DiscreteSs,
        c: Vec<f64>,
        d: Vec<f64>,
        x0: Vec<f64>,
        substeps: usize,
        period: f64,
        delay_substeps: usize,
        spec: SensorSpec,
        gap: Option<Gap>,
        seed: u64,
        fluid: F,
    ) -> Result<Self> {
        if substeps == 0 {
            return Err(Error::invalid("substeps must be at least 1"));
        }
        let y = Axis::new(plant, &c, &d, &x0, delay_substeps, spec.encoder_step, gap)?;
        Ok(Twin {
            y,
            x: None,
            substeps,
            h: period / substeps as f64,
            period,
            inv_period: 1.0 / period,
            inv_adc: if spec.adc_step > 0.0 {
                1.0 / spec.adc_step
            } else {
                0.0
            },
            t: 0.0,
            spec,
            rng: NormalTable::new(seed),
            fluid,
            seq: 0,
            last: Sensors::default(),
            truth: Truth::default(),
        })
    }

    /// This twin with an in-line axis: its plant (same inputs and outputs as the
    /// cross-flow one's, discretized at the same internal step), its encoder and backlash
    /// (`gap`, over the plant's state);
    /// the same delay and A/D as the cross-flow axis.
    #[allow(clippy::too_many_arguments)]
    pub fn with_inline(
        mut self,
        plant: DiscreteSs,
        c: &[f64],
        d: &[f64],
        x0: &[f64],
        delay_substeps: usize,
        encoder_step: f64,
        gap: Option<Gap>,
    ) -> Result<Self> {
        self.x = Some(Axis::new(
            plant,
            c,
            d,
            x0,
            delay_substeps,
            encoder_step,
            gap,
        )?);
        Ok(self)
    }

    /// Both load cells of an axis through the A/D: noise (one uniform draw gives both cells'
    /// normals), range, resolution.
    #[inline(always)]
    fn adc_pair(&mut self, fa: f64, fb: f64) -> (f64, f64) {
        let s = self.spec;
        let (na, nb) = if s.adc_noise > 0.0 {
            let (za, zb) = self.rng.normal_pair();
            (fa + s.adc_noise * za, fb + s.adc_noise * zb)
        } else {
            (fa, fb)
        };
        let convert =
            |v: f64| quantize(v.clamp(-s.adc_range, s.adc_range), s.adc_step, self.inv_adc);
        (convert(na), convert(nb))
    }
}

impl<F: FluidModel> Twin<F> {
    /// The in-line encoder and the two drag cells through the A/D, out of line (as
    /// `Axis::step_inline`).
    #[inline(never)]
    fn inline_sensors(&mut self) -> (f64, f64) {
        let Some(ax) = &self.x else {
            return (0.0, 0.0);
        };
        let (enc, fa, fb) = (ax.encoder(), ax.out(2), ax.out(3));
        let (da, db) = self.adc_pair(fa, fb);
        (enc, da + db)
    }
}

impl<F: FluidModel> Twin<F> {
    /// The sensors as they read now.
    #[inline]
    fn sample(&mut self) -> Sensors {
        let (la, lb) = self.adc_pair(self.y.out(2), self.y.out(3));
        let (x, drag) = match self.x {
            Some(_) => self.inline_sensors(),
            // a one-axis rig's drag cell reads the fluid's in-line force
            None => (0.0, self.truth.fluid_drag),
        };
        self.seq += 1;
        self.last = Sensors {
            seq: self.seq,
            y: self.y.encoder(),
            x,
            lift_a: la,
            lift_b: lb,
            drag,
            u: self.last.u,
        };
        self.last
    }
}

impl<F: FluidModel> Hardware for Twin<F> {
    #[inline]
    fn read(&mut self, s: &mut Sensors) -> Result<(), HardwareFault> {
        *s = self.sample();
        Ok(())
    }

    #[inline]
    fn write(&mut self, v_cmd: &Axes) -> Result<(), HardwareFault> {
        self.y.v_now = v_cmd[0];
        if let Some(x) = &mut self.x {
            x.v_now = v_cmd[1];
        }
        Ok(())
    }
}

impl<F: FluidModel> Simulated for Twin<F> {
    fn advance(&mut self, carriage_speed: f64) {
        for sub in 0..self.substeps {
            self.y.pass_command();
            if let Some(x) = &mut self.x {
                x.pass_command();
            }
            if sub == 0 {
                // the fluid evolves on timescales of a second: once per control period, held
                // over its substeps like the other inputs, is ample and halves its cost
                let (yc, ycdot) = self.y.cylinder(self.inv_period);
                let (xc, xcdot) = match &mut self.x {
                    Some(x) => x.cylinder(self.inv_period),
                    None => (0.0, 0.0),
                };
                let (fa, fb, fd) = self.fluid.force(
                    self.t,
                    self.period,
                    &[yc, xc],
                    &[ycdot, xcdot],
                    carriage_speed,
                );
                self.y.u[2] = fa;
                self.y.u[3] = fb;
                if let Some(x) = &mut self.x {
                    // each end's drag cell carries half the in-line force
                    x.u[2] = 0.5 * fd;
                    x.u[3] = 0.5 * fd;
                }
                self.truth.fluid_lift = fa + fb;
                self.truth.fluid_drag = fd;
            }
            self.y.step();
            if let Some(x) = &mut self.x {
                x.step_inline();
            }
            self.t += self.h;
        }
        self.last.u = carriage_speed;
        self.truth.y = self.y.out(0);
        self.truth.y_c = self.y.out(1);
        if let Some(x) = &self.x {
            self.truth.x = x.out(0);
            self.truth.x_c = x.out(1);
        }
    }

    #[inline]
    fn truth(&self) -> Truth {
        self.truth
    }
}

/// The twin as the run configuration gives it: the rig's plant discretized by Python.
#[derive(Debug, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TwinConfig {
    /// Φ, Γ of the rig for one internal step, row by row; C, D of its outputs.
    pub phi: Vec<Vec<f64>>,
    pub gamma: Vec<Vec<f64>>,
    pub c: Vec<Vec<f64>>,
    pub d: Vec<Vec<f64>>,
    pub x0: Vec<f64>,
    /// Internal steps per control period.
    pub substeps: usize,
    /// The loop's delay after the ZOH's half period, in internal steps.
    pub delay_substeps: usize,
    pub sensors: SensorSpec,
    /// The drive's backlash: its open mode over the plant's state (x, δ); none without one.
    #[serde(default)]
    pub gap: Option<Box<GapConfig>>,
    pub seed: u64,
    pub fluid: FluidConfig,
    /// The in-line axis's plant, on a two-axis twin.
    #[serde(default)]
    pub inline: Option<AxisTwinConfig>,
}

/// The in-line axis of the twin: its plant in the cross-flow plant's form, discretized at the
/// same internal step, and its encoder.
#[derive(Debug, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AxisTwinConfig {
    pub phi: Vec<Vec<f64>>,
    pub gamma: Vec<Vec<f64>>,
    pub c: Vec<Vec<f64>>,
    pub d: Vec<Vec<f64>>,
    pub x0: Vec<f64>,
    pub encoder_step: f64,
    #[serde(default)]
    pub gap: Option<Box<GapConfig>>,
}

/// A drive's backlash as the twin takes it (vivrig.twin.backlash): the open mode's Φ, Γ over
/// the engaged plant's state (x, δ), its δ̇ as weights on that state and on the inputs, and
/// half the gap.
#[derive(Debug, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GapConfig {
    pub phi: Vec<Vec<f64>>,
    pub gamma: Vec<Vec<f64>>,
    pub rate_x: Vec<f64>,
    pub rate_u: [f64; N_INPUTS],
    pub half_gap: f64,
}

impl GapConfig {
    /// The gap, starting from δ = the initial state's last value.
    fn build(&self, x0: &[f64], at: &str) -> Result<Gap> {
        Gap::new(
            plant(&self.phi, &self.gamma, &format!("{at}gap."))?,
            self.rate_x.clone(),
            self.rate_u,
            self.half_gap,
            x0.last().copied().unwrap_or(0.0),
        )
    }
}

/// Row-major matrix from rows, every row `cols` long; the error names the field.
fn flat(rows: &[Vec<f64>], cols: usize, what: &str) -> Result<Vec<f64>> {
    if rows.iter().any(|r| r.len() != cols) {
        return Err(Error::config(
            what,
            format!("every row needs {cols} values"),
        ));
    }
    Ok(rows.concat())
}

fn plant(phi: &[Vec<f64>], gamma: &[Vec<f64>], at: &str) -> Result<DiscreteSs> {
    let n = phi.len();
    let m = gamma.first().map_or(0, Vec::len);
    DiscreteSs::new(
        n,
        m,
        flat(phi, n, &format!("{at}phi"))?,
        flat(gamma, m, &format!("{at}gamma"))?,
    )
}

impl TwinConfig {
    /// The twin at `period`; with `two_axis`, its in-line plant too (which it must then have).
    pub fn build(&self, period: f64, two_axis: bool) -> Result<Twin<Fluid>> {
        let p = plant(&self.phi, &self.gamma, "")?;
        let n = p.states();
        let twin = Twin::new(
            p,
            flat(&self.c, n, "c")?,
            flat(&self.d, N_INPUTS, "d")?,
            self.x0.clone(),
            self.substeps,
            period,
            self.delay_substeps,
            self.sensors,
            self.gap
                .as_ref()
                .map(|g| g.build(&self.x0, ""))
                .transpose()?,
            self.seed,
            self.fluid.build().map_err(|e| e.at("fluid"))?,
        )?;
        match (&self.inline, two_axis) {
            (Some(x), true) => {
                let p = plant(&x.phi, &x.gamma, "inline.")?;
                let n = p.states();
                twin.with_inline(
                    p,
                    &flat(&x.c, n, "inline.c")?,
                    &flat(&x.d, N_INPUTS, "inline.d")?,
                    &x.x0,
                    self.delay_substeps,
                    x.encoder_step,
                    x.gap
                        .as_ref()
                        .map(|g| g.build(&x.x0, "inline."))
                        .transpose()?,
                )
            }
            (None, false) => Ok(twin),
            (None, true) => Err(Error::config(
                "inline",
                "a two-axis law (law.inline) needs the twin's in-line plant",
            )),
            (Some(_), false) => Err(Error::config(
                "inline",
                "an in-line plant with no in-line law (law.inline) would never move",
            )),
        }
    }
}
