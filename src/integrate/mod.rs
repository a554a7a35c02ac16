//! Integrators: Butcher tableaus as data, fixed-step RK4 (the twin of the GPU kernel) and
//! adaptive RKF45 (the reference).

pub mod rk4;
pub mod rkf45;
pub mod tableau;

pub use rk4::Rk4;
pub use rkf45::{Rkf45Options, SolveStats, SolveStatus};
pub use tableau::{RK4, RKF45, Tableau};
