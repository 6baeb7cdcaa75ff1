//! `pursuit view`: the derived channels ([`crate::derive`]) served live over the
//! Foxglove WebSocket protocol by the Foxglove SDK's server, so that the Foxglove app
//! connects to `ws://localhost:8765` and shows the arm moving.
//!
//! Every 1 / [`SCENE_RATE_HZ`] s the viewer takes the latest joint state,
//! observation, ground truth and status (latest-value subscribers: it needs no
//! history), logs one `foxglove.SceneUpdate` on [`SCENE_TOPIC`] (advertised with
//! channel metadata `rate_hz`) and one errors object on [`ERRORS_TOPIC`] per new
//! observation or ground truth. The SDK sends only to subscribed clients. The
//! server's tokio threads are created after the caller pinned the process, so they
//! stay off the control CPU too.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use foxglove::messages::SceneUpdate;
use foxglove::{Channel, Context, PartialMetadata, RawChannel, Schema, WebSocketServer};
use iceoryx2::prelude::{Config, ipc};
use pursuit_core::arm::ArmModel;
use pursuit_interface::{
    DaemonStatus, GroundTruth, InterfaceError, JointState, Observation, ServiceNames, open_node,
    subscriber,
};
use pursuit_rt::clock::{monotonic_ns, unix_ns};

use crate::derive::{
    Derived, ERRORS_SCHEMA_NAME, ERRORS_TOPIC, SCENE_RATE_HZ, SCENE_TOPIC, errors_schema,
};

/// The default port (Foxglove's).
pub const DEFAULT_PORT: u16 = 8765;
/// The server's name, shown by the Foxglove app.
pub const SERVER_NAME: &str = "pursuit";

/// What to serve.
#[derive(Debug, Clone)]
pub struct ViewPlan {
    /// Address to bind, e.g. `127.0.0.1`.
    pub host: String,
    /// Port (0: any free one).
    pub port: u16,
    /// The arm's link lengths.
    pub arm: ArmModel,
    /// Stop after this long (else on the stop flag only).
    pub duration: Option<Duration>,
}

/// A failure of the viewer.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    /// Shared memory failed.
    #[error(transparent)]
    Interface(#[from] InterfaceError),
    /// The server could not start (port taken, bad address).
    #[error("Foxglove WebSocket server on {host}:{port}: {reason}")]
    Server {
        /// Address.
        host: String,
        /// Port.
        port: u16,
        /// The SDK's error.
        reason: String,
    },
}

/// What the viewer did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Viewed {
    /// The port it served on.
    pub port: u16,
    /// Scene updates logged.
    pub scenes: u64,
    /// Errors objects logged.
    pub errors: u64,
    /// Draws that found a client subscribed to the scene.
    pub scenes_with_clients: u64,
    /// Served for, s.
    pub elapsed_s: f64,
}

struct Channels {
    scene: Channel<SceneUpdate>,
    errors: Arc<RawChannel>,
}

fn channels(ctx: &Arc<Context>) -> Result<Channels, String> {
    let scene = ctx
        .channel_builder(SCENE_TOPIC)
        .metadata(BTreeMap::from([(
            "rate_hz".to_owned(),
            SCENE_RATE_HZ.to_string(),
        )]))
        .build::<SceneUpdate>();
    let errors = ctx
        .channel_builder(ERRORS_TOPIC)
        .message_encoding("json")
        .schema(Schema::new(
            ERRORS_SCHEMA_NAME,
            "jsonschema",
            errors_schema().to_string().into_bytes(),
        ))
        .build_raw()
        .map_err(|e| e.to_string())?;
    Ok(Channels { scene, errors })
}

/// Serves until `stop` is set or the plan's duration has passed; `ready` gets the
/// port once the server listens.
pub fn view(
    names: &ServiceNames,
    iceoryx2: &Config,
    plan: &ViewPlan,
    stop: &AtomicBool,
    ready: impl FnOnce(u16),
) -> Result<Viewed, ViewError> {
    let node = open_node::<ipc::Service>(iceoryx2, "pursuit-view")?;
    let joints = subscriber::<ipc::Service, JointState>(&node, names)?;
    let observations = subscriber::<ipc::Service, Observation>(&node, names)?;
    let truths = subscriber::<ipc::Service, GroundTruth>(&node, names)?;
    let statuses = subscriber::<ipc::Service, DaemonStatus>(&node, names)?;
    let server_err = |reason: String| ViewError::Server {
        host: plan.host.clone(),
        port: plan.port,
        reason,
    };
    let ctx = Context::new();
    let chans = channels(&ctx).map_err(server_err)?;
    let server = WebSocketServer::new()
        .name(SERVER_NAME)
        .bind(plan.host.clone(), plan.port)
        .context(&ctx)
        .start_blocking()
        .map_err(|e| server_err(e.to_string()))?;
    let mut done = Viewed {
        port: server.port(),
        ..Viewed::default()
    };
    ready(done.port);
    let mut derived = Derived::new(plan.arm);
    let period = Duration::from_secs_f64(1.0 / SCENE_RATE_HZ);
    let start = Instant::now();
    let mut next = start;
    let result = (|| -> Result<(), ViewError> {
        while !stop.load(Ordering::SeqCst) && plan.duration.is_none_or(|d| start.elapsed() < d) {
            let now = monotonic_ns();
            let unix = unix_ns();
            let meta = PartialMetadata::with_log_time(unix);
            joints.for_each_new(|m| derived.offer_joint_state(now, m))?;
            statuses.for_each_new(|m| derived.offer_status(now, m))?;
            let mut fresh = Vec::new();
            truths.for_each_new(|m| fresh.extend(derived.offer_ground_truth(now, m)))?;
            observations.for_each_new(|m| fresh.extend(derived.offer_observation(now, m)))?;
            for v in fresh {
                chans.errors.log_with_meta(v.to_string().as_bytes(), meta);
                done.errors += 1;
            }
            if let Some(scene) = derived.scene(now) {
                if chans.scene.has_sinks() {
                    done.scenes_with_clients += 1;
                }
                chans.scene.log_with_meta(&scene, meta);
                done.scenes += 1;
            }
            next += period;
            let now = Instant::now();
            if next > now {
                std::thread::sleep(next - now);
            } else {
                next = now;
            }
        }
        Ok(())
    })();
    done.elapsed_s = start.elapsed().as_secs_f64();
    server.stop().wait_blocking();
    result.map(|()| done)
}
