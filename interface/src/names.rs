//! Service names under a configurable prefix.

use iceoryx2::prelude::ServiceName;
use iceoryx2::service::service_name::ServiceNameError;

/// The prefix used unless configured otherwise.
pub const DEFAULT_PREFIX: &str = "pursuit";
/// Longest accepted prefix, bytes.
pub const MAX_PREFIX_LEN: usize = 32;

/// One publish-subscribe service of the contract.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Topic {
    /// Plant → daemon, `JointState`.
    JointState,
    /// Daemon → plant, `JointCommand`.
    JointCommand,
    /// Scene → daemon, `Observation`.
    Observation,
    /// Scene → client, `GroundTruth`.
    GroundTruth,
    /// Daemon → client, `DaemonStatus`.
    Status,
    /// Client → daemon, `ControlRequest`.
    Control,
    /// Plant → daemon, `PlantDescription`.
    PlantDescription,
}

impl Topic {
    /// Number of topics.
    pub const COUNT: usize = 7;
    /// Every topic.
    pub const ALL: [Topic; Self::COUNT] = [
        Self::JointState,
        Self::JointCommand,
        Self::Observation,
        Self::GroundTruth,
        Self::Status,
        Self::Control,
        Self::PlantDescription,
    ];

    /// The part after `{prefix}/`.
    pub const fn suffix(self) -> &'static str {
        match self {
            Self::JointState => "joint_state",
            Self::JointCommand => "joint_command",
            Self::Observation => "observation",
            Self::GroundTruth => "ground_truth",
            Self::Status => "status",
            Self::Control => "control",
            Self::PlantDescription => "plant_description",
        }
    }
}

impl core::fmt::Display for Topic {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.suffix())
    }
}

/// Why a prefix was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PrefixError {
    /// The prefix is empty.
    #[error("service prefix is empty")]
    Empty,
    /// The prefix is longer than [`MAX_PREFIX_LEN`].
    #[error("service prefix {prefix:?} has {len} bytes, at most {max} allowed")]
    TooLong {
        /// The prefix.
        prefix: String,
        /// Its length.
        len: usize,
        /// [`MAX_PREFIX_LEN`].
        max: usize,
    },
    /// A character outside `[A-Za-z0-9_-]`, or a first character that is not a letter
    /// or digit.
    #[error(
        "service prefix {prefix:?}: character {ch:?} at byte {position} is not allowed (use A-Z a-z 0-9 _ -, starting with a letter or digit)"
    )]
    InvalidChar {
        /// The prefix.
        prefix: String,
        /// The character.
        ch: char,
        /// Its byte offset.
        position: usize,
    },
    /// iceoryx2 refused the resulting service name.
    #[error("service name {name:?}: {source}")]
    ServiceName {
        /// The full name.
        name: String,
        /// iceoryx2's error.
        source: ServiceNameError,
    },
}

/// The iceoryx2 service names of every [`Topic`] under one prefix: `{prefix}/{topic}`.
///
/// The prefix also isolates shared memory: [`crate::transport::iceoryx2_config`] sets
/// iceoryx2's `global.prefix` to `{prefix}_`, so two prefixes never share a file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServiceNames {
    prefix: String,
    names: [ServiceName; Topic::COUNT],
}

impl ServiceNames {
    /// Names under `prefix`: 1 to [`MAX_PREFIX_LEN`] bytes of `[A-Za-z0-9_-]`,
    /// starting with a letter or digit.
    pub fn new(prefix: &str) -> Result<Self, PrefixError> {
        if prefix.is_empty() {
            return Err(PrefixError::Empty);
        }
        if prefix.len() > MAX_PREFIX_LEN {
            return Err(PrefixError::TooLong {
                prefix: prefix.to_owned(),
                len: prefix.len(),
                max: MAX_PREFIX_LEN,
            });
        }
        for (position, ch) in prefix.char_indices() {
            let ok = ch.is_ascii_alphanumeric() || (position > 0 && (ch == '_' || ch == '-'));
            if !ok {
                return Err(PrefixError::InvalidChar {
                    prefix: prefix.to_owned(),
                    ch,
                    position,
                });
            }
        }
        let make = |t: Topic| {
            let name = format!("{prefix}/{}", t.suffix());
            ServiceName::new(&name).map_err(|source| PrefixError::ServiceName { name, source })
        };
        Ok(Self {
            prefix: prefix.to_owned(),
            names: [
                make(Topic::JointState)?,
                make(Topic::JointCommand)?,
                make(Topic::Observation)?,
                make(Topic::GroundTruth)?,
                make(Topic::Status)?,
                make(Topic::Control)?,
                make(Topic::PlantDescription)?,
            ],
        })
    }

    /// The prefix.
    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    /// The service name of `topic`.
    pub fn get(&self, topic: Topic) -> &ServiceName {
        &self.names[topic as usize]
    }

    /// iceoryx2's `global.prefix` for this prefix: `{prefix}_`.
    pub fn iceoryx2_prefix(&self) -> String {
        format!("{}_", self.prefix)
    }
}

impl Default for ServiceNames {
    /// Names under [`DEFAULT_PREFIX`].
    fn default() -> Self {
        Self::new(DEFAULT_PREFIX).expect("the default prefix is valid")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_names() {
        let n = ServiceNames::default();
        assert_eq!(n.get(Topic::JointState).as_str(), "pursuit/joint_state");
        assert_eq!(n.get(Topic::JointCommand).as_str(), "pursuit/joint_command");
        assert_eq!(n.get(Topic::Observation).as_str(), "pursuit/observation");
        assert_eq!(n.get(Topic::GroundTruth).as_str(), "pursuit/ground_truth");
        assert_eq!(n.get(Topic::Status).as_str(), "pursuit/status");
        assert_eq!(n.get(Topic::Control).as_str(), "pursuit/control");
        assert_eq!(
            n.get(Topic::PlantDescription).as_str(),
            "pursuit/plant_description"
        );
        assert_eq!(n.iceoryx2_prefix(), "pursuit_");
        for (i, t) in Topic::ALL.iter().enumerate() {
            assert_eq!(*t as usize, i);
        }
    }

    #[test]
    fn prefix_rules() {
        assert!(ServiceNames::new("test-1_a").is_ok());
        assert!(ServiceNames::new("9lives").is_ok());
        assert_eq!(ServiceNames::new(""), Err(PrefixError::Empty));
        assert!(matches!(
            ServiceNames::new(&"a".repeat(MAX_PREFIX_LEN + 1)),
            Err(PrefixError::TooLong { len: 33, .. })
        ));
        assert!(ServiceNames::new(&"a".repeat(MAX_PREFIX_LEN)).is_ok());
        for (bad, ch, position) in [
            ("a/b", '/', 1),
            ("_a", '_', 0),
            ("-a", '-', 0),
            ("a b", ' ', 1),
            ("aé", 'é', 1),
            ("a.b", '.', 1),
        ] {
            match ServiceNames::new(bad) {
                Err(PrefixError::InvalidChar {
                    ch: c, position: p, ..
                }) => assert_eq!((c, p), (ch, position), "{bad}"),
                other => panic!("{bad}: {other:?}"),
            }
        }
    }
}
