//! Sweeps: the [`Backend`] seam (a batch of instances in, their observables out) and its CPU
//! side, the thread pool over the RK4 twin of `instance`; the GPU side lives in `gpu`, and
//! `runner` takes plans through backends into results directories.

pub mod batch;
pub mod cpu;

pub use batch::{AdapterSummary, Backend, BackendInfo, Batch};
