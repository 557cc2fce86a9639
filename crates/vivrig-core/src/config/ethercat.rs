//! A rig on EtherCAT as the rig file's `[backend]` describes it (Python checks it and hands it
//! over in SI units): which SubDevices to expect where, the scaling of their process data, the
//! drive's own limits and the bus's tolerances. The MainDevice (`vivrig-ethercat`) and the
//! emulator (`vivrig-emulator`) both read it from here.

use serde::Deserialize;

use crate::channels::SensorChannel;

/// A SubDevice the rig file expects at a position on the bus.
#[derive(Clone, Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Expected {
    pub position: usize,
    pub vendor: u32,
    pub product: u32,
    /// Written in PRE-OP, in order, after the mapping, and each read back.
    #[serde(default)]
    pub startup: Vec<StartupSdo>,
}

/// The CoE data types a start-up SDO may have.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum SdoType {
    U8,
    I8,
    U16,
    I16,
    U32,
    I32,
}

impl SdoType {
    /// Whether `value` is within the type's range (a value outside is refused, never wrapped).
    pub fn fits(self, value: i64) -> bool {
        use SdoType::*;
        let (lo, hi): (i64, i64) = match self {
            U8 => (0, u8::MAX.into()),
            I8 => (i8::MIN.into(), i8::MAX.into()),
            U16 => (0, u16::MAX.into()),
            I16 => (i16::MIN.into(), i16::MAX.into()),
            U32 => (0, u32::MAX.into()),
            I32 => (i32::MIN.into(), i32::MAX.into()),
        };
        (lo..=hi).contains(&value)
    }
}

/// One object the rig file has written at start-up, as every commercial MainDevice allows
/// (a drive's current limit, a filter, a terminal's filter setting).
#[derive(Clone, Copy, Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StartupSdo {
    pub index: u16,
    pub sub: u8,
    #[serde(rename = "type")]
    pub data_type: SdoType,
    pub value: i64,
}

/// The drive's homing before a run (CiA 402 homing mode 6), where the rig file asks for one.
#[derive(Clone, Copy, Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Homing {
    /// The homing method (0x6098): 35 or 37 take the current position as the home.
    pub method: i8,
    /// What the position reads at the home (0x607C, the home offset) [m].
    pub position: f64,
}

/// The drive's mode of operation for a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum DriveMode {
    /// Cyclic synchronous velocity (mode 9): the loop's velocity command is the target.
    #[default]
    Csv,
    /// Cyclic synchronous position (mode 8): the loop integrates its velocity command into
    /// the target position.
    Csp,
}

/// The rig's scaling: the drive's position units per metre and its velocity units per m/s
/// (drives scale the two apart; its acceleration units are velocity units per second), and
/// for each analog input (in order, 1 to 4) the sensor channel it carries and its sensitivity
/// in volts per SI unit (V/N for forces, V/(m/s) for the carriage speed).
#[derive(Clone, Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Scaling {
    pub counts_per_metre: f64,
    pub velocity_counts_per_metre_per_second: f64,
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
    /// The drive's mode of operation.
    #[serde(default)]
    pub mode: DriveMode,
    /// Homed at start-up, unless the drive shows it homed in this power cycle already.
    #[serde(default)]
    pub homing: Option<Homing>,
    /// The slide's travel per revolution of the drive's output shaft [m], where the rig file
    /// states it: the scaling is then read from the drive's factor group at start-up, and
    /// `scaling`'s counts are 0 until then (a velocity scale above 0 is the rig file's own).
    #[serde(default)]
    pub lead: Option<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_start_up_value_outside_its_types_range_is_refused_not_wrapped() {
        assert!(SdoType::I8.fits(-128) && !SdoType::I8.fits(128));
        assert!(SdoType::U8.fits(255) && !SdoType::U8.fits(256));
        assert!(SdoType::U16.fits(0) && !SdoType::U16.fits(-1));
        assert!(SdoType::U32.fits(u32::MAX.into()) && !SdoType::I32.fits(1 << 31));
    }
}
