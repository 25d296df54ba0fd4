//! What the FMU packager and the FMU binary share: the variable layout, the model
//! description, and packaging. The C ABI itself lives in the `fmu/` crate.

pub mod description;
pub mod package;
pub mod variables;

pub use variables::{Kind, Layout, Variable};
