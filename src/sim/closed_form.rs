//! Closed-form expressions of the analytical (point-mass gondola) model: the corrected
//! equation of motion (7) and the passenger g-forces at the centre of mass, as given in
//! `ERRATA.md` (checked there by an independent symbolic derivation).
//!
//! The simulator's default model derives the same quantities from the kinematic chain
//! ([`super::kinematics`]); these transcriptions exist to test that derivation (and to show
//! that the equation printed in the paper has a sign error in its psid^2 bracket).
//!
//! Corrected eq. (7), divided by m, with viscous hinge damping c added on the right:
//!
//! ```text
//! L thdd + psidd [(L + R sin th - H cos th) cos phi + D sin th]
//!   - psid^2 [(D + R cos phi) cos phi cos th + (H - L sin^2 phi cos th) sin th]
//!   - phid^2 (R + L sin th) cos th
//!   - 2 psid phid (R + L sin th) sin th sin phi
//!   + g (sin psi cos phi cos th + cos psi sin th) = -c thd / (m L)
//! ```

use super::params::RideParameters;
use super::sequence::Drive;

/// Sines and cosines of one evaluation: lift psi, spin phi (of the gondola), swing theta.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trig {
    /// sin psi, cos psi.
    pub psi: (f64, f64),
    /// sin phi, cos phi.
    pub phi: (f64, f64),
    /// sin theta, cos theta.
    pub theta: (f64, f64),
}

impl Trig {
    /// The sines and cosines of `drive.psi`, `drive.phi` and `theta`.
    pub fn new(d: &Drive, theta: f64) -> Self {
        Self {
            psi: d.psi.sin_cos(),
            phi: d.phi.sin_cos(),
            theta: theta.sin_cos(),
        }
    }
}

/// The left-hand side of the corrected eq. (7) without the `L thdd` term, m/s^2.
fn corrected_rest(p: &RideParameters, d: &Drive, trig: &Trig) -> f64 {
    let (st, ct) = trig.theta;
    let (sf, cf) = trig.phi;
    let (sp, cp) = trig.psi;
    let (r, l, dd, h, g) = (p.r_m, p.l_m, p.d_m, p.h_m, p.g_m_s2);
    let arm = r + l * st;
    d.psi_ddot * ((l + r * st - h * ct) * cf + dd * st)
        - d.psi_dot * d.psi_dot * ((dd + r * cf) * cf * ct + (h - l * sf * sf * ct) * st)
        - d.phi_dot * d.phi_dot * arm * ct
        - 2.0 * d.psi_dot * d.phi_dot * arm * st * sf
        + g * (sp * cf * ct + cp * st)
}

/// [`theta_ddot`] with the sines and cosines given (the drive's `phi` is not used: `trig.phi`
/// is the gondola's spin angle).
pub fn theta_ddot_trig(
    p: &RideParameters,
    d: &Drive,
    trig: &Trig,
    theta_dot: f64,
    c_n_m_s_per_rad: f64,
) -> f64 {
    let damping = c_n_m_s_per_rad * theta_dot / (p.m_kg * p.l_m);
    -(corrected_rest(p, d, trig) + damping) / p.l_m
}

/// Swing acceleration thdd (rad/s^2) from the corrected eq. (7), with hinge damping
/// `c_n_m_s_per_rad`.
pub fn theta_ddot(
    p: &RideParameters,
    d: &Drive,
    theta: f64,
    theta_dot: f64,
    c_n_m_s_per_rad: f64,
) -> f64 {
    theta_ddot_trig(p, d, &Trig::new(d, theta), theta_dot, c_n_m_s_per_rad)
}

/// Swing acceleration from eq. (7) exactly as printed (psid^2 bracket
/// `(L sin^2 phi cos th - H) sin th`), undamped. Wrong whenever psid != 0; kept only so that a
/// test documents the erratum.
pub fn theta_ddot_as_printed(p: &RideParameters, d: &Drive, theta: f64) -> f64 {
    let (st, ct) = theta.sin_cos();
    let (sf, cf) = d.phi.sin_cos();
    let (sp, cp) = d.psi.sin_cos();
    let (r, l, dd, h, g) = (p.r_m, p.l_m, p.d_m, p.h_m, p.g_m_s2);
    let rest = d.psi_ddot * ((l + r * st - h * ct) * cf + dd * st)
        - d.psi_dot * d.psi_dot * ((dd + r * cf) * cf * ct + (l * sf * sf * ct - h) * st)
        - d.phi_dot * d.phi_dot * (r + l * st) * ct
        + 2.0 * d.psi_dot * d.phi_dot * (l * ct * ct - l - r * st) * sf
        + g * (sp * cf * ct + cp * st);
    -rest / l
}

/// Passenger g-force (Gx, Gy, Gz) at the centre of mass, frame P, from ERRATA's closed forms.
/// Gy is the residual of the corrected eq. (7) divided by g: zero for the undamped point mass
/// on its trajectory, `-c thd / (m L g)` with hinge damping.
pub fn g_force_at_centre_of_mass(
    p: &RideParameters,
    d: &Drive,
    theta: f64,
    theta_dot: f64,
    theta_ddot: f64,
) -> [f64; 3] {
    let (st, ct) = theta.sin_cos();
    let (sf, cf) = d.phi.sin_cos();
    let (sp, cp) = d.psi.sin_cos();
    let (r, l, dd, h, g) = (p.r_m, p.l_m, p.d_m, p.h_m, p.g_m_s2);
    let (psd, psdd, phd, phdd, thd) = (d.psi_dot, d.psi_ddot, d.phi_dot, d.phi_ddot, theta_dot);
    let gx = ((r + l * st) * phdd
        + 2.0 * l * ct * thd * phd
        + (h - l * ct) * sf * psdd
        + (dd + (r + l * st) * cf) * sf * psd * psd
        + 2.0 * l * sf * st * psd * thd)
        / g
        - sp * sf;
    let gy = (l * theta_ddot + corrected_rest(p, d, &Trig::new(d, theta))) / g;
    let gz = (l * thd * thd
        + (r + l * st) * st * phd * phd
        + ((dd + r * cf) * ct + h * cf * st) * psdd
        + (l * (1.0 - sf * sf * st * st) + r * cf * cf * st + dd * cf * st - h * ct) * psd * psd
        + 2.0 * l * cf * psd * thd
        - 2.0 * (r + l * st) * ct * sf * psd * phd)
        / g
        + cp * ct
        - sp * cf * st;
    [gx, gy, gz]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arm_horizontal_constant_spin_reduces_to_eq_8() {
        let p = RideParameters::default();
        let d = Drive {
            phi_dot: 1.55,
            phi: 0.4,
            ..Drive::default()
        };
        let th: f64 = 0.9;
        let w0sq = p.g_m_s2 / p.l_m;
        let eq8 = 1.55f64.powi(2) * (p.r_m / p.l_m + th.sin()) * th.cos() - w0sq * th.sin();
        assert!((theta_ddot(&p, &d, th, 0.0, 0.0) - eq8).abs() < 1e-12);
        // The printed and corrected forms agree when the arm does not move...
        assert!((theta_ddot_as_printed(&p, &d, th) - eq8).abs() < 1e-12);
        // ...and differ by the sign of the H and L sin^2 phi terms when it does.
        let moving = Drive { psi_dot: 0.04, ..d };
        let diff = theta_ddot_as_printed(&p, &moving, th) - theta_ddot(&p, &moving, th, 0.0, 0.0);
        let (st, ct, sf) = (th.sin(), th.cos(), moving.phi.sin());
        let expect = 0.04f64.powi(2) * 2.0 * (p.l_m * sf * sf * ct - p.h_m) * st / p.l_m;
        assert!((diff - expect).abs() < 1e-14, "{diff} {expect}");
    }

    #[test]
    fn damping_enters_as_a_hinge_torque() {
        let p = RideParameters::default();
        let d = Drive::default();
        let undamped = theta_ddot(&p, &d, 0.2, 0.5, 0.0);
        let damped = theta_ddot(&p, &d, 0.2, 0.5, 100.0);
        let expect = -100.0 * 0.5 / (p.m_kg * p.l_m * p.l_m);
        assert!((damped - undamped - expect).abs() < 1e-12);
    }
}
