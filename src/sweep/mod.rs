//! Sweeps: a spec → a validated plan → batches on a backend → a results directory.

pub mod batch;
pub mod cpu;
pub mod open;
pub mod run;
pub mod spec;

pub use batch::{Backend, BackendInfo, Batch, InstanceResult, InstanceSetup, Integration, Status};
