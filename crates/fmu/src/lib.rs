//! cotopp as an FMI 2.0 co-simulation FMU. The planner runs when initialisation
//! ends; each `fmi2DoStep` sets the outputs to the plan evaluated exactly at the end
//! of the step. See `ffi` for the C ABI and `instance` for the state machine.

// The system allocator on purpose: mimalloc's initial-exec TLS fails when a master
// dlopens several extracted copies of the FMU into one process. Counted, so that a
// task script is stopped at its memory budget instead of aborting the host.
#[global_allocator]
static ALLOC: cotopp_script::alloc::Counting<std::alloc::System> = cotopp_script::alloc::Counting(std::alloc::System);

pub mod ffi;
pub mod instance;
pub mod types;
