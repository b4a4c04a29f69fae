//! Robot joint recordings in MCAP, laid out the way a ROS 2 robot records them with rosbag2.
//!
//! Owns the `ros2` MCAP profile for two topics: `/joint_states` (`sensor_msgs/msg/JointState`)
//! and `/ball_pose` (`geometry_msgs/msg/PoseStamped`), both CDR-encoded (XCDR1, encoded and
//! decoded by hand here), plus `ilirl.*` metadata records describing the episodes. Writing is
//! deterministic: the same input gives byte-identical files. Reading also accepts a user's own
//! ROS 2 recording: any topic carrying `sensor_msgs/msg/JointState` in CDR, joints matched by
//! name.
//!
//! Uses only the `mcap` crate and `crate::io::atomic`; must not import the core, models or
//! pipelines.

use std::collections::BTreeMap;
use std::fmt;
use std::io::Cursor;
use std::path::{Path, PathBuf};

use anyhow::Context;
use mcap::records::{self, MessageHeader, Record};
use thiserror::Error;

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

/// MCAP header library string: fixed per crate version, so files stay reproducible.
const LIBRARY: &str = concat!("ilirl/", env!("CARGO_PKG_VERSION"));
/// Zstd level for the chunks (3 is zstd's default).
const ZSTD_LEVEL: u32 = 3;
/// The line rosbag2 puts before each dependency of a `ros2msg` schema.
const SEPARATOR: &str =
    "================================================================================";
/// RMW_DURATION_INFINITE as rosbag2 writes it into QoS YAML.
const INFINITE_SEC: u64 = 9_223_372_036;
const INFINITE_NSEC: u64 = 854_775_807;
/// Encapsulation header of little-endian plain CDR (XCDR1).
const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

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

/// A decoded joint recording.
#[derive(Debug, Clone, PartialEq)]
pub struct JointRecording {
    /// The requested joint names, in the order of every sample's vectors.
    pub joint_names: Vec<String>,
    /// Joint samples sorted by MCAP log time, vectors reordered to `joint_names`.
    pub samples: Vec<JointSample>,
    /// Episodes sorted by id.
    pub episodes: Vec<EpisodeMeta>,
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

// ------------------------------------------------------------------------------------------
// Schemas and QoS
// ------------------------------------------------------------------------------------------

const TIME_MSG: &str = "int32 sec\nuint32 nanosec\n";
const HEADER_MSG: &str = "builtin_interfaces/Time stamp\nstring frame_id\n";
const JOINT_STATE_MSG: &str = "std_msgs/Header header\nstring[] name\nfloat64[] position\n\
                               float64[] velocity\nfloat64[] effort\n";
const POSE_STAMPED_MSG: &str = "std_msgs/Header header\ngeometry_msgs/Pose pose\n";
const POSE_MSG: &str = "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n";
const POINT_MSG: &str = "float64 x\nfloat64 y\nfloat64 z\n";
const QUATERNION_MSG: &str = "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n";

/// A `ros2msg` schema as rosbag2 writes it: the root text, then for each dependency (depth
/// first, dependencies of one message in sorted order) a newline, 80 `=`, `MSG: <type>`, text.
fn schema_text(root: &str, deps: &[(&str, &str)]) -> String {
    let mut text = root.to_owned();
    for (name, body) in deps {
        text.push('\n');
        text.push_str(SEPARATOR);
        text.push_str("\nMSG: ");
        text.push_str(name);
        text.push('\n');
        text.push_str(body);
    }
    text
}

/// The `sensor_msgs/msg/JointState` schema data.
pub fn joint_state_schema() -> String {
    schema_text(
        JOINT_STATE_MSG,
        &[
            ("std_msgs/Header", HEADER_MSG),
            ("builtin_interfaces/Time", TIME_MSG),
        ],
    )
}

/// The `geometry_msgs/msg/PoseStamped` schema data.
pub fn pose_stamped_schema() -> String {
    schema_text(
        POSE_STAMPED_MSG,
        &[
            ("geometry_msgs/Pose", POSE_MSG),
            ("geometry_msgs/Point", POINT_MSG),
            ("geometry_msgs/Quaternion", QUATERNION_MSG),
            ("std_msgs/Header", HEADER_MSG),
            ("builtin_interfaces/Time", TIME_MSG),
        ],
    )
}

/// The `offered_qos_profiles` channel metadata as rosbag2 (metadata version 9, Jazzy and later)
/// writes it: a YAML sequence with one reliable, volatile, keep-last-10 profile and infinite
/// durations.
pub fn offered_qos_profiles() -> String {
    let infinite = format!("\n    sec: {INFINITE_SEC}\n    nsec: {INFINITE_NSEC}");
    format!(
        "- history: keep_last\n  depth: 10\n  reliability: reliable\n  durability: volatile\n  \
         deadline:{infinite}\n  lifespan:{infinite}\n  liveliness: automatic\n  \
         liveliness_lease_duration:{infinite}\n  avoid_ros_namespace_conventions: false"
    )
}

// ------------------------------------------------------------------------------------------
// CDR
// ------------------------------------------------------------------------------------------

/// Little-endian plain CDR with alignment relative to the payload after the 4-byte header.
struct CdrWriter {
    buf: Vec<u8>,
}

impl CdrWriter {
    fn new() -> Self {
        CdrWriter {
            buf: CDR_LE_HEADER.to_vec(),
        }
    }

    fn align(&mut self, n: usize) {
        while !(self.buf.len() - CDR_LE_HEADER.len()).is_multiple_of(n) {
            self.buf.push(0);
        }
    }

    fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    fn i32(&mut self, v: i32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    fn f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// Length including the NUL, bytes, NUL. Callers check the length fits `u32` and that the
    /// text has no NUL.
    fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }

    fn f64_seq(&mut self, values: &[f64]) {
        self.u32(values.len() as u32);
        for &v in values {
            self.f64(v);
        }
    }

    fn header(&mut self, stamp_ns: u64, frame_id: &str) -> Result<(), McapError> {
        let sec = i32::try_from(stamp_ns / 1_000_000_000)
            .map_err(|_| McapError::StampOutOfRange { stamp_ns })?;
        self.i32(sec);
        self.u32((stamp_ns % 1_000_000_000) as u32);
        self.string(frame_id);
        Ok(())
    }
}

fn encode_joint_state(
    sample: &JointSample,
    names: &[&str],
    frame_id: &str,
) -> Result<Vec<u8>, McapError> {
    let mut w = CdrWriter::new();
    w.header(sample.stamp_ns, frame_id)?;
    w.u32(names.len() as u32);
    for name in names {
        w.string(name);
    }
    w.f64_seq(&sample.position);
    w.f64_seq(&sample.velocity);
    w.f64_seq(&sample.effort);
    Ok(w.buf)
}

fn encode_pose_stamped(pose: &PoseSample, frame_id: &str) -> Result<Vec<u8>, McapError> {
    let mut w = CdrWriter::new();
    w.header(pose.stamp_ns, frame_id)?;
    for &v in pose.position.iter().chain(pose.orientation_xyzw.iter()) {
        w.f64(v);
    }
    Ok(w.buf)
}

/// Why a CDR message could not be read; turned into a [`McapError`] with topic and index.
enum CdrFault {
    Truncated,
    Encapsulation([u8; 2]),
    BadString,
}

impl CdrFault {
    fn at(self, topic: &str, index: usize) -> McapError {
        let topic = topic.to_owned();
        match self {
            CdrFault::Truncated => McapError::Truncated { topic, index },
            CdrFault::Encapsulation(header) => McapError::Encapsulation {
                topic,
                index,
                header,
            },
            CdrFault::BadString => McapError::BadString { topic, index },
        }
    }
}

/// Plain CDR reader (XCDR1), either byte order.
struct CdrReader<'a> {
    data: &'a [u8],
    pos: usize,
    little: bool,
}

impl<'a> CdrReader<'a> {
    const HEADER_LEN: usize = 4;

    fn new(data: &'a [u8]) -> Result<Self, CdrFault> {
        let little = match data {
            [0x00, 0x00, _, _, ..] => false,
            [0x00, 0x01, _, _, ..] => true,
            [a, b, _, _, ..] => return Err(CdrFault::Encapsulation([*a, *b])),
            _ => return Err(CdrFault::Truncated),
        };
        Ok(CdrReader {
            data,
            pos: Self::HEADER_LEN,
            little,
        })
    }

    fn remaining(&self) -> usize {
        self.data.len().saturating_sub(self.pos)
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], CdrFault> {
        let end = self.pos.checked_add(n).ok_or(CdrFault::Truncated)?;
        let bytes = self.data.get(self.pos..end).ok_or(CdrFault::Truncated)?;
        self.pos = end;
        Ok(bytes)
    }

    fn align(&mut self, n: usize) -> Result<(), CdrFault> {
        let offset = (self.pos - Self::HEADER_LEN) % n;
        if offset != 0 {
            self.take(n - offset)?;
        }
        Ok(())
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], CdrFault> {
        self.align(N)?;
        let mut out = [0u8; N];
        out.copy_from_slice(self.take(N)?);
        Ok(out)
    }

    fn u32(&mut self) -> Result<u32, CdrFault> {
        let b = self.array::<4>()?;
        Ok(if self.little {
            u32::from_le_bytes(b)
        } else {
            u32::from_be_bytes(b)
        })
    }

    fn i32(&mut self) -> Result<i32, CdrFault> {
        let b = self.array::<4>()?;
        Ok(if self.little {
            i32::from_le_bytes(b)
        } else {
            i32::from_be_bytes(b)
        })
    }

    fn f64(&mut self) -> Result<f64, CdrFault> {
        let b = self.array::<8>()?;
        Ok(if self.little {
            f64::from_le_bytes(b)
        } else {
            f64::from_be_bytes(b)
        })
    }

    /// A string: length (with or without the NUL; 0 and 1 both mean empty), bytes.
    fn string(&mut self) -> Result<String, CdrFault> {
        let len = self.u32()? as usize;
        let bytes = self.take(len)?;
        let bytes = bytes.strip_suffix(&[0]).unwrap_or(bytes);
        String::from_utf8(bytes.to_vec()).map_err(|_| CdrFault::BadString)
    }

    /// A sequence count, checked against the bytes left so that garbage cannot make us allocate
    /// more than the message holds (`min_size` = smallest encoded element).
    fn count(&mut self, min_size: usize) -> Result<usize, CdrFault> {
        let n = self.u32()? as usize;
        if n > self.remaining() / min_size {
            return Err(CdrFault::Truncated);
        }
        Ok(n)
    }

    fn f64_seq(&mut self) -> Result<Vec<f64>, CdrFault> {
        let n = self.count(8)?;
        (0..n).map(|_| self.f64()).collect()
    }

    fn string_seq(&mut self) -> Result<Vec<String>, CdrFault> {
        let n = self.count(4)?;
        (0..n).map(|_| self.string()).collect()
    }

    /// `std_msgs/Header`: (sec, nanosec), frame_id skipped.
    fn header(&mut self) -> Result<(i32, u32), CdrFault> {
        let sec = self.i32()?;
        let nanosec = self.u32()?;
        self.string()?;
        Ok((sec, nanosec))
    }
}

struct RawJointState {
    sec: i32,
    nanosec: u32,
    name: Vec<String>,
    position: Vec<f64>,
    velocity: Vec<f64>,
    effort: Vec<f64>,
}

fn decode_joint_state(data: &[u8]) -> Result<RawJointState, CdrFault> {
    let mut r = CdrReader::new(data)?;
    let (sec, nanosec) = r.header()?;
    Ok(RawJointState {
        sec,
        nanosec,
        name: r.string_seq()?,
        position: r.f64_seq()?,
        velocity: r.f64_seq()?,
        effort: r.f64_seq()?,
    })
}

fn decode_pose_stamped(data: &[u8]) -> Result<(i32, u32, [f64; 7]), CdrFault> {
    let mut r = CdrReader::new(data)?;
    let (sec, nanosec) = r.header()?;
    let mut values = [0.0; 7];
    for v in &mut values {
        *v = r.f64()?;
    }
    Ok((sec, nanosec, values))
}

// ------------------------------------------------------------------------------------------
// Writing
// ------------------------------------------------------------------------------------------

fn check_name(name: &str, is_joint: bool) -> Result<(), McapError> {
    let reason = if is_joint && name.is_empty() {
        Some("is empty")
    } else if name.contains('\0') {
        Some("contains a NUL character")
    } else if is_joint && name.contains(',') {
        Some("contains a comma (joint names are stored comma-separated)")
    } else if u32::try_from(name.len()).is_err() {
        Some("is too long")
    } else {
        None
    };
    match reason {
        Some(reason) => Err(McapError::InvalidName {
            name: name.to_owned(),
            reason,
        }),
        None => Ok(()),
    }
}

fn check_joint_names<S: AsRef<str>>(names: &[S]) -> Result<(), McapError> {
    if names.is_empty() {
        return Err(McapError::NoJoints);
    }
    let mut seen = std::collections::BTreeSet::new();
    for name in names {
        if !seen.insert(name.as_ref()) {
            return Err(McapError::DuplicateRequestedJoint {
                joint: name.as_ref().to_owned(),
            });
        }
    }
    Ok(())
}

fn check_episode(info: &RecordingInfo, episode: &Episode) -> Result<(), McapError> {
    let meta = &episode.meta;
    if meta.start_ns > meta.end_ns {
        return Err(McapError::EpisodeRange {
            id: meta.id,
            start_ns: meta.start_ns,
            end_ns: meta.end_ns,
        });
    }
    let n = info.joint_names.len();
    let outside = |what, index, stamp_ns| McapError::OutsideEpisode {
        episode: meta.id,
        what,
        index,
        stamp_ns,
        start_ns: meta.start_ns,
        end_ns: meta.end_ns,
    };
    for (index, s) in episode.joints.iter().enumerate() {
        for (field, len) in [
            ("position", s.position.len()),
            ("velocity", s.velocity.len()),
            ("effort", s.effort.len()),
        ] {
            if len != n && !(field != "position" && len == 0) {
                return Err(McapError::SampleLength {
                    episode: meta.id,
                    index,
                    field,
                    len,
                    expected: n,
                });
            }
        }
        if let Some((joint, &value)) = info
            .joint_names
            .iter()
            .zip(&s.position)
            .find(|(_, v)| !v.is_finite())
        {
            return Err(McapError::NonFiniteSample {
                episode: meta.id,
                index,
                joint: (*joint).to_owned(),
                value,
            });
        }
        if !(meta.start_ns..=meta.end_ns).contains(&s.stamp_ns) {
            return Err(outside("joint sample", index, s.stamp_ns));
        }
    }
    for (index, p) in episode.ball.iter().enumerate() {
        if !p
            .position
            .iter()
            .chain(&p.orientation_xyzw)
            .all(|v| v.is_finite())
        {
            return Err(McapError::NonFiniteBallSample {
                episode: meta.id,
                index,
            });
        }
        if !(meta.start_ns..=meta.end_ns).contains(&p.stamp_ns) {
            return Err(outside("ball pose", index, p.stamp_ns));
        }
    }
    Ok(())
}

fn recording_metadata(info: &RecordingInfo, episodes: usize) -> records::Metadata {
    let metadata = BTreeMap::from([
        ("joint_names".to_owned(), info.joint_names.join(",")),
        ("seed".to_owned(), info.seed.to_string()),
        ("generator".to_owned(), info.generator.to_owned()),
        ("episodes".to_owned(), episodes.to_string()),
    ]);
    records::Metadata {
        name: RECORDING_METADATA.to_owned(),
        metadata,
    }
}

fn episode_metadata(meta: &EpisodeMeta) -> records::Metadata {
    let metadata = BTreeMap::from([
        ("id".to_owned(), meta.id.to_string()),
        ("kind".to_owned(), meta.kind.as_str().to_owned()),
        ("ball_in_cup".to_owned(), meta.ball_in_cup.to_string()),
        ("start_ns".to_owned(), meta.start_ns.to_string()),
        ("end_ns".to_owned(), meta.end_ns.to_string()),
    ]);
    records::Metadata {
        name: format!("{EPISODE_METADATA_PREFIX}{}", meta.id),
        metadata,
    }
}

fn write_err(cause: mcap::McapError) -> McapError {
    McapError::Write { cause }
}

/// Encode a whole recording as an MCAP file in memory.
///
/// Layout: header profile `ros2`; schemas `sensor_msgs/msg/JointState` and
/// `geometry_msgs/msg/PoseStamped` (`ros2msg`); channels `/joint_states` and `/ball_pose`
/// (`cdr`, with `offered_qos_profiles`); all messages in stamp order with log time = publish
/// time = header stamp and per-channel sequence numbers from 0; then the `ilirl.recording` and
/// `ilirl.episode.<id>` metadata records. Chunks are zstd-compressed single-threaded, and the
/// summary's schema and channel records are put in id order, so the same input always gives
/// the same bytes.
///
/// Errors: invalid names, sample vectors of the wrong length, non-finite positions or ball
/// poses, samples outside their episode, duplicate episode ids, stamps past 2038.
pub fn encode(info: &RecordingInfo, episodes: &[Episode]) -> Result<Vec<u8>, McapError> {
    check_joint_names(info.joint_names)?;
    for name in info.joint_names {
        check_name(name, true)?;
    }
    check_name(info.frame_id, false)?;
    let mut ids = std::collections::BTreeSet::new();
    for episode in episodes {
        if !ids.insert(episode.meta.id) {
            return Err(McapError::DuplicateEpisode {
                id: episode.meta.id,
            });
        }
        check_episode(info, episode)?;
    }

    let mut writer = mcap::WriteOptions::new()
        .profile(PROFILE)
        .library(LIBRARY)
        .compression(Some(mcap::Compression::Zstd))
        .compression_level(ZSTD_LEVEL)
        .compression_threads(0)
        .create(Cursor::new(Vec::new()))
        .map_err(write_err)?;

    let qos = BTreeMap::from([("offered_qos_profiles".to_owned(), offered_qos_profiles())]);
    let joint_schema = writer
        .add_schema(
            JOINT_STATE_SCHEMA,
            SCHEMA_ENCODING,
            joint_state_schema().as_bytes(),
        )
        .map_err(write_err)?;
    let pose_schema = writer
        .add_schema(
            POSE_STAMPED_SCHEMA,
            SCHEMA_ENCODING,
            pose_stamped_schema().as_bytes(),
        )
        .map_err(write_err)?;
    let joint_channel = writer
        .add_channel(joint_schema, JOINT_STATE_TOPIC, MESSAGE_ENCODING, &qos)
        .map_err(write_err)?;
    let ball_channel = writer
        .add_channel(pose_schema, BALL_POSE_TOPIC, MESSAGE_ENCODING, &qos)
        .map_err(write_err)?;

    // (stamp, channel, data) in input order, then a stable sort by stamp.
    let mut messages = Vec::new();
    for episode in episodes {
        for s in &episode.joints {
            let data = encode_joint_state(s, info.joint_names, info.frame_id)?;
            messages.push((s.stamp_ns, joint_channel, data));
        }
        for p in &episode.ball {
            messages.push((
                p.stamp_ns,
                ball_channel,
                encode_pose_stamped(p, info.frame_id)?,
            ));
        }
    }
    messages.sort_by_key(|(stamp, _, _)| *stamp);
    let mut sequences = BTreeMap::<u16, u32>::new();
    for (stamp, channel_id, data) in &messages {
        let sequence = sequences.entry(*channel_id).or_insert(0);
        let header = MessageHeader {
            channel_id: *channel_id,
            sequence: *sequence,
            log_time: *stamp,
            publish_time: *stamp,
        };
        *sequence = sequence.wrapping_add(1);
        writer
            .write_to_known_channel(&header, data)
            .map_err(write_err)?;
    }

    writer
        .write_metadata(&recording_metadata(info, episodes.len()))
        .map_err(write_err)?;
    for episode in episodes {
        writer
            .write_metadata(&episode_metadata(&episode.meta))
            .map_err(write_err)?;
    }
    writer.finish().map_err(write_err)?;
    let mut bytes = writer.into_inner().into_inner();
    canonicalise_summary(&mut bytes)?;
    Ok(bytes)
}

/// Encode and write atomically to `path` (a temporary file renamed over it).
pub fn write_file(path: &Path, info: &RecordingInfo, episodes: &[Episode]) -> anyhow::Result<()> {
    let bytes =
        encode(info, episodes).with_context(|| format!("encoding MCAP for {}", path.display()))?;
    crate::io::atomic::write_bytes(path, &bytes)
        .with_context(|| format!("writing MCAP {}", path.display()))
}

/// The `mcap` crate writes the summary's schema and channel records in `HashMap` order, which
/// changes from run to run. Sort each run of consecutive schema (or channel) records by id in
/// place (the groups keep their offsets and lengths) and recompute the summary CRC.
fn canonicalise_summary(bytes: &mut [u8]) -> Result<(), McapError> {
    const FOOTER_RECORD_LEN: usize = 1 + 8 + 8 + 8 + 4;
    let bad = |what| McapError::SummaryLayout { what };
    let footer_start = bytes
        .len()
        .checked_sub(mcap::MAGIC.len() + FOOTER_RECORD_LEN)
        .ok_or(bad("file too short"))?;
    let footer = &bytes[footer_start..footer_start + FOOTER_RECORD_LEN];
    if footer[0] != 0x02 || read_u64(footer, 1) != Some(20) {
        return Err(bad("no footer record"));
    }
    let summary_start = read_u64(footer, 9).ok_or(bad("footer"))?;
    if summary_start == 0 {
        return Ok(());
    }
    let summary_start = usize::try_from(summary_start).map_err(|_| bad("summary start"))?;
    if summary_start > footer_start {
        return Err(bad("summary start past footer"));
    }

    // (opcode, id, record bytes) for each record of the summary section.
    let mut records = Vec::new();
    let mut pos = summary_start;
    while pos < footer_start {
        let opcode = bytes[pos];
        let len = read_u64(bytes, pos + 1)
            .and_then(|l| usize::try_from(l).ok())
            .ok_or(bad("record length"))?;
        let end = pos
            .checked_add(9 + len)
            .filter(|&e| e <= footer_start)
            .ok_or(bad("record past footer"))?;
        let id = match bytes.get(pos + 9..pos + 11) {
            Some(&[a, b]) => u16::from_le_bytes([a, b]),
            _ => 0,
        };
        records.push((opcode, id, pos, end));
        pos = end;
    }

    let mut sorted = Vec::with_capacity(footer_start - summary_start);
    let mut i = 0;
    while i < records.len() {
        let opcode = records[i].0;
        let mut j = i + 1;
        if opcode == 0x03 || opcode == 0x04 {
            while j < records.len() && records[j].0 == opcode {
                j += 1;
            }
        }
        let mut group = records[i..j].to_vec();
        group.sort_by_key(|&(_, id, _, _)| id);
        for (_, _, start, end) in group {
            sorted.extend_from_slice(&bytes[start..end]);
        }
        i = j;
    }
    bytes[summary_start..footer_start].copy_from_slice(&sorted);

    let crc_at = footer_start + FOOTER_RECORD_LEN - 4;
    if bytes[crc_at..crc_at + 4] != [0, 0, 0, 0] {
        let crc = crc32(&bytes[summary_start..crc_at]);
        bytes[crc_at..crc_at + 4].copy_from_slice(&crc.to_le_bytes());
    }
    Ok(())
}

fn read_u64(bytes: &[u8], at: usize) -> Option<u64> {
    let b: [u8; 8] = bytes.get(at..at.checked_add(8)?)?.try_into().ok()?;
    Some(u64::from_le_bytes(b))
}

/// CRC-32 (IEEE, reflected), as MCAP uses.
fn crc32(data: &[u8]) -> u32 {
    const TABLE: [u32; 256] = {
        let mut table = [0u32; 256];
        let mut i = 0;
        while i < 256 {
            let mut c = i as u32;
            let mut k = 0;
            while k < 8 {
                c = if c & 1 != 0 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
                k += 1;
            }
            table[i] = c;
            i += 1;
        }
        table
    };
    let mut crc = !0u32;
    for &b in data {
        crc = TABLE[((crc ^ b as u32) & 0xff) as usize] ^ (crc >> 8);
    }
    !crc
}

// ------------------------------------------------------------------------------------------
// Reading
// ------------------------------------------------------------------------------------------

struct ChannelInfo {
    topic: String,
    schema_name: String,
    message_encoding: String,
}

struct RawMessage {
    channel_id: u16,
    log_time: u64,
    data: Vec<u8>,
}

#[derive(Default)]
struct Contents {
    schemas: BTreeMap<u16, String>,
    channels: BTreeMap<u16, ChannelInfo>,
    messages: Vec<RawMessage>,
    metadata: Vec<records::Metadata>,
}

/// Read every record, decompressing chunks and checking chunk, data and summary CRCs.
fn scan(bytes: &[u8]) -> Result<Contents, McapError> {
    use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
    let corrupt = |cause| McapError::Corrupt { cause };
    // Limit on one record's length, so a corrupt length cannot ask for a huge allocation;
    // records inside compressed chunks may legitimately exceed the file size.
    let limit = bytes.len().max(256 << 20);
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_validate_chunk_crcs(true)
            .with_validate_data_section_crc(true)
            .with_validate_summary_section_crc(true)
            .with_record_length_limit(limit),
    );
    let mut rest = bytes;
    let mut contents = Contents::default();
    while let Some(event) = reader.next_event() {
        match event.map_err(corrupt)? {
            LinearReadEvent::ReadRequest(need) => {
                let n = need.min(rest.len());
                reader.insert(n).copy_from_slice(&rest[..n]);
                reader.notify_read(n);
                rest = &rest[n..];
            }
            LinearReadEvent::Record { data, opcode } => {
                match mcap::parse_record(opcode, data).map_err(corrupt)? {
                    Record::Schema { header, .. } => {
                        contents.schemas.entry(header.id).or_insert(header.name);
                    }
                    Record::Channel(ch) => {
                        let schema_name = contents
                            .schemas
                            .get(&ch.schema_id)
                            .cloned()
                            .unwrap_or_default();
                        contents.channels.entry(ch.id).or_insert(ChannelInfo {
                            topic: ch.topic,
                            schema_name,
                            message_encoding: ch.message_encoding,
                        });
                    }
                    Record::Message { header, data } => {
                        contents.messages.push(RawMessage {
                            channel_id: header.channel_id,
                            log_time: header.log_time,
                            data: data.into_owned(),
                        });
                    }
                    Record::Metadata(m) => contents.metadata.push(m),
                    _ => {}
                }
            }
        }
    }
    Ok(contents)
}

/// Messages of the channels `wanted` selects, stably sorted by log time.
fn messages_of<'c>(contents: &'c Contents, wanted: &[u16]) -> Vec<&'c RawMessage> {
    let mut out: Vec<&RawMessage> = contents
        .messages
        .iter()
        .filter(|m| wanted.contains(&m.channel_id))
        .collect();
    out.sort_by_key(|m| m.log_time);
    out
}

/// The header stamp in nanoseconds; an unset stamp (0 s, 0 ns) falls back to the log time.
fn stamp_ns(
    sec: i32,
    nanosec: u32,
    log_time: u64,
    topic: &str,
    index: usize,
) -> Result<u64, McapError> {
    if sec == 0 && nanosec == 0 {
        return Ok(log_time);
    }
    let sec = u64::try_from(sec).map_err(|_| McapError::NegativeStamp {
        topic: topic.to_owned(),
        index,
        sec,
    })?;
    Ok(sec * 1_000_000_000 + u64::from(nanosec))
}

fn joint_sample(
    msg: &RawMessage,
    joint_names: &[&str],
    topic: &str,
    index: usize,
) -> Result<JointSample, McapError> {
    let js = decode_joint_state(&msg.data).map_err(|f| f.at(topic, index))?;
    let n = js.name.len();
    for (field, len, optional) in [
        ("position", js.position.len(), false),
        ("velocity", js.velocity.len(), true),
        ("effort", js.effort.len(), true),
    ] {
        if len != n && !(optional && len == 0) {
            return Err(McapError::LengthMismatch {
                topic: topic.to_owned(),
                index,
                field,
                len,
                expected: n,
            });
        }
    }
    let mut by_name = BTreeMap::new();
    for (i, name) in js.name.iter().enumerate() {
        if by_name.insert(name.as_str(), i).is_some() {
            return Err(McapError::DuplicateJoint {
                joint: name.clone(),
                topic: topic.to_owned(),
                index,
            });
        }
    }
    let mut order = Vec::with_capacity(joint_names.len());
    for &joint in joint_names {
        let i = *by_name.get(joint).ok_or_else(|| McapError::MissingJoint {
            joint: joint.to_owned(),
            topic: topic.to_owned(),
            index,
            available: js.name.clone(),
        })?;
        order.push(i);
    }
    let pick = |values: &[f64]| -> Vec<f64> {
        if values.is_empty() {
            Vec::new()
        } else {
            order
                .iter()
                .filter_map(|&i| values.get(i).copied())
                .collect()
        }
    };
    let position = pick(&js.position);
    if let Some((joint, &value)) = joint_names
        .iter()
        .zip(&position)
        .find(|(_, v)| !v.is_finite())
    {
        return Err(McapError::NonFinite {
            joint: (*joint).to_owned(),
            value,
            topic: topic.to_owned(),
            index,
        });
    }
    Ok(JointSample {
        stamp_ns: stamp_ns(js.sec, js.nanosec, msg.log_time, topic, index)?,
        position,
        velocity: pick(&js.velocity),
        effort: pick(&js.effort),
    })
}

fn parse_episode(m: &records::Metadata) -> Result<EpisodeMeta, McapError> {
    let bad = |key, value: Option<&String>, expected| McapError::BadEpisodeMetadata {
        record: m.name.clone(),
        key,
        value: value.cloned(),
        expected,
    };
    let get = |key, expected| m.metadata.get(key).ok_or_else(|| bad(key, None, expected));
    let int = |key| -> Result<u64, McapError> {
        let expected = "an unsigned integer";
        let v = get(key, expected)?;
        v.parse().map_err(|_| bad(key, Some(v), expected))
    };

    let expected_id = "an unsigned 32-bit integer equal to the record name's suffix";
    let id_text = get("id", expected_id)?;
    let id: u32 = id_text
        .parse()
        .ok()
        .filter(|id: &u32| m.name.strip_prefix(EPISODE_METADATA_PREFIX) == Some(&id.to_string()))
        .ok_or_else(|| bad("id", Some(id_text), expected_id))?;
    let expected_kind = "`exploration` or `demonstration`";
    let kind_text = get("kind", expected_kind)?;
    let kind =
        EpisodeKind::parse(kind_text).ok_or_else(|| bad("kind", Some(kind_text), expected_kind))?;
    let expected_bool = "`true` or `false`";
    let cup_text = get("ball_in_cup", expected_bool)?;
    let ball_in_cup = match cup_text.as_str() {
        "true" => true,
        "false" => false,
        _ => return Err(bad("ball_in_cup", Some(cup_text), expected_bool)),
    };
    let start_ns = int("start_ns")?;
    let end_ns = int("end_ns")?;
    if start_ns > end_ns {
        return Err(McapError::EpisodeRange {
            id,
            start_ns,
            end_ns,
        });
    }
    Ok(EpisodeMeta {
        id,
        kind,
        ball_in_cup,
        start_ns,
        end_ns,
    })
}

/// Decode a joint recording from MCAP bytes, ours or a user's ROS 2 recording.
///
/// - Joint states: every channel whose schema is `sensor_msgs/msg/JointState` with message
///   encoding `cdr`, on any topic. If several topics qualify, `/joint_states` is preferred,
///   otherwise the alphabetically first topic is used. Messages are sorted by log time.
/// - CDR: plain CDR in either byte order (encapsulation `00 00` or `00 01`); anything else is
///   an error.
/// - Joints are matched by name: a message may list more joints, in any order; the sample's
///   vectors follow `joint_names`. A requested joint missing from a message is an error naming
///   the joint and the message index; so is a NaN or infinite requested position.
/// - `velocity` and `effort` are left empty when a message's sequences are empty (ROS allows
///   that); otherwise they are reordered like `position`, and may hold NaN.
/// - `stamp_ns` is the header stamp, or the log time when the header stamp is unset (0).
/// - Episodes come from the `ilirl.episode.<id>` metadata records, sorted by id. **Without any
///   such record** (a user's recording) there is one episode: id 0, kind Demonstration,
///   `ball_in_cup = false`, spanning the first to the last sample stamp.
/// - Ball poses come from `/ball_pose` (`geometry_msgs/msg/PoseStamped`, `cdr`) if present.
pub fn decode(bytes: &[u8], joint_names: &[&str]) -> Result<JointRecording, McapError> {
    check_joint_names(joint_names)?;
    let contents = scan(bytes)?;

    let is_joint = |c: &ChannelInfo| {
        c.schema_name == JOINT_STATE_SCHEMA && c.message_encoding == MESSAGE_ENCODING
    };
    let mut topics: Vec<&str> = contents
        .channels
        .values()
        .filter(|c| is_joint(c))
        .map(|c| c.topic.as_str())
        .collect();
    topics.sort_unstable();
    let topic = match topics
        .iter()
        .find(|t| **t == JOINT_STATE_TOPIC)
        .or(topics.first())
    {
        Some(t) => (*t).to_owned(),
        None => {
            return Err(McapError::NoJointStateChannel {
                channels: contents
                    .channels
                    .values()
                    .map(|c| format!("{} ({}, {})", c.topic, c.schema_name, c.message_encoding))
                    .collect(),
            });
        }
    };
    let ids: Vec<u16> = contents
        .channels
        .iter()
        .filter(|(_, c)| is_joint(c) && c.topic == topic)
        .map(|(id, _)| *id)
        .collect();
    let messages = messages_of(&contents, &ids);
    if messages.is_empty() {
        return Err(McapError::NoSamples { topic });
    }
    let samples = messages
        .iter()
        .enumerate()
        .map(|(index, m)| joint_sample(m, joint_names, &topic, index))
        .collect::<Result<Vec<_>, _>>()?;

    let ball_ids: Vec<u16> = contents
        .channels
        .iter()
        .filter(|(_, c)| {
            c.topic == BALL_POSE_TOPIC
                && c.schema_name == POSE_STAMPED_SCHEMA
                && c.message_encoding == MESSAGE_ENCODING
        })
        .map(|(id, _)| *id)
        .collect();
    let ball = messages_of(&contents, &ball_ids)
        .iter()
        .enumerate()
        .map(|(index, m)| {
            let (sec, nanosec, v) =
                decode_pose_stamped(&m.data).map_err(|f| f.at(BALL_POSE_TOPIC, index))?;
            if !v.iter().all(|x| x.is_finite()) {
                return Err(McapError::NonFiniteBall {
                    topic: BALL_POSE_TOPIC.to_owned(),
                    index,
                });
            }
            Ok(PoseSample {
                stamp_ns: stamp_ns(sec, nanosec, m.log_time, BALL_POSE_TOPIC, index)?,
                position: [v[0], v[1], v[2]],
                orientation_xyzw: [v[3], v[4], v[5], v[6]],
            })
        })
        .collect::<Result<Vec<_>, _>>()?;

    let mut episodes = contents
        .metadata
        .iter()
        .filter(|m| m.name.starts_with(EPISODE_METADATA_PREFIX))
        .map(parse_episode)
        .collect::<Result<Vec<_>, _>>()?;
    episodes.sort_by_key(|e| e.id);
    if let Some(pair) = episodes.windows(2).find(|w| w[0].id == w[1].id) {
        return Err(McapError::DuplicateEpisode { id: pair[0].id });
    }
    if episodes.is_empty() {
        let stamps = samples.iter().map(|s| s.stamp_ns);
        episodes.push(EpisodeMeta {
            id: 0,
            kind: EpisodeKind::Demonstration,
            ball_in_cup: false,
            start_ns: stamps.clone().min().unwrap_or(0),
            end_ns: stamps.max().unwrap_or(0),
        });
    }

    Ok(JointRecording {
        joint_names: joint_names.iter().map(|s| (*s).to_owned()).collect(),
        samples,
        episodes,
        ball,
    })
}

/// Read and [`decode`] an MCAP file; errors name the file.
pub fn read_file(path: &Path, joint_names: &[&str]) -> Result<JointRecording, McapReadError> {
    let bytes = std::fs::read(path).map_err(|cause| McapReadError::Io {
        path: path.to_owned(),
        cause,
    })?;
    decode(&bytes, joint_names).map_err(|error| McapReadError::Decode {
        path: path.to_owned(),
        error,
    })
}
