//! The FMU's interface and its package. [`variables`] is the variable layout the
//! packager writes and the FMU binary reads (always built); with the `package`
//! feature (default), [`description`] writes modelDescription.xml and [`package`] the
//! .fmu. The C ABI itself is the `cotopp-fmu` crate.

#![warn(missing_docs)]

#[cfg(feature = "package")]
pub mod description;
#[cfg(feature = "package")]
pub mod package;
pub mod variables;

pub use variables::{Kind, Layout, Variable};
