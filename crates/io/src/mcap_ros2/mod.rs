//! Robot joint recordings in MCAP, laid out the way a ROS 2 robot records them with rosbag2.
//!
//! Owns the `ros2` MCAP profile for two topics: `/joint_states` (`sensor_msgs/msg/JointState`)
//! and `/ball_pose` (`geometry_msgs/msg/PoseStamped`), both CDR-encoded (XCDR1, through serde
//! structs and the `re_cdr` codec), plus `ilirl.*` metadata records describing the episodes.
//! Writing is deterministic: the same input gives byte-identical files. Reading also accepts a
//! user's own ROS 2 recording: any topic carrying `sensor_msgs/msg/JointState` in CDR (chosen
//! by name or by the joints it carries, [`ReadOptions`]), joints matched by name, messages
//! carrying subsets of the joints merged by stamp.
//!
//! Uses only the `mcap`, `re_cdr` and `crc32fast` crates (and `zstd` and `lz4`, the ones `mcap`
//! decompresses with) and `crate::atomic`; must not import the core, models or pipelines.
//! Submodules: `msgs` (schemas, QoS, the CDR messages), `write`, `read`, and `chunks` (damaged
//! chunks refused before `mcap`'s reader sees them).

use std::fmt;
use std::path::PathBuf;

use thiserror::Error;

mod chunks;
mod msgs;
mod read;
mod write;

pub use chunks::ChunkProblem;
pub use msgs::{joint_state_schema, offered_qos_profiles, pose_stamped_schema};
pub use read::{decode, decode_with, read_file, read_file_with};
pub use write::{encode, write_file};

/// Largest |position| read as a joint position (rad or m): 16 turns of a revolute joint, far
/// past any real joint's range and far below the values a damaged file holds.
pub const MAX_ABS_POSITION: f64 = 100.0;
/// Topic of the joint states we write and prefer when reading.
pub const JOINT_STATE_TOPIC: &str = "/joint_states";
/// Topic of the ball poses we write and read.
pub const BALL_POSE_TOPIC: &str = "/ball_pose";
/// Schema name of `sensor_msgs/msg/JointState`.
pub const JOINT_STATE_SCHEMA: &str = "sensor_msgs/msg/JointState";
/// Schema name of `geometry_msgs/msg/PoseStamped`.
pub const POSE_STAMPED_SCHEMA: &str = "geometry_msgs/msg/PoseStamped";
/// Schema encoding of the message definitions (`.msg` text with dependency blocks).
pub const SCHEMA_ENCODING: &str = "ros2msg";
/// Message encoding of every channel we write and read.
pub const MESSAGE_ENCODING: &str = "cdr";
/// MCAP header profile.
pub const PROFILE: &str = "ros2";
/// Name of the metadata record describing the whole recording.
pub const RECORDING_METADATA: &str = "ilirl.recording";
/// Prefix of the per-episode metadata records, followed by the episode id.
pub const EPISODE_METADATA_PREFIX: &str = "ilirl.episode.";

// ------------------------------------------------------------------------------------------
// Data types
// ------------------------------------------------------------------------------------------

/// One `sensor_msgs/msg/JointState` sample.
#[derive(Debug, Clone, PartialEq)]
pub struct JointSample {
    /// Header stamp (nanoseconds); we also use it as the MCAP log and publish time.
    pub stamp_ns: u64,
    /// Joint positions (rad or m), one per joint name, in the recording's joint order.
    pub position: Vec<f64>,
    /// Joint velocities (rad/s or m/s): one per joint, or empty when not recorded.
    pub velocity: Vec<f64>,
    /// Joint efforts (N m or N): one per joint, or empty when not recorded.
    pub effort: Vec<f64>,
}

/// One `geometry_msgs/msg/PoseStamped` sample of the ball.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseSample {
    /// Header stamp (nanoseconds); also the MCAP log and publish time.
    pub stamp_ns: u64,
    /// Position (m) in the recording's frame.
    pub position: [f64; 3],
    /// Orientation quaternion, x y z w.
    pub orientation_xyzw: [f64; 4],
}

/// Whether an episode was an exploration by the learner or a teacher's demonstration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum EpisodeKind {
    /// The learner explored on its own.
    Exploration,
    /// A teacher demonstrated.
    Demonstration,
}

impl EpisodeKind {
    /// The name stored in metadata: `"exploration"` or `"demonstration"`.
    pub fn as_str(self) -> &'static str {
        match self {
            EpisodeKind::Exploration => "exploration",
            EpisodeKind::Demonstration => "demonstration",
        }
    }

    /// Parse the name written by [`EpisodeKind::as_str`]; `None` for anything else.
    pub fn parse(text: &str) -> Option<EpisodeKind> {
        match text {
            "exploration" => Some(EpisodeKind::Exploration),
            "demonstration" => Some(EpisodeKind::Demonstration),
            _ => None,
        }
    }
}

impl fmt::Display for EpisodeKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// What is known about one episode, stored as the metadata record `ilirl.episode.<id>`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EpisodeMeta {
    /// Episode id, unique within a recording.
    pub id: u32,
    /// Exploration or demonstration.
    pub kind: EpisodeKind,
    /// Whether the ball ended in the cup.
    pub ball_in_cup: bool,
    /// First stamp of the episode (nanoseconds, inclusive).
    pub start_ns: u64,
    /// Last stamp of the episode (nanoseconds, inclusive); at least `start_ns`.
    pub end_ns: u64,
}

/// One episode to write: its metadata and its samples, all stamped within
/// `[meta.start_ns, meta.end_ns]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Episode {
    /// The episode's metadata.
    pub meta: EpisodeMeta,
    /// Joint samples, in any order (the file orders messages by stamp).
    pub joints: Vec<JointSample>,
    /// Ball poses, possibly none.
    pub ball: Vec<PoseSample>,
}

/// What describes a whole recording.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecordingInfo<'a> {
    /// Joint names, in the order of every sample's vectors; non-empty, unique, without commas or
    /// NUL characters.
    pub joint_names: &'a [&'a str],
    /// `header.frame_id` of every message, e.g. `"panda_link0"`.
    pub frame_id: &'a str,
    /// The run's seed, stored in the `ilirl.recording` metadata.
    pub seed: u64,
    /// What produced the recording (e.g. `"ilirl sim 0.1.0"`), stored in metadata.
    pub generator: &'a str,
}

/// Default of [`ReadOptions::merge_tolerance_ns`]: 5 ms, half a period of a 100 Hz driver.
pub const MERGE_TOLERANCE_NS: u64 = 5_000_000;

/// How to read a user's recording.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReadOptions {
    /// The joint-state topic; `None` chooses it (see [`decode_with`]).
    pub topic: Option<String>,
    /// Messages naming subsets of the joints are merged into one sample when every joint was
    /// seen within this span (nanoseconds); default [`MERGE_TOLERANCE_NS`].
    pub merge_tolerance_ns: u64,
}

impl Default for ReadOptions {
    fn default() -> Self {
        Self {
            topic: None,
            merge_tolerance_ns: MERGE_TOLERANCE_NS,
        }
    }
}

/// A decoded joint recording.
#[derive(Debug, Clone, PartialEq)]
pub struct JointRecording {
    /// The requested joint names, in the order of every sample's vectors.
    pub joint_names: Vec<String>,
    /// The joint-state topic read.
    pub topic: String,
    /// Joint samples sorted by MCAP log time, vectors reordered to `joint_names`.
    pub samples: Vec<JointSample>,
    /// For each sample, the index (on its topic, in log-time order from 0) of the message that
    /// completed it.
    pub message_index: Vec<usize>,
    /// Episodes sorted by id.
    pub episodes: Vec<EpisodeMeta>,
    /// Whether `episodes` came from `ilirl.episode.*` metadata (otherwise it is the one
    /// episode spanning the recording).
    pub episodes_from_metadata: bool,
    /// Ball poses from `/ball_pose` sorted by log time; empty when the topic is absent.
    pub ball: Vec<PoseSample>,
}

// ------------------------------------------------------------------------------------------
// Errors
// ------------------------------------------------------------------------------------------

/// Everything that can go wrong encoding or decoding a joint recording.
///
/// Messages are self-contained (they include the underlying `mcap` error text), so no
/// `source()` chain is exposed.
#[derive(Debug, Error)]
pub enum McapError {
    /// The bytes are not a readable MCAP file.
    #[error("not a valid MCAP file, or a corrupt one: {cause}")]
    Corrupt {
        /// The `mcap` crate's error.
        cause: mcap::McapError,
    },
    /// A chunk's declared sizes or compressed data do not hold together (checked before the
    /// `mcap` reader sees the chunk, see `chunks`).
    #[error("not a valid MCAP file, or a corrupt one: chunk {index} (at byte {offset}): {problem}")]
    BadChunk {
        /// Index of the chunk among the file's chunks, from 0.
        index: usize,
        /// Byte offset of the chunk record in the file.
        offset: u64,
        /// What is wrong.
        problem: ChunkProblem,
    },
    /// The `mcap` writer failed.
    #[error("writing MCAP failed: {cause}")]
    Write {
        /// The `mcap` crate's error.
        cause: mcap::McapError,
    },
    /// No channel carries `sensor_msgs/msg/JointState` in CDR.
    #[error(
        "no channel with schema `sensor_msgs/msg/JointState` and message encoding `cdr`; \
         channels found: {}",
        list_or_none(.channels)
    )]
    NoJointStateChannel {
        /// Every channel found, as `topic (schema, encoding)`.
        channels: Vec<String>,
    },
    /// `--topic` names no JointState topic of the file.
    #[error(
        "topic {topic} is not a `sensor_msgs/msg/JointState` topic of this file; its JointState \
         topics: {}",
        list_or_none(.joint_topics)
    )]
    TopicNotFound {
        /// The topic asked for.
        topic: String,
        /// The file's JointState topics.
        joint_topics: Vec<String>,
    },
    /// No `/joint_states`, and not exactly one JointState topic names every arm joint.
    #[error(
        "no /joint_states topic, and {covering} of the JointState topics name every arm joint, \
         so which one holds the arm is unclear; choose one with --topic (or map the joint names \
         with --joints). JointState topics found: {}",
        list_or_none(.joint_topics)
    )]
    AmbiguousTopic {
        /// How many topics name every requested joint (0 or more than 1).
        covering: usize,
        /// Each JointState topic with the joints its messages name.
        joint_topics: Vec<String>,
    },
    /// The joint-state topic has no messages.
    #[error("topic {topic} has no messages: the recording holds no joint samples")]
    NoSamples {
        /// The joint-state topic.
        topic: String,
    },
    /// A CDR message ended before all its fields were read.
    #[error("message {index} on {topic} is truncated: its CDR data ends early")]
    Truncated {
        /// Topic of the message.
        topic: String,
        /// Index of the message on its topic, in log-time order from 0.
        index: usize,
    },
    /// A CDR message has an encapsulation header other than plain CDR.
    #[error(
        "message {index} on {topic} has CDR encapsulation {:02x} {:02x}; only plain CDR \
         (00 00 big-endian, 00 01 little-endian) is supported",
        .header[0], .header[1]
    )]
    Encapsulation {
        /// Topic of the message.
        topic: String,
        /// Index of the message on its topic, in log-time order from 0.
        index: usize,
        /// The first two bytes of the message.
        header: [u8; 2],
    },
    /// A string in a CDR message is not UTF-8.
    #[error("message {index} on {topic} holds a string that is not valid UTF-8")]
    BadString {
        /// Topic of the message.
        topic: String,
        /// Index of the message on its topic, in log-time order from 0.
        index: usize,
    },
    /// A message stamp has negative seconds, so it cannot be a `u64` nanosecond stamp.
    #[error("message {index} on {topic} has a negative header stamp ({sec} s)")]
    NegativeStamp {
        /// Topic of the message.
        topic: String,
        /// Index of the message on its topic, in log-time order from 0.
        index: usize,
        /// The stamp's seconds.
        sec: i32,
    },
    /// A JointState array's length disagrees with its `name` array.
    #[error(
        "message {index} on {topic}: `{field}` has {len} values but the message names {expected} \
         joints"
    )]
    LengthMismatch {
        /// Topic of the message.
        topic: String,
        /// Index of the message on its topic, in log-time order from 0.
        index: usize,
        /// `position`, `velocity` or `effort`.
        field: &'static str,
        /// Its length.
        len: usize,
        /// The number of names.
        expected: usize,
    },
    /// A requested joint is not in a message.
    #[error(
        "joint `{joint}` is missing from message {index} on {topic}, which names: {}",
        list_or_none(.available)
    )]
    MissingJoint {
        /// The requested joint.
        joint: String,
        /// Topic of the message.
        topic: String,
        /// Index of the message on its topic, in log-time order from 0.
        index: usize,
        /// The joints the message does name.
        available: Vec<String>,
    },
    /// A message names the same joint twice.
    #[error("message {index} on {topic} names joint `{joint}` twice")]
    DuplicateJoint {
        /// The repeated joint.
        joint: String,
        /// Topic of the message.
        topic: String,
        /// Index of the message on its topic, in log-time order from 0.
        index: usize,
    },
    /// A requested joint's position is NaN or infinite.
    #[error(
        "position of joint `{joint}` is {value} in message {index} on {topic}; it must be finite"
    )]
    NonFinite {
        /// The joint.
        joint: String,
        /// The value found.
        value: f64,
        /// Topic of the message.
        topic: String,
        /// Index of the message on its topic, in log-time order from 0.
        index: usize,
    },
    /// A requested joint's position is too large to be a joint angle (rad) or travel (m).
    #[error(
        "position of joint `{joint}` is {value:?} in message {index} on {topic}; a joint \
         position is within +-{limit} (rad or m)"
    )]
    PositionOutOfRange {
        /// The joint.
        joint: String,
        /// The value found.
        value: f64,
        /// The bound on |position|, [`MAX_ABS_POSITION`].
        limit: f64,
        /// Topic of the message.
        topic: String,
        /// Index of the message on its topic, in log-time order from 0.
        index: usize,
    },
    /// A ball pose holds NaN or infinity.
    #[error("ball pose message {index} on {topic} holds a non-finite value")]
    NonFiniteBall {
        /// Topic of the message.
        topic: String,
        /// Index of the message on its topic, in log-time order from 0.
        index: usize,
    },
    /// An `ilirl.episode.*` metadata record has a missing or unreadable key.
    #[error(
        "metadata record `{record}`: key `{key}` {}",
        match .value { Some(v) => format!("is `{v}`, expected {}", .expected), None => format!("is missing (expected {})", .expected) }
    )]
    BadEpisodeMetadata {
        /// The metadata record's name.
        record: String,
        /// The offending key.
        key: &'static str,
        /// Its value, or `None` when missing.
        value: Option<String>,
        /// What the value should be.
        expected: &'static str,
    },
    /// Two episodes share an id.
    #[error("episode id {id} appears twice")]
    DuplicateEpisode {
        /// The repeated id.
        id: u32,
    },
    /// An episode ends before it starts.
    #[error("episode {id} ends ({end_ns} ns) before it starts ({start_ns} ns)")]
    EpisodeRange {
        /// The episode.
        id: u32,
        /// Its start (ns).
        start_ns: u64,
        /// Its end (ns).
        end_ns: u64,
    },
    /// No joint names were requested or given.
    #[error("no joint names given: name at least one joint")]
    NoJoints,
    /// A joint name was given twice.
    #[error("joint `{joint}` is given twice")]
    DuplicateRequestedJoint {
        /// The repeated name.
        joint: String,
    },
    /// A joint name or frame id cannot be written.
    #[error("cannot write name `{name}`: it {reason}")]
    InvalidName {
        /// The name.
        name: String,
        /// Why not, e.g. "contains a comma".
        reason: &'static str,
    },
    /// A sample's vector has the wrong length for the joint names.
    #[error(
        "episode {episode}, joint sample {index}: `{field}` has {len} values, expected {expected}{}",
        if *.field == "position" { "" } else { " or none" }
    )]
    SampleLength {
        /// The episode id.
        episode: u32,
        /// Index of the sample in the episode.
        index: usize,
        /// `position`, `velocity` or `effort`.
        field: &'static str,
        /// Its length.
        len: usize,
        /// The number of joints.
        expected: usize,
    },
    /// A sample to write has a non-finite position.
    #[error(
        "episode {episode}, joint sample {index}: position of `{joint}` is {value}; it must be finite"
    )]
    NonFiniteSample {
        /// The episode id.
        episode: u32,
        /// Index of the sample in the episode.
        index: usize,
        /// The joint.
        joint: String,
        /// The value.
        value: f64,
    },
    /// A ball pose to write holds NaN or infinity.
    #[error("episode {episode}, ball pose {index} holds a non-finite value")]
    NonFiniteBallSample {
        /// The episode id.
        episode: u32,
        /// Index of the pose in the episode.
        index: usize,
    },
    /// A stamp does not fit `builtin_interfaces/Time` (int32 seconds, i.e. after 2038-01-19).
    #[error("stamp {stamp_ns} ns does not fit builtin_interfaces/Time (int32 seconds)")]
    StampOutOfRange {
        /// The stamp (ns).
        stamp_ns: u64,
    },
    /// A sample lies outside its episode's time range.
    #[error(
        "episode {episode}: {what} {index} is stamped {stamp_ns} ns, outside the episode's \
         [{start_ns}, {end_ns}] ns"
    )]
    OutsideEpisode {
        /// The episode id.
        episode: u32,
        /// `"joint sample"` or `"ball pose"`.
        what: &'static str,
        /// Index of the sample in the episode.
        index: usize,
        /// Its stamp (ns).
        stamp_ns: u64,
        /// The episode start (ns).
        start_ns: u64,
        /// The episode end (ns).
        end_ns: u64,
    },
    /// The summary section written by the `mcap` crate did not have the expected layout (a bug).
    #[error("internal error: unexpected MCAP summary layout ({what})")]
    SummaryLayout {
        /// What was unexpected.
        what: &'static str,
    },
    /// The CDR codec refused a message (a bug: our message types always encode).
    #[error("internal error: CDR encoding of a {message} message failed: {cause}")]
    CdrEncode {
        /// The message type, e.g. `sensor_msgs/msg/JointState`.
        message: &'static str,
        /// The codec's error.
        cause: String,
    },
}

/// An error from [`read_file`], naming the file.
#[derive(Debug, Error)]
pub enum McapReadError {
    /// The file could not be read.
    #[error("cannot read {}: {cause}", .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        cause: std::io::Error,
    },
    /// The file's contents could not be decoded.
    #[error("{}: {error}", .path.display())]
    Decode {
        /// The file.
        path: PathBuf,
        /// Why.
        error: McapError,
    },
}

fn list_or_none(items: &[String]) -> String {
    if items.is_empty() {
        "none".to_owned()
    } else {
        items.join(", ")
    }
}
