//! The EtherCAT MainDevice on ethercrab: one per process, its receive thread, the bus
//! start-up for a run (identity checks against the rig file, each SubDevice's PDO mapping
//! read over CoE and its objects located, remapped where it lacks one and allows it, mode 9
//! set and polled until in force, the drive's limits and watchdog; PDU timeouts retried and
//! counted) and the bus scan. The cyclic exchange of a run is `cyclic`.

use std::future::Future;
use std::sync::Mutex;
use std::time::Duration;

use ethercrab::std::{ethercat_now, tx_rx_task};
use ethercrab::subdevice_group::{DcConfiguration, HasDc, Op, PreOp};
use ethercrab::{
    DcSync, DefaultLock, MainDevice, MainDeviceConfig, PduStorage, RetryBehaviour, SubDeviceGroup,
    Timeouts,
};
use futures_lite::future::block_on;
use vivrig_core::cia402;

use crate::mapping::{
    self, locate_analog, locate_drive, AnalogLayout, Assignment, DriveLayout, Pdo,
};
use vivrig_core::config::ethercat::{DriveMode, SdoType, StartupSdo};
use vivrig_core::config::EthercatConfig;
use vivrig_core::Error;

const MAX_SUBDEVICES: usize = 8;
const MAX_PDI: usize = 128;
const MAX_FRAMES: usize = 16;
const MAX_PDU_DATA: usize = PduStorage::element_size(1100);

static PDU_STORAGE: PduStorage<MAX_FRAMES, MAX_PDU_DATA> = PduStorage::new();
/// One MainDevice per process, on the interface it was first opened on: ethercrab's frame
/// storage is static and splits once.
static MAINDEVICE: Mutex<Option<(String, &'static MainDevice<'static>)>> = Mutex::new(None);

/// How far above the loop's priority the threads that carry its frame run, so they never wait
/// behind it: the bus cycle thread (`cyclic`) asks for the exchange; the receive thread
/// finishes it.
pub const CYCLE_ABOVE_LOOP: i32 = 5;
pub const RXTX_ABOVE_LOOP: i32 = 10;

pub type Group<S> = SubDeviceGroup<MAX_SUBDEVICES, MAX_PDI, DefaultLock, S>;
pub type GroupDc<S> = SubDeviceGroup<MAX_SUBDEVICES, MAX_PDI, DefaultLock, S, HasDc>;

/// The bus in OP: with SYNC0 running on the SubDevices that offer distributed clocks, or
/// without (none offers them, or the rig file says `distributed_clocks = false`).
pub enum OpGroup {
    Plain(Group<Op>),
    Synced(GroupDc<Op>),
}

/// `$body` with `$g` bound to the group inside either variant: the calls are the same, the
/// types differ in their distributed-clock typestate.
macro_rules! with_group {
    ($group:expr, $g:ident => $body:expr) => {
        match $group {
            OpGroup::Plain($g) => $body,
            OpGroup::Synced($g) => $body,
        }
    };
}
pub(crate) use with_group;

/// Distributed clocks as a bring-up left them, for the run's record.
#[derive(Debug)]
pub struct DcState {
    /// SYNC0's period [s], or None where no SYNC0 runs.
    pub sync0_period: Option<f64>,
    /// The SubDevices that run on SYNC0, by position.
    pub synced: Vec<usize>,
    /// Why not, where no SYNC0 runs.
    pub why_not: Option<String>,
}

/// A rig's bus for one run: the rig file's `[backend]` (`vivrig_core::config::ethercat`) and
/// the loop it serves.
#[derive(Clone, Debug)]
pub struct BusConfig {
    pub rig: EthercatConfig,
    /// The control period [s].
    pub period: f64,
    /// SCHED_FIFO priority of the run loop; the bus threads run above it. 0: ordinary
    /// scheduling for all of them.
    pub priority: i32,
}

impl std::ops::Deref for BusConfig {
    type Target = EthercatConfig;
    fn deref(&self) -> &EthercatConfig {
        &self.rig
    }
}

pub(crate) fn maindevice(
    iface: &str,
    frame_timeout: f64,
    priority: i32,
) -> Result<&'static MainDevice<'static>, String> {
    let mut slot = MAINDEVICE
        .lock()
        .map_err(|_| "the EtherCAT MainDevice lock is poisoned".to_string())?;
    if let Some((name, md)) = slot.as_ref() {
        if name != iface {
            return Err(format!(
                "this process already drives EtherCAT on {name}; one interface per process (asked for {iface})"
            ));
        }
        return Ok(md);
    }
    let (tx, rx, pdu_loop) = PDU_STORAGE
        .try_split()
        .map_err(|_| "ethercrab's frame storage was already taken".to_string())?;
    let task = tx_rx_task(iface, tx, rx).map_err(|e| match e.kind() {
        std::io::ErrorKind::PermissionDenied => format!(
            "opening {iface} for EtherCAT: permission denied; raw sockets need root or CAP_NET_RAW"
        ),
        _ => format!("opening {iface} for EtherCAT: {e}"),
    })?;
    std::thread::Builder::new()
        .name("vivrig-ethercat-txrx".into())
        .spawn(move || {
            // ethercrab's task returns an error when a frame comes back that no longer waits
            // (it arrived after its timeout); the bus is still good, so poll the same task on
            // this thread drives async-io's reactor itself (`async_io::block_on`), so frame
            // arrivals and the exchange's timeouts are served at its real-time priority, not
            // by a fallback thread of ordinary priority
            if priority > 0 {
                crate::rt::raise_priority((priority + RXTX_ABOVE_LOOP).min(98));
            }
            let mut task = std::pin::pin!(task);
            loop {
                let r = async_io::block_on(std::future::poll_fn(|cx| task.as_mut().poll(cx)));
                if r.is_ok() {
                    break;
                }
            }
        })
        .map_err(|e| e.to_string())?;
    let md: &'static MainDevice<'static> = Box::leak(Box::new(MainDevice::new(
        pdu_loop,
        Timeouts {
            pdu: Duration::from_secs_f64(frame_timeout),
            state_transition: Duration::from_secs(5),
            mailbox_response: Duration::from_secs(1),
            eeprom: Duration::from_millis(50),
            ..Timeouts::default()
        },
        MainDeviceConfig {
            // one resend before a frame counts as lost: a VM's scheduling hiccup is not a fault
            retry_behaviour: RetryBehaviour::Count(1),
            // the static drift compensation at start-up: 10 000 frames is ethercrab's default
            // and the ETG's advice for a large network; 2 000 settle a short chain, and the
            // cyclic exchange keeps compensating (FRMW of the system time in every frame)
            dc_static_sync_iterations: 2_000,
        },
    )));
    *slot = Some((iface.to_string(), md));
    Ok(md)
}

/// One PDO a SubDevice has assigned, with its entries.
#[derive(Debug, serde::Serialize, schemars::JsonSchema)]
pub struct ScanPdo {
    /// "outputs" (RxPDO) or "inputs" (TxPDO).
    pub direction: &'static str,
    pub pdo: String,
    /// Each entry as `index:sub (bits)`.
    pub entries: Vec<String>,
}

/// One SubDevice as a scan finds it.
#[derive(Debug, serde::Serialize, schemars::JsonSchema)]
pub struct ScanEntry {
    pub position: usize,
    pub address: String,
    pub name: String,
    pub vendor: String,
    pub product: String,
    pub revision: String,
    pub serial: u32,
    pub state: String,
    pub al_status_code: String,
    pub distributed_clocks: String,
    pub pdos: Vec<ScanPdo>,
}

/// What `vivrig bus scan` shows.
#[derive(Debug, serde::Serialize, schemars::JsonSchema)]
pub struct BusScan {
    pub interface: String,
    pub subdevices: Vec<ScanEntry>,
}

/// Every SubDevice on `iface`: identity, state and its PDOs (for `vivrig bus scan`).
pub fn scan(iface: &str) -> Result<BusScan, Error> {
    scan_bus(iface).map_err(|e| Error::bus("EtherCAT", e))
}

fn scan_bus(iface: &str) -> Result<BusScan, String> {
    let md = maindevice(iface, 0.01, 0)?;
    block_on(async {
        let group: Group<PreOp> = md
            .init_single_group(ethercat_now)
            .await
            .map_err(|e| format!("scanning {iface}: {e}"))?;
        let mut found = Vec::new();
        for (pos, sd) in group.iter(md).enumerate() {
            let id = sd.identity();
            let (state, code) = sd.status().await.map_err(|e| e.to_string())?;
            let mut pdos = Vec::new();
            let mut log = BringUp::default();
            for assign in [cia402::RXPDO_ASSIGN, cia402::TXPDO_ASSIGN] {
                // a SubDevice without CoE has no assignment object: no PDOs to list
                if sd.sdo_read::<u8>(assign, 0).await.is_err() {
                    continue;
                }
                let a = read_assignment(&sd, &mut log, sd.name(), assign).await?;
                for p in a.pdos {
                    pdos.push(ScanPdo {
                        direction: if assign == cia402::RXPDO_ASSIGN {
                            "outputs"
                        } else {
                            "inputs"
                        },
                        pdo: format!("{:#06x}", p.index),
                        entries: p
                            .entries
                            .iter()
                            .map(|e| {
                                format!(
                                    "{:#06x}:{:#04x} ({} bits)",
                                    e >> 16,
                                    (e >> 8) & 0xFF,
                                    e & 0xFF
                                )
                            })
                            .collect(),
                    });
                }
            }
            found.push(ScanEntry {
                position: pos,
                address: format!("{:#06x}", sd.configured_address()),
                name: sd.name().to_string(),
                vendor: format!("{:#010x}", id.vendor_id),
                product: format!("{:#010x}", id.product_id),
                revision: format!("{:#010x}", id.revision),
                serial: id.serial,
                state: format!("{state}"),
                al_status_code: format!("{code}"),
                distributed_clocks: format!("{:?}", sd.dc_support()),
                pdos,
            });
        }
        let _ = group.into_init(md).await;
        Ok(BusScan {
            interface: iface.to_string(),
            subdevices: found,
        })
    })
}

/// Bounded retries of one bring-up exchange that met a PDU timeout: a virtual machine's
/// scheduling stall or a busy link is not a missing device. Each is counted for the record.
pub(crate) const PDU_RETRIES: u32 = 4;

pub(crate) fn backoff(attempt: u32) -> Duration {
    Duration::from_millis(10 << attempt.min(5)) // 20, 40, 80, 160 ms
}

/// What a bring-up met and did, for the run's record.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct BringUp {
    /// Exchanges retried after a PDU timeout.
    pub pdu_retries: u32,
    /// Whether vivrig wrote its own PDO mapping to the drive (its own lacked an object).
    pub drive_remapped: bool,
    pub analog_reassigned: bool,
    /// The mappings the run used, as the devices listed them.
    pub drive_outputs: Assignment,
    pub drive_inputs: Assignment,
    pub analog_inputs: Assignment,
    /// Polls of 0x6061 until the drive showed the mode asked for.
    pub mode_polls: u32,
    /// The drive did not show the mode in PRE-OP; it maps 0x6061, so the mode was checked in
    /// its inputs in OP before it was enabled.
    pub mode_deferred: bool,
    /// Limits the drive has no object for (a commissioning goes on without them).
    pub limits_not_offered: Vec<String>,
    /// Start-up SDOs written and read back.
    pub startup_written: u32,
    pub sync_manager_parameters: Vec<SmParameters>,
    /// The homing, where the rig file asks for one.
    pub homing: Option<crate::homing::HomingLog>,
    /// The drive's factor group and the scaling taken from it, where the rig file states
    /// the lead instead of counts per metre.
    pub factor_group: Option<crate::factor::FactorGroup>,
}

/// A sync-manager parameter object (0x1C32/0x1C33) as a bring-up left it.
#[derive(Clone, Debug, serde::Serialize)]
pub struct SmParameters {
    pub subdevice: String,
    pub object: u16,
    /// 0 free run, 1 synchronous with the SM event, 2 DC SYNC0 (ETG.1020).
    pub sync_mode: u16,
    pub cycle_time_ns: u32,
}

/// `$op` (a future made anew each try) awaited, and retried on a PDU timeout with a growing
/// pause, counted in `$log.pdu_retries`.
macro_rules! retried {
    ($log:expr, $op:expr) => {{
        let mut attempt = 0u32;
        loop {
            match $op.await {
                Err(ethercrab::error::Error::Timeout(_))
                    if attempt < $crate::master::PDU_RETRIES =>
                {
                    attempt += 1;
                    $log.pdu_retries += 1;
                    std::thread::sleep($crate::master::backoff(attempt));
                }
                r => break r,
            }
        }
    }};
}
pub(crate) use retried;

pub(crate) type Sd<'a> = ethercrab::SubDeviceRef<'a, &'a ethercrab::SubDevice>;

pub(crate) async fn sdo<T: ethercrab::EtherCrabWireWrite + Copy>(
    sd: &ethercrab::SubDeviceRef<'_, impl std::ops::Deref<Target = ethercrab::SubDevice>>,
    log: &mut BringUp,
    what: &str,
    index: u16,
    sub: u8,
    value: T,
) -> Result<(), String> {
    retried!(log, sd.sdo_write(index, sub, value))
        .map_err(|e| format!("{what}: writing {index:#06x}:{sub} over CoE: {e}"))
}

/// The PDOs `assign` (0x1C12 or 0x1C13) lists and each one's entries, read over CoE.
async fn read_assignment(
    sd: &Sd<'_>,
    log: &mut BringUp,
    what: &str,
    assign: u16,
) -> Result<Assignment, String> {
    let read = |i: u16, s: u8, e: ethercrab::error::Error| {
        format!("{what}: reading {i:#06x}:{s} over CoE: {e}")
    };
    let n: u8 = retried!(log, sd.sdo_read(assign, 0)).map_err(|e| read(assign, 0, e))?;
    let mut pdos = Vec::with_capacity(usize::from(n));
    for i in 1..=n {
        let index: u16 = retried!(log, sd.sdo_read(assign, i)).map_err(|e| read(assign, i, e))?;
        let m: u8 = retried!(log, sd.sdo_read(index, 0)).map_err(|e| read(index, 0, e))?;
        let mut entries = Vec::with_capacity(usize::from(m));
        for j in 1..=m {
            let v: u32 = retried!(log, sd.sdo_read(index, j)).map_err(|e| read(index, j, e))?;
            entries.push(v);
        }
        pdos.push(Pdo { index, entries });
    }
    Ok(Assignment { assign, pdos })
}

/// Write `a` to the device: each PDO's mapping, then the assignment (CiA 301's order: a
/// count of 0 first, so that a half-written mapping is never in force).
async fn write_assignment(
    sd: &Sd<'_>,
    log: &mut BringUp,
    what: &str,
    a: &Assignment,
    with_mappings: bool,
) -> Result<(), String> {
    sdo(sd, log, what, a.assign, 0, 0u8).await?;
    for (i, p) in a.pdos.iter().enumerate() {
        if with_mappings {
            sdo(sd, log, what, p.index, 0, 0u8).await?;
            for (j, e) in p.entries.iter().enumerate() {
                sdo(sd, log, what, p.index, j as u8 + 1, *e).await?;
            }
            sdo(sd, log, what, p.index, 0, p.entries.len() as u8).await?;
        }
        sdo(sd, log, what, a.assign, i as u8 + 1, p.index).await?;
    }
    sdo(sd, log, what, a.assign, 0, a.pdos.len() as u8).await
}

/// The drive's objects as it maps them; where its own mapping lacks one, vivrig's mapping
/// written and read back; where the drive refuses that, an error naming what is missing.
pub(crate) async fn map_drive(
    sd: &Sd<'_>,
    log: &mut BringUp,
    mode: DriveMode,
) -> Result<DriveLayout, String> {
    let what = "backend.drive";
    let rx = read_assignment(sd, log, what, cia402::RXPDO_ASSIGN).await?;
    let tx = read_assignment(sd, log, what, cia402::TXPDO_ASSIGN).await?;
    let layout = match locate_drive(&rx, &tx, mode) {
        Ok(l) => {
            (log.drive_outputs, log.drive_inputs) = (rx, tx);
            return Ok(l);
        }
        Err(why) => why,
    };
    let (want_rx, want_tx) = mapping::drive_remap(mode);
    let refused =
        |e: String| format!("{what}: {layout}; the drive refuses vivrig's mapping instead ({e})");
    write_assignment(sd, log, what, &want_rx, true)
        .await
        .map_err(refused)?;
    write_assignment(sd, log, what, &want_tx, true)
        .await
        .map_err(refused)?;
    log.drive_remapped = true;
    let rx = read_assignment(sd, log, what, cia402::RXPDO_ASSIGN).await?;
    let tx = read_assignment(sd, log, what, cia402::TXPDO_ASSIGN).await?;
    let l = locate_drive(&rx, &tx, mode)
        .map_err(|e| format!("{what}: vivrig's mapping was written, and reads back as: {e}"))?;
    (log.drive_outputs, log.drive_inputs) = (rx, tx);
    Ok(l)
}

/// The terminal's four channels as it maps them; where its assignment lacks one, its four
/// channel PDOs assigned.
async fn map_analog(sd: &Sd<'_>, log: &mut BringUp) -> Result<AnalogLayout, String> {
    let what = "backend.analog";
    let tx = read_assignment(sd, log, what, cia402::TXPDO_ASSIGN).await?;
    let why = match locate_analog(&tx) {
        Ok(l) => {
            log.analog_inputs = tx;
            return Ok(l);
        }
        Err(why) => why,
    };
    let want = Assignment {
        assign: cia402::TXPDO_ASSIGN,
        pdos: mapping::analog_remap()
            .into_iter()
            .map(|index| Pdo {
                index,
                entries: Vec::new(),
            })
            .collect(),
    };
    write_assignment(sd, log, what, &want, false)
        .await
        .map_err(|e| format!("{what}: {why}; the terminal refuses its channel PDOs ({e})"))?;
    log.analog_reassigned = true;
    let tx = read_assignment(sd, log, what, cia402::TXPDO_ASSIGN).await?;
    let l = locate_analog(&tx)
        .map_err(|e| format!("{what}: its channel PDOs were assigned, and read back as: {e}"))?;
    log.analog_inputs = tx;
    Ok(l)
}

/// How long a drive may take to show the mode asked for in 0x6061; real drives take a few
/// of their cycles.
const MODE_TIMEOUT: Duration = Duration::from_secs(1);

/// The mode asked for in 0x6060, and 0x6061 polled until the drive shows it. A drive that
/// says (0x6502) it has no such mode is refused before.
///
/// Some drives show the mode in 0x6061 only once their process data runs (their application
/// binds to the mapped objects from SAFE-OP on). Where the drive maps 0x6061 into its inputs,
/// a display that does not follow in PRE-OP defers the check to the first exchanges in OP
/// (`BringUp::mode_deferred`), before the drive is enabled.
pub(crate) async fn set_mode(
    sd: &Sd<'_>,
    log: &mut BringUp,
    mode: DriveMode,
    layout: &DriveLayout,
) -> Result<(), String> {
    let want = mode_number(mode);
    offers_mode(sd, log, want).await?;
    sdo(sd, log, "backend.drive", cia402::MODES, 0, want).await?;
    let t0 = std::time::Instant::now();
    loop {
        match mode_shown(sd, log, want, t0).await {
            Ok(true) => return Ok(()),
            Ok(false) => std::thread::sleep(Duration::from_millis(5)),
            Err(_) if layout.mode_display.is_some() => {
                log.mode_deferred = true;
                return Ok(());
            }
            Err(e) => return Err(e),
        }
    }
}

/// The CiA 402 number of a run's mode.
pub(crate) fn mode_number(mode: DriveMode) -> i8 {
    match mode {
        DriveMode::Csv => cia402::CSV,
        DriveMode::Csp => cia402::CSP,
    }
}

/// How long a drive whose mode check was deferred may take to show the mode in its inputs.
pub(crate) const DEFERRED_MODE_TIMEOUT: Duration = Duration::from_secs(1);

/// Whether the drive lists mode `want` in 0x6502 (a drive without 0x6502 is taken at its
/// word when it shows the mode); an error names the mode where it does not.
pub(crate) async fn offers_mode(
    sd: &ethercrab::SubDeviceRef<'_, impl std::ops::Deref<Target = ethercrab::SubDevice>>,
    log: &mut BringUp,
    want: i8,
) -> Result<(), String> {
    if let Ok(modes) = retried!(log, sd.sdo_read::<u32>(cia402::SUPPORTED_MODES, 0)) {
        if modes & (1 << (want - 1)) == 0 {
            return Err(format!(
                "backend.drive: the drive does not offer {} (mode {want}): its supported modes \
                 (0x6502) are {modes:#010x}",
                mapping::mode_name(want)
            ));
        }
    }
    Ok(())
}

/// One read of 0x6061: whether it shows `want`; an error once `MODE_TIMEOUT` has passed since
/// `t0` with the mode it shows named.
pub(crate) async fn mode_shown(
    sd: &ethercrab::SubDeviceRef<'_, impl std::ops::Deref<Target = ethercrab::SubDevice>>,
    log: &mut BringUp,
    want: i8,
    t0: std::time::Instant,
) -> Result<bool, String> {
    let shown: i8 = retried!(log, sd.sdo_read(cia402::MODES_DISPLAY, 0))
        .map_err(|e| format!("backend.drive: reading the mode in force (0x6061): {e}"))?;
    log.mode_polls += 1;
    if shown == want {
        return Ok(true);
    }
    if t0.elapsed() >= MODE_TIMEOUT {
        return Err(format!(
            "backend.drive: asked for {} (mode {want}); after {:.1} s the drive still shows {} \
             (mode {shown}) in 0x6061",
            mapping::mode_name(want),
            MODE_TIMEOUT.as_secs_f64(),
            mapping::mode_name(shown)
        ));
    }
    Ok(false)
}

/// The drive's own limits: its velocity limit (0x607F) where it has one, and its quick-stop
/// deceleration (0x6085). A run's e-stop goes through the drive's quick stop, and the
/// supervisor plans its stop at that deceleration, so a run (`need_decel`) refuses a drive
/// without 0x6085; an absent one is otherwise recorded (`BringUp::limits_not_offered`).
pub(crate) async fn drive_limits(
    sd: &Sd<'_>,
    log: &mut BringUp,
    velocity_limit: u32,
    decel: u32,
    need_decel: bool,
) -> Result<(), String> {
    use ethercrab::error::{CoeAbortCode, Error as E, MailboxError};
    let limits = [
        (
            cia402::MAX_PROFILE_VELOCITY,
            velocity_limit,
            false,
            "velocity limit",
        ),
        (
            cia402::QUICK_STOP_DECEL,
            decel,
            need_decel,
            "quick-stop deceleration",
        ),
    ];
    for (index, value, needed, name) in limits {
        match retried!(log, sd.sdo_write(index, 0, value)) {
            Ok(()) => {}
            Err(E::Mailbox(MailboxError::Aborted {
                code: CoeAbortCode::NotFound,
                ..
            })) if !needed => log
                .limits_not_offered
                .push(format!("{index:#06x} ({name})")),
            Err(e) => {
                let why = if needed {
                    "; an e-stop goes through the drive's quick stop, planned at this deceleration, \
                     so a drive without it is refused"
                } else {
                    ""
                };
                return Err(format!(
                    "backend.drive: writing its {name} ({index:#06x}) over CoE: {e}{why}"
                ));
            }
        }
    }
    Ok(())
}

/// The rig file's start-up SDOs for one SubDevice, each written and read back; an error names
/// the entry (`backend.<role>.startup[i]`) and what the device said.
pub(crate) async fn write_startup(
    sd: &Sd<'_>,
    log: &mut BringUp,
    role: &str,
    list: &[StartupSdo],
) -> Result<(), String> {
    for (i, e) in list.iter().enumerate() {
        let what = format!(
            "backend.{role}.startup[{i}] ({:#06x}:{} {:?} = {})",
            e.index, e.sub, e.data_type, e.value
        );
        if !e.data_type.fits(e.value) {
            return Err(format!("{what}: the value does not fit the type"));
        }
        // each type written and read back at its own size, as the device checks it
        macro_rules! typed {
            ($t:ty) => {{
                let v = e.value as $t; // in range: checked above
                retried!(log, sd.sdo_write(e.index, e.sub, v))
                    .map_err(|err| format!("{what}: writing it over CoE: {err}"))?;
                retried!(log, sd.sdo_read::<$t>(e.index, e.sub))
                    .map(i64::from)
                    .map_err(|err| format!("{what}: reading it back over CoE: {err}"))?
            }};
        }
        let read = match e.data_type {
            SdoType::U8 => typed!(u8),
            SdoType::I8 => typed!(i8),
            SdoType::U16 => typed!(u16),
            SdoType::I16 => typed!(i16),
            SdoType::U32 => typed!(u32),
            SdoType::I32 => typed!(i32),
        };
        if read != e.value {
            return Err(format!("{what}: written, and reads back as {read}"));
        }
        log.startup_written += 1;
    }
    Ok(())
}

/// The sync-manager parameters (0x1C32 outputs, 0x1C33 inputs; ETG.1020) where the SubDevice
/// offers them: synchronisation with SYNC0 where it runs on it (2), else with the SM event
/// (1), as far as it says it supports (subindex 4), and the cycle time [ns]. What each ended
/// with is recorded; a SubDevice without them runs on the SM event as ever.
async fn set_sync_manager_parameters(
    sd: &Sd<'_>,
    log: &mut BringUp,
    role: &str,
    on_sync0: bool,
    period: Duration,
) -> Result<(), String> {
    let objects: &[u16] = if role == "drive" {
        &[cia402::SM_OUTPUT_PARAMETER, cia402::SM_INPUT_PARAMETER]
    } else {
        &[cia402::SM_INPUT_PARAMETER]
    };
    for &index in objects {
        if sd.sdo_read::<u8>(index, 0).await.is_err() {
            continue; // not offered
        }
        let what = format!("backend.{role}: {index:#06x}");
        let supported: Option<u16> = retried!(log, sd.sdo_read(index, 4)).ok();
        // bit 1: synchronous with the SM event; bits 2–3 = 01: DC SYNC0
        let dc = supported.is_none_or(|s| s & 0x0C == 0x04);
        let sm = supported.is_none_or(|s| s & 0x02 != 0);
        let mode: u16 = if on_sync0 && dc {
            2
        } else if sm {
            1
        } else {
            0
        };
        sdo(sd, log, &what, index, 1, mode).await?;
        let ns = u32::try_from(period.as_nanos()).unwrap_or(u32::MAX);
        sdo(sd, log, &what, index, 2, ns).await?;
        let shown: u16 = retried!(log, sd.sdo_read(index, 1))
            .map_err(|e| format!("{what}: reading 1 back: {e}"))?;
        log.sync_manager_parameters.push(SmParameters {
            subdevice: role.to_string(),
            object: index,
            sync_mode: shown,
            cycle_time_ns: ns,
        });
    }
    Ok(())
}

/// The bus from INIT to PRE-OP, its SubDevices found. The first frames of a process can meet
/// a cold receive thread: the start-up is retried as every exchange of the bring-up is,
/// before the bus counts as absent.
pub(crate) async fn init_group(
    md: &'static MainDevice<'static>,
    iface: &str,
    log: &mut BringUp,
) -> Result<Group<PreOp>, String> {
    let mut attempt = 0;
    loop {
        match md.init_single_group(ethercat_now).await {
            Ok(g) => return Ok(g),
            Err(ethercrab::error::Error::Timeout(_)) if attempt < PDU_RETRIES => {
                attempt += 1;
                log.pdu_retries += 1;
                std::thread::sleep(backoff(attempt));
            }
            Err(e) => {
                return Err(format!(
                    "starting the bus on {iface}: {e} (is the rig powered and cabled to this port?)"
                ))
            }
        }
    }
}

/// The ESC's process-data watchdog time register, in 100 µs (0 disables it).
pub(crate) const WATCHDOG_REGISTER: u16 = 0x0420;

/// The working counter a group's process-data exchange must return: 2 for each SubDevice's
/// outputs (written), 1 for its inputs (read).
pub(crate) fn expected_wkc(md: &'static MainDevice<'static>, group: &OpGroup) -> u16 {
    with_group!(group, g => {
        g.iter(md)
            .map(|sd| {
                let io = sd.io_raw();
                2 * u16::from(!io.outputs().is_empty()) + u16::from(!io.inputs().is_empty())
            })
            .sum()
    })
}

pub(crate) fn watchdog_counts(seconds: f64) -> u16 {
    (seconds / 100e-6).round().clamp(1.0, 65535.0) as u16
}

/// A bus brought up for a run.
pub struct Up {
    pub md: &'static MainDevice<'static>,
    pub group: OpGroup,
    pub expected_wkc: u16,
    pub dc: DcState,
    pub drive: DriveLayout,
    pub analog: AnalogLayout,
    pub log: BringUp,
}

/// `f`, with a panic inside ethercrab turned into an error: ethercrab 0.7.1 asserts that no
/// CoE emergency message arrives in answer to an SDO, and a drive that faults during the
/// bring-up sends one.
pub(crate) fn guarded<T>(what: &str, f: impl FnOnce() -> Result<T, String>) -> Result<T, String> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).unwrap_or_else(|p| {
        let why = p
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| p.downcast_ref::<&str>().copied())
            .unwrap_or("a panic");
        Err(format!(
            "{what}: the EtherCAT stack stopped ({why}); a SubDevice may have sent an emergency \
             message in answer to an SDO"
        ))
    })
}

/// Bring the bus to OP as the rig file describes it: the group in OP, where each SubDevice
/// maps the loop's objects, and the working counter its exchange must return. An error says
/// what did not match.
/// The bus brought up for a run. Where the rig file states the lead, the drive's factor
/// group fills in `cfg`'s scaling (`BringUp::factor_group`).
pub fn bring_up(cfg: &mut BusConfig) -> Result<Up, String> {
    guarded("bringing the bus up", || bring_up_unguarded(cfg))
}

fn bring_up_unguarded(cfg: &mut BusConfig) -> Result<Up, String> {
    let s = &cfg.scaling;
    if cfg.lead.is_none()
        && !(s.counts_per_metre > 0.0 && s.velocity_counts_per_metre_per_second > 0.0)
    {
        return Err(
            "backend: the scaling's counts must be > 0, or a lead given for the drive's \
                    factor group to set them"
                .into(),
        );
    }
    let md = maindevice(&cfg.interface, cfg.frame_timeout, cfg.priority)?;
    let mut log = BringUp::default();
    let (group, dc, drive_layout, analog_layout) = block_on(async {
        let group = init_group(md, &cfg.interface, &mut log).await?;
        for (role, want) in [("drive", &cfg.drive), ("analog", &cfg.analog)] {
            let sd = group.subdevice(md, want.position).map_err(|_| {
                format!(
                    "backend.{role}.position = {}: the bus has {} SubDevice(s)",
                    want.position,
                    group.len()
                )
            })?;
            let id = sd.identity();
            if id.vendor_id != want.vendor || id.product_id != want.product {
                return Err(format!(
                    "backend.{role}: SubDevice {} is vendor {:#010x} product {:#010x} ({}); the rig \
                     file expects vendor {:#010x} product {:#010x}",
                    want.position, id.vendor_id, id.product_id, sd.name(), want.vendor, want.product
                ));
            }
        }
        let drive = group
            .subdevice(md, cfg.drive.position)
            .map_err(|e| e.to_string())?;
        let drive_layout = map_drive(&drive, &mut log, cfg.mode).await?;
        write_startup(&drive, &mut log, "drive", &cfg.drive.startup).await?;
        if let Some(lead) = cfg.lead {
            let sc = &mut cfg.rig.scaling;
            let (position, velocity) = (
                &mut sc.counts_per_metre,
                &mut sc.velocity_counts_per_metre_per_second,
            );
            crate::factor::fill_scales(&drive, &mut log, lead, position, velocity).await?;
        }
        let vel = cfg.scaling.velocity_counts_per_metre_per_second;
        set_mode(&drive, &mut log, cfg.mode, &drive_layout).await?;
        // the velocity limit in velocity units, the deceleration in velocity units per second
        let counts = |v: f64| (v * vel).round().clamp(0.0, f64::from(u32::MAX)) as u32;
        let (vmax, decel) = (counts(cfg.max_velocity), counts(cfg.quick_stop_decel));
        drive_limits(&drive, &mut log, vmax, decel, true).await?;
        // with a homing, the process data of the homing would arm the watchdog, and the
        // time until the run's own exchanges begin could trip it: it is set when they begin
        // (`Up::watchdog_deferred`); the drive is switched off meanwhile
        let wd = if cfg.homing.is_some() {
            0
        } else {
            watchdog_counts(cfg.watchdog)
        };
        retried!(log, drive.register_write(WATCHDOG_REGISTER, wd))
            .map_err(|e| format!("backend.drive: setting the sync-manager watchdog: {e}"))?;
        let analog = group
            .subdevice(md, cfg.analog.position)
            .map_err(|e| e.to_string())?;
        let analog_layout = map_analog(&analog, &mut log).await?;
        write_startup(&analog, &mut log, "analog", &cfg.analog.startup).await?;
        let offering: Vec<usize> = group
            .iter(md)
            .enumerate()
            // SYNC0 needs the enhanced activation registers; a clock that only latches
            // receive times still takes part in the delay measurement, not in SYNC0
            .filter(|(_, sd)| sd.dc_support().enhanced())
            .map(|(i, _)| i)
            .collect();
        let period = Duration::from_secs_f64(cfg.period);
        let on_sync0 = |pos: usize| cfg.distributed_clocks && offering.contains(&pos);
        set_sync_manager_parameters(
            &drive,
            &mut log,
            "drive",
            on_sync0(cfg.drive.position),
            period,
        )
        .await?;
        set_sync_manager_parameters(
            &analog,
            &mut log,
            "analog",
            on_sync0(cfg.analog.position),
            period,
        )
        .await?;
        let to_op = |e: ethercrab::error::Error| format!("taking the bus to OP: {e}");
        if !cfg.distributed_clocks || offering.is_empty() {
            let why = if cfg.distributed_clocks {
                "no SubDevice offers distributed clocks with SYNC"
            } else {
                "backend.distributed_clocks = false"
            };
            let dc = DcState {
                sync0_period: None,
                synced: Vec::new(),
                why_not: Some(why.into()),
            };
            let group = OpGroup::Plain(group.into_op(md).await.map_err(to_op)?);
            return Ok((group, dc, drive_layout, analog_layout));
        }
        let mut group = group;
        for (i, mut sd) in group.iter_mut(md).enumerate() {
            if offering.contains(&i) {
                sd.set_dc_sync(DcSync::Sync0);
            }
        }
        let synced = group
            .into_pre_op_pdi(md)
            .await
            .map_err(to_op)?
            .configure_dc_sync(
                md,
                DcConfiguration {
                    // the first pulse after the rest of the start-up, and process data
                    // half a cycle after SYNC0, where it is furthest from the next one
                    start_delay: Duration::from_millis(100),
                    sync0_period: period,
                    sync0_shift: period / 2,
                },
            )
            .await
            .map_err(|e| format!("configuring distributed clocks (SYNC0): {e}"))?
            .into_op(md)
            .await
            .map_err(to_op)?;
        let dc = DcState {
            sync0_period: Some(cfg.period),
            synced: offering,
            why_not: None,
        };
        Ok((OpGroup::Synced(synced), dc, drive_layout, analog_layout))
    })?;
    let expected_wkc = expected_wkc(md, &group);
    let sizes = with_group!(&group, g => {
        let d = g.subdevice(md, cfg.drive.position).map_err(|e| e.to_string())?;
        let a = g.subdevice(md, cfg.analog.position).map_err(|e| e.to_string())?;
        let (dio, aio) = (d.io_raw(), a.io_raw());
        (dio.outputs().len(), dio.inputs().len(), aio.inputs().len())
    });
    let mapped = (
        drive_layout.out_bytes,
        drive_layout.in_bytes,
        analog_layout.in_bytes,
    );
    if sizes != mapped {
        return Err(format!(
            "the bus maps {} output and {} input bytes for the drive and {} for the analog \
             terminal; their PDO mappings say {}, {} and {}",
            sizes.0, sizes.1, sizes.2, mapped.0, mapped.1, mapped.2
        ));
    }
    if let Some(h) = cfg.homing {
        log.homing = Some(crate::homing::home(
            md,
            &group,
            cfg,
            h,
            &drive_layout,
            &mut log,
        )?);
    }
    Ok(Up {
        md,
        group,
        expected_wkc,
        dc,
        drive: drive_layout,
        analog: analog_layout,
        log,
    })
}
