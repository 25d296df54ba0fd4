//! What the `cotopp` command draws: the figures and the animated page of a plan
//! ([`plot`]); what it reports of a robot ([`robot`]); how it runs a sweep
//! ([`sweep`]). The command itself is
//! `src/main.rs`.

pub mod plot;
pub mod robot;
pub mod sweep;
