//! Linear time-invariant stepping: a cascade of second-order sections.
//!
//! The discrete controller of the paper's Eq. 29 is order 6; multiplied out as one
//! polynomial its coefficients lose precision, so it is realised as biquads in series,
//! each in transposed direct form II (the form `scipy.signal.sosfilt` uses, so the two
//! agree to rounding).

pub use crate::error::SosError;
use crate::error::{Error, Result};

/// One second-order section `(b0 + b1 z⁻¹ + b2 z⁻²) / (1 + a1 z⁻¹ + a2 z⁻²)`,
/// normalised so that `a0 = 1`, with its two delay states.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sos {
    b: [f64; 3],
    a: [f64; 2],
    z: [f64; 2],
}

impl Sos {
    /// Build a section from `[b0, b1, b2, a0, a1, a2]`, dividing through by `a0`.
    pub fn new(row: [f64; 6], section: usize) -> Result<Self, SosError> {
        if row.iter().any(|c| !c.is_finite()) {
            return Err(SosError::NonFinite { section });
        }
        let a0 = row[3];
        if a0 == 0.0 {
            return Err(SosError::BadLeadingCoefficient { section, a0 });
        }
        Ok(Sos {
            b: [row[0] / a0, row[1] / a0, row[2] / a0],
            a: [row[4] / a0, row[5] / a0],
            z: [0.0; 2],
        })
    }

    /// Largest pole modulus of this section's denominator `z² + a1 z + a2`.
    pub fn pole_radius(&self) -> f64 {
        let (a1, a2) = (self.a[0], self.a[1]);
        let disc = a1 * a1 - 4.0 * a2;
        if disc < 0.0 {
            // complex pair: |p|² = a2
            a2.sqrt()
        } else {
            let r = disc.sqrt();
            ((-a1 + r) * 0.5).abs().max(((-a1 - r) * 0.5).abs())
        }
    }

    #[inline(always)]
    pub fn step(&mut self, x: f64) -> f64 {
        // scipy's sosfilt, operation for operation and unfused, so that the two agree to the
        // last bit on every CPU (`_sosfilt.pyx`: x_cur = b0 x + z0, z0 = b1 x − a1 x_cur + z1,
        // z1 = b2 x − a2 x_cur)
        let y = self.b[0] * x + self.z[0];
        self.z[0] = self.b[1] * x - self.a[0] * y + self.z[1];
        self.z[1] = self.b[2] * x - self.a[1] * y;
        y
    }

    pub fn reset(&mut self) {
        self.z = [0.0; 2];
    }

    /// Put the section at rest under a constant input `x`; returns its steady output.
    /// A pole at z = 1 has no steady state for a non-zero input; the output is then
    /// taken as 0 (a zero at z = 1 upstream makes that input zero in practice).
    pub fn settle(&mut self, x: f64) -> f64 {
        let den = 1.0 + self.a[0] + self.a[1];
        let y = if den.abs() > 1e-300 {
            (self.b[0] + self.b[1] + self.b[2]) * x / den
        } else {
            0.0
        };
        self.z[1] = self.b[2] * x - self.a[1] * y;
        self.z[0] = y - self.b[0] * x;
        y
    }

    pub fn coefficients(&self) -> [f64; 6] {
        [self.b[0], self.b[1], self.b[2], 1.0, self.a[0], self.a[1]]
    }
}

/// Sections in series. Stepping never allocates: the sections live in a vector sized once
/// when the cascade is built, before any control loop starts.
#[derive(Clone, Debug, PartialEq)]
pub struct SosCascade {
    sections: Vec<Sos>,
    feedthrough: f64, // the product of the sections' b0, fixed with the coefficients
}

impl SosCascade {
    /// Build a cascade from rows `[b0, b1, b2, a0, a1, a2]`. Coefficients are checked to be
    /// finite with non-zero `a0`; stability is checked separately by [`SosCascade::require_stable`].
    pub fn new(rows: &[[f64; 6]]) -> Result<Self, SosError> {
        let sections = rows
            .iter()
            .enumerate()
            .map(|(i, r)| Sos::new(*r, i))
            .collect::<Result<Vec<_>, _>>()?;
        let feedthrough = sections.iter().map(|s| s.b[0]).product();
        Ok(SosCascade {
            sections,
            feedthrough,
        })
    }

    /// Reject a cascade any of whose poles lie on or outside the unit circle.
    pub fn require_stable(&self) -> Result<(), SosError> {
        for (section, s) in self.sections.iter().enumerate() {
            let pole_radius = s.pole_radius();
            // written so that a NaN radius also counts as unstable
            if pole_radius.is_nan() || pole_radius >= 1.0 {
                return Err(SosError::Unstable {
                    section,
                    pole_radius,
                });
            }
        }
        Ok(())
    }

    pub fn len(&self) -> usize {
        self.sections.len()
    }

    pub fn is_empty(&self) -> bool {
        self.sections.is_empty()
    }

    #[inline]
    pub fn step(&mut self, x: f64) -> f64 {
        self.sections.iter_mut().fold(x, |v, s| s.step(v))
    }

    /// Filter a whole block in place, carrying state across calls.
    pub fn process_in_place(&mut self, xs: &mut [f64]) {
        for x in xs.iter_mut() {
            *x = self.step(*x);
        }
    }

    pub fn reset(&mut self) {
        self.sections.iter_mut().for_each(Sos::reset);
    }

    /// Put the whole cascade at rest under a constant input `x` (e.g. a pluck's hold force),
    /// so that stepping with `x` leaves it unchanged.
    pub fn settle(&mut self, x: f64) -> f64 {
        self.sections.iter_mut().fold(x, |v, s| s.settle(v))
    }

    /// Direct feed-through of the whole cascade: the product of the sections' `b0`.
    /// Zero for a strictly proper controller, which is what lets the loop compute a
    /// command from the current sample without an algebraic loop.
    pub fn feedthrough(&self) -> f64 {
        self.feedthrough
    }

    pub fn rows(&self) -> Vec<[f64; 6]> {
        self.sections.iter().map(Sos::coefficients).collect()
    }

    /// This sample's output as an affine function of this sample's input, without stepping:
    /// `(output for input 0, feed-through)`. What closes an algebraic loop through the cascade
    /// exactly (`structure.rs`).
    pub fn affine(&self) -> (f64, f64) {
        let free = self.sections.iter().fold(0.0, |v, s| s.b[0] * v + s.z[0]);
        (free, self.feedthrough())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive_filter(b: &[f64], a: &[f64], x: &[f64]) -> Vec<f64> {
        // Direct difference equation on the multiplied-out polynomials; fine at low order.
        let mut y = vec![0.0; x.len()];
        for n in 0..x.len() {
            let mut acc = 0.0;
            for (k, bk) in b.iter().enumerate() {
                if n >= k {
                    acc += bk * x[n - k];
                }
            }
            for (k, ak) in a.iter().enumerate().skip(1) {
                if n >= k {
                    acc -= ak * y[n - k];
                }
            }
            y[n] = acc / a[0];
        }
        y
    }

    fn poly_mul(p: &[f64], q: &[f64]) -> Vec<f64> {
        let mut r = vec![0.0; p.len() + q.len() - 1];
        for (i, pi) in p.iter().enumerate() {
            for (j, qj) in q.iter().enumerate() {
                r[i + j] += pi * qj;
            }
        }
        r
    }

    #[test]
    fn two_sections_match_the_difference_equation_of_their_product() {
        let s1 = [0.2, 0.4, 0.2, 1.0, -0.5, 0.25];
        let s2 = [1.0, -0.3, 0.1, 2.0, -1.2, 0.5];
        let mut c = SosCascade::new(&[s1, s2]).unwrap();
        let b = poly_mul(&s1[..3], &s2[..3]);
        let a = poly_mul(&s1[3..], &s2[3..]);
        let x: Vec<f64> = (0..200)
            .map(|n| ((n * 37 % 17) as f64 - 8.0) / 3.0)
            .collect();
        let want = naive_filter(&b, &a, &x);
        for (n, xn) in x.iter().enumerate() {
            let got = c.step(*xn);
            assert!(
                (got - want[n]).abs() <= 1e-12 * (1.0 + want[n].abs()),
                "n={n}"
            );
        }
    }

    #[test]
    fn impulse_response_of_a_single_pole_decays_geometrically() {
        // y[n] = 0.9 y[n-1] + x[n]: impulse response 0.9^n
        let mut c = SosCascade::new(&[[1.0, 0.0, 0.0, 1.0, -0.9, 0.0]]).unwrap();
        let mut xs = vec![0.0; 50];
        xs[0] = 1.0;
        c.process_in_place(&mut xs);
        for (n, y) in xs.iter().enumerate() {
            assert!((y - 0.9f64.powi(n as i32)).abs() < 1e-14);
        }
    }

    #[test]
    fn reset_clears_state_and_feedthrough_is_product_of_b0() {
        let mut c = SosCascade::new(&[
            [0.5, 0.1, 0.0, 1.0, -0.2, 0.0],
            [0.0, 1.0, 0.0, 1.0, 0.0, 0.0],
        ])
        .unwrap();
        assert_eq!(c.feedthrough(), 0.0);
        let first = c.step(1.0);
        c.step(3.0);
        c.reset();
        assert_eq!(c.step(1.0), first);
    }

    #[test]
    fn settled_cascade_stays_at_rest() {
        let mut c = SosCascade::new(&[
            [0.3, 0.2, 0.1, 1.0, -0.5, 0.2],
            [1.0, -1.0, 0.0, 1.0, -1.2, 0.5],
        ])
        .unwrap();
        let y = c.settle(2.0);
        assert!(y.abs() < 1e-15); // the zero at z = 1 in section 2 blocks DC
        for _ in 0..10 {
            assert!((c.step(2.0) - y).abs() < 1e-14);
        }
    }

    #[test]
    fn rejects_zero_a0_nonfinite_and_unstable_sections() {
        assert!(matches!(
            SosCascade::new(&[[1.0, 0.0, 0.0, 0.0, 0.1, 0.0]]),
            Err(SosError::BadLeadingCoefficient { section: 0, .. })
        ));
        assert!(matches!(
            SosCascade::new(&[
                [1.0, 0.0, 0.0, 1.0, 0.0, 0.0],
                [f64::NAN, 0.0, 0.0, 1.0, 0.0, 0.0]
            ]),
            Err(SosError::NonFinite { section: 1 })
        ));
        // z² - 2.1 z + 1.1 = (z-1)(z-1.1): pole at 1.1
        let c = SosCascade::new(&[[1.0, 0.0, 0.0, 1.0, -2.1, 1.1]]).unwrap();
        match c.require_stable() {
            Err(SosError::Unstable { pole_radius, .. }) => {
                assert!((pole_radius - 1.1).abs() < 1e-12)
            }
            other => panic!("expected instability, got {other:?}"),
        }
        // complex pair of radius 0.95
        let c = SosCascade::new(&[[1.0, 0.0, 0.0, 1.0, -1.0, 0.9025]]).unwrap();
        assert!(c.require_stable().is_ok());
        assert!((c.rows()[0][5] - 0.9025).abs() < 1e-15);
    }
}

/// A discrete linear system `x ← Φ x + Γ u` that owns its state, with fixed sizes chosen at
/// construction so that stepping never allocates.
///
/// Stored column-major in blocks of [`LANES`] rows, each block keeping only the columns of Φ
/// that have a non-zero entry in its rows (a rig's structure does not feel its amplifiers, so
/// whole columns vanish for those rows), and stepped as a sum of scaled columns into
/// accumulators that live in registers: a row-by-row dot product would be one long dependent
/// chain of floating-point additions, and an accumulator in memory a chain of
/// store-to-load forwards. The state is double-buffered in whole blocks: a step writes the
/// other buffer and swaps the two, where copying a 14-state vector back was two calls to
/// `memcpy` per tick.
#[derive(Clone, Debug)]
pub struct DiscreteSs {
    n: usize,
    m: usize,
    phi_cols: Vec<[f64; LANES]>, // each block's non-zero columns, block after block
    phi_idx: Vec<usize>,         // the state each of those columns multiplies
    block_start: Vec<usize>,     // where each block's columns begin in phi_cols (blocks + 1)
    gamma_cols: Vec<[f64; LANES]>,
    x: Vec<[f64; LANES]>, // the state, padded to whole blocks (the padding stays zero)
    next: Vec<[f64; LANES]>, // the buffer a step writes before the swap
    /// The CPU has fused multiply-adds and 256-bit vectors, so the step takes the kernel
    /// compiled for them (a portable build's baseline has neither).
    fused: bool,
}

/// Whether this CPU runs the fused kernel (x86-64 with AVX2 and FMA).
fn fused_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Rows handled together; eight f64 fill one AVX-512 register (two AVX2 registers).
pub const LANES: usize = 8;

impl DiscreteSs {
    /// `phi` is n×n and `gamma` n×m, both row-major.
    pub fn new(n: usize, m: usize, phi: Vec<f64>, gamma: Vec<f64>) -> Result<Self> {
        if phi.len() != n * n || gamma.len() != n * m {
            return Err(Error::invalid(format!(
                "state-space sizes do not agree: Φ has {} entries for n = {n}, Γ {} for n×m = {}",
                phi.len(),
                gamma.len(),
                n * m
            )));
        }
        if phi.iter().chain(gamma.iter()).any(|v| !v.is_finite()) {
            return Err(Error::invalid("state-space matrices must be finite"));
        }
        let blocks = n.div_ceil(LANES).max(1);
        let column = |a: &[f64], cols: usize, b: usize, j: usize| {
            let mut c = [0.0; LANES];
            for (r, slot) in c.iter_mut().enumerate() {
                let i = b * LANES + r;
                if i < n {
                    *slot = a[i * cols + j];
                }
            }
            c
        };
        let (mut phi_cols, mut phi_idx, mut block_start) = (Vec::new(), Vec::new(), vec![0]);
        let mut gamma_cols = Vec::new();
        for b in 0..blocks {
            for j in 0..n {
                let c = column(&phi, n, b, j);
                if c.iter().any(|v| *v != 0.0) {
                    phi_cols.push(c);
                    phi_idx.push(j);
                }
            }
            block_start.push(phi_cols.len());
            for j in 0..m {
                gamma_cols.push(column(&gamma, m, b, j));
            }
        }
        Ok(DiscreteSs {
            n,
            m,
            phi_cols,
            phi_idx,
            block_start,
            gamma_cols,
            x: vec![[0.0; LANES]; blocks],
            next: vec![[0.0; LANES]; blocks],
            fused: fused_available(),
        })
    }

    pub fn states(&self) -> usize {
        self.n
    }

    pub fn inputs(&self) -> usize {
        self.m
    }

    /// The state x (n values).
    #[inline]
    pub fn state(&self) -> &[f64] {
        &self.x.as_flattened()[..self.n]
    }

    pub fn set_state(&mut self, x: &[f64]) -> Result<()> {
        if x.len() != self.n {
            return Err(Error::invalid(format!(
                "a state of {} values for n = {}",
                x.len(),
                self.n
            )));
        }
        self.x.as_flattened_mut()[..self.n].copy_from_slice(x);
        Ok(())
    }

    /// Take another plant's state, of the same size (a switch between two modes of one
    /// system); no allocation.
    #[inline]
    pub fn copy_state_from(&mut self, other: &DiscreteSs) {
        debug_assert_eq!(self.n, other.n);
        self.x.copy_from_slice(&other.x);
    }

    /// Set the last state (a mode's own coordinate, such as a backlash's lost motion).
    #[inline]
    pub fn set_last(&mut self, v: f64) {
        if let Some(slot) = self.x.as_flattened_mut()[..self.n].last_mut() {
            *slot = v;
        }
    }

    /// x ← Φ x + Γ u.
    #[inline]
    pub fn step(&mut self, u: &[f64]) {
        #[cfg(target_arch = "x86_64")]
        if self.fused {
            // SAFETY: `fused` is set only where the CPU reports AVX2 and FMA
            return unsafe { self.step_fused(u) };
        }
        self.step_with(u, |c, v, a| c * v + a)
    }

    /// The step compiled for AVX2 and FMA, chosen at run time: a wheel built for any x86-64
    /// runs everywhere and still takes the vector units where they exist.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn step_fused(&mut self, u: &[f64]) {
        self.step_with(u, |c, v, a| c.mul_add(v, a))
    }

    #[inline(always)]
    fn step_with(&mut self, u: &[f64], mac: impl Fn(f64, f64, f64) -> f64) {
        let m = self.m;
        let x = self.x.as_flattened();
        for (b, out) in self.next.iter_mut().enumerate() {
            // two accumulators over alternate columns: one would be a chain of dependent
            // fused multiply-adds, bound by their latency rather than their throughput
            let (mut even, mut odd) = ([0.0f64; LANES], [0.0f64; LANES]);
            let range = self.block_start[b]..self.block_start[b + 1];
            let cols = &self.phi_cols[range.clone()];
            let idx = &self.phi_idx[range];
            let mut pairs = cols.iter().zip(idx.iter());
            while let Some((c0, j0)) = pairs.next() {
                let v0 = x[*j0];
                for (a, c) in even.iter_mut().zip(c0.iter()) {
                    *a = mac(*c, v0, *a);
                }
                if let Some((c1, j1)) = pairs.next() {
                    let v1 = x[*j1];
                    for (a, c) in odd.iter_mut().zip(c1.iter()) {
                        *a = mac(*c, v1, *a);
                    }
                }
            }
            let gamma = &self.gamma_cols[b * m..(b + 1) * m];
            // inputs that are exactly zero (the fluid forces in air) contribute nothing
            for (col, v) in gamma.iter().zip(u.iter()).filter(|(_, v)| **v != 0.0) {
                for (a, c) in odd.iter_mut().zip(col.iter()) {
                    *a = mac(*c, *v, *a);
                }
            }
            for ((o, e), d) in out.iter_mut().zip(even.iter()).zip(odd.iter()) {
                *o = e + d;
            }
        }
        std::mem::swap(&mut self.x, &mut self.next);
    }
}

#[cfg(test)]
mod ss_tests {
    use super::*;

    #[test]
    fn discrete_ss_steps_a_known_system() {
        // x1' = 0.5 x1 + u, x2' = x1: after u = 1 then 0, x = (1, 0) then (0.5, 1)
        let mut s = DiscreteSs::new(2, 1, vec![0.5, 0.0, 1.0, 0.0], vec![1.0, 0.0]).unwrap();
        s.step(&[1.0]);
        assert_eq!(s.state(), [1.0, 0.0]);
        s.step(&[0.0]);
        assert_eq!(s.state(), [0.5, 1.0]);
        assert!(DiscreteSs::new(2, 1, vec![0.0; 3], vec![0.0; 2]).is_err());
        assert!(s.set_state(&[1.0]).is_err());
    }

    #[test]
    fn columns_that_vanish_for_a_block_are_skipped_and_the_step_is_the_dense_one() {
        // 12 states: the last 4 (a second block) feel only states 0 and 1
        let n = 12;
        let mut phi = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                if i < 8 || j < 2 {
                    phi[i * n + j] = ((i * 7 + j * 3) % 11) as f64 / 20.0 - 0.25;
                }
            }
        }
        let gamma: Vec<f64> = (0..n).map(|i| i as f64 / 10.0).collect();
        let mut s = DiscreteSs::new(n, 1, phi.clone(), gamma.clone()).unwrap();
        assert_eq!(
            s.phi_cols.len(),
            n + 2,
            "block two keeps only its two live columns"
        );
        let mut dense: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        s.set_state(&dense).unwrap();
        for k in 0..5 {
            let u = [k as f64 * 0.1];
            s.step(&u);
            dense = (0..n)
                .map(|i| (0..n).map(|j| phi[i * n + j] * dense[j]).sum::<f64>() + gamma[i] * u[0])
                .collect();
            for (a, b) in s.state().iter().zip(&dense) {
                assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "{a} vs {b}");
            }
        }
    }
}
