//! How a run's time passes: simulated on the caller's thread (stepped as the drain asks),
//! simulated on a thread of its own (as fast as the drain keeps up), or the wall clock on a
//! real-time thread at a priority. Every kind of run (the loop on any backend, a rig-free
//! run) is a `Stepper`, so each driver is written once.

use std::sync::Arc;
use std::thread::JoinHandle;

use super::outcome::Outcome;
use super::phase::Phase;
use crate::error::{Error, Result};
use crate::ring::Ring;
use crate::rt::{request_realtime, RtGrant};

/// The driver a run configuration names (`"thread"`). A hardware backend runs in real time
/// whatever is named: its time passes by itself.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum DriverConfig {
    /// Simulated time on the caller's thread: each drain steps the run until its records
    /// fill the hand-over or the run ends.
    Inline,
    /// Simulated time on a thread of its own, waiting for the drain when the ring fills.
    Thread,
    /// The wall clock on a thread of its own, SCHED_FIFO at the configuration's `priority`
    /// where permitted.
    Realtime,
}

/// A run the drivers can step: the loop (`Run`) or a rig-free run.
pub trait Stepper: Send {
    /// Bring the backend up (a bus to OP); on the caller's thread, before any driver starts.
    fn configure(&mut self) -> Result<()> {
        Ok(())
    }
    /// Arm the backend and start the clock; a refusal leaves the run faulted with its reason.
    fn enable(&mut self) -> Result<()>;
    /// One step of time. False once the run is over (or was never enabled).
    fn tick(&mut self, ring: &Ring) -> bool;
    fn phase(&self) -> Phase;
    fn outcome(&self, ring: &Ring) -> Outcome;
    /// Measure the compute time of every tick (real time), not one in a few.
    fn time_every_tick(&mut self) {}

    /// Step until done or until `ring` holds `chunk` records; true while the run goes on.
    fn run_chunk(&mut self, ring: &Ring, chunk: usize) -> bool {
        while ring.len() < chunk {
            if !self.tick(ring) {
                return false;
            }
        }
        true
    }
}

/// Simulated time on a thread of its own, as fast as the consumer allows: the run ticks
/// until the ring is nearly full, then waits for the drain (back-pressure, so that simulated
/// time never drops a record), while the caller records what it drains on another core.
pub fn spawn_simulated<S: Stepper + 'static>(
    mut run: S,
    ring: Arc<Ring>,
) -> Result<JoinHandle<Outcome>> {
    std::thread::Builder::new()
        .name("vivrig-sim".into())
        .spawn(move || {
            if run.enable().is_ok() {
                // a tick logs at most one record (log_period >= period): room for two is ample
                let room = ring.capacity() - 2;
                loop {
                    while ring.len() >= room {
                        std::thread::sleep(std::time::Duration::from_micros(100));
                    }
                    if !run.run_chunk(&ring, room) {
                        break;
                    }
                }
            }
            run.outcome(&ring)
        })
        .map_err(|e| Error::io("starting the simulation thread", e))
}

/// Wall-clock time: enable the run on its own thread (SCHED_FIFO and mlockall where
/// permitted) and tick it until it is over; every tick's compute time is measured.
pub fn spawn_realtime<S: Stepper + 'static>(
    mut run: S,
    ring: Arc<Ring>,
    priority: i32,
) -> Result<JoinHandle<(Outcome, RtGrant)>> {
    run.time_every_tick();
    std::thread::Builder::new()
        .name("vivrig-rt".into())
        .spawn(move || {
            let grant = request_realtime(priority);
            if run.enable().is_ok() {
                while run.tick(&ring) {}
            }
            (run.outcome(&ring), grant)
        })
        .map_err(|e| Error::io("starting the real-time thread", e))
}
