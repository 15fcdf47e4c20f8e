//! Finite-element model: cross-sections, materials, 3D beam, bar, spring and point-mass
//! elements, sparse assembly, boundary conditions, model files and the Enterprise wheel-frame
//! generator.
//!
//! The path from a model to matrices:
//!
//! 1. a [`Model`] (read by [`model_file::read_model`] or built by [`enterprise::generate`])
//!    holds nodes, elements, sections, materials, springs, masses, supports, remote points and
//!    named [`Parameter`]s;
//! 2. [`System::build`] numbers the equations (eliminating supports, rigid couplings and unused
//!    rotations), fixes the sparsity pattern and keeps one value array per parameter;
//! 3. [`System::stiffness`] / [`System::mass`] give `faer` sparse matrices for the current
//!    parameter values (both triangles stored), ready for [`crate::eigen`];
//! 4. [`modal`] turns eigenvectors into effective masses, nodal-diameter classifications and
//!    shapes at named nodes.

pub mod assembly;
pub mod builder;
pub mod dof;
pub mod element;
pub mod enterprise;
pub mod material;
pub mod memory;
pub mod modal;
pub mod model;
pub mod model_file;
pub mod parameters;
pub mod section;
pub mod topology;

pub use assembly::{AssemblyOptions, RigidBodyMotion, System, SystemStats};
pub use builder::{MemberSpec, ModelBuilder};
pub use dof::{Component, DofMap, DofStatus};
pub use material::Material;
pub use model::{
    CyclicSymmetry, Element, ElementType, Model, Node, NodeId, NodeSet, PointMass, RemotePoint,
    Spring, Support,
};
pub use parameters::{Parameter, ScaleTarget, Value};
pub use section::{Section, SectionProperties, SectionShape};
