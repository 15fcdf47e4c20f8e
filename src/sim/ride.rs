//! Running a ride: integrate a [`RideModel`] through a [`RideSequence`] segment by segment,
//! then sample its outputs.
//!
//! The integrator is restarted at every segment boundary of the sequence (every knot of the
//! prescribed accelerations), so no step straddles a discontinuity; inside a segment the
//! right-hand side uses that segment's polynomials even at the segment's ends. The resulting
//! [`Trajectory`] gives the state at any time, so outputs can be sampled at any rate after the
//! run without affecting the solution.

use super::equilibrium::{EquilibriumModel, EquilibriumState};
use super::frame_deflection::FrameSeries;
use super::model::{GondolaOutput, RideModel};
use super::ode::{IntegrationRun, IntegrationStats, Integrator, OdeSystem, Trajectory};
use super::params::RideParameters;
use super::sequence::{Drive, RideSequence};
use crate::error::{Error, Result};

/// Steps per second of ride reserved before integrating (the paper's ride at the default
/// tolerance takes about 33).
const INITIAL_STEPS_PER_S: f64 = 64.0;
/// Memory the dense output of one ride may take: a ride that needs more steps stops with an
/// error (too stiff for the explicit integrator) instead of growing without bound.
pub const MAX_TRAJECTORY_BYTES: usize = 512 << 20;
/// One segment of the sequence as an ODE system.
struct SegmentSystem<'a> {
    model: &'a dyn RideModel,
    sequence: &'a RideSequence,
    segment: usize,
}

impl OdeSystem for SegmentSystem<'_> {
    fn dim(&self) -> usize {
        self.model.state_len()
    }

    fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]) {
        let drive = self.sequence.drive_in_segment(self.segment, t);
        self.model.derivative(&drive, y, dydt);
    }
}

/// The integrated ride: a dense trajectory over the whole sequence.
#[derive(Debug, Clone)]
pub struct RideSolution {
    /// Continuous state over `[0, duration]`.
    pub trajectory: Trajectory,
    /// Step and evaluation counts, summed over the segments.
    pub stats: IntegrationStats,
    /// Number of integration segments (restarts).
    pub segments: usize,
    /// The integrator's name.
    pub method: String,
}

/// Integrates `model` over the whole of `sequence` with `integrator`, restarting at every
/// segment boundary.
pub fn simulate(
    model: &dyn RideModel,
    sequence: &RideSequence,
    integrator: &dyn Integrator,
) -> Result<RideSolution> {
    let n = model.state_len();
    let mut trajectory = Trajectory::with_terms(n, integrator.dense_output_terms())
        .with_memory_limit(MAX_TRAJECTORY_BYTES);
    let limit = trajectory.step_limit().unwrap_or(usize::MAX) as f64;
    // Reserved up front at a generous step rate: memory that is reserved but never written
    // costs nothing, while growing a trajectory of megabytes by re-allocation copies it and
    // touches fresh pages each time (page faults were half of `simulate`'s time). The rate
    // is re-estimated after each segment below.
    let initial_steps = (sequence.duration_s() * INITIAL_STEPS_PER_S)
        .clamp(1e3, 1e6)
        .min(limit);
    trajectory.reserve_steps(initial_steps as usize);
    let mut stats = IntegrationStats::default();
    let mut y = model.initial_state(&sequence.drive(0.0))?;
    if y.len() != n {
        return Err(Error::analysis(format!(
            "model `{}` gave an initial state of {} values, expected {n}",
            model.name(),
            y.len()
        )));
    }
    for seg in 0..sequence.segment_count() {
        let (a, b) = sequence.segment(seg);
        let system = SegmentSystem {
            model,
            sequence,
            segment: seg,
        };
        y = integrator.integrate(IntegrationRun {
            system: &system,
            t0: a,
            t1: b,
            y0: &y,
            trajectory: &mut trajectory,
            stats: &mut stats,
        })?;
        // Reserve for the rest of the ride at the step rate so far (+10 %).
        let remaining = (sequence.duration_s() - b) / b * trajectory.steps() as f64 * 1.1;
        let spare = trajectory
            .capacity_steps()
            .saturating_sub(trajectory.steps());
        if remaining > spare as f64 && remaining < 1e8 {
            let room = limit - trajectory.steps() as f64;
            trajectory.reserve_steps(remaining.min(room).max(0.0) as usize);
        }
    }
    Ok(RideSolution {
        trajectory,
        stats,
        segments: sequence.segment_count(),
        method: integrator.name(),
    })
}

impl GondolaSeries {
    /// Empty series with room for `m` samples.
    pub fn with_capacity(m: usize) -> Self {
        Self {
            theta_rad: Vec::with_capacity(m),
            theta_dot_rad_s: Vec::with_capacity(m),
            theta_ddot_rad_s2: Vec::with_capacity(m),
            g_force: [
                Vec::with_capacity(m),
                Vec::with_capacity(m),
                Vec::with_capacity(m),
            ],
        }
    }

    /// Room for `extra` more samples.
    pub fn reserve(&mut self, extra: usize) {
        self.theta_rad.reserve(extra);
        self.theta_dot_rad_s.reserve(extra);
        self.theta_ddot_rad_s2.reserve(extra);
        for g in &mut self.g_force {
            g.reserve(extra);
        }
    }
}

/// Sampled outputs of one gondola.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GondolaSeries {
    /// Swing angle, rad.
    pub theta_rad: Vec<f64>,
    /// Swing rate, rad/s.
    pub theta_dot_rad_s: Vec<f64>,
    /// Swing acceleration, rad/s^2.
    pub theta_ddot_rad_s2: Vec<f64>,
    /// Passenger g-force components x (forward), y (left), z (up).
    pub g_force: [Vec<f64>; 3],
}

/// The ride sampled at a list of times.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RideSamples {
    /// Sample times, s.
    pub time_s: Vec<f64>,
    /// Prescribed motion at each time (right limit at a discontinuity).
    pub drive: Vec<Drive>,
    /// Per gondola.
    pub gondolas: Vec<GondolaSeries>,
    /// The frame's deflection, for a model that has a frame.
    pub frame: Option<FrameSeries>,
}

impl RideSolution {
    /// State and prescribed motion at `t` using segment `seg`'s polynomials; outputs into `out`.
    pub fn evaluate_in_segment(
        &self,
        model: &dyn RideModel,
        sequence: &RideSequence,
        seg: usize,
        t: f64,
        state: &mut [f64],
        out: &mut [GondolaOutput],
    ) -> Drive {
        let drive = sequence.drive_in_segment(seg, t);
        self.trajectory.state_at(t, state);
        model.outputs(&drive, state, out);
        drive
    }

    /// Samples every gondola's outputs at `times` (at a discontinuity: the right limit).
    pub fn sample(
        &self,
        model: &dyn RideModel,
        sequence: &RideSequence,
        times: &[f64],
    ) -> RideSamples {
        let ng = model.gondola_count();
        let m = times.len();
        // Built one by one: `vec![series; ng]` would clone, and a clone of an empty Vec drops
        // its capacity, so every series but the last would grow by re-allocation.
        let mut gondolas: Vec<GondolaSeries> =
            (0..ng).map(|_| GondolaSeries::with_capacity(m)).collect();
        let mut drives = Vec::with_capacity(m);
        let mut state = vec![0.0; model.state_len()];
        let mut out = vec![GondolaOutput::default(); ng];
        let mut frame: Option<FrameSeries> = None;
        for &t in times {
            let seg = sequence.segment_at(t);
            let drive = sequence.drive_in_segment(seg, t);
            self.trajectory.state_at(t, &mut state);
            if let Some(f) = model.sample(&drive, &state, &mut out) {
                frame.get_or_insert_with(FrameSeries::default).push(t, f);
            }
            drives.push(drive);
            for (g, o) in gondolas.iter_mut().zip(&out) {
                g.theta_rad.push(o.theta_rad);
                g.theta_dot_rad_s.push(o.theta_dot_rad_s);
                g.theta_ddot_rad_s2.push(o.theta_ddot_rad_s2);
                for c in 0..3 {
                    g.g_force[c].push(o.g_force[c]);
                }
            }
        }
        RideSamples {
            time_s: times.to_vec(),
            drive: drives,
            gondolas,
            frame,
        }
    }
}

impl RideSamples {
    /// Joins consecutive pieces (sampled at consecutive time ranges) into one.
    pub fn concat(parts: Vec<RideSamples>) -> RideSamples {
        let mut parts = parts.into_iter();
        let Some(mut all) = parts.next() else {
            return RideSamples::default();
        };
        let mut rest: Vec<RideSamples> = parts.collect();
        let frames: Option<Vec<FrameSeries>> = std::iter::once(all.frame.take())
            .chain(rest.iter_mut().map(|p| p.frame.take()))
            .collect();
        all.frame = frames.map(FrameSeries::concat);
        let extra: usize = rest.iter().map(|p| p.time_s.len()).sum();
        all.time_s.reserve(extra);
        all.drive.reserve(extra);
        for g in &mut all.gondolas {
            g.reserve(extra);
        }
        for p in rest {
            all.time_s.extend(p.time_s);
            all.drive.extend(p.drive);
            for (g, q) in all.gondolas.iter_mut().zip(p.gondolas) {
                g.theta_rad.extend(q.theta_rad);
                g.theta_dot_rad_s.extend(q.theta_dot_rad_s);
                g.theta_ddot_rad_s2.extend(q.theta_ddot_rad_s2);
                for (a, b) in g.g_force.iter_mut().zip(q.g_force) {
                    a.extend(b);
                }
            }
        }
        all
    }
}

impl RideSolution {
    /// [`Self::sample`] split over `threads` scoped threads (each samples a contiguous range
    /// of times); identical results.
    pub fn sample_parallel(
        &self,
        model: &(dyn RideModel + Sync),
        sequence: &RideSequence,
        times: &[f64],
        threads: usize,
    ) -> RideSamples {
        let threads = threads.clamp(1, times.len().max(1));
        if threads == 1 {
            return self.sample(model, sequence, times);
        }
        let chunk = times.len().div_ceil(threads);
        let parts = std::thread::scope(|scope| {
            let handles: Vec<_> = times
                .chunks(chunk)
                .map(|part| scope.spawn(move || self.sample(model, sequence, part)))
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
                .collect()
        });
        RideSamples::concat(parts)
    }
}

/// Uniform sample times `0, 1/rate, 2/rate, ...` up to `duration_s` (always including the
/// end). Errors if the rate is not positive or would give more than `max_samples` samples.
pub fn sample_times(duration_s: f64, rate_hz: f64, max_samples: usize) -> Result<Vec<f64>> {
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return Err(Error::parameter(
            "output rate",
            format!("the output rate must be a positive frequency in Hz, got {rate_hz}"),
        ));
    }
    let n = (duration_s * rate_hz * (1.0 + 1e-12)).floor();
    if n + 2.0 > max_samples as f64 {
        return Err(Error::parameter(
            "output rate",
            format!(
                "{rate_hz} Hz over {duration_s} s gives {} samples, more than the limit of {max_samples}",
                n + 1.0
            ),
        ));
    }
    let n = n as usize;
    let mut t: Vec<f64> = (0..=n).map(|i| i as f64 / rate_hz).collect();
    if let Some(&last) = t.last()
        && duration_s - last > 1e-9
    {
        t.push(duration_s);
    }
    Ok(t)
}

/// Instantaneous equilibrium (eq. 9, 11, 13) of gondola `k` along the ride at `times`, with
/// the instantaneous spin rate phid(t) in place of Omega; `None` where no stable equilibrium
/// exists.
pub fn equilibrium_along_ride(
    params: &RideParameters,
    sequence: &RideSequence,
    k: usize,
    times: &[f64],
) -> Vec<Option<EquilibriumState>> {
    let offset = params.gondola_offset_rad(k);
    times
        .iter()
        .map(|&t| {
            let d = sequence.drive(t);
            EquilibriumModel::new(params, d.phi_dot)
                .state(d.psi, d.phi + offset)
                .ok()
        })
        .collect()
}
