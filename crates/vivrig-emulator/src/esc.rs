//! One emulated EtherCAT SubDevice controller (ESC): its register and process memory, the
//! datagram commands as they act on it, the AL state machine with its status codes, the SII
//! EEPROM interface, sync managers and FMMUs, and the CoE mailbox.
//!
//! The behaviour follows ETG.1000.4 (data link) and ETG.1000.6 (application layer): what a
//! MainDevice reads and writes during start-up and in cycle, so that SOEM and ethercrab bring
//! it to OP as they would a real one. Process-data sync managers are active in SAFE-OP and
//! OP only, so a MainDevice's logical datagrams find no SubDevice (and no working counter)
//! before then, or after the SubDevice falls back.

use crate::coe::{self, Dictionary};
use crate::sii::{self, SmSpec};
use crate::wire::Command;

pub const MEM_LEN: usize = 0x2000;

pub const REG_STATION: usize = 0x0010;
pub const REG_DL_STATUS: usize = 0x0110;
pub const REG_AL_CONTROL: usize = 0x0120;
pub const REG_AL_STATUS: usize = 0x0130;
pub const REG_AL_CODE: usize = 0x0134;
pub const REG_WD_DIVIDER: usize = 0x0400;
pub const REG_WD_PD: usize = 0x0420;
pub const REG_WD_STATUS: usize = 0x0440;
pub const REG_SII_CONTROL: usize = 0x0502;
pub const REG_SII_ADDRESS: usize = 0x0504;
pub const REG_SII_DATA: usize = 0x0508;
pub const REG_FMMU: usize = 0x0600;
pub const REG_SM: usize = 0x0800;
/// Distributed clocks (ETG.1000.4 Table 60, ETG.1000.6 Table 27).
pub const REG_DC_PORT_TIMES: usize = 0x0900;
pub const REG_DC_SYSTEM_TIME: usize = 0x0910;
pub const REG_DC_RECEIVE_TIME: usize = 0x0918;
pub const REG_DC_OFFSET: usize = 0x0920;
pub const REG_DC_DIFFERENCE: usize = 0x092C;
pub const REG_DC_ACTIVATION: usize = 0x0981;
pub const REG_DC_START: usize = 0x0990;
pub const REG_DC_SYNC0_CYCLE: usize = 0x09A0;

/// Time a frame takes from an ESC's port 1 through the rest of the chain and back [ns], and
/// how far apart the emulated ESCs' local clocks started: plausible, fixed values, so that a
/// MainDevice's delay and offset arithmetic has something to find.
const DC_RETURN_NS: u64 = 640;
const DC_POWER_ON_SPREAD_NS: u64 = 1_234_567_891;

pub const INIT: u8 = 1;
pub const PREOP: u8 = 2;
pub const BOOT: u8 = 3;
pub const SAFEOP: u8 = 4;
pub const OP: u8 = 8;

/// AL status codes (ETG.1000.6 Table 11).
pub const AL_INVALID_STATE_CHANGE: u16 = 0x0011;
pub const AL_UNKNOWN_STATE: u16 = 0x0012;
pub const AL_BOOTSTRAP_UNSUPPORTED: u16 = 0x0013;
pub const AL_INVALID_MAILBOX: u16 = 0x0016;
pub const AL_WATCHDOG: u16 = 0x001B;
pub const AL_INVALID_OUTPUTS: u16 = 0x001D;
pub const AL_INVALID_INPUTS: u16 = 0x001E;

pub fn state_name(s: u8) -> &'static str {
    match s {
        INIT => "INIT",
        PREOP => "PRE-OP",
        BOOT => "BOOT",
        SAFEOP => "SAFE-OP",
        OP => "OP",
        _ => "unknown",
    }
}

/// A mapped PDO entry: where in the sync manager's buffer, how many bytes, which dictionary
/// entry.
#[derive(Clone, Copy, Debug)]
pub struct Mapped {
    pub offset: usize,
    pub len: usize,
    pub slot: usize,
}

pub struct Esc {
    mem: Vec<u8>,
    sii: Vec<u8>,
    sms: Vec<SmSpec>,
    pub dict: Dictionary,
    al: u8,
    al_error: bool,
    al_code: u16,
    /// The PDO layout in force since the last PRE-OP → SAFE-OP: outputs, inputs.
    pub rx_map: Vec<Mapped>,
    pub tx_map: Vec<Mapped>,
    rx_len: usize,
    tx_len: usize,
    /// Set when a MainDevice completed a write of the process-data output buffer; the
    /// application takes it.
    pub outputs_event: bool,
    /// Counts of what reached this ESC, for the emulator's statistics.
    pub pd_writes: u64,
    /// The local clock of the distributed clocks unit: from this instant, plus this ESC's
    /// power-on offset [ns].
    clock_origin: std::time::Instant,
    clock_offset_ns: u64,
    has_downstream: bool,
    /// The mailbox counter of the last message this ESC sent on its own (an emergency).
    emcy_counter: u8,
}

/// The bytes a mapped layout spans.
fn image_len(map: &[Mapped]) -> usize {
    map.iter().map(|m| m.offset + m.len).max().unwrap_or(0)
}

fn u16_at(m: &[u8], a: usize) -> u16 {
    u16::from_le_bytes([m[a], m[a + 1]])
}

fn u32_at(m: &[u8], a: usize) -> u32 {
    u32::from_le_bytes([m[a], m[a + 1], m[a + 2], m[a + 3]])
}

fn overlaps(a: usize, n: usize, lo: usize, hi: usize) -> bool {
    a < hi && lo < a + n
}

impl Esc {
    /// An ESC at `position` in a chain of `count`, in INIT, with its SII image and dictionary.
    pub fn new(
        sii_image: Vec<u8>,
        sms: Vec<SmSpec>,
        dict: Dictionary,
        position: usize,
        count: usize,
    ) -> Self {
        let mut mem = vec![0u8; MEM_LEN];
        mem[0x0000] = 0xE0; // type: emulated (no silicon vendor's ASIC code)
        mem[0x0001] = 1;
        mem[0x0004] = 4; // FMMUs
        mem[0x0005] = 4; // sync managers
        mem[0x0006] = 4; // process RAM [KiB]
        mem[0x0007] = 0x0F; // ports 0 and 1: MII; 2 and 3: not implemented
                            // DL status: PDI operational, link on port 0 (and port 1 where another SubDevice
                            // follows); ports without a neighbour are closed loops.
        let mut dl: u16 = 0x0001 | 0x0010 | 0x0200 | 0x1000 | 0x4000;
        if position + 1 < count {
            dl |= 0x0020 | 0x0800;
        } else {
            dl |= 0x0400;
        }
        mem[REG_DL_STATUS..REG_DL_STATUS + 2].copy_from_slice(&dl.to_le_bytes());
        mem[REG_WD_DIVIDER..REG_WD_DIVIDER + 2].copy_from_slice(&2498u16.to_le_bytes());
        mem[REG_WD_PD..REG_WD_PD + 2].copy_from_slice(&1000u16.to_le_bytes());
        mem[REG_WD_STATUS] = 1;
        mem[REG_SII_CONTROL] = 0x40; // reads return 8 bytes
                                     // DL information: distributed clocks with 64-bit system time and the enhanced SYNC
                                     // activation registers (0x0981–0x0984)
        mem[0x0008] = 0x04 | 0x08;
        mem[0x0009] = 0x01;
        let mut e = Esc {
            mem,
            sii: sii_image,
            sms,
            dict,
            al: INIT,
            al_error: false,
            al_code: 0,
            rx_map: Vec::new(),
            tx_map: Vec::new(),
            rx_len: 0,
            tx_len: 0,
            outputs_event: false,
            pd_writes: 0,
            clock_origin: std::time::Instant::now(),
            clock_offset_ns: DC_POWER_ON_SPREAD_NS * (position as u64 + 1),
            has_downstream: position + 1 < count,
            emcy_counter: 0,
        };
        e.publish_al();
        e
    }

    pub fn state(&self) -> u8 {
        self.al
    }

    /// The distributed-clocks unit's local time [ns].
    pub fn local_time_ns(&self) -> u64 {
        self.clock_origin.elapsed().as_nanos() as u64 + self.clock_offset_ns
    }

    /// The system time: local time plus the offset the MainDevice wrote [ns].
    pub fn system_time_ns(&self) -> u64 {
        let offset = u64::from_le_bytes(
            self.mem[REG_DC_OFFSET..REG_DC_OFFSET + 8]
                .try_into()
                .unwrap_or([0; 8]),
        );
        self.local_time_ns().wrapping_add(offset)
    }

    /// SYNC0 as the MainDevice configured it: (first pulse, cycle) in system time [ns], when
    /// cyclic operation and SYNC0 are both activated.
    pub fn sync0(&self) -> Option<(u64, u64)> {
        let active = self.mem[REG_DC_ACTIVATION] & 0x03 == 0x03;
        let start = u64::from_le_bytes(self.mem[REG_DC_START..REG_DC_START + 8].try_into().ok()?);
        let cycle = u64::from(u32_at(&self.mem, REG_DC_SYNC0_CYCLE));
        (active && cycle > 0).then_some((start, cycle))
    }

    pub fn al_code(&self) -> u16 {
        self.al_code
    }

    pub fn station_address(&self) -> u16 {
        u16_at(&self.mem, REG_STATION)
    }

    /// The sync-manager watchdog time the MainDevice left configured [s].
    pub fn watchdog_time(&self) -> f64 {
        let div = f64::from(u16_at(&self.mem, REG_WD_DIVIDER)) + 2.0;
        f64::from(u16_at(&self.mem, REG_WD_PD)) * div * 40e-9
    }

    fn publish_al(&mut self) {
        let st = u16::from(self.al) | if self.al_error { 0x10 } else { 0 };
        self.mem[REG_AL_STATUS..REG_AL_STATUS + 2].copy_from_slice(&st.to_le_bytes());
        self.mem[REG_AL_CODE..REG_AL_CODE + 2].copy_from_slice(&self.al_code.to_le_bytes());
    }

    /// Fall back to `state` with an error indication and `code`, as an ESC does on a local
    /// fault (the watchdog, an application error).
    pub fn fall_back(&mut self, state: u8, code: u16) {
        if state < self.al {
            self.al = state;
        }
        self.al_error = true;
        self.al_code = code;
        if self.al < SAFEOP {
            self.mem[REG_WD_STATUS] = 1;
        }
        self.publish_al();
    }

    pub fn set_watchdog_expired(&mut self, expired: bool) {
        self.mem[REG_WD_STATUS] = u8::from(!expired);
    }

    fn sm(&self, n: usize) -> (usize, usize, u8, bool) {
        let a = REG_SM + 8 * n;
        (
            usize::from(u16_at(&self.mem, a)),
            usize::from(u16_at(&self.mem, a + 2)),
            self.mem[a + 4],
            self.mem[a + 6] & 1 == 1,
        )
    }

    fn sm_status_set(&mut self, n: usize, full: bool) {
        let a = REG_SM + 8 * n + 5;
        if full {
            self.mem[a] |= 0x08;
        } else {
            self.mem[a] &= !0x08;
        }
    }

    /// Where the SII's sync manager of `kind` is configured as the SII says (start, length,
    /// and the mode and direction bits of the control byte), and enabled.
    fn sm_matches(&self, kind: u8, len: Option<usize>) -> bool {
        let Some(n) = self.sms.iter().position(|s| s.kind == kind) else {
            return len.unwrap_or(0) == 0;
        };
        let spec = self.sms[n];
        let want = len.unwrap_or(usize::from(spec.len));
        let (start, l, control, enabled) = self.sm(n);
        if want == 0 {
            return true;
        }
        start == usize::from(spec.start)
            && l == want
            && control & 0x0F == spec.control & 0x0F
            && enabled
    }

    fn writable(a: usize) -> bool {
        !(a < 0x0010
            || (REG_DL_STATUS..REG_DL_STATUS + 2).contains(&a)
            || (REG_AL_STATUS..REG_AL_CODE + 2).contains(&a)
            || (REG_SM..REG_SM + 0x80).contains(&a) && (a - REG_SM) % 8 == 5
            || a == REG_WD_STATUS)
    }

    /// The PDO layout of the sync manager's assignment object (0x1C12 outputs, 0x1C13
    /// inputs), from the mapping objects it lists. Errors say which entry is not mappable.
    fn layout(&self, assign: u16) -> Result<(Vec<Mapped>, usize), String> {
        let n = self.dict.u32(assign, 0).unwrap_or(0);
        let mut map = Vec::new();
        let mut bits = 0usize;
        for i in 1..=n {
            let pdo = self.dict.u32(assign, i as u8).unwrap_or(0) as u16;
            let entries = self
                .dict
                .u32(pdo, 0)
                .ok_or(format!("PDO {pdo:#06x} does not exist"))?;
            for j in 1..=entries {
                let m = self.dict.u32(pdo, j as u8).unwrap_or(0);
                let (index, sub, len_bits) = (
                    (m >> 16) as u16,
                    ((m >> 8) & 0xFF) as u8,
                    (m & 0xFF) as usize,
                );
                if index == 0 {
                    bits += len_bits; // a gap
                    continue;
                }
                let slot = self
                    .dict
                    .slot(index, sub)
                    .filter(|s| {
                        self.dict.entry(*s).mappable && self.dict.value(*s).len() * 8 == len_bits
                    })
                    .ok_or(format!(
                        "{index:#06x}:{sub} with {len_bits} bits is not mappable"
                    ))?;
                if !bits.is_multiple_of(8) {
                    return Err("entries must start on a byte".into());
                }
                map.push(Mapped {
                    offset: bits / 8,
                    len: len_bits / 8,
                    slot,
                });
                bits += len_bits;
            }
        }
        Ok((map, bits.div_ceil(8)))
    }

    fn al_control(&mut self) {
        let v = u16_at(&self.mem, REG_AL_CONTROL);
        let req = (v & 0x0F) as u8;
        if v & 0x10 != 0 {
            self.al_error = false;
            self.al_code = 0;
        } else if self.al_error && req > self.al {
            self.publish_al();
            return; // an unacknowledged error blocks every step up
        }
        if req == self.al {
            self.publish_al();
            return;
        }
        let result: Result<u8, u16> = match (self.al, req) {
            (_, INIT) => Ok(INIT),
            (s, PREOP) if s > PREOP => Ok(PREOP),
            (INIT, PREOP) => {
                if self.sm_matches(1, None) && self.sm_matches(2, None) {
                    Ok(PREOP)
                } else {
                    Err(AL_INVALID_MAILBOX)
                }
            }
            (OP, SAFEOP) => Ok(SAFEOP),
            (PREOP, SAFEOP) => match (self.layout(0x1C12), self.layout(0x1C13)) {
                (Ok((rx, rl)), Ok((tx, tl))) => {
                    if !self.sm_matches(3, Some(rl)) {
                        Err(AL_INVALID_OUTPUTS)
                    } else if !self.sm_matches(4, Some(tl)) {
                        Err(AL_INVALID_INPUTS)
                    } else {
                        self.rx_map = rx;
                        self.tx_map = tx;
                        self.rx_len = rl;
                        self.tx_len = tl;
                        Ok(SAFEOP)
                    }
                }
                (Err(_), _) => Err(AL_INVALID_OUTPUTS),
                (_, Err(_)) => Err(AL_INVALID_INPUTS),
            },
            (SAFEOP, OP) => Ok(OP),
            (_, BOOT) => Err(AL_BOOTSTRAP_UNSUPPORTED),
            (_, PREOP | SAFEOP | OP) => Err(AL_INVALID_STATE_CHANGE),
            _ => Err(AL_UNKNOWN_STATE),
        };
        match result {
            Ok(s) => {
                if s <= PREOP {
                    self.mem[REG_WD_STATUS] = 1;
                }
                if s == INIT {
                    self.sm_status_set(1, false);
                }
                self.al = s;
            }
            Err(code) => {
                self.al_error = true;
                self.al_code = code;
            }
        }
        self.publish_al();
    }

    fn sii_command(&mut self) {
        let ctl = u16_at(&self.mem, REG_SII_CONTROL);
        let word = u32_at(&self.mem, REG_SII_ADDRESS) as usize;
        if ctl & 0x0100 != 0 {
            for i in 0..8 {
                let b = self.sii.get(2 * word + i).copied().unwrap_or(0xFF);
                self.mem[REG_SII_DATA + i] = b;
            }
        } else if ctl & 0x0200 != 0 && 2 * word + 1 < self.sii.len() {
            self.sii[2 * word] = self.mem[REG_SII_DATA];
            self.sii[2 * word + 1] = self.mem[REG_SII_DATA + 1];
        }
        // every command completes at once: not busy, no error, 8-byte reads
        self.mem[REG_SII_CONTROL] = 0x40 | (self.mem[REG_SII_CONTROL] & 0x01);
        self.mem[REG_SII_CONTROL + 1] = 0;
    }

    fn mailbox(&mut self) {
        let (start, len, _, _) = self.sm(0);
        let req = &self.mem[start..start + len];
        let plen = usize::from(u16_at(req, 0)).min(len - 6);
        let (kind, counter) = (req[5] & 0x0F, req[5] & 0x70);
        let mut out = [0u8; sii::MBX_LEN as usize];
        let payload = &req[6..6 + plen];
        let preop = self.al == PREOP;
        let (rkind, rlen) = if kind == 3 {
            match coe::serve(&mut self.dict, preop, payload, &mut out[6..]) {
                Some(n) => (3u8, n),
                None => {
                    out[6..8].copy_from_slice(&1u16.to_le_bytes());
                    out[8..10].copy_from_slice(&0x0004u16.to_le_bytes()); // service not supported
                    (0, 4)
                }
            }
        } else {
            out[6..8].copy_from_slice(&1u16.to_le_bytes());
            out[8..10].copy_from_slice(&0x0002u16.to_le_bytes()); // protocol not supported
            (0, 4)
        };
        out[0..2].copy_from_slice(&(rlen as u16).to_le_bytes());
        out[5] = rkind | counter;
        self.sm_status_set(0, false);
        let (rs, rl, _, enabled) = self.sm(1);
        if enabled && rs + rl <= MEM_LEN {
            let n = rl.min(out.len());
            self.mem[rs..rs + n].copy_from_slice(&out[..n]);
            self.sm_status_set(1, true);
        }
    }

    /// Send a CoE emergency message (CiA 301 EMCY: error code, error register, five bytes of
    /// the maker's data) through the read mailbox, as a drive does when it faults. Returns
    /// false where the mailbox is not set up or still holds an unread message: the
    /// message is lost, as on an ESC whose MainDevice does not poll.
    pub fn emergency(&mut self, code: u16, register: u8, data: [u8; 5]) -> bool {
        let (rs, rl, _, enabled) = self.sm(1);
        let full = self.mem[REG_SM + 8 + 5] & 0x08 != 0;
        if !enabled || full || rl < 16 || rs + rl > MEM_LEN {
            return false;
        }
        let mut m = vec![0u8; rl];
        m[0..2].copy_from_slice(&10u16.to_le_bytes()); // CoE header + 8 bytes of EMCY
        self.emcy_counter = self.emcy_counter % 7 + 1; // 1–7: 0 is reserved
        m[5] = 0x03 | (self.emcy_counter << 4);
        m[6..8].copy_from_slice(&(1u16 << 12).to_le_bytes()); // service 1: emergency
        m[8..10].copy_from_slice(&code.to_le_bytes());
        m[10] = register;
        m[11..16].copy_from_slice(&data);
        self.mem[rs..rs + rl].copy_from_slice(&m);
        self.sm_status_set(1, true);
        true
    }

    fn pd_active(&self) -> bool {
        self.al >= SAFEOP
    }

    /// Write `data` at physical address `a`, with the side effects of the registers and
    /// buffers it touches. Returns whether anything was written.
    fn write(&mut self, a: usize, data: &[u8]) -> bool {
        if a >= MEM_LEN {
            return false;
        }
        let n = data.len().min(MEM_LEN - a);
        if a >= 0x1000 {
            self.mem[a..a + n].copy_from_slice(&data[..n]);
        } else {
            for (i, b) in data[..n].iter().enumerate() {
                if Self::writable(a + i) {
                    self.mem[a + i] = *b;
                }
            }
        }
        if overlaps(a, n, REG_AL_CONTROL, REG_AL_CONTROL + 2) {
            self.al_control();
        }
        if overlaps(a, n, REG_DC_PORT_TIMES, REG_DC_PORT_TIMES + 4) {
            // a write to port 0's receive time latches every port's, and the processing
            // unit's: the frame met port 0 now, and came back through port 1 a little later
            let t = self.local_time_ns();
            let back = if self.has_downstream {
                t + DC_RETURN_NS
            } else {
                0
            };
            self.mem[REG_DC_PORT_TIMES..REG_DC_PORT_TIMES + 4]
                .copy_from_slice(&(t as u32).to_le_bytes());
            self.mem[REG_DC_PORT_TIMES + 4..REG_DC_PORT_TIMES + 8]
                .copy_from_slice(&(back as u32).to_le_bytes());
            self.mem[REG_DC_PORT_TIMES + 8..REG_DC_PORT_TIMES + 16].fill(0);
            self.mem[REG_DC_RECEIVE_TIME..REG_DC_RECEIVE_TIME + 8]
                .copy_from_slice(&t.to_le_bytes());
        }
        if a == REG_DC_SYSTEM_TIME && n >= 4 {
            // the reference's time, distributed: the difference is what drift control would
            // correct; these clocks share one oscillator, so it only shows (sign-magnitude)
            let written = if n >= 8 {
                u64::from_le_bytes(data[..8].try_into().unwrap_or([0; 8]))
            } else {
                u64::from(u32_at(data, 0))
            };
            let own = self.system_time_ns();
            let diff = own.abs_diff(written).min(0x7FFF_FFFF) as u32
                | if own > written { 0x8000_0000 } else { 0 };
            self.mem[REG_DC_DIFFERENCE..REG_DC_DIFFERENCE + 4].copy_from_slice(&diff.to_le_bytes());
        }
        if overlaps(a, n, REG_SII_CONTROL, REG_SII_CONTROL + 2) {
            self.sii_command();
        }
        let (s0, l0, _, e0) = self.sm(0);
        if e0 && l0 > 6 && self.al >= INIT && overlaps(a, n, s0 + l0 - 1, s0 + l0) {
            self.mailbox();
        }
        let (s2, l2, _, e2) = self.sm(2);
        if e2 && l2 > 0 && self.pd_active() && overlaps(a, n, s2 + l2 - 1, s2 + l2) {
            self.outputs_event = true;
            self.pd_writes += 1;
        }
        true
    }

    fn read(&mut self, a: usize, out: &mut [u8], or: bool) -> bool {
        if a >= MEM_LEN {
            return false;
        }
        let n = out.len().min(MEM_LEN - a);
        let (s1, l1, _, e1) = self.sm(1);
        let read_mailbox_full = self.mem[REG_SM + 8 + 5] & 0x08 != 0;
        if e1 && l1 > 0 && !read_mailbox_full && overlaps(a, n, s1, s1 + l1) {
            // an empty mailbox buffer is not readable: the ESC leaves the data alone and does
            // not count the datagram (a MainDevice polls again; stale data must not pass as
            // an answer)
            return false;
        }
        if overlaps(a, n, REG_DC_SYSTEM_TIME, REG_DC_SYSTEM_TIME + 8) {
            let t = self.system_time_ns();
            self.mem[REG_DC_SYSTEM_TIME..REG_DC_SYSTEM_TIME + 8].copy_from_slice(&t.to_le_bytes());
        }
        if or {
            for (o, m) in out[..n].iter_mut().zip(&self.mem[a..a + n]) {
                *o |= m;
            }
        } else {
            out[..n].copy_from_slice(&self.mem[a..a + n]);
        }
        if e1 && l1 > 0 && overlaps(a, n, s1 + l1 - 1, s1 + l1) {
            self.sm_status_set(1, false);
        }
        true
    }

    /// The FMMUs' windows that overlap the logical range [la, la + n): (offset in the
    /// datagram, physical address, length, is-read, is-write).
    fn fmmu_hits(
        &self,
        la: u32,
        n: usize,
        out: &mut [(usize, usize, usize, bool, bool); 4],
    ) -> usize {
        let mut k = 0;
        for f in 0..4 {
            let r = REG_FMMU + 16 * f;
            if self.mem[r + 12] & 1 == 0 {
                continue;
            }
            let ls = u64::from(u32_at(&self.mem, r));
            let fl = u64::from(u16_at(&self.mem, r + 4));
            let ps = usize::from(u16_at(&self.mem, r + 8));
            let ty = self.mem[r + 11];
            let (lo, hi) = (
                ls.max(u64::from(la)),
                (ls + fl).min(u64::from(la) + n as u64),
            );
            if lo >= hi {
                continue;
            }
            out[k] = (
                (lo - u64::from(la)) as usize,
                ps + (lo - ls) as usize,
                (hi - lo) as usize,
                ty & 1 != 0,
                ty & 2 != 0,
            );
            k += 1;
        }
        k
    }

    /// Act on one datagram as it passes: `addr` is its 4-byte address field (auto-increment
    /// positions are advanced in place), `data` its payload. Returns the working-counter
    /// increment.
    pub fn datagram(&mut self, cmd: Command, addr: &mut [u8], data: &mut [u8]) -> u16 {
        use Command::*;
        let adp = u16::from_le_bytes([addr[0], addr[1]]);
        let ado = usize::from(u16::from_le_bytes([addr[2], addr[3]]));
        let (auto_hit, fixed_hit) = (adp == 0, adp == self.station_address());
        if matches!(cmd, Aprd | Apwr | Aprw | Armw) {
            addr[0..2].copy_from_slice(&adp.wrapping_add(1).to_le_bytes());
        }
        let read_write = |e: &mut Esc, data: &mut [u8], rd: bool, wr: bool| -> u16 {
            let incoming = wr.then(|| data.to_vec());
            let r = rd && e.read(ado, data, false);
            let w = incoming.is_some_and(|d| e.write(ado, &d));
            if rd && wr {
                u16::from(r) + 2 * u16::from(w)
            } else {
                u16::from(r || w)
            }
        };
        match cmd {
            Nop => 0,
            Aprd if auto_hit => read_write(self, data, true, false),
            Apwr if auto_hit => read_write(self, data, false, true),
            Aprw if auto_hit => read_write(self, data, true, true),
            Fprd if fixed_hit => read_write(self, data, true, false),
            Fpwr if fixed_hit => read_write(self, data, false, true),
            Fprw if fixed_hit => read_write(self, data, true, true),
            Brd => u16::from(self.read(ado, data, true)),
            Bwr => u16::from(self.write(ado, data)),
            Brw => {
                let d = data.to_vec();
                let r = self.read(ado, data, true);
                let w = self.write(ado, &d);
                u16::from(r) + 2 * u16::from(w)
            }
            Armw | Frmw => {
                let hit = if cmd == Armw { auto_hit } else { fixed_hit };
                if hit {
                    u16::from(self.read(ado, data, false))
                } else {
                    u16::from(self.write(ado, data))
                }
            }
            Lrd | Lwr | Lrw => {
                if !self.pd_active() {
                    return 0;
                }
                let la = u32::from_le_bytes([addr[0], addr[1], addr[2], addr[3]]);
                let mut hits = [(0, 0, 0, false, false); 4];
                let k = self.fmmu_hits(la, data.len(), &mut hits);
                let (mut rd, mut wr) = (false, false);
                // outputs first, from the data as it arrived; then inputs replace theirs
                if cmd != Lrd {
                    for &(off, phys, n, _, _) in hits[..k].iter().filter(|h| h.4) {
                        let chunk = data[off..off + n].to_vec();
                        wr |= self.write(phys, &chunk);
                    }
                }
                if cmd != Lwr {
                    for &(off, phys, n, _, _) in hits[..k].iter().filter(|h| h.3) {
                        rd |= self.read(phys, &mut data[off..off + n], false);
                    }
                }
                u16::from(rd)
                    + if cmd == Lrw {
                        2 * u16::from(wr)
                    } else {
                        u16::from(wr)
                    }
            }
            _ => 0,
        }
    }

    /// Copy the mapped outputs into their dictionary entries.
    /// The process-data buffer of sync manager `n` where it is enabled in process RAM and holds
    /// the mapped layout: its start. After a MainDevice resets the sync managers (start 0),
    /// nothing is copied, so the image never lands on the registers at 0x0000.
    fn pd_buffer(&self, n: usize, need: usize) -> Option<usize> {
        let (start, len, _, enabled) = self.sm(n);
        (enabled && start >= 0x1000 && len >= need && start + len <= MEM_LEN).then_some(start)
    }

    pub fn unpack_outputs(&mut self) {
        let Some(s) = self.pd_buffer(2, image_len(&self.rx_map)) else {
            return;
        };
        for m in &self.rx_map {
            let src = &self.mem[s + m.offset..s + m.offset + m.len];
            self.dict.value_mut(m.slot).copy_from_slice(src);
        }
    }

    /// Copy the mapped input entries into the input buffer.
    pub fn pack_inputs(&mut self) {
        let Some(s) = self.pd_buffer(3, image_len(&self.tx_map)) else {
            return;
        };
        for m in &self.tx_map {
            let v = self.dict.value(m.slot);
            self.mem[s + m.offset..s + m.offset + m.len].copy_from_slice(v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::devices;

    fn drive() -> Esc {
        let d = devices::drive(
            devices::DriveProfile::Remappable,
            None,
            7,
            3_000_000,
            60_000_000,
            10_000,
        )
        .expect("the built-in drive");
        Esc::new(d.sii(), d.sms.clone(), d.dict, 0, 1)
    }

    fn fpwr(e: &mut Esc, ado: u16, data: &[u8]) -> u16 {
        let mut addr = [0u8; 4];
        addr[0..2].copy_from_slice(&e.station_address().to_le_bytes());
        addr[2..4].copy_from_slice(&ado.to_le_bytes());
        e.datagram(Command::Fpwr, &mut addr, &mut data.to_vec())
    }

    fn fprd(e: &mut Esc, ado: u16, n: usize) -> Vec<u8> {
        let mut addr = [0u8; 4];
        addr[0..2].copy_from_slice(&e.station_address().to_le_bytes());
        addr[2..4].copy_from_slice(&ado.to_le_bytes());
        let mut d = vec![0u8; n];
        assert_eq!(e.datagram(Command::Fprd, &mut addr, &mut d), 1);
        d
    }

    #[test]
    fn distributed_clocks_latch_receive_times_and_run_on_the_offset_written() {
        let mut e = drive();
        let flags = fprd(&mut e, 0x0008, 2);
        assert_eq!(flags[0] & 0x0C, 0x0C); // DC, 64-bit
        assert_eq!(flags[1] & 0x01, 0x01); // enhanced SYNC activation
        let mut addr = [0u8, 0, 0x00, 0x09];
        assert_eq!(e.datagram(Command::Bwr, &mut addr, &mut [0u8; 4]), 1);
        let p = fprd(&mut e, REG_DC_PORT_TIMES as u16, 16);
        let rx = u64::from_le_bytes(
            fprd(&mut e, REG_DC_RECEIVE_TIME as u16, 8)
                .try_into()
                .unwrap(),
        );
        // port 0 latched the processing unit's time; the last in its chain has no return
        assert_eq!(u32::from_le_bytes(p[0..4].try_into().unwrap()), rx as u32);
        assert_eq!(u32::from_le_bytes(p[4..8].try_into().unwrap()), 0);
        // an offset makes the system time; it reads live and advances with the wall
        let target = 7_000_000_000_000u64;
        let offset = target.wrapping_sub(rx);
        fpwr(&mut e, REG_DC_OFFSET as u16, &offset.to_le_bytes());
        let t0 = u64::from_le_bytes(
            fprd(&mut e, REG_DC_SYSTEM_TIME as u16, 8)
                .try_into()
                .unwrap(),
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
        let t1 = u64::from_le_bytes(
            fprd(&mut e, REG_DC_SYSTEM_TIME as u16, 8)
                .try_into()
                .unwrap(),
        );
        assert!(t0 >= target && t0 - target < 1_000_000_000, "{t0}");
        assert!(
            (20_000_000..200_000_000).contains(&(t1 - t0)),
            "{}",
            t1 - t0
        );
        // SYNC0 counts once cyclic operation and SYNC0 are both active
        fpwr(
            &mut e,
            REG_DC_START as u16,
            &(t1 + 100_000_000).to_le_bytes(),
        );
        fpwr(
            &mut e,
            REG_DC_SYNC0_CYCLE as u16,
            &1_000_000u32.to_le_bytes(),
        );
        assert_eq!(e.sync0(), None);
        fpwr(&mut e, REG_DC_ACTIVATION as u16, &[0x03]);
        assert_eq!(e.sync0(), Some((t1 + 100_000_000, 1_000_000)));
    }

    fn al(e: &mut Esc, req: u16) -> (u16, u16) {
        fpwr(e, REG_AL_CONTROL as u16, &req.to_le_bytes());
        let s = fprd(e, REG_AL_STATUS as u16, 6);
        (
            u16::from_le_bytes([s[0], s[1]]),
            u16::from_le_bytes([s[4], s[5]]),
        )
    }

    fn sm(e: &mut Esc, n: u16, start: u16, len: u16, control: u8) {
        let mut b = start.to_le_bytes().to_vec();
        b.extend_from_slice(&len.to_le_bytes());
        b.extend_from_slice(&[control, 0, 1, 0]);
        fpwr(e, REG_SM as u16 + 8 * n, &b);
    }

    fn configured() -> Esc {
        let mut e = drive();
        let mut addr = [0u8, 0, REG_STATION as u8, 0];
        assert_eq!(e.datagram(Command::Apwr, &mut addr, &mut [0x01, 0x10]), 1);
        assert_eq!(e.station_address(), 0x1001);
        e
    }

    /// In PRE-OP with its mailbox sync managers set, as a MainDevice leaves it.
    fn in_pre_op() -> Esc {
        let mut e = configured();
        sm(&mut e, 0, sii::MBX_OUT, sii::MBX_LEN, 0x26);
        sm(&mut e, 1, sii::MBX_IN, sii::MBX_LEN, 0x22);
        al(&mut e, 2);
        e
    }

    /// In PRE-OP with its process-data sync managers set too.
    fn with_process_data() -> Esc {
        let mut e = in_pre_op();
        sm(&mut e, 2, sii::PD_OUT, 6, 0x64);
        sm(&mut e, 3, sii::PD_IN, 12, 0x20);
        e
    }

    #[test]
    fn auto_increment_addresses_the_first_and_advances_the_position() {
        let mut e = drive();
        let mut addr = [0xFFu8, 0xFF, 0x00, 0x00]; // position −1: not this one
        let mut d = vec![0u8; 2];
        assert_eq!(e.datagram(Command::Aprd, &mut addr, &mut d), 0);
        assert_eq!(&addr[0..2], &[0, 0]);
        assert_eq!(e.datagram(Command::Aprd, &mut addr, &mut d), 1);
        assert_eq!(d, vec![0xE0, 1]);
        assert_eq!(&addr[0..2], &[1, 0]);
    }

    #[test]
    fn the_sii_reads_identity_through_the_eeprom_registers() {
        let mut e = configured();
        fpwr(
            &mut e,
            REG_SII_CONTROL as u16,
            &[0x00, 0x01, 0x08, 0x00, 0x00, 0x00],
        );
        let ctl = fprd(&mut e, REG_SII_CONTROL as u16, 2);
        assert_eq!(ctl[1] & 0x81, 0, "done, not busy");
        assert_eq!(ctl[0] & 0x40, 0x40, "8-byte reads");
        let d = fprd(&mut e, REG_SII_DATA as u16, 8);
        assert_eq!(
            u32::from_le_bytes(d[0..4].try_into().unwrap()),
            devices::VENDOR
        );
        assert_eq!(
            u32::from_le_bytes(d[4..8].try_into().unwrap()),
            devices::DRIVE_PRODUCT
        );
    }

    #[test]
    fn the_al_state_machine_checks_each_step_and_names_its_refusals() {
        let mut e = configured();
        assert_eq!(
            al(&mut e, 2),
            (0x11, AL_INVALID_MAILBOX),
            "no mailbox sync managers yet"
        );
        assert_eq!(al(&mut e, 0x11), (0x01, 0), "acknowledged");
        sm(&mut e, 0, sii::MBX_OUT, sii::MBX_LEN, 0x26);
        sm(&mut e, 1, sii::MBX_IN, sii::MBX_LEN, 0x22);
        assert_eq!(al(&mut e, 2), (0x02, 0));
        assert_eq!(
            al(&mut e, 8),
            (0x12, AL_INVALID_STATE_CHANGE),
            "PRE-OP to OP skips SAFE-OP"
        );
        al(&mut e, 0x12);
        sm(&mut e, 2, sii::PD_OUT, 5, 0x64);
        sm(&mut e, 3, sii::PD_IN, 12, 0x20);
        assert_eq!(
            al(&mut e, 4),
            (0x12, AL_INVALID_OUTPUTS),
            "6 output bytes are mapped, not 5"
        );
        al(&mut e, 0x12);
        sm(&mut e, 2, sii::PD_OUT, 6, 0x64);
        assert_eq!(al(&mut e, 4), (0x04, 0));
        assert_eq!(al(&mut e, 8), (0x08, 0));
        assert_eq!(al(&mut e, 1), (0x01, 0), "down to INIT at once");
    }

    #[test]
    fn an_sdo_upload_through_the_mailbox_answers_in_the_read_mailbox() {
        let mut e = in_pre_op();
        let mut m = vec![0u8; sii::MBX_LEN as usize];
        m[0..2].copy_from_slice(&10u16.to_le_bytes());
        m[5] = 0x03 | 0x20; // CoE, counter 2
        m[6..8].copy_from_slice(&(2u16 << 12).to_le_bytes());
        m[8] = 0x40;
        m[9..11].copy_from_slice(&0x1018u16.to_le_bytes());
        m[11] = 2;
        assert_eq!(fpwr(&mut e, sii::MBX_OUT, &m), 1);
        assert_eq!(
            fprd(&mut e, REG_SM as u16 + 8 + 5, 1)[0] & 0x08,
            0x08,
            "read mailbox full"
        );
        let r = fprd(&mut e, sii::MBX_IN, sii::MBX_LEN as usize);
        assert_eq!(r[5], 0x23, "CoE with the request's counter");
        assert_eq!(u16::from_le_bytes([r[6], r[7]]) >> 12, 3, "SDO response");
        assert_eq!(
            u32::from_le_bytes(r[12..16].try_into().unwrap()),
            devices::DRIVE_PRODUCT
        );
        assert_eq!(
            fprd(&mut e, REG_SM as u16 + 8 + 5, 1)[0] & 0x08,
            0,
            "emptied by the read"
        );
        // read again while empty: not counted, the answer not handed out twice
        let mut addr = [0u8; 4];
        addr[0..2].copy_from_slice(&e.station_address().to_le_bytes());
        addr[2..4].copy_from_slice(&sii::MBX_IN.to_le_bytes());
        let mut again = vec![0u8; sii::MBX_LEN as usize];
        assert_eq!(e.datagram(Command::Fprd, &mut addr, &mut again), 0);
        assert!(again.iter().all(|b| *b == 0));
    }

    #[test]
    fn an_emergency_reaches_the_read_mailbox_once_and_waits_there_until_read() {
        let mut e = in_pre_op();
        assert!(e.emergency(0x2310, 0x03, [1, 2, 3, 4, 5]));
        assert!(
            !e.emergency(0x3210, 0x01, [0; 5]),
            "the first is still unread"
        );
        let r = fprd(&mut e, sii::MBX_IN, sii::MBX_LEN as usize);
        assert_eq!(
            (u16::from_le_bytes([r[0], r[1]]), r[5] & 0x0F),
            (10, 3),
            "10 bytes of CoE"
        );
        assert_eq!(
            u16::from_le_bytes([r[6], r[7]]) >> 12,
            1,
            "service 1: emergency"
        );
        assert_eq!(u16::from_le_bytes([r[8], r[9]]), 0x2310);
        assert_eq!((r[10], &r[11..16]), (0x03, &[1u8, 2, 3, 4, 5][..]));
        assert!(e.emergency(0x3210, 0x01, [0; 5]), "read: room for the next");
    }

    #[test]
    fn inputs_never_land_on_the_registers_once_a_maindevice_has_reset_the_sync_managers() {
        let mut e = with_process_data();
        assert_eq!(al(&mut e, 4), (0x04, 0));
        e.dict.set_u32(devices::STATUSWORD, 0, 0xBEEF);
        e.pack_inputs();
        assert_eq!(fprd(&mut e, sii::PD_IN, 2), [0xEF, 0xBE]);
        // the next MainDevice's start-up clears every sync manager (start 0, length 0, off)
        let before = fprd(&mut e, 0x0000, 16);
        fpwr(&mut e, REG_SM as u16 + 16, &[0u8; 16]);
        e.pack_inputs();
        e.unpack_outputs();
        assert_eq!(
            fprd(&mut e, 0x0000, 16),
            before,
            "ESC type, revision, build, FMMU/SM counts"
        );
    }

    #[test]
    fn logical_read_write_moves_process_data_through_the_fmmus_with_working_counter_three() {
        let mut e = with_process_data();
        let fmmu = |la: u32, len: u16, phys: u16, ty: u8| {
            let mut b = la.to_le_bytes().to_vec();
            b.extend_from_slice(&len.to_le_bytes());
            b.extend_from_slice(&[0, 7]);
            b.extend_from_slice(&phys.to_le_bytes());
            b.extend_from_slice(&[0, ty, 1, 0, 0, 0]);
            b
        };
        fpwr(&mut e, REG_FMMU as u16, &fmmu(0x100, 6, sii::PD_OUT, 2));
        fpwr(
            &mut e,
            REG_FMMU as u16 + 16,
            &fmmu(0x106, 12, sii::PD_IN, 1),
        );
        let mut addr = 0x100u32.to_le_bytes();
        let mut d = vec![0u8; 18];
        d[0..6].copy_from_slice(&[0x0F, 0, 0x10, 0x27, 0, 0]);
        assert_eq!(
            e.datagram(Command::Lrw, &mut addr, &mut d),
            0,
            "no process data before SAFE-OP"
        );
        assert_eq!(al(&mut e, 4), (0x04, 0));
        e.pack_inputs();
        assert_eq!(e.datagram(Command::Lrw, &mut addr, &mut d), 3);
        assert!(e.outputs_event);
        e.unpack_outputs();
        assert_eq!(e.dict.u32(devices::CONTROLWORD, 0), Some(0x0F));
        assert_eq!(e.dict.u32(devices::TARGET_VELOCITY, 0), Some(10_000));
    }
}
