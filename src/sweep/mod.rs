//! Sweeps: a spec → a validated plan → batches on a backend → a results directory.

pub mod batch;
pub mod open;
pub mod run;
pub mod spec;
pub mod cpu;

pub use batch::{Backend, BackendInfo, Batch, InstanceResult, InstanceSetup, Integration, Status};
