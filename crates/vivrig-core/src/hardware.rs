//! The hardware boundary, in the manner of ros2_control's `hardware_component_interface`:
//! a lifecycle (configure, activate, deactivate), `read` and `write` that return errors as
//! values, and a typed fault with its code. A simulation adds what only a simulation has
//! (`advance`, `truth`) in a trait of its own, which real hardware never implements.
//!
//! The loop (`run`) is written against [`Backend`], which both kinds reach through a wrapper:
//! [`Real`] lets time pass by itself, [`Sim`] steps its plant once per period. A hardware
//! implementation must not allocate, lock or block in `read`/`write`; it reports a
//! monotonically increasing `seq` per fresh A/D sample so that the supervisor can detect stale
//! inputs.

use crate::channels::{Sensors, Truth};
use crate::error::Result;
pub use crate::error::{FaultKind, HardwareFault};
use crate::Axes;

/// A fieldbus's running counts, for the live view of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, schemars::JsonSchema)]
pub struct BusCounters {
    #[serde(rename = "bus_frames")]
    pub frames: u64,
    #[serde(rename = "bus_frames_lost")]
    pub lost: u64,
    #[serde(rename = "bus_wkc_errors")]
    pub wkc_errors: u64,
    /// CoE emergency messages (EMCY) from the SubDevices, and the last one's error code with
    /// its CiA 301/402 meaning.
    #[serde(rename = "bus_emergencies")]
    pub emergencies: u64,
    #[serde(rename = "bus_last_emergency", serialize_with = "code_and_meaning")]
    #[schemars(with = "Option<String>")]
    pub last_emergency: Option<u16>,
}

fn code_and_meaning<S: serde::Serializer>(code: &Option<u16>, s: S) -> Result<S::Ok, S::Error> {
    match code {
        Some(c) => s.serialize_str(&format!(
            "{c:#06x} ({})",
            crate::cia402::error_code_meaning(*c)
        )),
        None => s.serialize_none(),
    }
}

/// Real hardware, or anything that stands where it stands.
pub trait Hardware {
    /// Bring the hardware up for a run (a bus to OP, its PDOs mapped); nothing moves yet. An
    /// error names what did not match.
    fn configure(&mut self) -> Result<()> {
        Ok(())
    }
    /// Arm the drive (a CiA 402 drive: through to "operation enabled"), before the first
    /// tick. An error names what refused, and the run ends faulted without moving.
    fn activate(&mut self) -> Result<()> {
        Ok(())
    }
    /// Sample every input for the tick starting now into `s`. A fault of the hardware comes
    /// back as the error, with `s` holding what could still be read.
    fn read(&mut self, s: &mut Sensors) -> Result<(), HardwareFault>;
    /// Hand each axis's velocity command [m/s] to the drive.
    fn write(&mut self, v_cmd: &Axes) -> Result<(), HardwareFault>;
    /// The supervisor e-stopped: stop the drive by its own quick stop (CiA 402), not by the
    /// loop's command alone. Called once, from the loop.
    fn quick_stop(&mut self) {}
    /// Disarm the drive once the run has stopped.
    fn deactivate(&mut self) {}
    /// What the hardware measured of itself (a bus: frames, working-counter errors, round
    /// trips), for the run's outcome; read once the run is over.
    fn report(&self) -> Option<serde_json::Value> {
        None
    }
    /// The bus's counters as they stand, read from the loop every few hundred ticks for the
    /// live view: atomics only, no lock, no allocation.
    fn live_counters(&self) -> Option<BusCounters> {
        None
    }
}

/// What only a simulation has: a plant it steps, and the truth behind its sensors.
pub trait Simulated: Hardware {
    /// Let one control period pass with the carriage at `carriage_speed` [m/s].
    fn advance(&mut self, carriage_speed: f64);
    /// The true state and fluid forces.
    fn truth(&self) -> Truth;
}

impl<H: Hardware + ?Sized> Hardware for Box<H> {
    fn configure(&mut self) -> Result<()> {
        (**self).configure()
    }
    fn activate(&mut self) -> Result<()> {
        (**self).activate()
    }
    fn read(&mut self, s: &mut Sensors) -> Result<(), HardwareFault> {
        (**self).read(s)
    }
    fn write(&mut self, v_cmd: &Axes) -> Result<(), HardwareFault> {
        (**self).write(v_cmd)
    }
    fn quick_stop(&mut self) {
        (**self).quick_stop()
    }
    fn deactivate(&mut self) {
        (**self).deactivate()
    }
    fn report(&self) -> Option<serde_json::Value> {
        (**self).report()
    }
    fn live_counters(&self) -> Option<BusCounters> {
        (**self).live_counters()
    }
}

/// What the loop drives: the hardware, and how a period passes on it.
pub trait Backend {
    type Hw: Hardware;
    fn hw(&mut self) -> &mut Self::Hw;
    fn hw_ref(&self) -> &Self::Hw;
    /// Let one control period pass: a simulation steps its plant, hardware does nothing.
    fn pass(&mut self, carriage_speed: f64);
    /// The truth behind the sensors, where there is one.
    fn truth(&self) -> Option<Truth>;
}

/// Real hardware in the loop: time passes by itself, and there is no truth to log.
pub struct Real<H: Hardware>(pub H);

/// A simulation in the loop: the loop lets each period pass by stepping it.
pub struct Sim<S: Simulated>(pub S);

impl<H: Hardware> Backend for Real<H> {
    type Hw = H;
    #[inline]
    fn hw(&mut self) -> &mut H {
        &mut self.0
    }
    fn hw_ref(&self) -> &H {
        &self.0
    }
    #[inline]
    fn pass(&mut self, _carriage_speed: f64) {}
    #[inline]
    fn truth(&self) -> Option<Truth> {
        None
    }
}

impl<S: Simulated> Backend for Sim<S> {
    type Hw = S;
    #[inline]
    fn hw(&mut self) -> &mut S {
        &mut self.0
    }
    fn hw_ref(&self) -> &S {
        &self.0
    }
    #[inline]
    fn pass(&mut self, carriage_speed: f64) {
        self.0.advance(carriage_speed)
    }
    #[inline]
    fn truth(&self) -> Option<Truth> {
        Some(self.0.truth())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fault_reads_with_its_code_and_meaning() {
        let f = HardwareFault::with_code(FaultKind::Drive, 0x2310);
        assert_eq!(
            f.to_string(),
            "drive fault 0x2310 (over-current) (CiA 402 statusword bit 3)"
        );
        assert_eq!(
            HardwareFault::new(FaultKind::LostLink).to_string(),
            "lost link: no EtherCAT frame came back"
        );
        let al = HardwareFault::with_code(FaultKind::LeftOp, 0x001B);
        assert!(al.to_string().contains("watchdog"), "{al}");
    }
}
