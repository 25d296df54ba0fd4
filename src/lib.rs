//! cotopp: time-optimal motion of cooperating robot arms carrying one object along
//! a Cartesian path under joint-torque limits (Cho & Jeon 1989).
//!
//! Layers, each depending only on those above it:
//! - [`math`]: shared types;
//! - [`robot`]: serial-arm model, kinematics, inverse kinematics, inverse dynamics;
//! - [`topp`]: the generic constraint form and the phase-plane solver (knows no robots);
//! - [`task`]: object, path, grasps, load sharing → constraint coefficients;
//! - [`plan`]: the solved task as a trajectory that can be sampled at any t;
//! - [`plot`]: figures and an animated page of a plan.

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

pub mod alloc;
pub mod fmi;
pub mod math;
pub mod output;
pub mod plan;
pub mod plot;
pub mod robot;
pub mod script;
pub mod task;
pub mod topp;
