//! The digital twin: the continuous rig (motion board, delay, PD servo, motor, gear,
//! three-mass structure on its spring, inertial pickup, two load cells with analog
//! Butterworth amplifiers) stepped exactly for held inputs at `substeps` per control period,
//! with the sensors a real rig has: encoder resolution, backlash, A/D range, resolution
//! and noise.
//!
//! The linear part arrives from Python already discretized (Φ, Γ by the matrix
//! exponential), with inputs in this order:
//!   0  v      velocity command reaching the motion board (after the delay) [m/s]
//!   1  e_enc  encoder error y_enc − y seen by the PD servo (quantization, backlash) [m]
//!   2  F_a    fluid lift on end a of the cylinder [N]
//!   3  F_b    fluid lift on end b [N]
//! and output rows y, y_c, F_k,a (filtered), F_k,b (filtered), all functions of the state
//! alone (D = 0).

use crate::fluid::FluidModel;
use crate::io::{Backend, Sensors, Truth};
use crate::lti::DiscreteSs;
use crate::rng::NormalTable;
use crate::structure::Axes;

pub const N_INPUTS: usize = 4;
pub const N_OUTPUTS: usize = 4;

#[derive(Clone, Copy, Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// Encoder resolution [m]; 0 for an ideal encoder.
    pub encoder_step: f64,
    /// Backlash width [m]; 0 for none.
    pub backlash: f64,
    /// A/D full-scale range ± [N]; readings clip there.
    pub adc_range: f64,
    /// A/D resolution [N]; 0 for an ideal converter.
    pub adc_step: f64,
    /// Gaussian noise at the A/D input, standard deviation [N].
    pub adc_noise: f64,
}

pub struct Twin<F: FluidModel> {
    plant: DiscreteSs,
    c_cols: Vec<f64>, // column-major N_OUTPUTS × n
    /// Where every output row of C has a single non-zero entry (the twin's do), its index
    /// and weight, so that outputs cost one multiply each instead of a dot product.
    c_sparse: Option<[(usize, f64); N_OUTPUTS]>,
    y_out: [f64; N_OUTPUTS],
    u: [f64; N_INPUTS],
    substeps: usize,
    h: f64,
    period: f64,
    inv_period: f64,
    inv_enc: f64,
    inv_adc: f64,
    t: f64,
    delay: Vec<f64>, // ring of commands, length = delay_substeps + 1
    delay_pos: usize,
    v_now: f64,
    play: f64, // backlash play-operator state
    yc_prev: f64,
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
        mut plant: DiscreteSs,
        c: Vec<f64>,
        d: Vec<f64>,
        x0: Vec<f64>,
        substeps: usize,
        period: f64,
        delay_substeps: usize,
        spec: SensorSpec,
        seed: u64,
        fluid: F,
    ) -> Result<Self, String> {
        let n = plant.states();
        if plant.inputs() != N_INPUTS {
            return Err(format!(
                "the twin plant needs {N_INPUTS} inputs, got {}",
                plant.inputs()
            ));
        }
        if c.len() != N_OUTPUTS * n || d.len() != N_OUTPUTS * N_INPUTS || x0.len() != n {
            return Err("twin output matrices or initial state have the wrong size".into());
        }
        if d.iter().any(|v| *v != 0.0) {
            // the rig's outputs (positions, filtered forces) are states: no feed-through
            return Err("the twin plant must be strictly proper (D = 0)".into());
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
        if substeps == 0 {
            return Err("substeps must be at least 1".into());
        }
        plant.set_state(&x0)?;
        let mut t = Twin {
            plant,
            c_cols,
            c_sparse: if is_sparse { Some(sparse) } else { None },
            y_out: [0.0; N_OUTPUTS],
            u: [0.0; N_INPUTS],
            substeps,
            h: period / substeps as f64,
            period,
            inv_period: 1.0 / period,
            inv_enc: if spec.encoder_step > 0.0 {
                1.0 / spec.encoder_step
            } else {
                0.0
            },
            inv_adc: if spec.adc_step > 0.0 {
                1.0 / spec.adc_step
            } else {
                0.0
            },
            t: 0.0,
            delay: vec![0.0; delay_substeps + 1],
            delay_pos: 0,
            v_now: 0.0,
            play: 0.0,
            yc_prev: 0.0,
            spec,
            rng: NormalTable::new(seed),
            fluid,
            seq: 0,
            last: Sensors::default(),
            truth: Truth::default(),
        };
        t.update_outputs();
        let y0 = t.out(0);
        t.play = y0;
        t.yc_prev = t.out(1);
        t.update_encoder_error(y0);
        Ok(t)
    }

    #[inline]
    fn out(&self, row: usize) -> f64 {
        self.y_out[row]
    }

    /// Outputs C x for the current state, all four at once (one vector multiply-add per
    /// state), cached until the state changes.
    #[inline]
    fn update_outputs(&mut self) {
        if let Some(sp) = &self.c_sparse {
            for (y, (j, w)) in self.y_out.iter_mut().zip(sp) {
                *y = w * self.plant.state()[*j];
            }
            return;
        }
        let mut y = [0.0; N_OUTPUTS];
        for (col, xj) in self.c_cols.chunks_exact(N_OUTPUTS).zip(self.plant.state()) {
            for (a, c) in y.iter_mut().zip(col) {
                *a += c * xj;
            }
        }
        self.y_out = y;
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

    /// Encoder reading of a true bracket position: the motor leads the slide through the
    /// backlash (a play operator of width b), then the count is quantized.
    fn encoder(&mut self, y: f64) -> f64 {
        let half = 0.5 * self.spec.backlash;
        self.play = self.play.clamp(y - half, y + half);
        let motor = y + (y - self.play);
        Self::quantize(motor, self.spec.encoder_step, self.inv_enc)
    }

    fn update_encoder_error(&mut self, y: f64) {
        let enc = self.encoder(y);
        self.u[1] = enc - y;
    }

    /// Both load cells through the A/D: noise (one uniform draw gives both cells' normals),
    /// range, resolution.
    fn adc_pair(&mut self, fa: f64, fb: f64) -> (f64, f64) {
        let s = self.spec;
        let (na, nb) = if s.adc_noise > 0.0 {
            let (za, zb) = self.rng.normal_pair();
            (fa + s.adc_noise * za, fb + s.adc_noise * zb)
        } else {
            (fa, fb)
        };
        let convert =
            |v: f64| Self::quantize(v.clamp(-s.adc_range, s.adc_range), s.adc_step, self.inv_adc);
        (convert(na), convert(nb))
    }
}

impl<F: FluidModel> Backend for Twin<F> {
    fn read(&mut self) -> Sensors {
        let y = self.out(0);
        let (la, lb) = self.adc_pair(self.out(2), self.out(3));
        self.seq += 1;
        let y_enc = y + self.u[1];
        self.last = Sensors {
            seq: self.seq,
            y: y_enc,
            x: 0.0,
            lift_a: la,
            lift_b: lb,
            drag: self.truth.fluid_drag,
            u: self.last.u,
        };
        self.last
    }

    fn write(&mut self, v_cmd: &Axes) {
        // one axis: the twin's rig moves cross-flow only
        self.v_now = v_cmd[0];
    }

    fn advance(&mut self, carriage_speed: f64) {
        let len = self.delay.len();
        for sub in 0..self.substeps {
            // the command written this tick reaches the board `delay_substeps` later
            self.delay[self.delay_pos] = self.v_now;
            let oldest = if self.delay_pos + 1 == len {
                0
            } else {
                self.delay_pos + 1
            };
            self.u[0] = self.delay[oldest];
            self.delay_pos = oldest;
            let y = self.out(0);
            if sub == 0 {
                // the fluid evolves on timescales of a second: once per control period, held
                // over its substeps like the other inputs, is ample and halves its cost
                let yc = self.out(1);
                let ycdot = (yc - self.yc_prev) * self.inv_period;
                self.yc_prev = yc;
                let (fa, fb, fd) = self
                    .fluid
                    .force(self.t, self.period, yc, ycdot, carriage_speed);
                self.u[2] = fa;
                self.u[3] = fb;
                self.truth = Truth {
                    y,
                    y_c: yc,
                    fluid_lift: fa + fb,
                    fluid_drag: fd,
                };
            }
            self.update_encoder_error(y);
            self.plant.step(&self.u);
            self.update_outputs();
            self.t += self.h;
        }
        self.last.u = carriage_speed;
        let (y, yc) = (self.out(0), self.out(1));
        self.truth.y = y;
        self.truth.y_c = yc;
    }

    fn truth(&self) -> Option<Truth> {
        Some(self.truth)
    }
}
