//! # vlfs-core
//!
//! The numerical core of `vlfs`: the Cummins equation of an `n`-DOF linear
//! floating system,
//!
//! ```text
//! (M + A_inf) x''(t) + int_0^t K(t - tau) x'(tau) dtau + B x'(t) + C x(t) = F(t),
//! ```
//!
//! integrated in time with an implicit Newmark or generalized-alpha scheme
//! ([`Scheme`]), or WEC-Sim's explicit RK4 for cross-checks. A [`Model`] holds
//! the system, its radiation memory, the scheme and the output matrices,
//! checked once; runs ([`Simulation`]) and seed campaigns ([`campaign`]) step
//! it. The memory integral uses the trapezoid rule on the step grid,
//! and its current-step term is implicit ([`memory`]), so stiffness ratios of
//! 1e7 and more (connectors next to hydrostatics) stay unconditionally stable.
//! The effective matrix is factorised and inverted once per run; a step is
//! the memory history, exact but cheap (blocked near lags, FFT far lags,
//! identical modules together: [`memory`]) or from a state-space fit, plus
//! one matrix-vector product. Runs are stepped in lock-step groups, SIMD
//! lanes across them: a seed campaign's seeds up to eight at a time
//! ([`campaign`]), a single run as a group of one, with the same code and so
//! bitwise the same results. Nonlinear springs ([`nonlinear`]) add a
//! Newton-Raphson iteration on their few forces inside the implicit step.
//!
//! This crate knows nothing of Python; `vlfs-py` binds it.

pub mod array;
mod blocked;
pub mod campaign;
pub mod error;
pub mod explicit;
mod group_memory;
mod iteration;
mod lockstep;
mod matvec;
pub mod memory;
pub mod model;
pub mod nonlinear;
pub mod ordered;
mod partitioned;
pub mod scheme;
pub mod simd;
pub mod simulation;
mod sparse;
mod state_space;
mod waves;

pub use array::ArrayView;
pub use error::{Error, Result};
pub use memory::{MemoryEvaluation, MemoryPlan, ModalFit, Mode, PlanCache};
pub use model::{Kernel, Model, ModelInputs, Radiation, RadiationInputs};
pub use nonlinear::{Law, Spring};
pub use scheme::{GeneralizedAlpha, Newmark, Scheme};
pub use simulation::{Record, RunInputs, Simulation};
