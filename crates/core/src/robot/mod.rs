//! Serial arms of revolute and prismatic joints: the model in one general joint-frame
//! form, what builds it (DH rows, URDF), and one algorithm per file.

pub mod chain;
pub mod dh;
pub mod dynamics;
pub mod ik;
pub mod kinematics;
mod lu;
mod model;
mod panda;
mod puma560;
mod ur5e;
pub mod urdf;

pub use model::{ActiveJoints, JointKind, Link, ModelError, Robot};
pub use panda::panda;
pub use puma560::{puma560, puma560_3dof};
pub use ur5e::ur5e;

/// The built-in robots by name (for scripts, the CLI and bindings).
pub const PRESETS: [&str; 4] = ["puma560", "puma560-3dof", "ur5e", "panda"];

/// The preset called `name` ([`PRESETS`]; `_` for `-` too).
pub fn preset(name: &str) -> Option<Robot> {
    match name.replace('_', "-").as_str() {
        "puma560" => Some(puma560()),
        "puma560-3dof" => Some(puma560_3dof()),
        "ur5e" => Some(ur5e()),
        "panda" => Some(panda()),
        _ => None,
    }
}
