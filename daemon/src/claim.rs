//! One commander per arm: the daemon's claim on its prefix.
//!
//! A running daemon holds the only publisher of the service `{prefix}/pursuitd`
//! (created with `max_publishers(1)`) from start-up to exit. iceoryx2 grants that
//! publisher atomically, so of two daemons started on one prefix, even at the same
//! moment, exactly one gets it; the other is refused at once with
//! [`DaemonError::AlreadyRunning`], naming the holder's pid (found among the prefix's
//! alive nodes). A daemon killed with SIGKILL leaves its claim in a dead node, which
//! the next daemon reclaims before it claims.

use iceoryx2::port::publisher::{Publisher, PublisherCreateError};
use iceoryx2::prelude::*;
use pursuit_interface::cleanup::{Reclaimed, alive_peers, reclaim_with};
use pursuit_interface::{InterfaceError, ServiceNames, open_node};

use crate::DaemonError;

/// Name of the claim's node; the daemon's other nodes are `pursuitd-<thread>`.
pub const CLAIM_NODE: &str = "pursuitd";
/// The claim's service under the prefix: `{prefix}/pursuitd`.
pub const CLAIM_SERVICE: &str = "pursuitd";

/// The held claim; released on drop.
#[derive(Debug)]
pub struct Claim {
    // The port before its node: fields drop in order.
    _publisher: Publisher<ipc::Service, u64, ()>,
    node: Node<ipc::Service>,
    /// What the start-up clean-up of dead nodes did.
    pub reclaimed: Reclaimed,
}

/// Whether a node name is one of a daemon's.
fn is_daemon_node(name: &str) -> bool {
    name == CLAIM_NODE || name.starts_with("pursuitd-")
}

impl Claim {
    /// Reclaims dead nodes of the prefix, then takes the claim, or says who holds it.
    pub fn take(config: &Config, names: &ServiceNames) -> Result<Self, DaemonError> {
        let node = open_node::<ipc::Service>(config, CLAIM_NODE)
            .map_err(|e| DaemonError::ipc("claiming the prefix", e))?;
        let reclaimed = reclaim_with(&node);
        let service = format!("{}/{CLAIM_SERVICE}", names.prefix());
        let name = ServiceName::new(&service).map_err(|e| {
            DaemonError::ipc(
                "claiming the prefix",
                InterfaceError::InvalidName {
                    what: "service name",
                    value: service.clone(),
                    reason: format!("{e:?}"),
                },
            )
        })?;
        let factory = node
            .service_builder(&name)
            .publish_subscribe::<u64>()
            .max_publishers(1)
            .open_or_create()
            .map_err(|source| {
                DaemonError::ipc(
                    "claiming the prefix",
                    InterfaceError::Service {
                        service: service.clone(),
                        source,
                    },
                )
            })?;
        match factory.publisher_builder().create() {
            Ok(publisher) => Ok(Self {
                _publisher: publisher,
                node,
                reclaimed,
            }),
            Err(PublisherCreateError::ExceedsMaxSupportedPublishers) => {
                let holder = alive_peers(config)
                    .into_iter()
                    .find(|p| is_daemon_node(&p.name));
                Err(DaemonError::AlreadyRunning {
                    prefix: names.prefix().to_owned(),
                    service,
                    pid: holder.map(|p| p.pid),
                })
            }
            Err(source) => Err(DaemonError::ipc(
                "claiming the prefix",
                InterfaceError::Publisher { service, source },
            )),
        }
    }

    /// The claim's node (for the start-up clean-up report).
    pub fn node(&self) -> &Node<ipc::Service> {
        &self.node
    }
}
