//! Two axes: the cross-flow structure y and the in-line structure x side by side, each on
//! its own axis's force (docs/structures.md, "Two axes").

use super::{Affine, Structure, StructureConfig};
use crate::error::Result;
use crate::Axes;

/// Two one-axis structures side by side: cross-flow `y` on axis 0 and in-line `x` on axis 1,
/// each driven by its own axis's force alone. What couples the axes is the fluid, as in the
/// tank, never the law.
pub struct TwoAxis<Y: Structure, X: Structure> {
    pub y: Y,
    pub x: X,
}

impl<Y: Structure, X: Structure> Structure for TwoAxis<Y, X> {
    fn axes(&self) -> usize {
        2
    }

    fn affine(&self, axis: usize) -> Affine {
        match axis {
            0 => self.y.affine(0),
            1 => self.x.affine(0),
            _ => Affine::default(),
        }
    }

    #[inline]
    fn step(&mut self, force: &Axes) -> (Axes, Axes) {
        let (vy, ay) = self.y.step(&[force[0], 0.0]);
        let (vx, ax) = self.x.step(&[force[1], 0.0]);
        ([vy[0], vx[0]], [ay[0], ax[0]])
    }

    fn settle(&mut self, force: &Axes) {
        self.y.settle(&[force[0], 0.0]);
        self.x.settle(&[force[1], 0.0]);
    }

    fn harvested_power(&self) -> f64 {
        self.y.harvested_power() + self.x.harvested_power()
    }
}

impl TwoAxis<Box<dyn Structure>, Box<dyn Structure>> {
    /// The pair from each axis's configuration, each Tustin pre-warped at its own frequency.
    pub fn build(
        y: &StructureConfig,
        x: &StructureConfig,
        period: f64,
        prewarp: (f64, f64),
    ) -> Result<Self> {
        Ok(TwoAxis {
            y: y.build(period, prewarp.0)
                .map_err(|e| e.at("law.structure"))?,
            x: x.build(period, prewarp.1)
                .map_err(|e| e.at("law.inline.structure"))?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::{Compensation, Controller, Law};
    use crate::structure::linear::Linear;

    fn ref_structure() -> (f64, f64, f64) {
        // m* = 4 on the reference cylinder's displaced mass, ω_n = 5 rad/s, ζ = 0.01
        let m = 4.0 * 1000.0 * std::f64::consts::PI * 0.0381f64.powi(2) / 4.0 * 0.61;
        (m, 2.0 * 0.01 * 5.0 * m, 25.0 * m)
    }

    #[test]
    fn a_two_axis_structure_steps_each_axis_on_its_own_force_alone() {
        // in-line at twice the cross-flow frequency: each axis of the pair gives exactly what
        // its structure alone gives, whatever the other axis is doing
        let (m, b, k) = ref_structure();
        let pair = TwoAxis {
            y: Linear::new(m, b, k, 1e-3, 5.0).unwrap(),
            x: Linear::new(m, b, 4.0 * k, 1e-3, 10.0).unwrap(),
        };
        let comp = || vec![Compensation::identity(), Compensation::identity()];
        let mut both = Controller::new(pair, comp()).unwrap();
        let mut y_alone = Controller::new(
            Linear::new(m, b, k, 1e-3, 5.0).unwrap(),
            vec![Compensation::identity()],
        )
        .unwrap();
        let mut x_alone = Controller::new(
            Linear::new(m, b, 4.0 * k, 1e-3, 10.0).unwrap(),
            vec![Compensation::identity()],
        )
        .unwrap();
        for i in 0..3000 {
            let f = [(i as f64 * 0.005).sin(), 3.0 * (i as f64 * 0.011).cos()];
            let v = both.step(0.0, &f);
            assert_eq!(v[0], y_alone.step(0.0, &[f[0], 0.0])[0]);
            assert_eq!(v[1], x_alone.step(0.0, &[f[1], 0.0])[0]);
        }
        assert!(Controller::new(
            TwoAxis {
                y: Linear::new(m, b, k, 1e-3, 5.0).unwrap(),
                x: Linear::new(m, b, k, 1e-3, 5.0).unwrap(),
            },
            vec![Compensation::identity()],
        )
        .is_err());
    }
}
