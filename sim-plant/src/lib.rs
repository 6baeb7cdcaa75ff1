//! # sim-plant
//!
//! The simulated plant of Pursuit, in two halves that talk to the daemon only through
//! the iceoryx2 interface (`docs/interface.md`):
//!
//! - the **arm** ([`arm_half`]): the scenario's true arm, integrated at `arm.rate_hz`
//!   (default 1 kHz) from the newest `JointCommand`, with joint and speed limits,
//!   optional first-order lag and transport delay, and a command watchdog; publishes
//!   `JointState` every period;
//! - the **scene** ([`scene_half`]): the scenario's object and obstacles, observed
//!   with seeded noise at the sensor rate (default 50 Hz) as `Observation`, and judged
//!   against the newest `JointState` (of whatever plant is attached) as `GroundTruth`
//!   with its `Evaluation` (errors, clearance, collisions, grasp).
//!
//! Either half can be switched off (`--no-arm`, `--no-scene`). The dynamics and the
//! evaluation are pure ([`arm::ArmSim`], [`scene::SceneSim`], [`evaluate::Evaluator`]):
//! time comes in as arguments; the threads only add the clock and the IPC.
//!
//! | module | what |
//! |---|---|
//! | [`config`] | `config/plant.toml`: keys, defaults, ranges |
//! | [`scenario`] | `--scenario NAME|FILE` |
//! | [`arm`] | the arm's dynamics (pure), a `pursuit_plant::Plant` behind the plant library's `Guarded` |
//! | [`scene`], [`evaluate`] | observations, ground truth, evaluation (pure) |
//! | [`arm_half`], [`scene_half`] | the two threads (the arm's is the plant library's `PlantLoop`) |
//! | [`startup`] | what the halves report at start-up, why a run fails |
//! | [`run`] | start-up, stop, shared-memory tidying (`pursuit_interface::cleanup`) |

pub mod arm;
pub mod arm_half;
pub mod config;
pub mod evaluate;
pub mod run;
pub mod scenario;
pub mod scene;
pub mod scene_half;
pub mod startup;

pub use arm::{ArmParams, ArmSim};
pub use config::PlantConfig;
pub use evaluate::Evaluator;
pub use run::{RunOptions, RunReport, run};
pub use scene::SceneSim;
