//! One instance's run, in one place: its setup from a plan — start, offsets, ramp, a
//! continuation's carried state ([`setup`]) —, what it observes and when ([`observer`]), and
//! the two integration loops that drive an observer: the fixed-step RK4 twin of the GPU
//! kernel `shaders/rk4.wgsl` ([`twin`], instances packed in SIMD lanes) and the adaptive
//! RKF45 f64 reference ([`reference`]). What a run returns is [`result`].
//!
//! Sweeps (the CPU backend; the GPU kernel mirrors the twin line for line), `simulate` and
//! `verify` all run instances here: the divergence check at each revolution's end, what is
//! observed at each step and what a failed run keeps are written once.

pub mod model_file;
pub mod observer;
pub mod reference;
pub mod result;
pub mod setup;
pub mod twin;

pub use result::{InstanceResult, StateRecord};
pub use setup::{InstanceSetup, RampSetup};
