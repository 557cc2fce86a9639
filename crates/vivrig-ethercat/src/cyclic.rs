//! The bus in the run loop: a thread of its own does each process-data exchange, so the loop
//! never waits on the network.
//!
//! Each tick the loop's `write` stores the drive's controlword and target velocity in one
//! atomic word and wakes the bus thread, which sends them in a frame and publishes what came
//! back through a sequence lock. The next tick's `read` takes the latest inputs without
//! waiting: a frame that is late shows as stale inputs (the supervisor counts those), not as
//! a late loop. So the bus adds one control period to the loop's delay (the rig file's
//! `loop.delay_s` includes it), and a network that stalls costs inputs, not deadlines.
//!
//! Nothing here allocates or locks in the loop: atomics, a futex wake (`Thread::unpark`),
//! and a copy of 29 bytes.

use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, AtomicU8, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use ethercrab::MainDevice;
use futures_lite::future::block_on;
use vivrig_core::channels::Sensors;
use vivrig_core::cia402::{AI_ERROR, AI_TOGGLE, SW_FAULT};
use vivrig_core::config::ethercat::DriveMode;
use vivrig_core::config::EthercatConfig;
use vivrig_core::hardware::{BusCounters, FaultKind, Hardware, HardwareFault};
use vivrig_core::timing::Histogram;
use vivrig_core::{Axes, Error};

use crate::mapping::{AnalogLayout, DriveLayout};
use crate::master::{bring_up, with_group, BringUp, BusConfig, DcState, OpGroup, Up};

/// The inputs as the bus thread publishes them, whatever the devices' own layouts: the
/// drive's statusword, position, velocity and error code (12 bytes), then each analog
/// channel's status word and value (4 × 4 bytes), then the drive's mode display (0 where it
/// does not map 0x6061).
const DRIVE_IN: usize = 12;
const ANALOG_IN: usize = 16;
const MODE_AT: usize = DRIVE_IN + ANALOG_IN;
const WORDS: usize = (MODE_AT + 1).div_ceil(8);

/// Why the bus thread stopped trusting the bus, as a code the loop maps to its reason.
const FAULT_NONE: u8 = 0;
const FAULT_WKC: u8 = 1;
const FAULT_LOST: u8 = 2;
const FAULT_NOT_OP: u8 = 3;

fn fault_reason(code: u8) -> Option<HardwareFault> {
    match code {
        FAULT_WKC => Some(HardwareFault::new(FaultKind::WorkingCounter)),
        FAULT_LOST => Some(HardwareFault::new(FaultKind::LostLink)),
        FAULT_NOT_OP => Some(HardwareFault::new(FaultKind::LeftOp)),
        _ => None,
    }
}

/// What the loop and the bus thread share.
struct Shared {
    /// Controlword (low 16 bits) and target velocity (next 32) for the next frame.
    outputs: AtomicU64,
    /// Exchanges asked for since the bus thread last looked.
    requests: AtomicU32,
    stop: AtomicBool,
    /// Sequence lock over `inputs`: odd while the bus thread writes them.
    seq: AtomicU64,
    inputs: [AtomicU64; WORDS],
    /// Frames that came back with the right working counter; the loop's freshness.
    good_frames: AtomicU64,
    /// Exchanges finished, well or not.
    exchanges: AtomicU64,
    /// In lockstep, the loop's thread, woken when its exchange is done.
    waiter: std::sync::OnceLock<std::thread::Thread>,
    fault: AtomicU8,
    stats: Mutex<BusStats>,
    /// Frames sent, frames lost, working-counter errors, emergency messages: atomics, so that
    /// the loop reads them for the live view without the lock.
    counters: [AtomicU64; 4],
    /// The last emergency's error code; `NO_EMERGENCY` before the first.
    last_emergency: AtomicU32,
    /// When the drive reached "operation enabled": an emergency's time is counted from there.
    enabled_at: std::sync::OnceLock<Instant>,
}

const NO_EMERGENCY: u32 = u32::MAX;
#[derive(Clone, Debug, Default)]
struct BusStats {
    /// Exchanges the loop asked for while one was still under way: sent late, as one.
    coalesced: u64,
    round_trip: Histogram,
    /// With SYNC0 running: how long after its pulse each frame reached the reference clock.
    after_sync0: Histogram,
    emergencies: Vec<crate::emcy::Emergency>,
}

impl Shared {
    fn publish(&self, bytes: &[u8; WORDS * 8]) {
        let s = self.seq.load(Ordering::Relaxed);
        self.seq.store(s + 1, Ordering::Relaxed);
        std::sync::atomic::fence(Ordering::Release);
        for (w, chunk) in self.inputs.iter().zip(bytes.chunks_exact(8)) {
            w.store(
                u64::from_le_bytes(chunk.try_into().expect("8 bytes")),
                Ordering::Relaxed,
            );
        }
        self.seq.store(s + 2, Ordering::Release);
    }

    /// The inputs as the bus thread last published them, or `None` if it is writing them
    /// right now (the loop never waits for it: it takes them on the next tick).
    fn snapshot(&self) -> Option<[u8; WORDS * 8]> {
        let mut out = [0u8; WORDS * 8];
        let s0 = self.seq.load(Ordering::Acquire);
        if s0 % 2 == 1 {
            return None;
        }
        for (chunk, w) in out.chunks_exact_mut(8).zip(&self.inputs) {
            chunk.copy_from_slice(&w.load(Ordering::Relaxed).to_le_bytes());
        }
        std::sync::atomic::fence(Ordering::Acquire);
        (self.seq.load(Ordering::Relaxed) == s0).then_some(out)
    }
}

/// The bus thread: waits for the loop's signal, exchanges, publishes; on stop, takes the
/// bus back to INIT.
/// The drive's and the terminal's inputs, from where their mappings put them, into the
/// published order.
fn gather(drive: &[u8], analog: &[u8], dl: &DriveLayout, al: &AnalogLayout, buf: &mut [u8]) {
    let take = |from: &[u8], at: usize, n: usize, to: &mut [u8]| {
        to[..n].copy_from_slice(&from[at..at + n]);
    };
    take(drive, dl.statusword, 2, &mut buf[0..]);
    take(drive, dl.position, 4, &mut buf[2..]);
    match dl.velocity {
        Some(at) => take(drive, at, 4, &mut buf[6..]),
        None => buf[6..10].fill(0),
    }
    match dl.error_code {
        Some(at) => take(drive, at, 2, &mut buf[10..]),
        None => buf[10..12].fill(0), // a fault then reads without its code
    }
    for (ch, &(status, value)) in al.channels.iter().enumerate() {
        let to = &mut buf[DRIVE_IN + 4 * ch..];
        take(analog, status, 2, to);
        take(analog, value, 2, &mut to[2..]);
    }
    buf[MODE_AT] = dl.mode_display.map_or(0, |a| drive[a]);
}

/// An emergency message waiting in the drive's read mailbox, taken and kept.
fn take_emergency(
    md: &'static MainDevice<'static>,
    group: &OpGroup,
    position: usize,
    mbx: (u16, u16),
    sh: &Shared,
) {
    let now = Instant::now();
    let t_s = sh.enabled_at.get().map_or(0.0, |t0| {
        if now >= *t0 {
            now.duration_since(*t0).as_secs_f64()
        } else {
            -t0.duration_since(now).as_secs_f64()
        }
    });
    let Some(e) = crate::emcy::take(md, group, position, mbx, t_s) else {
        return;
    };
    sh.counters[3].fetch_add(1, Ordering::Relaxed);
    sh.last_emergency
        .store(u32::from(e.number), Ordering::Release);
    if let Ok(mut st) = sh.stats.lock() {
        if st.emergencies.len() < crate::emcy::KEPT {
            st.emergencies.push(e);
        }
    }
}

fn bus_thread(
    md: &'static MainDevice<'static>,
    group: OpGroup,
    (dl, al): (DriveLayout, AnalogLayout),
    cfg: BusConfig,
    expected_wkc: u16,
    sh: Arc<Shared>,
) {
    let mut bad = 0u32;
    let mut buf = [0u8; WORDS * 8];
    let mailbox = crate::emcy::mailbox(md, &group, cfg.drive.position);
    let mut since_poll = 0u32;
    let run_mode = crate::master::mode_number(cfg.mode);
    // after a homing the drive's watchdog is set at the run's first exchange (master.rs)
    let mut watchdog_pending = cfg.homing.is_some();
    while !sh.stop.load(Ordering::Acquire) {
        let n = sh.requests.swap(0, Ordering::AcqRel);
        if n == 0 {
            std::thread::park_timeout(Duration::from_millis(50));
            continue;
        }
        let out = sh.outputs.load(Ordering::Acquire);
        with_group!(&group, g => {
            if let Ok(d) = g.subdevice(md, cfg.drive.position) {
                let mut o = d.outputs_raw_mut();
                if o.len() >= dl.out_bytes {
                    let (cw, tv) = (dl.controlword, dl.target);
                    o[cw..cw + 2].copy_from_slice(&(out as u16).to_le_bytes());
                    o[tv..tv + 4].copy_from_slice(&((out >> 16) as u32).to_le_bytes());
                    if let Some(m) = dl.mode {
                        // a mapped 0x6060 overrides the SDO that set it: the run's mode in
                        // every cycle
                        o[m] = run_mode as u8;
                    }
                }
            }
        });
        let t0 = Instant::now();
        // with SYNC0, the exchange carries the reference clock's time to the others (drift
        // compensation in every frame) and says where in the cycle the frame arrived
        let r = match &group {
            OpGroup::Plain(g) => {
                block_on(g.tx_rx(md)).map(|r| (r.working_counter, r.all_op(), None))
            }
            OpGroup::Synced(g) => block_on(g.tx_rx_dc(md)).map(|r| {
                (
                    r.working_counter,
                    r.all_op(),
                    Some(r.extra.cycle_start_offset),
                )
            }),
        };
        let rtt = t0.elapsed().as_secs_f64();
        // set just after an exchange has fed it, so that it counts from now, not from the
        // homing's last exchange (an ESC's watchdog runs from its last process-data write)
        if std::mem::take(&mut watchdog_pending) {
            let wd = crate::master::watchdog_counts(cfg.watchdog);
            with_group!(&group, g => {
                if let Ok(d) = g.subdevice(md, cfg.drive.position) {
                    if block_on(d.register_write(crate::master::WATCHDOG_REGISTER, wd)).is_err() {
                        let _ = sh.fault.compare_exchange(
                            FAULT_NONE, FAULT_LOST, Ordering::AcqRel, Ordering::Acquire,
                        );
                    }
                }
            });
        }
        let mut fault = FAULT_NONE;
        let ok = match r {
            Ok((wkc, all_op, after_sync0)) => {
                let wkc_ok = wkc == expected_wkc;
                if !all_op {
                    fault = FAULT_NOT_OP;
                }
                if wkc_ok {
                    with_group!(&group, g => {
                        if let (Ok(d), Ok(a)) = (
                            g.subdevice(md, cfg.drive.position),
                            g.subdevice(md, cfg.analog.position),
                        ) {
                            gather(&d.inputs_raw(), &a.inputs_raw(), &dl, &al, &mut buf);
                            sh.publish(&buf);
                            sh.good_frames.fetch_add(1, Ordering::AcqRel);
                        }
                    });
                }
                if let Ok(mut st) = sh.stats.lock() {
                    st.coalesced += u64::from(n - 1);
                    st.round_trip.record(rtt);
                    if let Some(off) = after_sync0 {
                        st.after_sync0.record(off.as_secs_f64());
                    }
                }
                sh.counters[0].fetch_add(1, Ordering::Relaxed);
                sh.counters[2].fetch_add(u64::from(!wkc_ok), Ordering::Relaxed);
                if wkc_ok {
                    Ok(())
                } else {
                    Err(FAULT_WKC)
                }
            }
            Err(_) => {
                sh.counters[0].fetch_add(1, Ordering::Relaxed);
                sh.counters[1].fetch_add(1, Ordering::Relaxed);
                Err(FAULT_LOST)
            }
        };
        bad = if ok.is_ok() { 0 } else { bad + 1 };
        if let Err(code) = ok {
            if bad >= cfg.wkc_limit && fault == FAULT_NONE {
                fault = code;
            }
        }
        if fault != FAULT_NONE {
            let _ =
                sh.fault
                    .compare_exchange(FAULT_NONE, fault, Ordering::AcqRel, Ordering::Acquire);
        }
        sh.exchanges.fetch_add(1, Ordering::AcqRel);
        if let Some(t) = sh.waiter.get() {
            t.unpark();
        }
        // between exchanges, after the loop has its inputs: a look at the drive's mailbox
        since_poll += 1;
        if let (Some(mbx), true) = (mailbox, since_poll >= crate::emcy::POLL_EXCHANGES) {
            since_poll = 0;
            take_emergency(md, &group, cfg.drive.position, mbx, &sh);
        }
    }
    let _ = block_on(async move {
        with_group!(group, g => {
            let g = g.into_safe_op(md).await?;
            let g = g.into_pre_op(md).await?;
            g.into_init(md).await.map(|_| ())
        })
    });
}

/// The bus once it is up: its thread and what it shares with the loop.
struct Link {
    dc: DcState,
    bring_up: BringUp,
    sh: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
    waker: std::thread::Thread,
}

pub struct EthercatBackend {
    cfg: BusConfig,
    /// None until `configure` brings the bus up.
    link: Option<Link>,
    last_good: u64,
    seq: u64,
    toggles: u16,
    status: u16,
    position: i32,
    error_code: u16,
    analog: [(u16, i16); 4],
    controlword: u16,
    /// The mode the drive's inputs show (0x6061), where it maps it.
    mode_display: i8,
    /// The velocity command in the drive's velocity units.
    target: i32,
    /// In CSP, the target position [position units]: the velocity commands integrated, from
    /// where the drive stood when it was enabled.
    target_position: f64,
    fault: Option<HardwareFault>,
    /// Where the drive should be: the commands sent, integrated in time (the drive's time
    /// passes with the wall clock's, as the loop's does).
    y_integrated: f64,
    /// `y_integrated` of the last ticks, newest at `head`: the position the drive should
    /// show now is the one commanded `cfg.delay` ago. Sized at construction, never grown.
    y_history: Vec<f64>,
    head: usize,
    /// `cfg.delay` in ticks: whole ticks and the fraction of one more.
    delay_whole: usize,
    delay_frac: f64,
    /// Inputs came back since the last tick: the only ticks a following error can be judged on.
    fresh: bool,
}

/// Ticks of zero velocity between the end-of-run ramp and the drive's shutdown.
const END_HOLD_TICKS: u32 = 20;

impl EthercatBackend {
    /// The rig's bus as `rig` describes it, for a loop at `period` on a thread at `priority`;
    /// nothing is sent until `configure`.
    pub fn new(rig: EthercatConfig, period: f64, priority: i32) -> Self {
        let cfg = BusConfig {
            rig,
            period,
            priority,
        };
        // at most 1 s of history is kept
        let delay = (cfg.delay / cfg.period).clamp(0.0, 1.0 / cfg.period);
        let (delay_whole, delay_frac) = (delay.floor() as usize, delay.fract());
        EthercatBackend {
            link: None,
            last_good: 0,
            seq: 0,
            toggles: 0,
            status: 0,
            position: 0,
            error_code: 0,
            analog: [(0, 0); 4],
            controlword: 0,
            mode_display: 0,
            target: 0,
            target_position: 0.0,
            fault: None,
            y_integrated: 0.0,
            y_history: vec![0.0; delay_whole + 2],
            head: 0,
            delay_whole,
            delay_frac,
            cfg,
            fresh: false,
        }
    }

    fn link(&self) -> &Link {
        self.link
            .as_ref()
            .expect("the bus is up (configure) before it is used")
    }

    /// Ask for one exchange with the outputs as they stand.
    /// Ask for one exchange with the outputs as they stand. In CSP each exchange carries the
    /// target position one period of the velocity command on: the drive's cycle follows its
    /// target's steps as it would the velocity itself.
    fn request(&mut self) {
        let sc = &self.cfg.scaling;
        let target = match self.cfg.mode {
            DriveMode::Csv => self.target,
            DriveMode::Csp => {
                self.target_position += f64::from(self.target)
                    / sc.velocity_counts_per_metre_per_second
                    * self.cfg.period
                    * sc.counts_per_metre;
                self.target_position.round() as i32
            }
        };
        let l = self.link();
        let word = u64::from(self.controlword) | (u64::from(target as u32) << 16);
        l.sh.outputs.store(word, Ordering::Release);
        l.sh.requests.fetch_add(1, Ordering::AcqRel);
        l.waker.unpark();
    }

    /// Take the latest inputs if a frame brought new ones since the last look.
    fn take_inputs(&mut self) {
        let sh = self.link().sh.clone();
        if let Some(why) = fault_reason(sh.fault.load(Ordering::Acquire)) {
            self.fault.get_or_insert(why);
        }
        let good = sh.good_frames.load(Ordering::Acquire);
        if good == self.last_good {
            return;
        }
        let Some(b) = sh.snapshot() else { return };
        self.last_good = good;
        self.fresh = true;
        self.status = u16::from_le_bytes([b[0], b[1]]);
        self.position = i32::from_le_bytes([b[2], b[3], b[4], b[5]]);
        self.error_code = u16::from_le_bytes([b[10], b[11]]);
        self.mode_display = b[MODE_AT] as i8;
        let a = &b[DRIVE_IN..];
        let mut toggles = 0u16;
        for ch in 0..4 {
            let st = u16::from_le_bytes([a[4 * ch], a[4 * ch + 1]]);
            self.analog[ch] = (st, i16::from_le_bytes([a[4 * ch + 2], a[4 * ch + 3]]));
            if st & AI_TOGGLE != 0 {
                toggles |= 1 << ch;
            }
            if st & AI_ERROR != 0 {
                self.fault.get_or_insert(HardwareFault::with_code(
                    FaultKind::AnalogInput,
                    ch as u32 + 1,
                ));
            }
        }
        // a fresh conversion flips every channel's toggle bit: unchanged bits are stale data,
        // which the supervisor counts through `seq`
        if toggles != self.toggles || self.seq == 0 {
            self.seq += 1;
        }
        self.toggles = toggles;
        if self.status & SW_FAULT != 0 {
            let code = u32::from(self.error_code);
            self.fault.get_or_insert(if code != 0 {
                HardwareFault::with_code(FaultKind::Drive, code)
            } else {
                HardwareFault::new(FaultKind::Drive)
            });
        }
    }

    fn y(&self) -> f64 {
        f64::from(self.position) / self.cfg.scaling.counts_per_metre
    }

    /// Step the drive's device control with `cw` until its statusword shows `want` under
    /// mask 0x6F, or time out (before the run: this may sleep).
    fn command_until(&mut self, cw: u16, want: u16, what: &str) -> Result<(), Error> {
        let t0 = Instant::now();
        self.controlword = cw;
        while t0.elapsed() < Duration::from_secs(2) {
            self.request();
            std::thread::sleep(Duration::from_secs_f64(self.cfg.period));
            self.take_inputs();
            if self.last_good > 0 && self.status & 0x6F == want {
                return Ok(());
            }
        }
        Err(Error::bus(
            "enabling the drive",
            format!(
                "the drive did not reach {what}: statusword {:#06x}, error code {:#06x}",
                self.status, self.error_code
            ),
        ))
    }

    /// Exchange until the drive's inputs show the run's mode in force: a drive that showed
    /// it only once its process data ran (`BringUp::mode_deferred`).
    fn await_mode(&mut self) -> Result<(), Error> {
        let want = crate::master::mode_number(self.cfg.mode);
        let t0 = Instant::now();
        while t0.elapsed() < crate::master::DEFERRED_MODE_TIMEOUT {
            self.request();
            std::thread::sleep(Duration::from_secs_f64(self.cfg.period));
            self.take_inputs();
            if self.mode_display == want {
                return Ok(());
            }
        }
        Err(Error::bus(
            "enabling the drive",
            format!(
                "asked for {} (mode {want}); the drive's inputs still show {} (mode {}) in 0x6061",
                crate::mapping::mode_name(want),
                crate::mapping::mode_name(self.mode_display),
                self.mode_display
            ),
        ))
    }

    fn stop_thread(&mut self) {
        if let Some(l) = &mut self.link {
            l.sh.stop.store(true, Ordering::Release);
            l.waker.unpark();
            if let Some(t) = l.thread.take() {
                let _ = t.join();
            }
        }
    }
}

impl Drop for EthercatBackend {
    fn drop(&mut self) {
        self.stop_thread();
    }
}

impl Hardware for EthercatBackend {
    /// Bring the bus to OP (`master::bring_up`) and start its thread. No process data flow
    /// until `activate`: the drive's watchdog starts with the first exchange.
    fn configure(&mut self) -> Result<(), Error> {
        let Up {
            md,
            group,
            expected_wkc,
            dc,
            drive,
            analog,
            log,
        } = bring_up(&mut self.cfg).map_err(|e| Error::bus("EtherCAT", e))?;
        let sh = Arc::new(Shared {
            outputs: AtomicU64::new(0),
            requests: AtomicU32::new(0),
            stop: AtomicBool::new(false),
            seq: AtomicU64::new(0),
            inputs: Default::default(),
            good_frames: AtomicU64::new(0),
            exchanges: AtomicU64::new(0),
            waiter: std::sync::OnceLock::new(),
            fault: AtomicU8::new(FAULT_NONE),
            stats: Mutex::new(BusStats::default()),
            counters: Default::default(),
            last_emergency: AtomicU32::new(NO_EMERGENCY),
            enabled_at: std::sync::OnceLock::new(),
        });
        let (sh2, cfg2) = (sh.clone(), self.cfg.clone());
        let thread = std::thread::Builder::new()
            .name("vivrig-ethercat-cycle".into())
            .spawn(move || {
                if cfg2.priority > 0 {
                    crate::rt::raise_priority(
                        (cfg2.priority + crate::master::CYCLE_ABOVE_LOOP).min(98),
                    );
                }
                bus_thread(md, group, (drive, analog), cfg2, expected_wkc, sh2)
            })
            .map_err(|e| Error::io("starting the EtherCAT cycle thread", e))?;
        self.link = Some(Link {
            dc,
            bring_up: log,
            waker: thread.thread().clone(),
            thread: Some(thread),
            sh,
        });
        Ok(())
    }

    fn activate(&mut self) -> Result<(), Error> {
        self.target = 0;
        self.controlword = 0;
        let t0 = Instant::now();
        while self.last_good == 0 && t0.elapsed() < Duration::from_secs(2) {
            self.request();
            std::thread::sleep(Duration::from_secs_f64(self.cfg.period));
            self.take_inputs();
        }
        if self.last_good == 0 {
            return Err(Error::bus(
                "enabling the drive",
                "no process data came back from the bus",
            ));
        }
        if self.link().bring_up.mode_deferred {
            self.await_mode()?;
        }
        if self.status & SW_FAULT != 0 {
            self.command_until(0x0080, 0x40, "switch on disabled after a fault reset")?;
        }
        self.command_until(0x0006, 0x21, "ready to switch on")?;
        self.command_until(0x0007, 0x23, "switched on")?;
        // in CSP the drive takes the target as it is enabled: where it stands, not a jump
        self.target_position = f64::from(self.position);
        self.command_until(0x000F, 0x27, "operation enabled")?;
        let _ = self.link().sh.enabled_at.set(Instant::now());
        self.fault = None;
        self.y_integrated = self.y();
        self.y_history.fill(self.y_integrated);
        Ok(())
    }

    fn deactivate(&mut self) {
        if self.link.is_none() {
            return;
        }
        // a run's end finds the drive moving as the law left it: shutting the power stage off
        // then would let the motor coast. Ramp the command to rest at the drive's quick-stop
        // rate (at least the supervisor's emergency braking, so inside its travel margin),
        // hold it still for a moment, then shut down
        if self.controlword == 0x000F {
            let step = self.cfg.quick_stop_decel
                * self.cfg.period
                * self.cfg.scaling.velocity_counts_per_metre_per_second;
            let step = step.max(1.0);
            while self.target != 0 {
                let v = f64::from(self.target);
                self.target = if v.abs() <= step {
                    0
                } else {
                    (v - step * v.signum()) as i32
                };
                self.request();
                std::thread::sleep(Duration::from_secs_f64(self.cfg.period));
            }
            for _ in 0..END_HOLD_TICKS {
                self.request();
                std::thread::sleep(Duration::from_secs_f64(self.cfg.period));
            }
        }
        self.target = 0;
        // shutdown takes the drive out of operation enabled; the bus thread then goes to INIT
        if self.controlword != 0x0002 {
            let _ = self.command_until(0x0006, 0x21, "ready to switch on");
        }
        self.stop_thread();
    }

    fn quick_stop(&mut self) {
        self.controlword = 0x0002;
    }

    fn read(&mut self, s: &mut Sensors) -> Result<(), HardwareFault> {
        self.take_inputs();
        *s = Sensors {
            seq: self.seq,
            y: self.y(),
            ..Sensors::default()
        };
        let sc = &self.cfg.scaling;
        for ch in 0..4 {
            let value = f64::from(self.analog[ch].1) / 32767.0 * 10.0 / sc.volts_per_unit[ch];
            *sc.channels[ch].slot(s) = value;
        }
        match self.fault {
            Some(f) => Err(f),
            None => Ok(()),
        }
    }

    fn write(&mut self, v_cmd: &Axes) -> Result<(), HardwareFault> {
        let v = v_cmd[0];
        self.target = (v * self.cfg.scaling.velocity_counts_per_metre_per_second).round() as i32;
        if self.controlword != 0x0002 {
            self.controlword = 0x000F;
        }
        let sh = &self.link().sh;
        let before = sh.exchanges.load(Ordering::Acquire);
        self.request();
        if self.cfg.lockstep {
            // the tick sleeps until its own frame is done (two attempts at most): the bus
            // thread wakes it; no lock, no allocation (the handle is set on the first tick)
            let sh = &self.link().sh;
            sh.waiter.get_or_init(std::thread::current);
            let t0 = Instant::now();
            let limit = Duration::from_secs_f64(4.0 * self.cfg.frame_timeout);
            while sh.exchanges.load(Ordering::Acquire) == before {
                let left = limit.saturating_sub(t0.elapsed());
                if left.is_zero() {
                    break;
                }
                std::thread::park_timeout(left);
            }
        }
        self.y_integrated += v * self.cfg.period;
        let n = self.y_history.len();
        self.head = (self.head + 1) % n;
        self.y_history[self.head] = self.y_integrated;
        // the command `delay` ago, between the two ticks around it
        let (whole, frac) = (self.delay_whole, self.delay_frac);
        let at = |k: usize| self.y_history[(self.head + n - k) % n];
        let expected = at(whole) + frac * (at(whole + 1) - at(whole));
        if std::mem::take(&mut self.fresh)
            && (expected - self.y()).abs() > self.cfg.following_window
        {
            self.fault
                .get_or_insert(HardwareFault::new(FaultKind::FollowingError));
        }
        match self.fault {
            Some(f) => Err(f),
            None => Ok(()),
        }
    }

    fn live_counters(&self) -> Option<BusCounters> {
        let l = self.link.as_ref()?;
        let c = |i: usize| l.sh.counters[i].load(Ordering::Relaxed);
        let last = l.sh.last_emergency.load(Ordering::Acquire);
        Some(BusCounters {
            frames: c(0),
            lost: c(1),
            wkc_errors: c(2),
            emergencies: c(3),
            last_emergency: u16::try_from(last).ok(),
        })
    }

    fn report(&self) -> Option<serde_json::Value> {
        let l = self.link.as_ref()?;
        let st = l.sh.stats.lock().ok()?.clone();
        let c = self.live_counters()?;
        let h = &st.round_trip;
        let dc = &l.dc;
        Some(serde_json::json!({
            "kind": "ethercat", "interface": self.cfg.interface,
            "frames": c.frames, "frames_lost": c.lost, "wkc_errors": c.wkc_errors,
            "requests_coalesced": st.coalesced,
            "bring_up": &l.bring_up,
            "emergencies": st.emergencies, "emergencies_seen": c.emergencies,
            "round_trip_s": {"p50": h.quantile(0.5), "p99": h.quantile(0.99), "max": h.max(),
                             "count": h.count()},
            "distributed_clocks": {
                "sync0_period_s": dc.sync0_period, "synced": dc.synced,
                "why_not": dc.why_not,
                "frame_after_sync0_s": dc.sync0_period.map(|_| serde_json::json!({
                    "p50": st.after_sync0.quantile(0.5), "p99": st.after_sync0.quantile(0.99),
                    "max": st.after_sync0.max(), "count": st.after_sync0.count()})),
            },
        }))
    }
}
