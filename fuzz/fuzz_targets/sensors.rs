#![no_main]
//! Any text as a sensor layout.
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let _ = enterprise_modal::ingest::sensors::SensorLayout::from_toml_str(text, std::path::Path::new("s.toml"));
});
