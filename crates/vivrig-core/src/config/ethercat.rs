//! A rig on EtherCAT as the rig file's `[backend]` describes it (Python checks it and hands it
//! over in SI units): which SubDevices to expect where, the scaling of their process data, the
//! drive's own limits and the bus's tolerances. The MainDevice (`vivrig-ethercat`) and the
//! emulator (`vivrig-emulator`) both read it from here.

use serde::Deserialize;

use crate::channels::SensorChannel;

/// A SubDevice the rig file expects at a position on the bus.
#[derive(Clone, Copy, Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Expected {
    pub position: usize,
    pub vendor: u32,
    pub product: u32,
}

/// The rig's scaling: counts per metre of the drive's position, and for each analog input (in
/// order, 1 to 4) the sensor channel it carries and its sensitivity in volts per SI unit (V/N
/// for forces, V/(m/s) for the carriage speed).
#[derive(Clone, Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Scaling {
    pub counts_per_metre: f64,
    pub channels: [SensorChannel; 4],
    pub volts_per_unit: [f64; 4],
}

#[derive(Clone, Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EthercatConfig {
    /// The network interface the bus is cabled to.
    pub interface: String,
    pub drive: Expected,
    pub analog: Expected,
    pub scaling: Scaling,
    /// Written to the drive: its velocity limit [m/s] and quick-stop deceleration [m/s²].
    pub max_velocity: f64,
    pub quick_stop_decel: f64,
    /// The drive's sync-manager watchdog [s]: with no process data for this long it stops.
    pub watchdog: f64,
    /// Trip after this many consecutive cycles with a wrong working counter or no frame back.
    pub wkc_limit: u32,
    /// How long one exchange waits for its frame [s].
    pub frame_timeout: f64,
    /// Largest |integrated command, `delay` ago − measured position| [m].
    pub following_window: f64,
    /// The loop's delay from command to measured motion as the rig file states it
    /// (`loop.delay_s`) [s]: the following error is judged against the command that old, so a
    /// fast motion's lag is not an error.
    pub delay: f64,
    /// Each tick waits for its frame, for an emulated drive cycling on frames.
    pub lockstep: bool,
    /// Run SYNC0 at the control period on every SubDevice that offers distributed clocks.
    pub distributed_clocks: bool,
}
