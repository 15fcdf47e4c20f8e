//! The wheel frame as a floating-frame-of-reference body for the flexible ride: the modes of
//! the supported reduced model up to a cutoff, with a static correction for the rest (the
//! mode-acceleration method), and the inertia coupling of its elastic motion.
//!
//! **Reference motion.** The frame's floating frame is the wheel frame W, whose motion the ride
//! prescribes (lift and spin through the rigid lifting arm and drive); the supports of the
//! reduced model (the bearing and its springs) tie the frame to it. The elastic displacement
//! relative to W is `x = G y` (`G` the supports' map) with `y` the supported coordinates.
//!
//! **Equations of motion** of `y`, with the invariants of [`crate::reduce::inertia`] projected
//! by `G` (model axes):
//!
//! ```text
//! M_s y'' + D_s y' + 2 Gamma(omega) y' + (K_s + C(S) + Gamma(alpha)) y = G^T (F p + f_tips)
//! ```
//!
//! `Gamma(v) = sum_k v_k Gamma_k`, `Gamma_k = sum_cd eps_ckd J_cd` (skew-symmetric: the Coriolis
//! coupling and the Euler term), `C(S) = sum_cd S_cd J_cd` (symmetric, negative semi-definite:
//! centrifugal softening), `F p` the d'Alembert and gravity loads of the reference motion
//! ([`super::frame_interface::FrameInterface::unit_loads`]: exact for the rigid-body fields,
//! the full model's consistent loads for the centripetal one), `f_tips` the gondolas' joint
//! forces and damper torques.
//!
//! **Modal truncation with static correction.** The modes `K_s phi = omega^2 M_s phi` of the
//! supported frame up to `cutoff_hz` are kept as coordinates, `y = Psi q + y_r`, with
//! `Psi = Phi sqrt(m_frame)` (so that `q` is a mass-weighted RMS displacement in metres and
//! every modal mass is the frame's mass); their damping is modal, `2 zeta omega_k`. The rest
//! of the response is its static part, `y_r = (K_s^-1 - Psi (m Omega^2)^-1 Psi^T) G^T (F p +
//! f_tips)` for the loads of the instant: the quasi-static deflection stays exact whatever the
//! cutoff, and the integrator only resolves the modes kept. The residual enters the outputs
//! (the interface deflection); in the dynamics the tips move with the modal part only, and
//! the inertia coupling acts on the modal part (its share of `C`, `Gamma` on the residual is of
//! relative size `Omega^2 / omega_cutoff^2`).
//!
//! References: Shabana, *Dynamics of Multibody Systems*, 4th ed., ch. 5 (floating frame of
//! reference, the inertia invariants); Craig & Kurdila, *Fundamentals of Structural Dynamics*,
//! 2nd ed., sec. 14.5 (mode-acceleration method).

use faer::Mat;
use nalgebra::{Matrix3, Vector3};

use super::frame_deflection::row_major;
use super::frame_interface::FrameInterface;
use super::supported_frame::SupportedFrame;
use crate::eigen::dense_eigen_matrices;
use crate::error::{Error, Result};
use crate::reduce::ReducedModel;
use crate::reduce::inertia::{FIELD_ENTRIES, FrameInertia};

/// Largest cutoff accepted, Hz (modes above it are in the static correction anyway; an explicit
/// integrator would need steps below a millisecond to resolve them).
pub const MAX_CUTOFF_HZ: f64 = 500.0;

/// Options of [`ModalFrame::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModalOptions {
    /// Supported modes up to this frequency are coordinates, Hz.
    pub cutoff_hz: f64,
    /// Modal damping ratio of every kept mode.
    pub damping_ratio: f64,
}

impl ModalOptions {
    /// The cutoff and the damping ratio against their ranges.
    fn check(&self) -> Result<()> {
        if !(self.cutoff_hz.is_finite() && (0.0..=MAX_CUTOFF_HZ).contains(&self.cutoff_hz)) {
            return Err(Error::parameter(
                "frame.cutoff_hz",
                format!("must be in [0, {MAX_CUTOFF_HZ}] Hz, got {}", self.cutoff_hz),
            ));
        }
        if !(self.damping_ratio.is_finite() && (0.0..1.0).contains(&self.damping_ratio)) {
            return Err(Error::parameter(
                "frame.damping_ratio",
                format!(
                    "must be a fraction of critical damping in [0, 1), got {}",
                    self.damping_ratio
                ),
            ));
        }
        Ok(())
    }
}

/// The modal frame (see the module docs). Shapes are in model axes except where noted.
#[derive(Debug, Clone)]
pub struct ModalFrame {
    interface: FrameInterface,
    /// Kept modes' angular frequencies, rad/s.
    omega_rad_s: Vec<f64>,
    /// All supported modes' frequencies, Hz (for reports).
    all_frequencies_hz: Vec<f64>,
    damping_ratio: f64,
    /// Modal mass (the frame's mass), kg.
    modal_mass_kg: f64,
    /// Tip translations per modal coordinate, W axes, row-major `3 n_points x m` (row
    /// `3 p + c`: component c of point p).
    tip_shapes_w: Vec<f64>,
    /// The same by mode: `m x 3 n_points`, row-major (row j: every tip's translation in
    /// mode j), for the products that run along the tips.
    tip_shapes_by_mode_w: Vec<f64>,
    /// Tip rotations per modal coordinate, W axes, if the model has rotation rows.
    tip_rotation_shapes_w: Option<Vec<f64>>,
    /// Tip translations per modal coordinate, model axes, row-major `3 n_points x m`.
    tip_shapes_model: Vec<f64>,
    /// `Psi^T G^T F` for the field parameters: `m x 12`, row-major.
    field_loads: Vec<f64>,
    /// `Gamma_k` projected, `m x m` row-major, k = x, y, z (model axes).
    gyroscopic: [Vec<f64>; 3],
    /// `C_e` projected for the six entries of `S`, `m x m` row-major.
    softening: [Vec<f64>; 6],
    /// Static influence `3 n_points x P`, row-major.
    static_influence: Vec<f64>,
    /// Residual (static correction) influence, `3 n_points x P`, row-major.
    residual_influence: Vec<f64>,
    parameters: usize,
    supported_dofs: usize,
}

impl ModalFrame {
    /// The modal frame of `frame` (from `reduced`, whose inertia invariants it projects).
    pub fn new(
        reduced: &ReducedModel,
        frame: &SupportedFrame,
        options: &ModalOptions,
        context: &str,
    ) -> Result<Self> {
        let bad = |m: String| Error::parameter(context, m);
        options.check()?;
        let inertia = reduced.inertia.as_ref().ok_or_else(|| {
            bad("has no `inertia` entry: re-run `enterprise-modal reduce`".into())
        })?;
        let s = &frame.supported;
        let modes = dense_eigen_matrices(s.stiffness.as_ref(), s.mass.as_ref())?;
        let all_frequencies_hz = modes.frequencies_hz();
        if modes.eigenvalues.first().is_some_and(|&l| l <= 0.0) {
            return Err(bad(
                "the supported frame has a mode with zero or negative stiffness".into(),
            ));
        }
        let keep = all_frequencies_hz
            .iter()
            .take_while(|&&f| f <= options.cutoff_hz)
            .count();
        let modal_mass_kg = reduced.rigid_body_properties().mass_kg;
        let scale = modal_mass_kg.sqrt();
        let ns = s.stiffness.nrows();
        let psi = Mat::<f64>::from_fn(ns, keep, |i, k| modes.vectors[(i, k)] * scale);
        let omega_rad_s: Vec<f64> = modes.eigenvalues[..keep].iter().map(|l| l.sqrt()).collect();

        let interface = frame.interface.clone();
        let np = interface.points().len();
        let to_w = interface.wheel_to_model().transpose();
        let tips_model = &frame.tip_map * &psi;
        let in_w = |shapes: &Mat<f64>| shapes_in_w(shapes, &to_w, np);
        let tip_shapes_w = in_w(&tips_model);
        let tip_shapes_by_mode_w = transposed(&tip_shapes_w, keep);
        let tip_rotation_shapes_w = frame.tip_rotation_map.as_ref().map(|r| in_w(&(r * &psi)));

        let modal_loads = psi.transpose() * &frame.loads;
        let field = Mat::<f64>::from_fn(keep, super::frame_interface::LOAD_PARAMETERS, |i, j| {
            modal_loads[(i, j)]
        });
        // Residual: static minus the kept modes' static response.
        let static_influence = frame.static_influence();
        let mut modal_static = modal_loads.clone();
        for k in 0..keep {
            let d = modal_mass_kg * omega_rad_s[k] * omega_rad_s[k];
            for j in 0..modal_static.ncols() {
                modal_static[(k, j)] /= d;
            }
        }
        let residual = &static_influence - &tips_model * &modal_static;

        // Invariants projected: Psi^T G^T J_cd G Psi.
        let (gyroscopic, softening) = projected_invariants(&(&s.map * &psi), inertia);
        Ok(Self {
            interface,
            omega_rad_s,
            all_frequencies_hz,
            damping_ratio: options.damping_ratio,
            modal_mass_kg,
            tip_shapes_w,
            tip_shapes_by_mode_w,
            tip_rotation_shapes_w,
            tip_shapes_model: row_major(&tips_model),
            field_loads: row_major(&field),
            gyroscopic,
            softening,
            parameters: static_influence.ncols(),
            static_influence: row_major(&static_influence),
            residual_influence: row_major(&residual),
            supported_dofs: ns,
        })
    }

    /// The same frame without the inertia coupling of its elastic motion (the Coriolis, Euler
    /// and centrifugal-softening terms `Gamma`, `C(S)`): for measuring how large those terms,
    /// and hence the parts of them the model leaves out, are.
    pub fn without_elastic_coupling(mut self) -> Self {
        for g in &mut self.gyroscopic {
            g.fill(0.0);
        }
        for c in &mut self.softening {
            c.fill(0.0);
        }
        self
    }

    /// Number of modal coordinates.
    pub fn modes(&self) -> usize {
        self.omega_rad_s.len()
    }

    /// The interface with the ride.
    pub fn interface(&self) -> &FrameInterface {
        &self.interface
    }

    /// Kept modes' frequencies, Hz.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.omega_rad_s
            .iter()
            .map(|w| w / std::f64::consts::TAU)
            .collect()
    }

    /// Every supported mode's frequency, Hz.
    pub fn all_frequencies_hz(&self) -> &[f64] {
        &self.all_frequencies_hz
    }

    /// Kept modes' angular frequencies, rad/s.
    pub fn omega_rad_s(&self) -> &[f64] {
        &self.omega_rad_s
    }

    /// Modal damping ratio.
    pub fn damping_ratio(&self) -> f64 {
        self.damping_ratio
    }

    /// Modal mass of every coordinate, kg.
    pub fn modal_mass_kg(&self) -> f64 {
        self.modal_mass_kg
    }

    /// Supported DOFs of the reduced model.
    pub fn supported_dofs(&self) -> usize {
        self.supported_dofs
    }

    /// Length of the load parameter vector.
    pub fn parameter_count(&self) -> usize {
        self.parameters
    }

    /// Translation of point `p` (W axes) for modal coordinates `q`.
    pub fn tip_w(&self, p: usize, q: &[f64]) -> Vector3<f64> {
        let m = q.len();
        let s = &self.tip_shapes_w[3 * p * m..3 * (p + 1) * m];
        Vector3::new(dot(&s[..m], q), dot(&s[m..2 * m], q), dot(&s[2 * m..], q))
    }

    /// Every tip's translation for the modal coordinates `q`, W axes (the same values as
    /// [`Self::tip_w`] point by point, bit for bit).
    pub fn tips_w(&self, q: &[f64]) -> Vec<Vector3<f64>> {
        let mut flat = Vec::new();
        self.tips_w_into(q, &mut flat);
        flat.chunks_exact(3)
            .map(|c| Vector3::new(c[0], c[1], c[2]))
            .collect()
    }

    /// [`Self::tips_w`] as `3 n_points` values (x, y, z of each point) into `out`, without
    /// allocating once `out` is large enough.
    ///
    /// Summed mode by mode along the tips' rows (`sum_j q_j psi_j`), which vectorises; each
    /// entry still adds its terms in the order of the dot product.
    pub fn tips_w_into(&self, q: &[f64], out: &mut Vec<f64>) {
        out.resize(3 * self.interface.points().len(), 0.0);
        combine_rows_into(&self.tip_shapes_by_mode_w, q, out);
    }

    /// The tips' translation shapes, W axes, row-major `3 n_points x m`.
    pub fn tip_shapes(&self) -> &[f64] {
        &self.tip_shapes_w
    }

    /// The tips' translation shapes by mode, W axes, row-major `m x 3 n_points` (the
    /// transpose of [`Self::tip_shapes`]).
    pub fn tip_shapes_by_mode(&self) -> &[f64] {
        &self.tip_shapes_by_mode_w
    }

    /// The tips' rotation shapes, W axes, row-major `3 n_points x m`, if the model has them.
    pub fn tip_rotation_shapes(&self) -> Option<&[f64]> {
        self.tip_rotation_shapes_w.as_deref()
    }

    /// Modal loads of the field parameters `field` (12 values, model axes), added to `out`.
    pub fn add_field_loads(&self, field: &[f64], out: &mut [f64]) {
        let rows = &self.field_loads[..out.len() * field.len()];
        add_scaled_product(rows, 1.0, field, out);
    }

    /// The coupling forces of the elastic motion, `2 Gamma(omega) q' + (C(S) + Gamma(alpha)) q`,
    /// for the frame's `omega`, `alpha` and the centripetal entries `s_entries` (model axes),
    /// subtracted from `rhs`.
    pub fn subtract_coupling(
        &self,
        omega: &Vector3<f64>,
        alpha: &Vector3<f64>,
        s_entries: &[f64],
        q: &[f64],
        q_dot: &[f64],
        rhs: &mut [f64],
    ) {
        let mut apply = |matrix: &[f64], weight: f64, x: &[f64]| {
            if weight != 0.0 {
                add_scaled_product(matrix, -weight, x, rhs);
            }
        };
        for k in 0..3 {
            apply(&self.gyroscopic[k], 2.0 * omega[k], q_dot);
            apply(&self.gyroscopic[k], alpha[k], q);
        }
        for (e, c) in self.softening.iter().enumerate() {
            apply(c, s_entries[e], q);
        }
    }

    /// The coupling stiffness `C(S) + Gamma(alpha)` (row-major `m x m`) for the frame's
    /// `alpha` and the centripetal entries `s_entries`.
    pub fn coupling_stiffness(&self, alpha: &Vector3<f64>, s_entries: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.omega_rad_s.len().pow(2)];
        for k in 0..3 {
            for (o, g) in out.iter_mut().zip(&self.gyroscopic[k]) {
                *o += alpha[k] * g;
            }
        }
        for (e, c) in self.softening.iter().enumerate() {
            for (o, v) in out.iter_mut().zip(c) {
                *o += s_entries[e] * v;
            }
        }
        out
    }

    /// The frame's share of the Jacobi integral relative to W, J, for a wheel turning uniformly
    /// with the field parameters `field` (12 values, model axes) constant: modal kinetic and
    /// strain energy, the potential `q^T C(S) q / 2` of the centrifugal softening, minus the
    /// work of the field loads. The gyroscopic terms do no work. Conserved, with the gondolas'
    /// share ([`super::hinge::jacobi_energy`]), when nothing is damped (a verification quantity).
    pub fn jacobi_energy(&self, field: &[f64], q: &[f64], q_dot: &[f64]) -> f64 {
        let m = q.len();
        let mu = self.modal_mass_kg;
        let modal: f64 = (0..m)
            .map(|k| 0.5 * mu * (q_dot[k] * q_dot[k] + (self.omega_rad_s[k] * q[k]).powi(2)))
            .sum();
        let mut softening = 0.0;
        for (e, c) in self.softening.iter().enumerate() {
            softening += 0.5
                * field[6 + e]
                * (0..m)
                    .map(|i| q[i] * dot(&c[i * m..(i + 1) * m], q))
                    .sum::<f64>();
        }
        let mut loads = vec![0.0; m];
        self.add_field_loads(field, &mut loads);
        modal + softening - dot(&loads, q)
    }

    /// Interface deflection (model axes, m): modal part of `q` plus the static correction for
    /// the load parameters `p`; and the quasi-static deflection for `p`.
    pub fn deflection(&self, q: &[f64], p: &[f64]) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
        let np = self.interface.points().len();
        let m = q.len();
        let residual = super::frame_deflection::apply_row_major(&self.residual_influence, p);
        let total = (0..np)
            .map(|i| {
                let mut u = residual[i];
                for (c, uc) in u.iter_mut().enumerate() {
                    let row = &self.tip_shapes_model[(3 * i + c) * m..(3 * i + c + 1) * m];
                    *uc += dot(row, q);
                }
                u
            })
            .collect();
        (
            total,
            super::frame_deflection::apply_row_major(&self.static_influence, p),
        )
    }

    /// The wheel-to-model rotation.
    pub fn wheel_to_model(&self) -> &Matrix3<f64> {
        self.interface.wheel_to_model()
    }
}

/// Row-major `3 n_points x m` W-axes shapes of the model-axes tip shapes `shapes` (`to_w` the
/// model-to-wheel rotation).
fn shapes_in_w(shapes: &Mat<f64>, to_w: &Matrix3<f64>, np: usize) -> Vec<f64> {
    let keep = shapes.ncols();
    let mut out = Vec::with_capacity(3 * np * keep);
    for p in 0..np {
        for c in 0..3 {
            out.extend((0..keep).map(|k| {
                (0..3)
                    .map(|d| to_w[(c, d)] * shapes[(3 * p + d, k)])
                    .sum::<f64>()
            }));
        }
    }
    out
}

/// The inertia invariants projected on the modes, `gp = G Psi`: the gyroscopic matrices
/// `Gamma_k` and the centrifugal-softening matrices of the six field entries, row-major.
fn projected_invariants(gp: &Mat<f64>, inertia: &FrameInertia) -> ([Vec<f64>; 3], [Vec<f64>; 6]) {
    let keep = gp.ncols();
    let project = |c: usize, d: usize| -> Mat<f64> { gp.transpose() * inertia.j(c, d) * gp };
    let mut jp = [[(); 3]; 3].map(|r| r.map(|_| Mat::<f64>::zeros(keep, keep)));
    for (c, row) in jp.iter_mut().enumerate() {
        for (d, m) in row.iter_mut().enumerate() {
            *m = project(c, d);
        }
    }
    let gyroscopic: [Vec<f64>; 3] = std::array::from_fn(|k| {
        // Gamma_k = sum_cd eps_ckd J_cd: (c, d) = (k+2, k+1) minus (k+1, k+2).
        let (a, b) = ((k + 1) % 3, (k + 2) % 3);
        row_major(&(&jp[b][a] - &jp[a][b]))
    });
    let softening: [Vec<f64>; 6] = std::array::from_fn(|e| {
        let (i, j) = FIELD_ENTRIES[e];
        if i == j {
            row_major(&jp[i][i])
        } else {
            row_major(&(&jp[i][j] + &jp[j][i]))
        }
    });
    (gyroscopic, softening)
}

pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `sum_j x_j a_j` over the rows `a_j` of `a` (row-major `x.len() x n`): `a^T x`, summed
/// row after row so that it vectorises along the rows, each entry in the order of the dot
/// product (bit-identical to [`matvec`] on the transpose).
#[cfg(test)]
pub(crate) fn combine_rows(a: &[f64], x: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; a.len().checked_div(x.len()).unwrap_or(0)];
    combine_rows_into(a, x, &mut out);
    out
}

/// [`combine_rows`] into `out` (of the rows' length).
pub(crate) fn combine_rows_into(a: &[f64], x: &[f64], out: &mut [f64]) {
    // -0.0: the neutral element `dot` starts from, so that even the sign of a zero matches.
    out.fill(-0.0);
    for (row, &xj) in a.chunks_exact(out.len().max(1)).zip(x) {
        for (o, r) in out.iter_mut().zip(row) {
            *o += r * xj;
        }
    }
}

/// `a` (row-major, `rows x cols`) transposed (row-major `cols x rows`).
pub(crate) fn transposed(a: &[f64], cols: usize) -> Vec<f64> {
    let rows = a.len().checked_div(cols).unwrap_or(0);
    let mut t = vec![0.0; a.len()];
    for (r, row) in a.chunks_exact(cols.max(1)).enumerate().take(rows) {
        for (c, &v) in row.iter().enumerate() {
            t[c * rows + r] = v;
        }
    }
    t
}

/// `out += weight a x` for the row-major matrix `a` of `out.len()` rows of `x.len()` columns,
/// without allocating: [`matvec`] four rows at a time into a small array (each entry is
/// `out_i + weight dot(row i, x)`, bit for bit: `out_i - w p` and `out_i + (-w) p` round alike).
pub(crate) fn add_scaled_product(a: &[f64], weight: f64, x: &[f64], out: &mut [f64]) {
    let rows = a.chunks(4 * x.len().max(1));
    for (block, rows) in out.chunks_mut(4).zip(rows) {
        let mut products = [0.0; 4];
        let products = &mut products[..block.len()];
        matvec(rows, x, products);
        for (o, p) in block.iter_mut().zip(products.iter()) {
            *o += weight * p;
        }
    }
}

/// `out[i] = dot(row i, x)` for the row-major matrix `a` of `out.len()` rows of `x.len()`
/// columns. Four rows at a time: each row is still summed in order, so the values are those of
/// [`dot`], but four independent sums are in flight instead of one chain of additions.
pub(crate) fn matvec(a: &[f64], x: &[f64], out: &mut [f64]) {
    let m = x.len();
    debug_assert_eq!(a.len(), out.len() * m);
    let full = out.len() / 4 * 4;
    for i in (0..full).step_by(4) {
        let row = |k: usize| &a[(i + k) * m..(i + k + 1) * m];
        let (r0, r1, r2, r3) = (row(0), row(1), row(2), row(3));
        // -0.0: the neutral element `Sum` starts from, so that even the sign of a zero matches.
        let mut s = [-0.0f64; 4];
        for (j, &xj) in x.iter().enumerate() {
            s[0] += r0[j] * xj;
            s[1] += r1[j] * xj;
            s[2] += r2[j] * xj;
            s[3] += r3[j] * xj;
        }
        out[i..i + 4].copy_from_slice(&s);
    }
    for (i, o) in out.iter_mut().enumerate().skip(full) {
        *o = dot(&a[i * m..(i + 1) * m], x);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn combine_rows_gives_the_values_of_matvec_on_the_transpose() {
        for (rows, m) in [(1, 3), (4, 10), (7, 10), (60, 10), (9, 12), (60, 1)] {
            let a: Vec<f64> = (0..rows * m)
                .map(|i| ((i * 7919) % 1013) as f64 / 97.0 - 5.0)
                .collect();
            let x: Vec<f64> = (0..m).map(|j| 1.0 / (j as f64 + 0.3) - 1.0).collect();
            let mut expected = vec![f64::NAN; rows];
            matvec(&a, &x, &mut expected);
            let got = combine_rows(&transposed(&a, m), &x);
            assert_eq!(got.len(), rows);
            for (i, (g, e)) in got.iter().zip(&expected).enumerate() {
                assert_eq!(g.to_bits(), e.to_bits(), "{rows} x {m}, entry {i}");
            }
        }
    }

    #[test]
    fn matvec_gives_the_values_of_dot_row_by_row() {
        // Rows of every remainder modulo 4 and an empty row length: bit-identical to `dot`.
        for (rows, m) in [(1, 3), (4, 10), (7, 10), (60, 10), (9, 12), (5, 0)] {
            let a: Vec<f64> = (0..rows * m)
                .map(|i| ((i * 7919) % 1013) as f64 / 97.0 - 5.0)
                .collect();
            let x: Vec<f64> = (0..m).map(|j| 1.0 / (j as f64 + 0.3)).collect();
            let mut out = vec![f64::NAN; rows];
            matvec(&a, &x, &mut out);
            for (i, o) in out.iter().enumerate() {
                let expected = dot(&a[i * m..(i + 1) * m], &x);
                assert_eq!(o.to_bits(), expected.to_bits(), "{rows} x {m}, row {i}");
            }
        }
    }
}
