//! The GPU path: WGSL kernels (`shaders/`), their host mirrors, adapter selection and the
//! batch runner. Knows nothing of plots or result files.

pub mod context;
pub mod kernel;
pub mod layout;
pub mod shader;

pub use context::{AdapterSummary, GpuContext};
pub use kernel::GpuBackend;
