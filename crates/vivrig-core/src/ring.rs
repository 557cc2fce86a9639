//! A wait-free single-producer/single-consumer ring of log records: the control loop
//! pushes, a logger drains, neither blocks nor allocates.

use std::cell::UnsafeCell;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

use crate::channels::{idx, N_CHANNELS};

/// One logged sample: a value per channel of `channels::CHANNELS`, in its order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LogRecord(pub [f64; N_CHANNELS]);

impl Default for LogRecord {
    fn default() -> Self {
        LogRecord([0.0; N_CHANNELS])
    }
}

impl LogRecord {
    pub const FIELDS: usize = N_CHANNELS;

    pub fn t(&self) -> f64 {
        self.0[idx::T]
    }

    /// Linear interpolation between two records into `out` (for logging at instants between
    /// ticks).
    #[inline]
    pub fn lerp_into(out: &mut LogRecord, a: &LogRecord, b: &LogRecord, alpha: f64) {
        for (o, (x, y)) in out.0.iter_mut().zip(a.0.iter().zip(&b.0)) {
            *o = x + alpha * (y - x);
        }
    }
}

pub struct Ring {
    buf: Box<[UnsafeCell<LogRecord>]>,
    mask: usize,
    head: AtomicUsize, // next write (producer)
    tail: AtomicUsize, // next read (consumer)
    dropped: AtomicU64,
}

// SAFETY: one producer writes slots in [tail, head+cap) it owns; one consumer reads slots in
// [tail, head) after the Release store of head; indices are published with Acquire/Release.
unsafe impl Sync for Ring {}
unsafe impl Send for Ring {}

impl Ring {
    /// A ring holding at least `capacity` records (rounded up to a power of two).
    pub fn new(capacity: usize) -> Self {
        let cap = capacity.max(2).next_power_of_two();
        let buf = (0..cap)
            .map(|_| UnsafeCell::new(LogRecord::default()))
            .collect::<Vec<_>>();
        Ring {
            buf: buf.into_boxed_slice(),
            mask: cap - 1,
            head: AtomicUsize::new(0),
            tail: AtomicUsize::new(0),
            dropped: AtomicU64::new(0),
        }
    }

    pub fn capacity(&self) -> usize {
        self.mask + 1
    }

    pub fn len(&self) -> usize {
        self.head
            .load(Ordering::Acquire)
            .wrapping_sub(self.tail.load(Ordering::Acquire))
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Producer side. Returns false, and counts the record as dropped, when full.
    pub fn push(&self, r: LogRecord) -> bool {
        self.push_with(|slot| *slot = r)
    }

    /// Producer side, filling the next slot in place (no copy of the record through the
    /// stack). Returns false, and counts the record as dropped, when full.
    #[inline]
    pub fn push_with(&self, fill: impl FnOnce(&mut LogRecord)) -> bool {
        let head = self.head.load(Ordering::Relaxed);
        let tail = self.tail.load(Ordering::Acquire);
        if head.wrapping_sub(tail) == self.capacity() {
            self.dropped.fetch_add(1, Ordering::Relaxed);
            return false;
        }
        // SAFETY: the slot at head is not visible to the consumer until head is published.
        fill(unsafe { &mut *self.buf[head & self.mask].get() });
        self.head.store(head.wrapping_add(1), Ordering::Release);
        true
    }

    /// Consumer side: move up to `out.len()` records into `out`, returning how many.
    pub fn pop_into(&self, out: &mut [LogRecord]) -> usize {
        let tail = self.tail.load(Ordering::Relaxed);
        let head = self.head.load(Ordering::Acquire);
        let n = head.wrapping_sub(tail).min(out.len());
        for (i, o) in out.iter_mut().enumerate().take(n) {
            // SAFETY: slots in [tail, head) were published by the producer's Release store.
            *o = unsafe { *self.buf[(tail + i) & self.mask].get() };
        }
        self.tail.store(tail.wrapping_add(n), Ordering::Release);
        n
    }

    /// Consumer side: move up to `out.len() / FIELDS` records into `out`, each as its
    /// channels' values in table order (one copy, straight into the caller's array).
    pub fn pop_values(&self, out: &mut [f64]) -> usize {
        let tail = self.tail.load(Ordering::Relaxed);
        let head = self.head.load(Ordering::Acquire);
        let n = head.wrapping_sub(tail).min(out.len() / LogRecord::FIELDS);
        let (records, _) = out.as_chunks_mut::<{ LogRecord::FIELDS }>();
        for (i, o) in records.iter_mut().take(n).enumerate() {
            // SAFETY: slots in [tail, head) were published by the producer's Release store.
            // A fixed-size copy, which compiles to moves rather than a call to memcpy.
            *o = unsafe { (*self.buf[(tail + i) & self.mask].get()).0 };
        }
        self.tail.store(tail.wrapping_add(n), Ordering::Release);
        n
    }

    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    #[test]
    fn records_cross_threads_in_order_and_overflow_is_counted() {
        let ring = Arc::new(Ring::new(1000));
        assert_eq!(ring.capacity(), 1024);
        let prod = {
            let r = ring.clone();
            std::thread::spawn(move || {
                let mut k = 0u64;
                while k < 100_000 {
                    let mut rec = LogRecord::default();
                    rec.0[idx::T] = k as f64;
                    if r.push(rec) {
                        k += 1;
                    } else {
                        std::hint::spin_loop();
                    }
                }
            })
        };
        let mut out = vec![LogRecord::default(); 256];
        let mut next = 0u64;
        while next < 100_000 {
            let n = ring.pop_into(&mut out);
            for r in &out[..n] {
                assert_eq!(r.t(), next as f64);
                next += 1;
            }
        }
        prod.join().unwrap();
        let small = Ring::new(2);
        assert!(small.push(LogRecord::default()) && small.push(LogRecord::default()));
        assert!(!small.push(LogRecord::default()));
        assert_eq!(small.dropped(), 1);
        assert_eq!(small.len(), 2);
        // values straight into a flat array, record by record
        let mut flat = vec![1.0; 3 * LogRecord::FIELDS];
        assert_eq!(small.pop_values(&mut flat), 2);
        assert!(flat[..2 * LogRecord::FIELDS].iter().all(|v| *v == 0.0));
        assert!(small.is_empty());
    }
}
