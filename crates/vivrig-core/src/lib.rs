//! vivrig-core: everything in vivrig that steps in time.
//!
//! This crate is pure Rust with no Python dependency so that `cargo test` exercises it
//! directly; `crates/vivrig-py` wraps it for Python as `vivrig._core`.
//!
//! - `lti`: second-order-section cascades and dense discrete state space
//! - `io`: the backend and clock traits the loop is written against
//! - `twin`: the digital twin backend (rig, sensors, fluid-force interface)
//! - `supervisor`: limits, trips, the planned stop inside the hard travel
//! - `faults`: fault-injecting wrappers around any backend and clock
//! - `runner`: the fixed-rate loop and its modes
//! - `ring`: the wait-free log ring; `timing`: allocation-free histograms
//! - `rt`: the wall-clock real-time thread
//! - `water`: the wake-synchronization fluid model for towed runs

pub mod faults;
pub mod io;
pub mod lti;
pub mod ring;
pub mod rng;
pub mod rt;
pub mod runner;
pub mod supervisor;
pub mod timing;
pub mod twin;
pub mod water;

pub use lti::{DiscreteSs, Sos, SosCascade, SosError};
