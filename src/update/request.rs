//! `update` as one call: a job file and what replaces its values in, the outcome out.

use std::path::PathBuf;

use crate::error::Result;

use super::driver::{UpdateOutcome, run_job};
use super::job::{JobOverrides, read_job_with};
use super::problem::Progress;

/// What an update needs: the job file and the values given instead of the file's own.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct UpdateRequest {
    /// The job file (TOML, format `enterprise-modal/update-job/v1`).
    pub job: PathBuf,
    /// Values that replace the job file's (start values, optimiser, `identify` result).
    pub overrides: JobOverrides,
}

/// Reads the job `request` names, applies its overrides and runs it, sending progress to
/// `progress` ([`Progress::Job`] first, then every run's iterations).
pub fn update(
    request: &UpdateRequest,
    mut progress: Box<dyn FnMut(&Progress)>,
) -> Result<UpdateOutcome> {
    let job = read_job_with(&request.job, &request.overrides)?;
    progress(&Progress::Job {
        name: job.name.clone(),
        parameters: job.parameters.len(),
        targets: job.targets.len(),
        sensors: job.sensors.len(),
        method: job.optimiser.method.name(),
        runs: 1 + job.starts.len(),
        notes: job.notes.clone(),
    });
    run_job(&job, progress)
}
