//! The offline closed-loop simulator.
