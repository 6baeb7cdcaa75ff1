//! # pursuit-record
//!
//! Record, replay and watch Pursuit live, off the control path (issue 13):
//!
//! | module | what |
//! |---|---|
//! | [`schema`] | the recorded channels' schemas, derived from the interface's message types in one table per type |
//! | [`tap`] | subscribers that see every sample of a service, with losses counted |
//! | [`derive`] | the derived channels: a `foxglove.SceneUpdate` of arm, obstacles and object, and a plot-friendly errors object |
//! | [`writer`] | the MCAP file (the `mcap` crate) |
//! | [`record`] | `pursuit record`'s loop |
//! | [`reader`] | reading an MCAP file record by record, with byte offsets for errors |
//! | [`replay`] | `pursuit replay`: check a file, then republish its channels with the recorded timing, restamped |
//! | [`live`] | `pursuit view`: the derived channels over the Foxglove WebSocket protocol (the Foxglove SDK's server) |
//! | [`probe`] | a minimal Foxglove WebSocket client (for `pursuit bench`) |
//!
//! The command-line side (arguments, CPU placement, Ctrl-C, output) is in the
//! `pursuit` client (`client/src/observe/`).

pub mod derive;
pub mod live;
pub mod probe;
pub mod reader;
pub mod record;
pub mod replay;
pub mod schema;
pub mod tap;
pub mod writer;
