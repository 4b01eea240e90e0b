//! fmi2DeSerializeFMUstate of MfoscPlanar2R on forged bytes, then fmi2SetFMUstate, every getter
//! and a step on what it accepts (the oracle of common.rs). The input is either raw bytes
//! (first byte even) or edits of a valid serialized state (first byte odd): 11-byte records
//! [op, position u16, value u64]: op 0 writes a varint, 1 flips a byte, 2 truncates; the
//! checksum trailer is recomputed unless the last record's op is 3.
#![no_main]
extern crate mfosc; // links the controller's exported FMI functions (and only them)

#[path = "common.rs"]
mod common;
#[path = "deserialize_case.rs"]
mod case;

libfuzzer_sys::fuzz_target!(|data: &[u8]| case::run(data));
