//! rotorsweep: nonlinear dynamics of a rotor / ball-bearing / support / stator system with
//! imbalance and rub (Chen, Li & Wang 2010; docs/model.md), swept over parameter grids.
//!
//! Data flow: a sweep spec becomes a [`plan::Plan`]; [`instance`] sets up each grid index
//! (coefficients from [`model`], its start, its ramp) and runs it — on the CPU through its
//! RK4 twin ([`instance::twin`]), or on a GPU through the WGSL kernel ([`gpu`]) that mirrors
//! it, behind the [`sweep::Backend`] seam, chosen by [`backends`]; [`runner`] persists the
//! batches into a results directory ([`results`]), which [`verify`], [`plots`] and [`paper`]
//! read. ARCHITECTURE.md has the map.
//!
//! Layers, each depending only on those above it in this list: [`vocab`] · [`io`] ·
//! [`model`] · [`rotor`] · [`integrate`] · [`analysis`] · [`plan`] · [`instance`] · [`simulate`] ·
//! [`sweep`] · [`gpu`] · [`backends`] · [`results`] · [`runner`] · [`bench`] · [`verify`] ·
//! [`plots`] · [`paper`] · [`report`] · [`cli`].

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
pub mod plan;
pub mod plots;
pub mod report;
pub mod results;
pub mod rotor;
pub mod runner;
pub mod simulate;

pub mod sweep;
pub mod verify;
pub mod vocab;
