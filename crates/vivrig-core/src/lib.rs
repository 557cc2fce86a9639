//! vivrig-core: everything in vivrig that steps in time.
//!
//! This crate is pure Rust with no Python dependency so that `cargo test` exercises it
//! directly; `crates/vivrig-py` wraps it for Python as `vivrig._core`.

pub mod lti;

pub use lti::{Sos, SosCascade, SosError};
