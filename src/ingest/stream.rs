//! [`CsvStream`]: the one CSV parser, reading a recording block by block in bounded memory.
//!
//! Opening a stream sniffs the dialect, reads and interprets the header and then reads the
//! first [`FIRST_BLOCK_ROWS`] rows, from which the nominal time step is fixed (see
//! [`super::timing`]). [`CsvStream::next_block`] then returns blocks of per-channel samples
//! in SI units, each row validated as it is read (numbers, row length, time increasing and
//! regular); errors name the same file, line and column whichever way the file is read.
//! Checks that need the whole record (flat channels; clipping, short record and sample-rate
//! warnings; the final sample rate) are made when the end is reached.
//!
//! Memory is the read buffer, the first block and the caller's block: O(block), not O(file).
//!
//! Timing in streaming mode: the nominal step, and with it the sample rate returned by
//! [`CsvStream::sample_rate_hz`] while reading, comes from the first block. Later steps are
//! checked against it. Without resampling the final rate ([`StreamSummary::sample_rate_hz`])
//! is the mean over the whole record (number of steps / time span), which for a file that
//! passed the checks agrees with the first-block estimate to within its time-stamp
//! resolution divided by the first block's duration; with resampling the rate stays the
//! first-block one, as that is the grid the samples were put on.

use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use super::checks::{self, ChannelStats};
use super::dialect::{self, Dialect, SNIFF_BYTES};
use super::header::{self, ColumnLayout, ColumnRole};
use super::outliers::{self, Outlier, OutlierKind, Screen};
use super::resample::LinearResampler;
use super::timing::{self, TimingChecker, TimingMode, sig};
use super::tokenizer::{TokenError, Tokenizer};
use super::{IngestOptions, TimingReport, Unit, cell};
use crate::error::{Error, Location, OptionHint, Result};

/// Rows read when the stream is opened, to fix the nominal time step.
pub const FIRST_BLOCK_ROWS: usize = 4096;

/// One channel of a stream.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelInfo {
    /// Name from the header, without the unit.
    pub name: String,
    /// Unit of the samples (after conversion to SI).
    pub unit: Unit,
    /// The header text of the column, as written.
    pub header: String,
    /// 1-based column number in the file.
    pub column: usize,
}

/// Consecutive samples of every channel.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SampleBlock {
    /// One vector per channel, in channel order, all of the same length.
    pub channels: Vec<Vec<f64>>,
    /// Index of the block's first sample in the recording.
    pub start_index: usize,
}

impl SampleBlock {
    /// Number of samples per channel.
    pub fn len(&self) -> usize {
        self.channels.first().map_or(0, Vec::len)
    }

    /// Whether the block holds no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// What is known once a stream has been read to the end.
#[derive(Debug, Clone, PartialEq)]
pub struct StreamSummary {
    /// Sample rate in Hz (see the module docs for how it is estimated).
    pub sample_rate_hz: f64,
    /// Time of the first sample in s.
    pub start_time_s: f64,
    /// Number of samples per channel.
    pub samples: usize,
    /// Regularity of the time stamps.
    pub timing: TimingReport,
    /// Non-fatal findings.
    pub warnings: Vec<String>,
}

/// The rows read at opening, replayed before reading on.
#[derive(Debug, Default)]
struct FirstBlock {
    times: Vec<f64>,
    resolutions: Vec<f64>,
    lines: Vec<usize>,
    values: Vec<f64>,
    next: usize,
}

/// The time stamp of the current row.
#[derive(Debug, Clone, Copy, Default)]
struct RowTime {
    time_s: f64,
    resolution_s: f64,
}

/// A CSV recording read block by block; see the module docs.
pub struct CsvStream<R> {
    source: PathBuf,
    options: IngestOptions,
    dialect: Dialect,
    layout: ColumnLayout,
    tokenizer: Tokenizer<R>,
    info: Vec<ChannelInfo>,
    to_si: Vec<f64>,
    mode: Option<TimingMode>,
    timing: Option<TimingChecker>,
    resampler: Option<LinearResampler>,
    sample_rate_hz: f64,
    start_time_s: f64,
    first_block: FirstBlock,
    row: Vec<f64>,
    row_time: RowTime,
    row_line: usize,
    stats: Vec<ChannelStats>,
    screen: Screen<RowTime>,
    samples_out: usize,
    pending_empty_line: Option<usize>,
    done: bool,
    failed: bool,
    warnings: Vec<String>,
    summary: Option<StreamSummary>,
}

impl CsvStream<File> {
    /// Opens the CSV file at `path`.
    pub fn open(path: &Path, options: &IngestOptions) -> Result<Self> {
        let file = crate::files::open_input(path)?;
        Self::from_reader(file, path, options)
    }
}

impl<R: Read> CsvStream<R> {
    /// Reads a recording from `reader`; `source` names it in messages.
    pub fn from_reader(reader: R, source: &Path, options: &IngestOptions) -> Result<Self> {
        options.validate()?;
        let mut tokenizer = Tokenizer::new(reader, b',');
        let (sample, complete) = tokenizer
            .peek(SNIFF_BYTES)
            .map_err(|e| Error::io(source, e))?;
        check_text_file(sample, source)?;
        let dialect = dialect::sniff(sample, complete);
        tokenizer.set_delimiter(dialect.delimiter);
        if dialect.separator_line {
            tokenizer
                .next_record()
                .map_err(|e| token_error(source, e))?;
        }
        let Some(header_line) = tokenizer
            .next_record()
            .map_err(|e| token_error(source, e))?
        else {
            return Err(Error::input(
                Location::file(source),
                "the file is empty: expected a header row with column names and rows of numbers",
            ));
        };
        let fields: Vec<String> = (0..tokenizer.len())
            .map(|i| header::decode_text(tokenizer.field(i)))
            .collect();
        let layout = header::parse_header(&fields, header_line, source, options)?;
        let info = layout
            .channels
            .iter()
            .map(|c| ChannelInfo {
                name: c.name.clone(),
                unit: c.unit.clone(),
                header: c.label.clone(),
                column: c.index + 1,
            })
            .collect();
        let mode = layout.time.as_ref().map(|_| {
            if options.sample_rate_hz.is_some() {
                TimingMode::Observe
            } else if options.resample {
                TimingMode::Resample
            } else {
                TimingMode::Enforce
            }
        });
        let channels = layout.channels.len();
        let screen = Screen::new(
            options.spikes,
            layout
                .channels
                .iter()
                .map(|c| {
                    options
                        .max_abs
                        .unwrap_or_else(|| outliers::physical_limit(&c.unit))
                })
                .collect(),
            &layout
                .channels
                .iter()
                .map(|c| c.unit != Unit::Newton)
                .collect::<Vec<_>>(),
        );
        let mut stream = Self {
            source: source.to_path_buf(),
            options: options.clone(),
            dialect,
            to_si: layout.channels.iter().map(|c| c.to_si).collect(),
            warnings: layout.warnings.clone(),
            layout,
            tokenizer,
            info,
            mode,
            timing: None,
            resampler: None,
            sample_rate_hz: options.sample_rate_hz.unwrap_or(f64::NAN),
            start_time_s: 0.0,
            first_block: FirstBlock::default(),
            row: vec![0.0; channels],
            row_time: RowTime::default(),
            row_line: header_line,
            stats: vec![ChannelStats::default(); channels],
            screen,
            samples_out: 0,
            pending_empty_line: None,
            done: false,
            failed: false,
            summary: None,
        };
        stream.read_first_block()?;
        Ok(stream)
    }

    /// Reads the first block, checks it and fixes the nominal step and the rate estimate.
    fn read_first_block(&mut self) -> Result<()> {
        let channels = self.info.len();
        let mut block = FirstBlock {
            times: Vec::with_capacity(FIRST_BLOCK_ROWS),
            resolutions: Vec::with_capacity(FIRST_BLOCK_ROWS),
            lines: Vec::with_capacity(FIRST_BLOCK_ROWS),
            values: Vec::with_capacity(FIRST_BLOCK_ROWS * channels),
            next: 0,
        };
        let strict = matches!(self.mode, Some(TimingMode::Enforce | TimingMode::Resample));
        while block.lines.len() < FIRST_BLOCK_ROWS && self.read_row()? {
            if strict
                && let (Some(&prev), Some(&prev_line)) = (block.times.last(), block.lines.last())
                && self.row_time.time_s <= prev
            {
                return Err(self.time_error(timing::not_increasing_message(
                    self.row_time.time_s,
                    prev,
                    prev_line,
                )));
            }
            block.times.push(self.row_time.time_s);
            block.resolutions.push(self.row_time.resolution_s);
            block.lines.push(self.row_line);
            block.values.extend_from_slice(&self.row);
        }
        match block.lines.len() {
            0 => {
                return Err(Error::input(
                    Location::file(&self.source).line(self.layout.line),
                    "no data rows after the header: expected rows of numbers",
                ));
            }
            1 => {
                return Err(Error::input(
                    Location::file(&self.source).line(block.lines[0]),
                    "only one data row: a recording needs at least two samples",
                ));
            }
            _ => {}
        }
        if let Some(mode) = self.mode {
            let steps: Vec<f64> = block.times.windows(2).map(|w| w[1] - w[0]).collect();
            self.start_time_s = block.times[0];
            match TimingChecker::new(&steps, self.options.jitter_tolerance, mode) {
                Some(checker) => {
                    let first_block_mean =
                        (block.times[block.times.len() - 1] - block.times[0]) / steps.len() as f64;
                    match mode {
                        TimingMode::Enforce => self.sample_rate_hz = 1.0 / first_block_mean,
                        TimingMode::Resample => {
                            self.sample_rate_hz = 1.0 / checker.nominal_step_s();
                            self.resampler = Some(LinearResampler::new(
                                block.times[0],
                                checker.nominal_step_s(),
                                channels,
                            ));
                        }
                        TimingMode::Observe => {}
                    }
                    self.timing = Some(checker);
                }
                // Only possible when observing: the time column is not used anyway.
                None => self.timing = None,
            }
        }
        self.screen.set_scales(&block.values, block.lines.len());
        self.first_block = block;
        Ok(())
    }

    /// The next row through the outlier screen (one row behind [`CsvStream::next_raw_row`]).
    fn next_screened_row(&mut self) -> Result<bool> {
        loop {
            let got = self.next_raw_row()?;
            let step = if got {
                self.screen.push(&self.row, self.row_time, self.row_line)
            } else {
                self.screen.flush()
            };
            match step.map_err(|o| self.outlier_error(&o))? {
                Some((time, line)) => {
                    self.row.copy_from_slice(self.screen.ready());
                    self.row_time = time;
                    self.row_line = line;
                    return Ok(true);
                }
                None if got => continue,
                None => return Ok(false),
            }
        }
    }

    fn outlier_error(&self, o: &Outlier) -> Error {
        let column = &self.layout.channels[o.channel];
        let mask = |effect: &str| OptionHint::set("spikes", "mask", effect);
        let (advice, hints) = match o.kind {
            OutlierKind::OutOfRange { .. } => (
                "; an overload or error value of the logger?",
                vec![
                    mask("replaces isolated ones by the mean of their neighbours"),
                    OptionHint::new("max_abs", "sets the limit"),
                ],
            ),
            OutlierKind::Spike { .. } => (
                "",
                vec![mask(
                    "replaces isolated spikes by the mean of their neighbours",
                )],
            ),
            OutlierKind::LongRun { .. } => {
                ("; repair the recording or leave that part out", Vec::new())
            }
        };
        let e = Error::input(
            Location::file(&self.source)
                .line(o.line)
                .column(self.layout.column_label(column.index)),
            format!("sample {}{advice}", outliers::describe(o, &column.unit)),
        );
        if hints.is_empty() {
            e
        } else {
            e.with_hints(hints)
        }
    }

    /// The next raw row into `row`/`row_time`/`row_line`: from the first block, then the file.
    fn next_raw_row(&mut self) -> Result<bool> {
        let b = &mut self.first_block;
        if b.next < b.lines.len() {
            let i = b.next;
            let n = self.row.len();
            self.row.copy_from_slice(&b.values[i * n..(i + 1) * n]);
            self.row_time = RowTime {
                time_s: b.times[i],
                resolution_s: b.resolutions[i],
            };
            self.row_line = b.lines[i];
            b.next += 1;
            if b.next == b.lines.len() {
                // Release the first block's memory once it is replayed.
                *b = FirstBlock::default();
            }
            return Ok(true);
        }
        self.read_row()
    }

    /// Reads and validates one data row from the file.
    fn read_row(&mut self) -> Result<bool> {
        loop {
            let Some(line) = self
                .tokenizer
                .next_record()
                .map_err(|e| token_error(&self.source, e))?
            else {
                return Ok(false);
            };
            let t = &self.tokenizer;
            let n = t.len();
            if (0..n).all(|i| t.field(i).trim_ascii().is_empty()) {
                self.pending_empty_line.get_or_insert(line);
                continue;
            }
            if let Some(empty) = self.pending_empty_line {
                return Err(Error::input(
                    Location::file(&self.source).line(empty),
                    "the row holds no values (only delimiters or spaces); empty rows are \
                     allowed only at the end of the file",
                ));
            }
            self.row_line = line;
            let width = self.layout.width;
            let trailing_empty = n == width + 1 && t.field(width).trim_ascii().is_empty();
            if n != width && !trailing_empty {
                return Err(self.ragged_error(n, line));
            }
            for (i, role) in self.layout.roles.iter().enumerate() {
                let field = t.field(i);
                match *role {
                    ColumnRole::Channel(k) => {
                        let v = cell::parse_number(field, self.dialect.decimal_comma)
                            .map_err(|p| self.cell_error(&p, line, i))?;
                        self.row[k] = v * self.to_si[k];
                    }
                    ColumnRole::Time => {
                        let v = cell::parse_number(field, self.dialect.decimal_comma)
                            .map_err(|p| self.cell_error(&p, line, i))?;
                        let to_s = self.layout.time.as_ref().map_or(1.0, |c| c.to_seconds);
                        self.row_time = RowTime {
                            time_s: v * to_s,
                            resolution_s: cell::print_resolution(field) * to_s,
                        };
                    }
                    ColumnRole::Ignored => {}
                }
            }
            return Ok(true);
        }
    }

    fn cell_error(&self, problem: &cell::CellProblem, line: usize, index: usize) -> Error {
        Error::input(
            Location::file(&self.source)
                .line(line)
                .column(self.layout.column_label(index)),
            problem.message(self.dialect.decimal_comma),
        )
    }

    fn ragged_error(&self, fields: usize, line: usize) -> Error {
        let width = self.layout.width;
        let header = format!(
            "the header (line {}) has {width} column{}",
            self.layout.line,
            if width == 1 { "" } else { "s" }
        );
        if fields < width {
            Error::input(
                Location::file(&self.source)
                    .line(line)
                    .column(self.layout.column_label(fields)),
                format!(
                    "missing value: the row has {fields} field{}, {header}; every row needs a \
                     value in every column",
                    if fields == 1 { "" } else { "s" }
                ),
            )
        } else {
            Error::input(
                Location::file(&self.source).line(line).column(width + 1),
                format!(
                    "the row has {fields} fields, {header} ({} delimiter): remove the extra \
                     values or name their columns in the header",
                    self.dialect.delimiter_name()
                ),
            )
        }
    }

    fn time_error(&self, message: String) -> Error {
        let index = self.layout.time.as_ref().map_or(0, |c| c.index);
        Error::input(
            Location::file(&self.source)
                .line(self.row_line)
                .column(self.layout.column_label(index)),
            message,
        )
    }

    /// The file or source the stream reads, as given.
    pub fn source(&self) -> &Path {
        &self.source
    }

    /// The detected dialect.
    pub fn dialect(&self) -> &Dialect {
        &self.dialect
    }

    /// The channels, in file order.
    pub fn channels(&self) -> &[ChannelInfo] {
        &self.info
    }

    /// Channel names, in file order.
    pub fn channel_names(&self) -> Vec<String> {
        self.info.iter().map(|c| c.name.clone()).collect()
    }

    /// The sample rate in Hz: given, or estimated from the first block (see the module docs).
    pub fn sample_rate_hz(&self) -> f64 {
        self.sample_rate_hz
    }

    /// Time of the first sample in s (0 without a time column).
    pub fn start_time_s(&self) -> f64 {
        self.start_time_s
    }

    /// Samples per channel returned so far.
    pub fn samples_read(&self) -> usize {
        self.samples_out
    }

    /// The timing statistics of the rows read so far.
    pub fn timing(&self) -> TimingReport {
        if let Some(summary) = &self.summary {
            return summary.timing.clone();
        }
        self.timing_report()
    }

    fn timing_report(&self) -> TimingReport {
        match (&self.timing, self.mode) {
            (Some(checker), Some(TimingMode::Enforce | TimingMode::Resample)) => {
                checker.report(self.resampler.is_some())
            }
            _ => TimingReport::uniform(self.sample_rate_hz),
        }
    }

    /// Warnings so far; complete once the end has been reached.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Reads up to `max_rows` samples per channel. `None` at the end of the recording (after
    /// the end-of-record checks passed); a returned block is never empty.
    pub fn next_block(&mut self, max_rows: usize) -> Result<Option<SampleBlock>> {
        let mut block = SampleBlock {
            channels: vec![Vec::with_capacity(max_rows.min(1 << 16)); self.info.len()],
            start_index: 0,
        };
        Ok((self.read_block(max_rows, &mut block)? > 0).then_some(block))
    }

    /// Like [`CsvStream::next_block`], reusing `block`'s memory: clears it, fills in up to
    /// `max_rows` samples per channel and returns their number (0 at the end).
    pub fn read_block(&mut self, max_rows: usize, block: &mut SampleBlock) -> Result<usize> {
        block.channels.resize_with(self.info.len(), Vec::new);
        block.channels.iter_mut().for_each(Vec::clear);
        block.start_index = self.samples_out;
        self.append_samples(max_rows, &mut block.channels)
    }

    /// Appends up to `max_rows` samples to each of `out` (one vector per channel).
    pub(crate) fn append_samples(
        &mut self,
        max_rows: usize,
        out: &mut [Vec<f64>],
    ) -> Result<usize> {
        if self.failed {
            return Err(Error::analysis(format!(
                "reading {} stopped at an earlier error",
                self.source.display()
            )));
        }
        let result = self.append_samples_inner(max_rows.max(1), out);
        if result.is_err() {
            self.failed = true;
        }
        result
    }

    fn append_samples_inner(&mut self, max_rows: usize, out: &mut [Vec<f64>]) -> Result<usize> {
        let mut produced = 0;
        while produced < max_rows {
            if let Some(r) = &mut self.resampler
                && r.pending()
            {
                let emitted = r.emit(max_rows - produced, out);
                produced += emitted;
                self.samples_out += emitted;
                continue;
            }
            if self.done || !self.next_screened_row()? {
                if !self.done {
                    self.finish_checks()?;
                    self.done = true;
                }
                break;
            }
            if let Some(checker) = &mut self.timing {
                let RowTime {
                    time_s,
                    resolution_s,
                } = self.row_time;
                if let Err(problem) = checker.check(time_s, resolution_s, self.row_line) {
                    let e = self.time_error(problem.message);
                    return Err(match problem.hint {
                        Some(hint) => e.with_hints(vec![hint]),
                        None => e,
                    });
                }
            }
            for (s, &x) in self.stats.iter_mut().zip(&self.row) {
                s.push(x);
            }
            match &mut self.resampler {
                Some(r) => r.push(self.row_time.time_s, &self.row),
                None => {
                    for (o, &x) in out.iter_mut().zip(&self.row) {
                        o.push(x);
                    }
                    produced += 1;
                    self.samples_out += 1;
                }
            }
        }
        Ok(produced)
    }

    /// End-of-record checks: flat channels, warnings, final rate and timing.
    fn finish_checks(&mut self) -> Result<()> {
        for (stats, column) in self.stats.iter().zip(&self.layout.channels) {
            if let Some(value) = stats.flat_value() {
                return Err(Error::input(
                    Location::file(&self.source).column(self.layout.column_label(column.index)),
                    format!(
                        "channel `{}` is flat: all {} samples equal {}{}; a disconnected or \
                         stuck sensor? Remove the column or repair the recording",
                        column.name,
                        stats.samples(),
                        sig(value),
                        checks::unit_suffix(&column.unit)
                    ),
                ));
            }
        }
        let mut warnings = std::mem::take(&mut self.warnings);
        let names = self.channel_names();
        let units: Vec<Unit> = self.info.iter().map(|c| c.unit.clone()).collect();
        warnings.extend(self.screen.warnings(&names, &units));
        for (stats, info) in self.stats.iter().zip(&self.info) {
            warnings.extend(stats.clipping_warning(&info.name, &info.unit));
        }
        match (self.mode, &self.timing) {
            (Some(TimingMode::Enforce), Some(checker)) => {
                if let Some((first, last)) = checker.span_s()
                    && checker.steps() > 0
                {
                    self.sample_rate_hz = checker.steps() as f64 / (last - first);
                }
            }
            (Some(TimingMode::Resample), Some(checker)) => {
                let mut note = format!(
                    "resampled onto a uniform {} Hz grid by linear interpolation ({} of {} time \
                     steps were irregular)",
                    sig(self.sample_rate_hz),
                    checker.irregular_steps(),
                    checker.steps()
                );
                if let Some((gap, line)) = checker.largest_gap() {
                    note.push_str(&format!(
                        "; gaps longer than 1.5 steps were bridged by straight lines, the \
                         longest {} s ending on line {line}: values there are interpolated, \
                         not measured",
                        sig(gap)
                    ));
                }
                warnings.push(note);
            }
            (Some(TimingMode::Observe), checker) => {
                let label = self.layout.time.as_ref().map_or("", |c| c.label.as_str());
                let suggested = checker
                    .as_ref()
                    .map(|c| {
                        format!(
                            "; its time stamps suggest {} Hz",
                            sig(1.0 / c.nominal_step_s())
                        )
                    })
                    .unwrap_or_default();
                warnings.push(format!(
                    "time column `{label}` not used: the sample rate was given ({} Hz){suggested}",
                    sig(self.sample_rate_hz)
                ));
            }
            _ => {}
        }
        if self.mode.is_none() && self.options.resample {
            warnings
                .push("`resample = true` has no effect: the file has no time column".to_string());
        }
        let duration_s = self.samples_out as f64 / self.sample_rate_hz;
        warnings.extend(checks::short_record_warning(
            duration_s,
            self.options.lowest_frequency_hz,
        ));
        warnings.extend(checks::rate_warning(
            self.sample_rate_hz,
            self.options.expected_sample_rate_hz,
        ));
        self.warnings = warnings;
        self.summary = Some(StreamSummary {
            sample_rate_hz: self.sample_rate_hz,
            start_time_s: self.start_time_s,
            samples: self.samples_out,
            timing: self.timing_report(),
            warnings: self.warnings.clone(),
        });
        Ok(())
    }

    /// Reads (and validates) whatever is left and returns the summary of the whole record.
    pub fn finish(mut self) -> Result<StreamSummary> {
        let mut sink = vec![Vec::new(); self.info.len()];
        loop {
            if let Some(summary) = self.summary.take() {
                return Ok(summary);
            }
            sink.iter_mut().for_each(Vec::clear);
            self.append_samples(FIRST_BLOCK_ROWS, &mut sink)?;
        }
    }

    /// The summary, once the end has been reached (`None` before).
    pub fn summary(&self) -> Option<&StreamSummary> {
        self.summary.as_ref()
    }
}

/// Rejects binary files and UTF-16 text with a message saying what to do.
/// The error for a tokenizer failure in `source`.
fn token_error(source: &Path, e: TokenError) -> Error {
    match e {
        TokenError::Io(e) => Error::io(source, e),
        TokenError::UnclosedQuote { line, column } => Error::input(
            Location::file(source).line(line).column(column),
            "this quote is not closed on its line: a quoted field cannot span lines (a stray \
             `\"`? remove it, or close the quote before the line ends)",
        ),
    }
}

fn check_text_file(sample: &[u8], source: &Path) -> Result<()> {
    let at = || Location::file(source);
    if sample.starts_with(b"PK\x03\x04") {
        return Err(Error::input(
            at(),
            "this is a ZIP archive (an Excel .xlsx workbook?), not a CSV file: export the sheet \
             as CSV (UTF-8)",
        ));
    }
    if sample.starts_with(b"\xFF\xFE") || sample.starts_with(b"\xFE\xFF") {
        return Err(Error::input(
            at(),
            "the file is UTF-16 text: save it as UTF-8 CSV",
        ));
    }
    if sample.contains(&0) {
        return Err(Error::input(
            at(),
            "the file holds binary data (NUL bytes), not CSV text",
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ingest::{STANDARD_GRAVITY_M_S2, parse_recording, read_recording_from};

    fn parse_with(text: &str, options: &IngestOptions) -> Result<crate::ingest::Recording> {
        parse_recording(text, Path::new("run.csv"), options)
    }

    fn parse(text: &str) -> crate::ingest::Recording {
        parse_with(text, &IngestOptions::default()).unwrap()
    }

    fn err_with(text: &str, options: &IngestOptions) -> String {
        parse_with(text, options).unwrap_err().to_string()
    }

    fn err(text: &str) -> String {
        err_with(text, &IngestOptions::default())
    }

    fn samples(r: &crate::ingest::Recording, k: usize) -> &[f64] {
        &r.channels[k].samples
    }

    #[test]
    fn comma_file_with_time_column() {
        let r = parse("time,s1,s2\n0,1,2\n0.01,2,1\n0.02,3,5\n");
        assert_eq!(r.channel_names(), ["s1", "s2"]);
        assert_eq!(samples(&r, 0), [1.0, 2.0, 3.0]);
        assert_eq!(samples(&r, 1), [2.0, 1.0, 5.0]);
        assert!((r.sample_rate_hz - 100.0).abs() < 1e-9);
        assert_eq!(r.start_time_s, 0.0);
        assert!(r.timing.from_time_column && !r.timing.resampled);
        assert!(r.warnings.is_empty(), "{:?}", r.warnings);
        assert_eq!(r.channels[0].unit, Unit::Unknown);
    }

    #[test]
    fn semicolon_file_with_decimal_commas() {
        let r = parse("Zeit (s);a (m/s2);b (g)\n0,00;1,25;-0,5\n0,01;3,5;0,25\n0,02;-1e-1;1,0\n");
        assert_eq!(r.channel_names(), ["a", "b"]);
        assert_eq!(samples(&r, 0), [1.25, 3.5, -0.1]);
        assert_eq!(
            samples(&r, 1),
            [
                -0.5 * STANDARD_GRAVITY_M_S2,
                0.25 * STANDARD_GRAVITY_M_S2,
                STANDARD_GRAVITY_M_S2
            ]
        );
        assert_eq!(r.channels[1].unit, Unit::MetersPerSecond2);
        assert!((r.sample_rate_hz - 100.0).abs() < 1e-9);
    }

    #[test]
    fn tab_delimited_file() {
        let r = parse("t\tx\ty\n0\t1\t2\n0.5\t2\t3\n1.0\t3\t5\n");
        assert_eq!(r.channel_names(), ["x", "y"]);
        assert!((r.sample_rate_hz - 2.0).abs() < 1e-12);
    }

    #[test]
    fn trailing_delimiter_on_rows_and_on_the_header() {
        // The CESSIPy phone file: header without, every data row with a trailing comma.
        let text =
            "Time (s),X-Axis (m/s2),Y- Axis (m/s2)\n0.0,0.1,0.2,\n0.002,0.3,0.1,\n0.004,0.2,0.4,\n";
        let r = parse(text);
        assert_eq!(r.channel_names(), ["X-Axis", "Y- Axis"]);
        assert_eq!(samples(&r, 1), [0.2, 0.1, 0.4]);
        assert_eq!(r.channels[0].unit, Unit::MetersPerSecond2);
        let r = parse("t;a;b;\n0;1;2;\n1;2;1;\n");
        assert_eq!(r.channel_names(), ["a", "b"]);
    }

    #[test]
    fn crlf_bom_and_quoted_fields() {
        let text = "\u{feff}\"time (ms)\",\"s 1 [g]\",\"s,2\"\r\n\"0\",\"0.5\",1\r\n1,\"-0.5\",2\r\n2,0.25,3\r\n";
        let r = parse(text);
        assert_eq!(r.channel_names(), ["s 1", "s,2"]);
        assert!((r.sample_rate_hz - 1000.0).abs() < 1e-9);
        assert_eq!(samples(&r, 0)[1], -0.5 * STANDARD_GRAVITY_M_S2);
        assert_eq!(samples(&r, 1), [1.0, 2.0, 3.0]);
    }

    #[test]
    fn blank_and_empty_rows_at_the_end_are_fine() {
        let r = parse("t;a\n0;1\n1;2\n;\n \n\n\n");
        assert_eq!(samples(&r, 0), [1.0, 2.0]);
        // Blank lines inside the data are skipped too; line numbers still count them.
        let r = parse("t,a\n0,1\n\n1,2\n2,3\n");
        assert_eq!(samples(&r, 0), [1.0, 2.0, 3.0]);
    }

    #[test]
    fn no_time_column_with_a_given_sample_rate() {
        let options = IngestOptions {
            sample_rate_hz: Some(128.0),
            ..IngestOptions::default()
        };
        let r = parse_with("s1,s2\n1,2\n2,1\n3,3\n", &options).unwrap();
        assert_eq!(r.sample_rate_hz, 128.0);
        assert!(!r.timing.from_time_column);
        assert_eq!(r.timing.median_step_s, 1.0 / 128.0);
        assert!(r.warnings.is_empty());
    }

    #[test]
    fn a_given_sample_rate_wins_over_a_time_column_with_a_warning() {
        let options = IngestOptions {
            sample_rate_hz: Some(50.0),
            ..IngestOptions::default()
        };
        // Time stamps that would be rejected (not increasing) are only reported on.
        let r = parse_with("t,a\n0,1\n0.01,2\n0.005,3\n", &options).unwrap();
        assert_eq!(r.sample_rate_hz, 50.0);
        assert!(!r.timing.from_time_column);
        assert!(
            r.warnings[0].contains("time column `t` not used") && r.warnings[0].contains("suggest"),
            "{:?}",
            r.warnings
        );
    }

    #[test]
    fn excel_sep_line_and_latin1_units() {
        let mut bytes = b"sep=;\r\nt;a (m/s\xB2)\r\n0;1,5\r\n1;2\r\n1,5;x\r\n".to_vec();
        let e = read_recording_from(&bytes[..], Path::new("x.csv"), &IngestOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("x.csv, line 5, column 2 (a (m/s²)):"), "{e}");
        bytes.truncate(bytes.len() - 8);
        let r =
            read_recording_from(&bytes[..], Path::new("x.csv"), &IngestOptions::default()).unwrap();
        assert_eq!(r.channels[0].unit, Unit::MetersPerSecond2);
        assert_eq!(r.channels[0].samples, [1.5, 2.0]);
    }

    #[test]
    fn cell_errors_name_line_and_column() {
        let e = err("time,s1,s2\n0,1,2\n0.01,abc,1\n");
        assert!(
            e.starts_with("run.csv, line 3, column 2 (s1): expected a number")
                && e.contains("found \"abc\""),
            "{e}"
        );
        let e = err("time,s1,s2\n0,1,2\n0.01,1,NaN\n");
        assert!(
            e.starts_with("run.csv, line 3, column 3 (s2): \"NaN\" is not a finite number"),
            "{e}"
        );
        let e = err("time,s1,s2\n0,1,2\n0.01,-inf,1\n");
        assert!(
            e.contains("line 3, column 2 (s1)") && e.contains("-inf"),
            "{e}"
        );
        let e = err("time,s1,s2\n0,1,2\n0.01,,1\n");
        assert!(
            e.starts_with("run.csv, line 3, column 2 (s1): missing value"),
            "{e}"
        );
        let e = err("time;s1\n0;1\n0,01;1.2.3\n");
        assert!(
            e.contains("line 3, column 2 (s1)") && e.contains("1.2.3"),
            "{e}"
        );
        let e = err("t,a\n0,1\n1,2\nx,3\n");
        assert!(
            e.starts_with("run.csv, line 4, column 1 (t): expected a number"),
            "{e}"
        );
    }

    #[test]
    fn line_numbers_count_crlf_blank_lines_and_quotes() {
        let e = err("time,s1\r\n0,1\r\n\r\n0.01,x\r\n");
        assert!(e.contains("line 4, column 2 (s1)"), "{e}");
        let e = err("time,\"s1\"\n0,1\n\"1\",x\n");
        assert!(e.contains("line 3, column 2"), "{e}");
        // A quoted header name spanning lines is refused where its quote opened.
        let e = err("time,\"s1\nmore\"\n0,1\n\"1\",x\n");
        assert!(
            e.starts_with("run.csv, line 1, column 6: this quote is not closed on its line"),
            "{e}"
        );
        let e = err("\u{feff}time,s1\n0,1\n0.01,x\n");
        assert!(e.contains("line 3,"), "{e}");
    }

    #[test]
    fn ragged_rows() {
        let e = err("time,s1,s2\n0,1,2\n0.01,1\n");
        assert!(
            e.starts_with("run.csv, line 3, column 3 (s2): missing value: the row has 2 fields")
                && e.contains("the header (line 1) has 3 columns"),
            "{e}"
        );
        let e = err("time,s1,s2\n0,1,2\n0.01,1,2,3\n");
        assert!(
            e.starts_with("run.csv, line 3, column 4: the row has 4 fields"),
            "{e}"
        );
        // A one-column decimal-comma file splits at its commas: the message names the
        // delimiter it used.
        let options = IngestOptions {
            sample_rate_hz: Some(10.0),
            ..IngestOptions::default()
        };
        let e = err_with("s1\n1,5\n2,5\n", &options);
        assert!(
            e.contains("line 2, column 2: the row has 2 fields, the header (line 1) has 1 column (comma delimiter)"),
            "{e}"
        );
        // An empty row in the middle of the data.
        let e = err("time,s1,s2\n0,1,2\n,,\n0.02,1,2\n");
        assert!(
            e.starts_with("run.csv, line 3: the row holds no values"),
            "{e}"
        );
    }

    #[test]
    fn time_must_increase() {
        let e = err("time,s1\n0,1\n0.01,2\n0.01,3\n");
        assert!(
            e.starts_with("run.csv, line 4, column 1 (time): time does not increase")
                && e.contains("on line 3"),
            "{e}"
        );
        let e = err("s1,time\n1,0\n2,0.01\n3,0.005\n");
        assert!(
            e.contains("line 4, column 2 (time)") && e.contains("is before"),
            "{e}"
        );
        // Beyond the first block too.
        let mut text = String::from("t,a\n");
        for i in 0..6000 {
            let t = if i == 5000 { 4.99 } else { i as f64 * 0.001 };
            text.push_str(&format!("{t},{}\n", (i % 7) as f64));
        }
        let e = err(&text);
        assert!(
            e.contains("line 5002, column 1 (t): time does not increase"),
            "{e}"
        );
    }

    #[test]
    fn irregular_sampling_is_an_error_that_suggests_resample() {
        let e = err("t,a\n0,1\n0.01,2\n0.02,3\n0.04,2\n0.05,1\n");
        assert!(
            e.starts_with("run.csv, line 5, column 1 (t): irregular sampling")
                && e.contains("(`resample` interpolates all channels")
                && e.contains("about 1 sample is missing"),
            "{e}"
        );
    }

    #[test]
    fn resample_puts_irregular_rows_on_a_uniform_grid() {
        let options = IngestOptions {
            resample: true,
            ..IngestOptions::default()
        };
        // a = 2 t + 1 sampled irregularly, with a gap: linear data come back exactly.
        let times = [0.0, 0.0105, 0.019, 0.03, 0.05, 0.061, 0.07];
        let mut text = String::from("t,a,b\n");
        for t in times {
            text.push_str(&format!("{t},{},{}\n", 2.0 * t + 1.0, -t));
        }
        let r = parse_with(&text, &options).unwrap();
        assert!(r.timing.resampled);
        assert!((r.sample_rate_hz - 1.0 / r.timing.nominal_step_s).abs() < 1e-9);
        let h = r.timing.nominal_step_s;
        assert!((h - 0.01).abs() < 1e-3, "{h}");
        for (k, v) in samples(&r, 0).iter().enumerate() {
            assert!((v - (2.0 * k as f64 * h + 1.0)).abs() < 1e-12, "{k} {v}");
        }
        assert_eq!(samples(&r, 0).len(), samples(&r, 1).len());
        assert!(
            r.warnings
                .iter()
                .any(|w| w.contains("resampled") && w.contains("gaps")),
            "{:?}",
            r.warnings
        );
        // Resampling does not excuse time going backwards.
        let e = err_with("t,a\n0,1\n0.01,2\n0.005,3\n", &options);
        assert!(e.contains("time does not increase"), "{e}");
    }

    #[test]
    fn flat_channel_is_an_error_naming_the_column() {
        let e = err("time,s1,s2\n0,1,2\n0.01,1,3\n0.02,1,2\n");
        assert!(
            e.starts_with("run.csv, column 2 (s1): channel `s1` is flat: all 3 samples equal 1"),
            "{e}"
        );
    }

    #[test]
    fn empty_file_header_only_and_single_row() {
        assert!(err("").contains("the file is empty"));
        assert!(err("\n\n").contains("the file is empty"));
        let e = err("time,s1\n");
        assert!(e.starts_with("run.csv, line 1: no data rows"), "{e}");
        let e = err("time,s1\r\n\r\n");
        assert!(e.contains("no data rows"), "{e}");
        let e = err("time,s1\n0,1\n");
        assert!(e.starts_with("run.csv, line 2: only one data row"), "{e}");
    }

    #[test]
    fn fewer_channels_than_required() {
        let options = IngestOptions {
            min_channels: 2,
            ..IngestOptions::default()
        };
        let e = err_with("time,s1\n0,1\n1,2\n", &options);
        assert!(
            e.contains("line 1") && e.contains("needs at least 2"),
            "{e}"
        );
    }

    #[test]
    fn binary_and_utf16_files_are_refused() {
        assert!(err("PK\u{3}\u{4}rest").contains("Excel"));
        let e = read_recording_from(
            &b"\xFF\xFEt\0,\0"[..],
            Path::new("w.csv"),
            &IngestOptions::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("UTF-16"), "{e}");
    }

    #[test]
    fn warnings_for_clipping_short_record_and_rate() {
        let mut text = String::from("t,s1,s2\n");
        for i in 0..200 {
            let x = (0.2 * i as f64).sin();
            text.push_str(&format!("{},{},{}\n", i as f64 / 100.0, x.min(0.7), x));
        }
        let options = IngestOptions {
            lowest_frequency_hz: Some(1.0),
            expected_sample_rate_hz: Some(128.0),
            ..IngestOptions::default()
        };
        let r = parse_with(&text, &options).unwrap();
        let w = r.warnings.join("\n");
        assert!(w.contains("channel `s1`") && w.contains("clipping"), "{w}");
        assert!(!w.contains("channel `s2`"), "{w}");
        assert!(
            w.contains("the record is 2 s long") && w.contains("at least 10 s"),
            "{w}"
        );
        assert!(w.contains("the sample rate is 100 Hz"), "{w}");
        assert_eq!(r.warnings.len(), 3, "{w}");
    }

    /// A long generated file: 10 000 rows at 1024 Hz, three channels.
    fn long_text(bad_line: Option<usize>) -> String {
        let mut text = String::from("time_s,a,b,c\n");
        for i in 0..10_000usize {
            let t = i as f64 / 1024.0;
            if Some(i + 2) == bad_line {
                text.push_str(&format!("{t},1,oops,3\n"));
            } else {
                text.push_str(&format!(
                    "{t},{},{},{}\n",
                    (t * 7.0).sin(),
                    (t * 3.0).cos(),
                    i % 5
                ));
            }
        }
        text
    }

    #[test]
    fn streaming_blocks_match_the_whole_file_read() {
        let text = long_text(None);
        let whole = parse(&text);
        assert_eq!(whole.len(), 10_000);
        assert!((whole.sample_rate_hz - 1024.0).abs() < 1e-6);
        let mut stream = CsvStream::from_reader(
            text.as_bytes(),
            Path::new("run.csv"),
            &IngestOptions::default(),
        )
        .unwrap();
        assert_eq!(stream.channel_names(), ["a", "b", "c"]);
        assert!((stream.sample_rate_hz() - 1024.0).abs() < 1e-6);
        let mut got = vec![Vec::new(); 3];
        let mut block = SampleBlock::default();
        let mut starts = Vec::new();
        loop {
            let n = stream.read_block(777, &mut block).unwrap();
            if n == 0 {
                break;
            }
            assert!(n <= 777 && n == block.len());
            starts.push(block.start_index);
            for (g, c) in got.iter_mut().zip(&block.channels) {
                g.extend_from_slice(c);
            }
        }
        assert_eq!(starts[1], 777);
        for (k, g) in got.iter().enumerate() {
            assert_eq!(g, &whole.channels[k].samples);
        }
        let summary = stream.finish().unwrap();
        assert_eq!(summary.samples, 10_000);
        assert_eq!(summary.timing, whole.timing);
        assert_eq!(summary.sample_rate_hz, whole.sample_rate_hz);
    }

    #[test]
    fn streaming_errors_carry_the_same_line_numbers() {
        let text = long_text(Some(9_000));
        let e = err(&text);
        assert!(e.starts_with("run.csv, line 9000, column 3 (b):"), "{e}");
        let mut stream = CsvStream::from_reader(
            text.as_bytes(),
            Path::new("run.csv"),
            &IngestOptions::default(),
        )
        .unwrap();
        let mut read = 0;
        let e = loop {
            match stream.next_block(1000) {
                Ok(Some(b)) => read += b.len(),
                Ok(None) => panic!("no error"),
                Err(e) => break e.to_string(),
            }
        };
        assert!(e.starts_with("run.csv, line 9000, column 3 (b):"), "{e}");
        assert_eq!(read, 8_000);
        // A failed stream does not pretend to go on.
        assert!(stream.next_block(10).is_err());
    }

    #[test]
    fn streaming_resample_matches_the_whole_file_read() {
        let mut text = String::from("t,a\n");
        for i in 0..9_000usize {
            let jitter = 0.3 * (((i * 7919) % 13) as f64 / 12.0 - 0.5);
            let t = (i as f64 + jitter) / 200.0;
            text.push_str(&format!("{t},{}\n", (2.0 * t).sin()));
        }
        let options = IngestOptions {
            resample: true,
            ..IngestOptions::default()
        };
        let whole = parse_with(&text, &options).unwrap();
        let mut stream = CsvStream::from_reader(text.as_bytes(), Path::new("r"), &options).unwrap();
        let mut got = Vec::new();
        while let Some(b) = stream.next_block(333).unwrap() {
            assert!(b.len() <= 333);
            got.extend_from_slice(&b.channels[0]);
        }
        assert_eq!(got, whole.channels[0].samples);
        // Irregular stamps without resampling: the error says what to do.
        let e = err(&text);
        assert!(
            e.contains("irregular sampling") && e.contains("`resample` interpolates"),
            "{e}"
        );
    }

    #[test]
    fn rounded_time_stamps_pass_and_give_the_true_rate() {
        // 1024 Hz with time printed to 0.1 ms: steps of 0.0009 and 0.0010 s.
        let mut text = String::from("t,a\n");
        for i in 0..8192 {
            let t = i as f64 / 1024.0;
            text.push_str(&format!("{t:.4},{}\n", (t * 5.0).sin()));
        }
        let r = parse(&text);
        assert!(
            (r.sample_rate_hz - 1024.0).abs() < 0.02,
            "{}",
            r.sample_rate_hz
        );
        assert!((r.timing.median_step_s - 0.001).abs() < 1e-12);
    }
}
