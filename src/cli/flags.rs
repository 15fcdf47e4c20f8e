//! The command-line spelling of library options. The library names an option by its field
//! name (`sample_rate_hz`, `start.k_tip`) in errors and advice; this table, and nothing in
//! the library, knows that `identify` spells it `--sample-rate` ([`Command`] by command).

use enterprise_modal::Error;

use super::Command;

/// A library option and the flag that sets it.
struct Flag {
    /// Library name: the field of the options or request struct.
    option: &'static str,
    /// The flag.
    flag: &'static str,
    /// A flag without a value (`--resample` sets `resample = true`).
    switch: bool,
}

const fn flag(option: &'static str, flag: &'static str) -> Flag {
    Flag {
        option,
        flag,
        switch: false,
    }
}

const fn switch(option: &'static str, flag: &'static str) -> Flag {
    Flag {
        option,
        flag,
        switch: true,
    }
}

/// `identify`: the options of the recording reader ([`enterprise_modal::ingest::IngestOptions`])
/// and of the analysis ([`enterprise_modal::identify::IdentifyOptions`]).
const IDENTIFY: &[Flag] = &[
    flag("sample_rate_hz", "--sample-rate"),
    flag("units_override", "--units"),
    flag("max_abs", "--max-abs"),
    flag("spikes", "--spikes"),
    switch("resample", "--resample"),
    flag("force", "--force"),
    flag("reference", "--reference"),
    flag("channel_units", "--channel-units"),
    flag("band_hz", "--band"),
    flag("preprocess.highpass_hz", "--highpass-hz"),
    flag("preprocess.decimate", "--decimate"),
    flag("welch.segment_s", "--segment-s"),
    flag("welch.overlap", "--overlap"),
    flag("hammer.block_s", "--block-s"),
    flag("hammer.trigger_fraction", "--trigger-fraction"),
    flag("hammer.pre_trigger_s", "--pre-trigger-s"),
    flag("hammer.exponential_tau_s", "--exp-window-tau-s"),
];

/// `update`: the overrides of the job ([`enterprise_modal::update::JobOverrides`]).
const UPDATE: &[Flag] = &[
    flag("start", "--start"),
    flag("method", "--method"),
    flag("max_iterations", "--max-iterations"),
    flag("modes_json", "--modes-json"),
    switch("single_start", "--single-start"),
];

fn flags_of(command: &Command) -> &'static [Flag] {
    match command {
        Command::Identify(_) => IDENTIFY,
        Command::Update(_) => UPDATE,
        _ => &[],
    }
}

/// `option` set to `value` as `command` spells it on the command line (`--spikes mask`).
fn spell(command: &Command, option: &str, value: Option<&str>) -> Option<String> {
    let f = flags_of(command).iter().find(|f| f.option == option)?;
    Some(match value {
        Some(v) if !f.switch => format!("{} {v}", f.flag),
        _ => f.flag.to_string(),
    })
}

/// `e` with the options it names spelled as the flags of `command`.
pub fn name_flags(command: &Command, e: Error) -> Error {
    e.rename_options(&|option, value| spell(command, option, value))
}
