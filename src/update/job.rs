//! Update job files (TOML, `format = "enterprise-modal/update-job/v1"`): which model, which
//! measured targets, where the sensors are, which parameters to tune within which bounds,
//! the weights, the pairing rules, the optimiser and its stopping rules.
//!
//! ```toml
//! format = "enterprise-modal/update-job/v1"
//! name = "main-beam"
//!
//! [model]
//! file = "enterprise-wheel.toml"          # a model file (relative to this job file), or
//! # generator = { mesh = 5 }              # the Enterprise generator (missing fields default)
//! exclude_groups = []                     # assembly groups to leave out
//! set = { drive_n_m_per_rad = inf }       # fixed parameter values (not tuned)
//!
//! [[sensors]]                             # channel -> node and direction
//! channel = "s1"
//! boom_angle_deg = 0.0                    # or node = "interface_01" / node = 17
//! direction = "normal"                    # normal, radial, tangential or [x, y, z]
//! # sensor_layout = "layout.toml"         # instead: an identify sensor layout
//!
//! [targets]
//! modes_json = "../reports/identify/modes.json"   # an identify result, and/or
//! select = [1, 2, 3, 4]                   # which of its modes (1-based; default all)
//! [[targets.modes]]                       # explicit targets
//! frequency_hz = 1.6
//! nodal_diameter = 1                      # optional
//! shape = { s1 = 1.0, s3 = -1.0 }         # optional, real, per channel
//! weight = 1.0                            # optional, overrides [weights] frequency
//!
//! [[parameters]]                          # any named model parameter
//! name = "main_beam_torsion_n_m_per_rad"
//! start = 3.0e7
//! min = 1.0e6
//! max = 1.0e9
//! scaling = "log"                         # or "linear"
//!
//! [weights]                               # defaults 1.0 and 0.01
//! frequency = 1.0
//! mac = 0.01
//!
//! [pairing]                               # see PairingSection
//! [optimiser]                             # see OptimiserOptions
//! [identifiability]
//! rcond = 1e-3
//!
//! [[starts]]                              # further starting points (name = value)
//! main_beam_torsion_n_m_per_rad = 1.0e7
//! ```
//!
//! Every problem is reported with the file, the line and the key (`parameters[1].start`).

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use toml::Spanned;

use crate::error::{Error, Location, Result};
use crate::fe::Model;
use crate::fe::enterprise::{EnterpriseConfig, generate};
use crate::fe::model_file::read_model;
use crate::ingest::sensors::{SensorDirection, SensorLayout};

use super::evaluate::ModeOptions;
use super::identifiability::DEFAULT_RCOND;
use super::optimiser::{Method, OptimiserOptions};
use super::pairing::PairingOptions;
use super::parametrisation::{ParameterSpec, Scaling};
use super::sensors::{ResolvedSensor, SensorAxis, SensorSpec, resolve_sensors};
use super::targets::{Target, default_label, read_identify_modes, shape_at_channels};

/// The format string of a job file.
pub const JOB_FORMAT: &str = "enterprise-modal/update-job/v1";

/// Default weight of the relative frequency residuals.
pub const DEFAULT_FREQUENCY_WEIGHT: f64 = 1.0;

/// Default weight of the `1 - MAC` residuals: a MAC of 0.9 then costs as much as a 1 %
/// frequency error (four sensors determine shapes far less well than frequencies).
pub const DEFAULT_MAC_WEIGHT: f64 = 0.01;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JobFile {
    format: Spanned<String>,
    name: String,
    #[serde(default)]
    description: String,
    model: Spanned<ModelSection>,
    #[serde(default)]
    sensors: Vec<Spanned<SensorSpec>>,
    #[serde(default)]
    sensor_layout: Option<Spanned<String>>,
    targets: Spanned<TargetsSection>,
    parameters: Vec<Spanned<ParameterEntry>>,
    #[serde(default)]
    weights: Option<Spanned<WeightsSection>>,
    #[serde(default)]
    pairing: Option<Spanned<PairingSection>>,
    #[serde(default)]
    optimiser: Option<Spanned<OptimiserOptions>>,
    #[serde(default)]
    identifiability: Option<Spanned<IdentifiabilitySection>>,
    #[serde(default)]
    starts: Vec<Spanned<BTreeMap<String, f64>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelSection {
    #[serde(default)]
    file: Option<String>,
    /// Spanned so that errors in it name its line, not the `[model]` header's.
    #[serde(default)]
    generator: Option<Spanned<toml::Table>>,
    #[serde(default)]
    exclude_groups: Vec<String>,
    #[serde(default)]
    set: BTreeMap<String, f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TargetsSection {
    #[serde(default)]
    modes_json: Option<String>,
    #[serde(default)]
    select: Vec<usize>,
    #[serde(default)]
    modes: Vec<Spanned<ExplicitTarget>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ExplicitTarget {
    frequency_hz: f64,
    #[serde(default)]
    nodal_diameter: Option<usize>,
    #[serde(default)]
    label: Option<String>,
    #[serde(default)]
    shape: Option<BTreeMap<String, f64>>,
    #[serde(default)]
    weight: Option<f64>,
    #[serde(default)]
    mac_weight: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ParameterEntry {
    name: String,
    start: f64,
    min: f64,
    max: f64,
    #[serde(default = "default_scaling")]
    scaling: Scaling,
}

fn default_scaling() -> Scaling {
    Scaling::Log
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct WeightsSection {
    frequency: f64,
    mac: f64,
}

impl Default for WeightsSection {
    fn default() -> Self {
        Self {
            frequency: DEFAULT_FREQUENCY_WEIGHT,
            mac: DEFAULT_MAC_WEIGHT,
        }
    }
}

/// The `[pairing]` table: how many modes to compute and how to pair them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PairingSection {
    /// Model modes computed per evaluation (default `max(2 targets + 4, 8)`).
    #[serde(default)]
    pub modes: Option<usize>,
    /// Shift in Hz; the modes computed are the lowest above it (default 0: just below zero,
    /// so that no low mode can be missed however soft a tuned support becomes).
    #[serde(default)]
    pub shift_hz: Option<f64>,
    /// Relative spacing under which model modes form a degenerate cluster (default 0.01).
    #[serde(default)]
    pub degenerate_tolerance: Option<f64>,
    /// Largest relative frequency error of a pair (default 0.5).
    #[serde(default)]
    pub max_frequency_error: Option<f64>,
    /// Smallest MAC of a pair for targets with shapes (default 0.2).
    #[serde(default)]
    pub min_mac: Option<f64>,
    /// Smallest visibility of a mode at the sensors (default 0.05; 0 disables).
    #[serde(default)]
    pub min_visibility: Option<f64>,
    /// Require equal nodal diameters when both are known (default true).
    #[serde(default)]
    pub use_nodal_diameter: Option<bool>,
    /// Sturm-sequence check at every evaluation (default true).
    #[serde(default)]
    pub sturm_check: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
struct IdentifiabilitySection {
    rcond: f64,
}

impl Default for IdentifiabilitySection {
    fn default() -> Self {
        Self {
            rcond: DEFAULT_RCOND,
        }
    }
}

/// Where the model came from.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelOrigin {
    /// A model file.
    File(PathBuf),
    /// The Enterprise generator with this configuration.
    Generator(EnterpriseConfig),
}

/// A parsed and resolved update job.
#[derive(Debug, Clone)]
pub struct UpdateJob {
    /// Job name.
    pub name: String,
    /// Description.
    pub description: String,
    /// The job file.
    pub path: PathBuf,
    /// Where the model came from.
    pub origin: ModelOrigin,
    /// The model, with the `set` values applied and the tuned parameters at their start
    /// values.
    pub model: Model,
    /// Assembly groups left out.
    pub exclude_groups: Vec<String>,
    /// Fixed parameter values applied from `model.set`.
    pub fixed: BTreeMap<String, f64>,
    /// Sensors resolved on the model.
    pub sensors: Vec<ResolvedSensor>,
    /// Targets.
    pub targets: Vec<Target>,
    /// Parameters to tune.
    pub parameters: Vec<ParameterSpec>,
    /// Further starting points (physical values, job parameter order).
    pub starts: Vec<Vec<f64>>,
    /// Pairing options.
    pub pairing: PairingOptions,
    /// Mode computation options.
    pub modes: ModeOptions,
    /// Optimiser options.
    pub optimiser: OptimiserOptions,
    /// Identifiability threshold.
    pub rcond: f64,
    /// Things the user should know (unmapped channels, complex shape components).
    pub notes: Vec<String>,
}

struct Locator {
    path: PathBuf,
    text: Vec<u8>,
}

impl Locator {
    fn new(path: &Path, text: &str) -> Self {
        Self {
            path: path.to_path_buf(),
            text: text.as_bytes().to_vec(),
        }
    }

    fn line_of(&self, offset: usize) -> usize {
        crate::error::location::line_column(&self.text, offset).0
    }

    fn at(&self, span: &Range<usize>, key: impl ToString) -> Location {
        Location::file(&self.path)
            .line(self.line_of(span.start))
            .column(key.to_string())
    }

    fn error(&self, span: &Range<usize>, key: impl ToString, msg: impl Into<String>) -> Error {
        Error::input(self.at(span, key), msg)
    }

    /// Puts a parameter error (from a validating builder) at `span`, keyed by its name.
    fn relocate(&self, span: &Range<usize>, e: Error) -> Error {
        match e {
            Error::InvalidParameter { name, message } => Error::input(self.at(span, name), message),
            other => other,
        }
    }
}

fn resolve_path(job: &Path, rel: &str) -> PathBuf {
    let p = Path::new(rel);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        job.parent().unwrap_or(Path::new(".")).join(p)
    }
}

/// Reads and resolves a job file (reads the model and any `modes_json` it names).
pub fn read_job(path: &Path) -> Result<UpdateJob> {
    read_job_with(path, &JobOverrides::default())
}

/// Values given outside the job file (the command line) that replace the file's own. Errors
/// name them by their field names here (`start.NAME`, `max_iterations`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct JobOverrides {
    /// An `identify` result to use instead of `targets.modes_json` (as given: relative to the
    /// working directory, not to the job file). `targets.select` still applies.
    pub modes_json: Option<PathBuf>,
    /// Start values of tuned parameters, `(name, value)` in the parameter's SI unit.
    pub start: Vec<(String, f64)>,
    /// The optimiser to use instead of the job's.
    pub method: Option<Method>,
    /// The iteration limit to use instead of the job's.
    pub max_iterations: Option<u64>,
    /// Run from the job's own start values only (leave out its `[[starts]]`).
    pub single_start: bool,
}

/// [`read_job`] with `overrides` applied.
pub fn read_job_with(path: &Path, overrides: &JobOverrides) -> Result<UpdateJob> {
    let text = crate::files::read_text(path, crate::files::TEXT_LIMIT_BYTES)?;
    parse_job_with(&text, path, overrides)
}

fn generator_config(table: &toml::Table) -> std::result::Result<EnterpriseConfig, String> {
    let mut base = toml::Table::try_from(EnterpriseConfig::default()).map_err(|e| e.to_string())?;
    for (k, v) in table {
        if !EnterpriseConfig::FIELDS.contains(&k.as_str()) {
            return Err(format!(
                "unknown generator field `{k}`; known: {}",
                EnterpriseConfig::FIELDS.join(", ")
            ));
        }
        base.insert(k.clone(), v.clone());
    }
    toml::Value::Table(base)
        .try_into::<EnterpriseConfig>()
        .map_err(|e| e.message().trim().to_string())
}

/// Parses job-file text; `path` locates relative paths and names the file in errors.
pub fn parse_job(text: &str, path: &Path) -> Result<UpdateJob> {
    parse_job_with(text, path, &JobOverrides::default())
}

/// [`parse_job`] with `overrides` applied.
pub fn parse_job_with(text: &str, path: &Path, overrides: &JobOverrides) -> Result<UpdateJob> {
    let loc = Locator::new(path, text);
    let file: JobFile = toml::from_str(text).map_err(|e| Error::toml(path, text, e))?;
    if file.format.get_ref() != JOB_FORMAT {
        return Err(loc.error(
            &file.format.span(),
            "format",
            format!(
                "unsupported format `{}`: expected \"{JOB_FORMAT}\"",
                file.format.get_ref()
            ),
        ));
    }
    let model_span = file.model.span();
    let model_section = file.model.into_inner();
    // 1. The model, with its fixed values.
    let (mut model, origin) = load_model(&loc, &model_section, &model_span)?;
    // 2. The tuned parameters, the model at their start values.
    let specs = parameter_specs(&loc, &file.parameters, &model_section.set, &mut model)?;
    // 3. Sensors.
    let sensors = job_sensors(&loc, &file.sensor_layout, &file.sensors, &model)?;
    let channels: Vec<String> = sensors.iter().map(|s| s.channel.clone()).collect();
    // 4. Weights and targets.
    let weights = job_weights(&loc, &file.weights)?;
    let targets_span = file.targets.span();
    let mut notes = Vec::new();
    let targets = job_targets(
        &TargetSources {
            loc: &loc,
            section: file.targets.get_ref(),
            span: &targets_span,
            modes_json: overrides.modes_json.as_deref(),
            channels: &channels,
            weights: &weights,
        },
        &mut notes,
    )?;
    if targets.iter().any(|t| t.shape.is_some()) && sensors.is_empty() {
        return Err(loc.error(
            &targets_span,
            "sensors",
            "targets have shapes but no [[sensors]] map their channels to the model",
        ));
    }
    // 5. Pairing and mode options.
    let (pairing, modes) = pairing_and_modes(&loc, file.pairing, &targets, sensors.is_empty())?;
    // 6. Optimiser and identifiability.
    let optimiser_span = file.optimiser.as_ref().map_or(0..0, |s| s.span());
    let optimiser = file.optimiser.map(Spanned::into_inner).unwrap_or_default();
    optimiser
        .validate()
        .map_err(|e| loc.relocate(&optimiser_span, e))?;
    let rcond = identifiability_rcond(&loc, &file.identifiability)?;
    // 7. Further starting points.
    let starts = further_starts(&loc, &file.starts, &specs)?;
    let job = UpdateJob {
        name: file.name,
        description: file.description,
        path: path.to_path_buf(),
        origin,
        model,
        exclude_groups: model_section.exclude_groups,
        fixed: model_section.set,
        sensors,
        targets,
        parameters: specs,
        starts,
        pairing,
        modes,
        optimiser,
        rcond,
        notes,
    };
    // 8. What the caller gives instead of the file's values.
    apply_overrides(job, overrides)
}

/// Step 1: the model from its file or the generator, checked against the groups to leave
/// out, with the `set` values applied.
fn load_model(
    loc: &Locator,
    section: &ModelSection,
    span: &Range<usize>,
) -> Result<(Model, ModelOrigin)> {
    let (mut model, origin) = match (&section.file, &section.generator) {
        (Some(_), Some(_)) | (None, None) => {
            return Err(loc.error(
                span,
                "model",
                "give exactly one of `file` (a model file) or `generator` (the Enterprise generator)",
            ));
        }
        (Some(f), None) => {
            let p = resolve_path(&loc.path, f);
            let (m, _) = read_model(&p)?;
            (m, ModelOrigin::File(p))
        }
        (None, Some(table)) => {
            let span = &table.span();
            let config = generator_config(table.get_ref())
                .map_err(|m| loc.error(span, "model.generator", m))?;
            let m = generate(&config).map_err(|e| match e {
                Error::InvalidParameter { name, message } => {
                    loc.error(span, format!("model.generator.{name}"), message)
                }
                other => other,
            })?;
            (m, ModelOrigin::Generator(config))
        }
    };
    let groups = model.groups();
    if let Some(g) = section.exclude_groups.iter().find(|g| !groups.contains(*g)) {
        return Err(loc.error(
            span,
            "model.exclude_groups",
            format!(
                "the model has no group `{g}`; its groups are: {}",
                groups.iter().cloned().collect::<Vec<_>>().join(", ")
            ),
        ));
    }
    for (name, value) in &section.set {
        model.set_parameter(name, *value).map_err(|e| match e {
            Error::InvalidParameter { message, .. } => {
                loc.error(span, format!("model.set.{name}"), message)
            }
            other => other,
        })?;
    }
    Ok((model, origin))
}

/// Step 2: the `[[parameters]]` entries, checked against the model's parameters and their
/// allowed ranges; sets each in `model` to its start value.
fn parameter_specs(
    loc: &Locator,
    entries: &[Spanned<ParameterEntry>],
    fixed: &BTreeMap<String, f64>,
    model: &mut Model,
) -> Result<Vec<ParameterSpec>> {
    if entries.is_empty() {
        return Err(Error::input(
            Location::file(&loc.path).column("parameters"),
            "the job tunes no parameters; add at least one [[parameters]] entry",
        ));
    }
    let mut specs: Vec<ParameterSpec> = Vec::with_capacity(entries.len());
    for (i, entry) in entries.iter().enumerate() {
        let span = entry.span();
        let spec = parameter_spec(loc, i, entry, fixed, model)?;
        if specs.iter().any(|s| s.name == spec.name) {
            return Err(loc.error(
                &span,
                format!("parameters[{i}].name"),
                format!("`{}` is listed twice", spec.name),
            ));
        }
        model
            .set_parameter(&spec.name, spec.start)
            .map_err(|err| loc.relocate(&span, err))?;
        specs.push(spec);
    }
    Ok(specs)
}

/// One `[[parameters]]` entry (`parameters[i]`).
fn parameter_spec(
    loc: &Locator,
    i: usize,
    entry: &Spanned<ParameterEntry>,
    fixed: &BTreeMap<String, f64>,
    model: &Model,
) -> Result<ParameterSpec> {
    let span = entry.span();
    let e = entry.get_ref();
    let key = |field: &str| format!("parameters[{i}].{field}");
    let Some(mp) = model.parameter(&e.name) else {
        return Err(loc.error(
            &span,
            key("name"),
            format!(
                "the model has no parameter `{}`; it has: {}",
                e.name,
                model.parameter_names().join(", ")
            ),
        ));
    };
    if fixed.contains_key(&e.name) {
        return Err(loc.error(
            &span,
            key("name"),
            format!("`{}` is also fixed in model.set", e.name),
        ));
    }
    let lo_allowed = mp.min.unwrap_or(0.0).max(0.0);
    if e.min < lo_allowed {
        return Err(loc.error(
            &span,
            key("min"),
            format!(
                "{} is below what the model allows for `{}` ({lo_allowed})",
                e.min, e.name
            ),
        ));
    }
    if let Some(hi) = mp.max
        && e.max > hi
    {
        return Err(loc.error(
            &span,
            key("max"),
            format!("{} is above the model's max {hi} for `{}`", e.max, e.name),
        ));
    }
    let spec = ParameterSpec {
        name: e.name.clone(),
        start: e.start,
        min: e.min,
        max: e.max,
        scaling: e.scaling,
    };
    spec.validate().map_err(|err| match err {
        Error::InvalidParameter { name, message } => {
            let field = name.rsplit('.').next().unwrap_or("").to_string();
            loc.error(&span, key(&field), message)
        }
        other => other,
    })?;
    Ok(spec)
}

/// Step 3: the `[[sensors]]` entries, or the sensor layout file the job names, resolved on
/// the model.
fn job_sensors(
    loc: &Locator,
    layout: &Option<Spanned<String>>,
    entries: &[Spanned<SensorSpec>],
    model: &Model,
) -> Result<Vec<ResolvedSensor>> {
    let mut specs: Vec<SensorSpec> = Vec::new();
    let mut spans: Vec<Range<usize>> = Vec::new();
    match (layout, entries.is_empty()) {
        (Some(layout), false) => {
            return Err(loc.error(
                &layout.span(),
                "sensor_layout",
                "give either [[sensors]] entries or a sensor_layout file, not both",
            ));
        }
        (Some(layout), true) => {
            let p = resolve_path(&loc.path, layout.get_ref());
            for s in SensorLayout::read(&p)?.sensors {
                specs.push(SensorSpec {
                    channel: s.channel,
                    node: None,
                    boom_angle_deg: Some(s.boom_angle_deg),
                    direction: SensorAxis::Named(
                        match s.direction {
                            SensorDirection::Normal => "normal",
                            SensorDirection::Radial => "radial",
                            SensorDirection::Tangential => "tangential",
                        }
                        .into(),
                    ),
                    polarity: s.polarity,
                });
                spans.push(layout.span());
            }
        }
        (None, _) => {
            for s in entries {
                specs.push(s.get_ref().clone());
                spans.push(s.span());
            }
        }
    }
    resolve_sensors(model, &specs).map_err(|e| match e {
        Error::InvalidParameter { name, message } => {
            let span = name
                .strip_prefix("sensors[")
                .and_then(|r| r.split(']').next())
                .and_then(|i| i.parse::<usize>().ok())
                .and_then(|i| spans.get(i).cloned())
                .unwrap_or(0..0);
            loc.error(&span, name, message)
        }
        other => other,
    })
}

/// Step 4a: the `[weights]` table (finite, non-negative), or its defaults.
fn job_weights(loc: &Locator, weights: &Option<Spanned<WeightsSection>>) -> Result<WeightsSection> {
    let w = weights
        .as_ref()
        .map(|w| WeightsSection {
            frequency: w.get_ref().frequency,
            mac: w.get_ref().mac,
        })
        .unwrap_or_default();
    for (value, key) in [(w.frequency, "weights.frequency"), (w.mac, "weights.mac")] {
        if !(value.is_finite() && value >= 0.0) {
            let span = weights.as_ref().map_or(0..0, |s| s.span());
            return Err(loc.error(&span, key, format!("must be finite and >= 0, got {value}")));
        }
    }
    Ok(w)
}

/// What the targets are read from (step 4b).
struct TargetSources<'a> {
    loc: &'a Locator,
    section: &'a TargetsSection,
    span: &'a Range<usize>,
    /// An `identify` result given instead of the section's `modes_json`.
    modes_json: Option<&'a Path>,
    /// The mapped channels, in sensor order.
    channels: &'a [String],
    weights: &'a WeightsSection,
}

/// Step 4b: the targets: the selected modes of an `identify` result, then the explicit ones.
fn job_targets(src: &TargetSources<'_>, notes: &mut Vec<String>) -> Result<Vec<Target>> {
    let (loc, ts) = (src.loc, src.section);
    let modes_json = match (src.modes_json, &ts.modes_json) {
        (Some(p), _) => Some(p.to_path_buf()),
        (None, Some(rel)) => Some(resolve_path(&loc.path, rel)),
        (None, None) => None,
    };
    let mut targets = match modes_json {
        Some(p) => measured_targets(src, &p, notes)?,
        None if !ts.select.is_empty() => {
            return Err(loc.error(
                src.span,
                "targets.select",
                "selects modes of `modes_json`, which is not given",
            ));
        }
        None => Vec::new(),
    };
    for (i, t) in ts.modes.iter().enumerate() {
        targets.push(explicit_target(src, i, t)?);
    }
    if targets.is_empty() {
        return Err(loc.error(
            src.span,
            "targets",
            "no targets: give `modes_json` or [[targets.modes]] entries",
        ));
    }
    Ok(targets)
}

/// The modes `targets.select` picks from the `identify` result `path` (all by default).
fn measured_targets(
    src: &TargetSources<'_>,
    path: &Path,
    notes: &mut Vec<String>,
) -> Result<Vec<Target>> {
    let measured = read_identify_modes(path)?;
    let indices: Vec<usize> = if src.section.select.is_empty() {
        (1..=measured.len()).collect()
    } else {
        src.section.select.clone()
    };
    let mut targets = Vec::with_capacity(indices.len());
    for &k in &indices {
        if k == 0 || k > measured.len() {
            return Err(src.loc.error(
                src.span,
                "targets.select",
                format!(
                    "mode {k} does not exist: {} has modes 1..={}",
                    path.display(),
                    measured.len()
                ),
            ));
        }
        let m = &measured[k - 1];
        let (shape, unmapped) = shape_at_channels(m, src.channels);
        if !unmapped.is_empty() {
            notes.push(format!(
                "mode {k} of {}: channels {} have no [[sensors]] entry and are ignored",
                path.display(),
                unmapped.join(", ")
            ));
        }
        if !m.complex_channels.is_empty() {
            notes.push(format!(
                "mode {k} of {}: channels {} have phases far from 0/180 deg (complex shape); the real MAC understates the agreement",
                path.display(),
                m.complex_channels.join(", ")
            ));
        }
        let has_values = shape.iter().any(|v| v.is_some());
        targets.push(Target {
            label: default_label(m.frequency_hz, m.nodal_diameter),
            frequency_hz: m.frequency_hz,
            damping_ratio: m.damping_ratio,
            nodal_diameter: m.nodal_diameter,
            shape: has_values.then_some(shape),
            frequency_weight: src.weights.frequency,
            mac_weight: src.weights.mac,
            source: format!("{} mode {k}", path.display()),
        });
    }
    Ok(targets)
}

/// The explicit target `targets.modes[i]`.
fn explicit_target(
    src: &TargetSources<'_>,
    i: usize,
    entry: &Spanned<ExplicitTarget>,
) -> Result<Target> {
    let span = entry.span();
    let t = entry.get_ref();
    let err = |field: &str, message: String| {
        src.loc
            .error(&span, format!("targets.modes[{i}].{field}"), message)
    };
    if !(t.frequency_hz.is_finite() && t.frequency_hz > 0.0) {
        return Err(err(
            "frequency_hz",
            format!("must be a positive frequency in Hz, got {}", t.frequency_hz),
        ));
    }
    for (v, field) in [(t.weight, "weight"), (t.mac_weight, "mac_weight")] {
        if let Some(v) = v
            && !(v.is_finite() && v >= 0.0)
        {
            return Err(err(field, format!("must be finite and >= 0, got {v}")));
        }
    }
    let channels = src.channels;
    let shape = match &t.shape {
        None => None,
        Some(map) => {
            for (ch, v) in map {
                if !channels.contains(ch) {
                    return Err(err(
                        "shape",
                        format!(
                            "channel `{ch}` has no [[sensors]] entry (mapped: {})",
                            channels.join(", ")
                        ),
                    ));
                }
                if !v.is_finite() {
                    return Err(err(
                        "shape",
                        format!("the value of `{ch}` must be finite, got {v}"),
                    ));
                }
            }
            Some(channels.iter().map(|c| map.get(c).copied()).collect())
        }
    };
    Ok(Target {
        label: t
            .label
            .clone()
            .unwrap_or_else(|| default_label(t.frequency_hz, t.nodal_diameter)),
        frequency_hz: t.frequency_hz,
        damping_ratio: None,
        nodal_diameter: t.nodal_diameter,
        shape,
        frequency_weight: t.weight.unwrap_or(src.weights.frequency),
        mac_weight: t.mac_weight.unwrap_or(src.weights.mac),
        source: format!("targets.modes[{i}]"),
    })
}

/// Step 5: the `[pairing]` table as pairing rules and mode options (with their defaults:
/// no visibility threshold without sensors; `max(2 targets + 4, 8)` modes).
fn pairing_and_modes(
    loc: &Locator,
    section: Option<Spanned<PairingSection>>,
    targets: &[Target],
    no_sensors: bool,
) -> Result<(PairingOptions, ModeOptions)> {
    let span = section.as_ref().map_or(0..0, |s| s.span());
    let ps = section.map(Spanned::into_inner).unwrap_or(PairingSection {
        modes: None,
        shift_hz: None,
        degenerate_tolerance: None,
        max_frequency_error: None,
        min_mac: None,
        min_visibility: None,
        use_nodal_diameter: None,
        sturm_check: None,
    });
    let defaults = PairingOptions::default();
    let pairing = PairingOptions {
        degenerate_tolerance: ps
            .degenerate_tolerance
            .unwrap_or(defaults.degenerate_tolerance),
        max_frequency_error: ps
            .max_frequency_error
            .unwrap_or(defaults.max_frequency_error),
        min_mac: ps.min_mac.unwrap_or(defaults.min_mac),
        use_nodal_diameter: ps.use_nodal_diameter.unwrap_or(defaults.use_nodal_diameter),
        min_visibility: ps.min_visibility.unwrap_or(if no_sensors {
            0.0
        } else {
            defaults.min_visibility
        }),
    };
    pairing.validate().map_err(|e| loc.relocate(&span, e))?;
    let f_min = targets
        .iter()
        .map(|t| t.frequency_hz)
        .fold(f64::INFINITY, f64::min);
    let modes = ModeOptions {
        count: ps.modes.unwrap_or((2 * targets.len() + 4).max(8)),
        shift_hz: ps.shift_hz.unwrap_or(0.0),
        sturm_check: ps.sturm_check.unwrap_or(true),
    };
    if modes.count == 0 {
        return Err(loc.error(&span, "pairing.modes", "must be at least 1"));
    }
    if !(modes.shift_hz.is_finite() && modes.shift_hz >= 0.0 && modes.shift_hz < f_min) {
        return Err(loc.error(
            &span,
            "pairing.shift_hz",
            format!(
                "must be >= 0 and below the lowest target ({f_min} Hz), got {}",
                modes.shift_hz
            ),
        ));
    }
    Ok((pairing, modes))
}

/// Step 6: the identifiability threshold, in (0, 1).
fn identifiability_rcond(
    loc: &Locator,
    section: &Option<Spanned<IdentifiabilitySection>>,
) -> Result<f64> {
    let rcond = section
        .as_ref()
        .map_or(DEFAULT_RCOND, |s| s.get_ref().rcond);
    if !(rcond > 0.0 && rcond < 1.0) {
        let span = section.as_ref().map_or(0..0, |s| s.span());
        return Err(loc.error(
            &span,
            "identifiability.rcond",
            format!("must be in (0, 1), got {rcond}"),
        ));
    }
    Ok(rcond)
}

/// Step 7: the `[[starts]]` entries as full start vectors (job parameter order; parameters
/// an entry does not name keep their start value).
fn further_starts(
    loc: &Locator,
    entries: &[Spanned<BTreeMap<String, f64>>],
    specs: &[ParameterSpec],
) -> Result<Vec<Vec<f64>>> {
    let mut starts = Vec::with_capacity(entries.len());
    for (i, s) in entries.iter().enumerate() {
        let span = s.span();
        let mut values: Vec<f64> = specs.iter().map(|p| p.start).collect();
        for (name, v) in s.get_ref() {
            let Some(k) = specs.iter().position(|p| &p.name == name) else {
                return Err(loc.error(
                    &span,
                    format!("starts[{i}].{name}"),
                    "is not a tuned parameter (list it under [[parameters]])",
                ));
            };
            let p = &specs[k];
            if !(v.is_finite() && *v > p.min && *v < p.max) {
                return Err(loc.error(
                    &span,
                    format!("starts[{i}].{name}"),
                    format!(
                        "must lie strictly inside the bounds ({}, {}), got {v}",
                        p.min, p.max
                    ),
                ));
            }
            values[k] = *v;
        }
        starts.push(values);
    }
    Ok(starts)
}

/// Step 8: the overrides' start values (checked against the job's bounds), method,
/// iteration limit and single start.
fn apply_overrides(mut job: UpdateJob, overrides: &JobOverrides) -> Result<UpdateJob> {
    for (name, value) in &overrides.start {
        let Some(p) = job.parameters.iter_mut().find(|p| &p.name == name) else {
            return Err(Error::parameter(
                "start",
                format!(
                    "`{name}` is not tuned by the job; it tunes: {}",
                    job.parameters
                        .iter()
                        .map(|p| p.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ));
        };
        p.start = *value;
        p.validate().map_err(|e| match e {
            Error::InvalidParameter { message, .. } => {
                Error::parameter(format!("start.{name}"), message)
            }
            other => other,
        })?;
        job.model.set_parameter(name, *value)?;
    }
    if let Some(m) = overrides.method {
        job.optimiser.method = m;
    }
    if let Some(n) = overrides.max_iterations {
        job.optimiser.max_iterations = n;
        job.optimiser.validate().map_err(|e| match e {
            Error::InvalidParameter { message, .. } => Error::parameter("max_iterations", message),
            other => other,
        })?;
    }
    if overrides.single_start {
        job.starts.clear();
    }
    Ok(job)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The line of the text where `needle` starts.
    fn line_of(text: &str, needle: &str) -> usize {
        let at = text.find(needle).unwrap();
        text[..at].matches('\n').count() + 1
    }

    fn error_of(text: &str) -> Error {
        parse_job(text, Path::new("job.toml")).unwrap_err()
    }

    const HEAD: &str = "format = \"enterprise-modal/update-job/v1\"\nname = \"t\"\n";
    /// The tables every job has (the format is checked before their contents).
    const BODY: &str = "\n[model]\ngenerator = { booms = 8 }\n\n[targets]\n\n\
         [[parameters]]\nname = \"x\"\nstart = 1.0\nmin = 0.5\nmax = 2.0\n";

    #[test]
    fn an_error_in_column_1_of_line_n_is_reported_on_line_n() {
        let text = format!("{HEAD}\nbogus = 1\n");
        let line = line_of(&text, "bogus");
        let e = error_of(&text);
        assert_eq!(e.exit_code(), 2);
        let shown = e.to_string();
        assert!(
            shown.starts_with(&format!(
                "job.toml, line {line}, column 1: unknown field `bogus`, expected one of"
            )),
            "{shown}"
        );
        // Said once: the parser's own rendering (which quotes the line) is not repeated.
        assert_eq!(shown.matches("bogus").count(), 1, "{shown}");

        let text = format!("{}{BODY}", HEAD.replace("job/v1", "job/v9"));
        let e = error_of(&text);
        assert_eq!(
            e.to_string(),
            "job.toml, line 1, column format: unsupported format `enterprise-modal/update-job/v9`: \
             expected \"enterprise-modal/update-job/v1\""
        );
    }

    #[test]
    fn a_table_error_in_column_1_is_reported_on_its_line() {
        let text = format!(
            "{HEAD}{}",
            BODY.replace("booms = 8", "booms = 8, colour = 3")
        );
        let line = line_of(&text, "generator");
        assert_eq!(
            error_of(&text).to_string(),
            format!(
                "job.toml, line {line}, column model.generator: unknown generator field \
                 `colour`; known: booms, interface_radius_m, hub_radius_m, hub_depth_m, \
                 tip_depth_m, panels, lower_rings, upper_rings, lower_bracing_panels, \
                 upper_bracing_panels, mesh, gondolas, gondola_mass_kg, beam_theory, \
                 arm_rest_booms, arm_rest_panel_point, arm_rest_stiffness_n_m"
            )
        );
    }
}
