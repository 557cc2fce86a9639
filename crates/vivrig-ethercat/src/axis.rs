//! A drive stepped by hand, one exchange at a time on the thread that owns the bus, before a
//! run's bus thread takes it (homing) or in place of one (`vivrig bus commission`): the
//! controlword, the target and the mode out where its mapping puts them, the statusword,
//! position, velocity and error code back.

use std::time::{Duration, Instant};

use futures_lite::future::block_on;
use vivrig_core::cia402;

use crate::mapping::DriveLayout;
use crate::master::{with_group, OpGroup};

/// Exchanges in a row with a wrong working counter before the axis gives up.
const BAD_WKC_LIMIT: u32 = 3;

pub(crate) struct Axis<'a> {
    pub md: &'static ethercrab::MainDevice<'static>,
    pub group: &'a OpGroup,
    pub position: usize,
    pub layout: &'a DriveLayout,
    /// The mode written where the drive maps 0x6060 (a mapped mode overrides an SDO's).
    pub mode: i8,
    pub cw: u16,
    pub target: i32,
    pub status: u16,
    pub actual: i32,
    pub velocity: Option<i32>,
    pub error_code: u16,
    /// The mode in force, where the drive maps 0x6061 into its inputs.
    pub mode_display: Option<i8>,
    pub cycles: u64,
    /// The drive's emergency messages, timed from the axis's first exchange.
    pub emergencies: Vec<crate::emcy::Emergency>,
    mailbox: Option<(u16, u16)>,
    /// What each exchange's working counter must be (each SubDevice: 2 for its outputs, 1
    /// for its inputs), and how many in a row it was not.
    expected_wkc: u16,
    bad_wkc: u32,
    started: Instant,
    next: Instant,
    period: Duration,
}

impl<'a> Axis<'a> {
    pub fn new(
        md: &'static ethercrab::MainDevice<'static>,
        group: &'a OpGroup,
        position: usize,
        layout: &'a DriveLayout,
        mode: i8,
        period: f64,
    ) -> Self {
        Axis {
            md,
            group,
            position,
            layout,
            mode,
            cw: 0,
            target: 0,
            status: 0,
            actual: 0,
            velocity: None,
            error_code: 0,
            mode_display: None,
            cycles: 0,
            emergencies: Vec::new(),
            mailbox: crate::emcy::mailbox(md, group, position),
            expected_wkc: crate::master::expected_wkc(md, group),
            bad_wkc: 0,
            started: Instant::now(),
            next: Instant::now(),
            period: Duration::from_secs_f64(period),
        }
    }

    /// One exchange on the cycle's absolute deadline.
    pub fn cycle(&mut self) -> Result<(), String> {
        let now = Instant::now();
        if self.next > now {
            std::thread::sleep(self.next - now);
        }
        self.next += self.period;
        let l = self.layout;
        let (md, position) = (self.md, self.position);
        let (cw, target, mode) = (self.cw, self.target, self.mode);
        let inputs = with_group!(self.group, g => {
            {
                let d = g.subdevice(md, position).map_err(|e| e.to_string())?;
                let mut o = d.outputs_raw_mut();
                o[l.controlword..l.controlword + 2].copy_from_slice(&cw.to_le_bytes());
                o[l.target..l.target + 4].copy_from_slice(&target.to_le_bytes());
                if let Some(m) = l.mode {
                    o[m] = mode as u8;
                }
            }
            let wkc = block_on(g.tx_rx(md))
                .map_err(|e| format!("exchanging process data: {e}"))?
                .working_counter;
            if wkc != self.expected_wkc {
                // inputs a SubDevice did not write are stale: not taken
                self.bad_wkc += 1;
                if self.bad_wkc > BAD_WKC_LIMIT {
                    return Err(format!(
                        "the working counter is {wkc} where {} is expected, {} exchanges in a \
                         row: a SubDevice is not exchanging its process data",
                        self.expected_wkc, self.bad_wkc
                    ));
                }
                return Ok(());
            }
            self.bad_wkc = 0;
            let d = g.subdevice(md, position).map_err(|e| e.to_string())?;
            let i = d.inputs_raw();
            let u16_at = |a: usize| u16::from_le_bytes([i[a], i[a + 1]]);
            let i32_at = |a: usize| i32::from_le_bytes([i[a], i[a + 1], i[a + 2], i[a + 3]]);
            let shown = l.mode_display.map(|a| i[a] as i8);
            (u16_at(l.statusword), i32_at(l.position), l.velocity.map(i32_at), l.error_code.map_or(0, u16_at), shown)
        });
        (
            self.status,
            self.actual,
            self.velocity,
            self.error_code,
            self.mode_display,
        ) = inputs;
        self.cycles += 1;
        if let Some(mbx) = self.mailbox {
            if self
                .cycles
                .is_multiple_of(u64::from(crate::emcy::POLL_EXCHANGES))
                && self.emergencies.len() < crate::emcy::KEPT
            {
                let t_s = self.started.elapsed().as_secs_f64();
                let e = crate::emcy::take(self.md, self.group, self.position, mbx, t_s);
                self.emergencies.extend(e);
            }
        }
        Ok(())
    }

    /// Cycle with controlword `cw` until the statusword shows `want` under 0x6F, or 2 s pass.
    pub fn command_until(&mut self, cw: u16, want: u16, what: &str) -> Result<(), String> {
        self.cw = cw;
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(2) {
            self.cycle()?;
            if self.status & 0x6F == want {
                return Ok(());
            }
        }
        Err(format!(
            "the drive did not reach {what}: statusword {:#06x}, error code {:#06x} ({})",
            self.status,
            self.error_code,
            cia402::error_code_meaning(self.error_code)
        ))
    }

    /// Cycle until the drive's inputs show mode `want` in force (a drive whose mode check
    /// was deferred to OP), or time out naming what it shows.
    pub fn await_mode(&mut self, want: i8) -> Result<(), String> {
        let t0 = Instant::now();
        while t0.elapsed() < crate::master::DEFERRED_MODE_TIMEOUT {
            self.cycle()?;
            if self.mode_display == Some(want) {
                return Ok(());
            }
        }
        let shown = self.mode_display.unwrap_or(0);
        Err(format!(
            "backend.drive: asked for {} (mode {want}); in OP the drive's inputs still show {} \
             (mode {shown}) in 0x6061",
            crate::mapping::mode_name(want),
            crate::mapping::mode_name(shown)
        ))
    }

    /// Out of a fault if it is in one, then to "switched on".
    pub fn switch_on(&mut self) -> Result<(), String> {
        for _ in 0..20 {
            self.cycle()?;
        }
        if self.status & cia402::SW_FAULT != 0 {
            self.command_until(0x0080, 0x40, "switch on disabled after a fault reset")?;
        }
        self.command_until(0x0006, 0x21, "ready to switch on")?;
        self.command_until(0x0007, 0x23, "switched on")
    }
}
