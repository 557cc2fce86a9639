//! vivrig-emulator: the rig's EtherCAT SubDevices in software, for rehearsing a bus run with
//! no hardware and for testing MainDevices (vivrig's own, SOEM) against a strict partner. It
//! depends on the core for the twin, never on a MainDevice.
//!
//! - `wire`: the frame and its datagrams
//! - `esc`: one emulated SubDevice controller (registers, AL states, SII, SMs, FMMUs, mailbox)
//! - `sii`: the SII EEPROM image; `coe`: the object dictionary and SDO server
//! - `devices`: the CiA 402 drive and the analog terminal, their PDOs and device control
//! - `emulator`: both SubDevices on a raw socket with the twin as their load
//! - `rawsock`: the AF_PACKET socket the emulator uses

pub mod coe;
pub mod devices;
pub mod emulator;
pub mod esc;
pub mod rawsock;
pub mod sii;
pub mod wire;
