//! Opening nodes, services and latest-value ports with the contract's settings.
//!
//! Quality of service for every topic (docs/architecture.md, "Shared memory and iceoryx2"): `history_size(1)` (a late
//! subscriber gets the last sample), `enable_safe_overflow(true)` (a new sample
//! replaces the oldest unread one; a publisher never blocks), subscriber
//! `buffer_size(1)`. Readers drain `receive()` and keep the last sample
//! ([`LatestSubscriber::latest`]). A service is created with room for
//! [`service_buffer_size`] samples per subscriber, so that an observer that must
//! see every sample (`pursuit record`) can buffer between its polls; latest-value
//! readers still ask for one. Opening does not require that room: a service another
//! participant created with less (interface version 1 said 1) still opens. Nodes are built with
//! `SignalHandlingMode::Disabled`, so iceoryx2 never replaces the application's
//! Ctrl-C handling.
//!
//! Ports of `ipc::Service` are `!Send`: create them on the thread that uses them.

use std::path::{Path, PathBuf};

use iceoryx2::config::ConfigCreationError;
use iceoryx2::node::NodeCreationFailure;
use iceoryx2::port::publisher::{Publisher, PublisherCreateError};
use iceoryx2::port::subscriber::{Subscriber, SubscriberCreateError};
use iceoryx2::port::{ReceiveError, SendError};
use iceoryx2::prelude::*;
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenOrCreateError;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;

use crate::Message;
use crate::names::{ServiceNames, Topic};

/// History a late subscriber receives, samples.
pub const HISTORY_SIZE: usize = 1;
/// Samples a latest-value subscriber buffers; with safe overflow the newest replaces
/// the oldest.
pub const SUBSCRIBER_BUFFER_SIZE: usize = 1;
/// Attempts of [`open_service`] when the service appears or goes between its open and
/// its create (another process creating or removing it at the same moment).
pub const OPEN_OR_CREATE_ATTEMPTS: usize = 100;

/// Samples per subscriber that a service of `topic` is created with
/// (`subscriber_max_buffer_size`): a quarter of a second of the 1 kHz topics, over a
/// second of the 50 Hz ones. Latest-value readers use 1 of them; a recorder uses all,
/// so that nothing is lost while it writes a chunk or the machine stalls. The memory
/// is per publisher: `8 subscribers x (this + 2) x message size` (1.1 MB for
/// `joint_state`).
pub const fn service_buffer_size(topic: Topic) -> usize {
    match topic {
        Topic::JointState | Topic::JointCommand => 256,
        Topic::Observation | Topic::GroundTruth => 64,
        Topic::Status => 32,
        Topic::Control => 8,
        Topic::PlantDescription => 8,
    }
}

/// A failure to set up or use the shared-memory contract. Every variant names what it
/// was about (file, node, service or topic) and carries iceoryx2's error.
#[derive(Debug, thiserror::Error)]
pub enum InterfaceError {
    /// The iceoryx2 config file could not be loaded.
    #[error("iceoryx2 config {path}: {source}")]
    ConfigFile {
        /// The file.
        path: PathBuf,
        /// iceoryx2's error.
        source: ConfigCreationError,
    },
    /// A path or name is not acceptable to iceoryx2 (too long, bad characters, not
    /// UTF-8).
    #[error("{what} {value:?} is not valid for iceoryx2: {reason}")]
    InvalidName {
        /// What it is ("config file path", "node name", "iceoryx2 prefix").
        what: &'static str,
        /// The value.
        value: String,
        /// Why.
        reason: String,
    },
    /// The prefix's iceoryx2 management file in /dev/shm is not safe to use: another
    /// user owns it, or it is empty (truncated), which would make node creation wait
    /// forever. Checked before every node is created.
    #[error(
        "iceoryx2 management file {} of prefix {prefix:?} {problem} (owner uid {owner_uid}{}, {size} bytes); this process runs as uid {own_uid}. {}",
        path.display(),
        owner_name.as_deref().map(|n| format!(" ({n})")).unwrap_or_default(),
        advice(problem, path)
    )]
    ManagementFile {
        /// The file.
        path: PathBuf,
        /// The iceoryx2 prefix (`{prefix}_`).
        prefix: String,
        /// What is wrong ("is owned by another user", "is empty (truncated)").
        problem: &'static str,
        /// Owner of the file.
        owner_uid: u32,
        /// The owner's user name, when known.
        owner_name: Option<String>,
        /// Size of the file, bytes.
        size: u64,
        /// This process's effective uid.
        own_uid: u32,
    },
    /// The node could not be created.
    #[error("node {name:?} (iceoryx2 root path {root}): {source}")]
    Node {
        /// Node name.
        name: String,
        /// iceoryx2's root path, where node and service descriptions live.
        root: String,
        /// iceoryx2's error.
        source: NodeCreationFailure,
    },
    /// The service could not be opened or created (for instance `IncompatibleTypes`
    /// when a peer's message type name, size or alignment differs).
    #[error("service {service:?}: {source}")]
    Service {
        /// Full service name.
        service: String,
        /// iceoryx2's error.
        source: PublishSubscribeOpenOrCreateError,
    },
    /// The publisher could not be created.
    #[error("publisher on {service:?}: {source}")]
    Publisher {
        /// Full service name.
        service: String,
        /// iceoryx2's error.
        source: PublisherCreateError,
    },
    /// The subscriber could not be created.
    #[error("subscriber on {service:?}: {source}")]
    Subscriber {
        /// Full service name.
        service: String,
        /// iceoryx2's error.
        source: SubscriberCreateError,
    },
    /// Sending failed. Carries the topic, not the full name, so the per-tick path
    /// allocates nothing even on error.
    #[error("send on {topic}: {source}")]
    Send {
        /// The topic.
        topic: Topic,
        /// iceoryx2's error.
        source: SendError,
    },
    /// Receiving failed.
    #[error("receive on {topic}: {source}")]
    Receive {
        /// The topic.
        topic: Topic,
        /// iceoryx2's error.
        source: ReceiveError,
    },
}

fn invalid(what: &'static str, value: &str, reason: impl core::fmt::Debug) -> InterfaceError {
    InterfaceError::InvalidName {
        what,
        value: value.to_owned(),
        reason: format!("{reason:?}"),
    }
}

/// The iceoryx2 configuration for `names`: loaded from `file` (normally
/// `config/iceoryx2.toml`) when given, iceoryx2's defaults otherwise, and in both
/// cases `global.prefix` set to `{prefix}_` so that each prefix has its own shared
/// memory. Passing the result to [`open_node`] also silences iceoryx2's "no config
/// file was loaded" warning.
pub fn iceoryx2_config(
    names: &ServiceNames,
    file: Option<&Path>,
) -> Result<Config, InterfaceError> {
    let mut config = match file {
        None => Config::default(),
        Some(path) => {
            let text = path
                .to_str()
                .ok_or_else(|| invalid("config file path", &path.to_string_lossy(), "not UTF-8"))?;
            let fp =
                FilePath::new(text.as_bytes()).map_err(|e| invalid("config file path", text, e))?;
            Config::from_file(&fp).map_err(|source| InterfaceError::ConfigFile {
                path: path.to_path_buf(),
                source,
            })?
        }
    };
    let prefix = names.iceoryx2_prefix();
    config.global.prefix =
        FileName::new(prefix.as_bytes()).map_err(|e| invalid("iceoryx2 prefix", &prefix, e))?;
    Ok(config)
}

/// How long a process waits for its iceoryx2 node at most. Past it, the
/// [`open_node`] watchdog ends the process with an error naming the prefix's
/// management file: iceoryx2 0.10 retries a damaged one forever.
pub const NODE_CREATION_LIMIT: std::time::Duration = std::time::Duration::from_secs(2);

/// How long an empty management file may stay empty before it counts as truncated
/// (a peer creating it at the same moment fills it within microseconds).
const EMPTY_GRACE: std::time::Duration = std::time::Duration::from_millis(200);

/// The prefix's iceoryx2 management files in /dev/shm (`{prefix}…global_mgmt`; one
/// per prefix and iceoryx2 version, created world-writable by iceoryx2 0.10).
pub fn management_files(config: &Config) -> Vec<PathBuf> {
    let prefix = config.global.prefix.to_string();
    let Ok(dir) = std::fs::read_dir("/dev/shm") else {
        return Vec::new();
    };
    dir.filter_map(Result::ok)
        .filter(|e| {
            let n = e.file_name();
            let n = n.to_string_lossy();
            n.starts_with(&prefix) && n.ends_with(GLOBAL_MGMT_SUFFIX)
        })
        .map(|e| e.path())
        .collect()
}

/// [`InterfaceError::ManagementFile`]'s "is owned by another user".
pub const OWNED_BY_ANOTHER_USER: &str = "is owned by another user";

/// What to do about a refused management file.
fn advice(problem: &str, path: &Path) -> String {
    let fix = format!(
        "stop every Pursuit process of the prefix, remove the file (`rm {}`), and deploy so that no other user can write it (README, \"Threat model\")",
        path.display()
    );
    if problem == OWNED_BY_ANOTHER_USER {
        format!(
            "Run every Pursuit process of the prefix as the file's owner; if that user is not Pursuit's, someone else created the file: {fix}"
        )
    } else {
        format!("Nothing can start on this prefix until it is fixed: {fix}")
    }
}

fn user_name(uid: u32) -> Option<String> {
    nix::unistd::User::from_uid(nix::unistd::Uid::from_raw(uid))
        .ok()
        .flatten()
        .map(|u| u.name)
}

/// Refuses a management file of `config`'s prefix that another user owns or that
/// is empty (see [`InterfaceError::ManagementFile`]).
pub fn check_management_files(config: &Config) -> Result<(), InterfaceError> {
    use std::os::unix::fs::MetadataExt;
    let own_uid = nix::unistd::geteuid().as_raw();
    for path in management_files(config) {
        let mut meta = match std::fs::symlink_metadata(&path) {
            Ok(m) => m,
            Err(_) => continue, // removed meanwhile: iceoryx2 creates a new one
        };
        let started = std::time::Instant::now();
        while meta.len() == 0 && meta.uid() == own_uid && started.elapsed() < EMPTY_GRACE {
            std::thread::sleep(std::time::Duration::from_millis(10));
            match std::fs::symlink_metadata(&path) {
                Ok(m) => meta = m,
                Err(_) => break,
            }
        }
        let problem = if meta.uid() != own_uid {
            OWNED_BY_ANOTHER_USER
        } else if !meta.file_type().is_file() {
            "is not a regular file"
        } else if meta.len() == 0 {
            "is empty (truncated)"
        } else {
            continue;
        };
        return Err(InterfaceError::ManagementFile {
            path,
            prefix: config.global.prefix.to_string(),
            problem,
            owner_uid: meta.uid(),
            owner_name: user_name(meta.uid()),
            size: meta.len(),
            own_uid,
        });
    }
    Ok(())
}

/// Ends the process if the node creation it guards takes longer than
/// [`NODE_CREATION_LIMIT`]: a damaged management file that appeared after the check
/// (or a damage the check does not recognise) must not hang the process.
struct CreationWatchdog {
    done: std::sync::mpsc::Sender<()>,
}

impl CreationWatchdog {
    fn start(config: &Config, name: &str) -> Self {
        let (done, rx) = std::sync::mpsc::channel::<()>();
        let (prefix, name) = (config.global.prefix.to_string(), name.to_owned());
        let files = management_files(config);
        let _ = std::thread::Builder::new()
            .name("iox2-node-watchdog".into())
            .spawn(move || {
                if let Err(std::sync::mpsc::RecvTimeoutError::Timeout) =
                    rx.recv_timeout(NODE_CREATION_LIMIT)
                {
                    let listed: Vec<String> = files
                        .iter()
                        .map(|p| {
                            use std::os::unix::fs::MetadataExt;
                            match std::fs::symlink_metadata(p) {
                                Ok(m) => format!(
                                    "{} (owner uid {}{}, {} bytes)",
                                    p.display(),
                                    m.uid(),
                                    user_name(m.uid())
                                        .map(|n| format!(" ({n})"))
                                        .unwrap_or_default(),
                                    m.len()
                                ),
                                Err(_) => p.display().to_string(),
                            }
                        })
                        .collect();
                    // Straight to the stderr stream, not `eprintln!`: a test harness
                    // captures that, and the process ends before it prints it.
                    use std::io::Write;
                    let _ = writeln!(
                        std::io::stderr(),
                        "error: iceoryx2 node {name:?} of prefix {prefix:?} not created within {} s: the prefix's management file in /dev/shm ({}) is probably damaged by another process. Stop every Pursuit process of the prefix, remove the file, and deploy so that no other user can write it (README, \"Threat model\")",
                        NODE_CREATION_LIMIT.as_secs(),
                        if listed.is_empty() {
                            format!("/dev/shm/{prefix}*{GLOBAL_MGMT_SUFFIX}")
                        } else {
                            listed.join(", ")
                        }
                    );
                    std::process::exit(2);
                }
            });
        Self { done }
    }
}

impl Drop for CreationWatchdog {
    fn drop(&mut self) {
        let _ = self.done.send(());
    }
}

/// A node named `name` with `config` and `SignalHandlingMode::Disabled`.
///
/// Bounded (issue 12): the prefix's management file is checked first
/// ([`check_management_files`]), and a creation that still takes longer than
/// [`NODE_CREATION_LIMIT`] ends the process with an error naming the file.
pub fn open_node<S: Service>(config: &Config, name: &str) -> Result<Node<S>, InterfaceError> {
    let node_name = NodeName::new(name).map_err(|e| invalid("node name", name, e))?;
    check_management_files(config)?;
    let _watchdog = CreationWatchdog::start(config, name);
    NodeBuilder::new()
        .name(&node_name)
        .config(config)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<S>()
        .map_err(|source| InterfaceError::Node {
            name: name.to_owned(),
            root: config.global.root_path().to_string(),
            source,
        })
}

/// Opens the service of `T::TOPIC`, or creates it with the contract's settings and
/// [`service_buffer_size`] samples per subscriber.
///
/// Opening checks the type, the history and the overflow setting, not the buffer
/// room, which iceoryx2 can only check as a minimum: asking for 256 would refuse a
/// service a plant created with 1. Hence open first, then create, retried (at most
/// [`OPEN_OR_CREATE_ATTEMPTS`] times, 1 ms apart) while another process creates or
/// removes the same service in between.
pub fn open_service<S: Service, T: Message>(
    node: &Node<S>,
    names: &ServiceNames,
) -> Result<PortFactory<S, T, ()>, InterfaceError> {
    use iceoryx2::service::builder::publish_subscribe::{
        PublishSubscribeCreateError as Create, PublishSubscribeOpenError as Open,
    };
    let name = names.get(T::TOPIC);
    let err = |source| InterfaceError::Service {
        service: name.as_str().to_owned(),
        source,
    };
    let builder = || {
        node.service_builder(name)
            .publish_subscribe::<T>()
            .history_size(HISTORY_SIZE)
            .enable_safe_overflow(true)
    };
    let mut last = PublishSubscribeOpenOrCreateError::SystemInFlux;
    for attempt in 0..OPEN_OR_CREATE_ATTEMPTS {
        if attempt > 0 {
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        match builder().open() {
            Ok(service) => return Ok(service),
            Err(Open::DoesNotExist) => {}
            Err(e @ (Open::HangsInCreation | Open::IsMarkedForDestruction)) => {
                last = e.into();
                continue;
            }
            Err(e) => return Err(err(e.into())),
        }
        match builder()
            .subscriber_max_buffer_size(service_buffer_size(T::TOPIC))
            .create()
        {
            Ok(service) => return Ok(service),
            Err(e @ (Create::AlreadyExists | Create::IsBeingCreatedByAnotherInstance)) => {
                last = e.into();
            }
            Err(e) => return Err(err(e.into())),
        }
    }
    Err(err(last))
}

/// A publisher of one message type.
#[derive(Debug)]
pub struct LatestPublisher<S: Service, T: Message> {
    publisher: Publisher<S, T, ()>,
}

impl<S: Service, T: Message> LatestPublisher<S, T> {
    /// Copies `message` into shared memory and delivers it; returns the number of
    /// subscribers reached. Allocation-free.
    pub fn send(&self, message: &T) -> Result<usize, InterfaceError> {
        self.publisher
            .send_copy(*message)
            .map_err(|source| InterfaceError::Send {
                topic: T::TOPIC,
                source,
            })
    }

    /// The underlying iceoryx2 publisher (for `loan_uninit` and friends).
    pub fn inner(&self) -> &Publisher<S, T, ()> {
        &self.publisher
    }
}

/// A publisher on `T::TOPIC`, opening or creating the service.
pub fn publisher<S: Service, T: Message>(
    node: &Node<S>,
    names: &ServiceNames,
) -> Result<LatestPublisher<S, T>, InterfaceError> {
    let service = open_service::<S, T>(node, names)?;
    let publisher =
        service
            .publisher_builder()
            .create()
            .map_err(|source| InterfaceError::Publisher {
                service: names.get(T::TOPIC).as_str().to_owned(),
                source,
            })?;
    Ok(LatestPublisher { publisher })
}

/// The newest sample of a drain, copied out of shared memory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Received<T> {
    /// The newest message.
    pub message: T,
    /// Older samples drained and dropped in the same call (0 when the reader keeps up).
    pub superseded: usize,
}

/// A latest-value subscriber of one message type.
#[derive(Debug)]
pub struct LatestSubscriber<S: Service, T: Message> {
    subscriber: Subscriber<S, T, ()>,
}

impl<S: Service, T: Message> LatestSubscriber<S, T> {
    /// Drains every pending sample and returns a copy of the newest, or `None` when
    /// nothing new arrived. Never blocks, allocation-free. The message is not yet
    /// validated.
    pub fn latest(&self) -> Result<Option<Received<T>>, InterfaceError> {
        let mut newest: Option<Received<T>> = None;
        loop {
            match self.subscriber.receive() {
                Ok(Some(sample)) => {
                    newest = Some(Received {
                        message: *sample.payload(),
                        superseded: newest.map_or(0, |r| r.superseded + 1),
                    });
                }
                Ok(None) => return Ok(newest),
                Err(source) => {
                    return Err(InterfaceError::Receive {
                        topic: T::TOPIC,
                        source,
                    });
                }
            }
        }
    }

    /// Drains every pending sample and calls `f` on a copy of each, in arrival order;
    /// returns how many there were. Never blocks, allocation-free. Use it instead of
    /// [`latest`](Self::latest) when a service may have more than one publisher: each
    /// publisher has its own slot, and keeping only the newest sample of the drain
    /// would let one publisher's (possibly invalid) sample hide another's valid one.
    /// Validate each; keep the newest valid one.
    pub fn for_each_new(&self, mut f: impl FnMut(&T)) -> Result<usize, InterfaceError> {
        let mut n = 0;
        loop {
            match self.subscriber.receive() {
                Ok(Some(sample)) => {
                    n += 1;
                    let message = *sample.payload();
                    drop(sample);
                    f(&message);
                }
                Ok(None) => return Ok(n),
                Err(source) => {
                    return Err(InterfaceError::Receive {
                        topic: T::TOPIC,
                        source,
                    });
                }
            }
        }
    }

    /// The underlying iceoryx2 subscriber.
    pub fn inner(&self) -> &Subscriber<S, T, ()> {
        &self.subscriber
    }
}

/// A latest-value subscriber on `T::TOPIC`, opening or creating the service.
pub fn subscriber<S: Service, T: Message>(
    node: &Node<S>,
    names: &ServiceNames,
) -> Result<LatestSubscriber<S, T>, InterfaceError> {
    let service = open_service::<S, T>(node, names)?;
    let subscriber = service
        .subscriber_builder()
        .buffer_size(SUBSCRIBER_BUFFER_SIZE)
        .create()
        .map_err(|source| InterfaceError::Subscriber {
            service: names.get(T::TOPIC).as_str().to_owned(),
            source,
        })?;
    Ok(LatestSubscriber { subscriber })
}

/// Suffix of the one file iceoryx2 0.10 keeps per `global.prefix` after every node is
/// gone: the persistent "global management segment" (a node counter), named
/// `/dev/shm/{iceoryx2 prefix}{hash}_node.{major}_{minor}_{patch}.global_mgmt`.
pub const GLOBAL_MGMT_SUFFIX: &str = ".global_mgmt";

/// The names of the files in `/dev/shm` that belong to `names`' iceoryx2 prefix.
/// An empty list when `/dev/shm` cannot be read (not Linux).
pub fn shm_files(names: &ServiceNames) -> Vec<String> {
    let prefix = names.iceoryx2_prefix();
    let Ok(dir) = std::fs::read_dir("/dev/shm") else {
        return Vec::new();
    };
    dir.filter_map(Result::ok)
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(&prefix))
        .collect()
}

/// Removes every `/dev/shm` file of `names`' iceoryx2 prefix and returns their names.
///
/// For tests and for tidying up after a crash: only call it when no process uses this
/// prefix any more, since it pulls shared memory from under live ports. A normal
/// shutdown (every port and node dropped) leaves only the global management segment
/// (see [`GLOBAL_MGMT_SUFFIX`]); a SIGKILLed process leaves its services too, which
/// `Node::try_cleanup_dead_nodes` reclaims while the prefix is still in use.
pub fn remove_shm_files(names: &ServiceNames) -> std::io::Result<Vec<String>> {
    let files = shm_files(names);
    for f in &files {
        match std::fs::remove_file(Path::new("/dev/shm").join(f)) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(e),
        }
    }
    Ok(files)
}
