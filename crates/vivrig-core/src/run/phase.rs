//! Where a run is in its life, and which changes of phase the lifecycle allows
//! (docs/runtime.md, "Lifecycle").

/// Where a run is in its life. The code is what the `state` channel logs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Phase {
    Configured = 0,
    Enabled = 1,
    Running = 2,
    Stopping = 3,
    EStopped = 4,
    Stopped = 5,
    Faulted = 6,
}

impl Phase {
    pub const ALL: [Phase; 7] = [
        Phase::Configured,
        Phase::Enabled,
        Phase::Running,
        Phase::Stopping,
        Phase::EStopped,
        Phase::Stopped,
        Phase::Faulted,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Phase::Configured => "configured",
            Phase::Enabled => "enabled",
            Phase::Running => "running",
            Phase::Stopping => "stopping",
            Phase::EStopped => "e-stopped",
            Phase::Stopped => "stopped",
            Phase::Faulted => "faulted",
        }
    }

    pub(crate) fn from_code(c: u8) -> Phase {
        Phase::ALL[(c as usize).min(Phase::ALL.len() - 1)]
    }

    /// Whether the loop may go from `self` to `to`.
    pub fn allows(self, to: Phase) -> bool {
        use Phase::*;
        matches!(
            (self, to),
            (Configured, Enabled)
                | (Configured, Faulted)
                | (Enabled, Running)
                | (Running, Stopping)
                | (Running, EStopped)
                | (Running, Stopped)
                | (Running, Faulted)
                | (Stopping, EStopped)
                | (Stopping, Stopped)
                | (Stopping, Faulted)
                | (EStopped, Stopped)
                | (EStopped, Faulted)
        )
    }
}

/// One change of phase.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Transition {
    pub t: f64,
    #[serde(serialize_with = "phase_name")]
    pub from: Phase,
    #[serde(serialize_with = "phase_name")]
    pub to: Phase,
    pub why: &'static str,
}

pub const MAX_TRANSITIONS: usize = 16;

fn phase_name<S: serde::Serializer>(p: &Phase, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(p.name())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_lifecycle_s_edges_are_allowed() {
        use Phase::*;
        for from in Phase::ALL {
            for to in Phase::ALL {
                let ok = from.allows(to);
                if matches!(from, Stopped | Faulted) {
                    assert!(!ok, "{from:?} is final");
                }
                if to == Configured {
                    assert!(!ok);
                }
                if from == Configured && to != Enabled && to != Faulted {
                    assert!(!ok, "{from:?} -> {to:?}");
                }
            }
        }
    }
}
