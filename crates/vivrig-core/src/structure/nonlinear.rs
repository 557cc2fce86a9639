//! Virtual structures a spring cannot easily make: nonlinear restoring forces and damping
//! laws on the cross-flow axis (docs/structures.md).
//!
//! ```text
//!   M ẍ + d(ẋ) + r(x) = F_s      r: linear, cubic (Duffing), piecewise-linear, tabulated
//!                                d: linear + quadratic + Coulomb + harvester + tabulated
//! ```
//!
//! Integration: the trapezoid on ẋ and ẍ with the step h = 2/c of the loop's pre-warped
//! Tustin substitution (c = ω_p / tan(ω_p T/2)), with r and d linearised about the previous
//! tick's state (one Newton step, a linearly implicit trapezoid). For a linear r and d the
//! linearisation is exact and the scheme is Tustin's, the `Linear` structure's to rounding.
//! Otherwise it is second order: the local error per tick is O(h³) (the linearisation's
//! O(h²) force error acts through h), so halving T quarters the error (tested below). The
//! motion this tick is affine in this tick's force, as the compensation's exact solution of
//! the inertia loop needs (`Structure::affine`).
//!
//! Everything is sized when the structure is built; a tick evaluates r, d and their slopes
//! (a binary search in a table) and allocates nothing.

use serde::Deserialize;

use super::{tustin_constant, Affine, Structure};
use crate::error::{Error, Result};
use crate::{mad, Axes};

/// M ẍ + d(ẋ) + r(x) = F as the run configuration gives it.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct NonlinearConfig {
    /// M [kg].
    pub mass: f64,
    pub spring: SpringConfig,
    pub damper: DamperConfig,
}

impl NonlinearConfig {
    /// The structure at `period`, Tustin pre-warped at `prewarp` [rad/s].
    pub fn build(&self, period: f64, prewarp: f64) -> Result<Nonlinear> {
        Nonlinear::new(
            self.mass,
            self.spring.build().map_err(|e| e.at("spring"))?,
            self.damper.build().map_err(|e| e.at("damper"))?,
            period,
            prewarp,
        )
    }
}

/// The restoring force r(x) [N] of a nonlinear structure.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum SpringConfig {
    /// k x [N/m].
    Linear { stiffness: f64 },
    /// k₁ x + k₃ x³ [N/m, N/m³].
    Cubic { k1: f64, k3: f64 },
    /// Stiffness `stiffness[j]` [N/m] between breakpoints `breaks` [m], r(0) = 0.
    Piecewise {
        breaks: Vec<f64>,
        stiffness: Vec<f64>,
    },
    /// A tabulated r(x): knots [m], values [N] and slopes [N/m] of a cubic Hermite curve.
    Table {
        x: Vec<f64>,
        force: Vec<f64>,
        slope: Vec<f64>,
    },
}

/// The damping force d(v) [N] of a nonlinear structure: a sum of laws, each 0 by default.
#[derive(Debug, Clone, Default, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct DamperConfig {
    pub linear: f64,
    pub quadratic: f64,
    pub coulomb: f64,
    pub coulomb_velocity: f64,
    pub harvester: f64,
    pub table: Option<DampingTable>,
}

/// A tabulated d(v): knots [m/s], values [N], slopes [N·s/m].
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DampingTable {
    pub v: Vec<f64>,
    pub force: Vec<f64>,
    pub slope: Vec<f64>,
}

impl SpringConfig {
    pub fn build(&self) -> Result<Spring> {
        Ok(match self {
            SpringConfig::Linear { stiffness } => Spring::Linear { k: *stiffness },
            SpringConfig::Cubic { k1, k3 } => Spring::Cubic { k1: *k1, k3: *k3 },
            SpringConfig::Piecewise { breaks, stiffness } => {
                Spring::piecewise(breaks.clone(), stiffness.clone())?
            }
            SpringConfig::Table { x, force, slope } => {
                Spring::Table(Hermite::new(x.clone(), force.clone(), slope.clone())?)
            }
        })
    }
}

impl DamperConfig {
    pub fn build(&self) -> Result<Damper> {
        let table = match &self.table {
            Some(t) => Some(
                Hermite::new(t.v.clone(), t.force.clone(), t.slope.clone())
                    .map_err(|e| e.at("table"))?,
            ),
            None => None,
        };
        let d = Damper {
            linear: self.linear,
            quadratic: self.quadratic,
            coulomb: self.coulomb,
            coulomb_velocity: self.coulomb_velocity,
            harvester: self.harvester,
            table,
        };
        d.check()?;
        Ok(d)
    }
}

/// A piecewise cubic Hermite curve through (x_i, f_i) with slopes d_i at the knots (the
/// monotone slopes come from the caller, e.g. scipy's PCHIP); beyond the ends it continues
/// straight with the end slopes.
#[derive(Clone, Debug)]
pub struct Hermite {
    x: Vec<f64>,
    f: Vec<f64>,
    d: Vec<f64>,
}

impl Hermite {
    pub fn new(x: Vec<f64>, f: Vec<f64>, d: Vec<f64>) -> Result<Self> {
        if x.len() < 2 || f.len() != x.len() || d.len() != x.len() {
            return Err(Error::invalid(format!(
                "a table needs at least 2 rows and one value and slope per row \
                 ({} x, {} values, {} slopes given)",
                x.len(),
                f.len(),
                d.len()
            )));
        }
        if x.iter().chain(&f).chain(&d).any(|v| !v.is_finite()) {
            return Err(Error::invalid("the table holds a non-finite value"));
        }
        if x.windows(2).any(|w| w[1] <= w[0]) {
            return Err(Error::invalid(
                "the table's abscissae must increase strictly",
            ));
        }
        Ok(Hermite { x, f, d })
    }

    /// (value, slope) at `x`.
    #[inline]
    pub fn eval(&self, x: f64) -> (f64, f64) {
        let n = self.x.len();
        if x <= self.x[0] {
            return (self.f[0] + self.d[0] * (x - self.x[0]), self.d[0]);
        }
        if x >= self.x[n - 1] {
            return (
                self.f[n - 1] + self.d[n - 1] * (x - self.x[n - 1]),
                self.d[n - 1],
            );
        }
        // the interval [x_i, x_{i+1}) holding x
        let i = self.x.partition_point(|&k| k <= x) - 1;
        let h = self.x[i + 1] - self.x[i];
        let t = (x - self.x[i]) / h;
        let (f0, f1, m0, m1) = (self.f[i], self.f[i + 1], self.d[i] * h, self.d[i + 1] * h);
        let (t2, t3) = (t * t, t * t * t);
        let value = (2.0 * t3 - 3.0 * t2 + 1.0) * f0
            + (t3 - 2.0 * t2 + t) * m0
            + (-2.0 * t3 + 3.0 * t2) * f1
            + (t3 - t2) * m1;
        let slope = ((6.0 * t2 - 6.0 * t) * f0
            + (3.0 * t2 - 4.0 * t + 1.0) * m0
            + (-6.0 * t2 + 6.0 * t) * f1
            + (3.0 * t2 - 2.0 * t) * m1)
            / h;
        (value, slope)
    }
}

/// The restoring force r(x) [N] at the structure's position x [m].
#[derive(Clone, Debug)]
pub enum Spring {
    /// k x.
    Linear { k: f64 },
    /// k₁ x + k₃ x³: hardening for k₃ > 0, softening for k₃ < 0.
    Cubic { k1: f64, k3: f64 },
    /// Stiffness `k[j]` between `breaks[j−1]` and `breaks[j]` (k[0] below the first break,
    /// the last beyond the last), continuous, r(0) = 0: in segment j, r = `offset[j]` + k[j] x.
    Piecewise {
        breaks: Vec<f64>,
        k: Vec<f64>,
        offset: Vec<f64>,
    },
    /// A lab's own law, tabulated.
    Table(Hermite),
}

impl Spring {
    pub fn piecewise(breaks: Vec<f64>, k: Vec<f64>) -> Result<Self> {
        if k.len() != breaks.len() + 1 {
            return Err(Error::invalid(format!(
                "spring: {} breakpoints need {} stiffnesses ({} given)",
                breaks.len(),
                breaks.len() + 1,
                k.len()
            )));
        }
        if breaks.iter().any(|b| !b.is_finite()) || breaks.windows(2).any(|w| w[1] <= w[0]) {
            return Err(Error::invalid(
                "spring: breakpoints must be finite and increase strictly",
            ));
        }
        if k.iter().any(|&s| !(s >= 0.0 && s.is_finite())) {
            return Err(Error::invalid(
                "spring: every stiffness must be finite and >= 0",
            ));
        }
        // r at each break, integrating the stiffness outward from r(0) = 0
        let seg = |x: f64| breaks.partition_point(|&b| b <= x);
        let zero = seg(0.0);
        let mut at_breaks = vec![0.0; breaks.len()];
        for j in zero..breaks.len() {
            let from = if j == zero { 0.0 } else { breaks[j - 1] };
            let base = if j == zero { 0.0 } else { at_breaks[j - 1] };
            at_breaks[j] = base + k[j] * (breaks[j] - from);
        }
        for j in (0..zero).rev() {
            let (to, base) = if j + 1 == zero {
                (0.0, 0.0)
            } else {
                (breaks[j + 1], at_breaks[j + 1])
            };
            at_breaks[j] = base - k[j + 1] * (to - breaks[j]);
        }
        // each segment's line through its anchor: zero for the segment holding x = 0, else the
        // break it shares with the segment nearer zero
        let offset = (0..k.len())
            .map(|j| {
                let (anchor, base) = match j.cmp(&zero) {
                    std::cmp::Ordering::Equal => (0.0, 0.0),
                    std::cmp::Ordering::Greater => (breaks[j - 1], at_breaks[j - 1]),
                    std::cmp::Ordering::Less => (breaks[j], at_breaks[j]),
                };
                base - k[j] * anchor
            })
            .collect();
        Ok(Spring::Piecewise { breaks, k, offset })
    }

    /// (r(x), r'(x)).
    #[inline]
    pub fn eval(&self, x: f64) -> (f64, f64) {
        match self {
            Spring::Linear { k } => (k * x, *k),
            Spring::Cubic { k1, k3 } => (x * (k1 + k3 * x * x), k1 + 3.0 * k3 * x * x),
            Spring::Piecewise { breaks, k, offset } => {
                let j = breaks.partition_point(|&b| b <= x);
                (mad(k[j], x, offset[j]), k[j])
            }
            Spring::Table(h) => h.eval(x),
        }
    }
}

/// The damping force d(v) [N] at the structure's velocity v [m/s]: a sum of laws.
#[derive(Clone, Debug, Default)]
pub struct Damper {
    /// c v [N·s/m]: the structure's ζ_c.
    pub linear: f64,
    /// c₂ |v| v [N·s²/m²].
    pub quadratic: f64,
    /// F_c v/√(v² + v_ε²) [N]: Coulomb friction, smoothed over v_ε [m/s].
    pub coulomb: f64,
    pub coulomb_velocity: f64,
    /// c_h v [N·s/m]: a harvester's load, whose absorbed power c_h v² is logged.
    pub harvester: f64,
    pub table: Option<Hermite>,
}

impl Damper {
    pub fn check(&self) -> Result<()> {
        let ok = |v: f64| v >= 0.0 && v.is_finite();
        if !(ok(self.linear) && ok(self.quadratic) && ok(self.coulomb) && ok(self.harvester)) {
            return Err(Error::invalid(format!(
                "damper: linear {} N·s/m, quadratic {} N·s²/m², coulomb {} N and harvester {} \
                 N·s/m must be finite and >= 0",
                self.linear, self.quadratic, self.coulomb, self.harvester
            )));
        }
        if self.coulomb > 0.0 && !(self.coulomb_velocity > 0.0 && self.coulomb_velocity.is_finite())
        {
            return Err(Error::invalid(format!(
                "damper: coulomb_velocity {} m/s (the smoothing of the friction's sign) must be > 0",
                self.coulomb_velocity
            )));
        }
        Ok(())
    }

    /// (d(v), d'(v)).
    #[inline]
    pub fn eval(&self, v: f64) -> (f64, f64) {
        let c = self.linear + self.harvester;
        let mut force = c * v + self.quadratic * v.abs() * v;
        let mut slope = c + 2.0 * self.quadratic * v.abs();
        if self.coulomb > 0.0 {
            // the algebraic sigmoid v/√(v² + v_ε²): tanh's shape at a third of its cost per
            // tick (the twin benchmark's throughput target), with a slope in closed form
            let e2 = self.coulomb_velocity * self.coulomb_velocity;
            let inv = 1.0 / (v * v + e2).sqrt();
            force += self.coulomb * v * inv;
            slope += self.coulomb * e2 * inv * inv * inv;
        }
        if let Some(t) = &self.table {
            let (f, s) = t.eval(v);
            force += f;
            slope += s;
        }
        (force, slope)
    }
}

/// M ẍ + d(ẋ) + r(x) = F on the cross-flow axis (module docs).
#[derive(Clone, Debug)]
pub struct Nonlinear {
    mass: f64,
    spring: Spring,
    damper: Damper,
    h: f64,
    half_h: f64,
    quarter_h2: f64,
    // the previous tick's state, and this tick's force-free part of the step
    x: f64,
    v: f64,
    a: f64,
    inv_d: f64,
    a_free: f64,
}

impl Nonlinear {
    pub fn new(
        mass: f64,
        spring: Spring,
        damper: Damper,
        period: f64,
        prewarp: f64,
    ) -> Result<Self> {
        if !(mass > 0.0 && mass.is_finite()) {
            return Err(Error::invalid(format!(
                "structure: mass {mass} kg must be > 0"
            )));
        }
        damper.check()?;
        let h = 2.0 / tustin_constant(period, prewarp)?;
        let mut s = Nonlinear {
            mass,
            spring,
            damper,
            h,
            half_h: 0.5 * h,
            quarter_h2: 0.25 * h * h,
            x: 0.0,
            v: 0.0,
            a: 0.0,
            inv_d: 0.0,
            a_free: 0.0,
        };
        s.prepare();
        Ok(s)
    }

    /// The structure's position [m] and velocity [m/s] after the last tick.
    pub fn state(&self) -> (f64, f64) {
        (self.x, self.v)
    }

    /// Its acceleration after the last tick [m/s²].
    pub fn acceleration(&self) -> f64 {
        self.a
    }

    /// Held at x0 until now and let go under no force: at rest, accelerating under the spring
    /// alone (a consistent start for the trapezoid, whose first step uses this acceleration).
    pub fn release(&mut self, x0: f64) {
        (self.x, self.v, self.a) = (x0, 0.0, -self.spring.eval(x0).0 / self.mass);
        self.prepare();
    }

    /// This tick's a = a_free + inv_d·F from the previous state (module docs):
    /// (M + r' h²/4 + d' h/2) a = F − r − d − r'(h v + h²/4 a_p) − d' h/2 a_p.
    fn prepare(&mut self) {
        let (q, hh) = (self.quarter_h2, self.half_h);
        let (r, kt) = self.spring.eval(self.x);
        let (d, ct) = self.damper.eval(self.v);
        self.inv_d = 1.0 / mad(kt, q, mad(ct, hh, self.mass));
        let rest = mad(
            kt,
            mad(self.h, self.v, q * self.a),
            mad(ct, hh * self.a, r + d),
        );
        self.a_free = -rest * self.inv_d;
    }
}

impl Structure for Nonlinear {
    fn axes(&self) -> usize {
        1
    }

    fn affine(&self, axis: usize) -> Affine {
        if axis != 0 {
            return Affine::default();
        }
        let half = self.half_h;
        Affine {
            v0: self.v + half * (self.a + self.a_free),
            gv: half * self.inv_d,
            a0: self.a_free,
            ga: self.inv_d,
        }
    }

    #[inline]
    fn step(&mut self, force: &Axes) -> (Axes, Axes) {
        let half = self.half_h;
        let a = mad(force[0], self.inv_d, self.a_free);
        let v = self.v + half * (self.a + a);
        self.x += half * (self.v + v);
        (self.v, self.a) = (v, a);
        self.prepare();
        ([v, 0.0], [a, 0.0])
    }

    fn settle(&mut self, force: &Axes) {
        self.x = rest_position(&self.spring, force[0]);
        (self.v, self.a) = (0.0, 0.0);
        self.prepare();
    }

    fn harvested_power(&self) -> f64 {
        self.damper.harvester * self.v * self.v
    }
}

/// Where r(x) = F nearest the rest position: marched out from 0 towards F's sign in
/// millimetre steps until r crosses F, then bisected to rounding (a pluck's hold, before
/// the loop starts). Beyond 10 m a spring that never reaches F leaves the structure there.
pub fn rest_position(spring: &Spring, force: f64) -> f64 {
    if force == 0.0 {
        return 0.0;
    }
    let dir = force.signum();
    let g = |x: f64| spring.eval(x).0 - force;
    let (mut lo, mut hi) = (0.0, 0.0);
    for i in 1..=10_000 {
        hi = dir * i as f64 * 1e-3;
        if g(hi).signum() != g(lo).signum() {
            break;
        }
        lo = hi;
    }
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if g(mid).signum() == g(lo).signum() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::structure::linear::Linear;

    const M: f64 = 2.78; // the reference cylinder's mass at m* = 4 [kg]

    fn linear_parts(zeta: f64, omega: f64) -> (Spring, Damper) {
        let spring = Spring::Linear {
            k: M * omega * omega,
        };
        let damper = Damper {
            linear: 2.0 * zeta * omega * M,
            ..Damper::default()
        };
        (spring, damper)
    }

    /// A free decay from x0 under no force: (times of the upward zero crossings, peaks).
    fn pluck(s: &mut Nonlinear, x0: f64, t_end: f64, period: f64) -> (Vec<f64>, Vec<(f64, f64)>) {
        s.release(x0);
        let (mut ups, mut peaks) = (Vec::new(), Vec::new());
        let (mut x_prev, mut v_prev) = (s.x, 0.0);
        for i in 1..=(t_end / period) as usize {
            let (v, _) = s.step(&[0.0, 0.0]);
            let (x, t) = (s.x, i as f64 * period);
            if x_prev < 0.0 && x >= 0.0 {
                ups.push(t - period * x / (x - x_prev));
            }
            if v_prev > 0.0 && v[0] <= 0.0 {
                peaks.push((t, x));
            }
            (x_prev, v_prev) = (x, v[0]);
        }
        (ups, peaks)
    }

    #[test]
    fn a_linear_law_is_the_linear_structure_to_rounding() {
        let (spring, damper) = linear_parts(0.01, 5.0);
        let (k, c) = (M * 25.0, 2.0 * 0.01 * 5.0 * M);
        let mut n = Nonlinear::new(M, spring, damper, 1e-3, 5.0).unwrap();
        let mut l = Linear::new(M, c, k, 1e-3, 5.0).unwrap();
        for i in 0..20_000 {
            let f = [(i as f64 * 7e-3).sin() * 2.0, 0.0];
            let (pn, pl) = (n.affine(0), l.affine(0));
            assert!((pn.gv - pl.gv).abs() < 1e-12 * pl.gv && (pn.ga - pl.ga).abs() < 1e-12 * pl.ga);
            let ((vn, an), (vl, al)) = (n.step(&f), l.step(&f));
            assert!(
                (vn[0] - vl[0]).abs() < 1e-10 * (1.0 + vl[0].abs()),
                "v at {i}"
            );
            assert!(
                (an[0] - al[0]).abs() < 1e-9 * (1.0 + al[0].abs()),
                "a at {i}"
            );
        }
    }

    #[test]
    fn step_gives_what_affine_announced() {
        let spring = Spring::Cubic {
            k1: M * 25.0,
            k3: M * 25.0 * 400.0,
        };
        let damper = Damper {
            quadratic: 3.0,
            coulomb: 0.05,
            coulomb_velocity: 1e-3,
            ..Damper::default()
        };
        let mut s = Nonlinear::new(M, spring, damper, 1e-3, 5.0).unwrap();
        for i in 0..3000 {
            let f = (i as f64 * 0.011).sin() * 3.0;
            let p = s.affine(0);
            let (v, a) = s.step(&[f, 0.0]);
            assert!((p.v0 + p.gv * f - v[0]).abs() < 1e-14 * (1.0 + v[0].abs()));
            assert!((p.a0 + p.ga * f - a[0]).abs() < 1e-12 * (1.0 + a[0].abs()));
        }
    }

    #[test]
    fn the_integrator_is_second_order() {
        // an undamped Duffing pluck; the reference is the same run at T/16. Pre-warped at
        // ω_n, the linear part's O(T²) phase error vanishes and leaves too little to measure
        // an order by: plain trapezoid here (ω_p → 0)
        let run = |period: f64| {
            let spring = Spring::Cubic {
                k1: M * 25.0,
                k3: M * 25.0 * 300.0,
            };
            let mut s = Nonlinear::new(M, spring, Damper::default(), period, 1e-3).unwrap();
            s.release(0.03);
            for _ in 0..(4.0 / period).round() as usize {
                s.step(&[0.0, 0.0]);
            }
            s.x
        };
        let exact = run(1e-3 / 16.0);
        let (e1, e2) = ((run(1e-3) - exact).abs(), (run(0.5e-3) - exact).abs());
        let order = (e1 / e2).log2();
        assert!(
            (1.8..2.3).contains(&order),
            "order {order}: errors {e1}, {e2}"
        );
    }

    #[test]
    fn a_piecewise_spring_rings_at_its_exact_period() {
        // stiff outside ±b, soft inside: the exact period sums the two arcs' times
        let (k_in, k_out, b, x0) = (M * 9.0, M * 64.0, 0.01, 0.03);
        let spring = Spring::piecewise(vec![-b, b], vec![k_out, k_in, k_out]).unwrap();
        let mut s = Nonlinear::new(M, spring, Damper::default(), 1e-3, 5.0).unwrap();
        // beyond b the force k_in b + k_out (x − b) is a stiff spring about x_e; inside, the
        // soft one about 0: a quarter period is the stiff arc from x0 to b and the soft one on
        let (w_in, w_out) = ((k_in / M).sqrt(), (k_out / M).sqrt());
        let x_e = b - k_in * b / k_out;
        let amp = x0 - x_e;
        let stiff = ((b - x_e) / amp).acos() / w_out;
        let v_b = amp * w_out * (w_out * stiff).sin();
        let soft = (b * w_in / v_b).atan() / w_in;
        let exact = 4.0 * (stiff + soft);
        let (ups, _) = pluck(&mut s, x0, 30.0, 1e-3);
        let measured = (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64;
        assert!(
            (measured / exact - 1.0).abs() < 1e-3,
            "period {measured} s, exact {exact} s"
        );
    }

    #[test]
    fn a_piecewise_spring_is_continuous_and_zero_at_rest() {
        let s = Spring::piecewise(vec![-0.02, 0.01, 0.05], vec![1.0, 2.0, 3.0, 4.0]).unwrap();
        assert_eq!(s.eval(0.0).0, 0.0);
        for b in [-0.02, 0.01, 0.05] {
            let (lo, hi) = (s.eval(b - 1e-12).0, s.eval(b + 1e-12).0);
            assert!((lo - hi).abs() < 1e-11, "jump at {b}");
        }
        assert!((s.eval(0.03).0 - (0.01 * 2.0 + 0.02 * 3.0)).abs() < 1e-15);
        assert!((s.eval(-0.03).0 - (-0.02 * 2.0 - 0.01 * 1.0)).abs() < 1e-15);
        assert!(Spring::piecewise(vec![0.01], vec![1.0]).is_err());
        assert!(Spring::piecewise(vec![0.02, 0.01], vec![1.0, 1.0, 1.0]).is_err());
        assert!(Spring::piecewise(vec![0.01], vec![1.0, -1.0]).is_err());
    }

    #[test]
    fn a_table_reproduces_a_cubic_it_samples_with_exact_slopes() {
        // a cubic Hermite with the exact slopes is exact for a cubic
        let r = |x: f64| 10.0 * x + 2000.0 * x.powi(3);
        let dr = |x: f64| 10.0 + 6000.0 * x * x;
        let xs: Vec<f64> = (-10..=10).map(|i| i as f64 * 0.01).collect();
        let t = Hermite::new(
            xs.clone(),
            xs.iter().map(|&x| r(x)).collect(),
            xs.iter().map(|&x| dr(x)).collect(),
        )
        .unwrap();
        for i in 0..200 {
            let x = -0.1 + i as f64 * 1e-3;
            let (f, s) = t.eval(x);
            assert!(
                (f - r(x)).abs() < 1e-12 && (s - dr(x)).abs() < 1e-9,
                "at {x}"
            );
        }
        assert_eq!(t.eval(0.2), (r(0.1) + dr(0.1) * 0.1, dr(0.1)));
        assert!(Hermite::new(vec![0.0, 0.0], vec![0.0; 2], vec![0.0; 2]).is_err());
    }

    #[test]
    fn a_harvester_is_linear_damping_whose_power_is_c_h_v_squared() {
        let (spring, _) = linear_parts(0.0, 5.0);
        let c_h = 0.4;
        let damper = Damper {
            harvester: c_h,
            ..Damper::default()
        };
        let mut s = Nonlinear::new(M, spring, damper, 1e-3, 5.0).unwrap();
        let (k, _) = (M * 25.0, 0.0);
        let mut l = Linear::new(M, c_h, k, 1e-3, 5.0).unwrap();
        for i in 0..5000 {
            let f = [(i as f64 * 5e-3).sin(), 0.0];
            let (v, _) = s.step(&f);
            let (vl, _) = l.step(&f);
            assert!((v[0] - vl[0]).abs() < 1e-10 * (1.0 + vl[0].abs()));
            assert!((s.harvested_power() - c_h * v[0] * v[0]).abs() < 1e-15);
        }
    }

    #[test]
    fn coulomb_friction_takes_4_f_c_over_k_of_amplitude_a_cycle() {
        let (k, f_c) = (M * 25.0, 0.1);
        let damper = Damper {
            coulomb: f_c,
            coulomb_velocity: 1e-3,
            ..Damper::default()
        };
        let mut s = Nonlinear::new(M, Spring::Linear { k }, damper, 1e-3, 5.0).unwrap();
        let (_, peaks) = pluck(&mut s, 0.05, 12.0, 1e-3);
        let drops: Vec<f64> = peaks.windows(2).map(|w| w[0].1 - w[1].1).collect();
        for d in &drops[..5] {
            assert!(
                (d / (4.0 * f_c / k) - 1.0).abs() < 0.01,
                "{d} against {}",
                4.0 * f_c / k
            );
        }
    }

    #[test]
    fn settling_under_a_force_rests_where_the_spring_balances_it() {
        let spring = Spring::Cubic { k1: 70.0, k3: 7e4 };
        let x = rest_position(&spring, 5.0);
        assert!((spring.eval(x).0 - 5.0).abs() < 1e-9, "{x}");
        let mut s = Nonlinear::new(M, spring, Damper::default(), 1e-3, 5.0).unwrap();
        s.settle(&[5.0, 0.0]);
        let (v, a) = s.step(&[5.0, 0.0]);
        assert!(v[0].abs() < 1e-12 && a[0].abs() < 1e-9);
    }
}
