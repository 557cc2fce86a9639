//! Water: a wake-synchronization model of the cross-flow and in-line force on a cylinder
//! towed at U (docs/fluid-models.md gives the physics, the sources and the calibration).
//!
//! Each half of the span carries its own wake, a phase oscillator in the manner of the
//! synchronization model of Thorsen, Sævik & Larsen (2014): it sheds at the Strouhal
//! frequency ω₀ = 2π St U/D and is pulled towards the phase of the cylinder's velocity with
//! a strength that grows with the motion's amplitude. Within the synchronization band the
//! wake locks to the motion at a phase θ, sin θ = (ω − ω₀)/Δω, so the force's share in phase
//! with velocity (energy in) is cos θ of its magnitude and the rest acts as added mass of
//! either sign. The magnitude C_v(Â) falls to zero at the amplitude the Govardhan & Williamson
//! (2006) fit gives for vanishing mass–damping, so the response self-limits at the published
//! amplitudes. The two halves couple weakly to each other and diffuse in phase: correlated
//! (F_c ≈ 1) in lock-in, partly correlated outside it.
//!
//! Three parts give the lower branch of the experiments (Khalak & Williamson 1999, Govardhan &
//! Williamson 2000, 2002): the wake lets go of a motion slower than U/(f D) ≈ 9.25; its
//! stiffening is cut where the effective added mass would fall below C_EA = −0.54, so the
//! lower branch holds its frequency; and a branch state lowers the amplitude limit while the
//! locked wake's C_EA is negative, past the total lift's phase jump.
//!
//! The potential-flow added mass is not computed here: it is linear in the cylinder's
//! acceleration and is folded exactly into the twin's mass matrix (python/vivrig/twin).

use std::f64::consts::{PI, TAU};

use super::FluidModel;
use crate::error::{Error, Result};
use crate::rng::NormalTable;
use crate::Axes;

/// The water model's parameters (docs/fluid-models.md), with the cylinder and the flow.
#[derive(Clone, Copy, Debug, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WaterParams {
    /// Density [kg/m³], diameter [m], wetted span [m], kinematic viscosity [m²/s].
    pub rho: f64,
    pub d: f64,
    pub span: f64,
    pub nu: f64,
    /// Strouhal number; 0 selects Roshko's fit St = 0.198 (1 − 19.7/Re).
    pub strouhal: f64,
    /// Lift amplitude of the wake on a fixed cylinder.
    pub cl0: f64,
    /// Scale of the excitation curve, κ(Â) in C_v = 4π³ κ St² α(Â) Â: `excitation_small` at
    /// small amplitude, falling as (Â/Â₀)² to `excitation_scale` at the limit Â₀. Less than 1
    /// near the limit makes the peak amplitude fall with mass–damping as steeply as measured;
    /// 1 at small amplitude lets heavily damped structures still lock in.
    pub excitation_scale: f64,
    pub excitation_small: f64,
    /// Multiplies the Govardhan–Williamson Reynolds factor log₁₀(0.41 Re^0.36).
    pub amplitude_scale: f64,
    /// The amplitude limit falls from 1 at V ≥ `limit_v_full` to `limit_floor` at
    /// V ≤ `limit_v_start`: the wake excites large motion only near and above resonance (the
    /// initial branch is low).
    pub limit_v_start: f64,
    pub limit_v_full: f64,
    pub limit_floor: f64,
    /// Half-width of the synchronization band at large amplitude, as a fraction of ω₀, for
    /// motion slower than the shedding (V above 1/St) and faster (V below): the wake follows
    /// a slower motion much further than a faster one. The slow side's width opens from the
    /// fast side's over the first fifth of ω₀ below it.
    pub sync_band_slow: f64,
    pub sync_band_fast: f64,
    /// Added mass of the locked wake (ΔC_a): `wake_added_mass_low` up to V_a, falling smoothly
    /// to −`wake_added_mass` at V_b (V from the motion's own frequency). It takes the effective
    /// added mass through zero, where the total lift's phase jumps and ω passes ω_n.
    pub wake_added_mass: f64,
    pub wake_added_mass_low: f64,
    pub wake_added_mass_v_start: f64,
    pub wake_added_mass_v_end: f64,
    /// Potential-flow added-mass coefficient C_A, which the twin's plant carries: the bound
    /// below is on the total C_EA = C_A + ΔC_a.
    pub added_mass_coefficient: f64,
    /// The least effective added mass C_EA the locked wake can give (Govardhan & Williamson
    /// 2000: −0.54 in the lower branch). The wake's stiffening (its part in phase with
    /// displacement) is cut where, with the ΔC_a term, it would take C_EA below it, and never
    /// by more than the wake gave. So the lower branch holds f* = √((m* + C_A)/(m* +
    /// C_EA,min)) and ends at a true reduced velocity instead of following the shedding up.
    pub effective_added_mass_min: f64,
    /// The lower branch: where the locked wake's C_EA falls below `lower_branch_onset` (the
    /// total-lift phase jump is at C_EA = 0), the amplitude limit falls to
    /// `lower_branch_limit` of the upper branch's over a few cycles, and rises back as C_EA
    /// does: no latch, so near the transition the response switches between the branches.
    pub lower_branch_onset: f64,
    pub lower_branch_limit: f64,
    /// The true reduced velocity U/(f D) at which synchronization ends (Govardhan &
    /// Williamson 2002: 9.25 at every mass ratio above the critical one): the wake's pull
    /// fades from 0.92 of it to nothing at 1.08 of it.
    pub sync_end_v: f64,
    /// Amplitude A/D at which the wake's pull reaches half its full strength.
    pub sync_amplitude: f64,
    /// Flow damping coefficient C_fd: a force −½ρ D L U C_fd ẏ (Venugopal-type).
    pub flow_damping: f64,
    /// Drag coefficient of the fixed cylinder.
    pub cd0: f64,
    /// The in-line wake: the fluctuating drag at twice the shedding frequency, phased to the
    /// two half-span wakes (cos(φ_a + φ_b)), with amplitude C_x' = `drag_fluctuation_fixed` +
    /// `drag_fluctuation` · min(Â, 1).
    pub drag_fluctuation_fixed: f64,
    pub drag_fluctuation: f64,
    /// Phase diffusion of each wake, D_φ / ω₀ [rad²].
    pub phase_diffusion: f64,
    /// Coupling of the two half-span wakes, in units of ω₀.
    pub span_coupling: f64,
    /// Relative standard deviation of each half's force magnitude.
    pub amplitude_noise: f64,
    pub seed: u64,
}

/// State of the wake pair and of the motion tracker.
#[derive(Debug)]
pub struct Water {
    p: WaterParams,
    rng: NormalTable,
    phi: [f64; 2],
    mag_noise: [f64; 2],
    // flow-dependent constants, recomputed only when the carriage speed changes
    flow: (f64, f64, f64, f64), // u, St, ω₀, Â₀
    y_mean: f64,
    // two cascaded one-period low-passes of y² and ẏ², so that the 2ω ripple of the tracked
    // frequency and amplitude stays below 1 % (one stage leaves ~5 %, which modulates the
    // force at 2ω and leaks into C_lv)
    y2: [f64; 2],
    v2: [f64; 2],
    a_hat: f64,
    // 0 on the upper branch, 1 on the lower
    branch: f64,
    w_steady: f64,
}

impl Water {
    pub fn new(p: WaterParams) -> Result<Self> {
        let positive = [("rho", p.rho), ("d", p.d), ("span", p.span), ("nu", p.nu)];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::config(
                    format!("water.{name}"),
                    format!("must be finite and > 0, got {v}"),
                ));
            }
        }
        if !(p.lower_branch_limit > 0.0 && p.lower_branch_limit <= 1.0) {
            return Err(Error::config(
                "water.lower_branch_limit",
                format!("must lie in (0, 1], got {}", p.lower_branch_limit),
            ));
        }
        let mut rng = NormalTable::new(p.seed);
        // the two wakes start at unrelated phases, as shedding does from rest
        let phi = [PI * rng.normal().tanh(), PI * rng.normal().tanh()];
        Ok(Water {
            p,
            rng,
            phi,
            mag_noise: [0.0; 2],
            flow: (f64::NAN, 0.0, 0.0, 0.0),
            y_mean: 0.0,
            y2: [0.0; 2],
            v2: [0.0; 2],
            a_hat: 0.0,
            branch: 0.0,
            w_steady: 0.0,
        })
    }

    /// Strouhal number at a Reynolds number.
    pub fn strouhal(&self, re: f64) -> f64 {
        if self.p.strouhal > 0.0 {
            self.p.strouhal
        } else {
            0.198 * (1.0 - 19.7 / re.max(100.0))
        }
    }

    /// Peak free-vibration amplitude at vanishing mass–damping (Govardhan & Williamson 2006).
    pub fn amplitude_limit(&self, re: f64) -> f64 {
        let g = (0.41 * re.max(500.0).powf(0.36)).log10();
        (self.p.amplitude_scale * g).max(0.05)
    }

    /// Wake-force magnitude C_v at amplitude Â: the excitation that balances the
    /// Govardhan–Williamson mass–damping α(Â) = (1.12 − √(1.12² − 1.2 (1 − Â/Â₀)))/0.6 at the
    /// peak, plus what the flow damping takes, and no less than a fixed cylinder's lift while
    /// the motion is small.
    pub fn magnitude(&self, a_hat: f64, st: f64, a0: f64) -> f64 {
        let alpha = (1.12 - (1.2544 - 1.2 * (1.0 - a_hat / a0)).sqrt()) / 0.6;
        let r = (a_hat / a0).min(1.0);
        let kappa =
            self.p.excitation_small - (self.p.excitation_small - self.p.excitation_scale) * r * r;
        let excitation = 4.0 * PI.powi(3) * kappa * st * st * alpha * a_hat
            + self.p.flow_damping * TAU * st * a_hat;
        excitation.max(self.p.cl0 * (1.0 - a_hat / a0))
    }
}

/// The mean of sin(φ_ẏ − φ) of a wake pulled at `pull` towards a motion `detune` = ω − ω₀
/// away from its own frequency (Adler's equation): detune/pull while it holds the lock, and
/// x − sign(x)√(x² − 1) of x = detune/pull once it slips. It is taken from the tracked
/// frequency, not measured from the phases: the structure's response to the wake at ω₀ is
/// itself phased to the wake and would read as a lock that is not there.
#[inline]
fn lock_sin(detune: f64, pull: f64) -> f64 {
    if pull <= 1e-12 * detune.abs() {
        return 0.0;
    }
    let x = detune / pull;
    if x.abs() <= 1.0 {
        x
    } else {
        x - x.signum() * (x * x - 1.0).sqrt()
    }
}

#[inline]
fn wrap(x: f64) -> f64 {
    if x > PI {
        x - TAU
    } else if x < -PI {
        x + TAU
    } else {
        x
    }
}

impl FluidModel for Water {
    fn force(&mut self, _t: f64, h: f64, pos: &Axes, vel: &Axes, u: f64) -> (f64, f64, f64) {
        let p = self.p;
        let (y, ydot, xdot) = (pos[0], vel[0], vel[1]);
        if u <= 1e-6 {
            return (0.0, 0.0, 0.0);
        }
        if self.flow.0 != u {
            let re = u * p.d / p.nu;
            let st = self.strouhal(re);
            self.flow = (u, st, TAU * st * u / p.d, self.amplitude_limit(re));
        }
        let (_, st, w0, a0) = self.flow;

        // motion tracker: mean, mean square of displacement and velocity over ~ a cycle
        let a = (2.0 * h * w0 / TAU).min(1.0);
        self.y_mean += 0.1 * a * (y - self.y_mean);
        let yd = y - self.y_mean;
        self.y2[0] += a * (yd * yd - self.y2[0]);
        self.y2[1] += a * (self.y2[0] - self.y2[1]);
        self.v2[0] += a * (ydot * ydot - self.v2[0]);
        self.v2[1] += a * (self.v2[0] - self.v2[1]);
        let (y2, v2) = (self.y2[1], self.v2[1]);
        let w_hat = if y2 > 1e-18 { (v2 / y2).sqrt() } else { w0 };
        self.a_hat = (2.0 * y2).sqrt() / p.d;
        // y = Y sin φ_v', ẏ = Yω cos φ_v': φ_v is the phase of the velocity
        let phase_v = (w_hat * yd).atan2(ydot);

        let lock = self.a_hat / (self.a_hat + p.sync_amplitude);
        // the slow side's band opens over the first fifth of ω₀ below it: a motion at ω₀ is
        // mostly the cylinder's own response to the wake, which must not drag it off St
        let slow = ((w0 - w_hat) / (0.2 * w0)).clamp(0.0, 1.0);
        let band = p.sync_band_fast + (p.sync_band_slow - p.sync_band_fast) * slow;
        // the wake lets go of a motion slower than U/(f D) = V_end, whatever the band
        let v_hat = TAU * u / (w_hat.max(1e-9) * p.d);
        let e = ((1.08 * p.sync_end_v - v_hat) / (0.16 * p.sync_end_v)).clamp(0.0, 1.0);
        let holds = e * e * (3.0 - 2.0 * e);
        let pull = w0 * band * lock * holds;
        let couple = w0 * p.span_coupling;
        let diffuse = (2.0 * p.phase_diffusion * w0 * h).sqrt();
        let relax = (h * w0 / (3.0 * TAU)).min(1.0);
        let kick = (2.0 * relax).sqrt() * p.amplitude_noise;
        let [pa, pb] = self.phi;
        let mut next = [0.0; 2];
        for (i, (me, other)) in [(pa, pb), (pb, pa)].into_iter().enumerate() {
            let rate = w0 + pull * (phase_v - me).sin() + couple * (other - me).sin();
            next[i] = wrap(me + h * rate + diffuse * self.rng.normal());
            self.mag_noise[i] += -relax * self.mag_noise[i] + kick * self.rng.normal();
        }
        self.phi = next;

        let q = 0.5 * p.rho * u * u;
        let half = 0.5 * p.span;
        let (l0, l1) = (p.limit_v_start, p.limit_v_full);
        let limit =
            p.limit_floor + (1.0 - p.limit_floor) * ((v_hat - l0) / (l1 - l0)).clamp(0.0, 1.0);
        let branch_limit = 1.0 - (1.0 - p.lower_branch_limit) * self.branch;
        // past the end the wake sheds as from a fixed cylinder: its force no longer grows
        // with a motion it does not follow
        let cv = holds * self.magnitude(self.a_hat, st, a0 * limit * branch_limit)
            + (1.0 - holds) * p.cl0;
        let damping = 0.5 * p.rho * p.d * half * u * p.flow_damping * ydot;
        // reactive part: −ΔC_a m_a' ÿ with ÿ ≈ −ω̂² y for the (near-harmonic) locked motion
        let (va, vb) = (p.wake_added_mass_v_start, p.wake_added_mass_v_end);
        let x = ((v_hat - va) / (vb - va)).clamp(0.0, 1.0);
        let dca = (p.wake_added_mass_low
            - (p.wake_added_mass_low + p.wake_added_mass) * x * x * (3.0 - 2.0 * x))
            * lock;
        // the added-mass terms multiply the displacement, so a 2ω ripple in ω̂² would bias
        // them: they take ω̂ through one more of the tracker's low-passes
        self.w_steady += a * (w_hat - self.w_steady);
        let w_s = self.w_steady;
        let m_w2 = p.rho * 0.25 * PI * p.d * p.d * half * w_s * w_s; // m_a' ω̂² per unit ΔC_a
        let k_wake = q * p.d * half * cv;
        let amplitude = (2.0 * y2).sqrt().max(1e-6 * p.d);
        // the locked wake's C_EA: C_A + ΔC_a + its part in phase with displacement at the
        // motion's frequency, as added mass. Below the bound the wake's stiffening is cut, and
        // never more than it: the cut takes away stiffness the wake gave, so it cannot leave
        // a structure lighter than the bound (m* < −C_EA,min) with less than its own spring
        let floor = p.effective_added_mass_min - p.added_mass_coefficient;
        let stiffening = k_wake * lock_sin(w_s - w0, pull) / amplitude;
        let own = dca * m_w2 + stiffening;
        let c_ea = p.added_mass_coefficient + own / m_w2.max(1e-12);
        let cut = (floor * m_w2 - own).max(0.0).min((-stiffening).max(0.0));
        // the cut acts on the displacement's phase, sin φ_ẏ, as the wake's own force does, so
        // its force stays within the wake's whatever the tracked amplitude does
        let reactive = dca * m_w2 * yd + cut * amplitude * phase_v.sin();
        let onset = if c_ea < p.lower_branch_onset {
            lock
        } else {
            0.0
        };
        self.branch += 0.25 * a * (onset - self.branch);
        let lift = |i: usize| {
            q * p.d * half * cv * (1.0 + self.mag_noise[i]) * next[i].cos() - damping + reactive
        };
        let amplification = 1.0 + 1.043 * (2f64.sqrt() * self.a_hat).powf(0.65);
        let cx = p.drag_fluctuation_fixed + p.drag_fluctuation * self.a_hat.min(1.0);
        let fluctuating = q * cx * (next[0] + next[1]).cos();
        // the mean drag on the velocity relative to the cylinder, (U − ẋ)|U − ẋ|: the
        // in-line motion's own flow damping, −ρ D L U C_D ẋ to first order
        let relative = u - xdot;
        let mean = 0.5 * p.rho * relative * relative.abs() * p.cd0 * amplification;
        let drag = p.d * p.span * (mean + fluctuating);
        (lift(0), lift(1), drag)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> WaterParams {
        WaterParams {
            rho: 1000.0,
            d: 0.0762,
            span: 2.0,
            nu: 1e-6,
            strouhal: 0.0,
            cl0: 0.3,
            excitation_scale: 0.6,
            excitation_small: 1.0,
            amplitude_scale: 1.0,
            sync_band_slow: 0.7,
            sync_band_fast: 0.3,
            wake_added_mass: 1.6,
            wake_added_mass_low: 0.5,
            limit_v_start: 3.5,
            limit_v_full: 5.3,
            limit_floor: 0.3,
            wake_added_mass_v_start: 4.5,
            wake_added_mass_v_end: 7.0,
            added_mass_coefficient: 1.0,
            effective_added_mass_min: -0.54,
            lower_branch_onset: 0.0,
            lower_branch_limit: 0.5,
            sync_end_v: 9.25,
            sync_amplitude: 0.1,
            flow_damping: 0.2,
            cd0: 1.15,
            drag_fluctuation_fixed: 0.05,
            drag_fluctuation: 0.15,
            phase_diffusion: 0.05,
            span_coupling: 0.1,
            amplitude_noise: 0.0,
            seed: 3,
        }
    }

    /// Prescribed motion y = A sin ωt; over the last half of `t_end`, the mean coefficient
    /// of the lift in phase with velocity, C_lv, and the effective added mass C_EA = C_A + the
    /// lift in phase with displacement as added mass (F = C ρπD²L/4 ω² y).
    fn forced(w: &mut Water, a_d: f64, omega: f64, u: f64, t_end: f64) -> (f64, f64) {
        let p = w.p;
        let h = 5e-4;
        let n = (t_end / h) as usize;
        let (mut cos, mut sin, mut den) = (0.0, 0.0, 0.0);
        for k in 0..n {
            let t = k as f64 * h;
            let y = a_d * p.d * (omega * t).sin();
            let v = a_d * p.d * omega * (omega * t).cos();
            let (fa, fb, _) = w.force(t, h, &[y, 0.0], &[v, 0.0], u);
            if k > n / 2 {
                cos += (fa + fb) * (omega * t).cos();
                sin += (fa + fb) * (omega * t).sin();
                den += 1.0;
            }
        }
        let m_a = p.rho * 0.25 * PI * p.d * p.d * p.span;
        let clv = 2.0 * cos / den / (0.5 * p.rho * u * u * p.d * p.span);
        let c_ea = p.added_mass_coefficient + 2.0 * sin / den / (m_a * omega * omega * a_d * p.d);
        (clv, c_ea)
    }

    #[test]
    fn locked_wake_feeds_energy_below_the_limit_and_takes_it_above() {
        let u = 0.25;
        let re = u * 0.0762 / 1e-6;
        let w = Water::new(params()).unwrap();
        let st = w.strouhal(re);
        let omega = TAU * st * u / 0.0762; // at the Strouhal frequency: θ = 0
        let a0 = w.amplitude_limit(re);
        assert!((a0 - 1.153).abs() < 0.01, "A₀ = {a0}");
        let below = forced(&mut Water::new(params()).unwrap(), 0.5 * a0, omega, u, 60.0).0;
        let above = forced(&mut Water::new(params()).unwrap(), 1.3 * a0, omega, u, 60.0).0;
        assert!(below > 0.5, "C_lv at A/D {} = {below}", 0.5 * a0);
        assert!(above < 0.0, "C_lv at A/D {} = {above}", 1.3 * a0);
    }

    #[test]
    fn unlocked_wake_does_no_net_work_and_sheds_at_strouhal() {
        // motion far below the synchronization band: the wake keeps its own frequency
        let u = 0.25;
        let w0 = TAU * 0.198 * u / 0.0762;
        let clv = forced(&mut Water::new(params()).unwrap(), 0.3, 0.3 * w0, u, 200.0).0;
        assert!(clv.abs() < 0.1, "C_lv = {clv}");
    }

    #[test]
    fn the_lower_branch_bounds_the_effective_added_mass_and_its_amplitude() {
        // forced at U/(f D) = 8, past the phase jump: the locked wake's stiffening alone would
        // take C_EA well below −0.54; the bound holds it there (Govardhan & Williamson 2000)
        let u = 0.25;
        let omega = TAU * u / (8.0 * 0.0762);
        let mut free = params();
        free.effective_added_mass_min = -10.0;
        let (_, unbounded) = forced(&mut Water::new(free).unwrap(), 0.5, omega, u, 120.0);
        let (_, bounded) = forced(&mut Water::new(params()).unwrap(), 0.5, omega, u, 120.0);
        assert!(unbounded < -0.8, "C_EA without the bound {unbounded}");
        // the bound acts on Adler's mean lock phase; the phase diffusion near the lock's
        // edge moves the real mean a little past it
        assert!((bounded + 0.54).abs() < 0.1, "C_EA {bounded}");
        let mut still = params();
        still.phase_diffusion = 0.0;
        let (_, exact) = forced(&mut Water::new(still).unwrap(), 0.5, omega, u, 120.0);
        assert!(
            (exact + 0.54).abs() < 0.06,
            "C_EA without phase diffusion {exact}"
        );
        // the lower branch's amplitude limit: A/D = 0.8 takes energy in on the upper branch's
        // limit, and gives it back on the lower branch's
        let mut upper = params();
        upper.lower_branch_limit = 1.0;
        let (gains, _) = forced(&mut Water::new(upper).unwrap(), 0.8, omega, u, 120.0);
        let (loses, _) = forced(&mut Water::new(params()).unwrap(), 0.8, omega, u, 120.0);
        assert!(
            gains > 0.05 && loses < 0.0,
            "C_lv {gains} on the upper limit, {loses} on the lower"
        );
    }

    #[test]
    fn synchronization_ends_at_u_over_f_d_of_sync_end_v() {
        // a motion at U/(f D) = 10.5, inside the slow band but past V_end = 9.25: the wake
        // lets go and sheds at St; what is left is the flow damping, C_lv = −C_fd (A/D) 2π/V
        let (u, v, a_d) = (0.25, 10.5, 0.3);
        let omega = TAU * u / (v * 0.0762);
        let (released, _) = forced(&mut Water::new(params()).unwrap(), a_d, omega, u, 200.0);
        let mut later = params();
        later.sync_end_v = 14.0;
        let (held, _) = forced(&mut Water::new(later).unwrap(), a_d, omega, u, 200.0);
        let damping = -params().flow_damping * a_d * TAU / v;
        assert!(
            (released - damping).abs() < 0.06,
            "C_lv past the end {released}, damping {damping}"
        );
        assert!(
            held > 0.05 && held - released > 0.1,
            "C_lv with the end moved to 14: {held}"
        );
    }

    #[test]
    fn same_seed_same_force() {
        let run = |seed| {
            let mut p = params();
            p.seed = seed;
            p.amplitude_noise = 0.1;
            let mut w = Water::new(p).unwrap();
            (0..5000)
                .map(|k| w.force(k as f64 * 1e-3, 1e-3, &[0.0; 2], &[0.0; 2], 0.25).0)
                .collect::<Vec<_>>()
        };
        assert_eq!(run(5), run(5));
        assert_ne!(run(5), run(6));
    }

    #[test]
    fn in_line_motion_is_damped_by_the_relative_flow_and_the_wake_drags_at_twice_shedding() {
        // the mean drag on U − ẋ takes energy from in-line motion at −ρ D L U C_D ẋ to first
        // order; the fluctuating part repeats at twice the wake's frequency
        let u = 0.25;
        let mut p = params();
        p.drag_fluctuation_fixed = 0.0;
        let mut w = Water::new(p).unwrap();
        let (_, _, still) = w.force(0.0, 1e-3, &[0.0; 2], &[0.0; 2], u);
        let (_, _, moving) = w.force(1e-3, 1e-3, &[0.0; 2], &[0.0, 0.01], u);
        let slope = (moving - still) / 0.01;
        let expect = -1000.0 * 0.0762 * 2.0 * u * 1.15;
        assert!((slope / expect - 1.0).abs() < 0.03, "{slope} vs {expect}");
        // a fixed cylinder: the drag's fluctuation follows cos(φ_a + φ_b)
        let mut p = params();
        p.drag_fluctuation_fixed = 0.1;
        p.phase_diffusion = 0.0;
        let mut w = Water::new(p).unwrap();
        let h = 1e-3;
        let drag: Vec<f64> = (0..20_000)
            .map(|k| w.force(k as f64 * h, h, &[0.0; 2], &[0.0; 2], u).2)
            .collect();
        let tail = &drag[10_000..];
        let mean = tail.iter().sum::<f64>() / tail.len() as f64;
        let q = 0.5 * 1000.0 * u * u * 0.0762 * 2.0;
        let amp = tail.iter().map(|d| (d - mean).abs()).fold(0.0, f64::max) / q;
        assert!((amp - 0.1).abs() < 0.01, "C_x' = {amp}");
        let st = w.strouhal(u * 0.0762 / 1e-6);
        let f2 = 2.0 * st * u / 0.0762;
        let crossings = tail
            .windows(2)
            .filter(|s| s[0] < mean && s[1] >= mean)
            .count() as f64;
        let f = crossings / (tail.len() as f64 * h);
        assert!((f / f2 - 1.0).abs() < 0.05, "{f} Hz vs 2 f_s = {f2} Hz");
    }

    #[test]
    fn rejects_impossible_parameters() {
        let mut p = params();
        p.d = 0.0;
        assert!(Water::new(p).unwrap_err().to_string().contains("water.d"));
    }
}
