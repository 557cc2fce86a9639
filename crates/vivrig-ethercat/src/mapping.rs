//! Where the loop's objects sit in a SubDevice's process data, as the device maps them.
//!
//! A SubDevice's outputs are the RxPDOs its assignment (0x1C12) lists, in that order, each
//! the entries its mapping object (0x16xx) lists; its inputs are the TxPDOs of 0x1C13
//! (0x1Axx), the same way (ETG.1000.6 §5.6.7.4). `locate_drive` and `locate_analog` find the
//! objects a run needs in such a layout, wherever and in whatever order the device put them,
//! and say by name which object is missing from which PDO, or has the wrong size. They are
//! pure functions of what the device said, so every refusal is tested without a bus.

use vivrig_core::cia402;
use vivrig_core::config::ethercat::DriveMode;

/// One PDO as its mapping object lists it: entries as CoE writes them,
/// `index << 16 | subindex << 8 | bits` (index 0: a gap of `bits`).
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Pdo {
    pub index: u16,
    pub entries: Vec<u32>,
}

/// The PDOs one assignment object (0x1C12 or 0x1C13) lists, in order.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Assignment {
    pub assign: u16,
    pub pdos: Vec<Pdo>,
}

/// One mapped object in the SubDevice's process image: which, how wide, from which bit,
/// through which PDO.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Placed {
    index: u16,
    sub: u8,
    bits: u8,
    bit: usize,
    pdo: u16,
}

impl Placed {
    fn end(&self) -> usize {
        self.bit + usize::from(self.bits)
    }
}

impl Assignment {
    /// Every mapped entry in its place (gaps left out), and the image's length [bits].
    fn placed(&self) -> (Vec<Placed>, usize) {
        let mut out = Vec::new();
        let mut bit = 0usize;
        for p in &self.pdos {
            for &e in &p.entries {
                let (index, sub, bits) = ((e >> 16) as u16, (e >> 8) as u8, e as u8);
                if index != 0 {
                    out.push(Placed {
                        index,
                        sub,
                        bits,
                        bit,
                        pdo: p.index,
                    });
                }
                bit += usize::from(bits);
            }
        }
        (out, bit)
    }

    /// The image's length [bytes].
    pub fn bytes(&self) -> usize {
        self.placed().1.div_ceil(8)
    }

    /// "0x1C13: 0x1A00 (0x6041:0 16 bits, …)": what the device maps, for an error message.
    pub fn describe(&self) -> String {
        if self.pdos.is_empty() {
            return format!("{:#06X} assigns no PDO", self.assign);
        }
        let pdos: Vec<String> = self
            .pdos
            .iter()
            .map(|p| {
                let e: Vec<String> = p
                    .entries
                    .iter()
                    .map(|e| format!("{:#06X}:{} {} bits", e >> 16, (e >> 8) & 0xFF, e & 0xFF))
                    .collect();
                format!("{:#06X} ({})", p.index, e.join(", "))
            })
            .collect();
        format!("{:#06X}: {}", self.assign, pdos.join("; "))
    }

    /// The first byte of object `index:sub`, which must be `bits` wide and start on a byte;
    /// None where it is not mapped.
    fn find(&self, index: u16, sub: u8, bits: u8, what: &str) -> Result<Option<usize>, String> {
        let (entries, _) = self.placed();
        let Some(&Placed {
            bits: got,
            bit: at,
            pdo,
            ..
        }) = entries.iter().find(|e| e.index == index && e.sub == sub)
        else {
            return Ok(None);
        };
        if got != bits {
            return Err(format!(
                "PDO {pdo:#06X} maps {index:#06X}:{sub} ({what}) with {got} bits; it has {bits}"
            ));
        }
        if at % 8 != 0 {
            return Err(format!(
                "PDO {pdo:#06X} maps {index:#06X}:{sub} ({what}) at bit {} of the process data, \
                 not on a byte",
                at
            ));
        }
        Ok(Some(at / 8))
    }

    fn require(&self, index: u16, bits: u8, what: &str, dir: &str) -> Result<usize, String> {
        self.find(index, 0, bits, what)?.ok_or_else(|| {
            format!(
                "the {dir} ({}) do not carry {index:#06X} ({what}, {bits} bits)",
                self.describe()
            )
        })
    }

    fn optional(&self, index: u16, bits: u8, what: &str) -> Result<Option<usize>, String> {
        self.find(index, 0, bits, what)
    }
}

/// Where a CiA 402 drive's objects sit: byte offsets in its outputs and inputs.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct DriveLayout {
    pub controlword: usize,
    /// The target: velocity (0x60FF) in CSV, position (0x607A) in CSP; 32 bits either way.
    pub target: usize,
    /// Modes of operation (0x6060), where the drive maps it: the loop writes the mode there
    /// every cycle, since the PDO overrides what an SDO set.
    pub mode: Option<usize>,
    pub statusword: usize,
    pub position: usize,
    /// The error code (0x603F), velocity actual value (0x606C) and the mode in force (0x6061),
    /// where mapped: without the error code a drive fault's reason has no code.
    pub error_code: Option<usize>,
    pub velocity: Option<usize>,
    pub mode_display: Option<usize>,
    pub out_bytes: usize,
    pub in_bytes: usize,
}

/// The mode's target object and its name.
fn target_of(mode: DriveMode) -> (u16, &'static str) {
    match mode {
        DriveMode::Csv => (cia402::TARGET_VELOCITY, "target velocity"),
        DriveMode::Csp => (cia402::TARGET_POSITION, "target position"),
    }
}

/// The drive's objects in its RxPDOs (`rx`) and TxPDOs (`tx`) for a run in `mode`.
/// Required: controlword and the mode's target out; statusword and position actual in. The
/// rest is used where it is mapped.
pub fn locate_drive(
    rx: &Assignment,
    tx: &Assignment,
    mode: DriveMode,
) -> Result<DriveLayout, String> {
    let (o, i) = ("outputs", "inputs");
    let (target, target_name) = target_of(mode);
    Ok(DriveLayout {
        controlword: rx.require(cia402::CONTROLWORD, 16, "controlword", o)?,
        target: rx.require(target, 32, target_name, o)?,
        mode: rx.optional(cia402::MODES, 8, "modes of operation")?,
        statusword: tx.require(cia402::STATUSWORD, 16, "statusword", i)?,
        position: tx.require(cia402::POSITION_ACTUAL, 32, "position actual value", i)?,
        error_code: tx.optional(cia402::ERROR_CODE, 16, "error code")?,
        velocity: tx.optional(cia402::VELOCITY_ACTUAL, 32, "velocity actual value")?,
        mode_display: tx.optional(cia402::MODES_DISPLAY, 8, "modes of operation display")?,
        out_bytes: rx.bytes(),
        in_bytes: tx.bytes(),
    })
}

/// The mapping vivrig writes where a drive's own lacks an object and lets itself be remapped:
/// RxPDO 0x1600 (controlword, the mode's target, the mode) and TxPDO 0x1A00 (statusword,
/// position, velocity, error code, the mode in force). The mode travels in the process data,
/// as ETG.6010 has it: some drives take it from there alone.
pub fn drive_remap(mode: DriveMode) -> (Assignment, Assignment) {
    let e = |index: u16, bits: u32| (u32::from(index) << 16) | bits;
    (
        Assignment {
            assign: cia402::RXPDO_ASSIGN,
            pdos: vec![Pdo {
                index: 0x1600,
                entries: vec![
                    e(cia402::CONTROLWORD, 16),
                    e(target_of(mode).0, 32),
                    e(cia402::MODES, 8),
                ],
            }],
        },
        Assignment {
            assign: cia402::TXPDO_ASSIGN,
            pdos: vec![Pdo {
                index: 0x1A00,
                entries: vec![
                    e(cia402::STATUSWORD, 16),
                    e(cia402::POSITION_ACTUAL, 32),
                    e(cia402::VELOCITY_ACTUAL, 32),
                    e(cia402::ERROR_CODE, 16),
                    e(cia402::MODES_DISPLAY, 8),
                ],
            }],
        },
    )
}

/// Where each of an analog terminal's channels has its status word and its value.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct AnalogLayout {
    /// Per channel: byte offsets of the status word and of the 16-bit value.
    pub channels: [(usize, usize); 4],
    pub in_bytes: usize,
}

/// Channel n (0–3) of an ETG.5001 analog input terminal lives in object 0x6000 + 0x10 n:
/// its value at subindex 0x11 (16 bits), its status from subindex 1 on, as one 16-bit word
/// or as the bits 1–16 each mapped alone (as Beckhoff's terminals do); both read as the
/// same 16-bit word.
pub fn locate_analog(tx: &Assignment) -> Result<AnalogLayout, String> {
    let (entries, _) = tx.placed();
    let mut channels = [(0, 0); 4];
    for (n, slot) in channels.iter_mut().enumerate() {
        let object = 0x6000 + 0x10 * n as u16;
        let what = format!("channel {}", n + 1);
        let value = tx
            .find(object, 0x11, 16, &format!("{what} value"))?
            .ok_or_else(|| {
                format!(
                    "the inputs ({}) do not carry {object:#06X}:17 ({what} value, 16 bits)",
                    tx.describe()
                )
            })?;
        let Some(first) = entries.iter().find(|e| e.index == object && e.sub == 1) else {
            return Err(format!(
                "the inputs ({}) do not carry {object:#06X}:1 ({what} status)",
                tx.describe()
            ));
        };
        let start = first.bit;
        if start % 8 != 0 {
            return Err(format!(
                "{object:#06X}:1 ({what} status) sits at bit {start}, not on a byte"
            ));
        }
        // the status word: the 16 bits from subindex 1, holding this channel's status
        // entries (subindices 1 to 0x10) and gaps alone
        let word = start..start + 16;
        let alone = entries
            .iter()
            .filter(|e| word.contains(&e.bit))
            .all(|e| e.index == object && e.sub <= 0x10 && e.end() <= word.end);
        if !alone {
            return Err(format!(
                "{object:#06X} ({what}): the 16 bits from its status subindex 1 hold other \
                 objects too"
            ));
        }
        *slot = (start / 8, value);
    }
    Ok(AnalogLayout {
        channels,
        in_bytes: tx.bytes(),
    })
}

/// The assignment vivrig writes where a terminal's own lacks a channel: TxPDOs 0x1A00–0x1A03,
/// one per channel, as the emulated terminal and most 4-channel terminals define them.
pub fn analog_remap() -> Vec<u16> {
    (0..4).map(|n| 0x1A00 + n).collect()
}

/// The mode a drive's 0x6060/0x6061 shows, by its CiA 402 name.
pub fn mode_name(mode: i8) -> &'static str {
    match mode {
        0 => "no mode",
        1 => "profile position",
        3 => "profile velocity",
        4 => "profile torque",
        6 => "homing",
        7 => "interpolated position",
        8 => "cyclic synchronous position",
        9 => "cyclic synchronous velocity",
        10 => "cyclic synchronous torque",
        m if m < 0 => "a manufacturer-specific mode",
        _ => "a reserved mode",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn e(index: u16, sub: u8, bits: u8) -> u32 {
        (u32::from(index) << 16) | (u32::from(sub) << 8) | u32::from(bits)
    }

    fn one(assign: u16, pdo: u16, entries: &[u32]) -> Assignment {
        Assignment {
            assign,
            pdos: vec![Pdo {
                index: pdo,
                entries: entries.to_vec(),
            }],
        }
    }

    #[test]
    fn vivrigs_own_mapping_carries_every_object_and_the_mode_both_ways() {
        let (rx, tx) = drive_remap(DriveMode::Csv);
        let l = locate_drive(&rx, &tx, DriveMode::Csv).unwrap();
        assert_eq!((l.controlword, l.target, l.mode), (0, 2, Some(6)));
        assert_eq!(
            (l.statusword, l.position, l.velocity, l.error_code),
            (0, 2, Some(6), Some(10))
        );
        assert_eq!((l.mode_display, l.out_bytes, l.in_bytes), (Some(12), 7, 13));
    }

    #[test]
    fn a_reordered_mapping_with_a_gap_and_more_objects_is_located_wherever_they_sit() {
        let rx = one(
            0x1C12,
            0x1601,
            &[e(0x6040, 0, 16), e(0x6060, 0, 8), e(0x60FF, 0, 32)],
        );
        let tx = Assignment {
            assign: 0x1C13,
            pdos: vec![
                Pdo {
                    index: 0x1A01,
                    entries: vec![e(0x6041, 0, 16), e(0x603F, 0, 16)],
                },
                Pdo {
                    index: 0x1A02,
                    entries: vec![e(0x6061, 0, 8), e(0, 0, 8), e(0x6064, 0, 32)],
                },
            ],
        };
        let l = locate_drive(&rx, &tx, DriveMode::Csv).unwrap();
        assert_eq!(
            (l.controlword, l.mode, l.target, l.out_bytes),
            (0, Some(2), 3, 7)
        );
        assert_eq!(
            (l.statusword, l.error_code, l.mode_display, l.position),
            (0, Some(2), Some(4), 6)
        );
        assert_eq!((l.velocity, l.in_bytes), (None, 10));
    }

    #[test]
    fn a_missing_object_is_named_with_the_pdos_that_lack_it() {
        let (rx, _) = drive_remap(DriveMode::Csv);
        let tx = one(0x1C13, 0x1A00, &[e(0x6041, 0, 16), e(0x603F, 0, 16)]);
        let err = locate_drive(&rx, &tx, DriveMode::Csv).unwrap_err();
        assert!(
            err.contains("do not carry 0x6064 (position actual value, 32 bits)"),
            "{err}"
        );
        assert!(
            err.contains("0x1C13: 0x1A00 (0x6041:0 16 bits, 0x603F:0 16 bits)"),
            "{err}"
        );
        // a drive that maps no error code is used: its faults come without one
        let tx = one(0x1C13, 0x1A00, &[e(0x6041, 0, 16), e(0x6064, 0, 32)]);
        assert_eq!(
            locate_drive(&rx, &tx, DriveMode::Csv).unwrap().error_code,
            None
        );
    }

    #[test]
    fn a_wrong_size_and_an_object_off_a_byte_are_refused_by_name() {
        let (_, tx) = drive_remap(DriveMode::Csv);
        let rx = one(0x1C12, 0x1600, &[e(0x6040, 0, 16), e(0x60FF, 0, 16)]);
        let err = locate_drive(&rx, &tx, DriveMode::Csv).unwrap_err();
        assert!(
            err.contains("0x60FF:0 (target velocity) with 16 bits; it has 32"),
            "{err}"
        );
        let rx = one(
            0x1C12,
            0x1600,
            &[e(0, 0, 4), e(0x6040, 0, 16), e(0x60FF, 0, 32)],
        );
        let err = locate_drive(&rx, &tx, DriveMode::Csv).unwrap_err();
        assert!(
            err.contains("at bit 4 of the process data, not on a byte"),
            "{err}"
        );
    }

    #[test]
    fn csp_needs_the_target_position_where_csv_needs_the_target_velocity() {
        let (rx, tx) = drive_remap(DriveMode::Csv);
        let err = locate_drive(&rx, &tx, DriveMode::Csp).unwrap_err();
        assert!(
            err.contains("do not carry 0x607A (target position, 32 bits)"),
            "{err}"
        );
        let (rx, tx) = drive_remap(DriveMode::Csp);
        assert_eq!(rx.pdos[0].entries[1], 0x607A_0020);
        assert_eq!(locate_drive(&rx, &tx, DriveMode::Csp).unwrap().target, 2);
    }

    #[test]
    fn an_analog_status_reads_as_one_word_or_as_bits_each_mapped_alone() {
        let word = Assignment {
            assign: 0x1C13,
            pdos: (0..4u16)
                .map(|n| Pdo {
                    index: 0x1A00 + n,
                    entries: vec![e(0x6000 + 0x10 * n, 1, 16), e(0x6000 + 0x10 * n, 0x11, 16)],
                })
                .collect(),
        };
        let l = locate_analog(&word).unwrap();
        assert_eq!(l.channels, [(0, 2), (4, 6), (8, 10), (12, 14)]);
        // a Beckhoff-style channel: status bits mapped one by one (subindices 1, 2, 3–6 as
        // one 4-bit entry, 7), 8 bits of gap, the toggle bit 0x10, then the value; the
        // channels' PDOs assigned in reverse order
        let bits = |n: u16| {
            let o = 0x6000 + 0x10 * n;
            vec![
                e(o, 1, 1),
                e(o, 2, 1),
                e(o, 3, 4),
                e(o, 7, 1),
                e(0, 0, 8),
                e(o, 0x10, 1),
                e(o, 0x11, 16),
            ]
        };
        let beckhoff = Assignment {
            assign: 0x1C13,
            pdos: (0..4u16)
                .rev()
                .map(|n| Pdo {
                    index: 0x1A00 + n,
                    entries: bits(n),
                })
                .collect(),
        };
        let l = locate_analog(&beckhoff).unwrap();
        assert_eq!(l.channels, [(12, 14), (8, 10), (4, 6), (0, 2)]);
    }

    #[test]
    fn a_terminal_without_a_channel_says_which() {
        let tx = one(0x1C13, 0x1A00, &[e(0x6000, 1, 16), e(0x6000, 0x11, 16)]);
        let err = locate_analog(&tx).unwrap_err();
        assert!(
            err.contains("do not carry 0x6010:17 (channel 2 value, 16 bits)"),
            "{err}"
        );
    }

    #[test]
    fn modes_read_by_their_names() {
        assert_eq!(mode_name(cia402::CSV), "cyclic synchronous velocity");
        assert_eq!(mode_name(cia402::HOMING), "homing");
        assert_eq!(mode_name(0), "no mode");
        assert_eq!(mode_name(-3), "a manufacturer-specific mode");
    }
}
