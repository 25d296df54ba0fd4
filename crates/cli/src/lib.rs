//! What the `cotopp` command draws: the figures and the animated page of a plan
//! ([`plot`]). The command itself is `src/main.rs`.

pub mod plot;
