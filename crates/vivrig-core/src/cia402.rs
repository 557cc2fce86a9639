//! The drive-profile vocabulary the MainDevice and the emulator share: the CiA 402 objects a
//! run reads and writes, the statusword's bits, the modes of operation, what the common error
//! codes (0x603F, EMCY) and the EtherCAT AL status codes mean. Facts of the standards
//! (CiA 301, CiA 402 / IEC 61800-7-201, ETG.1000.6), written down once.

pub const DEVICE_TYPE: u16 = 0x1000;
pub const ERROR_REGISTER: u16 = 0x1001;
pub const SM_OUTPUT_PARAMETER: u16 = 0x1C32;
pub const SM_INPUT_PARAMETER: u16 = 0x1C33;
pub const RXPDO_ASSIGN: u16 = 0x1C12;
pub const TXPDO_ASSIGN: u16 = 0x1C13;

pub const ERROR_CODE: u16 = 0x603F;
pub const CONTROLWORD: u16 = 0x6040;
pub const STATUSWORD: u16 = 0x6041;
pub const QUICK_STOP_OPTION: u16 = 0x605A;
pub const MODES: u16 = 0x6060;
pub const MODES_DISPLAY: u16 = 0x6061;
pub const POSITION_ACTUAL: u16 = 0x6064;
pub const VELOCITY_ACTUAL: u16 = 0x606C;
pub const TARGET_POSITION: u16 = 0x607A;
pub const HOME_OFFSET: u16 = 0x607C;
pub const MAX_PROFILE_VELOCITY: u16 = 0x607F;
pub const QUICK_STOP_DECEL: u16 = 0x6085;
/// The factor group: encoder increments per motor revolutions, motor per output-shaft
/// revolutions, position units per output-shaft revolutions, and the velocity factor.
pub const ENCODER_RESOLUTION: u16 = 0x608F;
pub const GEAR_RATIO: u16 = 0x6091;
pub const FEED_CONSTANT: u16 = 0x6092;
pub const VELOCITY_FACTOR: u16 = 0x6096;
pub const HOMING_METHOD: u16 = 0x6098;
pub const HOMING_SPEEDS: u16 = 0x6099;
pub const TARGET_VELOCITY: u16 = 0x60FF;
pub const SUPPORTED_MODES: u16 = 0x6502;

/// Modes of operation (0x6060).
pub const HOMING: i8 = 6;
pub const CSP: i8 = 8;
pub const CSV: i8 = 9;

/// Statusword bits (CiA 402, Table 30).
pub const SW_FAULT: u16 = 0x0008;
pub const SW_TARGET_REACHED: u16 = 0x0400;
/// Homing mode: bit 12 homing attained, bit 13 homing error.
pub const SW_HOMING_ATTAINED: u16 = 0x1000;
pub const SW_HOMING_ERROR: u16 = 0x2000;

/// An analog input's status word (ETG.5001 analog input profile): under- and over-range,
/// error, and the toggle bit a fresh conversion flips.
pub const AI_UNDERRANGE: u16 = 0x0001;
pub const AI_OVERRANGE: u16 = 0x0002;
pub const AI_ERROR: u16 = 0x0040;
pub const AI_TOGGLE: u16 = 0x8000;

/// What a CiA 301/402 error code (0x603F, an EMCY message's first word) means: the exact
/// code where it is a common one, else its class from the high byte.
pub fn error_code_meaning(code: u16) -> &'static str {
    match code {
        0x0000 => "no error",
        0x1000 => "generic error",
        0x2310 => "over-current",
        0x2320 => "short circuit or earth leakage",
        0x2330 => "earth leakage",
        0x3210 => "DC-link over-voltage",
        0x3220 => "DC-link under-voltage",
        0x4210 => "excess temperature of the device",
        0x4310 => "excess temperature of the drive",
        0x5530 => "data storage (non-volatile memory) error",
        0x6320 => "parameter error",
        0x7121 => "motor blocked",
        0x7303 => "resolver 1 fault",
        0x7305 => "incremental sensor 1 fault",
        0x7500 => "communication error",
        0x8130 => "life guard or heartbeat error",
        0x8400 => "velocity control error",
        0x8611 => "following error",
        0x8612 => "reference limit",
        0xFF00..=0xFFFF => "device-specific error",
        _ => match code >> 8 {
            0x21 => "current on the device's input side",
            0x22 => "current inside the device",
            0x23 => "current on the device's output side",
            0x31 => "mains voltage",
            0x32 => "voltage inside the device",
            0x33 => "output voltage",
            0x41..=0x43 => "temperature",
            0x50..=0x5F => "device hardware",
            0x60..=0x63 => "device software",
            0x70..=0x7F => "additional modules (motor, sensor)",
            0x80..=0x8F => "monitoring",
            0x90..=0x9F => "external error",
            _ => "unlisted error code",
        },
    }
}

/// What an EtherCAT AL status code (register 0x0134, ETG.1000.6 Table 11) means.
pub fn al_status_meaning(code: u16) -> &'static str {
    match code {
        0x0000 => "no error",
        0x0001 => "unspecified error",
        0x0002 => "no memory",
        0x0011 => "invalid requested state change",
        0x0012 => "unknown requested state",
        0x0013 => "bootstrap not supported",
        0x0014 => "no valid firmware",
        0x0015 => "invalid mailbox configuration (bootstrap)",
        0x0016 => "invalid mailbox configuration",
        0x0017 => "invalid sync manager configuration",
        0x0018 => "no valid inputs available",
        0x0019 => "no valid outputs",
        0x001A => "synchronization error",
        0x001B => "sync manager watchdog",
        0x001C => "invalid sync manager types",
        0x001D => "invalid output configuration",
        0x001E => "invalid input configuration",
        0x001F => "invalid watchdog configuration",
        0x0020 => "needs cold start",
        0x0021 => "needs INIT",
        0x0022 => "needs PREOP",
        0x0023 => "needs SAFEOP",
        0x0024 => "invalid input mapping",
        0x0025 => "invalid output mapping",
        0x0026 => "inconsistent settings",
        0x0027 => "free run not supported",
        0x0028 => "synchronization mode not supported",
        0x0029 => "free run needs 3-buffer mode",
        0x002A => "background watchdog",
        0x002B => "no valid inputs and outputs",
        0x002C => "fatal sync error",
        0x002D => "no sync error",
        0x0030 => "invalid DC SYNC configuration",
        0x0031 => "invalid DC latch configuration",
        0x0032 => "PLL error",
        0x0033 => "DC sync IO error",
        0x0034 => "DC sync timeout",
        0x0035 => "DC invalid sync cycle time",
        0x0036 => "DC SYNC0 cycle time",
        0x0037 => "DC SYNC1 cycle time",
        0x0041..=0x004F => "mailbox protocol error",
        0x0050 => "EEPROM: no access",
        0x0051 => "EEPROM error",
        0x0060 => "restarted locally",
        0x0061 => "device identification value updated",
        0x8000..=0xFFFF => "vendor-specific",
        _ => "unlisted AL status code",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn common_codes_are_named_and_others_fall_to_their_class() {
        assert_eq!(error_code_meaning(0x2310), "over-current");
        assert_eq!(error_code_meaning(0x8611), "following error");
        assert_eq!(
            error_code_meaning(0x2350),
            "current on the device's output side"
        );
        assert_eq!(error_code_meaning(0xFF42), "device-specific error");
        assert_eq!(al_status_meaning(0x001B), "sync manager watchdog");
        assert_eq!(al_status_meaning(0x0024), "invalid input mapping");
    }
}
