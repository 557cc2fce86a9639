//! The paper's structure, M ẍ + B ẋ + K x = F (Eq. 23 with its mass), on one axis.

use super::{tustin_constant, Affine, Structure};
use crate::error::{Error, Result};
use crate::{mad, Axes};

/// M ẍ + B ẋ + K x = F [kg, N·s/m, N/m].
#[derive(Clone, Copy, Debug, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LinearConfig {
    pub mass: f64,
    pub damping: f64,
    pub stiffness: f64,
}

impl LinearConfig {
    /// The structure at `period`, Tustin pre-warped at `prewarp` [rad/s].
    pub fn build(&self, period: f64, prewarp: f64) -> Result<Linear> {
        Linear::new(self.mass, self.damping, self.stiffness, period, prewarp)
    }
}

/// The linear spring, dashpot and mass of the paper, on the cross-flow axis: ẋ/F and ẍ/F
/// Tustin-discretized, which share their denominator D(z), realised as one direct-form-II
/// section with two outputs: w_k = F_k/d0 − a1 w_{k−1} − a2 w_{k−2},
/// v = c (w_k − w_{k−2}), a = c² (w_k − 2 w_{k−1} + w_{k−2}).
#[derive(Clone, Debug)]
pub struct Linear {
    inv_d0: f64,
    a: [f64; 2],
    c: f64,
    w: [f64; 2], // w_{k−1}, w_{k−2}
}

impl Linear {
    pub fn new(mass: f64, damping: f64, stiffness: f64, period: f64, prewarp: f64) -> Result<Self> {
        if !(mass > 0.0 && damping >= 0.0 && stiffness >= 0.0) {
            return Err(Error::invalid(format!(
                "structure: mass {mass} kg must be > 0, damping {damping} N·s/m and stiffness \
                 {stiffness} N/m >= 0"
            )));
        }
        let c = tustin_constant(period, prewarp)?;
        // (M s² + B s + K) at s = c(z−1)/(z+1), times (z+1)², in powers of z⁻¹
        let (mc2, bc) = (mass * c * c, damping * c);
        let d0 = mc2 + bc + stiffness;
        Ok(Linear {
            inv_d0: 1.0 / d0,
            a: [2.0 * (stiffness - mc2) / d0, (mc2 - bc + stiffness) / d0],
            c,
            w: [0.0; 2],
        })
    }

    /// The two transfer functions as sections `[b0, b1, b2, 1, a1, a2]`: velocity per force,
    /// acceleration per force.
    pub fn sections(&self) -> [[f64; 6]; 2] {
        let (c, k, [a1, a2]) = (self.c, self.inv_d0, self.a);
        [
            [c * k, 0.0, -c * k, 1.0, a1, a2],
            [c * c * k, -2.0 * c * c * k, c * c * k, 1.0, a1, a2],
        ]
    }

    /// w_k for a force of zero this tick.
    #[inline]
    fn w_free(&self) -> f64 {
        -self.a[0] * self.w[0] - self.a[1] * self.w[1]
    }
}

impl Structure for Linear {
    fn axes(&self) -> usize {
        1
    }

    fn affine(&self, axis: usize) -> Affine {
        if axis != 0 {
            return Affine::default();
        }
        let (c, w0) = (self.c, self.w_free());
        Affine {
            v0: c * (w0 - self.w[1]),
            gv: c * self.inv_d0,
            a0: c * c * (w0 - 2.0 * self.w[0] + self.w[1]),
            ga: c * c * self.inv_d0,
        }
    }

    #[inline]
    fn step(&mut self, force: &Axes) -> (Axes, Axes) {
        let w = mad(force[0], self.inv_d0, self.w_free());
        let c = self.c;
        let v = c * (w - self.w[1]);
        let a = c * c * (w - 2.0 * self.w[0] + self.w[1]);
        self.w = [w, self.w[0]];
        ([v, 0.0], [a, 0.0])
    }

    fn settle(&mut self, force: &Axes) {
        let w = force[0] * self.inv_d0 / (1.0 + self.a[0] + self.a[1]);
        self.w = [w, w];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ref_structure() -> (f64, f64, f64) {
        // m* = 4 on the reference cylinder's displaced mass, ω_n = 5 rad/s, ζ = 0.01
        let m = 4.0 * 1000.0 * std::f64::consts::PI * 0.0381f64.powi(2) / 4.0 * 0.61;
        (m, 2.0 * 0.01 * 5.0 * m, 25.0 * m)
    }

    #[test]
    fn linear_structure_rests_at_f_over_k_and_rings_at_omega_n() {
        let (m, b, k) = ref_structure();
        let mut s = Linear::new(m, b, k, 1e-3, 5.0).unwrap();
        let f = 2.0;
        s.settle(&[f, 0.0]);
        let (v, a) = s.step(&[f, 0.0]);
        // at rest to rounding: 1e-12 m/s is 10 nm of drift over three hours
        assert!(v[0].abs() < 1e-12 && a[0].abs() < 1e-9);
        // release: integrate the velocity; the position starts at F/K and decays at ζ ω_n
        let mut x = f / k;
        let mut peaks = Vec::new();
        let (mut prev_v, t_end) = (0.0, 20.0);
        for i in 0..(t_end / 1e-3) as usize {
            let (v, _) = s.step(&[0.0, 0.0]);
            x += 0.5 * (v[0] + prev_v) * 1e-3; // trapezoid: the integral Tustin implies
            if prev_v > 0.0 && v[0] <= 0.0 {
                peaks.push((i as f64 * 1e-3, x));
            }
            prev_v = v[0];
        }
        let periods: Vec<f64> = peaks.windows(2).map(|w| w[1].0 - w[0].0).collect();
        let mean = periods.iter().sum::<f64>() / periods.len() as f64;
        let omega_d = 5.0 * (1.0f64 - 1e-4).sqrt();
        assert!((mean - 2.0 * std::f64::consts::PI / omega_d).abs() < 2e-3);
        let decay =
            (peaks[0].1 / peaks[peaks.len() - 1].1).ln() / (peaks[peaks.len() - 1].0 - peaks[0].0);
        assert!((decay / (0.01 * 5.0) - 1.0).abs() < 0.02, "decay {decay}");
    }

    #[test]
    fn affine_prediction_is_what_step_gives() {
        let (m, b, k) = ref_structure();
        let mut s = Linear::new(m, b, k, 1e-3, 5.0).unwrap();
        for i in 0..50 {
            let f = (i as f64 * 0.37).sin();
            let p = s.affine(0);
            let (v, a) = s.step(&[f, 0.0]);
            assert!((p.v0 + p.gv * f - v[0]).abs() < 1e-14);
            assert!((p.a0 + p.ga * f - a[0]).abs() < 1e-12);
        }
    }
}
