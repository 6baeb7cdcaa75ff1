//! Tidying the prefix's shared memory at exit.
//!
//! Dropping every port and node removes their files; iceoryx2 0.10 keeps one file
//! per prefix on purpose (`…node.0_10_0.global_mgmt`, see
//! `pursuit_interface::transport::GLOBAL_MGMT_SUFFIX`). After both halves have
//! dropped their nodes, [`tidy`] lists the prefix's nodes: if none is left (alive,
//! dead or unreadable), sim-plant was the last user and removes every remaining file
//! of the prefix (`transport::remove_shm_files`: that one file, plus anything stale).
//! Otherwise it leaves them to whoever is last. The check and the removal are not
//! atomic: a process that creates its first node of the prefix in between could lose
//! the management file; iceoryx2 recreates it for the next node.

use iceoryx2::prelude::{CallbackProgression, Config, Node, NodeState, ipc};
use pursuit_interface::{ServiceNames, transport};

/// What [`tidy`] found and did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Tidy {
    /// Nodes of the prefix still listed (other processes'), by state.
    pub alive: usize,
    /// Dead nodes (SIGKILLed peers) not yet cleaned.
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

impl core::fmt::Display for Tidy {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        if let Some(e) = &self.error {
            return write!(f, "not tidied: {e}");
        }
        let others = self.alive + self.dead + self.unknown;
        if others > 0 {
            write!(
                f,
                "{} other node(s) on the prefix ({} alive, {} dead, {} unknown); left {} file(s) to them",
                others,
                self.alive,
                self.dead,
                self.unknown,
                self.left.len()
            )
        } else {
            write!(f, "last on the prefix; removed {:?}", self.removed)
        }
    }
}

/// Lists the prefix's nodes and, if there are none, removes its remaining files.
pub fn tidy(config: &Config, names: &ServiceNames) -> Tidy {
    let mut t = Tidy::default();
    let listed = Node::<ipc::Service>::list(config, |state| {
        match state {
            NodeState::Alive(_) => t.alive += 1,
            NodeState::Dead(_) => t.dead += 1,
            NodeState::Inaccessible(_) | NodeState::Undefined(_) => t.unknown += 1,
        }
        CallbackProgression::Continue
    });
    if let Err(e) = listed {
        t.error = Some(format!("listing nodes failed: {e:?}"));
        t.left = transport::shm_files(names);
        return t;
    }
    if t.alive + t.dead + t.unknown == 0 {
        match transport::remove_shm_files(names) {
            Ok(files) => t.removed = files,
            Err(e) => t.error = Some(format!("removing files failed: {e}")),
        }
    }
    t.left = transport::shm_files(names);
    t
}
