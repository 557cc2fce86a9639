//! Air: no fluid force worth modelling on a cylinder oscillating at a few rad/s.

use super::FluidModel;
use crate::Axes;

pub struct Air;

impl FluidModel for Air {
    fn force(&mut self, _t: f64, _h: f64, _pos: &Axes, _vel: &Axes, _u: f64) -> (f64, f64, f64) {
        (0.0, 0.0, 0.0)
    }
}
