//! The force a person's jump puts on a boom, as [`ForcePiece`]s for the exact modal solver.
//!
//! All shapes give the *dynamic* force: the change of the vertical force on the boom relative
//! to the static load before the jump (a person standing on the boom is already in the static
//! equilibrium and does not excite it), positive pushing the boom down.
//!
//! - [`ForceShape::CountermovementJump`] (the default): the person stands on the boom, dips,
//!   pushes off, flies and lands again, a standard countermovement jump as described in
//!   biomechanics texts (e.g. Linthorne, "Analysis of standing vertical jumps using a force
//!   platform", Am. J. Phys. 69, 2001): the ground-reaction force drops below body weight
//!   (unweighting), rises to two to three body weights (propulsion), is zero in flight and
//!   peaks again at two to four body weights on landing, in 0.15-0.3 s per phase. Here:
//!   unweighting `-u W sin(pi t / T_u)`; propulsion from `W` falling linearly to 0 at
//!   take-off, plus a half-sine `P`; flight `-W` for `t_f = 2 v / g`; landing from 0 rising
//!   linearly back to `W`, plus a half-sine `L`. `P` follows from the take-off velocity
//!   `v = sqrt(2 g h)` (impulse-momentum over unweighting and propulsion), `L` from arresting
//!   the landing velocity `v`, so the net impulse of the whole jump is zero as it must be
//!   for a person who starts and ends at rest.
//! - [`ForceShape::HalfSine`]: one pulse `F sin(pi t / T)`, the textbook idealisation of a
//!   landing or a heel drop.
//! - [`ForceShape::PiecewiseLinear`]: any measured or invented force history; the last value
//!   is held (a person stepping onto the boom ends with a step of their weight).

use serde::{Deserialize, Serialize};

use super::GRAVITY_M_S2;
use super::sdof::ForcePiece;
use crate::error::{Error, Result};

/// Longest pulse or phase allowed, s (a "jump" longer than this is not an impulse test).
pub const MAX_PHASE_DURATION_S: f64 = 10.0;

/// The time history of the dynamic force of one jump, relative to its start.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case", deny_unknown_fields)]
pub enum ForceShape {
    /// A person standing on the boom jumps and lands on it again.
    CountermovementJump {
        /// Body mass of the jumper, kg.
        body_mass_kg: f64,
        /// Rise of the centre of mass after take-off, m.
        jump_height_m: f64,
        /// Depth of the unweighting dip as a fraction of body weight, in [0, 1].
        #[serde(default = "default_unweighting_fraction")]
        unweighting_fraction: f64,
        /// Duration of the unweighting dip, s.
        #[serde(default = "default_unweighting_duration_s")]
        unweighting_duration_s: f64,
        /// Duration of the push-off, s.
        #[serde(default = "default_propulsion_duration_s")]
        propulsion_duration_s: f64,
        /// Duration of the landing impact, s.
        #[serde(default = "default_landing_duration_s")]
        landing_duration_s: f64,
    },
    /// A single half-sine pulse.
    HalfSine {
        /// Peak dynamic force, N (positive pushes the boom down).
        peak_force_n: f64,
        /// Pulse duration, s.
        duration_s: f64,
    },
    /// Linear interpolation between knots; zero before the first knot, the last value held.
    PiecewiseLinear {
        /// Knot times relative to the jump time, s, strictly increasing, from 0 on.
        time_s: Vec<f64>,
        /// Dynamic force at the knots, N.
        force_n: Vec<f64>,
    },
}

fn default_unweighting_fraction() -> f64 {
    0.6
}
fn default_unweighting_duration_s() -> f64 {
    0.25
}
fn default_propulsion_duration_s() -> f64 {
    0.3
}
fn default_landing_duration_s() -> f64 {
    0.2
}

/// Phase parameters of a countermovement jump that follow from its inputs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CountermovementPhases {
    /// Body weight, N.
    pub body_weight_n: f64,
    /// Take-off velocity `sqrt(2 g h)`, m/s.
    pub takeoff_velocity_m_s: f64,
    /// Flight time `2 v / g`, s.
    pub flight_time_s: f64,
    /// Amplitude of the propulsion half-sine, N.
    pub propulsion_pulse_n: f64,
    /// Amplitude of the landing half-sine, N.
    pub landing_pulse_n: f64,
    /// Whole jump from the start of the dip to the end of the landing, s.
    pub duration_s: f64,
}

/// Figures that describe a force history (for the parameter sidecar and reports).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ForceSummary {
    /// From the first to the last change of the force, s.
    pub duration_s: f64,
    /// Largest dynamic force, N (sampled every 0.1 ms).
    pub max_dynamic_force_n: f64,
    /// Smallest dynamic force, N (sampled every 0.1 ms; negative: the boom is unloaded).
    pub min_dynamic_force_n: f64,
    /// Net impulse of the dynamic force up to the end, N s.
    pub net_impulse_n_s: f64,
    /// For a countermovement jump: its phases.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub countermovement: Option<CountermovementPhases>,
}

impl Default for ForceShape {
    /// A 75 kg person jumping 0.25 m high: the total force on the boom peaks at about 3 body
    /// weights (2.2 kN) at push-off and at landing; the whole jump lasts 1.2 s.
    fn default() -> Self {
        Self::countermovement_jump(75.0, 0.25)
    }
}

impl ForceShape {
    /// A countermovement jump with the default phase durations (dip 0.25 s to 40 % of body
    /// weight, push-off 0.3 s, landing 0.2 s).
    pub fn countermovement_jump(body_mass_kg: f64, jump_height_m: f64) -> Self {
        Self::CountermovementJump {
            body_mass_kg,
            jump_height_m,
            unweighting_fraction: default_unweighting_fraction(),
            unweighting_duration_s: default_unweighting_duration_s(),
            propulsion_duration_s: default_propulsion_duration_s(),
            landing_duration_s: default_landing_duration_s(),
        }
    }

    /// Checks every parameter; `name` prefixes the parameter names in errors
    /// (e.g. `jump[1].force`).
    pub fn validate(&self, name: &str) -> Result<()> {
        let in_range = |field: &str, v: f64, lo: f64, hi: f64, lo_open: bool| -> Result<()> {
            let ok = v.is_finite() && (if lo_open { v > lo } else { v >= lo }) && v <= hi;
            if ok {
                Ok(())
            } else {
                let open = if lo_open { "(" } else { "[" };
                Err(Error::parameter(
                    format!("{name}.{field}"),
                    format!("must be in {open}{lo}, {hi}], got {v}"),
                ))
            }
        };
        match self {
            Self::CountermovementJump {
                body_mass_kg,
                jump_height_m,
                unweighting_fraction,
                unweighting_duration_s,
                propulsion_duration_s,
                landing_duration_s,
            } => {
                in_range("body_mass_kg", *body_mass_kg, 0.0, 500.0, true)?;
                in_range("jump_height_m", *jump_height_m, 0.0, 2.0, true)?;
                in_range(
                    "unweighting_fraction",
                    *unweighting_fraction,
                    0.0,
                    1.0,
                    false,
                )?;
                for (field, v) in [
                    ("unweighting_duration_s", unweighting_duration_s),
                    ("propulsion_duration_s", propulsion_duration_s),
                    ("landing_duration_s", landing_duration_s),
                ] {
                    in_range(field, *v, 0.0, MAX_PHASE_DURATION_S, true)?;
                }
                Ok(())
            }
            Self::HalfSine {
                peak_force_n,
                duration_s,
            } => {
                if !peak_force_n.is_finite() || *peak_force_n == 0.0 {
                    return Err(Error::parameter(
                        format!("{name}.peak_force_n"),
                        format!("must be a finite, non-zero force in N, got {peak_force_n}"),
                    ));
                }
                in_range("duration_s", *duration_s, 0.0, MAX_PHASE_DURATION_S, true)
            }
            Self::PiecewiseLinear { time_s, force_n } => {
                if time_s.len() < 2 || time_s.len() != force_n.len() {
                    return Err(Error::parameter(
                        format!("{name}.time_s"),
                        format!(
                            "needs at least 2 knots and as many force_n values; got {} times \
                             and {} forces",
                            time_s.len(),
                            force_n.len()
                        ),
                    ));
                }
                for (i, (&t, &f)) in time_s.iter().zip(force_n).enumerate() {
                    if !t.is_finite() || t < 0.0 || (i > 0 && t <= time_s[i - 1]) {
                        return Err(Error::parameter(
                            format!("{name}.time_s[{i}]"),
                            format!(
                                "knot times must be finite, >= 0 and strictly increasing, got {t}"
                            ),
                        ));
                    }
                    if !f.is_finite() {
                        return Err(Error::parameter(
                            format!("{name}.force_n[{i}]"),
                            format!("must be a finite force in N, got {f}"),
                        ));
                    }
                }
                Ok(())
            }
        }
    }

    /// The phases of a countermovement jump (`None` for other shapes). Assumes valid
    /// parameters.
    pub fn countermovement_phases(&self) -> Option<CountermovementPhases> {
        let Self::CountermovementJump {
            body_mass_kg: m,
            jump_height_m: h,
            unweighting_fraction: u,
            unweighting_duration_s: t_u,
            propulsion_duration_s: t_p,
            landing_duration_s: t_l,
        } = *self
        else {
            return None;
        };
        let pi = std::f64::consts::PI;
        let w = m * GRAVITY_M_S2;
        let v = (2.0 * GRAVITY_M_S2 * h).sqrt();
        // Impulse-momentum: m v = -u W 2 T_u / pi + (-W T_p / 2 + 2 P T_p / pi).
        let propulsion_pulse_n =
            (m * v + u * w * 2.0 * t_u / pi + w * t_p / 2.0) * pi / (2.0 * t_p);
        // Landing stops the downward velocity v: m v = -W T_l / 2 + 2 L T_l / pi.
        let landing_pulse_n = (m * v + w * t_l / 2.0) * pi / (2.0 * t_l);
        let flight_time_s = 2.0 * v / GRAVITY_M_S2;
        Some(CountermovementPhases {
            body_weight_n: w,
            takeoff_velocity_m_s: v,
            flight_time_s,
            propulsion_pulse_n,
            landing_pulse_n,
            duration_s: t_u + t_p + flight_time_s + t_l,
        })
    }

    /// The force as pieces for a jump starting at `start_s`. Assumes valid parameters
    /// (call [`ForceShape::validate`] first).
    pub fn pieces(&self, start_s: f64) -> Result<Vec<ForcePiece>> {
        match self {
            Self::CountermovementJump {
                unweighting_fraction: u,
                unweighting_duration_s: t_u,
                propulsion_duration_s: t_p,
                landing_duration_s: t_l,
                ..
            } => {
                let Some(ph) = self.countermovement_phases() else {
                    return Err(Error::analysis("countermovement phases unavailable"));
                };
                let w = ph.body_weight_n;
                let t1 = start_s + t_u;
                let t2 = t1 + t_p;
                let t3 = t2 + ph.flight_time_s;
                let mut pieces = Vec::with_capacity(6);
                if *u > 0.0 {
                    pieces.push(ForcePiece::half_sine(start_s, *t_u, -u * w)?);
                }
                pieces.push(ForcePiece::linear(t1, t2, 0.0, -w)?);
                pieces.push(ForcePiece::half_sine(t1, *t_p, ph.propulsion_pulse_n)?);
                pieces.push(ForcePiece::linear(t2, t3, -w, -w)?);
                pieces.push(ForcePiece::linear(t3, t3 + t_l, -w, 0.0)?);
                pieces.push(ForcePiece::half_sine(t3, *t_l, ph.landing_pulse_n)?);
                Ok(pieces)
            }
            Self::HalfSine {
                peak_force_n,
                duration_s,
            } => Ok(vec![ForcePiece::half_sine(
                start_s,
                *duration_s,
                *peak_force_n,
            )?]),
            Self::PiecewiseLinear { time_s, force_n } => {
                let mut pieces = Vec::with_capacity(time_s.len());
                for k in 1..time_s.len() {
                    if force_n[k - 1] != 0.0 || force_n[k] != 0.0 {
                        pieces.push(ForcePiece::linear(
                            start_s + time_s[k - 1],
                            start_s + time_s[k],
                            force_n[k - 1],
                            force_n[k],
                        )?);
                    }
                }
                let (last_t, last_f) = (time_s[time_s.len() - 1], force_n[force_n.len() - 1]);
                if last_f != 0.0 {
                    pieces.push(ForcePiece::step(start_s + last_t, last_f)?);
                }
                Ok(pieces)
            }
        }
    }

    /// Duration from the start of the jump to the last change of the force, s.
    pub fn duration_s(&self) -> f64 {
        match self {
            Self::CountermovementJump { .. } => {
                self.countermovement_phases().map_or(0.0, |p| p.duration_s)
            }
            Self::HalfSine { duration_s, .. } => *duration_s,
            Self::PiecewiseLinear { time_s, .. } => time_s.last().copied().unwrap_or(0.0),
        }
    }

    /// Duration, extreme values and net impulse of the force. Assumes valid parameters.
    pub fn summary(&self) -> Result<ForceSummary> {
        let pieces = self.pieces(0.0)?;
        let duration_s = self.duration_s();
        let step = 1.0e-4;
        let n = (duration_s / step).ceil() as usize + 1;
        let (mut max_f, mut min_f, mut impulse) = (0.0_f64, 0.0_f64, 0.0);
        for i in 0..=n {
            let t = i as f64 * step;
            let f: f64 = pieces.iter().map(|p| p.value_at(t)).sum();
            max_f = max_f.max(f);
            min_f = min_f.min(f);
            // Midpoint rule for the impulse.
            let tm = t + step / 2.0;
            if tm < duration_s {
                impulse += step * pieces.iter().map(|p| p.value_at(tm)).sum::<f64>();
            }
        }
        Ok(ForceSummary {
            duration_s,
            max_dynamic_force_n: max_f,
            min_dynamic_force_n: min_f,
            net_impulse_n_s: impulse,
            countermovement: self.countermovement_phases(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn force_at(pieces: &[ForcePiece], t: f64) -> f64 {
        pieces.iter().map(|p| p.value_at(t)).sum()
    }

    #[test]
    fn countermovement_jump_conserves_momentum_and_has_realistic_peaks() {
        let shape = ForceShape::default();
        shape.validate("jump").unwrap();
        let ph = shape.countermovement_phases().unwrap();
        let w = 75.0 * GRAVITY_M_S2;
        assert!((ph.takeoff_velocity_m_s - (2.0 * GRAVITY_M_S2 * 0.25_f64).sqrt()).abs() < 1e-12);
        assert!(
            (ph.flight_time_s - 0.4515).abs() < 1e-3,
            "{}",
            ph.flight_time_s
        );
        let pieces = shape.pieces(0.0).unwrap();
        // Integrate F - W piece by piece with a fine midpoint rule: the momentum of the person
        // after push-off is m v, at touch-down -m v, at the end 0.
        let impulse_until = |t_end: f64| {
            let n = 200_000;
            let h = t_end / n as f64;
            (0..n)
                .map(|i| h * force_at(&pieces, (i as f64 + 0.5) * h))
                .sum::<f64>()
        };
        let mv = 75.0 * ph.takeoff_velocity_m_s;
        let t_takeoff = 0.25 + 0.3;
        assert!((impulse_until(t_takeoff) - mv).abs() < 1e-6 * mv);
        assert!((impulse_until(t_takeoff + ph.flight_time_s) + mv).abs() < 1e-6 * mv);
        assert!(impulse_until(ph.duration_s).abs() < 1e-6 * mv);
        // The total force on the boom (W + dynamic force) never pulls, is zero in flight and
        // peaks at 2-4 body weights at push-off and landing.
        let summary = shape.summary().unwrap();
        let peak_bw = (w + summary.max_dynamic_force_n) / w;
        assert!((2.0..4.0).contains(&peak_bw), "peak {peak_bw} body weights");
        assert!((summary.min_dynamic_force_n + w).abs() < 1e-9 * w);
        assert!(summary.net_impulse_n_s.abs() < 1e-6 * mv);
        let mid_flight = t_takeoff + ph.flight_time_s / 2.0;
        assert!((force_at(&pieces, mid_flight) + w).abs() < 1e-9 * w);
        assert!(force_at(&pieces, ph.duration_s + 0.01) == 0.0);
        for i in 0..1300 {
            let t = i as f64 * 1e-3;
            assert!(w + force_at(&pieces, t) >= -1e-9 * w, "pulls at t = {t}");
        }
    }

    #[test]
    fn half_sine_has_the_textbook_impulse() {
        let shape = ForceShape::HalfSine {
            peak_force_n: 2000.0,
            duration_s: 0.25,
        };
        let s = shape.summary().unwrap();
        let exact = 2.0 * 2000.0 * 0.25 / std::f64::consts::PI;
        assert!((s.net_impulse_n_s - exact).abs() < 1e-6 * exact);
        assert!((s.max_dynamic_force_n - 2000.0).abs() < 1e-3);
    }

    #[test]
    fn piecewise_linear_interpolates_and_holds_the_last_value() {
        let shape = ForceShape::PiecewiseLinear {
            time_s: vec![0.0, 0.1, 0.3],
            force_n: vec![0.0, 1000.0, 735.0],
        };
        shape.validate("jump").unwrap();
        let p = shape.pieces(2.0).unwrap();
        assert_eq!(force_at(&p, 1.99), 0.0);
        assert!((force_at(&p, 2.05) - 500.0).abs() < 1e-9);
        assert!((force_at(&p, 2.2) - 867.5).abs() < 1e-9);
        assert!((force_at(&p, 30.0) - 735.0).abs() < 1e-12);
    }

    #[test]
    fn invalid_force_parameters_are_named() {
        let e = ForceShape::countermovement_jump(-3.0, 0.2)
            .validate("jump[0].force")
            .unwrap_err()
            .to_string();
        assert!(e.contains("jump[0].force.body_mass_kg"), "{e}");
        let e = ForceShape::HalfSine {
            peak_force_n: 100.0,
            duration_s: 0.0,
        }
        .validate("f")
        .unwrap_err()
        .to_string();
        assert!(e.contains("f.duration_s"), "{e}");
        let e = ForceShape::PiecewiseLinear {
            time_s: vec![0.0, 0.2, 0.1],
            force_n: vec![0.0, 1.0, 0.0],
        }
        .validate("f")
        .unwrap_err()
        .to_string();
        assert!(e.contains("f.time_s[2]"), "{e}");
        let e = ForceShape::PiecewiseLinear {
            time_s: vec![0.0, 0.2],
            force_n: vec![0.0],
        }
        .validate("f")
        .unwrap_err()
        .to_string();
        assert!(e.contains("f.time_s"), "{e}");
    }
}
