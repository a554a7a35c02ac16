//! All integration tests, compiled as one binary.

mod cli;
mod common;
mod forces;
mod gpu;
mod integrators;
mod modal;
mod physics;
mod statics;
mod sweep;
