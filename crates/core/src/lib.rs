//! cotopp: time-optimal motion of cooperating robot arms carrying one object along
//! a Cartesian path under joint-torque limits (Cho & Jeon 1989).
//!
//! Layers, each depending only on those above it:
//! - [`math`]: shared types;
//! - [`robot`]: serial-arm model, kinematics, inverse kinematics, inverse dynamics;
//! - [`topp`]: the generic constraint form and the phase-plane solver (knows no robots);
//! - [`task`]: object, path, grasps, load sharing → constraint coefficients;
//! - [`mod@plan`]: the solved task as a trajectory that can be sampled at any t;
//! - [`output`]: files written whole or not at all.
//!
//! Task scripts (`cotopp-script`), the FMU (`cotopp-fmu`, `cotopp-fmi`) and the
//! command line with its figures (`cotopp-cli`) are built on this crate.

//!
//! # Planning a task
//!
//! ```
//! use cotopp::{PlanOptions, plan, task::reference::paper1989};
//!
//! // The reference task: two PUMA 560 arms carry a sphere along the paper's path.
//! let task = paper1989();
//! let p = plan(&task, &PlanOptions::default())?;
//! assert!((p.duration() - 0.2692934).abs() < 1e-6);
//!
//! // The plan at any instant: s, ṡ, s̈ and every arm's q, q̇, q̈, τ and grasp wrench.
//! let mid = p.sample(0.5 * p.duration());
//! assert_eq!(mid.arms.len(), 2);
//! assert!(mid.sd > 0.0);
//! # Ok::<(), cotopp::PlanError>(())
//! ```

#![warn(missing_docs)]

pub use plan::{Column, Layout, LoadSharing, Plan, PlanError, PlanOptions, PlanSample, plan};
pub use task::Task;
pub use topp::Solver;

/// `FromStr` and `Display` of an option enum from one table of its kebab-case names,
/// so the CLI, the FMU's String parameters and the error that lists the choices agree.
macro_rules! option_names {
    ($ty:ty, $what:literal, { $($variant:ident => $name:literal),+ $(,)? }) => {
        impl std::str::FromStr for $ty {
            type Err = String;
            fn from_str(s: &str) -> Result<Self, String> {
                match s {
                    $($name => Ok(Self::$variant),)+
                    other => Err(format!("unknown {} \"{other}\" (expected {})", $what, [$($name),+].join(" or "))),
                }
            }
        }

        impl std::fmt::Display for $ty {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(match self {
                    $(Self::$variant => $name,)+
                })
            }
        }
    };
}

pub mod math;
pub mod output;
pub mod par;
pub mod plan;
pub mod robot;
pub mod task;
#[cfg(test)]
mod testing;
pub mod topp;
