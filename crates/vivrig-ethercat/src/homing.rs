//! Homing before a run (CiA 402 homing mode 6), where the rig file asks for one: on a drive
//! with an incremental encoder the position reads 0 wherever it powered on, and the travel
//! limits mean nothing until a homing sets the frame.
//!
//! In OP, on the thread that brought the bus up: the method (0x6098) and the home offset
//! (0x607C, what the position reads at the home) written, mode 6 set, the drive enabled. If
//! its statusword shows "homing attained" (bit 12) already, it was homed in this power cycle
//! and is not homed again; otherwise bit 4 of the controlword starts the homing, and bit 12
//! (attained) or bit 13 (error) ends it. The drive is then switched off and set back to the
//! run's mode. A homing that fails or does not end is an error, and the run does not start:
//! no motion before the axis is homed. The drive's watchdog stays off from the homing until
//! the run's first exchange sets it (the drive is switched off meanwhile), so the time between
//! the two cannot trip it.

use std::time::{Duration, Instant};

use futures_lite::future::block_on;
use vivrig_core::cia402;
use vivrig_core::config::ethercat::{DriveMode, Homing};

use crate::axis::Axis;
use crate::mapping::DriveLayout;
use crate::master::{mode_shown, offers_mode, sdo, with_group, BringUp, BusConfig, OpGroup};

/// How long a homing may take: a real drive's search for its switch runs for seconds.
const HOMING_TIMEOUT: Duration = Duration::from_secs(30);

/// A homing as the record keeps it.
#[derive(Clone, Debug, serde::Serialize)]
pub struct HomingLog {
    pub method: i8,
    /// The home offset written (0x607C) [position units] and what it stands for [m].
    pub home_offset_counts: i32,
    pub home_position_m: f64,
    /// The drive showed "homing attained" before vivrig asked: homed in this power cycle.
    pub already_homed: bool,
    /// The drive's position once homed [m], in the homed frame.
    pub position_m: f64,
    pub cycles: u64,
}

pub(crate) fn home(
    md: &'static ethercrab::MainDevice<'static>,
    group: &OpGroup,
    cfg: &BusConfig,
    h: Homing,
    layout: &DriveLayout,
    log: &mut BringUp,
) -> Result<HomingLog, String> {
    let cpm = cfg.scaling.counts_per_metre;
    let offset = (h.position * cpm).round() as i32;
    let run_mode = match cfg.mode {
        DriveMode::Csv => cia402::CSV,
        DriveMode::Csp => cia402::CSP,
    };
    let pos = cfg.drive.position;
    let mut ax = Axis::new(md, group, pos, layout, cia402::HOMING, cfg.period);
    // SDOs between exchanges, on the same thread
    with_group!(group, g => {
        let sd = g.subdevice(md, pos).map_err(|e| e.to_string())?;
        block_on(async {
            offers_mode(&sd, log, cia402::HOMING).await?;
            sdo(&sd, log, "backend.homing", cia402::HOMING_METHOD, 0, h.method).await?;
            sdo(&sd, log, "backend.homing", cia402::HOME_OFFSET, 0, offset).await?;
            sdo(&sd, log, "backend.homing", cia402::MODES, 0, cia402::HOMING).await
        })
    })?;
    // the mode asked for in force, the drive's process data flowing meanwhile
    let to = |ax: &mut Axis<'_>, log: &mut BringUp, want: i8| -> Result<(), String> {
        ax.mode = want;
        if want != cia402::HOMING {
            with_group!(group, g => {
                let sd = g.subdevice(md, pos).map_err(|e| e.to_string())?;
                block_on(sdo(&sd, log, "backend.drive", cia402::MODES, 0, want))
            })?;
        }
        let t0 = Instant::now();
        loop {
            ax.cycle()?;
            let shown = with_group!(group, g => {
                let sd = g.subdevice(md, pos).map_err(|e| e.to_string())?;
                block_on(mode_shown(&sd, log, want, t0))
            })?;
            if shown {
                return Ok(());
            }
        }
    };
    to(&mut ax, log, cia402::HOMING)?;
    ax.switch_on()?;
    ax.command_until(0x000F, 0x27, "operation enabled, for the homing")?;
    ax.cycle()?;
    let attained = |s: u16| s & cia402::SW_HOMING_ATTAINED != 0;
    let already_homed = attained(ax.status) && ax.status & cia402::SW_TARGET_REACHED != 0;
    if !already_homed {
        ax.cw = 0x001F; // enable operation, with bit 4: start the homing
        let t0 = Instant::now();
        loop {
            ax.cycle()?;
            if ax.status & cia402::SW_HOMING_ERROR != 0 {
                let _ = ax.command_until(0x0006, 0x21, "ready to switch on");
                return Err(format!(
                    "backend.homing: the drive reports a homing error with method {} (statusword \
                     {:#06x}); the run does not start unhomed",
                    h.method, ax.status
                ));
            }
            if attained(ax.status) {
                break;
            }
            if t0.elapsed() > HOMING_TIMEOUT {
                let _ = ax.command_until(0x0006, 0x21, "ready to switch on");
                return Err(format!(
                    "backend.homing: method {} did not end within {} s (statusword {:#06x})",
                    h.method,
                    HOMING_TIMEOUT.as_secs(),
                    ax.status
                ));
            }
        }
    }
    ax.cw = 0x000F;
    ax.cycle()?;
    let position_m = f64::from(ax.actual) / cpm;
    ax.command_until(0x0006, 0x21, "ready to switch on, after the homing")?;
    to(&mut ax, log, run_mode)?;
    Ok(HomingLog {
        method: h.method,
        home_offset_counts: offset,
        home_position_m: h.position,
        already_homed,
        position_m,
        cycles: ax.cycles,
    })
}
