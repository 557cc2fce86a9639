//! The EtherCAT MainDevice on ethercrab: one per process, its receive thread, the bus
//! start-up for a run (identity checks against the rig file, PDO mapping over CoE, mode 9
//! set and read back, the drive's limits and watchdog) and the bus scan. The cyclic
//! exchange of a run is `cyclic`.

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

fn maindevice(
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
            for assign in [cia402::RXPDO_ASSIGN, cia402::TXPDO_ASSIGN] {
                let n: u8 = sd.sdo_read(assign, 0).await.unwrap_or(0);
                for i in 1..=n {
                    let pdo: u16 = sd.sdo_read(assign, i).await.map_err(|e| e.to_string())?;
                    let m: u8 = sd.sdo_read(pdo, 0).await.map_err(|e| e.to_string())?;
                    let mut entries = Vec::new();
                    for j in 1..=m {
                        let e: u32 = sd.sdo_read(pdo, j).await.map_err(|e| e.to_string())?;
                        entries.push(format!(
                            "{:#06x}:{:#04x} ({} bits)",
                            e >> 16,
                            (e >> 8) & 0xFF,
                            e & 0xFF
                        ));
                    }
                    pdos.push(ScanPdo {
                        direction: if assign == cia402::RXPDO_ASSIGN {
                            "outputs"
                        } else {
                            "inputs"
                        },
                        pdo: format!("{pdo:#06x}"),
                        entries,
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

async fn sdo<T: ethercrab::EtherCrabWireWrite + Copy>(
    sd: &ethercrab::SubDeviceRef<'_, impl core::ops::Deref<Target = ethercrab::SubDevice>>,
    what: &str,
    index: u16,
    sub: u8,
    value: T,
) -> Result<(), String> {
    sd.sdo_write(index, sub, value)
        .await
        .map_err(|e| format!("{what}: writing {index:#06x}:{sub} over CoE: {e}"))
}

/// Bring the bus to OP as the rig file describes it: the group in OP and the working counter
/// its exchange must return. An error says what did not match.
pub fn bring_up(
    cfg: &BusConfig,
) -> Result<(&'static MainDevice<'static>, OpGroup, u16, DcState), String> {
    let md = maindevice(&cfg.interface, cfg.frame_timeout, cfg.priority)?;
    let cpm = cfg.scaling.counts_per_metre;
    let (group, dc) = block_on(async {
        // the first frames of a process can meet a cold receive thread: try the start-up
        // three times before calling the bus absent
        let mut attempt = 0;
        let group: Group<PreOp> = loop {
            match md.init_single_group(ethercat_now).await {
                Ok(g) => break g,
                Err(ethercrab::error::Error::Timeout(_)) if attempt < 2 => attempt += 1,
                Err(e) => {
                    return Err(format!(
                        "starting the bus on {}: {e} (is the rig powered and cabled to this port?)",
                        cfg.interface
                    ))
                }
            }
        };
        for (role, want) in [("drive", cfg.drive), ("analog", cfg.analog)] {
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
        // the PDO mapping this backend reads, set over CoE in PRE-OP
        sdo(&drive, "drive", 0x1C12, 0, 0u8).await?;
        sdo(&drive, "drive", 0x1600, 0, 0u8).await?;
        sdo(&drive, "drive", 0x1600, 1, 0x6040_0010u32).await?;
        sdo(&drive, "drive", 0x1600, 2, 0x60FF_0020u32).await?;
        sdo(&drive, "drive", 0x1600, 0, 2u8).await?;
        sdo(&drive, "drive", 0x1C12, 1, 0x1600u16).await?;
        sdo(&drive, "drive", 0x1C12, 0, 1u8).await?;
        sdo(&drive, "drive", 0x1C13, 0, 0u8).await?;
        sdo(&drive, "drive", 0x1A00, 0, 0u8).await?;
        for (i, m) in [0x6041_0010u32, 0x6064_0020, 0x606C_0020, 0x603F_0010]
            .iter()
            .enumerate()
        {
            sdo(&drive, "drive", 0x1A00, i as u8 + 1, *m).await?;
        }
        sdo(&drive, "drive", 0x1A00, 0, 4u8).await?;
        sdo(&drive, "drive", 0x1C13, 1, 0x1A00u16).await?;
        sdo(&drive, "drive", 0x1C13, 0, 1u8).await?;
        sdo(&drive, "drive", cia402::MODES, 0, cia402::CSV).await?;
        let shown: i8 = drive
            .sdo_read(cia402::MODES_DISPLAY, 0)
            .await
            .map_err(|e| format!("drive: reading the mode in force (0x6061): {e}"))?;
        if shown != cia402::CSV {
            return Err(format!(
                "drive: asked for cyclic synchronous velocity (mode 9), the drive shows mode {shown}"
            ));
        }
        let counts = |v: f64| (v * cpm).round().clamp(0.0, f64::from(u32::MAX)) as u32;
        sdo(
            &drive,
            "drive",
            cia402::MAX_PROFILE_VELOCITY,
            0,
            counts(cfg.max_velocity),
        )
        .await?;
        sdo(
            &drive,
            "drive",
            cia402::QUICK_STOP_DECEL,
            0,
            counts(cfg.quick_stop_decel),
        )
        .await?;
        let wd = (cfg.watchdog / 100e-6).round().clamp(1.0, 65535.0) as u16;
        drive
            .register_write(0x0420u16, wd)
            .await
            .map_err(|e| format!("drive: setting the sync-manager watchdog: {e}"))?;
        let analog = group
            .subdevice(md, cfg.analog.position)
            .map_err(|e| e.to_string())?;
        sdo(&analog, "analog", 0x1C13, 0, 0u8).await?;
        for n in 0..4u16 {
            sdo(&analog, "analog", 0x1C13, n as u8 + 1, 0x1A00 + n).await?;
        }
        sdo(&analog, "analog", 0x1C13, 0, 4u8).await?;
        let offering: Vec<usize> = group
            .iter(md)
            .enumerate()
            // SYNC0 needs the enhanced activation registers; a clock that only latches
            // receive times still takes part in the delay measurement, not in SYNC0
            .filter(|(_, sd)| sd.dc_support().enhanced())
            .map(|(i, _)| i)
            .collect();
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
            return Ok((OpGroup::Plain(group.into_op(md).await.map_err(to_op)?), dc));
        }
        let mut group = group;
        for (i, mut sd) in group.iter_mut(md).enumerate() {
            if offering.contains(&i) {
                sd.set_dc_sync(DcSync::Sync0);
            }
        }
        let period = Duration::from_secs_f64(cfg.period);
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
        Ok((OpGroup::Synced(synced), dc))
    })?;
    let mut expected_wkc = 0u16;
    let (drive_in, analog_in) = with_group!(&group, g => {
        for sd in g.iter(md) {
            let io = sd.io_raw();
            expected_wkc += if io.outputs().is_empty() { 0 } else { 2 }
                + if io.inputs().is_empty() { 0 } else { 1 };
        }
        let d = g.subdevice(md, cfg.drive.position).map_err(|e| e.to_string())?;
        let a = g.subdevice(md, cfg.analog.position).map_err(|e| e.to_string())?;
        let dl = d.io_raw().inputs().len();
        let al = a.io_raw().inputs().len();
        (dl, al)
    });
    if drive_in != 12 || analog_in != 16 {
        return Err(format!(
            "the bus maps {drive_in} input bytes for the drive and {analog_in} for the analog terminal; \
             this backend needs 12 and 16"
        ));
    }
    Ok((md, group, expected_wkc, dc))
}
