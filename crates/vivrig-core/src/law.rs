//! The control law the loop runs: the virtual structure inside the rig's compensation
//! (docs/design.md, "Compensation and structure").
//!
//! The paper's controller (Eq. 29) maps the filtered force F_f to the velocity command v_c as
//! C = s Q̂⁻¹Λ / [(M s² + B s + K) r₁r₂ − M̂_c s²]. It factors into a structure and what the
//! rig needs around it:
//!
//! ```text
//!   structure     M ẍ + B ẋ + K x = F_s                 (behind the `Structure` trait)
//!   inertia term  F_s = F_f + M̂_c R(s) ẍ,  R = 1/(r₁r₂)   (Eq. 29 only; `auto` puts M̂_c in M)
//!   compensation  v_c = G(s) ẋ,  G = Q̂⁻¹Λ/(r₁r₂) = d₁ s + H(s)
//! ```
//!
//! G inverts the amplifier's filter and (with Λ) the loop's delay; where it is improper by one
//! order (`auto`), its `d₁ s` part acts on the structure's acceleration, which every
//! second-order structure gives directly. The structure sees the force, so a nonlinear or
//! two-axis structure replaces only the structure; the compensation stays the rig's.
//!
//! Everything is discretized by Tustin with the same pre-warping, so for the linear
//! structure the law equals the Tustin image of Eq. 29 (the substitution commutes with the
//! interconnection). The algebraic loop the inertia term closes is solved exactly each tick:
//! each part reports its output as an affine function of this tick's input.

use crate::error::{Error, Result};
use crate::lti::SosCascade;
use crate::structure::Structure;
use crate::{mad, Axes, AXES};

/// What the rig needs around the structure on one axis (module docs): G = d₁ s + H(s) on
/// the structure's motion and, for Eq. 29, the inertia term M̂_c R(s) on its acceleration.
#[derive(Clone, Debug)]
pub struct Compensation {
    pub output: SosCascade,
    pub d1: f64,
    pub inertia: Option<SosCascade>,
}

impl Compensation {
    /// No compensation: the command is the structure's velocity.
    pub fn identity() -> Self {
        Compensation {
            output: SosCascade::new(&[]).expect("an empty cascade"),
            d1: 0.0,
            inertia: None,
        }
    }
}

/// The control law of one run: force on each axis in, velocity command out.
pub trait Law: Send + Sync {
    fn step(&mut self, t: f64, force: &Axes) -> Axes;
    /// Put the law at rest under a constant force (a pluck's hold).
    fn settle(&mut self, force: &Axes);
    /// The power its structure's harvester absorbs now [W] (`Structure::harvested_power`).
    fn harvested_power(&self) -> f64 {
        0.0
    }
}

/// The compensation as the run configuration gives it, discretized by Python.
#[derive(Debug, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CompensationConfig {
    /// H(s) of G = d₁ s + H(s), discretized, on the structure's velocity.
    pub output_sos: Vec<[f64; 6]>,
    /// d₁ [s], on the structure's acceleration.
    pub d1: f64,
    /// M̂_c R(s) on the structure's acceleration, added to its force; empty for none.
    pub inertia_sos: Vec<[f64; 6]>,
}

impl CompensationConfig {
    /// The compensation, its cascades checked stable; an error names the cascade.
    pub fn build(&self) -> Result<Compensation> {
        let cascade = |rows: &[[f64; 6]], what: &str| -> Result<SosCascade> {
            let c = SosCascade::new(rows).map_err(|e| Error::config(what, e.to_string()))?;
            c.require_stable()
                .map_err(|e| Error::config(what, e.to_string()))?;
            Ok(c)
        };
        Ok(Compensation {
            output: cascade(&self.output_sos, "output_sos")?,
            d1: self.d1,
            inertia: if self.inertia_sos.is_empty() {
                None
            } else {
                Some(cascade(&self.inertia_sos, "inertia_sos")?)
            },
        })
    }
}

/// A structure inside the rig's compensation. Generic so that a known structure (`Linear`)
/// is stepped without a virtual call; any other comes as `Box<dyn Structure>`.
pub struct Controller<S: Structure = Box<dyn Structure>> {
    structure: S,
    comp: [Compensation; AXES],
    axes: usize,
    // 1/(1 − gr·ga) of the inertia loop, kept while the structure's ga is unchanged (always,
    // for a linear one): a division off the loop's critical path
    loop_gain: [(f64, f64); AXES],
}

impl<S: Structure> Controller<S> {
    pub fn new(structure: S, comp: Vec<Compensation>) -> Result<Self> {
        let n = structure.axes();
        if comp.len() != n {
            return Err(Error::invalid(format!(
                "compensation: {} axes given for a structure with {n}",
                comp.len()
            )));
        }
        let mut all = [Compensation::identity(), Compensation::identity()];
        for (slot, c) in all.iter_mut().zip(comp) {
            *slot = c;
        }
        Ok(Controller {
            structure,
            comp: all,
            axes: n,
            loop_gain: [(f64::NAN, 1.0); AXES],
        })
    }
}

impl<S: Structure> Law for Controller<S> {
    #[inline]
    fn step(&mut self, _t: f64, force: &Axes) -> Axes {
        // Every part's output is affine in this tick's input, with coefficients from its state
        // alone: the command is formed first, as one multiply-add on the force (the loop's
        // critical path runs through it), and the states are advanced after.
        let mut f_s = *force;
        let mut out = [0.0; AXES];
        for i in 0..self.axes {
            let c = &self.comp[i];
            let m = self.structure.affine(i);
            let (h0, hg) = c.output.affine();
            // F_s = (F + k0)·inv: the inertia term M̂_c R ẍ closed around the structure
            let (k0, inv) = match &c.inertia {
                Some(inertia) => {
                    let (g0, gr) = inertia.affine();
                    let (ga, inv) = &mut self.loop_gain[i];
                    if *ga != m.ga {
                        (*ga, *inv) = (m.ga, 1.0 / (1.0 - gr * m.ga));
                    }
                    (mad(gr, m.a0, g0), *inv)
                }
                None => (0.0, 1.0),
            };
            // v_c = h0 + hg·v + d1·a with v, a affine in F_s
            let slope = mad(hg, m.gv, c.d1 * m.ga) * inv;
            let base = mad(slope, k0, mad(hg, m.v0, mad(c.d1, m.a0, h0)));
            out[i] = mad(slope, force[i], base);
            f_s[i] = (force[i] + k0) * inv;
        }
        let (v, a) = self.structure.step(&f_s);
        for i in 0..self.axes {
            let c = &mut self.comp[i];
            if let Some(inertia) = &mut c.inertia {
                inertia.step(a[i]);
            }
            c.output.step(v[i]);
        }
        out
    }

    fn harvested_power(&self) -> f64 {
        self.structure.harvested_power()
    }

    fn settle(&mut self, force: &Axes) {
        self.structure.settle(force);
        for c in &mut self.comp {
            c.output.settle(0.0);
            if let Some(inertia) = &mut c.inertia {
                inertia.settle(0.0);
            }
        }
    }
}

impl Law for Box<dyn Law> {
    #[inline]
    fn step(&mut self, t: f64, force: &Axes) -> Axes {
        (**self).step(t, force)
    }

    fn settle(&mut self, force: &Axes) {
        (**self).settle(force)
    }

    fn harvested_power(&self) -> f64 {
        (**self).harvested_power()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::structure::linear::Linear;

    fn ref_structure() -> (f64, f64, f64) {
        // m* = 4 on the reference cylinder's displaced mass, ω_n = 5 rad/s, ζ = 0.01
        let m = 4.0 * 1000.0 * std::f64::consts::PI * 0.0381f64.powi(2) / 4.0 * 0.61;
        (m, 2.0 * 0.01 * 5.0 * m, 25.0 * m)
    }

    #[test]
    fn inertia_loop_is_solved_exactly() {
        // with G = 1 and R = M̂ (a constant), F_s = F + M̂ ẍ: the structure behaves as mass
        // M − M̂, which is what a law with that mass and no inertia term gives
        let (m, b, k) = ref_structure();
        let m_hat = 0.3 * m;
        let gain = SosCascade::new(&[[m_hat, 0.0, 0.0, 1.0, 0.0, 0.0]]).unwrap();
        let comp = Compensation {
            output: SosCascade::new(&[]).unwrap(),
            d1: 0.0,
            inertia: Some(gain),
        };
        // one through the trait object, one statically: the same law either way
        let boxed: Box<dyn Structure> = Box::new(Linear::new(m, b, k, 1e-3, 5.0).unwrap());
        let mut with = Controller::new(boxed, vec![comp]).unwrap();
        let lighter = Linear::new(m - m_hat, b, k, 1e-3, 5.0).unwrap();
        let mut reduced = Controller::new(lighter, vec![Compensation::identity()]).unwrap();
        for i in 0..2000 {
            let f = [(i as f64 * 0.01).sin(), 0.0];
            let (p, q) = (with.step(0.0, &f)[0], reduced.step(0.0, &f)[0]);
            assert!((p - q).abs() < 1e-12 * (1.0 + q.abs()), "{p} vs {q} at {i}");
        }
    }
}
