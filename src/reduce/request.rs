//! The `reduce` command as one library call: the reduction of a prepared [`Frame`] with the
//! requested method, the reduced model for export and, if asked for, the error study against
//! the full model (every method of the study on the same full-model reference modes).

use std::collections::BTreeMap;
use std::time::Instant;

use crate::error::Result;
use crate::fe::NodeId;

use super::check::{
    CheckOptions, FrequencyCase, MethodSummary, StaticCase, compare, reference, static_check,
    summarise,
};
use super::craig_bampton::{CraigBamptonOptions, craig_bampton};
use super::frame::Frame;
use super::reduced_model::ReducedModel;
use super::ritz::{DEFAULT_GUYAN_MODES, RitzOptions, RitzSummary};
use super::{Method, Reduction};

/// How to reduce.
#[derive(Debug, Clone, PartialEq)]
pub enum MethodRequest {
    /// Guyan, Craig-Bampton (lowest or coupled selection).
    Classical(Method),
    /// Load-dependent Ritz vectors.
    Ritz(RitzOptions),
}

/// What the error study compares.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyRequest {
    /// Elastic modes compared per case.
    pub compare_modes: usize,
    /// Craig-Bampton (lowest modes) counts of the study (0 = Guyan).
    pub study_modes: Vec<usize>,
    /// Band (Hz) of the fixed-interface modes of the study's accurate Ritz variant; `None`:
    /// 0 Hz to 1 % above the highest full-model frequency compared.
    pub band_hz: Option<(f64, f64)>,
}

/// A `reduce` request.
#[derive(Debug, Clone, PartialEq)]
pub struct ReduceRequest {
    /// The exported reduction.
    pub method: MethodRequest,
    /// Modal damping ratio of the exported model.
    pub damping_ratio: Option<f64>,
    /// Source model file name (for the sidecar).
    pub model_file: Option<String>,
    /// Boundary nodes held in the supported case (hub-fixed check and the Ritz start
    /// vectors of the supported frame).
    pub held_nodes: Vec<NodeId>,
    /// The error study; `None` skips it.
    pub study: Option<StudyRequest>,
}

/// The error study's results.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyOutcome {
    /// Frequency comparison per case.
    pub cases: Vec<FrequencyCase>,
    /// The errors of every method of the study.
    pub summary: Vec<MethodSummary>,
    /// Static gravity deflection of the exported reduction (hub fixed).
    pub statics: Vec<StaticCase>,
}

/// What `reduce` produced.
#[derive(Debug, Clone)]
pub struct ReduceOutcome {
    /// The exported reduction.
    pub reduction: Reduction,
    /// Its reduced model.
    pub reduced: ReducedModel,
    /// The Ritz vector generation, for a Ritz method.
    pub ritz: Option<RitzSummary>,
    /// The error study.
    pub study: Option<StudyOutcome>,
    /// Wall-clock time per step, s.
    pub timings_s: BTreeMap<String, f64>,
}

/// The study's accurate Ritz variant: twice the default start modes, two Krylov blocks and
/// the fixed-interface modes of `band_hz`.
pub fn accurate_ritz_options(band_hz: (f64, f64)) -> RitzOptions {
    RitzOptions {
        guyan_modes: 2 * DEFAULT_GUYAN_MODES,
        blocks: Some(2),
        band_hz: Some(band_hz),
        ..RitzOptions::default()
    }
}

fn reduce_with(
    frame: &Frame,
    method: &MethodRequest,
    held: &[NodeId],
) -> Result<(Reduction, Option<RitzSummary>)> {
    match method {
        MethodRequest::Classical(m) => Ok((frame.reduce(*m)?, None)),
        MethodRequest::Ritz(options) => {
            let (r, s) = frame.reduce_ritz(options, held)?;
            Ok((r, Some(s)))
        }
    }
}

/// Runs `reduce` on `frame`; `progress` receives a line before every slow step.
pub fn reduce_frame(
    frame: &Frame,
    request: &ReduceRequest,
    progress: &mut dyn FnMut(&str),
) -> Result<ReduceOutcome> {
    let mut timings = BTreeMap::new();
    progress("reducing the frame");
    let t = Instant::now();
    let (reduction, ritz) = reduce_with(frame, &request.method, &request.held_nodes)?;
    timings.insert("reduce".to_string(), t.elapsed().as_secs_f64());
    let reduced = ReducedModel::new(
        frame,
        &reduction,
        request.damping_ratio,
        request.model_file.clone(),
    )?;
    let study = match &request.study {
        None => None,
        Some(s) => Some(run_study(
            frame,
            request,
            s,
            &reduction,
            &mut timings,
            progress,
        )?),
    };
    Ok(ReduceOutcome {
        reduction,
        reduced,
        ritz,
        study,
        timings_s: timings,
    })
}

fn run_study(
    frame: &Frame,
    request: &ReduceRequest,
    study: &StudyRequest,
    exported: &Reduction,
    timings: &mut BTreeMap<String, f64>,
    progress: &mut dyn FnMut(&str),
) -> Result<StudyOutcome> {
    let options = CheckOptions {
        compare_modes: study.compare_modes,
        study_modes: study.study_modes.clone(),
        fixed_nodes: request.held_nodes.clone(),
    };
    progress("check: full-model reference modes (free and hub-fixed frame)");
    let t = Instant::now();
    let reference = reference(frame, &options)?;
    timings.insert("full_model_modes".to_string(), t.elapsed().as_secs_f64());

    let t = Instant::now();
    let mut counts = study.study_modes.clone();
    counts.sort_unstable();
    counts.dedup();
    let mut reductions = Vec::new();
    if let Some(&max) = counts.last() {
        progress(&format!(
            "check: Craig-Bampton with the lowest {max} fixed-interface modes"
        ));
        let k = frame.system.stiffness();
        let m = frame.system.mass();
        let cb = craig_bampton(
            k.as_ref(),
            m.as_ref(),
            &frame.boundary.equations,
            &CraigBamptonOptions::new(max),
        )?;
        for c in &counts {
            reductions.push(cb.truncated(*c)?);
        }
    }
    let band = study
        .band_hz
        .unwrap_or((0.0, 1.01 * reference.highest_compared_hz()));
    for options in [RitzOptions::default(), accurate_ritz_options(band)] {
        progress(&format!(
            "check: load-dependent Ritz vectors ({} Guyan modes per case{})",
            options.guyan_modes,
            options
                .band_hz
                .map(|(lo, hi)| format!(", fixed-interface modes {lo:.2}-{hi:.2} Hz"))
                .unwrap_or_default()
        ));
        reductions.push(frame.reduce_ritz(&options, &request.held_nodes)?.0);
    }
    if !reductions.iter().any(|r| r.method == exported.method) {
        reductions.push(exported.clone());
    }
    timings.insert("study_reductions".to_string(), t.elapsed().as_secs_f64());

    progress("check: comparing every reduction with the full model");
    let t = Instant::now();
    let cases = compare(frame, &reference, &reductions)?;
    timings.insert("frequency_check".to_string(), t.elapsed().as_secs_f64());
    let t = Instant::now();
    let statics = if request.held_nodes.is_empty() {
        Vec::new()
    } else {
        progress("check: static gravity deflection, full and reduced");
        static_check(frame, exported, &request.held_nodes)?
    };
    timings.insert("static_check".to_string(), t.elapsed().as_secs_f64());
    let summary = summarise(&cases);
    Ok(StudyOutcome {
        cases,
        summary,
        statics,
    })
}
