//! Element matrices in global coordinates. Each element file holds one element type; the
//! assembly maps their DOFs (node, component) to equations.
//!
//! Point masses and linear springs need no geometry and are built directly by the assembly:
//! a point mass is `diag(m, m, m, Ixx, Iyy, Izz)` on its node, a spring to ground is
//! `diag(k)` and a spring between two nodes `[k, -k; -k, k]`, all in global axes.

pub mod bar;
pub mod beam;

pub use bar::{BarElement, BarMass};
pub use beam::{BeamElement, BeamTheory};
