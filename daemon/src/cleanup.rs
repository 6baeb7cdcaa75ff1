//! Shared-memory hygiene (IPC-NOTES.md): dead iceoryx2 nodes (a peer killed with
//! SIGKILL) are cleaned at start-up and on every peer loss (the status thread calls
//! `Node::try_cleanup_dead_nodes`); on exit, once every node of this process is gone
//! and no other live node uses the prefix, the prefix's remaining files in
//! `/dev/shm` (iceoryx2's per-prefix global management segment, and anything a dead
//! node left) are removed.

use iceoryx2::prelude::*;
use pursuit_interface::{ServiceNames, open_node, transport};

use crate::DaemonError;

/// What [`startup_cleanup`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StartupCleanup {
    /// Dead nodes whose resources were reclaimed.
    pub cleaned: u64,
    /// Dead nodes that could not be reclaimed (no permission, being cleaned).
    pub failed: u64,
}

/// Reclaims the resources of every dead node under `config`'s prefix, through a
/// short-lived node of its own.
pub fn startup_cleanup(config: &Config) -> Result<StartupCleanup, DaemonError> {
    let node = open_node::<ipc::Service>(config, "pursuitd-cleanup")
        .map_err(|e| DaemonError::ipc("start-up cleanup", e))?;
    let c = node.try_cleanup_dead_nodes();
    Ok(StartupCleanup {
        cleaned: c.cleanups,
        failed: c.failed_cleanups,
    })
}

/// Nodes under `config`'s prefix that are not known dead (alive, or of unknown state).
pub fn other_nodes(config: &Config) -> usize {
    let mut n = 0;
    let listed = Node::<ipc::Service>::list(config, |state| {
        match state {
            NodeState::Dead(view) => {
                let _ = view.try_remove_stale_resources();
            }
            _ => n += 1,
        }
        CallbackProgression::Continue
    });
    if listed.is_err() {
        // Cannot tell: assume someone is there and leave the files alone.
        return usize::MAX;
    }
    n
}

/// On exit, after this process dropped all its nodes: when no other node uses the
/// prefix, removes its files from `/dev/shm` and returns their names; else removes
/// nothing (they belong to live peers) and returns an empty list.
pub fn exit_cleanup(config: &Config, names: &ServiceNames) -> std::io::Result<Vec<String>> {
    if other_nodes(config) > 0 {
        return Ok(Vec::new());
    }
    transport::remove_shm_files(names)
}
