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
use serde::Serialize;

use crate::error::Result;
use crate::identify::{IdentifiedMode, IdentifyResult, PoleStatus, SsiMode, StreamingReport};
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
    /// Stable SSI modes that no FDD mode claimed.
    pub ssi_unmatched: Vec<SsiMode>,
    /// Warnings from ingest and the analysis.
    pub warnings: Vec<String>,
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
    /// How a streamed record was analysed (absent when it was held in memory).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub streaming: Option<StreamingReport>,
}

/// One mode in `modes.json`.
#[derive(Debug, Clone, Serialize)]
pub struct ModeEntry {
    /// Natural frequency, Hz.
    pub frequency_hz: f64,
    /// Damping ratio (fraction of critical), `null` if none could be estimated.
    pub damping_ratio: Option<f64>,
    /// `fdd`: frequency and damping come from (enhanced) FDD.
    pub method: &'static str,
    /// `efdd` or `half_power`.
    pub damping_method: crate::identify::DampingMethod,
    /// Modal phase collinearity of the phase-based shape.
    pub mpc: f64,
    /// Nodal diameter, `null` when unknown.
    pub nodal_diameter: Option<usize>,
    /// Shape relative to the reference channel.
    pub shape: Vec<crate::identify::ShapeComponent>,
    /// SSI-cov estimate of the same mode, `null` if none matched.
    pub ssi: Option<crate::identify::SsiComparison>,
    /// Details of the nodal-diameter fit.
    pub nodal: Option<crate::identify::NodalClassification>,
    /// FDD singular vector at the peak, relative to the reference.
    pub fdd_shape: Vec<ComplexComponent>,
    /// MAC between FDD vector and phase-based shape.
    pub mac_fdd_phase: f64,
    /// Band-pass used for the phase-based shape, Hz.
    pub band_pass_hz: (f64, f64),
    /// The FDD peak.
    pub peak: crate::identify::Peak,
    /// The damping fit.
    pub damping: crate::identify::DampingEstimate,
    /// FRF values at the mode, with a force channel.
    pub frf: Vec<crate::identify::pipeline::FrfAtMode>,
    /// Remarks.
    pub flags: Vec<String>,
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
        },
        analysis: AnalysisSection {
            analysed_sample_rate_hz: r.spectra.sample_rate_hz,
            excitation: r.excitation,
            band_hz: r.band_hz,
            welch_segment_samples: o.segment_len,
            welch_segment_s: o.segment_len as f64 / r.spectra.sample_rate_hz,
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
            streaming: r.streaming.clone(),
        },
        modes: r.modes.iter().map(|m| mode_entry(r, m)).collect(),
        ssi_unmatched: r.ssi_unmatched.clone(),
        warnings: r.warnings.clone(),
    }
}

fn mode_entry(r: &IdentifyResult, m: &IdentifiedMode) -> ModeEntry {
    ModeEntry {
        frequency_hz: m.frequency_hz,
        damping_ratio: m.damping_ratio,
        method: "fdd",
        damping_method: m.damping.method,
        mpc: m.phase.mpc,
        nodal_diameter: m.nodal.as_ref().and_then(|n| n.nodal_diameter),
        shape: m.shape.clone(),
        ssi: m.ssi.clone(),
        nodal: m.nodal.clone(),
        fdd_shape: r
            .signals
            .names
            .iter()
            .zip(&m.fdd_shape)
            .map(|(c, z)| ComplexComponent {
                channel: c.clone(),
                amplitude: z.norm(),
                phase_deg: z.arg().to_degrees(),
            })
            .collect(),
        mac_fdd_phase: m.mac_fdd_phase,
        band_pass_hz: m.phase.band_hz,
        peak: m.peak.clone(),
        damping: m.damping.clone(),
        frf: m.frf.clone(),
        flags: m.flags.clone(),
    }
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
        ("modes_bandpassed.svg", bandpassed_svg(r)?),
        ("mode_shapes.svg", mode_shapes_svg(r, layout)?),
    ];
    for (name, svg) in figures {
        let path = out_dir.join(name);
        write_atomic(&path, svg.as_bytes())?;
        written.push(path);
    }
    if r.frf.is_some() {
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

/// `frf.csv` with a force channel: |H1|, phase of H1, |H2| and coherence per response.
pub fn frf_table(r: &IdentifyResult) -> Result<Option<CsvTable>> {
    let Some(f) = &r.frf else { return Ok(None) };
    let mut header = vec!["frequency_hz".to_string()];
    for n in &r.signals.names {
        header.push(format!("h1_mag_{n}"));
        header.push(format!("h1_phase_deg_{n}"));
        header.push(format!("h2_mag_{n}"));
        header.push(format!("coherence_{n}"));
    }
    let mut t = CsvTable::new(header);
    for k in 0..f.frequencies_hz.len() {
        let mut row = vec![f.frequencies_hz[k]];
        for i in 0..f.h1.len() {
            row.push(f.h1[i][k].norm());
            row.push(f.h1[i][k].arg().to_degrees());
            row.push(f.h2[i][k].norm());
            row.push(f.coherence[i][k]);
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

/// Frequency range shown in spectra: the band, a little wider.
fn shown_range(r: &IdentifyResult) -> (f64, f64) {
    let nyq = r.signals.sample_rate_hz / 2.0;
    let (lo, hi) = r.band_hz;
    (
        (lo - 0.05 * (hi - lo)).max(0.0),
        (hi + 0.05 * (hi - lo)).min(nyq),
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
    .with_x_range(range.0, range.1);
    for (i, n) in r.signals.names.iter().enumerate() {
        psd = psd.with_series(
            Series::line(n.clone(), line_points(f, &r.spectra.auto(i), range)).with_size(1),
        );
    }
    let mut sv = Chart::new(
        "FDD singular values with picked peaks",
        "frequency (Hz)",
        format!("singular value (({unit})^2/Hz)"),
    )
    .with_log_y()
    .with_x_range(range.0, range.1);
    for k in 0..r.singular_values.channels {
        sv = sv.with_series(
            Series::line(
                format!("s{}", k + 1),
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
    let picks: Vec<(f64, f64)> = r
        .modes
        .iter()
        .map(|m| (m.peak.frequency_hz, m.peak.singular_value))
        .collect();
    sv = sv.with_series(
        Series::points("picked peaks", picks)
            .with_color(1)
            .with_size(5),
    );
    for m in &r.modes {
        psd = psd.with_marker(m.frequency_hz, format!("{:.3}", m.frequency_hz));
        sv = sv.with_marker(m.frequency_hz, format!("{:.3}", m.frequency_hz));
    }
    render_grid(&[psd, sv], 1, 1100, 900)
}

fn stabilisation_svg(r: &IdentifyResult) -> Result<String> {
    let range = shown_range(r);
    let mut chart = Chart::new(
        "SSI-cov stabilisation diagram",
        "frequency (Hz)",
        "model order",
    )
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
        chart = chart.with_y_range(0.0, max_order + 2.0);
        for s in &ssi.modes {
            chart = chart.with_marker(s.frequency_hz, format!("SSI {:.3}", s.frequency_hz));
        }
    } else {
        chart.title = "SSI-cov stabilisation diagram (SSI did not run)".to_string();
        chart = chart.with_series(Series::points("", vec![]));
    }
    chart.to_svg(1100, 600)
}

fn bandpassed_svg(r: &IdentifyResult) -> Result<String> {
    if r.modes.is_empty() {
        return Chart::new("no modes identified", "time (s)", "band-passed signal")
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
    let charts: Vec<Chart> = r
        .modes
        .iter()
        .enumerate()
        .map(|(k, m)| {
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
                    m.phase.band_hz.0,
                    m.phase.band_hz.1
                ),
                "time (s)",
                format!("band-passed ({unit})"),
            );
            for (i, (name, y)) in s.names.iter().zip(&m.phase.excerpt).enumerate() {
                let rel = &m.shape[i];
                let label = format!("{name} {:+.0} deg", rel.phase_deg);
                c = c.with_series(
                    Series::line(
                        label,
                        thin_minmax(
                            s.start_time_s + m.phase.excerpt_start_s,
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
    render_grid(&charts, cols, 1200, (330 * rows as u32).max(330))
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
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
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
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    k: usize,
    m: &IdentifiedMode,
    r: &IdentifyResult,
    layout: &SensorLayout,
) -> Result<()> {
    let nodal = m.nodal.as_ref();
    let title = format!(
        "mode {}: {:.3} Hz, {}",
        k + 1,
        m.frequency_hz,
        nodal.map_or("no sensors in layout".to_string(), |n| n
            .description
            .clone())
    );
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", TITLE_FONT_PX - 4))
        .margin(10)
        .build_cartesian_2d(-2.0f64..2.0f64, -1.9f64..1.7f64)
        .map_err(draw_error)?;
    let grey = RGBColor(200, 200, 200);
    // The rim and the 20 booms of the Enterprise wheel.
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
    // Fitted pattern: r = 1 + 0.35 Re(a cos n t + b sin n t) / max.
    if let Some(fit) = nodal.and_then(|n| {
        n.nodal_diameter
            .and_then(|d| n.fits.iter().find(|f| f.n == d))
    }) {
        let (a, b) = fit.coefficients;
        let n = fit.n as f64;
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
    }
    // Sensors: a bar outward (moving with the reference) or inward (against it), scaled to
    // the largest channel.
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
    let legend = match nodal {
        Some(n) => {
            let mut t = format!("MPC {:.2}", m.phase.mpc);
            if let Some(note) = &n.note {
                t.push_str("; ");
                t.push_str(note);
            }
            t
        }
        None => format!("MPC {:.2}", m.phase.mpc),
    };
    // Long notes are cut into lines of about 60 characters.
    let mut lines = Vec::new();
    let mut current = String::new();
    for word in legend.split(' ') {
        if current.len() + word.len() > 60 {
            lines.push(std::mem::take(&mut current));
        }
        if !current.is_empty() {
            current.push(' ');
        }
        current.push_str(word);
    }
    lines.push(current);
    for (li, line) in lines.iter().enumerate() {
        chart
            .draw_series(std::iter::once(Text::new(
                line.clone(),
                (-1.95, -1.55 - 0.14 * li as f64),
                ("sans-serif", LABEL_FONT_PX - 4),
            )))
            .map_err(draw_error)?;
    }
    Ok(())
}

fn frf_svg(r: &IdentifyResult) -> Result<String> {
    let Some(f) = &r.frf else {
        return Chart::new("no force channel", "frequency (Hz)", "")
            .with_series(Series::points("", vec![]))
            .to_svg(600, 300);
    };
    let range = shown_range(r);
    let mut mag = Chart::new(
        "FRF estimates (response per force)",
        "frequency (Hz)",
        "|H| (response unit / N)",
    )
    .with_log_y()
    .with_x_range(range.0, range.1);
    let mut coh = Chart::new("ordinary coherence", "frequency (Hz)", "coherence (-)")
        .with_x_range(range.0, range.1)
        .with_y_range(0.0, 1.0);
    for (i, n) in r.signals.names.iter().enumerate() {
        let h1: Vec<f64> = f.h1[i].iter().map(|z| z.norm()).collect();
        let h2: Vec<f64> = f.h2[i].iter().map(|z| z.norm()).collect();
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
        coh = coh.with_series(
            Series::line(
                n.clone(),
                line_points(&f.frequencies_hz, &f.coherence[i], range),
            )
            .with_color(2 * i),
        );
    }
    for m in &r.modes {
        mag = mag.with_marker(m.frequency_hz, format!("{:.2}", m.frequency_hz));
    }
    render_grid(&[mag, coh], 1, 1100, 800)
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
