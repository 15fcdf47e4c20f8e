#![no_main]
//! Any text as a model file, assembled when it parses.
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok((model, _)) = enterprise_modal::fe::model_file::parse_model(text, std::path::Path::new("m.toml")) {
        if model.nodes.len() <= 20_000 {
            let _ = enterprise_modal::fe::System::build(&model, &Default::default());
        }
    }
});
