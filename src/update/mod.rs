//! Model updating: tune named model parameters until the FE modes match measured ones.
//!
//! The update is a weighted nonlinear least-squares problem (Friswell & Mottershead, *Finite
//! Element Model Updating in Structural Dynamics*, Kluwer 1995; Mottershead, Link & Friswell,
//! MSSP 25, 2011):
//!
//! ```text
//! minimise  J(p) = sum_t w_f,t ((f_t(p) - f_t*) / f_t*)^2 + sum_t w_m,t (1 - MAC_t(p))^2
//!           subject to  min_i <= p_i <= max_i
//! ```
//!
//! over the parameters `p` of the model (spring stiffnesses, section or material scale
//! factors, masses), with each model mode paired to its measured target by MAC and frequency
//! at every evaluation. The pieces, one job each:
//!
//! - [`job`]: the TOML job file (model, targets, sensors, parameters, weights, optimiser);
//! - [`targets`]: measured targets from an `identify` result or an explicit list;
//! - [`sensors`]: channel -> node and direction, the observation of mode shapes;
//! - [`evaluate`]: parameter values -> modes, reusing assembly and symbolic factorisation;
//! - [`mac`], [`assignment`], [`pairing`]: MAC (and subspace MAC for degenerate pairs), the
//!   Hungarian assignment, the pairing rules;
//! - [`objective`]: residuals, cost, analytic Jacobian, evaluation cache;
//! - [`sensitivity`]: eigenvalue and mode-shape sensitivities;
//! - [`parametrisation`]: bounds by logistic reparametrisation, log / linear scaling;
//! - [`levenberg_marquardt`], [`optimiser`], [`problem`]: the optimisers on argmin and the
//!   thin adapter that keeps the objective ignorant of them;
//! - [`identifiability`]: singular values of the scaled sensitivity matrix;
//! - [`driver`]: runs a job from every starting point and collects the outcome;
//! - [`request`]: [`update`], the whole command as one call (job file in, outcome out).

pub mod assignment;
pub mod driver;
pub mod evaluate;
pub mod identifiability;
pub mod job;
pub mod levenberg_marquardt;
pub mod mac;
pub mod objective;
pub mod optimiser;
pub mod pairing;
pub mod parametrisation;
pub mod problem;
pub mod request;
pub mod sensitivity;
pub mod sensors;
pub mod targets;

pub use driver::{JobSetup, UpdateOutcome, run_job};
pub use job::{JobOverrides, UpdateJob, parse_job, parse_job_with, read_job, read_job_with};
pub use optimiser::{Method, OptimiserOptions};
pub use problem::Progress;
pub use request::{UpdateRequest, update};
