//! All integration tests, compiled as one binary.

mod chaos;
mod cli;
mod common;
mod figures;
mod forces;
mod gpu;
mod integrators;
mod modal;
mod physics;
mod statics;
mod sweep;
