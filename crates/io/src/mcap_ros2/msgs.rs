//! The two ROS 2 message types: their `ros2msg` schema texts, the QoS channel metadata, and
//! their CDR form (serde structs encoded and decoded by `re_cdr`).

use std::marker::PhantomData;

use re_cdr::{BigEndian, LittleEndian};
use serde::de::{Deserializer, SeqAccess, Visitor};
use serde::{Deserialize, Serialize};

use super::McapError;

/// The line rosbag2 puts before each dependency of a `ros2msg` schema.
const SEPARATOR: &str =
    "================================================================================";
/// RMW_DURATION_INFINITE as rosbag2 writes it into QoS YAML.
const INFINITE_SEC: u64 = 9_223_372_036;
const INFINITE_NSEC: u64 = 854_775_807;
/// Encapsulation header of little-endian plain CDR (XCDR1).
const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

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

/// `builtin_interfaces/msg/Time`.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct Time {
    pub sec: i32,
    pub nanosec: u32,
}

/// `std_msgs/msg/Header`.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct Header {
    pub stamp: Time,
    pub frame_id: String,
}

/// `sensor_msgs/msg/JointState`.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct JointState {
    pub header: Header,
    #[serde(deserialize_with = "grown")]
    pub name: Vec<String>,
    #[serde(deserialize_with = "grown")]
    pub position: Vec<f64>,
    #[serde(deserialize_with = "grown")]
    pub velocity: Vec<f64>,
    #[serde(deserialize_with = "grown")]
    pub effort: Vec<f64>,
}

/// `geometry_msgs/msg/Point`.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct Point {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// `geometry_msgs/msg/Quaternion`.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

/// `geometry_msgs/msg/Pose`.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct Pose {
    pub position: Point,
    pub orientation: Quaternion,
}

/// `geometry_msgs/msg/PoseStamped`.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct PoseStamped {
    pub header: Header,
    pub pose: Pose,
}

impl Header {
    /// A header stamped `stamp_ns`; stamps past int32 seconds (2038) are an error.
    pub fn new(stamp_ns: u64, frame_id: &str) -> Result<Header, McapError> {
        let sec = i32::try_from(stamp_ns / 1_000_000_000)
            .map_err(|_| McapError::StampOutOfRange { stamp_ns })?;
        let nanosec = (stamp_ns % 1_000_000_000) as u32; // < 10^9, fits
        Ok(Header {
            stamp: Time { sec, nanosec },
            frame_id: frame_id.to_owned(),
        })
    }
}

/// The message as little-endian plain CDR: the encapsulation header `00 01 00 00`, then the
/// payload with alignment counted from the payload's start. `schema` names it in errors.
pub(super) fn to_cdr(message: &impl Serialize, schema: &'static str) -> Result<Vec<u8>, McapError> {
    let mut buf = CDR_LE_HEADER.to_vec();
    // The serializer aligns relative to the buffer length it starts at, i.e. after the header.
    let mut serializer = re_cdr::CdrSerializer::<LittleEndian>::new(&mut buf);
    message
        .serialize(&mut serializer)
        .map_err(|e| McapError::CdrEncode {
            message: schema,
            cause: e.to_string(),
        })?;
    Ok(buf)
}

/// Decode message `index` on `topic` from plain CDR (XCDR1) in either byte order
/// (encapsulation `00 00` big-endian, `00 01` little-endian); bytes after the message are
/// ignored.
pub(super) fn from_cdr<'a, T: Deserialize<'a>>(
    data: &'a [u8],
    topic: &str,
    index: usize,
) -> Result<T, McapError> {
    let topic = topic.to_owned();
    let decoded = match data {
        [0x00, 0x00, _, _, payload @ ..] => re_cdr::from_bytes::<T, BigEndian>(payload),
        [0x00, 0x01, _, _, payload @ ..] => re_cdr::from_bytes::<T, LittleEndian>(payload),
        [a, b, _, _, ..] => {
            let header = [*a, *b];
            return Err(McapError::Encapsulation {
                topic,
                index,
                header,
            });
        }
        _ => return Err(McapError::Truncated { topic, index }),
    };
    decoded.map(|(message, _)| message).map_err(|e| match e {
        re_cdr::Error::Utf8(_) => McapError::BadString { topic, index },
        // The end of the data, or a sequence count over re_cdr's 100 million: the message
        // declares more than it holds. Nothing else can fail for these types.
        _ => McapError::Truncated { topic, index },
    })
}

/// Deserialize a sequence without trusting its declared count for allocation: the vector grows
/// only as elements are read, and every element consumes bytes, so a corrupt count ends in
/// [`McapError::Truncated`] after at most as many elements as the message holds.
fn grown<'de, D, T>(deserializer: D) -> Result<Vec<T>, D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de>,
{
    struct Grown<T>(PhantomData<T>);
    impl<'de, T: Deserialize<'de>> Visitor<'de> for Grown<T> {
        type Value = Vec<T>;
        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("a CDR sequence")
        }
        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<T>, A::Error> {
            let mut out = Vec::new();
            while let Some(element) = seq.next_element()? {
                out.push(element);
            }
            Ok(out)
        }
    }
    deserializer.deserialize_seq(Grown(PhantomData))
}
