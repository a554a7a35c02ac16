//! All integration tests, compiled as one binary.
// The harness captures a test's output: a closed pipe is not a concern here.
#![allow(clippy::disallowed_macros)]

mod chaos;
mod cli;
mod common;
mod docs;
mod figures;
mod fuzz;
mod fuzz_model;
mod gpu;
mod gpu_model;
mod hostile;
mod integrators;
mod integrity;
mod layering;
mod modal;
mod model_runs;
mod model_sweeps;
mod multistability;
mod physics;
mod refine;
mod report;
mod rotor_file;
mod runup;
mod shards;
mod slurm;
mod statics;
mod survival;
mod sweep;
mod trust;
mod verify;
