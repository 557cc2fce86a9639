//! The drive's scaling read from its CiA 402 factor group, for a rig file that states the
//! slide's travel per output-shaft revolution (`lead_m_per_rev`) instead of counts per metre.
//!
//! The feed constant (0x6092) is the position units one output-shaft revolution moves the
//! slide, so with the lead L [m per revolution] the position scale is
//! `0x6092:1 / (0x6092:2 · L)` position units per metre. Its velocity unit is a position unit
//! per second, as CiA 402 has it where the velocity factor (0x6096) is 1:1 or absent; another
//! velocity factor is refused unless the rig file states the velocity scale. The encoder
//! resolution (0x608F) and gear ratio (0x6091) are read where offered, for the record: with
//! them the encoder's increments per metre of travel, the rig's finest position step.

use ethercrab::error::{CoeAbortCode, Error as E, MailboxError};
use vivrig_core::cia402;

use crate::master::{BringUp, Sd};

/// What the factor group said and the scaling taken from it.
#[derive(Clone, Debug, serde::Serialize, schemars::JsonSchema)]
pub struct FactorGroup {
    /// 0x6092: position units per output-shaft revolutions, as (feed, revolutions).
    pub feed_constant: (u32, u32),
    /// 0x6091: motor revolutions per output-shaft revolutions, where offered.
    pub gear_ratio: Option<(u32, u32)>,
    /// 0x608F: encoder increments per motor revolutions, where offered.
    pub encoder_resolution: Option<(u32, u32)>,
    /// 0x6096, where offered.
    pub velocity_factor: Option<(u32, u32)>,
    /// The rig file's travel per output-shaft revolution [m].
    pub lead_m_per_rev: f64,
    /// Position units per metre and velocity units per m/s, as the run used them.
    pub counts_per_metre: f64,
    pub velocity_counts_per_metre_per_second: f64,
    /// Encoder increments per metre of travel, where 0x608F and 0x6091 are offered.
    pub increments_per_metre: Option<f64>,
}

/// A two-entry ratio object, or None where the drive has no such object.
async fn ratio(sd: &Sd<'_>, log: &mut BringUp, index: u16) -> Result<Option<(u32, u32)>, String> {
    let mut got = [0u32; 2];
    for (sub, slot) in (1u8..).zip(got.iter_mut()) {
        match crate::master::retried!(log, sd.sdo_read::<u32>(index, sub)) {
            Ok(v) => *slot = v,
            Err(E::Mailbox(MailboxError::Aborted {
                code: CoeAbortCode::NotFound | CoeAbortCode::SubIndexNotFound,
                ..
            })) if sub == 1 => return Ok(None),
            Err(e) => return Err(format!("reading {index:#06x}:{sub} over CoE: {e}")),
        }
    }
    Ok(Some((got[0], got[1])))
}

/// The factor group read at PRE-OP (after the start-up SDOs, which may set it), and the
/// scaling it gives for `lead` metres per output-shaft revolution; `velocity` is the rig
/// file's velocity scale where it states one.
async fn read(
    sd: &Sd<'_>,
    log: &mut BringUp,
    lead: f64,
    velocity: Option<f64>,
) -> Result<FactorGroup, String> {
    let what = "backend.lead_m_per_rev: the position scale comes from the drive's feed constant";
    let feed_constant = match ratio(sd, log, cia402::FEED_CONSTANT).await {
        Ok(Some(f)) => f,
        Ok(None) => {
            return Err(format!(
                "{what} (0x6092), and this drive has none; state backend.counts_per_m (its \
                 position units per metre) instead"
            ))
        }
        Err(e) => return Err(format!("{what}: {e}")),
    };
    if feed_constant.0 == 0 || feed_constant.1 == 0 {
        return Err(format!(
            "{what}, and 0x6092 reads {}:{}; allowed: both non-zero (set it with a start-up SDO)",
            feed_constant.0, feed_constant.1
        ));
    }
    let gear_ratio = ratio(sd, log, cia402::GEAR_RATIO).await?;
    let encoder_resolution = ratio(sd, log, cia402::ENCODER_RESOLUTION).await?;
    let velocity_factor = ratio(sd, log, cia402::VELOCITY_FACTOR).await?;
    let counts_per_metre = f64::from(feed_constant.0) / (f64::from(feed_constant.1) * lead);
    let velocity_counts_per_metre_per_second = match (velocity, velocity_factor) {
        (Some(v), _) => v,
        (None, None) => counts_per_metre,
        (None, Some((n, d))) if n == d && n != 0 => counts_per_metre,
        (None, Some((n, d))) => {
            return Err(format!(
                "backend.velocity_counts_per_m_s: the drive's velocity factor (0x6096) is {n}:{d}, \
                 so its velocity unit is not a position unit per second; state its velocity \
                 units per m/s"
            ))
        }
    };
    let per = |(a, b): (u32, u32)| f64::from(a) / f64::from(b);
    let increments_per_metre = match (encoder_resolution, gear_ratio) {
        (Some(e), Some(g)) if e.1 != 0 && g.1 != 0 => Some(per(e) * per(g) / lead),
        _ => None,
    };
    Ok(FactorGroup {
        feed_constant,
        gear_ratio,
        encoder_resolution,
        velocity_factor,
        lead_m_per_rev: lead,
        counts_per_metre,
        velocity_counts_per_metre_per_second,
        increments_per_metre,
    })
}

/// The scales filled in from the factor group for `lead` metres per output-shaft revolution:
/// the position scale always, the velocity scale where it is 0 (unstated); what was read
/// goes into the bring-up's log.
pub(crate) async fn fill_scales(
    sd: &Sd<'_>,
    log: &mut BringUp,
    lead: f64,
    position: &mut f64,
    velocity: &mut f64,
) -> Result<(), String> {
    let fg = read(sd, log, lead, (*velocity > 0.0).then_some(*velocity)).await?;
    *position = fg.counts_per_metre;
    *velocity = fg.velocity_counts_per_metre_per_second;
    log.factor_group = Some(fg);
    Ok(())
}
