#![no_main]
//! Any text as an update job (relative paths resolve next to the shipped models).
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/fuzz-job.toml");
    let _ = enterprise_modal::update::parse_job(text, &path);
});
