//! The flexible multibody model (paper section 6): the rigid gondolas of
//! [`super::rigid`] on the flexible wheel frame of a reduced model, as a floating frame of
//! reference body whose reference motion is the prescribed lift and spin
//! ([`super::frame_modes::ModalFrame`]), coupled both ways.
//!
//! The gondolas' hinge points are the frame's tips as they move (modal part of the elastic
//! displacement): each hinge axis follows its two tips, the telescopic joint takes up the
//! change of their distance ([`super::hinge`]), and the joint forces and damper torques load
//! the frame. The frame's and the gondolas' accelerations are solved together at every
//! evaluation: each gondola's loads are affine in its tips' accelerations
//! ([`super::hinge::HingeDynamics`]), so the modal equations
//!
//! ```text
//! (m_f I - sum_k Psi_k^T H_k Psi_k) q'' = r(q, q', theta, theta', t)
//! ```
//!
//! (`Psi_k` the modal shapes of gondola k's two tips, `H_k` its load map: the gondolas' added
//! mass) are a small dense system, and every swing acceleration follows from `q''`.
//!
//! The ride starts from the static equilibrium for the motion at t = 0 without its
//! accelerations: the frame sagged under its own weight and the gondolas', each gondola at rest
//! relative to the wheel.
//!
//! State layout: `[theta_0, thetadot_0, ..., theta_{n-1}, thetadot_{n-1}, q_0..q_{m-1},
//! qdot_0..qdot_{m-1}]`, `q` in metres (mass-weighted RMS displacement of each mode).

use std::cell::RefCell;

use nalgebra::{Matrix3, Vector3};

use super::frame_interface::field_parameters;
use super::frame_modes::ModalFrame;
use super::gondola::GondolaBody;
use super::hinge::{HingeDynamics, Suspension, TipMotion, WheelState, jacobi_energy};
use super::kinematics::EnterpriseChain;
use super::model::{FrameSample, GondolaOutput, HingeLoads, ModelKind, RideModel};
use super::params::RideParameters;
use super::rigid::{RigidGondolas, solve_equilibrium};
use super::sequence::Drive;
use crate::error::{Error, Result};

/// Iterations of the initial static equilibrium (frame sag and gondola rest angles).
const EQUILIBRIUM_ITERATIONS: usize = 50;

/// Rigid gondolas on the flexible frame.
pub struct FlexibleRide {
    params: RideParameters,
    chain: EnterpriseChain,
    rigid: RigidGondolas,
    frame: ModalFrame,
    /// Undeformed tip positions, W axes.
    points_w: Vec<Vector3<f64>>,
    damping_n_m_s_per_rad: f64,
    description: String,
    /// The `(i, j)`, `i <= j`, of the modal mass's upper triangle, row by row.
    pairs: Vec<(usize, usize)>,
}

/// Everything one evaluation solves, for the outputs.
struct Solved {
    wheel: WheelState,
    dynamics: Vec<HingeDynamics>,
    /// Tip accelerations (W axes) of every interface point.
    tip_acceleration: Vec<Vector3<f64>>,
}

/// The vectors one evaluation works in. Kept between evaluations, one set per thread (the
/// sampling threads share the model), so that the right-hand side, evaluated some 50,000
/// times in a ride, allocates nothing once they have grown to size.
#[derive(Default)]
struct Buffers {
    /// Positions, relative velocities and accelerations of the interface points, W axes.
    positions: Vec<Vector3<f64>>,
    velocities: Vec<Vector3<f64>>,
    accelerations: Vec<Vector3<f64>>,
    /// The tips' translations as `3 n_points` values.
    flat: Vec<f64>,
    loads: TipLoads,
    /// `H psi_j` of [`TipLoads::modal_mass_into`].
    products: Vec<f64>,
    mass: Vec<f64>,
    /// The modal right-hand side, then `q''`.
    rhs: Vec<f64>,
    swing: Vec<SwingLaw>,
}

thread_local! {
    static BUFFERS: RefCell<Buffers> = RefCell::new(Buffers::default());
}

/// The `(i, j)`, `i <= j < m`, row by row.
fn upper_pairs(m: usize) -> Vec<(usize, usize)> {
    (0..m).flat_map(|i| (i..m).map(move |j| (i, j))).collect()
}

impl FlexibleRide {
    /// Gondolas `body` on `frame`, with the lift, spin and hinge damping of `params`;
    /// `description` names the reduced model in reports.
    pub fn new(
        params: &RideParameters,
        body: &GondolaBody,
        frame: ModalFrame,
        description: String,
    ) -> Result<Self> {
        let interface = frame.interface().clone();
        if interface.gondola_count() != params.gondola_count {
            return Err(Error::parameter(
                "frame",
                format!(
                    "the frame has {} gondolas, the ride {}",
                    interface.gondola_count(),
                    params.gondola_count
                ),
            ));
        }
        let np = interface.points().len();
        if (0..interface.gondola_count()).any(|k| {
            let [a, b] = interface.hangs_from(k);
            b != (a + 1) % np
        }) {
            return Err(Error::analysis(
                "internal: every gondola must hang between neighbouring interface points",
            ));
        }
        let geometry = interface.hinge_geometry(&description);
        let rigid = RigidGondolas::new(params, body, &geometry)?;
        let to_w = interface.wheel_to_model().transpose();
        let points_w = interface
            .points()
            .iter()
            .map(|p| to_w * Vector3::from(p.xyz_m))
            .collect();
        Ok(Self {
            params: params.clone(),
            chain: EnterpriseChain::new(params),
            rigid,
            pairs: upper_pairs(frame.modes()),
            frame,
            points_w,
            damping_n_m_s_per_rad: params.hinge_damping_n_m_s_per_rad(),
            description,
        })
    }

    /// The modal frame.
    pub fn frame(&self) -> &ModalFrame {
        &self.frame
    }

    fn gondolas(&self) -> usize {
        self.params.gondola_count
    }

    fn modal<'a>(&self, state: &'a [f64]) -> (&'a [f64], &'a [f64]) {
        let n = 2 * self.gondolas();
        let m = self.frame.modes();
        (&state[n..n + m], &state[n + m..n + 2 * m])
    }

    fn suspension(&self, k: usize) -> &Suspension {
        &self.rigid.suspensions()[k]
    }

    /// Positions and relative velocities (W axes) of every interface point.
    fn tip_states(&self, q: &[f64], q_dot: &[f64]) -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
        let mut positions = self.frame.tips_w(q);
        for (p, w) in positions.iter_mut().zip(&self.points_w) {
            *p = w + *p;
        }
        (positions, self.frame.tips_w(q_dot))
    }

    /// [`Self::tip_states`] into `b.positions` and `b.velocities`.
    fn tip_states_into(&self, q: &[f64], q_dot: &[f64], b: &mut Buffers) {
        self.frame.tips_w_into(q, &mut b.flat);
        b.positions.clear();
        b.positions.extend(
            b.flat
                .chunks_exact(3)
                .zip(&self.points_w)
                .map(|(c, w)| w + Vector3::new(c[0], c[1], c[2])),
        );
        self.frame.tips_w_into(q_dot, &mut b.flat);
        b.velocities.clear();
        b.velocities.extend(
            b.flat
                .chunks_exact(3)
                .map(|c| Vector3::new(c[0], c[1], c[2])),
        );
    }

    /// The tips of gondola `k`.
    fn tips(&self, k: usize, positions: &[Vector3<f64>], velocities: &[Vector3<f64>]) -> TipMotion {
        let [a, b] = self.frame.interface().hangs_from(k);
        TipMotion {
            position_a: positions[a],
            position_b: positions[b],
            velocity_a: velocities[a],
            velocity_b: velocities[b],
        }
    }

    fn wheel_state(&self, drive: &Drive) -> WheelState {
        WheelState::from_motion(&self.chain.wheel(drive).wheel, self.params.g_m_s2)
    }

    /// The 12 field parameters (model axes) of the wheel's motion.
    fn field(&self, wheel: &WheelState) -> [f64; 12] {
        let r = self.frame.wheel_to_model();
        let mut p = [0.0; 12];
        field_parameters(
            &(r * (wheel.origin_acceleration - wheel.gravity)),
            &(r * wheel.alpha),
            &(r * wheel.omega),
            &mut p,
        );
        p
    }

    /// The modal right-hand side without the gondolas, into `rhs`: modal stiffness and
    /// damping, the coupling of the elastic motion, the field loads.
    fn frame_rhs_into(&self, wheel: &WheelState, q: &[f64], q_dot: &[f64], rhs: &mut Vec<f64>) {
        let field = self.field(wheel);
        let mu = self.frame.modal_mass_kg();
        let zeta = self.frame.damping_ratio();
        rhs.clear();
        rhs.extend(
            self.frame
                .omega_rad_s()
                .iter()
                .enumerate()
                .map(|(k, w)| -mu * (2.0 * zeta * w * q_dot[k] + w * w * q[k])),
        );
        let r = self.frame.wheel_to_model();
        self.frame.subtract_coupling(
            &(r * wheel.omega),
            &(r * wheel.alpha),
            &field[6..],
            q,
            q_dot,
            rhs,
        );
        self.frame.add_field_loads(&field, rhs);
    }

    /// Solves the frame's and the gondolas' accelerations together into `b` (`q''` in
    /// `b.rhs`, the tips' accelerations in `b.accelerations`), keeping `keep(d)` of each
    /// gondola's dynamics `d` in `dynamics`; returns the wheel's state.
    fn solve_into<D>(
        &self,
        (drive, state): (&Drive, &[f64]),
        keep: impl Fn(&HingeDynamics) -> D,
        dynamics: &mut Vec<D>,
        b: &mut Buffers,
    ) -> WheelState {
        let wheel = self.wheel_state(drive);
        let (q, q_dot) = self.modal(state);
        let m = q.len();
        let np = self.points_w.len();
        self.frame_rhs_into(&wheel, q, q_dot, &mut b.rhs);
        self.tip_states_into(q, q_dot, b);
        b.loads.reset(np);
        dynamics.clear();
        for k in 0..self.gondolas() {
            let d = HingeDynamics::new(
                self.suspension(k),
                &wheel,
                &self.tips(k, &b.positions, &b.velocities),
                state[2 * k],
                state[2 * k + 1],
                self.damping_n_m_s_per_rad,
            );
            b.loads.add(self.frame.interface().hangs_from(k), &d);
            dynamics.push(keep(&d));
        }
        b.accelerations.clear();
        if m == 0 {
            b.accelerations.resize(np, Vector3::zeros());
            return wheel;
        }
        b.loads.project(&self.frame, &mut b.rhs);
        let shapes = self.frame.tip_shapes_by_mode();
        let mu = self.frame.modal_mass_kg();
        let (pairs, products) = (&self.pairs, &mut b.products);
        b.loads
            .modal_mass_into((shapes, mu), pairs, products, &mut b.mass);
        solve_dense_in_place(&mut b.mass, &mut b.rhs, m);
        self.frame.tips_w_into(&b.rhs, &mut b.flat);
        let tips = b.flat.chunks_exact(3);
        b.accelerations
            .extend(tips.map(|c| Vector3::new(c[0], c[1], c[2])));
        wheel
    }

    /// [`Self::solve_into`] keeping every gondola's dynamics, for the outputs.
    fn solve(&self, drive: &Drive, state: &[f64]) -> Solved {
        BUFFERS.with_borrow_mut(|b| {
            let mut dynamics = Vec::with_capacity(self.gondolas());
            let wheel = self.solve_into((drive, state), |d| *d, &mut dynamics, b);
            Solved {
                wheel,
                dynamics,
                tip_acceleration: b.accelerations.clone(),
            }
        })
    }

    fn gondola_tip_accelerations(&self, solved: &Solved, k: usize) -> [Vector3<f64>; 2] {
        let [a, b] = self.frame.interface().hangs_from(k);
        [solved.tip_acceleration[a], solved.tip_acceleration[b]]
    }

    /// The static equilibrium for the motion `drive` without its accelerations: modal
    /// coordinates and every gondola's rest angle.
    fn equilibrium(&self, drive: &Drive) -> Result<(Vec<f64>, Vec<f64>)> {
        let still = Drive {
            psi_ddot: 0.0,
            phi_ddot: 0.0,
            ..*drive
        };
        let wheel = self.wheel_state(&still);
        let m = self.frame.modes();
        let n = self.gondolas();
        let rigid = self.rigid.initial_state(&still)?;
        let mut theta: Vec<f64> = (0..n).map(|k| rigid[2 * k]).collect();
        let mut q = vec![0.0; m];
        let zero = vec![0.0; m];
        let field = self.field(&wheel);
        let r = self.frame.wheel_to_model();
        let disp = self
            .frame
            .coupling_stiffness(&(r * wheel.alpha), &field[6..]);
        for _ in 0..EQUILIBRIUM_ITERATIONS {
            let mut rhs = vec![0.0; m];
            self.frame.add_field_loads(&field, &mut rhs);
            let (positions, velocities) = self.tip_states(&q, &zero);
            let mut loads = TipLoads::new(self.points_w.len());
            for (k, th) in theta.iter_mut().enumerate() {
                let tips = self.tips(k, &positions, &velocities);
                let susp = self.suspension(k);
                let f =
                    |th: f64| HingeDynamics::new(susp, &wheel, &tips, th, 0.0, 0.0).theta_ddot_0;
                *th = solve_equilibrium(&f, *th).ok_or_else(|| {
                    Error::analysis(format!(
                        "no rest angle of gondola {k} on the sagged frame at the start of the ride"
                    ))
                })?;
                let d = HingeDynamics::new(susp, &wheel, &tips, *th, 0.0, 0.0);
                loads.add(self.frame.interface().hangs_from(k), &d);
            }
            if m > 0 {
                loads.project(&self.frame, &mut rhs);
            }
            let mut stiffness = disp.clone();
            let mu = self.frame.modal_mass_kg();
            for (k, w) in self.frame.omega_rad_s().iter().enumerate() {
                stiffness[k * m + k] += mu * w * w;
            }
            let next = if m > 0 {
                solve_dense(&mut stiffness, rhs, m)
            } else {
                Vec::new()
            };
            let change = next
                .iter()
                .zip(&q)
                .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
            q = next;
            if change < 1e-13 {
                return Ok((q, theta));
            }
        }
        Err(Error::analysis(
            "the static equilibrium of the frame and the gondolas at the start of the ride did \
             not converge",
        ))
    }

    /// The Jacobi integral relative to W of the gondolas and the frame, J, for a wheel turning
    /// uniformly with gravity constant in W (arm still, constant spin): conserved when neither
    /// the hinges nor the frame are damped. A verification quantity.
    pub fn jacobi_energy(&self, drive: &Drive, state: &[f64]) -> f64 {
        let wheel = self.wheel_state(drive);
        let (q, q_dot) = self.modal(state);
        let (positions, velocities) = self.tip_states(q, q_dot);
        let gondolas: f64 = (0..self.gondolas())
            .map(|k| {
                jacobi_energy(
                    self.suspension(k),
                    &wheel,
                    &self.tips(k, &positions, &velocities),
                    state[2 * k],
                    state[2 * k + 1],
                )
            })
            .sum();
        gondolas + self.frame.jacobi_energy(&self.field(&wheel), q, q_dot)
    }

    fn hinge_loads_of(&self, solved: &Solved, state: &[f64], out: &mut [HingeLoads]) {
        for (k, o) in out.iter_mut().enumerate().take(self.gondolas()) {
            let _ = state;
            let d = &solved.dynamics[k];
            let [ua, ub] = self.gondola_tip_accelerations(solved, k);
            let [fa, fb] = d.loads(&ua, &ub);
            *o = HingeLoads {
                force_a_n: fa,
                force_b_n: fb,
                torque_n_m: d.torque_on_frame,
            };
        }
    }
}

impl FlexibleRide {
    fn outputs_of(&self, solved: &Solved, state: &[f64], out: &mut [GondolaOutput]) {
        for (k, o) in out.iter_mut().enumerate().take(self.gondolas()) {
            let d = &solved.dynamics[k];
            let [ua, ub] = self.gondola_tip_accelerations(solved, k);
            let thdd = d.theta_ddot(&ua, &ub);
            let a = d.point_acceleration(&self.suspension(k).passenger, thdd, &ua, &ub);
            *o = GondolaOutput {
                theta_rad: state[2 * k],
                theta_dot_rad_s: state[2 * k + 1],
                theta_ddot_rad_s2: thdd,
                g_force: d.g_force(&a, &solved.wheel.gravity),
            };
        }
    }

    fn frame_of(&self, solved: &Solved, state: &[f64]) -> FrameSample {
        let mut hinges = vec![HingeLoads::default(); self.gondolas()];
        self.hinge_loads_of(solved, state, &mut hinges);
        let loads = self.frame.interface().loads(&solved.wheel, &hinges);
        let (q, _) = self.modal(state);
        let (displacement_m, quasi_static_m) = self.frame.deflection(q, &loads.parameters());
        FrameSample {
            displacement_m,
            quasi_static_m,
        }
    }
}

/// What the right-hand side needs of a gondola's dynamics: its swing acceleration as an affine
/// function of its tips' accelerations (the fields of [`HingeDynamics`] of that name).
struct SwingLaw {
    theta_ddot_0: f64,
    g_a: Vector3<f64>,
    g_d: Vector3<f64>,
}

impl SwingLaw {
    fn of(d: &HingeDynamics) -> Self {
        Self {
            theta_ddot_0: d.theta_ddot_0,
            g_a: d.g_a,
            g_d: d.g_d,
        }
    }

    /// As [`HingeDynamics::theta_ddot`] (the same operations).
    fn theta_ddot(&self, u_a: &Vector3<f64>, u_b: &Vector3<f64>) -> f64 {
        self.theta_ddot_0 + self.g_a.dot(u_a) + self.g_d.dot(&(u_b - u_a))
    }
}

/// The gondolas' loads gathered at the interface points: forces and damper moments (W axes),
/// and the load maps as blocks of the tips' `3 x 3` couplings (a gondola couples its tip A with
/// the next point, its tip B).
#[derive(Default)]
struct TipLoads {
    forces: Vec<f64>,
    moments: Vec<f64>,
    diagonal: Vec<Matrix3<f64>>,
    /// Block `(p, p + 1 mod n)`; block `(p + 1, p)` is its transpose (the maps are symmetric).
    next: Vec<Matrix3<f64>>,
}

impl TipLoads {
    fn new(points: usize) -> Self {
        let mut loads = Self::default();
        loads.reset(points);
        loads
    }

    /// No loads on `points` points (keeping the vectors' memory).
    fn reset(&mut self, points: usize) {
        for v in [&mut self.forces, &mut self.moments] {
            v.clear();
            v.resize(3 * points, 0.0);
        }
        for v in [&mut self.diagonal, &mut self.next] {
            v.clear();
            v.resize(points, Matrix3::zeros());
        }
    }

    /// Adds gondola loads `d` on tips `[a, b]` (b the point after a).
    fn add(&mut self, [a, b]: [usize; 2], d: &HingeDynamics) {
        let half = d.torque_on_frame * 0.5;
        for (p, f) in [(a, &d.loads_0[0]), (b, &d.loads_0[1])] {
            for c in 0..3 {
                self.forces[3 * p + c] += f[c];
                self.moments[3 * p + c] += half[c];
            }
        }
        let h = &d.load_map;
        self.diagonal[a] += h.fixed_view::<3, 3>(0, 0);
        self.diagonal[b] += h.fixed_view::<3, 3>(3, 3);
        self.next[a] += h.fixed_view::<3, 3>(0, 3);
    }

    /// `rhs += Psi^T f + Psi_rot^T t` over all tips.
    fn project(&self, frame: &ModalFrame, rhs: &mut [f64]) {
        let m = rhs.len();
        let add = |shapes: &[f64], values: &[f64], rhs: &mut [f64]| {
            for (r, &v) in values.iter().enumerate() {
                if v != 0.0 {
                    for (o, s) in rhs.iter_mut().zip(&shapes[r * m..(r + 1) * m]) {
                        *o += v * s;
                    }
                }
            }
        };
        add(frame.tip_shapes(), &self.forces, rhs);
        if let Some(rot) = frame.tip_rotation_shapes() {
            add(rot, &self.moments, rhs);
        }
    }

    /// `m_f I - Psi^T H Psi`, row-major `m x m`, from the tip shapes by mode
    /// (`shapes_by_mode`: `m x 3 n_points`, row j the tip translations of mode j, W axes).
    ///
    /// The hottest loop of the flexible ride (once per right-hand side, with `H` new each
    /// time). Two passes over long rows: `x_j = H psi_j` for each mode j (the block row of
    /// tip p: its diagonal block and its two neighbours, on fixed-size arrays), then the
    /// upper triangle's entries `-psi_i . x_j`, four (i, j) pairs at a time so that four
    /// independent sums hide the adds' latency. Each entry is still summed in the order of
    /// the row-by-row form, so the result is bit-identical to it (see the test).
    ///
    /// Into `mass` (resized), with `pairs` the upper triangle's `(i, j)` row by row
    /// ([`upper_pairs`]) and `x` the products `H psi_j`.
    fn modal_mass_into(
        &self,
        (shapes_by_mode, modal_mass_kg): (&[f64], f64),
        pairs: &[(usize, usize)],
        x: &mut Vec<f64>,
        mass: &mut Vec<f64>,
    ) {
        let np = self.diagonal.len();
        let n = 3 * np;
        let m = shapes_by_mode.len().checked_div(n).unwrap_or(0);
        mass.clear();
        mass.resize(m * m, 0.0);
        if m == 0 {
            return;
        }
        x.resize(m * n, 0.0);
        for (psi, x_j) in shapes_by_mode.chunks_exact(n).zip(x.chunks_exact_mut(n)) {
            let tip = |p: usize| [psi[3 * p], psi[3 * p + 1], psi[3 * p + 2]];
            for (p, out) in x_j.chunks_exact_mut(3).enumerate() {
                // Neighbours on the ring without `%` (a division, in the innermost loop).
                let prev = if p == 0 { np - 1 } else { p - 1 };
                let after = if p + 1 == np { 0 } else { p + 1 };
                let (v0, v1, v2) = (tip(p), tip(after), tip(prev));
                // Column-major storage: `data.0[col][row]`.
                let diagonal = &self.diagonal[p].data.0;
                let next = &self.next[p].data.0;
                let before = &self.next[prev].data.0;
                for (c, o) in out.iter_mut().enumerate() {
                    let mut s = 0.0;
                    for d in 0..3 {
                        s += diagonal[d][c] * v0[d] + next[d][c] * v1[d] + before[c][d] * v2[d];
                    }
                    *o = s;
                }
            }
        }
        debug_assert_eq!(pairs.len(), m * (m + 1) / 2);
        let shape = |i: usize| &shapes_by_mode[i * n..(i + 1) * n];
        let column = |j: usize| &x[j * n..(j + 1) * n];
        let mut groups = pairs.chunks_exact(4);
        for g in &mut groups {
            let (s0, s1, s2, s3) = (shape(g[0].0), shape(g[1].0), shape(g[2].0), shape(g[3].0));
            let (c0, c1, c2, c3) = (
                column(g[0].1),
                column(g[1].1),
                column(g[2].1),
                column(g[3].1),
            );
            let mut acc = [0.0f64; 4];
            for r in 0..n {
                acc[0] -= s0[r] * c0[r];
                acc[1] -= s1[r] * c1[r];
                acc[2] -= s2[r] * c2[r];
                acc[3] -= s3[r] * c3[r];
            }
            for (&(i, j), a) in g.iter().zip(acc) {
                mass[i * m + j] = a;
            }
        }
        for &(i, j) in groups.remainder() {
            let mut acc = 0.0;
            for (s, c) in shape(i).iter().zip(column(j)) {
                acc -= s * c;
            }
            mass[i * m + j] = acc;
        }
        for i in 0..m {
            mass[i * m + i] += modal_mass_kg;
            for j in 0..i {
                mass[i * m + j] = mass[j * m + i];
            }
        }
    }

    /// [`Self::modal_mass_into`] into a new matrix.
    #[cfg(test)]
    fn modal_mass(&self, shapes_by_mode: &[f64], modal_mass_kg: f64) -> Vec<f64> {
        let m = shapes_by_mode.len() / (3 * self.diagonal.len()).max(1);
        let mut mass = Vec::new();
        let pairs = upper_pairs(m);
        self.modal_mass_into(
            (shapes_by_mode, modal_mass_kg),
            &pairs,
            &mut Vec::new(),
            &mut mass,
        );
        mass
    }
}

/// Solves `a x = b` (`a` row-major `m x m`, overwritten) by Gaussian elimination with partial
/// pivoting.
pub(crate) fn solve_dense(a: &mut [f64], mut b: Vec<f64>, m: usize) -> Vec<f64> {
    solve_dense_in_place(a, &mut b, m);
    b
}

/// [`solve_dense`] with the solution written over `b`.
fn solve_dense_in_place(a: &mut [f64], b: &mut [f64], m: usize) {
    for col in 0..m {
        let pivot = (col..m)
            .max_by(|&i, &j| a[i * m + col].abs().total_cmp(&a[j * m + col].abs()))
            .unwrap_or(col);
        if pivot != col {
            for j in 0..m {
                a.swap(col * m + j, pivot * m + j);
            }
            b.swap(col, pivot);
        }
        let p = a[col * m + col];
        for i in col + 1..m {
            let f = a[i * m + col] / p;
            if f != 0.0 {
                for j in col..m {
                    a[i * m + j] -= f * a[col * m + j];
                }
                b[i] -= f * b[col];
            }
        }
    }
    for i in (0..m).rev() {
        let mut s = b[i];
        for j in i + 1..m {
            s -= a[i * m + j] * b[j];
        }
        b[i] = s / a[i * m + i];
    }
}

impl RideModel for FlexibleRide {
    fn name(&self) -> String {
        format!(
            "flexible multibody model: rigid gondolas ({} kg, hinge inertia {:.2} kg m^2) on a \
             spherical and a telescopic joint at the moving tips of the reduced frame {}",
            self.rigid.body().mass_kg,
            self.rigid.body().hinge_inertia_kg_m2(),
            self.description
        )
    }

    fn kind(&self) -> ModelKind {
        ModelKind::Flexible
    }

    fn gondola_count(&self) -> usize {
        self.gondolas()
    }

    fn state_len(&self) -> usize {
        2 * self.gondolas() + 2 * self.frame.modes()
    }

    fn initial_state(&self, drive: &Drive) -> Result<Vec<f64>> {
        let (q, theta) = self.equilibrium(drive)?;
        let mut y = vec![0.0; self.state_len()];
        for (k, th) in theta.iter().enumerate() {
            y[2 * k] = *th;
        }
        let n = 2 * self.gondolas();
        y[n..n + q.len()].copy_from_slice(&q);
        Ok(y)
    }

    fn derivative(&self, drive: &Drive, state: &[f64], out: &mut [f64]) {
        BUFFERS.with_borrow_mut(|b| {
            let mut swing = std::mem::take(&mut b.swing);
            self.solve_into((drive, state), SwingLaw::of, &mut swing, b);
            for (k, law) in swing.iter().enumerate() {
                let [ta, tb] = self.frame.interface().hangs_from(k);
                out[2 * k] = state[2 * k + 1];
                out[2 * k + 1] = law.theta_ddot(&b.accelerations[ta], &b.accelerations[tb]);
            }
            let n = 2 * self.gondolas();
            let m = self.frame.modes();
            out[n..n + m].copy_from_slice(&state[n + m..n + 2 * m]);
            out[n + m..n + 2 * m].copy_from_slice(&b.rhs);
            b.swing = swing;
        });
    }

    fn outputs(&self, drive: &Drive, state: &[f64], out: &mut [GondolaOutput]) {
        let solved = self.solve(drive, state);
        self.outputs_of(&solved, state, out);
    }

    fn hinge_loads(&self, drive: &Drive, state: &[f64], out: &mut [HingeLoads]) {
        let solved = self.solve(drive, state);
        self.hinge_loads_of(&solved, state, out);
    }

    fn frame_output(&self, drive: &Drive, state: &[f64]) -> Option<FrameSample> {
        let solved = self.solve(drive, state);
        Some(self.frame_of(&solved, state))
    }

    fn sample(
        &self,
        drive: &Drive,
        state: &[f64],
        out: &mut [GondolaOutput],
    ) -> Option<FrameSample> {
        let solved = self.solve(drive, state);
        self.outputs_of(&solved, state, out);
        Some(self.frame_of(&solved, state))
    }

    fn fastest_rate_rad_s(&self, spin_rate_rad_s: f64) -> f64 {
        let frame = self.frame.omega_rad_s().last().copied().unwrap_or(0.0);
        frame.max(self.rigid.fastest_rate_rad_s(spin_rate_rad_s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::frame_modes::transposed;

    /// `m_f I - Psi^T H Psi` as rank-one updates over the tip rows (the form `modal_mass`
    /// replaced), from `psi` row-major `3 n_points x m`.
    fn modal_mass_by_rows(loads: &TipLoads, psi: &[f64], mu: f64) -> Vec<f64> {
        let np = loads.diagonal.len();
        let m = psi.len() / (3 * np);
        if m == 0 {
            return Vec::new();
        }
        let row = |p: usize, c: usize| &psi[(3 * p + c) * m..(3 * p + c + 1) * m];
        let mut x = vec![0.0; 3 * np * m];
        for (r, out) in x.chunks_exact_mut(m).enumerate() {
            let (p, c) = (r / 3, r % 3);
            let (prev, after) = ((p + np - 1) % np, (p + 1) % np);
            for d in 0..3 {
                let (w0, w1, w2) = (
                    loads.diagonal[p][(c, d)],
                    loads.next[p][(c, d)],
                    loads.next[prev][(d, c)],
                );
                for (j, o) in out.iter_mut().enumerate() {
                    *o += w0 * row(p, d)[j] + w1 * row(after, d)[j] + w2 * row(prev, d)[j];
                }
            }
        }
        let mut mass = vec![0.0; m * m];
        for (s, h) in psi.chunks_exact(m).zip(x.chunks_exact(m)) {
            for i in 0..m {
                for j in i..m {
                    mass[i * m + j] -= s[i] * h[j];
                }
            }
        }
        for i in 0..m {
            mass[i * m + i] += mu;
            for j in 0..i {
                mass[i * m + j] = mass[j * m + i];
            }
        }
        mass
    }

    #[test]
    fn modal_mass_is_bit_identical_to_the_row_by_row_form() {
        let value = |i: usize| ((i * 7919) % 1013) as f64 / 97.0 - 5.0;
        // Mode counts of every remainder modulo 4, and a single point (its own neighbour).
        for (np, m) in [(20, 10), (20, 13), (5, 1), (3, 6), (1, 3), (4, 0)] {
            let mut loads = TipLoads::new(np);
            for p in 0..np {
                loads.diagonal[p] = Matrix3::from_fn(|r, c| value(9 * p + 3 * r.min(c) + r.max(c)));
                loads.next[p] = Matrix3::from_fn(|r, c| value(500 + 9 * p + 3 * r + c));
            }
            let psi: Vec<f64> = (0..3 * np * m).map(|i| value(31 * i + 7) / 3.0).collect();
            let mu = 1.5e4;
            let expected = modal_mass_by_rows(&loads, &psi, mu);
            let got = loads.modal_mass(&transposed(&psi, m), mu);
            assert_eq!(got.len(), expected.len());
            for (k, (g, e)) in got.iter().zip(&expected).enumerate() {
                assert_eq!(
                    g.to_bits(),
                    e.to_bits(),
                    "{np} points, {m} modes, entry {k}"
                );
            }
        }
    }
}
