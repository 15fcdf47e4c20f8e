//! Reports of `identify`: `modes.json` (schema `enterprise-modal/identify/v1`), `spectra.csv`,
//! `frf.csv` (with a force channel) and SVG figures: time signals, PSD and singular-value
//! spectra with the picked peaks, the SSI stabilisation diagram, the band-passed signals of
//! each mode (the paper's appendix C view of the phase relation) and the mode shapes drawn on
//! the wheel with the fitted nodal-diameter pattern.
//!
//! Plotted series are thinned to at most [`MAX_PLOT_POINTS`] points (min/max per bucket for
//! time signals, so peaks survive), which keeps SVG writing a small part of the run time.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use crate::report::svg::SvgWriter;
use realfft::num_complex::Complex64;
use serde::Serialize;

use crate::error::Result;
use crate::identify::{
    Estimator, IdentifiedMode, IdentifyResult, InputReport, ModeFlag, PoleStatus, ShapeSource,
    SsiMode, StreamingReport,
};
use crate::ingest::Unit;
use crate::ingest::sensors::SensorLayout;

use super::output::{CsvTable, ensure_dir, write_atomic, write_json};
use super::plot::{
    Chart, LABEL_FONT_PX, Series, SeriesStyle, TICK_FONT_PX, TITLE_FONT_PX, draw_error, palette,
    render_grid,
};

/// Schema identifier written into `modes.json`.
pub const SCHEMA: &str = "enterprise-modal/identify/v1";

/// Largest number of points per plotted series.
pub const MAX_PLOT_POINTS: usize = 2000;

/// The text form of a unit for headers and labels.
pub fn unit_label(unit: &Unit) -> String {
    match unit {
        Unit::MetersPerSecond2 => "m/s2".to_string(),
        Unit::MetersPerSecond => "m/s".to_string(),
        Unit::Newton => "N".to_string(),
        Unit::Other(s) => s.clone(),
        Unit::Unknown => "unit".to_string(),
    }
}

/// `modes.json`.
#[derive(Debug, Clone, Serialize)]
pub struct ModesDocument {
    /// Always [`SCHEMA`].
    pub schema: &'static str,
    /// What was analysed.
    pub input: InputSection,
    /// How it was analysed (extra to the required fields).
    pub analysis: AnalysisSection,
    /// Modes sorted by frequency.
    pub modes: Vec<ModeEntry>,
    /// Stable SSI clusters that are not reported as modes.
    pub ssi_unmatched: Vec<SsiMode>,
    /// FDD peaks without SSI support that fail the FDD-only rule, not reported as modes.
    pub fdd_candidates: Vec<crate::identify::FddCandidate>,
    /// What each flag present in `modes` means.
    pub flag_meanings: std::collections::BTreeMap<&'static str, &'static str>,
    /// Warnings from ingest and the analysis.
    pub warnings: Vec<String>,
    /// The hammer test, with a force channel (absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hammer: Option<HammerSection>,
}

/// The `hammer` section: hits, block, windows, coherence and the modes from the FRF.
#[derive(Debug, Clone, Serialize)]
pub struct HammerSection {
    /// Hits averaged.
    pub hits_averaged: usize,
    /// Each hit (trigger time, peak force, pulse length, baseline, double hit).
    pub hits: Vec<crate::identify::HitReport>,
    /// Hits dropped because their block runs past the record.
    pub hits_dropped: usize,
    /// Block length, s (the FRF's line spacing is `1 / block_s`).
    pub block_s: f64,
    /// Block length, samples.
    pub block_samples: usize,
    /// How the block length was chosen.
    pub block_rule: String,
    /// Line spacing of the FRFs, Hz.
    pub resolution_hz: f64,
    /// Trigger level, fraction of the largest force.
    pub trigger_fraction: f64,
    /// Block start before the trigger, s.
    pub pre_trigger_s: f64,
    /// The windows applied.
    pub windows: HammerWindows,
    /// Receptance, mobility or accelerance.
    pub frf_kind: crate::identify::FrfKind,
    /// Whether the kind was assumed (responses without a unit).
    pub frf_kind_assumed: bool,
    /// Whether the coherence is computed (two hits or more).
    pub coherence_defined: bool,
    /// Why it is not, with one hit.
    pub coherence_note: Option<String>,
    /// Natural frequencies and damping from the FRF (SDOF fit of H1 per peak).
    pub modes: Vec<crate::identify::FrfMode>,
}

/// The windows of the hammer test.
#[derive(Debug, Clone, Serialize)]
pub struct HammerWindows {
    /// The force window.
    pub force: &'static str,
    /// Time constant of the exponential window on force and responses, s (`null`: none).
    pub exponential_tau_s: Option<f64>,
    /// How the exponential window's added damping is removed (`null` without one).
    pub exponential_correction: Option<&'static str>,
}

fn hammer_section(h: &crate::identify::HammerAnalysis) -> HammerSection {
    let tau = h.options.exponential_tau_s;
    HammerSection {
        hits_averaged: h.hits.hits.len(),
        hits: h.hit_reports.clone(),
        hits_dropped: h.hits.dropped,
        block_s: h.block_s(),
        block_samples: h.hits.block_len,
        block_rule: h.block_rule.clone(),
        resolution_hz: 1.0 / h.block_s(),
        trigger_fraction: h.options.trigger_fraction,
        pre_trigger_s: h.options.pre_trigger_s,
        windows: HammerWindows {
            force: "the pulse kept to twice its length from the trigger (at least 4 samples), \
                    a half-cosine taper over the last quarter, zero after; each hit's own \
                    baseline removed",
            exponential_tau_s: tau,
            exponential_correction: tau.map(|_| {
                "every pole's decay rate less 1 / tau: sigma = zeta_m omega_m - 1 / tau, \
                 omega = hypot(omega_m sqrt(1 - zeta_m^2), sigma), zeta = sigma / omega \
                 (measured_* are the values through the window)"
            }),
        },
        frf_kind: h.kind,
        frf_kind_assumed: h.kind_assumed,
        coherence_defined: h.frf.coherence.is_some(),
        coherence_note: h.coherence_note.clone(),
        modes: h.modes.clone(),
    }
}

/// The `input` section.
#[derive(Debug, Clone, Serialize)]
pub struct InputSection {
    /// Input file name.
    pub file: String,
    /// Sample rate of the recording, Hz.
    pub sample_rate_hz: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// All channel names.
    pub channels: Vec<String>,
    /// Reference channel.
    pub reference: String,
    /// Force channel, if any.
    pub force: Option<String>,
    /// Units of the response channels.
    pub units: Vec<String>,
    /// What the checks of the values found (scales, outliers, offsets, duplicates,
    /// conversions).
    pub checks: InputReport,
}

/// The `analysis` section.
#[derive(Debug, Clone, Serialize)]
pub struct AnalysisSection {
    /// Sample rate after decimation, Hz.
    pub analysed_sample_rate_hz: f64,
    /// `impulse` or `ambient`.
    pub excitation: crate::identify::Excitation,
    /// Band of interest, Hz.
    pub band_hz: (f64, f64),
    /// Welch segment length in samples.
    pub welch_segment_samples: usize,
    /// Welch segment length in s.
    pub welch_segment_s: f64,
    /// How the segment length was chosen.
    pub welch_segment_rule: String,
    /// Welch overlap fraction.
    pub welch_overlap: f64,
    /// Welch window.
    pub welch_window: &'static str,
    /// Segments averaged.
    pub welch_segments: usize,
    /// Line spacing, Hz.
    pub resolution_hz: f64,
    /// Detrend.
    pub detrend: crate::signal::Detrend,
    /// High-pass corner, Hz.
    pub highpass_hz: Option<f64>,
    /// Decimation factor.
    pub decimate: Option<usize>,
    /// SSI block rows.
    pub ssi_block_rows: Option<usize>,
    /// SSI highest model order.
    pub ssi_max_order: Option<usize>,
    /// Sample rate SSI ran at, Hz.
    pub ssi_sample_rate_hz: Option<f64>,
    /// Blocks of the record the SSI covariance was estimated from (0: the standard
    /// deviations are the spread over model orders only).
    pub ssi_uncertainty_blocks: Option<usize>,
    /// How a streamed record was analysed (absent when it was held in memory).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub streaming: Option<StreamingReport>,
    /// The free-decay refinement: events, windows, noise stretch (`null`: it did not run or
    /// found no event).
    pub free_decay: Option<crate::identify::FreeDecaySummary>,
}

/// Which estimator gave each reported number.
#[derive(Debug, Clone, Serialize)]
pub struct EstimatorEntry {
    /// Of `frequency_hz` (and `frequency_std_hz`).
    pub frequency: Estimator,
    /// Of `damping_ratio` (and `damping_std`), if any.
    pub damping: Option<Estimator>,
    /// Of `shape`.
    pub shape: ShapeSource,
    /// Of the standard deviations: `free_decay_sandwich`, `ssi_first_order_and_order_spread`,
    /// `ssi_order_spread` or `none`.
    pub std: &'static str,
}

/// The FDD estimate of a mode in `modes.json`.
#[derive(Debug, Clone, Serialize)]
pub struct FddEntry {
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Its estimator (`efdd` or `fdd_peak`).
    pub frequency_estimator: Estimator,
    /// Damping ratio, if estimated.
    pub damping_ratio: Option<f64>,
    /// The FDD peak.
    pub peak: crate::identify::Peak,
    /// The damping fit.
    pub damping: crate::identify::DampingEstimate,
    /// Band-pass used for the phase-based shape, Hz.
    pub band_pass_hz: (f64, f64),
    /// MPC of the phase-based shape.
    pub phase_shape_mpc: f64,
    /// The phase-based shape (when the reported shape is SSI's, it is here).
    pub phase_shape: Vec<crate::identify::ShapeComponent>,
    /// FDD singular vector at the peak, relative to the reference.
    pub fdd_shape: Vec<ComplexComponent>,
    /// MAC between FDD vector and phase-based shape.
    pub mac_fdd_phase: f64,
}

/// One mode in `modes.json`.
#[derive(Debug, Clone, Serialize)]
pub struct ModeEntry {
    /// Natural frequency, Hz (the best estimate; see `estimator`).
    pub frequency_hz: f64,
    /// Its standard deviation, Hz (`null`: no estimate of it).
    pub frequency_std_hz: Option<f64>,
    /// Damping ratio (fraction of critical), `null` if none could be estimated.
    pub damping_ratio: Option<f64>,
    /// Its standard deviation.
    pub damping_std: Option<f64>,
    /// The estimator of the frequency (kept for readers of earlier files).
    pub method: Estimator,
    /// Which estimator gave each number.
    pub estimator: EstimatorEntry,
    /// Modal phase collinearity of the reported shape.
    pub mpc: f64,
    /// Nodal diameter, `null` when unknown.
    pub nodal_diameter: Option<usize>,
    /// Shape relative to the reference channel (see `estimator.shape`).
    pub shape: Vec<crate::identify::ShapeComponent>,
    /// Kurtosis of the band-passed signal (3 random, 1.5 sinusoid).
    pub kurtosis: Option<f64>,
    /// RMS of the band-passed modal signal's first third over its last third (1 for a
    /// stationary signal, large for a free decay).
    pub envelope_decay: Option<f64>,
    /// Level of the band-passed modal signal before the strongest onset over after it.
    pub pre_onset_level: Option<f64>,
    /// Remarks (see `flag_meanings`).
    pub flags: Vec<ModeFlag>,
    /// The FDD estimate, `null` for SSI-only modes.
    pub fdd: Option<FddEntry>,
    /// The SSI-cov estimate (cluster, shape, comparison), `null` if none.
    pub ssi: Option<crate::identify::SsiEstimate>,
    /// The free-decay estimate (and whether it is the reported one), `null` when the mode
    /// was not in a free-decay fit.
    pub free_decay: Option<crate::identify::FreeDecayEstimate>,
    /// Details of the nodal-diameter fit.
    pub nodal: Option<crate::identify::NodalClassification>,
    /// FRF values at the mode, with a force channel.
    pub frf: Vec<crate::identify::FrfAtMode>,
}

/// A complex shape component as amplitude and phase.
#[derive(Debug, Clone, Serialize)]
pub struct ComplexComponent {
    /// Channel.
    pub channel: String,
    /// Amplitude relative to the reference.
    pub amplitude: f64,
    /// Phase relative to the reference, degrees.
    pub phase_deg: f64,
}

/// Builds the `modes.json` document.
pub fn modes_document(r: &IdentifyResult) -> ModesDocument {
    let file = r
        .source
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_else(|| r.source.display().to_string());
    let o = &r.spectra.options;
    let mut flag_meanings = std::collections::BTreeMap::new();
    for m in &r.modes {
        for f in &m.flags {
            flag_meanings.insert(f.name(), f.meaning());
        }
    }
    ModesDocument {
        schema: SCHEMA,
        input: InputSection {
            file,
            sample_rate_hz: r.recording_sample_rate_hz,
            duration_s: r.duration_s,
            channels: r.channels.clone(),
            reference: r.reference.clone(),
            force: r.force.clone(),
            units: r.signals.units.iter().map(unit_label).collect(),
            checks: r.input.clone(),
        },
        analysis: AnalysisSection {
            analysed_sample_rate_hz: r.spectra.sample_rate_hz,
            excitation: r.excitation,
            band_hz: r.band_hz,
            welch_segment_samples: o.segment_len,
            welch_segment_s: o.segment_len as f64 / r.spectra.sample_rate_hz,
            welch_segment_rule: r.segment_rule.clone(),
            welch_overlap: o.overlap,
            welch_window: o.window.name(),
            welch_segments: r.spectra.segments,
            resolution_hz: r.spectra.resolution_hz(),
            detrend: r.options.preprocess.detrend,
            highpass_hz: r.options.preprocess.highpass_hz,
            decimate: r.options.preprocess.decimate,
            ssi_block_rows: r.ssi.as_ref().map(|s| s.block_rows),
            ssi_max_order: r.ssi.as_ref().and_then(|s| s.orders.last().copied()),
            ssi_sample_rate_hz: r.ssi.as_ref().map(|s| s.sample_rate_hz),
            ssi_uncertainty_blocks: r.ssi.as_ref().map(|s| s.uncertainty_blocks),
            streaming: r.streaming.clone(),
            free_decay: r.free_decay.clone(),
        },
        modes: r.modes.iter().map(|m| mode_entry(r, m)).collect(),
        ssi_unmatched: r.ssi_unmatched.clone(),
        fdd_candidates: r.fdd_candidates.clone(),
        flag_meanings,
        warnings: r.warnings.clone(),
        hammer: r.hammer.as_ref().map(hammer_section),
    }
}

fn mode_entry(r: &IdentifyResult, m: &IdentifiedMode) -> ModeEntry {
    let std = match &m.ssi {
        _ if m.frequency_std_hz.is_none() => "none",
        _ if m.frequency_estimator == Estimator::FreeDecay => "free_decay_sandwich",
        Some(s) if s.cluster.covariance.is_some() => "ssi_first_order_and_order_spread",
        Some(_) => "ssi_order_spread",
        None => "none",
    };
    ModeEntry {
        frequency_hz: m.frequency_hz,
        frequency_std_hz: m.frequency_std_hz,
        damping_ratio: m.damping_ratio,
        damping_std: m.damping_std,
        method: m.frequency_estimator,
        estimator: EstimatorEntry {
            frequency: m.frequency_estimator,
            damping: m.damping_estimator,
            shape: m.shape_source,
            std,
        },
        mpc: m.mpc,
        nodal_diameter: m.nodal.as_ref().and_then(|n| n.nodal_diameter),
        shape: m.shape.clone(),
        kurtosis: m.kurtosis,
        envelope_decay: m.envelope_decay,
        pre_onset_level: m.pre_onset_level.filter(|v| v.is_finite()),
        flags: m.flags.clone(),
        fdd: m.fdd.as_ref().map(|f| FddEntry {
            frequency_hz: f.frequency_hz,
            frequency_estimator: f.frequency_estimator,
            damping_ratio: f.damping_ratio,
            peak: f.peak.clone(),
            damping: f.damping.clone(),
            band_pass_hz: f.phase.band_hz,
            phase_shape_mpc: f.phase.mpc,
            phase_shape: crate::identify::ShapeComponent::from_complex(
                &r.signals.names,
                &f.phase.shape,
                r.signals
                    .names
                    .iter()
                    .position(|n| *n == r.reference)
                    .unwrap_or(0),
            ),
            fdd_shape: r
                .signals
                .names
                .iter()
                .zip(&f.fdd_shape)
                .map(|(c, z)| ComplexComponent {
                    channel: c.clone(),
                    amplitude: z.norm(),
                    phase_deg: z.arg().to_degrees(),
                })
                .collect(),
            mac_fdd_phase: f.mac_fdd_phase,
        }),
        ssi: m.ssi.clone(),
        free_decay: m.free_decay.clone(),
        nodal: m.nodal.clone(),
        frf: m.frf.clone(),
    }
}

/// `modes.csv`: one row per mode for spreadsheets.
pub fn modes_csv(r: &IdentifyResult) -> String {
    let mut out = String::from(
        "mode,frequency_hz,frequency_std_hz,damping_ratio,damping_std,frequency_estimator,\
         damping_estimator,shape_source,mpc,nodal_diameter,fdd_frequency_hz,fdd_damping_ratio,\
         ssi_frequency_hz,ssi_damping_ratio,ssi_poles,flags\n",
    );
    let num = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x}"));
    for (k, m) in r.modes.iter().enumerate() {
        let flags: Vec<&str> = m.flags.iter().map(|f| f.name()).collect();
        let row = [
            (k + 1).to_string(),
            format!("{}", m.frequency_hz),
            num(m.frequency_std_hz),
            num(m.damping_ratio),
            num(m.damping_std),
            m.frequency_estimator.name().to_string(),
            m.damping_estimator
                .map_or(String::new(), |e| e.name().to_string()),
            m.shape_source.name().to_string(),
            format!("{}", m.mpc),
            m.nodal
                .as_ref()
                .and_then(|n| n.nodal_diameter)
                .map_or(String::new(), |n| n.to_string()),
            num(m.fdd.as_ref().map(|f| f.frequency_hz)),
            num(m.fdd.as_ref().and_then(|f| f.damping_ratio)),
            num(m.ssi.as_ref().map(|s| s.cluster.frequency_hz)),
            num(m.ssi.as_ref().map(|s| s.cluster.damping_ratio)),
            m.ssi
                .as_ref()
                .map_or(String::new(), |s| s.cluster.poles.to_string()),
            flags.join(" "),
        ];
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

/// Writes every report file into `out_dir` (created if needed); returns the paths written.
pub fn write_identify_report(
    r: &IdentifyResult,
    layout: Option<&SensorLayout>,
    out_dir: &Path,
) -> Result<Vec<PathBuf>> {
    ensure_dir(out_dir)?;
    let mut written = Vec::new();
    let path = out_dir.join("modes.json");
    write_json(&path, &modes_document(r))?;
    written.push(path);
    let path = out_dir.join("modes.csv");
    write_atomic(&path, modes_csv(r).as_bytes())?;
    written.push(path);
    let path = out_dir.join("modes.uff");
    write_atomic(&path, super::uff::identify_modes_uff(r, layout)?.as_bytes())?;
    written.push(path);
    let path = out_dir.join("spectra.csv");
    spectra_table(r)?.write(&path)?;
    written.push(path);
    if let Some(t) = frf_table(r)? {
        let path = out_dir.join("frf.csv");
        t.write(&path)?;
        written.push(path);
    }
    let figures: Vec<(&str, String)> = vec![
        ("time_signals.svg", time_signals_svg(r)?),
        ("spectra.svg", spectra_svg(r)?),
        ("stabilisation.svg", stabilisation_svg(r)?),
        ("estimates.svg", estimates_svg(r)?),
        ("modes_bandpassed.svg", bandpassed_svg(r)?),
        ("mode_shapes.svg", mode_shapes_svg(r, layout)?),
    ];
    for (name, svg) in figures {
        let path = out_dir.join(name);
        write_atomic(&path, svg.as_bytes())?;
        written.push(path);
    }
    if r.hammer.is_some() {
        let path = out_dir.join("frf.svg");
        write_atomic(&path, frf_svg(r)?.as_bytes())?;
        written.push(path);
    }
    Ok(written)
}

/// `spectra.csv`: frequency, PSD of every response channel, singular values.
pub fn spectra_table(r: &IdentifyResult) -> Result<CsvTable> {
    let names = &r.signals.names;
    let mut header = vec!["frequency_hz".to_string()];
    for (n, u) in names.iter().zip(&r.signals.units) {
        header.push(format!("psd_{n}_({})^2/Hz", unit_label(u)));
    }
    let su = r
        .signals
        .units
        .first()
        .map(unit_label)
        .unwrap_or_else(|| "unit".to_string());
    for k in 0..r.singular_values.channels {
        header.push(format!("sv{}_({su})^2/Hz", k + 1));
    }
    let mut t = CsvTable::new(header);
    let c = r.singular_values.channels;
    for k in 0..r.spectra.lines() {
        let mut row = Vec::with_capacity(1 + names.len() + c);
        row.push(r.spectra.frequencies_hz[k]);
        row.extend((0..names.len()).map(|i| r.spectra.get(k, i, i).re));
        row.extend_from_slice(&r.singular_values.values[k * c..(k + 1) * c]);
        t.push_row(row)?;
    }
    Ok(t)
}

/// `frf.csv` with a force channel: |H1|, phase of H1, |H2| and, with two hits or more,
/// coherence per response.
pub fn frf_table(r: &IdentifyResult) -> Result<Option<CsvTable>> {
    let Some(h) = &r.hammer else { return Ok(None) };
    let f = &h.frf;
    let mut header = vec!["frequency_hz".to_string()];
    for (n, u) in r.signals.names.iter().zip(&r.signals.units) {
        let u = unit_label(u);
        header.push(format!("h1_mag_{n}_({u}/N)"));
        header.push(format!("h1_phase_deg_{n}"));
        header.push(format!("h2_mag_{n}_({u}/N)"));
        if f.coherence.is_some() {
            header.push(format!("coherence_{n}"));
        }
    }
    let mut t = CsvTable::new(header);
    for k in 0..f.frequencies_hz.len() {
        let mut row = vec![f.frequencies_hz[k]];
        for i in 0..f.h1.len() {
            row.push(f.h1[i][k].norm());
            row.push(f.h1[i][k].arg().to_degrees());
            row.push(f.h2[i][k].norm());
            if let Some(c) = &f.coherence {
                row.push(c[i][k]);
            }
        }
        t.push_row(row)?;
    }
    Ok(Some(t))
}

/// Min/max thinning of a uniformly sampled series to about `max_points` points.
pub fn thin_minmax(t0: f64, dt: f64, y: &[f64], max_points: usize) -> Vec<(f64, f64)> {
    let n = y.len();
    if n <= max_points {
        return y
            .iter()
            .enumerate()
            .map(|(k, v)| (t0 + k as f64 * dt, *v))
            .collect();
    }
    let buckets = (max_points / 2).max(1);
    let size = n.div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets);
    for b in (0..n).step_by(size) {
        let end = (b + size).min(n);
        let (mut imin, mut imax) = (b, b);
        for k in b..end {
            if y[k] < y[imin] {
                imin = k;
            }
            if y[k] > y[imax] {
                imax = k;
            }
        }
        let (a, c) = if imin < imax {
            (imin, imax)
        } else {
            (imax, imin)
        };
        out.push((t0 + a as f64 * dt, y[a]));
        if c != a {
            out.push((t0 + c as f64 * dt, y[c]));
        }
    }
    out
}

fn quantity(unit: &Unit) -> &'static str {
    match unit {
        Unit::MetersPerSecond2 => "acceleration",
        Unit::MetersPerSecond => "velocity",
        Unit::Newton => "force",
        _ => "signal",
    }
}

fn time_signals_svg(r: &IdentifyResult) -> Result<String> {
    let s = &r.signals;
    let dt = 1.0 / s.sample_rate_hz;
    let mut charts: Vec<Chart> = s
        .names
        .iter()
        .zip(&s.units)
        .zip(&s.samples)
        .enumerate()
        .map(|(i, ((n, u), y))| {
            Chart::new(
                format!("{n} (after preprocessing)"),
                "time (s)",
                format!("{} ({})", quantity(u), unit_label(u)),
            )
            .with_series(
                Series::line("", thin_minmax(s.start_time_s, dt, y, MAX_PLOT_POINTS))
                    .with_color(i)
                    .with_size(1),
            )
        })
        .collect();
    if let (Some(f), Some(name)) = (&s.force, &r.force) {
        charts.push(
            Chart::new(format!("{name} (force)"), "time (s)", "force (N)").with_series(
                Series::line("", thin_minmax(s.start_time_s, dt, f, MAX_PLOT_POINTS))
                    .with_color(7)
                    .with_size(1),
            ),
        );
    }
    let rows = charts.len();
    render_grid(&charts, 1, 1100, (220 * rows as u32).max(300))
}

/// Frequency range shown in spectra and the stabilisation diagram: the analysis band
/// (`band_hz`) when given; otherwise from 0 to 1.25 times the highest reported mode (at least ten lines past
/// it), so that the plot shows the modes rather than the noise floor up to 0.8 x Nyquist.
pub fn shown_range(r: &IdentifyResult) -> (f64, f64) {
    let nyq = r.signals.sample_rate_hz.max(r.spectra.sample_rate_hz) / 2.0;
    let (lo, hi) = r.band_hz;
    if r.options.band_hz.is_some() || r.modes.is_empty() {
        return (
            (lo - 0.05 * (hi - lo)).max(0.0),
            (hi + 0.05 * (hi - lo)).min(nyq),
        );
    }
    let top = r.modes.iter().map(|m| m.frequency_hz).fold(0.0, f64::max);
    let df = r.spectra.resolution_hz();
    (
        0.0,
        (1.25 * top).max(top + 10.0 * df).min(hi).max(lo + 5.0 * df),
    )
}

fn line_points(freqs: &[f64], y: &[f64], range: (f64, f64)) -> Vec<(f64, f64)> {
    let pts: Vec<(f64, f64)> = freqs
        .iter()
        .zip(y)
        .filter(|(f, _)| **f >= range.0 && **f <= range.1)
        .map(|(f, v)| (*f, *v))
        .collect();
    if pts.len() <= MAX_PLOT_POINTS {
        return pts;
    }
    // Keep the largest value of each bucket (peaks matter on a log axis).
    let size = pts.len().div_ceil(MAX_PLOT_POINTS);
    pts.chunks(size)
        .filter_map(|c| c.iter().copied().max_by(|a, b| a.1.total_cmp(&b.1)))
        .collect()
}

/// The marker label of a mode: frequency, and `(SSI)` when only SSI found it.
fn mode_label(m: &IdentifiedMode) -> String {
    if m.has(ModeFlag::SsiOnly) {
        format!("{:.3} (SSI)", m.frequency_hz)
    } else {
        format!("{:.3}", m.frequency_hz)
    }
}

fn spectra_svg(r: &IdentifyResult) -> Result<String> {
    let range = shown_range(r);
    let f = &r.spectra.frequencies_hz;
    let unit = r
        .signals
        .units
        .first()
        .map(unit_label)
        .unwrap_or_else(|| "unit".into());
    let mut psd = Chart::new(
        "Welch auto spectral densities",
        "frequency (Hz)",
        format!("PSD (({unit})^2/Hz)"),
    )
    .with_log_y()
    .with_legend_outside()
    .with_x_range(range.0, range.1);
    for (i, n) in r.signals.names.iter().enumerate() {
        psd = psd.with_series(
            Series::line(n.clone(), line_points(f, &r.spectra.auto(i), range)).with_size(1),
        );
    }
    let sv_unit = if r.input.normalised {
        "normalised, 1/Hz".to_string()
    } else {
        format!("({unit})^2/Hz")
    };
    let mut sv = Chart::new(
        "FDD singular values with the reported modes",
        "frequency (Hz)",
        format!("singular value ({sv_unit})"),
    )
    .with_log_y()
    .with_legend_outside()
    .with_x_range(range.0, range.1);
    for k in 0..r.singular_values.channels {
        sv = sv.with_series(
            Series::line(
                format!("SV{} (singular value)", k + 1),
                line_points(f, &r.singular_values.singular_value(k), range),
            )
            .with_size(if k == 0 { 2 } else { 1 }),
        );
    }
    let floor: Vec<f64> = r.floor_log10.iter().map(|v| 10f64.powf(*v)).collect();
    sv = sv.with_series(
        Series::line("peak-rule floor", line_points(f, &floor, range))
            .with_color(7)
            .with_size(1),
    );
    // Each reported mode at its frequency on SV1, with +-1 standard deviation.
    let s1 = r.singular_values.singular_value(0);
    let df = r.spectra.resolution_hz();
    let at = |fr: f64| s1[((fr / df).round() as usize).min(s1.len() - 1)];
    let picks: Vec<(f64, f64)> = r
        .modes
        .iter()
        .map(|m| (m.frequency_hz, at(m.frequency_hz)))
        .collect();
    let errs: Vec<f64> = r
        .modes
        .iter()
        .map(|m| m.frequency_std_hz.unwrap_or(0.0))
        .collect();
    sv = sv.with_series(
        Series::points("modes (+-1 std)", picks)
            .with_color(1)
            .with_size(5)
            .with_x_errors(errs),
    );
    for m in &r.modes {
        psd = psd.with_marker(m.frequency_hz, mode_label(m));
        sv = sv.with_marker(m.frequency_hz, mode_label(m));
    }
    render_grid(&[psd, sv], 1, 1200, 900)
}

fn stabilisation_svg(r: &IdentifyResult) -> Result<String> {
    let range = shown_range(r);
    let mut chart = Chart::new(
        "SSI-cov stabilisation diagram",
        "frequency (Hz)",
        "model order",
    )
    .with_legend_outside()
    .with_x_range(range.0, range.1);
    if let Some(ssi) = &r.ssi {
        let pick = |st: PoleStatus| -> Vec<(f64, f64)> {
            ssi.poles
                .iter()
                .filter(|p| p.status == st)
                .map(|p| (p.frequency_hz, p.order as f64))
                .collect()
        };
        chart = chart
            .with_series(
                Series::points("new / unstable", pick(PoleStatus::Unstable))
                    .with_color(7)
                    .with_size(2),
            )
            .with_series(
                Series::points("stable frequency", pick(PoleStatus::StableFrequency))
                    .with_color(3)
                    .with_size(3),
            )
            .with_series(
                Series::points("stable f, damping, MAC", pick(PoleStatus::Stable))
                    .with_color(2)
                    .with_size(4),
            );
        let max_order = ssi.orders.last().copied().unwrap_or(2) as f64;
        // Clusters: median frequency +-1 standard deviation, above the highest order.
        let clusters: Vec<(f64, f64)> = ssi
            .modes
            .iter()
            .map(|s| (s.frequency_hz, max_order + 3.0))
            .collect();
        let errs: Vec<f64> = ssi.modes.iter().map(|s| s.frequency_std_hz).collect();
        chart = chart
            .with_series(
                Series::points("clusters (+-1 std)", clusters)
                    .with_color(1)
                    .with_size(5)
                    .with_x_errors(errs),
            )
            .with_y_range(0.0, max_order + 6.0);
        for s in &ssi.modes {
            chart = chart.with_marker(s.frequency_hz, format!("{:.3}", s.frequency_hz));
        }
    } else {
        chart.title = "SSI-cov stabilisation diagram (SSI did not run)".to_string();
        chart = chart.with_series(Series::points("", vec![]));
    }
    chart.to_svg(1200, 600)
}

/// Damping against frequency of every mode, SSI with +-1 standard deviation in both, FDD
/// beside it: how far apart the estimators are and how certain each number is.
/// Points of the estimates figure with their standard deviations (frequency in Hz, damping
/// in %).
#[derive(Default)]
struct ErrorPoints {
    xy: Vec<(f64, f64)>,
    x_std: Vec<f64>,
    y_std: Vec<f64>,
}

impl ErrorPoints {
    fn push(&mut self, m: &IdentifiedMode, damping: f64) {
        self.xy.push((m.frequency_hz, 100.0 * damping));
        self.x_std.push(m.frequency_std_hz.unwrap_or(0.0));
        self.y_std.push(100.0 * m.damping_std.unwrap_or(0.0));
    }
}

fn estimates_svg(r: &IdentifyResult) -> Result<String> {
    let range = shown_range(r);
    let mut chart = Chart::new(
        "Reported modes: damping vs frequency (+-1 standard deviation)",
        "frequency (Hz)",
        "damping ratio (%)",
    )
    .with_legend_outside()
    .with_x_range(range.0, range.1)
    .with_y_floor(0.0);
    // The reported numbers with their error bars, one series per estimator that gave them;
    // SSI-cov's own values beside the free-decay ones where those are reported.
    let mut reported_fd = ErrorPoints::default();
    let mut reported_ssi = ErrorPoints::default();
    let (mut ssi_beside, mut fdd) = (Vec::new(), Vec::new());
    for m in &r.modes {
        match (m.frequency_estimator, m.damping_ratio) {
            (Estimator::FreeDecay, Some(z)) => reported_fd.push(m, z),
            (Estimator::SsiCov, Some(z)) => reported_ssi.push(m, z),
            _ => {}
        }
        if m.frequency_estimator != Estimator::SsiCov
            && let Some(s) = &m.ssi
        {
            ssi_beside.push((s.cluster.frequency_hz, 100.0 * s.cluster.damping_ratio));
        }
        if let Some(f) = &m.fdd
            && let Some(z) = f.damping_ratio
        {
            fdd.push((f.frequency_hz, 100.0 * z));
        }
    }
    for (name, points, color) in [
        ("free decay (reported)", reported_fd, 2),
        ("SSI-cov (reported)", reported_ssi, 1),
    ] {
        if !points.xy.is_empty() {
            chart = chart.with_series(
                Series::points(name, points.xy)
                    .with_color(color)
                    .with_size(5)
                    .with_x_errors(points.x_std)
                    .with_y_errors(points.y_std),
            );
        }
    }
    if !ssi_beside.is_empty() {
        chart = chart.with_series(
            Series::points("SSI-cov", ssi_beside)
                .with_color(1)
                .with_size(3),
        );
    }
    chart = chart.with_series(
        Series::points("enhanced FDD", fdd)
            .with_color(0)
            .with_size(4),
    );
    for m in &r.modes {
        chart = chart.with_marker(m.frequency_hz, mode_label(m));
    }
    if r.modes.is_empty() {
        chart.title = "no modes identified".to_string();
    }
    chart.to_svg(1200, 550)
}

fn bandpassed_svg(r: &IdentifyResult) -> Result<String> {
    // Only FDD modes have a band-passed shape; SSI-only modes share the band of their
    // neighbour and are left out here.
    let with_phase: Vec<(usize, &IdentifiedMode, &crate::identify::FddEstimate)> = r
        .modes
        .iter()
        .enumerate()
        .filter_map(|(k, m)| m.fdd.as_ref().map(|f| (k, m, f)))
        .collect();
    if with_phase.is_empty() {
        return Chart::new(
            "no band-passed mode shapes",
            "time (s)",
            "band-passed signal",
        )
        .with_series(Series::points("", vec![]))
        .to_svg(800, 300);
    }
    let s = &r.signals;
    let dt = 1.0 / s.sample_rate_hz;
    let unit = s
        .units
        .first()
        .map(unit_label)
        .unwrap_or_else(|| "unit".into());
    let reference = s.names.iter().position(|n| *n == r.reference).unwrap_or(0);
    let charts: Vec<Chart> = with_phase
        .iter()
        .map(|(k, m, f)| {
            let nd = m
                .nodal
                .as_ref()
                .and_then(|n| n.nodal_diameter)
                .map_or(String::new(), |n| format!(", n = {n}"));
            let mut c = Chart::new(
                format!(
                    "mode {}: {:.3} Hz{nd}, band-pass {:.2}-{:.2} Hz",
                    k + 1,
                    m.frequency_hz,
                    f.phase.band_hz.0,
                    f.phase.band_hz.1
                ),
                "time (s)",
                format!("band-passed ({unit})"),
            )
            .with_legend_outside();
            let rel =
                crate::identify::ShapeComponent::from_complex(&s.names, &f.phase.shape, reference);
            for (i, (name, y)) in s.names.iter().zip(&f.phase.excerpt).enumerate() {
                let label = format!("{name} {:+.0} deg", rel[i].phase_deg);
                c = c.with_series(
                    Series::line(
                        label,
                        thin_minmax(
                            s.start_time_s + f.phase.excerpt_start_s,
                            dt,
                            y,
                            MAX_PLOT_POINTS,
                        ),
                    )
                    .with_color(i),
                );
            }
            c
        })
        .collect();
    let cols = if charts.len() > 1 { 2 } else { 1 };
    let rows = charts.len().div_ceil(cols);
    render_grid(&charts, cols, 1400, (330 * rows as u32).max(330))
}

fn mode_shapes_svg(r: &IdentifyResult, layout: Option<&SensorLayout>) -> Result<String> {
    if r.modes.is_empty() {
        return Chart::new("no modes identified", "channel", "amplitude")
            .with_series(Series::points("", vec![]))
            .to_svg(800, 300);
    }
    let Some(layout) = layout else {
        // Without positions: signed amplitude (real part relative to the reference) per channel.
        let charts: Vec<Chart> = r
            .modes
            .iter()
            .enumerate()
            .map(|(k, m)| {
                let pts: Vec<(f64, f64)> = m
                    .shape
                    .iter()
                    .enumerate()
                    .map(|(i, c)| (i as f64 + 1.0, c.amplitude * c.phase_deg.to_radians().cos()))
                    .collect();
                Chart::new(
                    format!(
                        "mode {}: {:.3} Hz (no sensor layout)",
                        k + 1,
                        m.frequency_hz
                    ),
                    "channel number",
                    "amplitude x cos(phase), relative",
                )
                .with_series(Series::line("", pts).with_style(SeriesStyle::LineAndPoints))
            })
            .collect();
        let cols = charts.len().min(2);
        let rows = charts.len().div_ceil(cols);
        return render_grid(&charts, cols, 1100, 350 * rows as u32);
    };
    let cols = r.modes.len().min(2);
    let rows = r.modes.len().div_ceil(cols);
    let (w, h) = (520 * cols as u32, 540 * rows as u32);
    let mut svg = String::new();
    {
        let root = SvgWriter::with_string(&mut svg, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let areas = root.split_evenly((rows, cols));
        for (k, (m, area)) in r.modes.iter().zip(areas.iter()).enumerate() {
            draw_wheel(area, k, m, r, layout)?;
        }
        root.present().map_err(draw_error)?;
    }
    Ok(svg)
}

fn draw_wheel(
    area: &DrawingArea<SvgWriter<'_>, plotters::coord::Shift>,
    k: usize,
    m: &IdentifiedMode,
    r: &IdentifyResult,
    layout: &SensorLayout,
) -> Result<()> {
    let nodal = m.nodal.as_ref();
    let title = format!(
        "mode {}: {:.3} Hz, {} ({})",
        k + 1,
        m.frequency_hz,
        nodal.map_or("no sensors in layout".to_string(), |n| n
            .description
            .clone()),
        match m.shape_source {
            ShapeSource::PhaseBandpass => "band-passed shape",
            ShapeSource::SsiModeVector => "SSI mode vector",
            ShapeSource::FreeDecayAmplitudes => "free-decay amplitudes",
        }
    );
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", TITLE_FONT_PX - 4))
        .margin(10)
        .build_cartesian_2d(-2.0f64..2.0f64, -1.9f64..1.7f64)
        .map_err(draw_error)?;
    draw_wheel_frame(&mut chart)?;
    if let Some(fit) = nodal.and_then(|n| {
        n.nodal_diameter
            .and_then(|d| n.fits.iter().find(|f| f.n == d))
    }) {
        draw_nodal_pattern(&mut chart, fit.n as f64, fit.coefficients)?;
    }
    draw_sensor_bars(&mut chart, m, r, layout)?;
    let note = match nodal.and_then(|n| n.note.as_ref()) {
        Some(note) => format!("MPC {:.2}; {note}", m.mpc),
        None => format!("MPC {:.2}", m.mpc),
    };
    for (li, line) in wrap_words(&note, 60).into_iter().enumerate() {
        chart
            .draw_series(std::iter::once(Text::new(
                line,
                (-1.95, -1.55 - 0.14 * li as f64),
                ("sans-serif", LABEL_FONT_PX - 4),
            )))
            .map_err(draw_error)?;
    }
    Ok(())
}

/// The chart the wheel is drawn on (unit radius, data coordinates).
type WheelChart<'a, 'b> = ChartContext<
    'a,
    SvgWriter<'b>,
    plotters::coord::cartesian::Cartesian2d<
        plotters::coord::types::RangedCoordf64,
        plotters::coord::types::RangedCoordf64,
    >,
>;

/// The rim and the 20 booms of the Enterprise wheel.
fn draw_wheel_frame(chart: &mut WheelChart<'_, '_>) -> Result<()> {
    let grey = RGBColor(200, 200, 200);
    let rim: Vec<(f64, f64)> = (0..=180)
        .map(|i| {
            let a = i as f64 * std::f64::consts::TAU / 180.0;
            (a.cos(), a.sin())
        })
        .collect();
    chart
        .draw_series(std::iter::once(PathElement::new(rim, grey.stroke_width(2))))
        .map_err(draw_error)?;
    for b in 0..20 {
        let a = (b as f64 * 18.0).to_radians();
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(0.0, 0.0), (a.cos(), a.sin())],
                grey.stroke_width(1),
            )))
            .map_err(draw_error)?;
    }
    Ok(())
}

/// The fitted nodal pattern `r = 1 + 0.35 Re(a cos n t + b sin n t) / max`.
fn draw_nodal_pattern(
    chart: &mut WheelChart<'_, '_>,
    n: f64,
    (a, b): (Complex64, Complex64),
) -> Result<()> {
    let vals: Vec<f64> = (0..=360)
        .map(|i| {
            let t = (i as f64).to_radians();
            (a * (n * t).cos() + b * (n * t).sin()).re
        })
        .collect();
    let max = vals.iter().fold(0.0f64, |x, v| x.max(v.abs())).max(1e-12);
    let curve: Vec<(f64, f64)> = vals
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let t = (i as f64).to_radians();
            let rr = 1.0 + 0.35 * v / max;
            (rr * t.cos(), rr * t.sin())
        })
        .collect();
    chart
        .draw_series(std::iter::once(PathElement::new(
            curve,
            palette(4).stroke_width(2),
        )))
        .map_err(draw_error)?;
    Ok(())
}

/// Sensors: a bar outward (moving with the reference) or inward (against it), scaled to the
/// largest channel, with the channel's amplitude and phase.
fn draw_sensor_bars(
    chart: &mut WheelChart<'_, '_>,
    m: &IdentifiedMode,
    r: &IdentifyResult,
    layout: &SensorLayout,
) -> Result<()> {
    let max_amp = m
        .shape
        .iter()
        .map(|c| c.amplitude)
        .fold(0.0f64, f64::max)
        .max(1e-12);
    for (i, c) in m.shape.iter().enumerate() {
        let Some(s) = layout.sensor_for(&r.signals.names[i]) else {
            continue;
        };
        let a = s.boom_angle_deg.to_radians();
        let signed = f64::from(s.polarity) * c.amplitude * c.phase_deg.to_radians().cos() / max_amp;
        let (x0, y0) = (a.cos(), a.sin());
        let rr = 1.0 + 0.35 * signed;
        let color = if signed >= 0.0 {
            palette(1)
        } else {
            palette(0)
        };
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(x0, y0), (rr * a.cos(), rr * a.sin())],
                color.stroke_width(5),
            )))
            .map_err(draw_error)?;
        chart
            .draw_series(std::iter::once(Circle::new((x0, y0), 5, BLACK.filled())))
            .map_err(draw_error)?;
        let label = format!("{} {:.2} {:+.0}deg", c.channel, c.amplitude, c.phase_deg);
        chart
            .draw_series(std::iter::once(Text::new(
                label,
                // Text hangs right and down from its anchor: shift it so it sits outside.
                (
                    1.1 * a.cos() - 0.375 * (1.0 - a.cos()),
                    1.42 * a.sin() + 0.1 * (1.0 + a.sin()) + 0.08,
                ),
                ("sans-serif", TICK_FONT_PX),
            )))
            .map_err(draw_error)?;
    }
    Ok(())
}

/// `text` cut into lines of about `width` characters at spaces.
fn wrap_words(text: &str, width: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut current = String::new();
    for word in text.split(' ') {
        if current.len() + word.len() > width {
            lines.push(std::mem::take(&mut current));
        }
        if !current.is_empty() {
            current.push(' ');
        }
        current.push_str(word);
    }
    lines.push(current);
    lines
}

fn frf_svg(r: &IdentifyResult) -> Result<String> {
    let Some(h) = &r.hammer else {
        return Chart::new("no force channel", "frequency (Hz)", "")
            .with_series(Series::points("", vec![]))
            .to_svg(600, 300);
    };
    let f = &h.frf;
    let range = shown_range(r);
    let hits = match h.hits.hits.len() {
        1 => "1 hit".to_string(),
        n => format!("{n} hits averaged"),
    };
    let unit = r
        .signals
        .units
        .first()
        .map_or("unit".to_string(), unit_label);
    let mut mag = Chart::new(
        format!("FRF magnitude ({hits}, block {:.3} s)", h.block_s()),
        "frequency (Hz)",
        format!("|H| ({unit} / N)"),
    )
    .with_log_y()
    .with_legend_outside()
    .with_x_range(range.0, range.1);
    // Six decades below the highest peak (120 dB, as an analyser shows an FRF): the 0 Hz line
    // of a force-windowed block is near zero and would otherwise stretch the axis by decades.
    let peak =
        f.h1.iter()
            .chain(&f.h2)
            .flat_map(|h| h.iter().zip(&f.frequencies_hz))
            .filter(|&(_, &fr)| fr > 0.0 && fr >= range.0 && fr <= range.1)
            .map(|(z, _)| z.norm())
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max);
    if peak > 0.0 {
        mag = mag.with_y_range(peak * 1e-6, peak * 2.0);
    }
    let mut phase = Chart::new("FRF phase (H1)", "frequency (Hz)", "phase (deg)")
        .with_legend_outside()
        .with_x_range(range.0, range.1)
        .with_y_range(-180.0, 180.0);
    let coh_title = match &f.coherence {
        Some(_) => format!("coherence ({hits})"),
        None => "coherence not shown: it needs at least 2 hits (1 by construction with 1 hit)"
            .to_string(),
    };
    let mut coh = Chart::new(coh_title, "frequency (Hz)", "coherence (-)")
        .with_legend_outside()
        .with_x_range(range.0, range.1)
        .with_y_range(0.0, 1.0);
    for (i, n) in r.signals.names.iter().enumerate() {
        let h1: Vec<f64> = f.h1[i].iter().map(|z| z.norm()).collect();
        let h2: Vec<f64> = f.h2[i].iter().map(|z| z.norm()).collect();
        let ph: Vec<f64> = f.h1[i].iter().map(|z| z.arg().to_degrees()).collect();
        mag = mag
            .with_series(
                Series::line(
                    format!("H1 {n}"),
                    line_points(&f.frequencies_hz, &h1, range),
                )
                .with_color(2 * i),
            )
            .with_series(
                Series::line(
                    format!("H2 {n}"),
                    line_points(&f.frequencies_hz, &h2, range),
                )
                .with_color(2 * i + 1)
                .with_size(1),
            );
        phase = phase.with_series(
            Series::points(
                format!("H1 {n}"),
                line_points(&f.frequencies_hz, &ph, range),
            )
            .with_color(2 * i)
            .with_size(1),
        );
        if let Some(c) = &f.coherence {
            coh = coh.with_series(
                Series::line(n.clone(), line_points(&f.frequencies_hz, &c[i], range))
                    .with_color(2 * i),
            );
        }
    }
    if f.coherence.is_none() {
        // A legend entry keeps the plot area as wide as the two panels above it.
        coh = coh.with_series(Series::points("not defined (1 hit)", vec![]).with_color(7));
    }
    for m in &h.modes {
        let label = format!("{:.2}", m.frequency_hz);
        mag = mag.with_marker(m.frequency_hz, label.clone());
        phase = phase.with_marker(m.frequency_hz, label.clone());
        coh = coh.with_marker(m.frequency_hz, label);
    }
    render_grid(&[mag, phase, coh], 1, 1200, 1100)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinning_keeps_extremes_and_short_series() {
        let y: Vec<f64> = (0..10_000)
            .map(|k| if k == 4321 { 9.0 } else { (k % 7) as f64 })
            .collect();
        let p = thin_minmax(0.0, 0.01, &y, 500);
        assert!(p.len() <= 500);
        assert!(p.iter().any(|&(t, v)| v == 9.0 && (t - 43.21).abs() < 1e-9));
        assert_eq!(
            thin_minmax(1.0, 0.5, &[1.0, 2.0], 500),
            vec![(1.0, 1.0), (1.5, 2.0)]
        );
    }

    #[test]
    fn unit_labels() {
        assert_eq!(unit_label(&Unit::MetersPerSecond2), "m/s2");
        assert_eq!(unit_label(&Unit::Other("g".into())), "g");
    }
}
