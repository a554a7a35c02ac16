//! The physics: parameters, the right-hand side, static equilibrium and modes (docs/model.md).
//! Knows nothing of integrators, sweeps or GPUs.

pub mod equilibrium;
pub mod modal;
pub mod params;
pub mod phase;
pub mod ramp;
pub mod real;
pub mod rhs;

pub use equilibrium::{Equilibrium, static_equilibrium};
pub use modal::{Modal, modal_analysis};
pub use params::{ParamError, Params, RubReference};
pub use phase::PhaseClock;
pub use real::Real;
pub use rhs::{Coeffs, NQ, NY, Phase, Scaling, deviation_coeffs};
