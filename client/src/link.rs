//! The client's end of the shared-memory contract (`docs/interface.md`): one iceoryx2
//! node under a prefix, latest-value subscribers of `DaemonStatus`, `GroundTruth` and
//! `JointState`, and a `ControlRequest` publisher. Every received message is
//! validated; a refused one is remembered (for error messages), never shown as data.
//!
//! Ports of `ipc::Service` are `!Send`: a [`Link`] lives on the thread that made it.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use iceoryx2::prelude::{Node, ipc};
use pursuit_interface::{
    ControlCommand, ControlRequest, DaemonStatus, GroundTruth, Header, JointState, LatestPublisher,
    LatestSubscriber, ServiceNames, Topic, ValidJointState, ValidationParams, iceoryx2_config,
    open_node, publisher, subscriber,
};
use pursuit_rt::clock::monotonic_ns;

/// Environment variable naming the iceoryx2 config file (overrides the lookup below).
pub const ICEORYX2_CONFIG_ENV: &str = "PURSUIT_ICEORYX2_CONFIG";
/// The iceoryx2 config file used when present, relative to the working directory
/// (the repository root, where every binary is normally started).
pub const ICEORYX2_CONFIG_FILE: &str = "config/iceoryx2.toml";

/// The iceoryx2 config file to load: `$PURSUIT_ICEORYX2_CONFIG` when set, else
/// `config/iceoryx2.toml` when it exists, else none (iceoryx2's defaults).
pub fn iceoryx2_config_file() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os(ICEORYX2_CONFIG_ENV) {
        return Some(PathBuf::from(p));
    }
    let p = Path::new(ICEORYX2_CONFIG_FILE);
    p.is_file().then(|| p.to_path_buf())
}

/// A message and when this client received it (`CLOCK_MONOTONIC` ns).
#[derive(Debug, Clone, Copy)]
pub struct Seen<T> {
    /// The validated message.
    pub message: T,
    /// Receive time, ns.
    pub at_ns: u64,
}

/// Which topics brought something new in one [`Link::poll`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Fresh {
    /// A new valid `DaemonStatus`.
    pub status: bool,
    /// A new valid `GroundTruth`.
    pub truth: bool,
    /// A new valid `JointState`.
    pub joints: bool,
}

/// The node and its ports (dropped before the last-one-out clean-up).
#[derive(Debug)]
struct Ports {
    // Ports before the node: fields drop in order.
    status_sub: LatestSubscriber<ipc::Service, DaemonStatus>,
    truth_sub: LatestSubscriber<ipc::Service, GroundTruth>,
    joints_sub: Option<LatestSubscriber<ipc::Service, JointState>>,
    control_pub: Option<LatestPublisher<ipc::Service, ControlRequest>>,
    node: Node<ipc::Service>,
}

/// The client's ports under one prefix. On drop it closes them and applies the
/// last-one-out policy (`pursuit_interface::cleanup`): a `pursuit status` or `stop`
/// with no daemon running leaves no file in /dev/shm.
#[derive(Debug)]
pub struct Link {
    names: ServiceNames,
    config: iceoryx2::prelude::Config,
    ports: Option<Ports>,
    control_sequence: u64,
    params: ValidationParams,
    /// The newest valid status.
    pub status: Option<Seen<DaemonStatus>>,
    /// The newest valid ground truth.
    pub truth: Option<Seen<GroundTruth>>,
    /// The newest valid joint state.
    pub joints: Option<Seen<ValidJointState>>,
    /// The last refusal, per topic name, for error messages.
    pub last_refusal: Option<String>,
}

impl Link {
    /// Opens a node called `node_name` under `prefix`, with the status and ground-truth
    /// subscribers, and the joint-state subscriber when `with_joints`.
    pub fn open(prefix: &str, node_name: &str, with_joints: bool) -> Result<Self> {
        let names = ServiceNames::new(prefix).context("--prefix")?;
        let file = iceoryx2_config_file();
        let config = iceoryx2_config(&names, file.as_deref())?;
        let node = open_node::<ipc::Service>(&config, node_name)?;
        let status_sub = subscriber(&node, &names)?;
        let truth_sub = subscriber(&node, &names)?;
        let joints_sub = if with_joints {
            Some(subscriber(&node, &names)?)
        } else {
            None
        };
        Ok(Self {
            names,
            config,
            ports: Some(Ports {
                status_sub,
                truth_sub,
                joints_sub,
                control_pub: None,
                node,
            }),
            control_sequence: 0,
            params: ValidationParams::default(),
            status: None,
            truth: None,
            joints: None,
            last_refusal: None,
        })
    }

    fn ports(&mut self) -> &mut Ports {
        self.ports
            .as_mut()
            .expect("the ports live until the link drops")
    }

    /// The service names.
    pub fn names(&self) -> &ServiceNames {
        &self.names
    }

    /// The iceoryx2 config of the prefix.
    pub fn config(&self) -> &iceoryx2::prelude::Config {
        &self.config
    }

    /// The full name of `topic`'s service, e.g. `pursuit/status`.
    pub fn service(&self, topic: Topic) -> &str {
        self.names.get(topic).as_str()
    }

    /// Drains every subscriber, validates what arrived and keeps the newest valid
    /// message of each.
    pub fn poll(&mut self) -> Result<Fresh> {
        let mut fresh = Fresh::default();
        let now = monotonic_ns();
        let ports = self.ports();
        let (status, truth, joints) = (
            ports.status_sub.latest()?,
            ports.truth_sub.latest()?,
            match &ports.joints_sub {
                Some(sub) => sub.latest()?,
                None => None,
            },
        );
        if let Some(r) = status {
            match r.message.validate(now, &self.params) {
                Ok(m) => {
                    self.status = Some(Seen {
                        message: *m,
                        at_ns: now,
                    });
                    fresh.status = true;
                }
                Err(e) => self.last_refusal = Some(format!("status refused: {e}")),
            }
        }
        if let Some(r) = truth {
            match r.message.validate(now, &self.params) {
                Ok(m) => {
                    self.truth = Some(Seen {
                        message: *m,
                        at_ns: now,
                    });
                    fresh.truth = true;
                }
                Err(e) => self.last_refusal = Some(format!("ground truth refused: {e}")),
            }
        }
        if let Some(r) = joints {
            match r.message.validate(now, &self.params, None) {
                Ok(m) => {
                    self.joints = Some(Seen {
                        message: m,
                        at_ns: now,
                    });
                    fresh.joints = true;
                }
                Err(e) => self.last_refusal = Some(format!("joint state refused: {e}")),
            }
        }
        Ok(fresh)
    }

    /// Polls every `step` until a valid status arrives or `timeout` passes; the error
    /// names the service ("no pursuitd status on service pursuit/status within 1 s").
    pub fn wait_status(&mut self, timeout: Duration) -> Result<DaemonStatus> {
        let start = Instant::now();
        loop {
            if self.poll()?.status
                && let Some(s) = &self.status
            {
                return Ok(s.message);
            }
            if start.elapsed() >= timeout {
                let why = self
                    .last_refusal
                    .as_deref()
                    .map(|r| format!(" ({r})"))
                    .unwrap_or_default();
                anyhow::bail!(
                    "no pursuitd status on service {} within {} s{why}: is pursuitd running with --prefix {}?",
                    self.service(Topic::Status),
                    fmt_secs(timeout),
                    self.names.prefix()
                );
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Sends `command` on the control service (publisher created on first use);
    /// returns the number of subscribers (daemons) reached.
    pub fn send_control(&mut self, command: ControlCommand) -> Result<usize> {
        self.control_sequence += 1;
        let request = ControlRequest::new(
            Header::new(std::process::id(), self.control_sequence, monotonic_ns()),
            command,
        );
        let names = self.names.clone();
        let ports = self.ports();
        if ports.control_pub.is_none() {
            ports.control_pub = Some(publisher(&ports.node, &names)?);
        }
        let publ = ports
            .control_pub
            .as_ref()
            .expect("the control publisher was created above");
        Ok(publ.send(&request)?)
    }
}

impl Drop for Link {
    fn drop(&mut self) {
        drop(self.ports.take());
        let _ = pursuit_interface::cleanup::last_one_out(&self.config, &self.names);
    }
}

/// `1`, `0.5`, `2.25`: seconds without trailing zeros.
pub fn fmt_secs(d: Duration) -> String {
    let s = format!("{:.3}", d.as_secs_f64());
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seconds_print_without_trailing_zeros() {
        assert_eq!(fmt_secs(Duration::from_secs(1)), "1");
        assert_eq!(fmt_secs(Duration::from_millis(500)), "0.5");
        assert_eq!(fmt_secs(Duration::from_millis(2250)), "2.25");
    }

    #[test]
    fn shipped_iceoryx2_config_loads_and_keeps_the_defaults_peers_rely_on() {
        // Processes with and without the file must find each other: the file may not
        // move the root path, the directories or the file suffixes.
        let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/iceoryx2.toml");
        let names = ServiceNames::new("cfgtest").expect("valid prefix");
        let loaded = iceoryx2_config(&names, Some(&file)).expect("config/iceoryx2.toml loads");
        let default = iceoryx2_config(&names, None).expect("defaults");
        assert_eq!(loaded.global.root_path(), default.global.root_path());
        assert_eq!(loaded.global.service, default.global.service);
        assert_eq!(loaded.global.node, default.global.node);
        assert_eq!(
            loaded.defaults.publish_subscribe,
            default.defaults.publish_subscribe
        );
        assert_eq!(loaded.global.prefix, default.global.prefix);
        // And the file really is read: a key it sets differently from iceoryx2's
        // default shows up.
        assert_eq!(
            loaded.global.creation_timeout,
            Duration::from_secs(2),
            "creation-timeout from the file"
        );
    }
}
