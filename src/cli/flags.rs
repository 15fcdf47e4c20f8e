//! The command-line spelling of library options. The library names an option by its field
//! name (`sample_rate_hz`, `start.k_tip`, `frame.cutoff_hz`) in errors, warnings and advice;
//! these tables, and nothing in the library, know that `identify` spells it `--sample-rate`
//! ([`Command`] by command). Errors are renamed once, on their way out of the command
//! ([`name_flags`]); warnings and notes where the command prints them ([`Flags::spell_in`]).
//!
//! Only options that the command line sets are listed: a name that is also a key of an
//! input file (a ride parameter, a synth configuration key) stays as the library says it, so
//! that an error in the file is not blamed on a flag.

use enterprise_modal::Error;
use enterprise_modal::error::spell_quoted_options;

use super::Command;

/// A library option and the flag that sets it.
struct Flag {
    /// Library name: the field of the options or request struct.
    option: &'static str,
    /// The flag.
    flag: &'static str,
    /// How the flag takes its value.
    form: Form,
}

/// How a flag takes its value.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Form {
    /// `--spikes mask`.
    Value,
    /// No value: `--resample` sets `resample = true`.
    Switch,
    /// `KEY=VALUE` pairs: `--start k_tip=2e7` sets `start.k_tip = 2e7`.
    Keyed,
}

const fn flag(option: &'static str, flag: &'static str) -> Flag {
    Flag {
        option,
        flag,
        form: Form::Value,
    }
}

const fn switch(option: &'static str, flag: &'static str) -> Flag {
    Flag {
        option,
        flag,
        form: Form::Switch,
    }
}

const fn keyed(option: &'static str, flag: &'static str) -> Flag {
    Flag {
        option,
        flag,
        form: Form::Keyed,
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
    flag("guide", "--modes N / --freqs"),
    flag("channel_units", "--channel-units"),
    switch("stream", "--no-stream"),
    flag("preprocess.detrend", "--detrend"),
    flag("band_hz", "--band"),
    flag("preprocess.highpass_hz", "--highpass-hz"),
    flag("preprocess.decimate", "--decimate"),
    flag("welch.segment_s", "--segment-s"),
    flag("welch.overlap", "--overlap"),
    flag("hammer.block_s", "--block-s"),
    flag("hammer.trigger_fraction", "--trigger-fraction"),
    flag("hammer.pre_trigger_s", "--pre-trigger-s"),
    flag("hammer.exponential_tau_s", "--exp-window-tau-s"),
    flag("out", "--out"),
];

/// `update`: the overrides of the job ([`enterprise_modal::update::JobOverrides`]).
const UPDATE: &[Flag] = &[
    keyed("start", "--start"),
    flag("method", "--method"),
    flag("max_iterations", "--max-iterations"),
    flag("modes_json", "--modes-json"),
    switch("single_start", "--single-start"),
    flag("out", "--out"),
];

/// `simulate`: the fields of [`enterprise_modal::sim::RideRequest`] the flags set (the
/// parameter, gondola and sequence files name their own keys).
const SIMULATE: &[Flag] = &[
    flag("models", "--model"),
    flag("frame", "--frame"),
    flag("frame.supports", "--frame-supports"),
    flag("frame.cutoff_hz", "--frame-cutoff-hz"),
    flag("frame.damping_ratio", "--frame-damping-ratio"),
    flag("output_rate_hz", "--output-rate-hz"),
    flag("integrator.tolerance", "--tolerance"),
    flag("integrator.step_s", "--fixed-step-s"),
    flag("out", "--out"),
];

/// `synth`: the compact specs ([`enterprise_modal::synth::spec`]) and the output files. The
/// single values (`sample_rate_hz`, `duration_s`, ...) keep the configuration's key names,
/// which are the flags' names too.
const SYNTH: &[Flag] = &[
    flag("modes", "--modes"),
    flag("jumps", "--jumps"),
    flag("jump_force", "--jump-force"),
    flag("out", "--out"),
    flag("params_out", "--params-out"),
    flag("sensors_out", "--sensors-out"),
];

/// `reduce`: the output directories.
const REDUCE: &[Flag] = &[flag("out", "--out"), flag("report_dir", "--report-dir")];

/// Commands whose only renamed option is the output.
const OUT_ONLY: &[Flag] = &[flag("out", "--out")];

/// The flags of one command.
#[derive(Clone, Copy)]
pub struct Flags(&'static [Flag]);

impl Flags {
    /// The flags of `identify`.
    pub const IDENTIFY: Self = Self(IDENTIFY);
    /// The flags of `simulate`.
    pub const SIMULATE: Self = Self(SIMULATE);

    /// `option` set to `value` as the command line spells it (`--spikes mask`; a key of a
    /// keyed flag: `start.k_tip` -> `--start k_tip`, set to 2e7 -> `--start k_tip=2e7`).
    fn spell(&self, option: &str, value: Option<&str>) -> Option<String> {
        let find = |name: &str| self.0.iter().find(|f| f.option == name);
        if let Some(f) = find(option) {
            return Some(match value {
                Some(v) if f.form != Form::Switch => format!("{} {v}", f.flag),
                _ => f.flag.to_string(),
            });
        }
        let (head, key) = option.split_once('.')?;
        let f = find(head).filter(|f| f.form == Form::Keyed)?;
        Some(match value {
            Some(v) => format!("{} {key}={v}", f.flag),
            None => format!("{} {key}", f.flag),
        })
    }

    /// `e` with the options it names spelled as flags.
    pub fn name_flags(&self, e: Error) -> Error {
        e.rename_options(&|option, value| self.spell(option, value))
    }

    /// A warning or note with the options it quotes spelled as flags.
    pub fn spell_in(&self, text: &str) -> String {
        spell_quoted_options(text, &|option, value| self.spell(option, value))
    }
}

/// The flags of `command`.
fn flags_of(command: &Command) -> Flags {
    match command {
        Command::Identify(_) => Flags::IDENTIFY,
        Command::Update(_) => Flags(UPDATE),
        Command::Simulate(_) => Flags::SIMULATE,
        Command::Synth(_) => Flags(SYNTH),
        Command::Reduce(_) => Flags(REDUCE),
        Command::Generate(_) | Command::Modes(_) | Command::Equilibrium(_) | Command::Demo(_) => {
            Flags(OUT_ONLY)
        }
    }
}

/// `e` with the options it names spelled as the flags of `command`.
pub fn name_flags(command: &Command, e: Error) -> Error {
    flags_of(command).name_flags(e)
}
