//! Byte-driven sequences of FMI calls on MfoscPlanar2R (one instance, four FMU state slots, one
//! serialized buffer), every call through the oracle of common.rs. See capi_case.rs.
#![no_main]
extern crate mfosc; // links the controller's exported FMI functions (and only them)

#[path = "common.rs"]
mod common;
#[path = "capi_case.rs"]
mod case;

libfuzzer_sys::fuzz_target!(|data: &[u8]| case::run(data));
