//! cotopp as an FMI 2.0 co-simulation FMU. The planner runs when initialisation
//! ends; each `fmi2DoStep` sets the outputs to the plan evaluated exactly at the end
//! of the step. See `ffi` for the C ABI and `instance` for the state machine.

#[global_allocator]
static ALLOC: mimalloc::MiMalloc = mimalloc::MiMalloc;

pub mod ffi;
pub mod instance;
pub mod types;
