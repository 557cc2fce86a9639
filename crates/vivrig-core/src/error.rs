//! The one error type of vivrig's core, in the manner of ethercrab's `error.rs`: each kind of
//! failure a variant of its own, so that a caller (the binding, the bus crate, a test) tells
//! a wrong configuration from a refusing drive without reading a message.

use std::fmt;

use crate::cia402;

#[derive(Debug)]
pub enum Error {
    /// A field of a configuration is wrong: where it is (`limits.max_accel`, or the document's
    /// name) and what is wrong with it, with what is allowed.
    Config { at: String, message: String },
    /// A value that no configuration field names directly is out of its range (a structure's
    /// mass, a pre-warp frequency, a table's knots): what it is and what is allowed.
    Invalid(String),
    /// A discrete filter cannot run: its sections are malformed or unstable.
    Filter(SosError),
    /// A simulation left the finite numbers: what diverged, when and where.
    Diverged {
        what: &'static str,
        t: f64,
        value: f64,
    },
    /// The hardware refused or failed, with its own code where it gives one.
    Hardware(HardwareFault),
    /// A fieldbus could not be brought up or scanned: the step and why.
    Bus { step: String, cause: String },
    /// The operating system refused something (a socket, a thread).
    Io {
        what: String,
        source: std::io::Error,
    },
    /// A call that the run's lifecycle does not allow now.
    Lifecycle(String),
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    pub fn config(at: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Config {
            at: at.into(),
            message: message.into(),
        }
    }

    pub fn invalid(message: impl Into<String>) -> Self {
        Error::Invalid(message.into())
    }

    pub fn bus(step: impl Into<String>, cause: impl ToString) -> Self {
        Error::Bus {
            step: step.into(),
            cause: cause.to_string(),
        }
    }

    pub fn io(what: impl Into<String>, source: std::io::Error) -> Self {
        Error::Io {
            what: what.into(),
            source,
        }
    }

    /// This error placed under a configuration field `at`: a value check reported by the part
    /// it configures is named by the field that configured it.
    pub fn at(self, at: &str) -> Self {
        match self {
            Error::Invalid(message) => Error::config(at, message),
            Error::Filter(e) => Error::config(at, e.to_string()),
            Error::Config { at: inner, message } if !inner.is_empty() => {
                Error::config(format!("{at}.{inner}"), message)
            }
            Error::Config { message, .. } => Error::config(at, message),
            other => other,
        }
    }

    /// Whether the caller's input is at fault (a configuration or a value), as opposed to the
    /// hardware, the bus or the system: the binding raises ValueError for the first kind.
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            Error::Config { .. } | Error::Invalid(_) | Error::Filter(_) | Error::Diverged { .. }
        )
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Config { at, message } if at.is_empty() => write!(f, "{message}"),
            Error::Config { at, message } => write!(f, "{at}: {message}"),
            Error::Invalid(message) => write!(f, "{message}"),
            Error::Filter(e) => write!(f, "{e}"),
            Error::Diverged { what, t, value } => {
                write!(f, "{what} diverged at t = {t:.4} s (value {value:e})")
            }
            Error::Hardware(h) => write!(f, "{h}"),
            Error::Bus { step, cause } => write!(f, "{step}: {cause}"),
            Error::Io { what, source } => write!(f, "{what}: {source}"),
            Error::Lifecycle(m) => write!(f, "{m}"),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Io { source, .. } => Some(source),
            Error::Filter(e) => Some(e),
            _ => None,
        }
    }
}

impl From<SosError> for Error {
    fn from(e: SosError) -> Self {
        Error::Filter(e)
    }
}

impl From<HardwareFault> for Error {
    fn from(h: HardwareFault) -> Self {
        Error::Hardware(h)
    }
}

/// Why a set of coefficients cannot form a section.
#[derive(Clone, Debug, PartialEq)]
pub enum SosError {
    /// The leading denominator coefficient is zero or not finite.
    BadLeadingCoefficient { section: usize, a0: f64 },
    /// A coefficient is NaN or infinite.
    NonFinite { section: usize },
    /// A section's poles are on or outside the unit circle.
    Unstable { section: usize, pole_radius: f64 },
}

impl fmt::Display for SosError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SosError::BadLeadingCoefficient { section, a0 } => {
                write!(f, "section {section}: a0 = {a0}; it must be finite and non-zero")
            }
            SosError::NonFinite { section } => {
                write!(f, "section {section}: coefficients must all be finite")
            }
            SosError::Unstable {
                section,
                pole_radius,
            } => write!(
                f,
                "section {section}: pole radius {pole_radius} is not strictly inside the unit circle"
            ),
        }
    }
}

impl std::error::Error for SosError {}

/// What failed, as the hardware reports it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultKind {
    /// The drive reports a fault (CiA 402 statusword bit 3); the code is its error code
    /// (0x603F, or the EMCY message's).
    Drive,
    /// An analog input sets its error bit; the code is the channel (1 to 4).
    AnalogInput,
    /// The process data came back with the wrong working counter too many cycles in a row.
    WorkingCounter,
    /// No frame came back too many cycles in a row.
    LostLink,
    /// A SubDevice fell out of OP; the code is its AL status code where it was read.
    LeftOp,
    /// The drive does not follow its command (|commanded, the delay ago − measured| too large).
    FollowingError,
    /// The drive refused a step of its device control; the code is its statusword.
    Refused,
}

/// A fault of the hardware, with its code where the hardware gives one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct HardwareFault {
    pub kind: FaultKind,
    pub code: Option<u32>,
}

impl HardwareFault {
    pub const fn new(kind: FaultKind) -> Self {
        HardwareFault { kind, code: None }
    }

    pub const fn with_code(kind: FaultKind, code: u32) -> Self {
        HardwareFault {
            kind,
            code: Some(code),
        }
    }
}

impl fmt::Display for HardwareFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.kind, self.code) {
            (FaultKind::Drive, Some(c)) => write!(
                f,
                "drive fault {c:#06x} ({}) (CiA 402 statusword bit 3)",
                cia402::error_code_meaning(c as u16)
            ),
            (FaultKind::Drive, None) => {
                write!(f, "the drive reports a fault (CiA 402 statusword bit 3)")
            }
            (FaultKind::AnalogInput, Some(ch)) => {
                write!(
                    f,
                    "an analog input reports an error (status bit, input {ch})"
                )
            }
            (FaultKind::AnalogInput, None) => {
                write!(f, "an analog input reports an error (status bit)")
            }
            (FaultKind::WorkingCounter, _) => write!(f, "working-counter mismatch"),
            (FaultKind::LostLink, _) => write!(f, "lost link: no EtherCAT frame came back"),
            (FaultKind::LeftOp, Some(c)) => write!(
                f,
                "a SubDevice left OP (AL status code {c:#06x}: {})",
                cia402::al_status_meaning(c as u16)
            ),
            (FaultKind::LeftOp, None) => write!(f, "a SubDevice left OP (AL state machine)"),
            (FaultKind::FollowingError, _) => {
                write!(f, "following error: the drive does not follow the command")
            }
            (FaultKind::Refused, Some(sw)) => {
                write!(
                    f,
                    "the drive refused its device control (statusword {sw:#06x})"
                )
            }
            (FaultKind::Refused, None) => write!(f, "the drive refused its device control"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_value_check_is_named_by_the_field_that_configured_it() {
        let e = Error::invalid("mass 0 kg must be > 0").at("law.structure");
        assert_eq!(e.to_string(), "law.structure: mass 0 kg must be > 0");
        assert!(e.is_input());
        let nested = Error::config("spring", "knots must increase").at("law.structure");
        assert_eq!(
            nested.to_string(),
            "law.structure.spring: knots must increase"
        );
        let hw = Error::bus("starting the bus on eth1", "timeout").at("backend");
        assert_eq!(hw.to_string(), "starting the bus on eth1: timeout");
        assert!(!hw.is_input());
    }
}
