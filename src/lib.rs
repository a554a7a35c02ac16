//! rotorsweep: nonlinear dynamics of a rotor / ball-bearing / support / stator system with
//! imbalance and rub (Chen, Li & Wang 2010), swept over parameter grids.
//!
//! Data flow: [`model::Params`] → static equilibrium and modes ([`model`]) → scaled
//! coefficients ([`model::Coeffs`]) → integration ([`integrate`]) → analysis ([`analysis`]).
//! A sweep spec becomes a [`spec::Plan`], whose batches a [`sweep::Backend`] (the
//! CPU twin in [`sweep::cpu`], the WGSL kernel in [`gpu`], chosen by [`backends`])
//! integrates; [`runner`] persists them into a results directory ([`results`]), which
//! [`verify`], [`plots`] and [`paper`] read.
//!
//! Layers, each depending only on those above it in this list: [`vocab`] · [`io`] ·
//! [`model`] · [`integrate`] · [`analysis`] · [`simulate`] · [`sweep`] · [`gpu`] ·
//! [`backends`] · [`results`] · [`runner`] · [`bench`] · [`verify`] · [`plots`] · [`paper`] ·
//! [`cli`].

pub mod analysis;
pub mod backends;
pub mod bench;
pub mod cli;
pub mod gpu;
pub mod instance;
pub mod integrate;
pub mod io;
pub mod model;
pub mod paper;
pub mod plots;
pub mod results;
pub mod runner;
pub mod simulate;
pub mod spec;
pub mod sweep;
pub mod verify;
pub mod vocab;
