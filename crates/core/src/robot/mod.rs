//! Serial revolute arms: the model, and one algorithm per file.

pub mod chain;
pub mod dynamics;
pub mod ik;
pub mod kinematics;
mod model;
mod puma560;

pub use model::{ActiveJoints, Link, ModelError, Robot};
pub use puma560::{puma560, puma560_3dof};
