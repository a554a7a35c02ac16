//! rotorsweep: nonlinear dynamics of a rotor / ball-bearing / support / stator system with
//! imbalance and rub (Chen, Li & Wang 2010), swept over parameter grids.
//!
//! Data flow: [`model::Params`] → static equilibrium and modes ([`model`]) → scaled
//! coefficients ([`model::Coeffs`]) → integration ([`integrate`]) → analysis ([`analysis`]).

pub mod analysis;
pub mod cli;
pub mod gpu;
pub mod integrate;
pub mod io;
pub mod model;
pub mod paper;
pub mod plots;
pub mod results;
pub mod simulate;
pub mod sweep;
pub mod verify;
