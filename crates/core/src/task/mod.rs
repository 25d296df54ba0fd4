//! The cooperative task: object, path, grasps and load sharing, turned into the
//! solver's constraint coefficients.

mod cooperative;
mod fold;
pub mod grasp;
pub mod jet;
mod object;
pub mod path;
pub(crate) mod path_check;
pub mod redundancy;
pub mod reference;
mod reversal;
mod rows;
pub mod segments;

pub use cooperative::{
    Arm, ArmState, ConstraintLabel, Evaluator, FRICTION_WITHOUT_ANY, GridPoint, JointPath, MIN_RANGE, PathDynamics,
    RowKind, Task, TaskError,
};
pub use grasp::{Grasp, GraspMap};
pub use object::{ACCELERATION_SIDES, Object, ObjectLimits};
pub use path::{ObjectPath, PathPoint};
