//! The GPU backend: the WGSL kernels (`shaders/`, assembled in [`shader`]), their host
//! mirrors ([`layout`]), adapter selection ([`context`]), what a batch takes on the device
//! ([`memory`]), the batch runner — upload, chunked dispatches, readback ([`kernel`]) — and
//! the decoding of what comes back ([`decode`]). Knows nothing of plots or result files.

pub mod context;
pub mod decode;
pub mod kernel;
pub mod layout;
pub mod memory;
pub mod model_wgsl;
mod resources;
pub mod shader;

pub use context::{AdapterSummary, GpuContext};
pub use kernel::GpuBackend;
