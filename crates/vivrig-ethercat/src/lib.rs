//! vivrig-ethercat: the EtherCAT MainDevice from vivrig's loop to a rig, on ethercrab. It
//! implements the core's `Hardware` interface and knows nothing of the emulator.
//!
//! - `master`: the MainDevice, a run's bus start-up, and the bus scan
//! - `emcy`: CoE emergency messages taken from the drive's mailbox while process data runs
//! - `factor`: the drive's scaling from its CiA 402 factor group, where the rig file states the
//!   lead
//! - `homing`: CiA 402 homing before a run, skipped where the drive is homed in this power cycle
//! - `mapping`: where the loop's objects sit in each SubDevice's process data, as it maps them
//! - `cyclic`: the run loop's hardware over the bus, with its exchange on a thread of its own
//! - `axis`: a drive stepped exchange by exchange before a run's bus thread takes it (homing,
//!   commissioning)
//! - `commission`: one drive brought up alone and moved out and back (`vivrig bus commission`)
//! - `rt`: real-time priority for the bus threads

mod axis;
pub mod commission;
pub mod cyclic;
pub mod emcy;
pub mod factor;
pub mod homing;
pub mod mapping;
pub mod master;
pub mod rt;

use vivrig_core::config::EthercatConfig;
use vivrig_core::hardware::Hardware;
use vivrig_core::runner::HardwareOpener;

/// Opens a rig's EtherCAT bus for the runner (`vivrig_core::runner::Runner::new`).
pub struct Ethercat;

impl HardwareOpener for Ethercat {
    fn ethercat(
        &self,
        cfg: &EthercatConfig,
        period: f64,
        priority: i32,
    ) -> vivrig_core::Result<Box<dyn Hardware + Send>> {
        Ok(Box::new(cyclic::EthercatBackend::new(
            cfg.clone(),
            period,
            priority,
        )))
    }
}
