//! Fixed-size log histograms for timing, so that recording a tick never allocates.

/// Log-spaced histogram of non-negative durations from 1 ns to 1 s (8 bins per octave).
#[derive(Clone, Debug)]
pub struct Histogram {
    bins: [u64; Self::N],
    count: u64,
    max: f64,
    sum: f64,
}

impl Default for Histogram {
    fn default() -> Self {
        Histogram {
            bins: [0; Self::N],
            count: 0,
            max: 0.0,
            sum: 0.0,
        }
    }
}

impl Histogram {
    const PER_OCTAVE: f64 = 8.0;
    const N: usize = 8 * 30 + 2;
    const LO: f64 = 1e-9;

    fn index(v: f64) -> usize {
        if v <= Self::LO {
            return 0;
        }
        let i = ((v / Self::LO).log2() * Self::PER_OCTAVE) as usize + 1;
        i.min(Self::N - 1)
    }

    pub fn record(&mut self, v: f64) {
        let v = v.abs();
        self.bins[Self::index(v)] += 1;
        self.count += 1;
        self.sum += v;
        if v > self.max {
            self.max = v;
        }
    }

    pub fn count(&self) -> u64 {
        self.count
    }

    pub fn max(&self) -> f64 {
        self.max
    }

    pub fn mean(&self) -> f64 {
        if self.count == 0 {
            0.0
        } else {
            self.sum / self.count as f64
        }
    }

    /// The non-empty bins as (lower edge, upper edge, count) [s], in order.
    pub fn bins(&self) -> impl Iterator<Item = (f64, f64, u64)> + '_ {
        self.bins
            .iter()
            .enumerate()
            .filter(|(_, c)| **c > 0)
            .map(|(i, c)| {
                let hi = Self::LO * 2f64.powf(i as f64 / Self::PER_OCTAVE);
                let lo = if i == 0 {
                    0.0
                } else {
                    Self::LO * 2f64.powf((i - 1) as f64 / Self::PER_OCTAVE)
                };
                (lo, hi, *c)
            })
    }

    /// Upper edge of the bin holding quantile q (a conservative estimate, ≤ 9 % high).
    pub fn quantile(&self, q: f64) -> f64 {
        if self.count == 0 {
            return 0.0;
        }
        let target = (q * self.count as f64).ceil().max(1.0) as u64;
        let mut acc = 0;
        for (i, c) in self.bins.iter().enumerate() {
            acc += c;
            if acc >= target {
                let edge = Self::LO * 2f64.powf(i as f64 / Self::PER_OCTAVE);
                return edge.min(self.max);
            }
        }
        self.max
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_bracket_the_data() {
        let mut h = Histogram::default();
        for k in 1..=1000 {
            h.record(k as f64 * 1e-6);
        }
        let p50 = h.quantile(0.5);
        assert!((500e-6..=550e-6).contains(&p50), "{p50}");
        assert_eq!(h.quantile(1.0), 1e-3);
        assert_eq!(h.count(), 1000);
        assert!((h.mean() - 500.5e-6).abs() < 1e-12);
        let bins: Vec<_> = h.bins().collect();
        assert_eq!(bins.iter().map(|b| b.2).sum::<u64>(), 1000);
        assert!(bins.iter().all(|(lo, hi, _)| lo < hi));
        assert!(bins.windows(2).all(|w| w[0].1 <= w[1].0 + 1e-18));
    }
}
