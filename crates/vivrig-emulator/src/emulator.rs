//! The bus emulator: the rig's two SubDevices on one end of a link, with the digital twin as
//! their load, so that vivrig's loop (or any MainDevice) runs the twin as hardware in the
//! loop behind a real EtherCAT exchange.
//!
//! Timing. The emulated drive cycles on the MainDevice's frames, as drives without
//! distributed clocks are run: a completed write of its outputs is one drive cycle (the twin
//! steps one control period with the new target velocity, then the inputs are latched). A
//! frame's logical read therefore returns what was latched on the previous cycle: the bus
//! adds one period of delay. The drive's time still passes at the wall clock's rate: when a
//! frame is late, the cycles it missed run first with the command held, and with no frame for
//! 1.5 periods the drive runs on by itself. So a MainDevice that stops leaves a motor moving
//! at its last command until the sync-manager watchdog expires and the drive ramps down at
//! its quick-stop deceleration.

use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use serde::Deserialize;
use serde_json::json;
use vivrig_core::channels::Sensors;
use vivrig_core::config::ethercat::Scaling;
use vivrig_core::config::RunConfig;
use vivrig_core::fluid::Fluid;
use vivrig_core::hardware::{Hardware, Simulated};
use vivrig_core::run::SpeedProfile;
use vivrig_core::twin::Twin;
use vivrig_core::Error;

use crate::devices::{
    self, Cia402, DeviceDescription, DriveProfile, DsState, AI_ERROR, AI_OVERRANGE, AI_TOGGLE,
    AI_UNDERRANGE,
};
use crate::esc::{self, Esc};
use crate::rawsock::RawSocket;
use crate::wire::{self, Command};

/// A fault the emulator injects, at `at` seconds after the drive is first enabled.
#[derive(Clone, Debug, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum BusFault {
    /// The drive raises its fault bit with this CiA 402 error code.
    DriveFault { at: f64, code: u16 },
    /// One analog channel (1–4) sets its error bit.
    AnalogError { at: f64, channel: usize },
    /// The terminal stops converting: values and toggle bits freeze.
    AnalogStale { at: f64 },
    /// The emulator answers none of the next `count` frames.
    DropFrames { at: f64, count: u32 },
    /// The drive's ESC ignores the next `count` logical datagrams (a working-counter
    /// mismatch).
    IgnoreProcessData { at: f64, count: u32 },
    /// The slide jams: the motor no longer moves, whatever the command.
    Jam { at: f64 },
}

impl BusFault {
    fn at(&self) -> f64 {
        match self {
            BusFault::DriveFault { at, .. }
            | BusFault::AnalogError { at, .. }
            | BusFault::AnalogStale { at }
            | BusFault::DropFrames { at, .. }
            | BusFault::IgnoreProcessData { at, .. }
            | BusFault::Jam { at } => *at,
        }
    }
}

/// The emulator's configuration: the twin behind its drive, the rig's scaling, the drive's
/// limits, the faults it injects and how its time passes.
#[derive(Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EmulatorConfig {
    /// The twin run it stands for (the `twin`, `period` and `carriage` parts are used).
    pub run: RunConfig,
    pub scaling: Scaling,
    /// The drive's velocity limit [m/s] and quick-stop deceleration [m/s²].
    pub max_velocity: f64,
    pub quick_stop_decel: f64,
    #[serde(default)]
    pub faults: Vec<BusFault>,
    /// `wall` (the default): the drive's time passes at the wall clock's rate. `frames`: one
    /// drive cycle per frame, in lockstep with a MainDevice that waits for each of its frames.
    #[serde(default)]
    pub clock: DriveClock,
    /// The drive it presents: `remappable` (the default) or `fixed_pdo`.
    #[serde(default)]
    pub drive: DriveProfile,
    /// The drive as an ESI file describes it (identity and PDOs), in place of the profile's;
    /// it behaves as the remappable drive does.
    #[serde(default)]
    pub drive_description: Option<DeviceDescription>,
    /// An incremental encoder: the drive's position reads 0 where it powered on, whatever the
    /// slide's place, until a homing sets its frame. Otherwise it reads the slide's position
    /// (an absolute encoder, homed at the factory).
    #[serde(default)]
    pub incremental_encoder: bool,
    /// The slide's travel per revolution of the drive's output shaft [m]: the remappable
    /// drive's feed constant (0x6092) is this many metres in its position units.
    #[serde(default = "default_lead")]
    pub lead: f64,
}

/// A 10 mm ball screw.
fn default_lead() -> f64 {
    0.01
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum DriveClock {
    #[default]
    Wall,
    Frames,
}

/// In lockstep, outside OP or with no watchdog set, how long without process data before the
/// drive runs on by itself: the MainDevice has stopped.
const LOCKSTEP_QUIET: Duration = Duration::from_millis(50);

/// A gap this long between two of the emulator's own looks at the link (it looks every
/// millisecond) is the emulator itself held up: a virtual machine throttled by its host, which
/// stops every process on it at once. A hardware drive is never held up, so its watchdog does
/// not count that time against the MainDevice, which was stopped with it.
const OWN_STALL: Duration = Duration::from_millis(20);

/// After a gap the drive makes up the cycles it missed, at the instants they fell, for at
/// most this long of them; past that its clock carries on from now.
const CATCH_UP: Duration = Duration::from_secs(1);

impl EmulatorConfig {
    /// The configuration from a JSON value; an error names the field by its path.
    pub fn from_value(value: serde_json::Value) -> Result<Self, Error> {
        let cfg: Self = vivrig_core::config::parse_value(value, "bus emulator configuration")?;
        cfg.check()
            .map_err(|m| Error::config("bus emulator configuration", m))?;
        Ok(cfg)
    }

    fn check(&self) -> Result<(), String> {
        let cfg = self;
        let s = &cfg.scaling;
        for (name, v) in [
            ("counts_per_metre", s.counts_per_metre),
            (
                "velocity_counts_per_metre_per_second",
                s.velocity_counts_per_metre_per_second,
            ),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(format!("scaling.{name} must be > 0"));
            }
        }
        let feed = s.counts_per_metre * cfg.lead;
        if !(feed >= 1.0 && feed <= f64::from(u32::MAX)) {
            return Err(format!(
                "lead = {} m: its feed constant of {feed:.3e} position units must fit 1 to 2³²−1",
                cfg.lead
            ));
        }
        if s.volts_per_unit
            .iter()
            .any(|v| !(v.is_finite() && *v != 0.0))
        {
            return Err("scaling.volts_per_unit must be finite and non-zero".into());
        }
        for f in &cfg.faults {
            if let BusFault::AnalogError { channel, .. } = f {
                if !(1..=4).contains(channel) {
                    return Err(format!("faults: analog channel {channel}: allowed 1 to 4"));
                }
            }
        }
        if cfg.drive_description.is_some() && cfg.drive != DriveProfile::Remappable {
            return Err(
                "drive_description: an ESI-described drive behaves as the remappable one; \
                        drive must be remappable"
                    .into(),
            );
        }
        if !(cfg.max_velocity > 0.0 && cfg.quick_stop_decel > 0.0) {
            return Err("max_velocity and quick_stop_decel must be > 0".into());
        }
        Ok(())
    }
}

/// What the emulator saw, for its report at the end.
#[derive(Clone, Debug, Default, serde::Serialize, schemars::JsonSchema)]
pub struct EmulatorStats {
    pub frames: u64,
    pub frames_dropped: u64,
    pub drive_cycles: u64,
    pub free_run_cycles: u64,
    pub watchdog_trips: u64,
    /// Gaps in the emulator's own looking at the link longer than 20 ms (`OWN_STALL`), left out
    /// of the watchdog's count, and the longest of them [s].
    pub own_stalls: u64,
    pub longest_own_stall_s: f64,
    /// Emergency messages that found the read mailbox unset or full.
    pub emergencies_lost: u64,
}

pub struct Emulator {
    drive: Esc,
    analog: Esc,
    cia: Cia402,
    twin: Twin<Fluid>,
    profile: SpeedProfile,
    scaling: Scaling,
    period: f64,
    max_velocity: f64,
    decel: f64,
    faults: Vec<BusFault>,
    fired: Vec<bool>,
    started: Instant,
    enabled_at: Option<Instant>,
    last_outputs: Option<Instant>,
    last_step: Instant,
    y_prev: f64,
    toggle: bool,
    analog_stale: bool,
    analog_error: [bool; 4],
    drop_frames: u32,
    ignore_pd: u32,
    jammed: bool,
    watchdog_tripped_at: Option<Instant>,
    /// The process-data watchdog counts from here: the last outputs the drive took in OP. It
    /// is armed by the first of them, and disarmed outside OP, where the application does not
    /// judge it (its outputs are in their safe state already): a run's bring-up does not trip
    /// on the previous run's last frame.
    watchdog_from: Option<Instant>,
    /// With SYNC0 running (distributed clocks, in the wall-clock mode): the system time of
    /// the next pulse, on which the drive makes its cycle [ns].
    next_sync0: Option<u64>,
    clock: DriveClock,
    drive_profile: DriveProfile,
    /// The mode last asked for in 0x6060, and the frames since it was.
    mode_asked: u8,
    mode_frames: u32,
    /// The target position (0x607A) of the last drive cycle, for CSP's steps.
    last_position_target: Option<i32>,
    /// The drive's position is the slide's times the scale, plus this [counts]: where the
    /// encoder's count stood at power-on, or what the last homing made it.
    position_offset: f64,
    /// Homed in this power cycle (this emulator's life), and the homing's start bit (0x6040
    /// bit 4) of the last cycle, for its rising edge.
    homed: bool,
    homing_error: bool,
    homing_start: bool,
    pub stats: EmulatorStats,
    scratch: Vec<(usize, usize)>,
}

const ADC_FULL_SCALE: f64 = 10.0;

impl Emulator {
    pub fn new(cfg: &EmulatorConfig) -> Result<Self, Error> {
        let twin = cfg.run.twin()?;
        let vel = cfg.scaling.velocity_counts_per_metre_per_second;
        let vmax_counts = (cfg.max_velocity * vel).round().min(f64::from(u32::MAX)) as u32;
        let decel_counts = (cfg.quick_stop_decel * vel)
            .round()
            .min(f64::from(u32::MAX)) as u32;
        let d = devices::drive(
            cfg.drive,
            cfg.drive_description.as_ref(),
            1,
            vmax_counts,
            decel_counts,
            (cfg.scaling.counts_per_metre * cfg.lead).round() as u32,
        )
        .map_err(|m| {
            Error::config(
                "bus emulator configuration",
                format!("the drive's ESI: {m}"),
            )
        })?;
        let a = devices::analog(2);
        let drive = Esc::new(d.sii(), d.sms.clone(), d.dict, 0, 2);
        let analog = Esc::new(a.sii(), a.sms.clone(), a.dict, 1, 2);
        let now = Instant::now();
        let spec = cfg.run.spec();
        let mut e = Emulator {
            drive,
            analog,
            cia: Cia402::default(),
            twin,
            profile: spec.profile,
            scaling: cfg.scaling.clone(),
            period: cfg.run.period,
            max_velocity: cfg.max_velocity,
            decel: cfg.quick_stop_decel,
            fired: vec![false; cfg.faults.len()],
            faults: cfg.faults.clone(),
            started: now,
            enabled_at: None,
            last_outputs: None,
            last_step: now,
            y_prev: 0.0,
            toggle: false,
            analog_stale: false,
            analog_error: [false; 4],
            drop_frames: 0,
            ignore_pd: 0,
            jammed: false,
            watchdog_tripped_at: None,
            watchdog_from: None,
            next_sync0: None,
            clock: cfg.clock,
            drive_profile: cfg.drive,
            mode_asked: 0,
            mode_frames: 0,
            last_position_target: None,
            position_offset: 0.0,
            homed: !cfg.incremental_encoder,
            homing_error: false,
            homing_start: false,
            stats: EmulatorStats::default(),
            scratch: Vec::with_capacity(16),
        };
        e.y_prev = e.twin_read().y;
        if cfg.incremental_encoder {
            e.position_offset = -e.y_prev * cfg.scaling.counts_per_metre;
        }
        e.latch_inputs();
        Ok(e)
    }

    /// What the twin's sensors read now.
    fn twin_read(&mut self) -> Sensors {
        let mut s = Sensors::default();
        let _ = self.twin.read(&mut s);
        s
    }

    fn t(&self, at: Instant) -> f64 {
        at.duration_since(self.started).as_secs_f64()
    }

    /// Run every datagram of `frame` through both SubDevices in chain order. Returns false
    /// if the frame is to go unanswered (not EtherCAT, or an injected drop).
    pub fn process(&mut self, frame: &mut [u8], out: &mut dyn FnMut(serde_json::Value)) -> bool {
        let mut dgs = std::mem::take(&mut self.scratch);
        if wire::datagrams(frame, &mut dgs).is_none() {
            self.scratch = dgs;
            return false;
        }
        self.stats.frames += 1;
        if self.drop_frames > 0 {
            self.drop_frames -= 1;
            self.stats.frames_dropped += 1;
            self.scratch = dgs;
            return false;
        }
        for &(at, len) in &dgs {
            let Some(cmd) = Command::from_code(frame[at]) else {
                continue;
            };
            let (head, rest) = frame.split_at_mut(at + wire::DG_HEADER);
            let addr = &mut head[at + 2..at + 6];
            let (data, tail) = rest.split_at_mut(len);
            let mut wkc = u16::from_le_bytes([tail[0], tail[1]]);
            let logical = matches!(cmd, Command::Lrd | Command::Lwr | Command::Lrw);
            if !(logical && self.ignore_pd > 0) {
                wkc = wkc.wrapping_add(self.drive.datagram(cmd, addr, data));
            }
            wkc = wkc.wrapping_add(self.analog.datagram(cmd, addr, data));
            if logical && self.ignore_pd > 0 {
                self.ignore_pd -= 1;
            }
            tail[0..2].copy_from_slice(&wkc.to_le_bytes());
        }
        self.scratch = dgs;
        self.mode_frames = self.mode_frames.saturating_add(1);
        self.show_mode();
        let now = Instant::now();
        if self.drive.state() != esc::OP {
            self.watchdog_from = None;
        }
        // the first SubDevice marks the frame as returned (U/L bit of the source address)
        frame[6] |= 0x02;
        if self.drive.outputs_event {
            self.drive.outputs_event = false;
            if self.last_outputs.is_none() {
                // the first process data: the drive's clock starts here
                self.last_step = now - Duration::from_secs_f64(self.period);
            }
            self.last_outputs = Some(now);
            if self.drive.state() == esc::OP {
                self.watchdog_from = Some(now);
            }
            if self.watchdog_tripped_at.take().is_some() {
                self.drive.set_watchdog_expired(false);
            }
            if self.clock == DriveClock::Frames {
                self.cycle(now, true, out);
                self.last_step = now;
                return true;
            }
            if self.next_sync0.is_some() {
                self.drive.unpack_outputs(); // taken at the next SYNC0 pulse
                return true;
            }
            // the cycles this frame is late for run first, on the command they had
            let due = (now.duration_since(self.last_step).as_secs_f64() / self.period + 0.5).floor()
                as u32;
            for _ in 1..due.min(50) {
                let at = self.last_step + Duration::from_secs_f64(self.period);
                self.cycle(at, false, out);
                self.stats.free_run_cycles += 1;
            }
            if due >= 1 {
                self.cycle(now, true, out);
            } else {
                self.drive.unpack_outputs(); // applies from the next cycle
            }
        }
        true
    }

    fn fire_faults(&mut self, now: Instant, out: &mut dyn FnMut(serde_json::Value)) {
        let Some(t0) = self.enabled_at else { return };
        let since = now.duration_since(t0).as_secs_f64();
        for i in 0..self.faults.len() {
            if self.fired[i] || since < self.faults[i].at() {
                continue;
            }
            self.fired[i] = true;
            let f = self.faults[i].clone();
            match &f {
                BusFault::DriveFault { code, .. } => {
                    self.cia.fault(*code);
                    // and says so, as a drive does: EMCY with the code, error register bit 0
                    // (generic) and, for a current fault, bit 1
                    let register = 0x01 | if *code >> 12 == 2 { 0x02 } else { 0 };
                    if !self.drive.emergency(*code, register, [0; 5]) {
                        self.stats.emergencies_lost += 1;
                    }
                }
                BusFault::AnalogError { channel, .. } => self.analog_error[channel - 1] = true,
                BusFault::AnalogStale { .. } => self.analog_stale = true,
                BusFault::DropFrames { count, .. } => self.drop_frames = *count,
                BusFault::IgnoreProcessData { count, .. } => self.ignore_pd = *count,
                BusFault::Jam { .. } => self.jammed = true,
            }
            out(json!({"t": self.t(now), "event": "fault", "fault": format!("{f:?}")}));
        }
    }

    /// One drive cycle: the outputs into the drive's device control, the twin one period on,
    /// the inputs latched.
    fn cycle(&mut self, now: Instant, fresh: bool, out: &mut dyn FnMut(serde_json::Value)) {
        self.fire_faults(now, out);
        let d = &mut self.drive;
        if fresh {
            d.unpack_outputs();
        }
        let dict = &d.dict;
        let cw = dict.u32(devices::CONTROLWORD, 0).unwrap_or(0) as u16;
        let mode = dict.u32(devices::MODES, 0).unwrap_or(0) as u8 as i8;
        // in CSP the drive moves by its target position's step each cycle
        let position_target = dict.u32(devices::TARGET_POSITION, 0).unwrap_or(0) as i32;
        let step =
            position_target.wrapping_sub(self.last_position_target.unwrap_or(position_target));
        self.last_position_target = Some(position_target);
        let target = if mode == devices::CSP {
            f64::from(step) / self.scaling.counts_per_metre / self.period
        } else {
            f64::from(dict.u32(devices::TARGET_VELOCITY, 0).unwrap_or(0) as i32)
                / self.scaling.velocity_counts_per_metre_per_second
        };
        let esc_op = d.state() == esc::OP;
        let before = self.cia.state;
        let motion = devices::Motion {
            dt: self.period,
            decel: self.decel,
            vmax: self.max_velocity,
        };
        let v = self.cia.cycle(cw, mode, target, esc_op, &motion);
        self.home(cw, mode);
        if self.cia.state != before {
            if self.cia.state == DsState::OperationEnabled && self.enabled_at.is_none() {
                self.enabled_at = Some(now);
            }
            out(
                json!({"t": self.t(now), "event": "drive", "state": self.cia.state.name(),
                       "error_code": self.cia.error_code}),
            );
        }
        let v_motor = if self.jammed { 0.0 } else { v };
        let _ = self.twin.write(&[v_motor, 0.0]);
        let t_run = self
            .enabled_at
            .map_or(0.0, |t0| now.duration_since(t0).as_secs_f64());
        self.twin.advance(self.profile.at(t_run));
        // the drive's clock ticks by whole periods, so its time keeps the wall clock's rate
        // whatever the frames' rhythm
        self.last_step += Duration::from_secs_f64(self.period);
        self.stats.drive_cycles += 1;
        self.latch_inputs();
        if let Some(tw) = self.watchdog_tripped_at {
            if self.cia.v_applied == 0.0 && self.cia.state == DsState::Fault {
                let since = now.duration_since(tw).as_secs_f64();
                let from_frame = self
                    .last_outputs
                    .map_or(0.0, |l| now.duration_since(l).as_secs_f64());
                out(json!({"t": self.t(now), "event": "motor_stopped",
                           "after_watchdog_s": since, "after_last_frame_s": from_frame}));
                self.watchdog_tripped_at = None;
            }
        }
    }

    /// Homing mode (6): on the rising edge of the controlword's bit 4, in operation enabled,
    /// the method in 0x6098. Methods 35 and 37 (CiA 402: the current position is the home)
    /// make the position read the home offset 0x607C where the slide stands; any other method
    /// ends in a homing error (this drive has no switches).
    fn home(&mut self, cw: u16, mode: i8) {
        let start = cw & 0x10 != 0;
        let edge = start && !self.homing_start;
        self.homing_start = start;
        if !(edge && mode == devices::HOMING && self.cia.state == DsState::OperationEnabled) {
            return;
        }
        let d = &self.drive.dict;
        let method = d.u32(devices::HOMING_METHOD, 0).unwrap_or(0) as u8 as i8;
        if matches!(method, 35 | 37) {
            let offset = f64::from(d.u32(devices::HOME_OFFSET, 0).unwrap_or(0) as i32);
            self.position_offset = offset - self.y_prev * self.scaling.counts_per_metre;
            (self.homed, self.homing_error) = (true, false);
        } else {
            self.homing_error = true;
        }
    }

    /// The mode in force (0x6061): the one asked for in 0x6060 if the drive has it (0x6502),
    /// else none. The remappable drive shows an SDO write of 0x6060 at once; the
    /// fixed-PDO drive after `MODE_SWITCH_FRAMES` frames, keeping the old mode meanwhile.
    fn show_mode(&mut self) -> u8 {
        let d = &mut self.drive.dict;
        let mode = d.u32(devices::MODES, 0).unwrap_or(0) as u8;
        if mode != self.mode_asked {
            (self.mode_asked, self.mode_frames) = (mode, 0);
        }
        let settled = self.drive_profile == DriveProfile::Remappable
            || self.mode_frames >= devices::MODE_SWITCH_FRAMES;
        if !settled {
            return d.u32(devices::MODES_DISPLAY, 0).unwrap_or(0) as u8;
        }
        let display = if self.drive_profile.has_mode(mode as i8) {
            mode
        } else {
            0
        };
        d.set_u32(devices::MODES_DISPLAY, 0, u32::from(display));
        display
    }

    fn latch_inputs(&mut self) {
        let s = self.twin_read();
        let cpm = self.scaling.counts_per_metre;
        let vel_scale = self.scaling.velocity_counts_per_metre_per_second;
        let vel = (s.y - self.y_prev) / self.period;
        self.y_prev = s.y;
        let display = self.show_mode();
        let d = &mut self.drive.dict;
        let enabled = self.cia.state == DsState::OperationEnabled;
        // bit 12: in homing mode "homing attained", bit 13 its error, bit 10 done either
        // way; in CSV and CSP "the drive follows the command"
        let sw = self.cia.state.statusword()
            | match (enabled, display as i8) {
                (true, devices::HOMING) => {
                    let bit = |on: bool, b: u16| if on { b } else { 0 };
                    bit(self.homed, 0x1000)
                        | bit(self.homing_error, 0x2000)
                        | bit(self.homed || self.homing_error, 0x0400)
                }
                (true, m) if m != 0 => 0x1000,
                _ => 0,
            };
        d.set_u32(devices::STATUSWORD, 0, u32::from(sw));
        d.set_u32(
            devices::POSITION_ACTUAL,
            0,
            (s.y * cpm + self.position_offset).round() as i64 as i32 as u32,
        );
        d.set_u32(
            devices::VELOCITY_ACTUAL,
            0,
            (vel * vel_scale).round() as i64 as i32 as u32,
        );
        d.set_u32(devices::ERROR_CODE, 0, u32::from(self.cia.error_code));
        // 0x1001 bit 0: a generic error is present while the drive holds an error code
        d.set_u32(
            devices::ERROR_REGISTER,
            0,
            u32::from(self.cia.error_code != 0),
        );
        self.drive.pack_inputs();
        if !self.analog_stale {
            self.toggle = !self.toggle;
            for ch in 0..4 {
                let value = self.scaling.channels[ch].get(&s);
                let volts = value * self.scaling.volts_per_unit[ch];
                let counts = (volts / ADC_FULL_SCALE * 32767.0)
                    .round()
                    .clamp(-32767.0, 32767.0) as i16;
                let mut status = 0u16;
                if volts > ADC_FULL_SCALE {
                    status |= AI_OVERRANGE | AI_ERROR;
                } else if volts < -ADC_FULL_SCALE {
                    status |= AI_UNDERRANGE | AI_ERROR;
                }
                if self.analog_error[ch] {
                    status |= AI_ERROR;
                }
                if self.toggle {
                    status |= AI_TOGGLE;
                }
                let base = 0x6000 + 0x10 * ch as u16;
                self.analog.dict.set_u32(base, 1, u32::from(status));
                self.analog.dict.set_u32(base, 0x11, counts as u16 as u32);
            }
        }
        self.analog.pack_inputs();
    }

    /// Between frames: the sync-manager watchdog, and the drive's own clock once the
    /// MainDevice has gone quiet.
    pub fn idle(&mut self, now: Instant, out: &mut dyn FnMut(serde_json::Value)) {
        let Some(last) = self.last_outputs else {
            return;
        };
        let quiet = now.duration_since(last);
        let wd = self.drive.watchdog_time();
        let unfed = self
            .watchdog_from
            .map_or(0.0, |f| now.duration_since(f).as_secs_f64());
        if wd > 0.0
            && unfed > wd
            && self.watchdog_tripped_at.is_none()
            && self.cia.state != DsState::Fault
        {
            self.drive.fall_back(esc::SAFEOP, esc::AL_WATCHDOG);
            self.drive.set_watchdog_expired(true);
            self.cia.fault(0x8130);
            self.watchdog_tripped_at = Some(now);
            self.stats.watchdog_trips += 1;
            if self.clock == DriveClock::Frames {
                self.last_step = now;
            }
            out(
                json!({"t": self.t(now), "event": "watchdog", "watchdog_s": wd,
                       "after_last_frame_s": quiet.as_secs_f64(), "v_at_trip": self.cia.v_applied}),
            );
        }
        if self.clock == DriveClock::Wall && self.sync0_cycles(now, out) {
            return;
        }
        // no frame for 1.5 periods: the drive's own clock goes on, on the command it has. In
        // lockstep the drive's clock is the frames, so a stall of either process costs time,
        // not physics: in OP it runs by itself only once its watchdog has judged the
        // MainDevice gone, from that moment on; outside OP (or with no watchdog set) after
        // 50 ms without process data
        let period = Duration::from_secs_f64(self.period);
        if self.clock == DriveClock::Frames {
            // between runs (no process data in OP) the rig comes to rest by itself
            let gone = if wd > 0.0 && self.drive.state() == esc::OP {
                self.watchdog_tripped_at.is_some()
            } else {
                quiet >= LOCKSTEP_QUIET
            };
            if !gone {
                return;
            }
        }
        let most = catch_up_cycles(self.period);
        let mut steps = 0;
        while now.duration_since(self.last_step) >= period + period / 2 && steps < most {
            let at = self.last_step + period;
            self.cycle(at, false, out);
            self.stats.free_run_cycles += 1;
            steps += 1;
        }
        if steps == most {
            self.last_step = now;
        }
    }

    /// The emulator was held up for `gap` up to `now`: the watchdog counts from `gap` later,
    /// as a drive's would have, that went on watching while the whole machine stood still.
    fn held_up(&mut self, now: Instant, gap: Duration, out: &mut dyn FnMut(serde_json::Value)) {
        if let Some(from) = self.watchdog_from {
            self.watchdog_from = Some((from + gap).min(now));
        }
        self.stats.own_stalls += 1;
        self.stats.longest_own_stall_s = self.stats.longest_own_stall_s.max(gap.as_secs_f64());
        out(json!({"t": self.t(now), "event": "held_up", "gap_s": gap.as_secs_f64()}));
    }

    /// With SYNC0 activated on the drive, its cycles come on the pulses, whatever the frames
    /// do: every pulse passed since the last look makes one, at the instant it came. Returns
    /// whether SYNC0 is running.
    fn sync0_cycles(&mut self, now: Instant, out: &mut dyn FnMut(serde_json::Value)) -> bool {
        let Some((start, cycle)) = self.drive.sync0() else {
            if self.next_sync0.take().is_some() {
                out(json!({"t": self.t(now), "event": "sync0", "running": false}));
            }
            return false;
        };
        let sys = self.drive.system_time_ns();
        let next = match self.next_sync0 {
            Some(n) => n,
            None => {
                let first = if sys <= start {
                    start
                } else {
                    start + (sys - start).div_ceil(cycle) * cycle
                };
                out(
                    json!({"t": self.t(now), "event": "sync0", "running": true, "cycle_s": cycle as f64 * 1e-9,
                           "first_pulse_in_s": (first - sys) as f64 * 1e-9}),
                );
                first
            }
        };
        let most = catch_up_cycles(cycle as f64 * 1e-9);
        let mut pulse = next;
        let mut steps = 0;
        while pulse <= sys && steps < most {
            let at = now - Duration::from_nanos(sys - pulse);
            self.cycle(at, false, out);
            pulse += cycle;
            steps += 1;
        }
        if pulse <= sys {
            // a gap longer than CATCH_UP: the drive's clock carries on from now
            pulse = start + (sys - start).div_ceil(cycle) * cycle;
        }
        self.next_sync0 = Some(pulse);
        true
    }

    /// Serve frames on `sock` (bound to `iface`) until `stop` is set. Events (state changes,
    /// faults, the watchdog) go to `out` as JSON objects.
    pub fn serve(
        &mut self,
        sock: RawSocket,
        iface: &str,
        stop: &AtomicBool,
        out: &mut dyn FnMut(serde_json::Value),
    ) -> Result<(), String> {
        out(json!({"t": 0.0, "event": "listening", "interface": iface,
                   "subdevices": [self.drive.dict.get(0x1008, 0).map(String::from_utf8_lossy),
                                  self.analog.dict.get(0x1008, 0).map(String::from_utf8_lossy)]}));
        let mut buf = vec![0u8; 1600];
        let (mut drive_al, mut analog_al) = (self.drive.state(), self.analog.state());
        let mut looked = Instant::now();
        while !stop.load(Ordering::Relaxed) {
            let got = sock.recv(&mut buf, 1);
            let woke = Instant::now();
            let gap = woke.duration_since(looked);
            looked = woke;
            if gap > OWN_STALL {
                self.held_up(woke, gap, out);
            }
            match got {
                Ok(Some(n)) => {
                    if self.process(&mut buf[..n], out) {
                        if let Err(e) = sock.send(&buf[..n]) {
                            // a link set down: the frame is lost, as on a cut cable
                            if e.raw_os_error() != Some(libc::ENETDOWN) {
                                return Err(format!("sending on {iface}: {e}"));
                            }
                        }
                    }
                }
                Ok(None) => {}
                Err(e) => return Err(format!("receiving on {iface}: {e}")),
            }
            let now = Instant::now();
            self.idle(now, out);
            for (name, esc, prev) in [
                ("drive", &self.drive, &mut drive_al),
                ("analog", &self.analog, &mut analog_al),
            ] {
                if esc.state() != *prev {
                    *prev = esc.state();
                    out(
                        json!({"t": self.started.elapsed().as_secs_f64(), "event": "al_state",
                               "subdevice": name, "state": esc::state_name(esc.state()),
                               "al_status_code": esc.al_code()}),
                    );
                }
            }
        }
        Ok(())
    }
}

/// How many missed cycles of `period` seconds a drive makes up after a gap (`CATCH_UP`).
fn catch_up_cycles(period: f64) -> u32 {
    (CATCH_UP.as_secs_f64() / period).ceil().max(1.0) as u32
}

/// The JSON Schema of the emulator's configuration and of its statistics.
pub fn schemas() -> std::collections::BTreeMap<&'static str, serde_json::Value> {
    [
        ("EmulatorConfig", vivrig_core::taken::<EmulatorConfig>()),
        ("EmulatorStats", vivrig_core::given::<EmulatorStats>()),
    ]
    .into_iter()
    .collect()
}

/// An emulator serving on its own thread, for as long as its owner wants it.
pub struct Background {
    stop: std::sync::Arc<AtomicBool>,
    handle: Option<std::thread::JoinHandle<Result<EmulatorStats, String>>>,
}

impl Background {
    /// Serve `cfg`'s SubDevices on `iface` on a thread of its own; events print as JSON lines.
    pub fn start(iface: &str, cfg: &EmulatorConfig) -> Result<Self, Error> {
        let mut emu = Emulator::new(cfg)?;
        // on the caller's thread, so that a missing interface is the constructor's error
        let sock =
            RawSocket::open(iface).map_err(|e| Error::bus(format!("serving on {iface}"), e))?;
        let stop = std::sync::Arc::new(AtomicBool::new(false));
        let (iface, flag) = (iface.to_string(), stop.clone());
        let handle = std::thread::Builder::new()
            .name("vivrig-bus-emulator".into())
            .spawn(move || {
                emu.serve(sock, &iface, &flag, &mut print_event)?;
                Ok(emu.stats.clone())
            })
            .map_err(|e| Error::io("starting the emulator thread", e))?;
        Ok(Background {
            stop,
            handle: Some(handle),
        })
    }

    pub fn stop(&self) {
        self.stop.store(true, Ordering::Relaxed);
    }

    pub fn is_done(&self) -> bool {
        self.handle.as_ref().is_none_or(|h| h.is_finished())
    }

    /// Wait for the thread: what the emulator saw, or why it stopped serving.
    pub fn join(&mut self) -> Result<EmulatorStats, Error> {
        let h = self
            .handle
            .take()
            .ok_or_else(|| Error::Lifecycle("this emulator was already joined".into()))?;
        match h.join() {
            Ok(Ok(stats)) => Ok(stats),
            Ok(Err(e)) => Err(Error::bus("serving frames", e)),
            Err(_) => Err(Error::Lifecycle("the emulator thread panicked".into())),
        }
    }
}

/// Print events as JSON lines, flushed, for a supervising process to read.
pub fn print_event(v: serde_json::Value) {
    let mut o = std::io::stdout().lock();
    let _ = writeln!(o, "{v}");
    let _ = o.flush();
}
