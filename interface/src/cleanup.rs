//! Shared-memory hygiene, one policy for every process of a prefix (docs/architecture.md, "Shared memory and iceoryx2"):
//!
//! - **at start-up and on a peer's loss**, reclaim the resources of dead nodes (a
//!   peer killed with SIGKILL leaves its node behind): [`reclaim_dead_nodes`];
//! - **last one out**: on exit, after the process dropped all its own ports and
//!   nodes, list the prefix's nodes, reclaiming the dead ones; when no node is left
//!   (alive, dead and not reclaimable, or of unknown state), this process was the
//!   last user and removes every remaining file of the prefix from `/dev/shm`
//!   (iceoryx2 0.10 keeps one per prefix on purpose, `…global_mgmt`, see
//!   [`crate::transport::GLOBAL_MGMT_SUFFIX`], plus anything stale); otherwise it
//!   leaves them to whoever is last: [`last_one_out`].
//!
//! The check and the removal are not atomic: a process that creates its first node
//! of the prefix in between could lose the management file; iceoryx2 recreates it
//! for the next node.

use iceoryx2::node::NodeView;
use iceoryx2::prelude::{CallbackProgression, Config, Node, NodeState, ipc};

use crate::names::ServiceNames;
use crate::transport::{self, InterfaceError, open_node};

/// What [`reclaim_dead_nodes`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Reclaimed {
    /// Dead nodes whose resources were reclaimed.
    pub cleaned: u64,
    /// Dead nodes that could not be reclaimed (no permission, being cleaned).
    pub failed: u64,
}

/// Reclaims the resources of every dead node under `config`'s prefix through `node`.
pub fn reclaim_with(node: &Node<ipc::Service>) -> Reclaimed {
    let c = node.try_cleanup_dead_nodes();
    Reclaimed {
        cleaned: c.cleanups,
        failed: c.failed_cleanups,
    }
}

/// Reclaims the resources of every dead node under `config`'s prefix, through a
/// short-lived node called `node_name`.
pub fn reclaim_dead_nodes(config: &Config, node_name: &str) -> Result<Reclaimed, InterfaceError> {
    let node = open_node::<ipc::Service>(config, node_name)?;
    Ok(reclaim_with(&node))
}

/// What [`last_one_out`] found and did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Tidy {
    /// Nodes of the prefix still alive (other processes').
    pub alive: usize,
    /// Dead nodes (SIGKILLed peers) whose resources were reclaimed now.
    pub reclaimed: usize,
    /// Dead nodes that could not be reclaimed.
    pub dead: usize,
    /// Nodes whose state could not be read.
    pub unknown: usize,
    /// Files removed from /dev/shm.
    pub removed: Vec<String>,
    /// Files of the prefix left in /dev/shm.
    pub left: Vec<String>,
    /// Why listing or removing failed, if it did.
    pub error: Option<String>,
}

impl Tidy {
    /// Nodes that keep the prefix's files in use.
    pub fn others(&self) -> usize {
        self.alive + self.dead + self.unknown
    }
}

impl core::fmt::Display for Tidy {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        if let Some(e) = &self.error {
            return write!(f, "not tidied: {e}");
        }
        if self.others() > 0 {
            write!(
                f,
                "{} other node(s) on the prefix ({} alive, {} dead, {} unknown); left {} file(s) to them",
                self.others(),
                self.alive,
                self.dead,
                self.unknown,
                self.left.len()
            )
        } else {
            write!(f, "last on the prefix; removed {:?}", self.removed)?;
            if self.reclaimed > 0 {
                write!(f, " (and reclaimed {} dead node(s))", self.reclaimed)?;
            }
            Ok(())
        }
    }
}

/// Lists the prefix's nodes, reclaiming the dead ones, and, if no other node is
/// left, removes the prefix's remaining files. Call it after this process dropped
/// every port and node of its own.
pub fn last_one_out(config: &Config, names: &ServiceNames) -> Tidy {
    let mut t = Tidy::default();
    let listed = Node::<ipc::Service>::list(config, |state| {
        match state {
            NodeState::Alive(_) => t.alive += 1,
            NodeState::Dead(view) => match view.try_remove_stale_resources() {
                Ok(()) => t.reclaimed += 1,
                Err(_) => t.dead += 1,
            },
            NodeState::Inaccessible(_) | NodeState::Undefined(_) => t.unknown += 1,
        }
        CallbackProgression::Continue
    });
    if let Err(e) = listed {
        // Cannot tell who is there: leave the files alone.
        t.error = Some(format!("listing nodes failed: {e:?}"));
        t.left = transport::shm_files(names);
        return t;
    }
    if t.others() == 0 {
        match transport::remove_shm_files(names) {
            Ok(files) => t.removed = files,
            Err(e) => t.error = Some(format!("removing files failed: {e}")),
        }
    }
    t.left = transport::shm_files(names);
    t
}

/// An alive node of another process on the prefix.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Peer {
    /// Its node name (e.g. `pursuitd-control`); empty when its details are unreadable.
    pub name: String,
    /// Its process id.
    pub pid: u32,
}

/// The alive nodes of other processes under `config`'s prefix (for "who holds this
/// prefix" errors); empty when the nodes cannot be listed.
pub fn alive_peers(config: &Config) -> Vec<Peer> {
    let own = std::process::id();
    let mut peers = Vec::new();
    let _ = Node::<ipc::Service>::list(config, |state| {
        if let NodeState::Alive(view) = state
            && let Ok(pid) = view.id().pid::<ipc::Service>()
            && let Ok(pid) = u32::try_from(pid.value())
            && pid != own
        {
            let name = view
                .details()
                .as_ref()
                .map(|d| d.name().as_str().to_owned())
                .unwrap_or_default();
            peers.push(Peer { name, pid });
        }
        CallbackProgression::Continue
    });
    peers
}
