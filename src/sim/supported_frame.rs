//! The reduced frame on the supports that hold it in the ride, checked for use: symmetric
//! matrices, a positive definite mass, a stiffness that holds every rigid-body motion, and
//! units that agree with the ride's. Its static response to the load parameters of
//! [`super::frame_interface`] is what the quasi-static deflection and the flexible model's
//! static correction are made of.

use faer::linalg::solvers::Solve;
use faer::{Mat, Side};

use super::frame_interface::FrameInterface;
use super::params::RideParameters;
use super::rigid::HingeGeometry;
use crate::error::{Error, Result};
use crate::reduce::{ReducedModel, Support, SupportedModel};

/// Largest relative asymmetry accepted in the reduced matrices.
const SYMMETRY_TOLERANCE: f64 = 1e-9;
/// Largest relative difference between the frame's hinge-line radius and the ride's `R_m`.
const RADIUS_TOLERANCE: f64 = 0.25;
/// Largest relative difference between the file's gravity and the ride's before the file is
/// taken to be in other units.
const GRAVITY_TOLERANCE: f64 = 0.05;

/// A reduced frame on its supports.
#[derive(Debug, Clone)]
pub struct SupportedFrame {
    /// The supported model: `G`, `K_s`, `M_s`.
    pub supported: SupportedModel,
    /// The interface with the ride.
    pub interface: FrameInterface,
    /// Translations of the interface points from the supported coordinates, model axes
    /// (`3 n_points x n_s`, rows of `G`).
    pub tip_map: Mat<f64>,
    /// Rotations of the interface points (rows of `G`), if the model has them.
    pub tip_rotation_map: Option<Mat<f64>>,
    /// `G^T F`: supported loads of the unit load parameters (`n_s x parameter_count`).
    pub loads: Mat<f64>,
    /// `K_s^-1 G^T F`.
    pub static_response: Mat<f64>,
    /// Things the user should know (small gravity mismatch, ...).
    pub notes: Vec<String>,
}

fn asymmetry(a: &Mat<f64>) -> f64 {
    let mut worst = 0.0f64;
    let mut scale = 0.0f64;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            scale = scale.max(a[(i, j)].abs());
            worst = worst.max((a[(i, j)] - a[(j, i)]).abs());
        }
    }
    if scale > 0.0 { worst / scale } else { 0.0 }
}

impl SupportedFrame {
    /// `reduced` held by `supports`, for the ride `params`; `context` (the file) names the
    /// source in error messages.
    pub fn new(
        reduced: &ReducedModel,
        supports: &[Support],
        params: &RideParameters,
        context: &str,
    ) -> Result<Self> {
        let bad = |msg: String| Error::parameter(context, msg);
        for (name, a) in [("stiffness", &reduced.stiffness), ("mass", &reduced.mass)] {
            if (0..a.ncols()).any(|j| a.col_as_slice(j).iter().any(|v| !v.is_finite())) {
                return Err(bad(format!("the {name} matrix has non-finite entries")));
            }
            let asym = asymmetry(a);
            if asym > SYMMETRY_TOLERANCE {
                return Err(bad(format!(
                    "the {name} matrix is not symmetric (largest |A - A^T| is {asym:.1e} of its \
                     largest entry)"
                )));
            }
        }
        let interface = FrameInterface::new(reduced, params.gondola_count, context)?;
        let mut notes = check_units(reduced, &interface, params, context)?;
        let supported = reduced.with_supports(supports).map_err(|e| {
            bad(format!(
                "cannot attach the supports listed in the file: {e}"
            ))
        })?;
        if supported.mass.llt(Side::Lower).is_err() {
            return Err(bad(
                "the mass matrix on the supports is not positive definite: a reduced mass \
                 matrix must be (every coordinate carries mass)"
                    .into(),
            ));
        }
        let llt = supported.stiffness.llt(Side::Lower).map_err(|e| {
            bad(format!(
                "the frame on its supports is not stiff in every direction ({e:?}): the \
                 stiffness matrix is indefinite or the supports leave a rigid-body motion free"
            ))
        })?;
        let unit = interface.unit_loads(reduced, context)?;
        let g = &supported.map;
        let loads = g.transpose() * &unit;
        let static_response = llt.solve(&loads);
        if (0..static_response.ncols()).any(|j| {
            static_response
                .col_as_slice(j)
                .iter()
                .any(|v| !v.is_finite())
        }) {
            return Err(bad(
                "the supported stiffness gave non-finite deflections (ill-conditioned supports)"
                    .into(),
            ));
        }
        let np = interface.points().len();
        let rows_of = |rows: &dyn Fn(usize) -> Option<[usize; 3]>| -> Option<Mat<f64>> {
            let mut m = Mat::<f64>::zeros(3 * np, g.ncols());
            for p in 0..np {
                let r = rows(p)?;
                for c in 0..3 {
                    for j in 0..g.ncols() {
                        m[(3 * p + c, j)] = g[(r[c], j)];
                    }
                }
            }
            Some(m)
        };
        let tip_map = rows_of(&|p| Some(interface.translation_rows(p)))
            .ok_or_else(|| bad("internal: interface rows".into()))?;
        let tip_rotation_map = rows_of(&|p| interface.rotation_rows(p));
        if tip_rotation_map.is_none() && params.hinge_damping_ratio > 0.0 {
            notes.push(
                "the interface points have no rotation rows: the hinge dampers' torques do not \
                 load the frame"
                    .into(),
            );
        }
        Ok(Self {
            supported,
            interface,
            tip_map,
            tip_rotation_map,
            loads,
            static_response,
            notes,
        })
    }

    /// Supported DOFs.
    pub fn dofs(&self) -> usize {
        self.supported.dofs.len()
    }

    /// Static translations of the interface points (model axes, m) per unit load parameter:
    /// `3 n_points x parameter_count`.
    pub fn static_influence(&self) -> Mat<f64> {
        &self.tip_map * &self.static_response
    }
}

/// Mismatched units show as a frame of the wrong size, mass or gravity: refuse those, note
/// small differences.
fn check_units(
    reduced: &ReducedModel,
    interface: &FrameInterface,
    params: &RideParameters,
    context: &str,
) -> Result<Vec<String>> {
    let bad = |msg: String| Error::parameter(context, msg);
    let mut notes = Vec::new();
    let radius = interface.hinge_geometry(context).hinge_radius_m();
    if (radius - params.r_m).abs() > RADIUS_TOLERANCE * params.r_m {
        return Err(bad(format!(
            "its hinge lines (between neighbouring interface points) lie at radius {radius:.4} \
             m, the ride's R_m is {} m: mismatched length units, or a frame of another ride",
            params.r_m
        )));
    }
    let g = reduced.gravity_m_s2;
    let g_model = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
    if g_model > 0.0 && (g_model - params.g_m_s2).abs() > GRAVITY_TOLERANCE * params.g_m_s2 {
        return Err(bad(format!(
            "its source model's gravity is {g_model} m/s^2, the ride's {} m/s^2: mismatched \
             units",
            params.g_m_s2
        )));
    }
    if g_model > 0.0 && (g_model - params.g_m_s2).abs() > 1e-9 * params.g_m_s2 {
        notes.push(format!(
            "the reduced model's source uses g = {g_model} m/s^2, the ride {} m/s^2; the loads \
             use the ride's",
            params.g_m_s2
        ));
    }
    if let Some(inertia) = &reduced.inertia {
        let rb = reduced.rigid_body_properties();
        if (rb.mass_kg - inertia.lumped_mass_kg).abs() > 1e-6 * inertia.lumped_mass_kg {
            return Err(bad(format!(
                "the mass matrix holds {:.6} kg, the inertia invariants {:.6} kg: the files do \
                 not belong together or use different units",
                rb.mass_kg, inertia.lumped_mass_kg
            )));
        }
    }
    let gondola_kg: f64 = reduced
        .excluded_masses
        .iter()
        .filter(|m| m.group.as_deref() == Some("gondolas"))
        .map(|m| m.mass_kg)
        .sum();
    let ride_kg = params.m_kg * params.gondola_count as f64;
    if gondola_kg > 0.0 && (gondola_kg - ride_kg).abs() > 1e-9 * ride_kg {
        notes.push(format!(
            "the reduced model's source lumps {gondola_kg:.3} kg of gondolas, the ride \
             {ride_kg:.3} kg; the hinge forces use the ride's gondolas"
        ));
    }
    Ok(notes)
}

/// The geometry the gondolas of a ride on `frame` hang from.
pub fn frame_geometry(frame: &SupportedFrame, source: &str) -> HingeGeometry {
    frame.interface.hinge_geometry(source)
}
