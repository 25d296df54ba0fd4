//! What the `cotopp` command draws: the figures and the animated page of a plan
//! ([`plot`]); what it reports of a robot ([`robot`]). The command itself is
//! `src/main.rs`.

pub mod plot;
pub mod robot;
