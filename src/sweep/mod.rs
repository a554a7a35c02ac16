//! Sweeps: a spec → a validated plan → batches on a backend. Defines the [`Backend`] seam
//! (batch in, observables out) and implements its CPU side; the GPU side lives in `gpu`,
//! and `runner` takes plans through backends into results directories.

pub mod batch;
pub mod cpu;


pub use batch::{
    AdapterSummary, Backend, BackendInfo, Batch, InstanceResult, InstanceSetup, Integration, Status,
};
