//! Exact response of a viscously damped single-degree-of-freedom (modal) oscillator to a force
//! made of analytic pieces.
//!
//! Each mode of the synthetic structure obeys
//!
//! ```text
//! q'' + 2 zeta omega q' + omega^2 q = s F(t)
//! ```
//!
//! where `q` is the modal coordinate (m at the boom tip where the shape is 1), `F` a force in N
//! and `s` the mode's participation (shape at the load point over modal mass, 1/kg). The force
//! is a sum of [`ForcePiece`]s, each a linear or sinusoidal function of time on an interval and
//! zero outside it. The response to one piece, starting from rest, is the particular solution
//! (closed form for a linear or sinusoidal right-hand side) plus the homogeneous solution that
//! cancels its initial state; after the piece ends it is the free decay from the end state.
//! Pieces superpose. The solution is exact at every sample time: there is no time step and no
//! discretisation error, only floating-point rounding (the classical alternative, the exact
//! recurrence for piecewise-linear loading of Nigam & Jennings, Bull. Seism. Soc. Am. 59, 1969,
//! gives the same numbers on a fixed grid but would need the force knots on that grid).
//!
//! Formulas (sigma = zeta omega, omega_d = omega sqrt(1 - zeta^2); e.g. Clough & Penzien,
//! *Dynamics of Structures*, ch. 2-3): free decay from `(q0, v0)`
//!
//! ```text
//! q(t) = exp(-sigma t) [q0 cos(omega_d t) + (v0 + sigma q0) / omega_d sin(omega_d t)]
//! v(t) = exp(-sigma t) [v0 cos(omega_d t) - (omega^2 q0 + sigma v0) / omega_d sin(omega_d t)]
//! ```
//!
//! particular solution for `a + b t`: `q_p = (a + b t) / omega^2 - 2 sigma b / omega^4`; for
//! `A sin(Omega t + phi)`: `q_p = A Im[exp(i (Omega t + phi)) H]` with
//! `H = 1 / (omega^2 - Omega^2 + 2 i sigma Omega)` (finite because zeta > 0).

use crate::error::{Error, Result};

/// The time function of a [`ForcePiece`], in N, of the local time `tau = t - start_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PieceShape {
    /// `value_n + slope_n_per_s * tau`. The only shape that may last for ever (a step), and
    /// then only with zero slope.
    Linear {
        /// Force at the start of the piece, N.
        value_n: f64,
        /// Rate of change, N/s.
        slope_n_per_s: f64,
    },
    /// `amplitude_n * sin(angular_frequency_rad_s * tau + phase_rad)`.
    Sine {
        /// Amplitude, N.
        amplitude_n: f64,
        /// Angular frequency, rad/s.
        angular_frequency_rad_s: f64,
        /// Phase at the start of the piece, rad.
        phase_rad: f64,
    },
}

/// A force that follows `shape` on `[start_s, end_s)` and is zero elsewhere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForcePiece {
    /// Start time, s.
    pub start_s: f64,
    /// End time, s (`f64::INFINITY` for a step that stays on).
    pub end_s: f64,
    /// The force on the piece.
    pub shape: PieceShape,
}

impl ForcePiece {
    /// A linear piece from `start_value_n` at `start_s` to `end_value_n` at `end_s`.
    pub fn linear(start_s: f64, end_s: f64, start_value_n: f64, end_value_n: f64) -> Result<Self> {
        check_interval(start_s, end_s, false)?;
        check_finite("force piece value_n", start_value_n)?;
        check_finite("force piece value_n", end_value_n)?;
        Ok(Self {
            start_s,
            end_s,
            shape: PieceShape::Linear {
                value_n: start_value_n,
                slope_n_per_s: (end_value_n - start_value_n) / (end_s - start_s),
            },
        })
    }

    /// A constant force `value_n` from `start_s` on, for ever (a step).
    pub fn step(start_s: f64, value_n: f64) -> Result<Self> {
        check_interval(start_s, f64::INFINITY, true)?;
        check_finite("force piece value_n", value_n)?;
        Ok(Self {
            start_s,
            end_s: f64::INFINITY,
            shape: PieceShape::Linear {
                value_n,
                slope_n_per_s: 0.0,
            },
        })
    }

    /// A sinusoidal piece `amplitude_n sin(angular_frequency_rad_s (t - start_s) + phase_rad)`.
    pub fn sine(
        start_s: f64,
        end_s: f64,
        amplitude_n: f64,
        angular_frequency_rad_s: f64,
        phase_rad: f64,
    ) -> Result<Self> {
        check_interval(start_s, end_s, false)?;
        check_finite("force piece amplitude_n", amplitude_n)?;
        check_finite("force piece phase_rad", phase_rad)?;
        if !(angular_frequency_rad_s.is_finite() && angular_frequency_rad_s > 0.0) {
            return Err(Error::parameter(
                "force piece angular_frequency_rad_s",
                format!("must be a positive finite number, got {angular_frequency_rad_s}"),
            ));
        }
        Ok(Self {
            start_s,
            end_s,
            shape: PieceShape::Sine {
                amplitude_n,
                angular_frequency_rad_s,
                phase_rad,
            },
        })
    }

    /// The half-sine pulse `peak_n sin(pi (t - start_s) / duration_s)` on one half period.
    pub fn half_sine(start_s: f64, duration_s: f64, peak_n: f64) -> Result<Self> {
        Self::sine(
            start_s,
            start_s + duration_s,
            peak_n,
            std::f64::consts::PI / duration_s,
            0.0,
        )
    }

    /// The force at time `t` in N (right-continuous: at `end_s` the piece is already off).
    pub fn value_at(&self, t: f64) -> f64 {
        if t < self.start_s || t >= self.end_s {
            return 0.0;
        }
        let tau = t - self.start_s;
        match self.shape {
            PieceShape::Linear {
                value_n,
                slope_n_per_s,
            } => value_n + slope_n_per_s * tau,
            PieceShape::Sine {
                amplitude_n,
                angular_frequency_rad_s,
                phase_rad,
            } => amplitude_n * (angular_frequency_rad_s * tau + phase_rad).sin(),
        }
    }
}

fn check_finite(name: &str, v: f64) -> Result<()> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(Error::parameter(name, format!("must be finite, got {v}")))
    }
}

fn check_interval(start_s: f64, end_s: f64, open_end: bool) -> Result<()> {
    if !start_s.is_finite() {
        return Err(Error::parameter(
            "force piece start_s",
            format!("must be finite, got {start_s}"),
        ));
    }
    let end_ok = if open_end {
        end_s == f64::INFINITY
    } else {
        end_s.is_finite() && end_s > start_s
    };
    if !end_ok {
        return Err(Error::parameter(
            "force piece end_s",
            format!("must be finite and after start_s = {start_s}, got {end_s}"),
        ));
    }
    Ok(())
}

/// Displacement and velocity of a modal coordinate.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ModalState {
    /// Modal displacement, m.
    pub displacement: f64,
    /// Modal velocity, m/s.
    pub velocity: f64,
}

/// An underdamped modal oscillator `q'' + 2 zeta omega q' + omega^2 q = s F(t)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModalOscillator {
    omega: f64,
    sigma: f64,
    omega_d: f64,
}

impl ModalOscillator {
    /// An oscillator with undamped natural frequency `frequency_hz` and damping ratio
    /// `damping_ratio` in (0, 1).
    pub fn new(frequency_hz: f64, damping_ratio: f64) -> Result<Self> {
        if !(frequency_hz.is_finite() && frequency_hz > 0.0) {
            return Err(Error::parameter(
                "frequency_hz",
                format!("must be a positive finite number, got {frequency_hz}"),
            ));
        }
        if !(damping_ratio > 0.0 && damping_ratio < 1.0) {
            return Err(Error::parameter(
                "damping_ratio",
                format!(
                    "must be in (0, 1) (underdamped, and above 0 so that the response stays \
                     bounded), got {damping_ratio}"
                ),
            ));
        }
        let omega = std::f64::consts::TAU * frequency_hz;
        Ok(Self {
            omega,
            sigma: damping_ratio * omega,
            omega_d: omega * (1.0 - damping_ratio * damping_ratio).sqrt(),
        })
    }

    /// Undamped natural angular frequency, rad/s.
    pub fn omega(&self) -> f64 {
        self.omega
    }

    /// Damped natural angular frequency, rad/s.
    pub fn damped_omega(&self) -> f64 {
        self.omega_d
    }

    /// Decay rate `zeta omega`, 1/s.
    pub fn decay_rate(&self) -> f64 {
        self.sigma
    }

    /// Free decay from `state` after a time `tau` s.
    pub fn free_state(&self, state: ModalState, tau: f64) -> ModalState {
        let (q0, v0) = (state.displacement, state.velocity);
        let e = (-self.sigma * tau).exp();
        let (s, c) = (self.omega_d * tau).sin_cos();
        ModalState {
            displacement: e * (q0 * c + (v0 + self.sigma * q0) / self.omega_d * s),
            velocity: e
                * (v0 * c - (self.omega * self.omega * q0 + self.sigma * v0) / self.omega_d * s),
        }
    }

    /// Acceleration of the free oscillator in `state` (the equation of motion with F = 0).
    fn free_acceleration(&self, state: ModalState) -> f64 {
        -2.0 * self.sigma * state.velocity - self.omega * self.omega * state.displacement
    }

    /// Particular solution for the piece's shape at local time `tau`: (state, acceleration),
    /// for the force scaled by `scale`.
    fn particular(&self, shape: &PieceShape, scale: f64, tau: f64) -> (ModalState, f64) {
        let w2 = self.omega * self.omega;
        match *shape {
            PieceShape::Linear {
                value_n,
                slope_n_per_s,
            } => {
                let a = scale * value_n;
                let b = scale * slope_n_per_s;
                (
                    ModalState {
                        displacement: (a + b * tau) / w2 - 2.0 * self.sigma * b / (w2 * w2),
                        velocity: b / w2,
                    },
                    0.0,
                )
            }
            PieceShape::Sine {
                amplitude_n,
                angular_frequency_rad_s: big_omega,
                phase_rad,
            } => {
                let amp = scale * amplitude_n;
                let re = w2 - big_omega * big_omega;
                let im = 2.0 * self.sigma * big_omega;
                let den = re * re + im * im;
                let (h_re, h_im) = (re / den, -im / den);
                let (s, c) = (big_omega * tau + phase_rad).sin_cos();
                let q = amp * (h_re * s + h_im * c);
                (
                    ModalState {
                        displacement: q,
                        velocity: amp * big_omega * (h_re * c - h_im * s),
                    },
                    -big_omega * big_omega * q,
                )
            }
        }
    }

    /// Response to `piece` (scaled by `scale`) from rest at its start, at local time `tau`
    /// inside the piece: (state, acceleration).
    fn forced(&self, piece: &ForcePiece, scale: f64, tau: f64) -> (ModalState, f64) {
        let (p0, _) = self.particular(&piece.shape, scale, 0.0);
        let homogeneous0 = ModalState {
            displacement: -p0.displacement,
            velocity: -p0.velocity,
        };
        let (p, p_acc) = self.particular(&piece.shape, scale, tau);
        let h = self.free_state(homogeneous0, tau);
        (
            ModalState {
                displacement: p.displacement + h.displacement,
                velocity: p.velocity + h.velocity,
            },
            p_acc + self.free_acceleration(h),
        )
    }

    /// The homogeneous (transient) part of the response to `piece` at absolute time `t`
    /// (at or after the piece's end, or anywhere inside an endless step): what remains once
    /// the constant particular solution of a step is taken out. Its free acceleration is the
    /// piece's acceleration response.
    fn transient_state(&self, piece: &ForcePiece, scale: f64, t: f64) -> ModalState {
        if piece.end_s.is_finite() {
            let (end_state, _) = self.forced(piece, scale, piece.end_s - piece.start_s);
            self.free_state(end_state, t - piece.end_s)
        } else {
            let (p0, _) = self.particular(&piece.shape, scale, 0.0);
            self.free_state(
                ModalState {
                    displacement: -p0.displacement,
                    velocity: -p0.velocity,
                },
                t - piece.start_s,
            )
        }
    }

    /// Adds the modal acceleration (m/s^2) caused by `pieces` scaled by `scale` (1/kg), from
    /// rest, at the sample times `start_time_s + i / sample_rate_hz`, to `out[i]`.
    ///
    /// Before the last piece ends, every piece is evaluated on its own; from then on the pieces'
    /// transient states are summed once and the total decays freely, which is exact by
    /// superposition and costs one exponential and one sine-cosine pair per sample.
    pub fn add_acceleration(
        &self,
        pieces: &[ForcePiece],
        scale: f64,
        start_time_s: f64,
        sample_rate_hz: f64,
        out: &mut [f64],
    ) {
        if pieces.is_empty() || scale == 0.0 {
            return;
        }
        // After `t_free` no piece changes any more: finite pieces are over, steps are on.
        let t_free = pieces
            .iter()
            .map(|p| {
                if p.end_s.is_finite() {
                    p.end_s
                } else {
                    p.start_s
                }
            })
            .fold(f64::NEG_INFINITY, f64::max);
        let mut total = ModalState::default();
        for p in pieces {
            let s = self.transient_state(p, scale, t_free);
            total.displacement += s.displacement;
            total.velocity += s.velocity;
        }
        for (i, slot) in out.iter_mut().enumerate() {
            let t = start_time_s + i as f64 / sample_rate_hz;
            if t >= t_free {
                *slot += self.free_acceleration(self.free_state(total, t - t_free));
                continue;
            }
            for p in pieces {
                if t < p.start_s {
                    continue;
                }
                *slot += if t < p.end_s && p.end_s.is_finite() {
                    self.forced(p, scale, t - p.start_s).1
                } else {
                    self.free_acceleration(self.transient_state(p, scale, t))
                };
            }
        }
    }
}

/// The exact one-step recurrence of a [`ModalOscillator`] for a force that is linear between
/// the samples of a uniform grid (first-order hold): Nigam & Jennings, Bull. Seism. Soc. Am.
/// 59, 1969. Over one step `dt` the state moves as
///
/// ```text
/// [q, v]_(i+1) = Phi [q, v]_i + Gamma [F_i, F_(i+1)]
/// ```
///
/// with `Phi` the free decay over `dt` and `Gamma` the response from rest to the two linear
/// pieces `F_i (1 - tau / dt)` and `F_(i+1) tau / dt`. Both are computed once from the closed
/// forms of [`ModalOscillator`] (so the recurrence is exact, not a time-stepping scheme); a
/// random (ambient) load of `n` samples then costs `O(n)` instead of the `O(n^2)` of summing
/// `n` pieces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearLoadRecurrence {
    oscillator: ModalOscillator,
    phi: [[f64; 2]; 2],
    gamma: [[f64; 2]; 2],
}

impl LinearLoadRecurrence {
    /// The recurrence of `oscillator` on a grid of `sample_rate_hz`.
    pub fn new(oscillator: ModalOscillator, sample_rate_hz: f64) -> Result<Self> {
        if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
            return Err(Error::parameter(
                "sample_rate_hz",
                format!("must be a positive finite number, got {sample_rate_hz}"),
            ));
        }
        let dt = 1.0 / sample_rate_hz;
        let unit_q = oscillator.free_state(
            ModalState {
                displacement: 1.0,
                velocity: 0.0,
            },
            dt,
        );
        let unit_v = oscillator.free_state(
            ModalState {
                displacement: 0.0,
                velocity: 1.0,
            },
            dt,
        );
        let falling = ForcePiece::linear(0.0, dt, 1.0, 0.0)?;
        let rising = ForcePiece::linear(0.0, dt, 0.0, 1.0)?;
        let (g0, _) = oscillator.forced(&falling, 1.0, dt);
        let (g1, _) = oscillator.forced(&rising, 1.0, dt);
        Ok(Self {
            oscillator,
            phi: [
                [unit_q.displacement, unit_v.displacement],
                [unit_q.velocity, unit_v.velocity],
            ],
            gamma: [
                [g0.displacement, g1.displacement],
                [g0.velocity, g1.velocity],
            ],
        })
    }

    /// Adds the modal acceleration (m/s^2) caused by the force `force[i]` (N, at the grid's
    /// sample times, linear in between) scaled by `scale` (1/kg), from rest at sample 0, to
    /// `out[i]`.
    pub fn add_acceleration(&self, force: &[f64], scale: f64, out: &mut [f64]) {
        if scale == 0.0 {
            return;
        }
        let w2 = self.oscillator.omega * self.oscillator.omega;
        let two_sigma = 2.0 * self.oscillator.sigma;
        let (mut q, mut v) = (0.0, 0.0);
        let n = force.len().min(out.len());
        for i in 0..n {
            let f = scale * force[i];
            out[i] += f - two_sigma * v - w2 * q;
            if i + 1 < n {
                let f1 = scale * force[i + 1];
                let qn = self.phi[0][0] * q
                    + self.phi[0][1] * v
                    + self.gamma[0][0] * f
                    + self.gamma[0][1] * f1;
                v = self.phi[1][0] * q
                    + self.phi[1][1] * v
                    + self.gamma[1][0] * f
                    + self.gamma[1][1] * f1;
                q = qn;
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Classical fourth-order Runge-Kutta integration of the oscillator with force `f(t)` from
    /// rest, returning the acceleration at multiples of `dt_out`: an independent reference.
    pub(crate) fn rk4_acceleration(
        frequency_hz: f64,
        damping_ratio: f64,
        f: &dyn Fn(f64) -> f64,
        step_s: f64,
        dt_out: f64,
        n_out: usize,
    ) -> Vec<f64> {
        let w = std::f64::consts::TAU * frequency_hz;
        let rhs = |t: f64, q: f64, v: f64| (v, f(t) - 2.0 * damping_ratio * w * v - w * w * q);
        let steps_per_out = (dt_out / step_s).round() as usize;
        let h = dt_out / steps_per_out as f64;
        let (mut q, mut v, mut t) = (0.0, 0.0, 0.0);
        let mut out = Vec::with_capacity(n_out);
        for _ in 0..n_out {
            out.push(rhs(t, q, v).1);
            for _ in 0..steps_per_out {
                let (k1q, k1v) = rhs(t, q, v);
                let (k2q, k2v) = rhs(t + h / 2.0, q + h / 2.0 * k1q, v + h / 2.0 * k1v);
                let (k3q, k3v) = rhs(t + h / 2.0, q + h / 2.0 * k2q, v + h / 2.0 * k2v);
                // The step's end point takes the force's left limit: a knot on the grid belongs
                // to the next step.
                let t_end = t + h - 1e-9 * h;
                let (k4q, k4v) = rhs(t_end, q + h * k3q, v + h * k3v);
                q += h / 6.0 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q);
                v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
                t += h;
            }
        }
        out
    }

    /// Damped frequency (Hz) and damping ratio of a sampled free decay by Prony's method: a
    /// damped sinusoid obeys `x[k+1] = c1 x[k] + c2 x[k-1]` exactly, with
    /// `c1 = 2 exp(-sigma dt) cos(omega_d dt)` and `c2 = -exp(-2 sigma dt)`.
    pub(crate) fn prony_frequency_and_damping(x: &[f64], dt: f64) -> (f64, f64) {
        let (mut a11, mut a12, mut a22, mut b1, mut b2) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for k in 1..x.len() - 1 {
            let (u, w, y) = (x[k], x[k - 1], x[k + 1]);
            a11 += u * u;
            a12 += u * w;
            a22 += w * w;
            b1 += u * y;
            b2 += w * y;
        }
        let det = a11 * a22 - a12 * a12;
        let c1 = (b1 * a22 - b2 * a12) / det;
        let c2 = (a11 * b2 - a12 * b1) / det;
        let r = (-c2).sqrt(); // exp(-sigma dt)
        let theta = (c1 / (2.0 * r)).acos(); // omega_d dt
        let sigma = -r.ln() / dt;
        let omega_d = theta / dt;
        let omega = (omega_d * omega_d + sigma * sigma).sqrt();
        (omega_d / std::f64::consts::TAU, sigma / omega)
    }

    fn sampled(osc: &ModalOscillator, pieces: &[ForcePiece], fs: f64, n: usize) -> Vec<f64> {
        let mut out = vec![0.0; n];
        osc.add_acceleration(pieces, 1.0, 0.0, fs, &mut out);
        out
    }

    fn max_abs(x: &[f64]) -> f64 {
        x.iter().fold(0.0, |m, v| m.max(v.abs()))
    }

    #[test]
    fn step_response_matches_the_closed_form() {
        // q'' + 2 sigma q' + w^2 q = c for t >= t0 gives
        // q''(t) = c exp(-sigma tau) (cos(w_d tau) - sigma / w_d sin(w_d tau)).
        let osc = ModalOscillator::new(2.2, 0.015).unwrap();
        let c = 3.0;
        let t0 = 0.3;
        let fs = 128.0;
        let x = sampled(&osc, &[ForcePiece::step(t0, c).unwrap()], fs, 2000);
        for (i, &a) in x.iter().enumerate() {
            let t = i as f64 / fs;
            let expected = if t < t0 {
                0.0
            } else {
                let tau = t - t0;
                let (s, co) = (osc.damped_omega() * tau).sin_cos();
                c * (-osc.decay_rate() * tau).exp()
                    * (co - osc.decay_rate() / osc.damped_omega() * s)
            };
            assert!(
                (a - expected).abs() < 1e-12 * c,
                "t = {t}: {a} vs {expected}"
            );
        }
    }

    #[test]
    fn short_pulse_response_approaches_the_impulse_response() {
        // A half-sine of duration T and peak P has impulse I = 2 P T / pi. For omega T -> 0 the
        // response tends to I h(t), with the acceleration impulse response
        // h''(t) = exp(-sigma t) [(sigma^2 - w_d^2) sin(w_d t) - 2 sigma w_d cos(w_d t)] / w_d.
        let osc = ModalOscillator::new(1.6, 0.02).unwrap();
        let (peak, duration) = (1.0e4, 1.0e-4);
        let impulse = 2.0 * peak * duration / std::f64::consts::PI;
        let fs = 128.0;
        let x = sampled(
            &osc,
            &[ForcePiece::half_sine(0.0, duration, peak).unwrap()],
            fs,
            1280,
        );
        let (sg, wd) = (osc.decay_rate(), osc.damped_omega());
        let reference: Vec<f64> = (0..1280)
            .map(|i| {
                // Centre of the pulse as the time origin (the best single-impulse match).
                let t = i as f64 / fs - duration / 2.0;
                if t < 0.0 {
                    return 0.0;
                }
                let (s, c) = (wd * t).sin_cos();
                impulse * (-sg * t).exp() * ((sg * sg - wd * wd) * s - 2.0 * sg * wd * c) / wd
            })
            .collect();
        let scale = max_abs(&reference);
        // The first sample lies inside the pulse; compare from the second on. The remaining
        // difference is O((omega T)^2) ~ 1e-7.
        for i in 1..1280 {
            assert!(
                (x[i] - reference[i]).abs() < 1e-6 * scale,
                "sample {i}: {} vs {}",
                x[i],
                reference[i]
            );
        }
    }

    #[test]
    fn half_sine_ramp_and_step_responses_match_runge_kutta() {
        let osc = ModalOscillator::new(4.0, 0.01).unwrap();
        // Knots on multiples of 1/8 s, so that they fall on the RK4 grid (step 2^-13 s, exact
        // in binary) and RK4's O(h^4) error is the only difference.
        let pieces = vec![
            ForcePiece::half_sine(0.25, 0.25, 800.0).unwrap(),
            ForcePiece::linear(0.5, 0.75, -200.0, 300.0).unwrap(),
            ForcePiece::step(1.125, -150.0).unwrap(),
            ForcePiece::sine(1.375, 1.875, 50.0, 30.0, 0.7).unwrap(),
        ];
        let scale = 1.0 / 4000.0;
        let force = |t: f64| scale * pieces.iter().map(|p| p.value_at(t)).sum::<f64>();
        let fs = 128.0;
        let n = 512;
        let mut exact = vec![0.0; n];
        osc.add_acceleration(&pieces, scale, 0.0, fs, &mut exact);
        let reference = rk4_acceleration(4.0, 0.01, &force, 1.0 / 8192.0, 1.0 / fs, n);
        let amp = max_abs(&reference);
        for i in 0..n {
            let t = i as f64 / fs;
            assert!(
                (exact[i] - reference[i]).abs() < 1e-8 * amp,
                "t = {t}: exact {} vs RK4 {}",
                exact[i],
                reference[i]
            );
        }
    }

    #[test]
    fn free_decay_has_the_damped_frequency_and_log_decrement() {
        for (f, zeta) in [
            (1.6, 0.02),
            (2.2, 0.015),
            (4.0, 0.01),
            (4.35, 0.012),
            (30.0, 0.3),
        ] {
            let osc = ModalOscillator::new(f, zeta).unwrap();
            let fs = 128.0;
            let x = sampled(
                &osc,
                &[ForcePiece::half_sine(0.1, 0.25, 1.0).unwrap()],
                fs,
                7680,
            );
            // Free decay from 1 s on.
            let (fd, z) = prony_frequency_and_damping(&x[128..1500], 1.0 / fs);
            let fd_exact = f * (1.0 - zeta * zeta).sqrt();
            assert!(
                (fd - fd_exact).abs() < 1e-9 * f,
                "{f} Hz: damped {fd} vs {fd_exact}"
            );
            assert!((z - zeta).abs() < 1e-8, "{f} Hz: damping {z} vs {zeta}");
            // Logarithmic decrement delta = 2 pi zeta / sqrt(1 - zeta^2).
            let delta = osc.decay_rate() * std::f64::consts::TAU / osc.damped_omega();
            let delta_exact = std::f64::consts::TAU * zeta / (1.0 - zeta * zeta).sqrt();
            assert!((delta - delta_exact).abs() < 1e-12);
        }
    }

    #[test]
    fn response_is_zero_before_the_force_and_linear_in_it() {
        let osc = ModalOscillator::new(1.6, 0.02).unwrap();
        let p = [ForcePiece::half_sine(1.0, 0.25, 700.0).unwrap()];
        let mut a = vec![0.0; 400];
        osc.add_acceleration(&p, 1.0, 0.0, 128.0, &mut a);
        assert!(a[..128].iter().all(|&v| v == 0.0));
        let mut b = vec![0.0; 400];
        osc.add_acceleration(&p, -2.5, 0.0, 128.0, &mut b);
        for i in 0..400 {
            assert!((b[i] + 2.5 * a[i]).abs() <= 1e-12 * max_abs(&a));
        }
    }

    #[test]
    fn invalid_oscillator_and_piece_parameters_are_named() {
        let e = ModalOscillator::new(1.0, 0.0).unwrap_err().to_string();
        assert!(e.contains("damping_ratio"), "{e}");
        let e = ModalOscillator::new(1.0, 1.0).unwrap_err().to_string();
        assert!(e.contains("damping_ratio"), "{e}");
        let e = ModalOscillator::new(-1.0, 0.1).unwrap_err().to_string();
        assert!(e.contains("frequency_hz"), "{e}");
        let e = ForcePiece::linear(1.0, 1.0, 0.0, 1.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("end_s"), "{e}");
        let e = ForcePiece::sine(0.0, 1.0, f64::NAN, 1.0, 0.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("amplitude_n"), "{e}");
        assert!(ForcePiece::step(f64::INFINITY, 1.0).is_err());
    }

    #[test]
    fn linear_load_recurrence_matches_the_sum_of_closed_form_pieces_and_runge_kutta() {
        let fs = 64.0;
        let osc = ModalOscillator::new(2.3, 0.015).unwrap();
        let rec = LinearLoadRecurrence::new(osc, fs).unwrap();
        // A random-looking force on the grid (a fixed sequence), linear between samples.
        let n = 300;
        let force: Vec<f64> = (0..n)
            .map(|i| {
                let x = i as f64;
                100.0 * (0.37 * x).sin() + 40.0 * (1.9 * x + 0.3).cos()
                    - 25.0 * (x * x * 0.013).sin()
            })
            .collect();
        let mut by_recurrence = vec![0.0; n];
        rec.add_acceleration(&force, 1.0 / 4000.0, &mut by_recurrence);
        // The same load as n - 1 closed-form linear pieces (O(n^2), only for the test).
        let pieces: Vec<ForcePiece> = (0..n - 1)
            .map(|i| {
                ForcePiece::linear(i as f64 / fs, (i + 1) as f64 / fs, force[i], force[i + 1])
                    .unwrap()
            })
            .collect();
        let mut by_pieces = vec![0.0; n];
        osc.add_acceleration(&pieces, 1.0 / 4000.0, 0.0, fs, &mut by_pieces);
        let peak = max_abs(&by_pieces);
        // The last sample: the pieces are over there (the force drops to 0), the recurrence
        // still sees F[n-1]; compare the samples before it.
        for i in 0..n - 1 {
            assert!(
                (by_recurrence[i] - by_pieces[i]).abs() <= 1e-9 * peak,
                "sample {i}: {} vs {}",
                by_recurrence[i],
                by_pieces[i]
            );
        }
        let f = |t: f64| {
            let k = ((t * fs).floor() as usize).min(n - 2);
            let tau = t * fs - k as f64;
            (force[k] * (1.0 - tau) + force[k + 1] * tau) / 4000.0
        };
        let rk = rk4_acceleration(2.3, 0.015, &f, 1.0 / (fs * 64.0), 1.0 / fs, n - 1);
        for i in 1..n - 1 {
            assert!(
                (by_recurrence[i] - rk[i]).abs() <= 1e-6 * peak,
                "sample {i}"
            );
        }
        assert!(LinearLoadRecurrence::new(osc, 0.0).is_err());
    }
}
