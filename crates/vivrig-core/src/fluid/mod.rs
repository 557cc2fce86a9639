//! The fluid: the force on the cylinder from its motion and the flow, behind one trait. One
//! room per model, each with one `build()` from its configuration:
//!
//! - `air`: no force worth modelling (the tank drained, the paper's frequency-response tests)
//! - `water`: the wake-synchronization model of towed runs
//!
//! The twin (`twin.rs`) and the rig-free run (`rigfree.rs`) are generic over
//! [`FluidModel`], so neither knows a model. Adding a model: a module here with its
//! parameters and `build()`, a variant of [`FluidConfig`] and [`Fluid`] (docs/architecture.md).

pub mod air;
pub mod water;

use crate::error::Result;
use crate::tagged::tagged_enum;
use crate::Axes;

pub use air::Air;
pub use water::{Water, WaterParams};

/// Cross-flow force on each half of the cylinder and in-line force, from the cylinder's
/// kinematics and the flow.
pub trait FluidModel {
    /// The cylinder's position and velocity on each axis, `pos` [m] and `vel` [m/s]
    /// (cross-flow y, in-line x: 0 where it does not move), carriage speed `u` [m/s], time `t`
    /// [s], step `h` [s]; returns (lift_a, lift_b, drag) [N].
    fn force(&mut self, t: f64, h: f64, pos: &Axes, vel: &Axes, u: f64) -> (f64, f64, f64);
}

/// The fluid a run is configured with (`{"kind": "water", ...}`).
#[derive(Debug, Clone, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum FluidConfig {
    /// Air: no force worth modelling.
    Air,
    Water(Box<WaterParams>),
}

tagged_enum!(FluidConfig { "air" => Air, "water" => Water(Box<WaterParams>) });

impl FluidConfig {
    pub fn build(&self) -> Result<Fluid> {
        Ok(match self {
            FluidConfig::Air => Fluid::Air(Air),
            FluidConfig::Water(p) => Fluid::Water(Box::new(Water::new(**p)?)),
        })
    }
}

/// The fluid a run is configured with, chosen at run time and called without a virtual call.
pub enum Fluid {
    Air(Air),
    Water(Box<Water>),
}

impl FluidModel for Fluid {
    #[inline]
    fn force(&mut self, t: f64, h: f64, pos: &Axes, vel: &Axes, u: f64) -> (f64, f64, f64) {
        match self {
            Fluid::Air(a) => a.force(t, h, pos, vel, u),
            Fluid::Water(w) => w.force(t, h, pos, vel, u),
        }
    }
}
