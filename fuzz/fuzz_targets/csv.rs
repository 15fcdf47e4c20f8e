#![no_main]
//! Any bytes as a CSV recording: an `Ok` or an error with a message, never a panic.
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let options = enterprise_modal::ingest::IngestOptions::default();
    let _ = enterprise_modal::ingest::read_recording_from(data, std::path::Path::new("f.csv"), &options);
});
