//! vivrig-bus: the EtherCAT path from vivrig's loop to a rig.
//!
//! - `wire`: the frame and its datagrams
//! - `esc`: one emulated SubDevice controller (registers, AL states, SII, SMs, FMMUs, mailbox)
//! - `sii`: the SII EEPROM image; `coe`: the object dictionary and SDO server
//! - `devices`: the CiA 402 drive and the analog terminal, their PDOs and device control
//! - `emulator`: both SubDevices on a raw socket with the twin as their load
//! - `rawsock`: the AF_PACKET socket the emulator uses
//! - `master`: the ethercrab MainDevice, a run's bus start-up, and the bus scan
//! - `cyclic`: the run loop's backend over the bus, with its exchange on a thread of its own
//! - `rt`: real-time priority for the bus receive thread

pub mod coe;
pub mod cyclic;
pub mod devices;
pub mod emulator;
pub mod esc;
pub mod master;
pub mod rawsock;
pub mod rt;
pub mod sii;
pub mod wire;
