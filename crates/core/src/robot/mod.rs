//! Serial arms of revolute and prismatic joints: the model in one general joint-frame
//! form, what builds it (DH rows, URDF), and one algorithm per file.

pub mod chain;
pub mod dh;
pub mod dynamics;
pub mod ik;
pub mod kinematics;
mod model;
mod puma560;
pub mod urdf;

pub use model::{ActiveJoints, JointKind, Link, ModelError, Robot};
pub use puma560::{puma560, puma560_3dof};
