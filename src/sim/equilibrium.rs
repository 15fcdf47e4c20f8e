//! Instantaneous equilibrium of a gondola (paper section 3): the swing angle theta_eq that
//! solves eq. (9) at fixed lift psi and spin angle phi, the instantaneous natural frequency
//! omega_n of eq. (11), and the equilibrium passenger g-force of eq. (13).
//!
//! With kappa = Omega^2 / omega_0^2 and rho = R / L, eq. (9) divided by omega_0^2 reads
//!
//! ```text
//! f(theta) = (sin psi cos phi - kappa rho) cos theta + cos psi sin theta
//!            - kappa sin theta cos theta = 0,
//! ```
//!
//! and f'(theta) = (omega_n / omega_0)^2 is exactly the bracket of eq. (11): a root is stable
//! when f' > 0. f has at most four roots on a turn. All of them are found by interval
//! isolation with the Lipschitz bounds |f'| <= sqrt(A^2 + B^2) + |C| and
//! |f''| <= sqrt(A^2 + B^2) + 2 |C| ([`super::roots::isolate_roots`]), so no root pair is
//! lost between grid points.
//!
//! **Which root is physical.** With the arm horizontal (psi = 0) the equilibrium does not
//! depend on phi and the gondola swings outward: the physical root is the smallest stable root
//! in [0, pi/2] (f(0) = -kappa rho <= 0 < f(pi/2) = 1, so one exists; it is 63.5 deg for the
//! paper's data and continuous with theta = 0 as the spin rate goes to zero). At other lifts
//! the physical root is the stable root reached from it by continuation in psi at fixed phi,
//! in steps of at most 1 deg, each step taking the stable root nearest to a Newton prediction
//! from the previous one. When only one stable root exists (the case for the Enterprise's
//! data everywhere, as a test checks) that root is returned directly. If the continued branch
//! ends (a fold: the stable root merges with an unstable one) an analysis error says so.

use super::params::RideParameters;
use super::roots::isolate_roots;
use crate::error::{Error, Result};

/// Largest continuation step in psi, rad (1 deg).
const CONTINUATION_STEP_RAD: f64 = std::f64::consts::PI / 180.0;
/// A continuation step that moves the root further than this (rad) means the branch ended.
const BRANCH_JUMP_RAD: f64 = 10.0 * std::f64::consts::PI / 180.0;
/// Initial intervals of the root isolation over one turn (it subdivides where needed).
const ROOT_SEARCH_PIECES: usize = 12;
/// Roots with f' below this are not counted as stable (tangencies, folds).
const MIN_STIFFNESS: f64 = 1e-12;

/// Instantaneous equilibrium analysis at one spin rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EquilibriumModel {
    /// rho = R / L.
    rho: f64,
    /// kappa = Omega^2 / omega_0^2 = Omega^2 L / g.
    kappa: f64,
    omega_0_rad_s: f64,
    spin_rate_rad_s: f64,
    r_m: f64,
    l_m: f64,
    g_m_s2: f64,
}

/// The instantaneous equilibrium at one (psi, phi).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EquilibriumState {
    /// Equilibrium swing angle theta_eq, rad (eq. 9).
    pub theta_rad: f64,
    /// Instantaneous natural frequency omega_n, rad/s (eq. 11).
    pub omega_n_rad_s: f64,
    /// omega_n / omega_0.
    pub omega_ratio: f64,
    /// Passenger g-force (Gx, Gy, Gz) in frame P (eq. 13).
    pub g_force: [f64; 3],
}

impl EquilibriumModel {
    /// The analysis for `params` at the spin rate `spin_rate_rad_s` (use
    /// `params.omega_rad_s` for the operational spin, or the instantaneous phid in a ride).
    pub fn new(params: &RideParameters, spin_rate_rad_s: f64) -> Self {
        let omega_0 = params.omega_0_rad_s();
        Self {
            rho: params.r_m / params.l_m,
            kappa: (spin_rate_rad_s / omega_0).powi(2),
            omega_0_rad_s: omega_0,
            spin_rate_rad_s,
            r_m: params.r_m,
            l_m: params.l_m,
            g_m_s2: params.g_m_s2,
        }
    }

    /// omega_0 = sqrt(g / L), rad/s.
    pub fn omega_0_rad_s(&self) -> f64 {
        self.omega_0_rad_s
    }

    /// Coefficients (A, B, C) of f = A cos th + B sin th + C sin th cos th.
    fn coefficients(&self, psi: f64, phi: f64) -> (f64, f64, f64) {
        let (sp, cp) = psi.sin_cos();
        (sp * phi.cos() - self.kappa * self.rho, cp, -self.kappa)
    }

    /// The residual of eq. (9) divided by omega_0^2 (dimensionless).
    pub fn residual(&self, psi: f64, phi: f64, theta: f64) -> f64 {
        let (a, b, c) = self.coefficients(psi, phi);
        let (s, co) = theta.sin_cos();
        a * co + b * s + c * s * co
    }

    /// d residual / d theta = (omega_n / omega_0)^2, the bracket of eq. (11).
    pub fn stiffness(&self, psi: f64, phi: f64, theta: f64) -> f64 {
        let (a, b, c) = self.coefficients(psi, phi);
        let (s, co) = theta.sin_cos();
        -a * s + b * co + c * (co * co - s * s)
    }

    /// All roots of eq. (9) in (-pi, pi], sorted.
    pub fn roots(&self, psi: f64, phi: f64) -> Vec<f64> {
        use std::f64::consts::PI;
        let (a, b, c) = self.coefficients(psi, phi);
        let amp = a.hypot(b);
        let f_df = |th: f64| {
            let (s, co) = th.sin_cos();
            (
                a * co + b * s + c * s * co,
                -a * s + b * co + c * (co * co - s * s),
            )
        };
        // An irrational start keeps the structural roots (+-pi/2 at psi = 90 deg) off the grid.
        let lo = -PI + 0.012_345_678_9;
        let mut roots: Vec<f64> = isolate_roots(
            f_df,
            lo,
            lo + 2.0 * PI,
            amp + c.abs(),
            amp + 2.0 * c.abs(),
            ROOT_SEARCH_PIECES,
            1e-11,
        )
        .into_iter()
        .map(|r| if r > PI { r - 2.0 * PI } else { r })
        .collect();
        roots.sort_by(f64::total_cmp);
        roots
    }

    /// The stable roots (f' > 0) of eq. (9) in (-pi, pi], sorted.
    pub fn stable_roots(&self, psi: f64, phi: f64) -> Vec<f64> {
        self.roots(psi, phi)
            .into_iter()
            .filter(|&th| self.stiffness(psi, phi, th) > MIN_STIFFNESS)
            .collect()
    }

    /// The physical equilibrium angle theta_eq at (psi, phi), rad (see the module docs for
    /// how the branch is chosen).
    pub fn theta_eq(&self, psi: f64, phi: f64) -> Result<f64> {
        if !(psi.is_finite() && phi.is_finite()) {
            return Err(Error::parameter(
                "psi, phi",
                "lift and spin angles must be finite",
            ));
        }
        let stable = self.stable_roots(psi, phi);
        match stable.len() {
            0 => Err(Error::analysis(format!(
                "no stable equilibrium swing angle at psi = {:.3} deg, phi = {:.3} deg",
                psi.to_degrees(),
                phi.to_degrees()
            ))),
            1 => Ok(stable[0]),
            _ => {
                let continued = self.continue_from_horizontal(psi, phi)?;
                Ok(nearest(&stable, continued))
            }
        }
    }

    /// The physical root with the arm horizontal: the smallest stable root in [0, pi/2].
    fn horizontal_root(&self) -> Result<f64> {
        self.stable_roots(0.0, 0.0)
            .into_iter()
            .find(|&th| (-1e-12..=std::f64::consts::FRAC_PI_2 + 1e-12).contains(&th))
            .ok_or_else(|| Error::analysis("no stable outward equilibrium with the arm horizontal"))
    }

    /// Continuation of the horizontal-arm root in psi at fixed phi.
    fn continue_from_horizontal(&self, psi: f64, phi: f64) -> Result<f64> {
        let mut theta = self.horizontal_root()?;
        let steps = (psi.abs() / CONTINUATION_STEP_RAD).ceil().max(1.0) as usize;
        let mut prev_psi: f64 = 0.0;
        for j in 1..=steps {
            let p = psi * j as f64 / steps as f64;
            // Prediction: one Newton step on the new psi's residual from the previous root.
            let k = self.stiffness(p, phi, theta);
            let predicted = if k > MIN_STIFFNESS {
                theta - self.residual(p, phi, theta) / k
            } else {
                theta
            };
            let stable = self.stable_roots(p, phi);
            if stable.is_empty() {
                return Err(Error::analysis(format!(
                    "no stable equilibrium at psi = {:.3} deg, phi = {:.3} deg",
                    p.to_degrees(),
                    phi.to_degrees()
                )));
            }
            let next = nearest(&stable, predicted);
            if angle_distance(next, theta) > BRANCH_JUMP_RAD {
                return Err(Error::analysis(format!(
                    "the physical equilibrium branch ends between psi = {:.2} and {:.2} deg at \
                     phi = {:.2} deg (fold: the gondola would snap to another equilibrium)",
                    prev_psi.to_degrees(),
                    p.to_degrees(),
                    phi.to_degrees()
                )));
            }
            theta = next;
            prev_psi = p;
        }
        Ok(theta)
    }

    /// Instantaneous natural frequency omega_n at a root theta_eq, rad/s (eq. 11); NaN if
    /// the root is not stable.
    pub fn natural_frequency_rad_s(&self, psi: f64, phi: f64, theta_eq: f64) -> f64 {
        let k = self.stiffness(psi, phi, theta_eq);
        if k > 0.0 {
            self.omega_0_rad_s * k.sqrt()
        } else {
            f64::NAN
        }
    }

    /// Equilibrium passenger g-force (Gx, Gy, Gz), frame P, at swing angle theta (eq. 13).
    pub fn g_force(&self, psi: f64, phi: f64, theta: f64) -> [f64; 3] {
        let (sp, cp) = psi.sin_cos();
        let (sf, cf) = phi.sin_cos();
        let (st, ct) = theta.sin_cos();
        let w2 = self.spin_rate_rad_s * self.spin_rate_rad_s;
        [
            // `+ 0.0` turns -0 (arm horizontal) into 0.
            -sp * sf + 0.0,
            0.0,
            w2 / self.g_m_s2 * (self.r_m + self.l_m * st) * st + cp * ct - sp * cf * st,
        ]
    }

    /// theta_eq, omega_n and the g-force at (psi, phi).
    pub fn state(&self, psi: f64, phi: f64) -> Result<EquilibriumState> {
        let theta = self.theta_eq(psi, phi)?;
        let omega_n = self.natural_frequency_rad_s(psi, phi, theta);
        Ok(EquilibriumState {
            theta_rad: theta,
            omega_n_rad_s: omega_n,
            omega_ratio: omega_n / self.omega_0_rad_s,
            g_force: self.g_force(psi, phi, theta),
        })
    }
}

/// |a - b| wrapped to [0, pi].
fn angle_distance(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d)
}

/// The element of `roots` nearest (on the circle) to `x`.
fn nearest(roots: &[f64], x: f64) -> f64 {
    roots
        .iter()
        .copied()
        .min_by(|a, b| angle_distance(*a, x).total_cmp(&angle_distance(*b, x)))
        .unwrap_or(x)
}

/// The instantaneous equilibrium over a full turn of the wheel at one lift.
#[derive(Debug, Clone, PartialEq)]
pub struct EquilibriumCurve {
    /// Lift angle psi, rad.
    pub psi_rad: f64,
    /// Spin angles phi, rad, from 0 to 2 pi inclusive.
    pub phi_rad: Vec<f64>,
    /// The equilibrium at each phi.
    pub states: Vec<EquilibriumState>,
}

/// theta_eq, omega_n and Gz_eq over phi in [0, 2 pi] (`spin_steps` intervals) for each lift in
/// `lifts_rad`, at the operational spin rate `params.omega_rad_s` (paper fig. 5-7).
pub fn equilibrium_sweep(
    params: &RideParameters,
    lifts_rad: &[f64],
    spin_steps: usize,
) -> Result<Vec<EquilibriumCurve>> {
    params.validate()?;
    if spin_steps == 0 {
        return Err(Error::parameter(
            "spin steps",
            "need at least 1 step over the turn",
        ));
    }
    let model = EquilibriumModel::new(params, params.omega_rad_s);
    lifts_rad
        .iter()
        .map(|&psi| {
            let phi_rad: Vec<f64> = (0..=spin_steps)
                .map(|i| std::f64::consts::TAU * i as f64 / spin_steps as f64)
                .collect();
            let states = phi_rad
                .iter()
                .map(|&phi| model.state(psi, phi))
                .collect::<Result<Vec<_>>>()?;
            Ok(EquilibriumCurve {
                psi_rad: psi,
                phi_rad,
                states,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper_model() -> EquilibriumModel {
        let p = RideParameters::default();
        EquilibriumModel::new(&p, p.omega_rad_s)
    }

    fn hz(rad_s: f64) -> f64 {
        rad_s / std::f64::consts::TAU
    }

    #[test]
    fn arm_horizontal_gives_the_papers_numbers() {
        let m = paper_model();
        for phi in [0.0, 1.0, 3.0, 5.5] {
            let s = m.state(0.0, phi).unwrap();
            assert!(
                (s.theta_rad.to_degrees() - 63.5).abs() < 0.05,
                "{}",
                s.theta_rad.to_degrees()
            );
            assert!(
                (hz(s.omega_n_rad_s) - 0.740).abs() < 0.0005,
                "{}",
                hz(s.omega_n_rad_s)
            );
            assert!((s.g_force[2] - 2.24).abs() < 0.005, "{}", s.g_force[2]);
            assert!(m.residual(0.0, phi, s.theta_rad).abs() < 1e-14);
        }
    }

    #[test]
    fn arm_upright_swings_to_ninety_degrees_for_every_phi() {
        let m = paper_model();
        let (mut wmin, mut wmax, mut gmin, mut gmax) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for i in 0..=360 {
            let phi = (i as f64).to_radians();
            let s = m.state(std::f64::consts::FRAC_PI_2, phi).unwrap();
            assert!(
                (s.theta_rad.to_degrees() - 90.0).abs() < 1e-9,
                "{}",
                s.theta_rad.to_degrees()
            );
            wmin = wmin.min(hz(s.omega_n_rad_s));
            wmax = wmax.max(hz(s.omega_n_rad_s));
            gmin = gmin.min(s.g_force[2]);
            gmax = gmax.max(s.g_force[2]);
        }
        assert!(
            (wmin - 0.508).abs() < 0.0005 && (wmax - 0.871).abs() < 0.0005,
            "{wmin} {wmax}"
        );
        assert!(
            (gmin - 1.03).abs() < 0.005 && (gmax - 3.03).abs() < 0.005,
            "{gmin} {gmax}"
        );
    }

    #[test]
    fn enterprise_has_one_stable_root_everywhere_and_the_branch_is_continuous() {
        let m = paper_model();
        for j in 0..=90 {
            let psi = (j as f64).to_radians();
            for i in (0..360).step_by(5) {
                let phi = (i as f64).to_radians();
                let roots = m.roots(psi, phi);
                let stable = m.stable_roots(psi, phi);
                assert_eq!(stable.len(), 1, "psi {j} phi {i}: roots {roots:?}");
                for r in &roots {
                    assert!(m.residual(psi, phi, *r).abs() < 1e-12);
                }
                // Continuity in psi: one degree of lift moves theta_eq by less than 3 degrees.
                if j > 0 {
                    let prev = m.theta_eq(psi - 1f64.to_radians(), phi).unwrap();
                    assert!(
                        (stable[0] - prev).abs() < 3f64.to_radians(),
                        "psi {j} phi {i}"
                    );
                }
            }
        }
    }

    #[test]
    fn branch_selection_follows_continuation_when_two_stable_roots_exist() {
        // A small wheel spun fast: at psi = 0 the gondola can swing out (theta > 0) or in
        // (theta < 0); both are stable. The physical branch is the outward one, continued in psi.
        let p = RideParameters {
            r_m: 0.1,
            omega_rad_s: 6.0,
            ..RideParameters::default()
        };
        let m = EquilibriumModel::new(&p, p.omega_rad_s);
        assert_eq!(m.stable_roots(0.0, 0.0).len(), 2);
        let outward = m.theta_eq(0.0, 0.0).unwrap();
        assert!(outward > 0.0 && outward < std::f64::consts::FRAC_PI_2);
        // Independent continuation with tiny steps and bisection near the previous root.
        for phi_deg in [0.0, 90.0, 180.0, 250.0] {
            let phi = f64::to_radians(phi_deg);
            let mut th = outward;
            let n = 6000;
            let psi_end = 80f64.to_radians();
            for j in 1..=n {
                let psi = psi_end * j as f64 / n as f64;
                let (mut lo, mut hi) = (th - 0.02, th + 0.02);
                let f = |x: f64| m.residual(psi, phi, x);
                assert!(f(lo) < 0.0 && f(hi) > 0.0, "bracket lost at psi {psi}");
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if f(mid) < 0.0 { lo = mid } else { hi = mid }
                }
                th = 0.5 * (lo + hi);
            }
            let chosen = m.theta_eq(psi_end, phi).unwrap();
            assert!(!m.stable_roots(psi_end, phi).is_empty());
            assert!(
                (chosen - th).abs() < 1e-9,
                "phi {phi_deg}: {chosen} vs {th}"
            );
        }
    }

    #[test]
    fn equilibrium_sweep_covers_the_turn() {
        let p = RideParameters::default();
        let curves = equilibrium_sweep(&p, &[0.0, 76f64.to_radians()], 36).unwrap();
        assert_eq!(curves.len(), 2);
        assert_eq!(curves[1].states.len(), 37);
        let w: Vec<f64> = curves[1]
            .states
            .iter()
            .map(|s| hz(s.omega_n_rad_s))
            .collect();
        let (lo, hi) = w
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
        assert!(lo > 0.5 && hi < 0.88, "{lo} {hi}");
        assert!(equilibrium_sweep(&p, &[0.0], 0).is_err());
    }
}
