#![no_main]
//! Any text as a synth configuration, TOML and sidecar JSON.
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let _ = enterprise_modal::synth::ImpulseTest::from_toml_str(text, std::path::Path::new("c.toml"));
    let _ = enterprise_modal::synth::ImpulseTest::from_sidecar_json_str(text, std::path::Path::new("c.synth.json"));
});
