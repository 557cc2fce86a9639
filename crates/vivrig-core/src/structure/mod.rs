//! The virtual structure: force in, motion out, one control period at a time, behind one
//! trait. One room per kind, each with one `build()` from its configuration:
//!
//! - `linear`: the paper's M ẍ + B ẋ + K x = F
//! - `nonlinear`: M ẍ + d(ẋ) + r(x) = F, nonlinear springs and damping laws
//! - `two_axis`: a cross-flow and an in-line structure side by side
//!
//! Adding a kind: a module here with its configuration and `build()`, and a variant of
//! `StructureConfig` (docs/architecture.md).

pub mod linear;
pub mod nonlinear;
pub mod two_axis;

use crate::error::{Error, Result};
use crate::tagged::tagged_enum;
use crate::Axes;

pub use linear::{Linear, LinearConfig};
pub use nonlinear::{Nonlinear, NonlinearConfig};
pub use two_axis::TwoAxis;

/// The structure's velocity and acceleration this tick as affine functions of this tick's
/// force: v = v0 + gv·F, a = a0 + ga·F.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Affine {
    pub v0: f64,
    pub gv: f64,
    pub a0: f64,
    pub ga: f64,
}

/// A simulated structure: force in, motion out, one control period at a time. `step` must
/// give exactly the motion `affine` announced for the force it is given.
pub trait Structure: Send + Sync {
    /// How many axes move (1: cross-flow only).
    fn axes(&self) -> usize;
    fn affine(&self, axis: usize) -> Affine;
    /// Advance one period under `force` [N]; returns (velocity [m/s], acceleration [m/s²]).
    fn step(&mut self, force: &Axes) -> (Axes, Axes);
    /// Put the structure at rest under a constant force.
    fn settle(&mut self, force: &Axes);
    /// The power a harvester load in the structure absorbs now [W]; none in most.
    fn harvested_power(&self) -> f64 {
        0.0
    }
}

/// The bilinear substitution s = c (z − 1)/(z + 1), c = ω_p / tan(ω_p T/2): Tustin pre-warped
/// at ω_p [rad/s] for the period T [s].
pub fn tustin_constant(period: f64, prewarp: f64) -> Result<f64> {
    let nyquist = std::f64::consts::PI / period;
    if !(period > 0.0 && prewarp > 0.0 && prewarp < nyquist) {
        return Err(Error::invalid(format!(
            "prewarp: {prewarp} rad/s must lie in (0, π/T) = (0, {nyquist:.6}) for T = {period} s"
        )));
    }
    Ok(prewarp / (0.5 * prewarp * period).tan())
}

/// r(y), r'(y), d(v), d'(v) at given positions and velocities [N, N/m, N, N·s/m].
pub type Forces = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);

/// A structure on one axis, as the run configuration names it (`{"kind": "linear", ...}`).
#[derive(Debug, Clone, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum StructureConfig {
    /// M ẍ + B ẋ + K x = F [kg, N·s/m, N/m].
    Linear(LinearConfig),
    /// M ẍ + d(ẋ) + r(x) = F (docs/structures.md).
    Nonlinear(NonlinearConfig),
}

tagged_enum!(StructureConfig {
    "linear" => Linear(LinearConfig),
    "nonlinear" => Nonlinear(NonlinearConfig),
});

impl StructureConfig {
    /// The structure this configures at `period`, Tustin pre-warped at `prewarp`.
    pub fn build(&self, period: f64, prewarp: f64) -> Result<Box<dyn Structure>> {
        Ok(match self {
            StructureConfig::Linear(c) => Box::new(c.build(period, prewarp)?),
            StructureConfig::Nonlinear(c) => Box::new(c.build(period, prewarp)?),
        })
    }

    /// The same structure with `extra` kilograms more mass (a rig-free run's potential added
    /// mass, which sits with the structure's own on the left of its equation).
    pub fn with_added_mass(&self, extra: f64) -> Self {
        let mut c = self.clone();
        match &mut c {
            StructureConfig::Linear(l) => l.mass += extra,
            StructureConfig::Nonlinear(n) => n.mass += extra,
        }
        c
    }

    /// This structure's spring and damper as the general law: r(y), d(v).
    pub fn laws(&self) -> Result<(nonlinear::Spring, nonlinear::Damper)> {
        Ok(match self {
            StructureConfig::Linear(l) => (
                nonlinear::Spring::Linear { k: l.stiffness },
                nonlinear::Damper {
                    linear: l.damping,
                    ..nonlinear::Damper::default()
                },
            ),
            StructureConfig::Nonlinear(n) => (n.spring.build()?, n.damper.build()?),
        })
    }

    /// The spring's force r(y) and slope at each position, the damper's d(v) and slope at each
    /// velocity, as the loop evaluates them (the design's describing function reads these).
    pub fn forces(&self, y: &[f64], v: &[f64]) -> Result<Forces> {
        let (spring, damper) = self.laws()?;
        let (r, dr) = y.iter().map(|&x| spring.eval(x)).unzip();
        let (d, dd) = v.iter().map(|&u| damper.eval(u)).unzip();
        Ok((r, dr, d, dd))
    }

    pub fn mass(&self) -> f64 {
        match self {
            StructureConfig::Linear(l) => l.mass,
            StructureConfig::Nonlinear(n) => n.mass,
        }
    }
}

impl Structure for Box<dyn Structure> {
    fn axes(&self) -> usize {
        (**self).axes()
    }

    fn affine(&self, axis: usize) -> Affine {
        (**self).affine(axis)
    }

    fn step(&mut self, force: &Axes) -> (Axes, Axes) {
        (**self).step(force)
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

    #[test]
    fn prewarp_outside_nyquist_is_refused() {
        assert!(tustin_constant(1e-3, 4000.0).is_err());
        assert!(linear::Linear::new(1.0, 0.0, 1.0, 1e-3, 0.0).is_err());
        assert!(linear::Linear::new(0.0, 0.0, 1.0, 1e-3, 5.0).is_err());
    }
}
