//! # pursuit-plant
//!
//! The plant side of the Pursuit interface (`docs/interface.md` 3.1, 3.2) as a
//! library, so that a plant for a new arm, in Rust, is one struct and one `main`:
//!
//! ```text
//! struct MyArm { ... }                       // the arm: its driver or its simulation
//! impl pursuit_plant::Plant for MyArm { ... } // limits, command, step, position, velocity
//! fn main() { pursuit_plant::run_process(MyArm::new(), &Options::default()) }
//! ```
//!
//! `examples/first_order_plant.rs` is such a plant (a first-order arm), and
//! `pursuit check-plant` passes against it; `sim-plant`'s arm is built the same way.
//!
//! | module | what |
//! |---|---|
//! | [`plant`] | the [`Plant`] trait, [`Target`], [`Limits`] |
//! | [`guard`] | [`Guarded`]: the plant's duties around a `Plant`, pure (validation, sequences, transport delay, watchdog, hold, clamping, echo, flags, counters) |
//! | [`delay`] | the transport-delay line of a simulated plant |
//! | [`serve`] | [`PlantLoop`]: the 1 kHz loop over iceoryx2 (ports, timing, real-time setup, first-of-kind logging, dead-node clean-up) |
//! | [`process`] | [`run_process`]: a plant as a whole process (CPU layout, signals, last-one-out clean-up) |

pub mod delay;
pub mod guard;
pub mod plant;
pub mod process;
pub mod serve;

pub use guard::{Counters, GuardParams, Guarded};
pub use plant::{Limits, LimitsError, Plant, Target};
pub use process::{Options, ProcessError, ProcessReport, run_process};
pub use serve::{LoopConfig, PlantError, PlantLoop, PlantReport};
