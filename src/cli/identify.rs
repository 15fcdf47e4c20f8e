//! `enterprise-modal identify`: natural frequencies, damping and mode shapes from a CSV
//! recording. Parses flags into library options, runs [`identify`], writes the reports and
//! prints a summary table.

use std::path::PathBuf;

use enterprise_modal::identify::{
    DecayPartnerOptions, Excitation, FreeDecayOptions, FrfKind, HammerAnalysis, IdentifyOptions,
    IdentifyRequest, IdentifyResult, ModeGuide, PartnerSearch, PreprocessOptions, SsiOptions,
    StreamMode, WelchSettings, run_identify,
};
use enterprise_modal::ingest::units::parse_channel_units;
use enterprise_modal::ingest::{IngestOptions, Unit};
use enterprise_modal::report::identify::write_identify_report;
use enterprise_modal::signal::hammer::HammerOptions;
use enterprise_modal::signal::{Detrend, Window};
use enterprise_modal::{Error, Result};

use super::Context;

/// Units of acceleration channels given on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum UnitsArg {
    /// Standard gravity (9.80665 m/s^2).
    #[value(name = "g")]
    G,
    /// Metres per second squared.
    #[value(name = "m/s2")]
    Ms2,
}

/// Arguments of `identify` (boxed: the options are large next to other subcommands').
#[derive(Debug, clap::Args)]
#[command(
    about = "Identify natural frequencies (Hz), damping ratios and mode shapes with their \
             standard deviations from an accelerometer record, CSV or Universal File dataset 58 \
             (SSI-cov primary, FDD + enhanced FDD beside it, phase-based shapes)"
)]
pub struct Args {
    #[command(flatten)]
    pub options: Box<Options>,
}

/// The options of `identify`.
#[derive(Debug, clap::Args)]
pub struct Options {
    /// The recording: CSV with a header row, an optional time column (s) and one column per
    /// channel; or a Universal File (`.uff`, `.unv`) with one dataset 58 time response per
    /// channel.
    pub file: PathBuf,

    /// Sensor layout (TOML): each channel's boom angle (deg) and direction; enables
    /// nodal-diameter classification and the wheel plots.
    #[arg(long, value_name = "FILE.toml")]
    pub sensors: Option<PathBuf>,

    /// Reference channel for relative amplitudes and phases (default: the first response).
    #[arg(long, value_name = "NAME")]
    pub reference: Option<String>,

    /// Measured force channel (N): a hammer test. Hits are found on it, the FRFs H1, H2
    /// (and the coherence, with 2 hits or more) averaged over them, modes fitted to H1
    /// (frf.csv, frf.svg, modes.json `hammer`).
    #[arg(long, value_name = "NAME")]
    pub force: Option<String>,

    /// Hammer test: block length per hit in s (default: the shortest spacing of the hits,
    /// or with one hit the rest of the record).
    #[arg(long, value_name = "S", value_parser = positive_hz, requires = "force")]
    pub block_s: Option<f64>,

    /// Hammer test: trigger level as a fraction of the largest force.
    #[arg(long, default_value_t = 0.1, value_name = "FRACTION", requires = "force",
          value_parser = parse_fraction)]
    pub trigger_fraction: f64,

    /// Hammer test: seconds of each block before the trigger.
    #[arg(long, default_value_t = 0.01, value_name = "S", requires = "force",
          value_parser = non_negative)]
    pub pre_trigger_s: f64,

    /// Hammer test: time constant in s of an exponential window exp(-t / tau) on force and
    /// responses (for responses that outlast the block); the damping it adds is removed.
    #[arg(long, value_name = "S", value_parser = positive_hz, requires = "force")]
    pub exp_window_tau_s: Option<f64>,

    /// Sample rate in Hz, for files without a time column.
    #[arg(long, value_name = "HZ")]
    pub sample_rate: Option<f64>,

    /// Unit of the acceleration channels, overriding the header.
    #[arg(long, value_enum, value_name = "g|m/s2")]
    pub units: Option<UnitsArg>,

    /// Units of channels whose header gives none, `NAME=UNIT,...` (e.g.
    /// `vib_l_vel=m/s,ref_x_acc=m/s2`); velocities are differentiated to acceleration so that
    /// no shape mixes quantities. Also `unit = "..."` per sensor in the --sensors file.
    #[arg(long, value_name = "NAME=UNIT,..")]
    pub channel_units: Option<String>,

    /// Resample irregular time stamps onto a uniform grid instead of rejecting them.
    #[arg(long)]
    pub resample: bool,

    /// Largest plausible |sample| in each channel's SI unit (m/s^2 for accelerations),
    /// replacing the physical range (1e6 m/s^2, 1e3 m/s, 1e9 N); larger samples are outliers.
    #[arg(long, value_name = "VALUE", value_parser = positive_hz)]
    pub max_abs: Option<f64>,

    /// Out-of-range samples and isolated spikes: refuse (an error naming the line) or mask
    /// (replaced by the mean of their neighbours, each listed in the warnings).
    #[arg(long, default_value = "refuse", value_name = "refuse|mask")]
    pub spikes: enterprise_modal::ingest::SpikePolicy,

    /// Number of modes to pick (the most prominent peaks in the band).
    #[arg(long, value_name = "N", conflicts_with = "freqs",
          value_parser = clap::value_parser!(u32).range(1..=100))]
    pub modes: Option<u32>,

    /// Pick the peaks nearest these frequencies in Hz, e.g. `1.6,2.2,4.0,4.35`.
    #[arg(long, value_name = "HZ,HZ,..", value_delimiter = ',', value_parser = positive_hz)]
    pub freqs: Option<Vec<f64>>,

    /// Frequency band of interest in Hz, `LO:HI` (e.g. `0.5:10`).
    #[arg(long, value_name = "LO:HI", value_parser = parse_band)]
    pub band: Option<(f64, f64)>,

    /// Detrend before analysis: none, mean or linear.
    #[arg(long, default_value = "mean", value_name = "none|mean|linear")]
    pub detrend: Detrend,

    /// Zero-phase high-pass (order-4 Butterworth) corner in Hz.
    #[arg(long, value_name = "HZ", value_parser = positive_hz)]
    pub highpass_hz: Option<f64>,

    /// Decimate by this factor (anti-alias low-pass at 0.8 x the new Nyquist first).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub decimate: Option<u32>,

    /// Welch segment length in s (default: the power of two nearest
    /// min(record / 4, max(16 s, 200 periods of the lowest mode of interest))).
    #[arg(long, value_name = "S", value_parser = positive_hz)]
    pub segment_s: Option<f64>,

    /// Welch segment overlap as a fraction, 0 to 0.95.
    #[arg(long, default_value_t = 0.5, value_name = "FRACTION", value_parser = parse_overlap)]
    pub overlap: f64,

    /// Welch window: hann, hamming, rectangular or flattop.
    #[arg(long, default_value = "hann", value_name = "NAME")]
    pub window: Window,

    /// Kind of test: impulse (free decay), ambient (random), or auto (decided from the record).
    #[arg(long, default_value = "auto", value_name = "auto|impulse|ambient")]
    pub excitation: Excitation,

    /// Skip SSI-cov (FDD only).
    #[arg(long)]
    pub no_ssi: bool,

    /// SSI-cov: highest model order (default from the number of modes).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(2..=400))]
    pub ssi_max_order: Option<u32>,

    /// SSI-cov: block rows of the Toeplitz matrix (default from the lowest mode).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(2..=1000))]
    pub ssi_block_rows: Option<u32>,

    /// Skip the second SSI-cov run with a 400-row Hankel matrix that looks for the partner of
    /// a mode flagged `unresolved_partner` (the sensors see both orientations of its
    /// nodal-diameter pair as one shape); it runs only on records with such a mode.
    #[arg(long)]
    pub no_partner_search: bool,

    /// Skip the free-decay refinement: the reported frequencies and damping ratios then stay
    /// SSI-cov's (or FDD's) on records with impulsive events (jumps), where by default damped
    /// sinusoids fitted to the decays after each event give them (`free_decay`).
    #[arg(long)]
    pub no_free_decay: bool,

    /// Skip the search in the free decays for the partner of a lone pair mode (a standing
    /// mode with n >= 1 nodal diameters and no other mode of that n within 40 %); a partner
    /// found is reported as a mode flagged `decay_partner`.
    #[arg(long)]
    pub no_decay_partner: bool,

    /// Stream the file in two passes with bounded memory instead of loading it (automatic
    /// for files of 64 MiB or more). Causal preprocessing filters; mode shapes from a
    /// buffer of at most 2^19 channel-samples around the strongest event (see modes.json
    /// `analysis.streaming`).
    #[arg(long)]
    pub stream: bool,

    /// Load the whole file into memory even when it is 64 MiB or more.
    #[arg(long, conflicts_with = "stream")]
    pub no_stream: bool,

    /// Output directory (created if absent; default `reports/<file stem>`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

fn positive_hz(s: &str) -> std::result::Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number"))?;
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!("must be a positive number, got `{s}`"))
    }
}

fn parse_fraction(s: &str) -> std::result::Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number"))?;
    if v > 0.0 && v < 1.0 {
        Ok(v)
    } else {
        Err(format!("must be a fraction between 0 and 1, got `{s}`"))
    }
}

fn non_negative(s: &str) -> std::result::Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number"))?;
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(format!("must be 0 or more, got `{s}`"))
    }
}

fn parse_overlap(s: &str) -> std::result::Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number"))?;
    if (0.0..=0.95).contains(&v) {
        Ok(v)
    } else {
        Err(format!("must be a fraction between 0 and 0.95, got `{s}`"))
    }
}

fn parse_band(s: &str) -> std::result::Result<(f64, f64), String> {
    let (lo, hi) = s
        .split_once(':')
        .ok_or_else(|| format!("expected LO:HI in Hz (e.g. 0.5:10), got `{s}`"))?;
    let num = |x: &str| -> std::result::Result<f64, String> {
        x.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() && *v >= 0.0)
            .ok_or_else(|| format!("`{x}` in `{s}` is not a frequency in Hz"))
    };
    let (lo, hi) = (num(lo)?, num(hi)?);
    if hi <= lo {
        return Err(format!(
            "the upper edge must exceed the lower edge, got `{s}`"
        ));
    }
    Ok((lo, hi))
}

impl Options {
    /// The ingest options these flags ask for (the recording needs two channels at least:
    /// shapes are relative to a reference, and a force needs a response).
    pub fn ingest_options(&self) -> IngestOptions {
        IngestOptions {
            sample_rate_hz: self.sample_rate,
            units_override: self.units.map(|u| match u {
                UnitsArg::G => Unit::g(),
                UnitsArg::Ms2 => Unit::MetersPerSecond2,
            }),
            resample: self.resample,
            max_abs: self.max_abs,
            spikes: self.spikes,
            min_channels: 2,
            lowest_frequency_hz: self.band.map(|b| b.0).filter(|f| *f > 0.0).or_else(|| {
                self.freqs
                    .as_ref()
                    .and_then(|f| f.iter().copied().reduce(f64::min))
            }),
            ..IngestOptions::default()
        }
    }

    /// The identification options these flags ask for.
    pub fn identify_options(&self) -> IdentifyOptions {
        let guide = match (&self.modes, &self.freqs) {
            (Some(n), _) => ModeGuide::Count(*n as usize),
            (None, Some(f)) => ModeGuide::Frequencies(f.clone()),
            _ => ModeGuide::Automatic,
        };
        IdentifyOptions {
            reference: self.reference.clone(),
            force: self.force.clone(),
            hammer: HammerOptions {
                trigger_fraction: self.trigger_fraction,
                pre_trigger_s: self.pre_trigger_s,
                block_s: self.block_s,
                exponential_tau_s: self.exp_window_tau_s,
                ..HammerOptions::default()
            },
            excitation: self.excitation,
            preprocess: PreprocessOptions {
                detrend: self.detrend,
                highpass_hz: self.highpass_hz,
                decimate: self.decimate.map(|d| d as usize),
            },
            band_hz: self.band,
            welch: WelchSettings {
                segment_s: self.segment_s,
                overlap: self.overlap,
                window: self.window,
            },
            guide,
            ssi: (!self.no_ssi).then(|| SsiOptions {
                max_order: self.ssi_max_order.map(|v| v as usize),
                block_rows: self.ssi_block_rows.map(|v| v as usize),
                ..SsiOptions::default()
            }),
            partner_search: (!self.no_partner_search).then(PartnerSearch::default),
            free_decay: (!self.no_free_decay).then(|| FreeDecayOptions {
                partner: (!self.no_decay_partner).then(DecayPartnerOptions::default),
                ..FreeDecayOptions::default()
            }),
            ..IdentifyOptions::default()
        }
    }
}

/// The output directory: `--out`, or `reports/<file stem>`.
pub fn out_dir(args: &Options) -> PathBuf {
    args.out.clone().unwrap_or_else(|| {
        let stem = args
            .file
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "identify".to_string());
        PathBuf::from("reports").join(stem)
    })
}

impl Options {
    /// The library request these flags ask for.
    pub fn request(&self) -> Result<IdentifyRequest> {
        Ok(IdentifyRequest {
            file: self.file.clone(),
            sensors: self.sensors.clone(),
            ingest: self.ingest_options(),
            channel_units: self
                .channel_units
                .as_deref()
                .map(parse_channel_units)
                .transpose()?
                .unwrap_or_default(),
            stream: if self.stream {
                StreamMode::Always
            } else if self.no_stream {
                StreamMode::Never
            } else {
                StreamMode::Auto
            },
            options: self.identify_options(),
        })
    }
}

/// Runs `identify`.
pub fn run(args: &Args, ctx: Context) -> Result<()> {
    let args: &Options = &args.options;
    let outcome = run_identify(&args.request()?)?;
    let result = &outcome.result;
    let out = out_dir(args);
    let written = write_identify_report(result, outcome.layout.as_ref(), &out)?;
    for w in &result.warnings {
        eprintln!("warning: {}", super::flags::Flags::IDENTIFY.spell_in(w));
    }
    print_summary(result, ctx);
    if let Some(h) = &result.hammer {
        print_hammer(h, ctx);
    }
    ctx.say(format!(
        "wrote {} files to {}: {}",
        written.len(),
        out.display(),
        written
            .iter()
            .filter_map(|p| p.file_name().map(|f| f.to_string_lossy().into_owned()))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    if result.modes.is_empty() {
        let outliers = if result.input.outliers.is_empty() {
            String::new()
        } else {
            format!(
                "; the record has outliers ({}) that spread over every spectral line",
                result
                    .input
                    .outliers
                    .iter()
                    .map(|o| format!("`{}` at {:.3} s = {:e}", o.channel, o.time_s, o.value))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        return Err(Error::analysis(format!(
            "no modes identified in {:.3}-{:.3} Hz{outliers}; see {} (spectra.svg) and try \
             --modes N, --freqs or --band",
            result.band_hz.0,
            result.band_hz.1,
            out.display()
        )));
    }
    Ok(())
}

/// `x` with at most `digits` significant digits and no trailing zeros (a rate estimated from
/// time stamps, 425.0796211146227, prints as 425.0796; 128 stays 128). JSON keeps full precision.
fn significant(x: f64, digits: usize) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let decimals = (digits as i32 - 1 - x.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{x:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

fn print_summary(r: &IdentifyResult, ctx: Context) {
    ctx.say(format!(
        "identify {}: {} channels, {} Hz, {:.1} s, {} test, reference {}{}",
        r.source.display(),
        r.channels.len(),
        significant(r.recording_sample_rate_hz, 7),
        r.duration_s,
        match r.excitation {
            Excitation::Impulse => "impulse",
            _ => "ambient",
        },
        r.reference,
        r.force
            .as_ref()
            .map_or(String::new(), |f| format!(", force {f}"))
    ));
    if let Some(s) = &r.streaming {
        ctx.say(format!(
            "streamed in {} passes; shape buffer {:.1} s at {} Hz{}",
            s.passes,
            s.buffer.duration_s,
            significant(s.buffer.sample_rate_hz, 7),
            if s.buffer.whole_record {
                " (whole record)".to_string()
            } else {
                format!(
                    " from {:.1} s (cap {:.1} s)",
                    s.buffer.start_s, s.buffer.cap_s
                )
            }
        ));
    }
    ctx.say(format!(
        "{:>3} {:>19} {:>17} {:>8} {:>9} {:>5} {:>3}  shape: channel amplitude/phase (deg) vs {}",
        "#", "f Hz (+-1 std)", "zeta (+-1 std)", "from", "f FDD Hz", "MPC", "n", r.reference
    ));
    let pm = |v: Option<f64>, s: Option<f64>, d: usize| match (v, s) {
        (Some(v), Some(s)) => format!("{v:.d$}+-{s:.d$}"),
        (Some(v), None) => format!("{v:.d$}"),
        _ => "-".to_string(),
    };
    for (k, m) in r.modes.iter().enumerate() {
        let shape = m
            .shape
            .iter()
            .map(|c| format!("{} {:.2}/{:+.0}", c.channel, c.amplitude, c.phase_deg))
            .collect::<Vec<_>>()
            .join("  ");
        ctx.say(format!(
            "{:>3} {:>19} {:>17} {:>8} {:>9} {:>5.2} {:>3}  {}{}",
            k + 1,
            pm(Some(m.frequency_hz), m.frequency_std_hz, 4),
            pm(m.damping_ratio, m.damping_std, 4),
            m.frequency_estimator.name(),
            m.fdd
                .as_ref()
                .map_or("-".to_string(), |f| format!("{:.4}", f.frequency_hz)),
            m.mpc,
            m.nodal
                .as_ref()
                .and_then(|n| n.nodal_diameter)
                .map_or("-".to_string(), |n| n.to_string()),
            shape,
            if m.flags.is_empty() {
                String::new()
            } else {
                format!(
                    "  [{}]",
                    m.flags
                        .iter()
                        .map(|f| f.name())
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            }
        ));
    }
}

fn print_hammer(h: &HammerAnalysis, ctx: Context) {
    let hits: Vec<String> = h
        .hit_reports
        .iter()
        .map(|x| {
            format!(
                "{:.3} s ({:.4} N, {:.2} ms)",
                x.time_s, x.peak_force_n, x.pulse_ms
            )
        })
        .collect();
    ctx.say(format!(
        "hammer: {} hit(s) at {}; block {:.4} s ({}){}",
        hits.len(),
        hits.join(", "),
        h.block_s(),
        h.block_rule,
        h.options
            .exponential_tau_s
            .map_or(String::new(), |t| format!(
                "; exponential window tau {t} s (damping corrected)"
            ))
    ));
    if let Some(note) = &h.coherence_note {
        ctx.say(format!("hammer: no coherence: {note}"));
    }
    ctx.say(format!(
        "{:>3} {:>10} {:>8} {:>10}  FRF modes ({}{}), coherence per response",
        "#",
        "f Hz",
        "zeta",
        "fit on",
        match h.kind {
            FrfKind::Receptance => "receptance",
            FrfKind::Mobility => "mobility",
            FrfKind::Accelerance => "accelerance",
        },
        if h.kind_assumed { ", assumed" } else { "" }
    ));
    for (k, m) in h.modes.iter().enumerate() {
        let coherence = m
            .frf
            .iter()
            .map(|f| {
                format!(
                    "{} {}",
                    f.channel,
                    f.coherence.map_or("-".to_string(), |c| format!("{c:.3}"))
                )
            })
            .collect::<Vec<_>>()
            .join("  ");
        ctx.say(format!(
            "{:>3} {:>10.4} {:>8.5} {:>10}  {}",
            k + 1,
            m.frequency_hz,
            m.damping_ratio,
            m.channel,
            coherence
        ));
    }
}
