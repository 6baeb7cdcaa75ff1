//! Operations, one of the client's three products (apart from reproduction and
//! measurement; each reads alone): the real-time system as a user runs it.
//!
//! | module | command |
//! |---|---|
//! | [`run`] | `pursuit run`: starts `pursuitd` and `sim-plant` (or attaches), follows the run, stops them, writes the run directory |
//! | [`status`] | `pursuit status`: the daemon's phase, connections, counters, latencies |
//! | [`stop`] | `pursuit stop`: asks the daemon to stop and waits until it has |
//! | [`check_plant`] | `pursuit check-plant`: a plant against `docs/interface.md`, clause by clause |
//!
//! They talk to the processes through [`crate::link`] (the client's end of the
//! shared-memory contract) and start them with [`crate::children`].

pub mod check_plant;
pub mod run;
pub mod status;
pub mod stop;
