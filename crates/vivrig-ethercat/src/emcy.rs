//! CoE emergency messages (CiA 301 EMCY): a drive's fault reported with its code, error
//! register and five bytes of its own, taken from its read mailbox (sync manager 1) while
//! process data runs. Without a mailbox poll they would wait there unread.

use futures_lite::future::block_on;

use crate::master::{with_group, OpGroup};

/// The drive's read mailbox is looked at every this many exchanges for an emergency message.
pub(crate) const POLL_EXCHANGES: u32 = 50;
/// Emergencies kept for a record; more are counted.
pub(crate) const KEPT: usize = 32;

/// A CoE emergency message as a record keeps it.
#[derive(Clone, Debug, serde::Serialize, schemars::JsonSchema)]
pub struct Emergency {
    /// Seconds after the drive was enabled; negative before.
    pub t_s: f64,
    /// The error code as a number, for the loop; the record has it as text.
    #[serde(skip)]
    pub number: u16,
    pub code: String,
    /// The CiA 402 meaning of the code.
    pub meaning: String,
    /// The error register (0x1001) the message carries.
    pub register: u8,
    pub data: [u8; 5],
}

impl Emergency {
    fn new(t_s: f64, code: u16, register: u8, data: [u8; 5]) -> Self {
        Emergency {
            t_s,
            number: code,
            code: format!("{code:#06x}"),
            meaning: vivrig_core::cia402::error_code_meaning(code).to_string(),
            register,
            data,
        }
    }
}

/// The drive's read mailbox: where it is, from its sync manager 1 registers.
pub(crate) fn mailbox(
    md: &'static ethercrab::MainDevice<'static>,
    group: &OpGroup,
    position: usize,
) -> Option<(u16, u16)> {
    with_group!(group, g => {
        let d = g.subdevice(md, position).ok()?;
        let sm1: [u8; 4] = block_on(d.register_read(0x0808u16)).ok()?;
        let (start, len) = (u16::from_le_bytes([sm1[0], sm1[1]]), u16::from_le_bytes([sm1[2], sm1[3]]));
        (len >= 16).then_some((start, len))
    })
}

/// An emergency message waiting in the read mailbox, taken (read to its last byte, which
/// empties it), `t_s` its time. Anything else there (a late SDO answer) is dropped.
pub(crate) fn take(
    md: &'static ethercrab::MainDevice<'static>,
    group: &OpGroup,
    position: usize,
    (start, len): (u16, u16),
    t_s: f64,
) -> Option<Emergency> {
    with_group!(group, g => {
        let d = g.subdevice(md, position).ok()?;
        let full = block_on(d.register_read::<u8>(0x080Du16)).is_ok_and(|st| st & 0x08 != 0);
        if !full {
            return None;
        }
        let m = block_on(d.register_read::<[u8; 16]>(start)).ok()?;
        let _ = block_on(d.register_read::<u8>(start + len - 1));
        // mailbox type 3 (CoE), CoE service 1 (emergency)
        let coe = m[5] & 0x0F == 3 && u16::from_le_bytes([m[6], m[7]]) >> 12 == 1;
        coe.then(|| {
            let code = u16::from_le_bytes([m[8], m[9]]);
            Emergency::new(t_s, code, m[10], [m[11], m[12], m[13], m[14], m[15]])
        })
    })
}
