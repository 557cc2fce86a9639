//! vivrig-core: everything in vivrig that steps in time.
//!
//! This crate is pure Rust with no Python dependency so that `cargo test` exercises it
//! directly; `crates/vivrig-py` registers it for Python as `vivrig._core`.
//!
//! - `runner`: a run as a whole, from its configuration to its outcome
//! - `config`: the one typed run configuration, its JSON Schema, the laws it builds
//! - `run`: the loop over any backend and clock: lifecycle, excitation, publishing, outcome,
//!   drivers
//! - `hardware`: the hardware interface (configure, activate, read, write, deactivate) and the
//!   simulation's own (advance, truth); `clock`: simulated time; `rt`: the wall clock
//! - `law`: the compensation of the rig around the structure; `structure`: the virtual
//!   structure (linear, nonlinear, two axes)
//! - `twin`: the digital twin; `fluid`: air and water; `rigfree`: the fluid on an ideal
//!   structure, a kind of run of its own
//! - `supervisor`: limits, trips, the planned stop inside the hard travel, on one axis;
//!   `supervision`: one supervisor per moving axis
//! - `faults`: fault-injecting wrappers around any hardware, clock and law
//! - `channels`: the one table of logged channels; `ring`: the wait-free log ring
//! - `lti`: second-order-section cascades and dense discrete state space
//! - `cia402`: the drive-profile vocabulary; `error`: the one error type
//! - `timing`: allocation-free histograms; `rng`: the twin's noise

pub mod channels;
pub mod cia402;
pub mod clock;
pub mod config;
pub mod error;
pub mod faults;
pub mod fluid;
pub mod hardware;
pub mod law;
pub mod lti;
pub mod rigfree;
pub mod ring;
pub mod rng;
pub mod rt;
pub mod run;
pub mod runner;
pub mod structure;
pub mod supervision;
pub mod supervisor;
mod tagged;
pub mod timing;
pub mod twin;

pub use error::{Error, Result};
pub use lti::{DiscreteSs, Sos, SosCascade, SosError};

/// Axes a structure may move: cross-flow y (0) and in-line x (1).
pub const AXES: usize = 2;
pub type Axes = [f64; AXES];

/// The JSON Schema of every document the core takes or gives, by its type's name: what
/// Python's models and TypedDicts are generated from or held against.
pub fn schemas() -> std::collections::BTreeMap<&'static str, serde_json::Value> {
    [
        ("RunConfig", taken::<config::RunConfig>()),
        ("StructureConfig", taken::<structure::StructureConfig>()),
        ("OutcomeRecord", given::<run::outcome::OutcomeRecord>()),
        ("LiveTiming", given::<run::LiveTiming>()),
        ("ChannelRow", given::<channels::ChannelRow>()),
        ("LatencyReport", given::<rt::LatencyReport>()),
    ]
    .into_iter()
    .collect()
}

/// The schema of a document the core takes (how it is deserialized: an `Option` may be left
/// out).
pub fn taken<T: schemars::JsonSchema>() -> serde_json::Value {
    let g = schemars::generate::SchemaSettings::draft2020_12().for_deserialize();
    serde_json::to_value(g.into_generator().into_root_schema_for::<T>()).expect("JSON")
}

/// The schema of a document the core gives (how it is serialized: every field is there, an
/// `Option` as null).
pub fn given<T: schemars::JsonSchema>() -> serde_json::Value {
    let g = schemars::generate::SchemaSettings::draft2020_12().for_serialize();
    serde_json::to_value(g.into_generator().into_root_schema_for::<T>()).expect("JSON")
}

/// a·b + c: fused where the build targets a CPU with FMA, else two roundings. A portable build
/// (the shipped one) takes the second; the plant's kernel, most of a tick, picks its fused
/// form at run time (`lti::DiscreteSs::step`).
#[inline(always)]
pub(crate) fn mad(a: f64, b: f64, c: f64) -> f64 {
    if cfg!(target_feature = "fma") {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}
