//! `vivrig bus commission`: one drive brought up alone and moved out and back, as a lab does
//! on an axis commissioning screen before it cables a rig. No analog terminal is needed and
//! no run loop takes part: this is the drive, its mapping, its mode, its scaling and its
//! following, measured on its own position.
//!
//! The move is a trapezoid in velocity (`accel`, `speed`) to +`move_m`, a hold, and the same
//! back. Limits around it: the following error (integrated command − position) within
//! `following_window`, the position within `move_m` + `following_window` of the start, and
//! the drive's own velocity limit (0x607F) at twice `speed`. Outside any of them, or on the
//! drive's fault bit, the drive is quick-stopped and the report says why.

use ethercrab::subdevice_group::PreOp;
use futures_lite::future::block_on;
use vivrig_core::cia402::{self, SW_FAULT};
use vivrig_core::config::ethercat::{DriveMode, StartupSdo};
use vivrig_core::Error;

use crate::axis::Axis;
use crate::mapping::mode_name;
use crate::master::{self, with_group, BringUp, Group, OpGroup};

const COMMISSION_FRAME_TIMEOUT_S: f64 = 0.02;

/// What `vivrig bus commission` is asked to do.
#[derive(Clone, Debug, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CommissionConfig {
    pub interface: String,
    /// The drive's position on the bus (0 next to the MainDevice).
    pub position: usize,
    /// Position units per metre and velocity units per m/s; 0 to take them from the drive's
    /// factor group with `lead` (a velocity scale above 0 is then the one stated).
    pub counts_per_metre: f64,
    pub velocity_counts_per_metre_per_second: f64,
    /// The slide's travel per output-shaft revolution [m], where the scaling comes from the
    /// drive's factor group.
    #[serde(default)]
    pub lead: Option<f64>,
    #[serde(default)]
    pub mode: DriveMode,
    #[serde(default)]
    pub startup: Vec<StartupSdo>,
    /// The move out and back [m], its cruise speed [m/s] and acceleration [m/s²].
    pub move_m: f64,
    pub speed: f64,
    pub accel: f64,
    /// The cycle [s] and the largest following error [m] allowed.
    pub period: f64,
    pub following_window: f64,
    /// The identity the drive must show (from a rig file or an ESI file), if any.
    #[serde(default)]
    pub expect_vendor: Option<u32>,
    #[serde(default)]
    pub expect_product: Option<u32>,
}

/// The drive as its SII names it.
#[derive(Debug, serde::Serialize, schemars::JsonSchema)]
pub struct DriveIdentity {
    pub vendor: String,
    pub product: String,
    pub revision: String,
    pub serial: u32,
    pub name: String,
}

/// What a commissioning found: the lines of an axis commissioning screen.
#[derive(Debug, serde::Serialize, schemars::JsonSchema)]
pub struct CommissionReport {
    pub identity: DriveIdentity,
    /// The mode the drive showed in 0x6061, by number and name.
    pub mode_in_force: i8,
    pub mode_name: String,
    /// Whether vivrig wrote its own PDO mapping (the drive's own lacked an object).
    pub remapped: bool,
    /// The drive's PDO assignment as used: each PDO with its entries, `index:sub (bits)`.
    pub outputs: Vec<String>,
    pub inputs: Vec<String>,
    /// The drive's own position at the end of the move out, and at the end, from the start [m].
    pub moved_m: f64,
    pub returned_m: f64,
    /// Largest |integrated command − position| over the move [m]: the drive's lag and its
    /// following together.
    pub max_following_error_m: f64,
    /// Velocity actual (0x606C) against the command, over the cruise: RMS and largest [m/s];
    /// None where the drive does not map 0x606C.
    pub velocity_error_rms_m_s: Option<f64>,
    pub velocity_error_max_m_s: Option<f64>,
    /// Why the move was cut short, if it was: a drive fault with its code and meaning, or a
    /// limit.
    pub stopped: Option<String>,
    /// The drive's error code (0x603F) at the end, and its meaning.
    pub error_code: String,
    pub cycles: u64,
    pub pdu_retries: u32,
    pub mode_polls: u32,
    /// The mode was checked in the drive's inputs in OP (it showed it only then).
    pub mode_deferred: bool,
    /// The limits the drive has no object for.
    pub limits_not_offered: Vec<String>,
    /// The drive's factor group and the scaling taken from it, where a lead was given.
    pub factor_group: Option<crate::factor::FactorGroup>,
    /// The drive's CoE emergency messages, timed from its first exchange in OP.
    pub emergencies: Vec<crate::emcy::Emergency>,
}

/// Velocity of a trapezoid move of `dist` [m] at `speed` and `accel`, `t` after its start,
/// and whether it is over.
fn trapezoid(t: f64, dist: f64, speed: f64, accel: f64) -> (f64, bool) {
    let (d, sign) = (dist.abs(), dist.signum());
    // a move too short to reach its speed is a triangle
    let vpeak = speed.min((d * accel).sqrt());
    let ta = vpeak / accel;
    let tc = if vpeak > 0.0 {
        (d - vpeak * ta) / vpeak
    } else {
        0.0
    };
    let total = 2.0 * ta + tc;
    let v = if t < ta {
        accel * t
    } else if t < ta + tc {
        vpeak
    } else if t < total {
        accel * (total - t)
    } else {
        0.0
    };
    (sign * v, t >= total)
}

/// Bring the drive at `cfg.position` up alone, move it out and back, bring it down.
pub fn commission(cfg: &CommissionConfig) -> Result<CommissionReport, Error> {
    check(cfg).map_err(|m| Error::config("bus commission", m))?;
    master::guarded("commissioning", || run(cfg)).map_err(|e| Error::bus("EtherCAT", e))
}

fn check(cfg: &CommissionConfig) -> Result<(), String> {
    // with a lead the scales come from the drive (a velocity scale of 0: its position unit
    // per second)
    let from_drive = |v: f64| {
        if cfg.lead.is_some() && v == 0.0 {
            1.0
        } else {
            v
        }
    };
    let positive = [
        ("counts_per_m", from_drive(cfg.counts_per_metre)),
        (
            "velocity counts per m/s",
            from_drive(cfg.velocity_counts_per_metre_per_second),
        ),
        ("lead", cfg.lead.unwrap_or(1.0)),
        ("speed", cfg.speed),
        ("accel", cfg.accel),
        ("period", cfg.period),
        ("following window", cfg.following_window),
    ];
    for (name, v) in positive {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!("{name} = {v}: allowed > 0"));
        }
    }
    if !(cfg.move_m.is_finite() && cfg.move_m.abs() <= 1.0) {
        return Err(format!("move = {} m: allowed -1 to 1 m", cfg.move_m));
    }
    Ok(())
}

fn run(asked: &CommissionConfig) -> Result<CommissionReport, String> {
    let mut resolved = asked.clone();
    let cfg = &mut resolved;
    // no loop deadline here: a frame may take 20 ms before it counts as lost, so that a late
    // answer on a loaded machine is waited for, not retried and then met by a stale reply
    let md = master::maindevice(&cfg.interface, COMMISSION_FRAME_TIMEOUT_S, 0)?;
    let mut log = BringUp::default();
    let (group, identity, layout) = block_on(async {
        let group: Group<PreOp> = master::init_group(md, &cfg.interface, &mut log).await?;
        let sd = group.subdevice(md, cfg.position).map_err(|_| {
            format!(
                "--drive {}: the bus has {} SubDevice(s)",
                cfg.position,
                group.len()
            )
        })?;
        let id = sd.identity();
        let differs = |want: Option<u32>, got: u32| want.is_some_and(|w| w != got);
        if differs(cfg.expect_vendor, id.vendor_id) || differs(cfg.expect_product, id.product_id) {
            return Err(format!(
                "SubDevice {} is vendor {:#010x} product {:#010x} ({}); expected vendor {} product {}",
                cfg.position,
                id.vendor_id,
                id.product_id,
                sd.name(),
                cfg.expect_vendor.map_or("any".into(), |v| format!("{v:#010x}")),
                cfg.expect_product.map_or("any".into(), |v| format!("{v:#010x}")),
            ));
        }
        let identity = DriveIdentity {
            vendor: format!("{:#010x}", id.vendor_id),
            product: format!("{:#010x}", id.product_id),
            revision: format!("{:#010x}", id.revision),
            serial: id.serial,
            name: sd.name().to_string(),
        };
        let layout = master::map_drive(&sd, &mut log, cfg.mode).await?;
        master::write_startup(&sd, &mut log, "drive", &cfg.startup).await?;
        if let Some(lead) = cfg.lead {
            let (position, velocity) = (
                &mut cfg.counts_per_metre,
                &mut cfg.velocity_counts_per_metre_per_second,
            );
            crate::factor::fill_scales(&sd, &mut log, lead, position, velocity).await?;
        }
        master::set_mode(&sd, &mut log, cfg.mode, &layout).await?;
        let vel = |v: f64| {
            (v * cfg.velocity_counts_per_metre_per_second)
                .round()
                .clamp(0.0, f64::from(u32::MAX)) as u32
        };
        // the drive's own limits around the move, where it has them: twice its speed, ten
        // times its acceleration
        master::drive_limits(
            &sd,
            &mut log,
            vel(2.0 * cfg.speed),
            vel(10.0 * cfg.accel),
            false,
        )
        .await?;
        sd.register_write(master::WATCHDOG_REGISTER, master::watchdog_counts(0.1))
            .await
            .map_err(|e| format!("setting the sync-manager watchdog: {e}"))?;
        let op = group
            .into_op(md)
            .await
            .map_err(|e| format!("taking the bus to OP: {e}"))?;
        Ok::<_, String>((op, identity, layout))
    })?;
    let shown: i8 = match cfg.mode {
        DriveMode::Csv => cia402::CSV,
        DriveMode::Csp => cia402::CSP,
    };
    let op = OpGroup::Plain(group);
    let csp = cfg.mode == DriveMode::Csp;
    let mut ax = Axis::new(md, &op, cfg.position, &layout, shown, cfg.period);
    let deferred = log.mode_deferred;
    let moved = (|| -> Result<_, String> {
        if deferred {
            ax.await_mode(shown)?;
        }
        ax.switch_on()?;
        let start = ax.actual;
        let mut target_position = f64::from(start);
        ax.target = if csp { start } else { 0 };
        ax.command_until(0x000F, 0x27, "operation enabled")?;
        let cpm = cfg.counts_per_metre;
        let to_m = |c: i32| f64::from(c.wrapping_sub(start)) / cpm;
        let mut commanded = 0.0f64; // [m] from the start
        let (mut worst, mut vsum, mut vn, mut vmax) = (0.0f64, 0.0f64, 0u64, 0.0f64);
        let mut moved_m = 0.0;
        let mut stopped = None;
        let hold = (0.3 / cfg.period).ceil() as u32;
        'legs: for (leg, dist) in [cfg.move_m, -cfg.move_m].into_iter().enumerate() {
            let mut t = 0.0;
            let mut held = 0;
            loop {
                let (v, over) = trapezoid(t, dist, cfg.speed, cfg.accel);
                if over {
                    held += 1;
                    if held > hold {
                        break;
                    }
                }
                commanded += v * cfg.period;
                target_position += v * cfg.period * cpm;
                ax.target = if csp {
                    target_position.round() as i32
                } else {
                    (v * cfg.velocity_counts_per_metre_per_second).round() as i32
                };
                ax.cycle()?;
                t += cfg.period;
                let y = to_m(ax.actual);
                worst = worst.max((commanded - y).abs());
                if let (Some(va), true) = (ax.velocity, (v.abs() - cfg.speed).abs() < 1e-12) {
                    let e = f64::from(va) / cfg.velocity_counts_per_metre_per_second - v;
                    (vsum, vn, vmax) = (vsum + e * e, vn + 1, vmax.max(e.abs()));
                }
                let why = if ax.status & SW_FAULT != 0 {
                    Some(format!(
                        "drive fault {:#06x} ({})",
                        ax.error_code,
                        cia402::error_code_meaning(ax.error_code)
                    ))
                } else if (commanded - y).abs() > cfg.following_window {
                    Some(format!(
                        "following error {:.4} m beyond the window {} m",
                        (commanded - y).abs(),
                        cfg.following_window
                    ))
                } else if y.abs() > cfg.move_m.abs() + cfg.following_window {
                    Some(format!("position {y:.4} m beyond the move and its window"))
                } else {
                    None
                };
                if why.is_some() {
                    stopped = why;
                    break 'legs;
                }
            }
            if leg == 0 {
                moved_m = to_m(ax.actual);
            }
        }
        if stopped.is_some() {
            // the drive's quick stop, held until it has come to rest
            ax.cw = 0x0002;
            for _ in 0..(1.0 / cfg.period) as u32 {
                ax.cycle()?;
            }
        }
        let returned_m = to_m(ax.actual);
        let vel = (vn > 0).then(|| ((vsum / vn as f64).sqrt(), vmax));
        Ok((moved_m, returned_m, worst, vel, stopped))
    })();
    // down whatever happened: shutdown, then the bus to INIT
    ax.target = 0;
    let _ = ax.command_until(0x0006, 0x21, "ready to switch on");
    let (error_code, cycles) = (ax.error_code, ax.cycles);
    let emergencies = std::mem::take(&mut ax.emergencies);
    let _ = block_on(async {
        with_group!(op, g => {
            let g = g.into_safe_op(md).await?;
            let g = g.into_pre_op(md).await?;
            g.into_init(md).await.map(|_| ())
        })
    });
    let (moved_m, returned_m, worst, vel, stopped) = moved?;
    let describe = |a: &crate::mapping::Assignment| -> Vec<String> {
        a.pdos
            .iter()
            .map(|p| {
                let e: Vec<String> = p
                    .entries
                    .iter()
                    .map(|e| format!("{:#06x}:{} ({} bits)", e >> 16, (e >> 8) & 0xFF, e & 0xFF))
                    .collect();
                format!("{:#06x}: {}", p.index, e.join(", "))
            })
            .collect()
    };
    Ok(CommissionReport {
        identity,
        mode_in_force: shown,
        mode_name: mode_name(shown).to_string(),
        remapped: log.drive_remapped,
        outputs: describe(&log.drive_outputs),
        inputs: describe(&log.drive_inputs),
        moved_m,
        returned_m,
        max_following_error_m: worst,
        velocity_error_rms_m_s: vel.map(|v| v.0),
        velocity_error_max_m_s: vel.map(|v| v.1),
        stopped,
        error_code: format!(
            "{error_code:#06x} ({})",
            cia402::error_code_meaning(error_code)
        ),
        cycles,
        pdu_retries: log.pdu_retries,
        mode_polls: log.mode_polls,
        mode_deferred: log.mode_deferred,
        limits_not_offered: log.limits_not_offered,
        factor_group: log.factor_group,
        emergencies,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The trapezoid, integrated at 1 ms, travels its distance and ends at rest.
    #[test]
    fn the_move_travels_its_distance_as_a_trapezoid_or_a_triangle() {
        for (dist, speed, accel) in [(0.02, 0.05, 0.5), (-0.02, 0.05, 0.5), (0.002, 0.05, 0.5)] {
            let (mut x, mut t, mut vmax) = (0.0, 0.0, 0.0f64);
            loop {
                let (v, over) = trapezoid(t, dist, speed, accel);
                if over {
                    break;
                }
                x += v * 1e-3;
                vmax = vmax.max(v.abs());
                t += 1e-3;
            }
            assert!((x - dist).abs() < 1e-4, "{dist}: {x}");
            assert!(vmax <= speed + 1e-12);
        }
        // 2 mm at 0.5 m/s² cannot reach 0.05 m/s: a triangle peaking at sqrt(d a) after
        // sqrt(d / a)
        let peak = (0.002f64 * 0.5).sqrt();
        let (v, _) = trapezoid((0.002f64 / 0.5).sqrt() - 1e-9, 0.002, 0.05, 0.5);
        assert!((v - peak).abs() < 1e-6, "{v} against {peak}");
    }
}
