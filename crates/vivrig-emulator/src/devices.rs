//! The two emulated SubDevices of a rig's bus and what they present: a CiA 402 servo drive
//! in cyclic synchronous velocity mode (mode 9) and a four-channel ±10 V analog input
//! terminal: their identities, PDO layouts and object dictionaries, as the emulator serves them.

use crate::coe::{Access, Dictionary};
use crate::sii::{self, Identity, Pdo, PdoEntry, SmSpec};

pub const VENDOR: u32 = 0x0000_0F1D; // vivrig's emulated devices (no ETG-registered vendor)
pub const DRIVE_PRODUCT: u32 = 0x0402_0009;
/// The second drive profile: fixed PDOs in another order and size (`DriveProfile::FixedPdo`).
pub const FIXED_DRIVE_PRODUCT: u32 = 0x0402_0109;
pub const ANALOG_PRODUCT: u32 = 0x0031_0004;
pub const REVISION: u32 = 0x0001_0000;

/// The objects and bits of the drive profile (CiA 402) and of the analog input profile,
/// stated once in `vivrig_core::cia402` for the MainDevice and this emulator alike.
pub use vivrig_core::cia402::{
    AI_ERROR, AI_OVERRANGE, AI_TOGGLE, AI_UNDERRANGE, CONTROLWORD, CSV, ERROR_CODE,
    MAX_PROFILE_VELOCITY, MODES, MODES_DISPLAY, POSITION_ACTUAL, QUICK_STOP_DECEL,
    QUICK_STOP_OPTION, STATUSWORD, SUPPORTED_MODES, TARGET_POSITION, TARGET_VELOCITY,
    VELOCITY_ACTUAL,
};
pub use vivrig_core::cia402::{
    CSP, ENCODER_RESOLUTION, ERROR_REGISTER, FEED_CONSTANT, GEAR_RATIO, HOME_OFFSET, HOMING,
    HOMING_METHOD, SM_INPUT_PARAMETER, SM_OUTPUT_PARAMETER,
};
/// Bytes of the analog terminal's inputs per channel: status word, then the value.
pub const ANALOG_CHANNELS: usize = 4;

fn entry(index: u16, sub: u8, bits: u8, data_type: u8, name: &'static str) -> PdoEntry {
    PdoEntry {
        index,
        sub,
        bits,
        data_type,
        name,
    }
}

fn mapping(e: &PdoEntry) -> u32 {
    (u32::from(e.index) << 16) | (u32::from(e.sub) << 8) | u32::from(e.bits)
}

pub struct DeviceImage {
    pub identity: Identity,
    pub sms: Vec<SmSpec>,
    pub rx: Vec<Pdo>,
    pub tx: Vec<Pdo>,
    pub dict: Dictionary,
}

impl DeviceImage {
    pub fn sii(&self) -> Vec<u8> {
        sii::image(&self.identity, &self.sms, &self.rx, &self.tx)
    }
}

fn sync_managers(out_len: u16, in_len: u16) -> Vec<SmSpec> {
    vec![
        SmSpec {
            start: sii::MBX_OUT,
            len: sii::MBX_LEN,
            control: 0x26,
            kind: 1,
        },
        SmSpec {
            start: sii::MBX_IN,
            len: sii::MBX_LEN,
            control: 0x22,
            kind: 2,
        },
        // outputs: buffered, written by the MainDevice, watchdog-triggering
        SmSpec {
            start: sii::PD_OUT,
            len: out_len,
            control: 0x64,
            kind: 3,
        },
        SmSpec {
            start: sii::PD_IN,
            len: in_len,
            control: 0x20,
            kind: 4,
        },
    ]
}

/// Which drive the emulator presents.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum DriveProfile {
    /// vivrig's own: RxPDO 0x1600 (controlword, target velocity) and TxPDO 0x1A00
    /// (statusword, position, velocity, error code), remappable in PRE-OP; the mode it is
    /// asked for is in force at once.
    #[default]
    Remappable,
    /// A drive with fixed PDOs, as many compact drives have: RxPDO 0x1601 (controlword, modes
    /// of operation, target velocity: 7 bytes) and TxPDOs 0x1A01 (statusword, error code,
    /// mode display) and 0x1A02 (position, velocity), 13 bytes in all; its assignment and
    /// mappings are read-only, and it takes `MODE_SWITCH_FRAMES` frames to change modes.
    FixedPdo,
}

impl DriveProfile {
    /// 0x6502: bit m − 1 for each mode m the drive has. The remappable drive has homing (6),
    /// CSP (8) and CSV (9); the fixed-PDO drive CSV alone.
    pub fn supported_modes(self) -> u32 {
        match self {
            DriveProfile::Remappable => (1 << (CSV - 1)) | (1 << (CSP - 1)) | (1 << (HOMING - 1)),
            DriveProfile::FixedPdo => 1 << (CSV - 1),
        }
    }

    pub fn has_mode(self, mode: i8) -> bool {
        (1..=32).contains(&mode) && self.supported_modes() & (1 << (mode - 1)) != 0
    }
}

/// The sync-manager parameter objects (ETG.1020): subindex 1 the synchronisation type (0 free
/// run, 1 SM event, 2 DC SYNC0; writable in PRE-OP), 2 the cycle time [ns], 3 the shift
/// time, 4 the types supported (bit 0 free run, bit 1 SM event, bits 2–3 = 01 SYNC0), 5 the
/// shortest cycle time [ns].
fn sync_manager_parameters(d: &mut Dictionary, objects: &[u16], supported: u16) {
    for &index in objects {
        d.insert(index, 0, &[5], Access::ReadOnly, false);
        d.insert(index, 1, &1u16.to_le_bytes(), Access::PreOp, false);
        d.insert(index, 2, &0u32.to_le_bytes(), Access::PreOp, false);
        d.insert(index, 3, &0u32.to_le_bytes(), Access::ReadOnly, false);
        d.insert(index, 4, &supported.to_le_bytes(), Access::ReadOnly, false);
        d.insert(index, 5, &125_000u32.to_le_bytes(), Access::ReadOnly, false);
    }
}

/// The emulated encoder's increments per motor revolution (0x608F:1).
const ENCODER_INCREMENTS: u32 = 1 << 17;

/// Frames the fixed-PDO drive takes to show a new mode in 0x6061 (a real drive takes a few
/// of its cycles; counted in frames, so the same on any machine).
pub const MODE_SWITCH_FRAMES: u32 = 40;

/// A PDO a device has: who may change its mapping, and whether it is assigned at power-on.
struct Offered {
    pdo: Pdo,
    assigned: bool,
    mapping_access: Access,
}

fn offered(pdos: Vec<Pdo>, mapping_access: Access) -> Vec<Offered> {
    pdos.into_iter()
        .map(|pdo| Offered {
            pdo,
            assigned: true,
            mapping_access,
        })
        .collect()
}

fn common(
    d: &mut Dictionary,
    id: &Identity,
    device_type: u32,
    (rx, tx): (&[Offered], &[Offered]),
    assign_access: Access,
) {
    d.insert(
        0x1000,
        0,
        &device_type.to_le_bytes(),
        Access::ReadOnly,
        false,
    );
    d.insert(0x1008, 0, id.name.as_bytes(), Access::ReadOnly, false);
    d.insert(0x1018, 0, &[4], Access::ReadOnly, false);
    for (sub, v) in [
        (1, id.vendor),
        (2, id.product),
        (3, id.revision),
        (4, id.serial),
    ] {
        d.insert(0x1018, sub, &v.to_le_bytes(), Access::ReadOnly, false);
    }
    d.insert(0x1C00, 0, &[4], Access::ReadOnly, false);
    for sub in 1..=4u8 {
        d.insert(0x1C00, sub, &[sub], Access::ReadOnly, false);
    }
    for (assign, pdos) in [(0x1C12u16, rx), (0x1C13u16, tx)] {
        let on: Vec<u16> = pdos
            .iter()
            .filter(|o| o.assigned)
            .map(|o| o.pdo.index)
            .collect();
        d.insert(assign, 0, &[on.len() as u8], assign_access, false);
        // room for every PDO the device has, the ones assigned first
        for sub in 1..=pdos.len() as u8 {
            let v = on.get(usize::from(sub) - 1).copied().unwrap_or(0);
            d.insert(assign, sub, &v.to_le_bytes(), assign_access, false);
        }
        for o in pdos {
            let (p, access) = (&o.pdo, o.mapping_access);
            d.insert(p.index, 0, &[p.entries.len() as u8], access, false);
            for sub in 1..=8u8 {
                let v = p.entries.get(usize::from(sub) - 1).map_or(0, mapping);
                d.insert(p.index, sub, &v.to_le_bytes(), access, false);
            }
        }
    }
}

/// The process image's length [bytes] of the PDOs assigned at power-on.
fn assigned_bytes(pdos: &[Offered]) -> u16 {
    pdos.iter()
        .filter(|o| o.assigned)
        .flat_map(|o| &o.pdo.entries)
        .map(|e| u16::from(e.bits) / 8)
        .sum()
}

/// A device as its ESI file describes it (`vivrig bus emulate --drive-esi`): its identity and
/// the PDOs it has, which of them are assigned at power-on and which are fixed. Its objects
/// are the emulated drive's own, so each entry must name one of them at its size.
#[derive(Clone, Debug, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DeviceDescription {
    pub vendor: u32,
    pub product: u32,
    pub revision: u32,
    pub name: String,
    pub order: String,
    pub rx: Vec<PdoDescription>,
    pub tx: Vec<PdoDescription>,
}

/// A PDO an ESI file describes, as the emulator serves it: its index, name, whether it is
/// assigned at power-on, whether its mapping is fixed, and its entries as mapping values.
#[derive(Clone, Debug, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PdoDescription {
    pub index: u16,
    pub name: String,
    pub assigned: bool,
    pub fixed: bool,
    /// Each as a mapping object holds it: index << 16 | subindex << 8 | bits.
    pub entries: Vec<u32>,
}

/// A text the emulated device keeps for the life of the process (the SII's strings are
/// `'static`): leaked once, when the emulator is set up.
fn kept(s: &str) -> &'static str {
    Box::leak(s.to_string().into_boxed_str())
}

/// The servo drive: CiA 402 (device type 0x00020192: servo drive, profile 402), in the
/// profile asked for, or as an ESI describes it. An error names an ESI entry the drive has
/// no object for. The remappable drive has a factor group whose feed constant is
/// `feed_constant` position units per output-shaft revolution; the fixed-PDO drive has none.
pub fn drive(
    profile: DriveProfile,
    described: Option<&DeviceDescription>,
    serial: u32,
    max_velocity: u32,
    quick_stop_decel: u32,
    feed_constant: u32,
) -> Result<DeviceImage, String> {
    let controlword = entry(CONTROLWORD, 0, 16, 0x06, "Controlword");
    let target = entry(TARGET_VELOCITY, 0, 32, 0x04, "Target velocity");
    let statusword = entry(STATUSWORD, 0, 16, 0x06, "Statusword");
    let position = entry(POSITION_ACTUAL, 0, 32, 0x04, "Position actual value");
    let velocity = entry(VELOCITY_ACTUAL, 0, 32, 0x04, "Velocity actual value");
    let error = entry(ERROR_CODE, 0, 16, 0x06, "Error code");
    let (identity, rx, tx, access) = match profile {
        DriveProfile::Remappable => (
            Identity {
                vendor: VENDOR,
                product: DRIVE_PRODUCT,
                revision: REVISION,
                serial,
                name: "vivrig CSV servo drive (emulated)",
                order: "VR-402-CSV",
                group: "Drives",
            },
            vec![Pdo {
                index: 0x1600,
                sm: 2,
                name: "RxPDO 1",
                entries: vec![controlword, target],
            }],
            vec![Pdo {
                index: 0x1A00,
                sm: 3,
                name: "TxPDO 1",
                entries: vec![statusword, position, velocity, error],
            }],
            Access::PreOp,
        ),
        DriveProfile::FixedPdo => (
            Identity {
                vendor: VENDOR,
                product: FIXED_DRIVE_PRODUCT,
                revision: REVISION,
                serial,
                name: "vivrig fixed-PDO servo drive (emulated)",
                order: "VR-402-FIX",
                group: "Drives",
            },
            vec![Pdo {
                index: 0x1601,
                sm: 2,
                name: "RxPDO CSV",
                entries: vec![
                    controlword,
                    entry(MODES, 0, 8, 0x02, "Modes of operation"),
                    target,
                ],
            }],
            vec![
                Pdo {
                    index: 0x1A01,
                    sm: 3,
                    name: "TxPDO status",
                    entries: vec![
                        statusword,
                        error,
                        entry(MODES_DISPLAY, 0, 8, 0x02, "Modes of operation display"),
                    ],
                },
                Pdo {
                    index: 0x1A02,
                    sm: 3,
                    name: "TxPDO motion",
                    entries: vec![position, velocity],
                },
            ],
            Access::ReadOnly,
        ),
    };
    let (identity, rx, tx, assign_access) = match described {
        None => (identity, offered(rx, access), offered(tx, access), access),
        Some(desc) => {
            let as_pdo = |p: &PdoDescription, sm: u8| Offered {
                pdo: Pdo {
                    index: p.index,
                    sm,
                    name: kept(&p.name),
                    entries: p
                        .entries
                        .iter()
                        .map(|&m| {
                            let bits = (m & 0xFF) as u8;
                            let data_type = match bits {
                                8 => 0x05,
                                16 => 0x06,
                                _ => 0x07,
                            };
                            entry((m >> 16) as u16, (m >> 8) as u8, bits, data_type, "")
                        })
                        .collect(),
                },
                assigned: p.assigned,
                mapping_access: if p.fixed {
                    Access::ReadOnly
                } else {
                    Access::PreOp
                },
            };
            let identity = Identity {
                vendor: desc.vendor,
                product: desc.product,
                revision: desc.revision,
                serial,
                name: kept(&desc.name),
                order: kept(&desc.order),
                group: "Drives",
            };
            let rx = desc.rx.iter().map(|p| as_pdo(p, 2)).collect();
            let tx = desc.tx.iter().map(|p| as_pdo(p, 3)).collect();
            (identity, rx, tx, Access::PreOp)
        }
    };
    let mut d = Dictionary::default();
    common(&mut d, &identity, 0x0002_0192, (&rx, &tx), assign_access);
    d.insert(ERROR_CODE, 0, &0u16.to_le_bytes(), Access::ReadOnly, true);
    d.insert(CONTROLWORD, 0, &0u16.to_le_bytes(), Access::ReadWrite, true);
    d.insert(STATUSWORD, 0, &0u16.to_le_bytes(), Access::ReadOnly, true);
    d.insert(
        QUICK_STOP_OPTION,
        0,
        &2i16.to_le_bytes(),
        Access::ReadWrite,
        false,
    );
    d.insert(MODES, 0, &[0], Access::ReadWrite, true);
    d.insert(MODES_DISPLAY, 0, &[0], Access::ReadOnly, true);
    d.insert(
        POSITION_ACTUAL,
        0,
        &0i32.to_le_bytes(),
        Access::ReadOnly,
        true,
    );
    d.insert(
        VELOCITY_ACTUAL,
        0,
        &0i32.to_le_bytes(),
        Access::ReadOnly,
        true,
    );
    d.insert(
        MAX_PROFILE_VELOCITY,
        0,
        &max_velocity.to_le_bytes(),
        Access::ReadWrite,
        false,
    );
    d.insert(
        QUICK_STOP_DECEL,
        0,
        &quick_stop_decel.to_le_bytes(),
        Access::ReadWrite,
        false,
    );
    d.insert(
        TARGET_VELOCITY,
        0,
        &0i32.to_le_bytes(),
        Access::ReadWrite,
        true,
    );
    d.insert(
        TARGET_POSITION,
        0,
        &0i32.to_le_bytes(),
        Access::ReadWrite,
        true,
    );
    d.insert(HOMING_METHOD, 0, &[0], Access::ReadWrite, false);
    d.insert(
        HOME_OFFSET,
        0,
        &0i32.to_le_bytes(),
        Access::ReadWrite,
        false,
    );
    d.insert(
        SUPPORTED_MODES,
        0,
        &profile.supported_modes().to_le_bytes(),
        Access::ReadOnly,
        false,
    );
    d.insert(ERROR_REGISTER, 0, &[0], Access::ReadOnly, true);
    if profile == DriveProfile::Remappable {
        // a 17-bit encoder on the motor, direct drive to the output shaft
        for (index, ratio) in [
            (ENCODER_RESOLUTION, [ENCODER_INCREMENTS, 1]),
            (GEAR_RATIO, [1, 1]),
            (FEED_CONSTANT, [feed_constant, 1]),
        ] {
            d.insert(index, 0, &[2], Access::ReadOnly, false);
            for (sub, v) in (1u8..).zip(ratio) {
                d.insert(index, sub, &v.to_le_bytes(), Access::PreOp, false);
            }
        }
    }
    // the fixed-PDO drive has no DC synchronisation of its own application: it says so
    let sync_types = match profile {
        DriveProfile::Remappable => 0x0007,
        DriveProfile::FixedPdo => 0x0003,
    };
    sync_manager_parameters(
        &mut d,
        &[SM_OUTPUT_PARAMETER, SM_INPUT_PARAMETER],
        sync_types,
    );
    // every ESI entry must be one of the drive's objects, mappable, at its size
    for o in rx.iter().chain(&tx) {
        for e in &o.pdo.entries {
            let fits = d.slot(e.index, e.sub).is_some_and(|s| {
                d.entry(s).mappable && d.value(s).len() * 8 == usize::from(e.bits)
            });
            if !fits {
                return Err(format!(
                    "PDO {:#06x} maps {:#06x}:{} with {} bits: the emulated drive has no such \
                     mappable object at that size",
                    o.pdo.index, e.index, e.sub, e.bits
                ));
            }
        }
    }
    let (o, i) = (assigned_bytes(&rx), assigned_bytes(&tx));
    Ok(DeviceImage {
        identity,
        sms: sync_managers(o, i),
        rx: rx.into_iter().map(|o| o.pdo).collect(),
        tx: tx.into_iter().map(|o| o.pdo).collect(),
        dict: d,
    })
}

/// The analog terminal: four ±10 V inputs at 16 bits, each with a status word.
pub fn analog(serial: u32) -> DeviceImage {
    let identity = Identity {
        vendor: VENDOR,
        product: ANALOG_PRODUCT,
        revision: REVISION,
        serial,
        name: "vivrig 4-ch ±10 V input (emulated)",
        order: "VR-AI4-10V",
        group: "Analog inputs",
    };
    let tx: Vec<Pdo> = (0..ANALOG_CHANNELS as u16)
        .map(|n| Pdo {
            index: 0x1A00 + n,
            sm: 3,
            name: "AI TxPDO",
            entries: vec![
                entry(0x6000 + 0x10 * n, 1, 16, 0x06, "Status"),
                entry(0x6000 + 0x10 * n, 0x11, 16, 0x03, "Value"),
            ],
        })
        .collect();
    let mut d = Dictionary::default();
    let tx = offered(tx, Access::PreOp);
    common(&mut d, &identity, 0x0000_0000, (&[], &tx), Access::PreOp);
    let tx: Vec<Pdo> = tx.into_iter().map(|o| o.pdo).collect();
    sync_manager_parameters(&mut d, &[SM_INPUT_PARAMETER], 0x0007);
    for n in 0..ANALOG_CHANNELS as u16 {
        d.insert(0x6000 + 0x10 * n, 0, &[0x11], Access::ReadOnly, false);
        d.insert(
            0x6000 + 0x10 * n,
            1,
            &0u16.to_le_bytes(),
            Access::ReadOnly,
            true,
        );
        d.insert(
            0x6000 + 0x10 * n,
            0x11,
            &0i16.to_le_bytes(),
            Access::ReadOnly,
            true,
        );
    }
    DeviceImage {
        identity,
        sms: sync_managers(0, 16),
        rx: Vec::new(),
        tx,
        dict: d,
    }
}

/// CiA 402 device-control states (IEC 61800-7-201 Figure 20).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DsState {
    SwitchOnDisabled,
    ReadyToSwitchOn,
    SwitchedOn,
    OperationEnabled,
    QuickStopActive,
    FaultReactionActive,
    Fault,
}

impl DsState {
    pub fn statusword(self) -> u16 {
        use DsState::*;
        // bit 4 voltage enabled, bit 5 quick stop *not* active, bit 9 remote
        match self {
            SwitchOnDisabled => 0x0240,
            ReadyToSwitchOn => 0x0231,
            SwitchedOn => 0x0233,
            OperationEnabled => 0x0237,
            QuickStopActive => 0x0217,
            FaultReactionActive => 0x021F,
            Fault => 0x0208,
        }
    }

    pub fn name(self) -> &'static str {
        use DsState::*;
        match self {
            SwitchOnDisabled => "switch on disabled",
            ReadyToSwitchOn => "ready to switch on",
            SwitchedOn => "switched on",
            OperationEnabled => "operation enabled",
            QuickStopActive => "quick stop active",
            FaultReactionActive => "fault reaction active",
            Fault => "fault",
        }
    }
}

/// A drive cycle's length [s], quick-stop deceleration [m/s²] and velocity limit [m/s].
#[derive(Clone, Copy, Debug)]
pub struct Motion {
    pub dt: f64,
    pub decel: f64,
    pub vmax: f64,
}

/// The drive's device control and the velocity it applies to its motor.
#[derive(Clone, Debug)]
pub struct Cia402 {
    pub state: DsState,
    reset_prev: bool,
    /// Velocity applied to the motor's servo [m/s].
    pub v_applied: f64,
    pub error_code: u16,
}

impl Default for Cia402 {
    fn default() -> Self {
        Cia402 {
            state: DsState::SwitchOnDisabled,
            reset_prev: false,
            v_applied: 0.0,
            error_code: 0,
        }
    }
}

impl Cia402 {
    /// Raise a fault: the drive ramps down at its quick-stop deceleration, then holds in Fault.
    pub fn fault(&mut self, code: u16) {
        if self.state != DsState::Fault {
            self.state = DsState::FaultReactionActive;
        }
        self.error_code = code;
    }

    /// One drive cycle of length `dt` [s]: the controlword's command, then the velocity to
    /// apply. `target` [m/s] counts only in operation enabled, in mode 9 or 8 (there the
    /// step of the target position this cycle), with the ESC in OP.
    pub fn cycle(&mut self, cw: u16, mode: i8, target: f64, esc_op: bool, m: &Motion) -> f64 {
        use DsState::*;
        let Motion { dt, decel, vmax } = *m;
        let reset = cw & 0x80 != 0;
        let edge = reset && !self.reset_prev;
        self.reset_prev = reset;
        let disable_voltage = cw & 0x02 == 0;
        let quick_stop = cw & 0x06 == 0x02;
        let shutdown = cw & 0x87 == 0x06;
        let switch_on = cw & 0x8F == 0x07;
        let enable = cw & 0x8F == 0x0F;
        self.state = match self.state {
            Fault if edge => {
                self.error_code = 0;
                SwitchOnDisabled
            }
            Fault => Fault,
            FaultReactionActive if self.v_applied == 0.0 => Fault,
            FaultReactionActive => FaultReactionActive,
            OperationEnabled if !esc_op => {
                // the bus left OP under an enabled drive: fault reaction
                self.error_code = 0x8130;
                FaultReactionActive
            }
            _ if disable_voltage => SwitchOnDisabled,
            OperationEnabled if quick_stop => QuickStopActive,
            QuickStopActive if self.v_applied == 0.0 => SwitchOnDisabled,
            QuickStopActive => QuickStopActive,
            _ if quick_stop => SwitchOnDisabled,
            SwitchOnDisabled if shutdown => ReadyToSwitchOn,
            ReadyToSwitchOn | SwitchedOn | OperationEnabled if shutdown => ReadyToSwitchOn,
            ReadyToSwitchOn if switch_on => SwitchedOn,
            OperationEnabled if switch_on => SwitchedOn,
            SwitchedOn | ReadyToSwitchOn if enable && esc_op => OperationEnabled,
            s => s,
        };
        let ramp = |v: f64| {
            let step = decel * dt;
            if v.abs() <= step {
                0.0
            } else {
                v - step * v.signum()
            }
        };
        self.v_applied = match self.state {
            OperationEnabled if mode == CSV || mode == CSP => target.clamp(-vmax, vmax),
            OperationEnabled => 0.0,
            QuickStopActive | FaultReactionActive => ramp(self.v_applied),
            // without torque the twin's motor still needs a command; zero is a held brake
            _ => 0.0,
        };
        self.v_applied
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const M: Motion = Motion {
        dt: 1e-3,
        decel: 10.0,
        vmax: 1.0,
    };

    fn run(d: &mut Cia402, cw: u16, n: usize) {
        for _ in 0..n {
            d.cycle(cw, CSV, 0.5, true, &M);
        }
    }

    fn described(extra: u32) -> DeviceDescription {
        let pdo = |index: u16, assigned: bool, fixed: bool, entries: Vec<u32>| PdoDescription {
            index,
            name: format!("PDO {index:#06x}"),
            assigned,
            fixed,
            entries,
        };
        DeviceDescription {
            vendor: 0x0F1D,
            product: 0x0402_0209,
            revision: 2,
            name: "an ESI's drive".into(),
            order: "VR-402-ESI".into(),
            rx: vec![
                pdo(0x1600, true, false, vec![0x6040_0010, 0x60FF_0020]),
                pdo(0x1601, false, true, vec![0x6040_0010, extra]),
            ],
            tx: vec![pdo(
                0x1A00,
                true,
                false,
                vec![0x6041_0010, 0x6064_0020, 0x603F_0010],
            )],
        }
    }

    #[test]
    fn the_remappable_drive_has_a_factor_group_at_its_feed_constant_and_the_fixed_one_none() {
        let d = drive(DriveProfile::Remappable, None, 1, 1, 1, 10_000)
            .unwrap()
            .dict;
        let ratio = |i| (d.u32(i, 1), d.u32(i, 2));
        assert_eq!(ratio(FEED_CONSTANT), (Some(10_000), Some(1)));
        assert_eq!(ratio(GEAR_RATIO), (Some(1), Some(1)));
        assert_eq!(
            ratio(ENCODER_RESOLUTION),
            (Some(ENCODER_INCREMENTS), Some(1))
        );
        let fixed = drive(DriveProfile::FixedPdo, None, 1, 1, 1, 10_000)
            .unwrap()
            .dict;
        assert!(fixed.slot(FEED_CONSTANT, 1).is_none() && fixed.slot(GEAR_RATIO, 1).is_none());
    }

    #[test]
    fn a_described_drive_has_its_esis_identity_and_pdos_and_refuses_an_object_it_lacks() {
        let img = drive(
            DriveProfile::Remappable,
            Some(&described(0x607A_0020)),
            1,
            1,
            1,
            1,
        )
        .unwrap();
        let d = &img.dict;
        assert_eq!(
            (img.identity.product, d.u32(0x1018, 2)),
            (0x0402_0209, Some(0x0402_0209))
        );
        // assigned at power-on: 0x1600 alone, with room for the other; 0x1601 fixed
        assert_eq!(
            (d.u32(0x1C12, 0), d.u32(0x1C12, 1), d.u32(0x1C12, 2)),
            (Some(1), Some(0x1600), Some(0))
        );
        assert_eq!(d.u32(0x1601, 2), Some(0x607A_0020));
        let fixed = d.entry(d.slot(0x1601, 0).unwrap()).access;
        assert_eq!(fixed, Access::ReadOnly);
        // 6 bytes out, 8 in: the sync managers sized by the assigned PDOs
        assert_eq!((img.sms[2].len, img.sms[3].len), (6, 8));
        let err = drive(
            DriveProfile::Remappable,
            Some(&described(0x2000_0020)),
            1,
            1,
            1,
            1,
        )
        .err()
        .unwrap();
        assert!(
            err.contains("PDO 0x1601 maps 0x2000:0 with 32 bits"),
            "{err}"
        );
    }

    #[test]
    fn the_state_machine_walks_to_operation_and_follows_the_target() {
        let mut d = Cia402::default();
        run(&mut d, 0x06, 1);
        assert_eq!(d.state, DsState::ReadyToSwitchOn);
        run(&mut d, 0x07, 1);
        assert_eq!(d.state, DsState::SwitchedOn);
        run(&mut d, 0x0F, 1);
        assert_eq!((d.state, d.v_applied), (DsState::OperationEnabled, 0.5));
        assert_eq!(d.state.statusword() & 0x6F, 0x27);
    }

    #[test]
    fn a_quick_stop_ramps_at_its_deceleration_and_ends_switch_on_disabled() {
        let mut d = Cia402::default();
        run(&mut d, 0x06, 1);
        run(&mut d, 0x07, 1);
        run(&mut d, 0x0F, 1);
        run(&mut d, 0x02, 1);
        assert_eq!(d.state, DsState::QuickStopActive);
        assert!((d.v_applied - 0.49).abs() < 1e-12);
        run(&mut d, 0x02, 60);
        assert_eq!((d.state, d.v_applied), (DsState::SwitchOnDisabled, 0.0));
    }

    #[test]
    fn a_fault_ramps_down_holds_until_a_reset_edge_and_refuses_enable_meanwhile() {
        let mut d = Cia402::default();
        run(&mut d, 0x06, 1);
        run(&mut d, 0x07, 1);
        run(&mut d, 0x0F, 1);
        d.fault(0x2310);
        run(&mut d, 0x0F, 100);
        assert_eq!(
            (d.state, d.v_applied, d.error_code),
            (DsState::Fault, 0.0, 0x2310)
        );
        run(&mut d, 0x8F, 1);
        assert_eq!((d.state, d.error_code), (DsState::SwitchOnDisabled, 0));
        run(&mut d, 0x0F, 3);
        assert_eq!(
            d.state,
            DsState::SwitchOnDisabled,
            "enable needs shutdown and switch on first"
        );
    }

    #[test]
    fn the_drive_leaving_op_on_the_bus_faults_an_enabled_drive() {
        let mut d = Cia402::default();
        run(&mut d, 0x06, 1);
        run(&mut d, 0x07, 1);
        run(&mut d, 0x0F, 1);
        d.cycle(0x0F, CSV, 0.5, false, &M);
        assert_eq!(
            (d.state, d.error_code),
            (DsState::FaultReactionActive, 0x8130)
        );
    }
}
