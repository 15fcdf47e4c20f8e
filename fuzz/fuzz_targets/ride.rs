#![no_main]
//! Any text as a ride sequence and as ride parameters.
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let path = std::path::Path::new("ride.toml");
    let _ = enterprise_modal::sim::RideSequence::from_toml_str(text, path);
    let _ = enterprise_modal::sim::RideParameters::from_toml_str(text, path);
});
