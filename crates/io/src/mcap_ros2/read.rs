//! Reading a recording, ours or a user's ROS 2 one: scan the records, pick the joint-state
//! topic, decode the CDR messages, match joints by name, merge messages carrying subsets of
//! the joints.

use std::collections::BTreeMap;
use std::path::Path;

use mcap::records::{self, Record};

use super::msgs::{self, JointState, PoseStamped};
use super::write::check_joint_names;
use super::{
    BALL_POSE_TOPIC, EPISODE_METADATA_PREFIX, EpisodeKind, EpisodeMeta, JOINT_STATE_SCHEMA,
    JOINT_STATE_TOPIC, JointRecording, JointSample, MAX_ABS_POSITION, MESSAGE_ENCODING, McapError,
    McapReadError, POSE_STAMPED_SCHEMA, PoseSample, ReadOptions,
};

struct ChannelInfo {
    topic: String,
    schema_name: String,
    message_encoding: String,
}

impl ChannelInfo {
    /// A `sensor_msgs/msg/JointState` channel in CDR, on any topic.
    fn is_joint_state(&self) -> bool {
        self.schema_name == JOINT_STATE_SCHEMA && self.message_encoding == MESSAGE_ENCODING
    }

    /// The `/ball_pose` channel: `geometry_msgs/msg/PoseStamped` in CDR.
    fn is_ball_pose(&self) -> bool {
        self.topic == BALL_POSE_TOPIC
            && self.schema_name == POSE_STAMPED_SCHEMA
            && self.message_encoding == MESSAGE_ENCODING
    }

    /// Whether [`decode_with`] reads this channel's messages.
    fn is_read(&self) -> bool {
        self.is_joint_state() || self.is_ball_pose()
    }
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
    /// The messages of the channels [`ChannelInfo::is_read`] selects, in file order.
    messages: Vec<RawMessage>,
    metadata: Vec<records::Metadata>,
}

/// Read every record, decompressing chunks (after [`super::chunks::check_chunks`]) and checking
/// chunk, data and summary CRCs. Only the messages of the channels the readers use are kept
/// (a bag's camera or point-cloud topics would otherwise be copied whole).
fn scan(bytes: &[u8]) -> Result<Contents, McapError> {
    use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
    // Damaged chunks first: mcap's streaming decompression can spin on them (`chunks`).
    super::chunks::check_chunks(bytes)?;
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
                        // A channel keeps its first record (`or_insert` above), so a known
                        // channel is decided for good; a message ahead of its channel record
                        // is kept until the end decides it.
                        let wanted = contents
                            .channels
                            .get(&header.channel_id)
                            .is_none_or(ChannelInfo::is_read);
                        if wanted {
                            contents.messages.push(RawMessage {
                                channel_id: header.channel_id,
                                log_time: header.log_time,
                                data: data.into_owned(),
                            });
                        }
                    }
                    Record::Metadata(m) => contents.metadata.push(m),
                    _ => {}
                }
            }
        }
    }
    let channels = &contents.channels;
    contents.messages.retain(|m| {
        channels
            .get(&m.channel_id)
            .is_some_and(ChannelInfo::is_read)
    });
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
    stamp: &msgs::Time,
    log_time: u64,
    topic: &str,
    index: usize,
) -> Result<u64, McapError> {
    let msgs::Time { sec, nanosec } = *stamp;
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

/// One joint's values in one message.
#[derive(Debug, Clone, Copy)]
struct Seen {
    stamp_ns: u64,
    position: f64,
    velocity: Option<f64>,
    effort: Option<f64>,
}

/// A sample from every requested joint's values, in order; velocity and effort are empty
/// unless every joint has one.
fn sample_of(stamp_ns: u64, seen: &[Seen]) -> JointSample {
    let all = |f: fn(&Seen) -> Option<f64>| {
        seen.iter()
            .map(f)
            .collect::<Option<Vec<f64>>>()
            .unwrap_or_default()
    };
    JointSample {
        stamp_ns,
        position: seen.iter().map(|x| x.position).collect(),
        velocity: all(|x| x.velocity),
        effort: all(|x| x.effort),
    }
}

/// One decoded JointState message: the requested joints it names (by index into the
/// requested names) with their position and, when present, velocity and effort.
struct Partial {
    stamp_ns: u64,
    /// `(requested joint index, value)` of each requested joint it names.
    joints: Vec<(usize, Seen)>,
    /// The names the message carries (for the error when a joint is never seen).
    names: Vec<String>,
}

fn decode_message(
    msg: &RawMessage,
    joint_names: &[&str],
    topic: &str,
    index: usize,
) -> Result<Partial, McapError> {
    let js: JointState = msgs::from_cdr(&msg.data, topic, index)?;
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
    let stamp_ns = stamp_ns(&js.header.stamp, msg.log_time, topic, index)?;
    let mut joints = Vec::with_capacity(joint_names.len());
    for (j, &joint) in joint_names.iter().enumerate() {
        let Some(&i) = by_name.get(joint) else {
            continue;
        };
        let Some(&value) = js.position.get(i) else {
            continue;
        };
        if !value.is_finite() {
            return Err(McapError::NonFinite {
                joint: joint.to_owned(),
                value,
                topic: topic.to_owned(),
                index,
            });
        }
        if value.abs() > MAX_ABS_POSITION {
            return Err(McapError::PositionOutOfRange {
                joint: joint.to_owned(),
                value,
                limit: MAX_ABS_POSITION,
                topic: topic.to_owned(),
                index,
            });
        }
        joints.push((
            j,
            Seen {
                stamp_ns,
                position: value,
                velocity: js.velocity.get(i).copied(),
                effort: js.effort.get(i).copied(),
            },
        ));
    }
    Ok(Partial {
        stamp_ns,
        joints,
        names: js.name,
    })
}

/// The joint samples of a topic's messages (in log-time order): a message naming every
/// requested joint is one sample; messages naming subsets are merged, a sample being complete
/// when every requested joint was seen within `tolerance_ns` (stamped with the completing
/// message). Returns the samples and, for each, the index of the message that completed it.
fn merge_samples(
    messages: &[&RawMessage],
    joint_names: &[&str],
    topic: &str,
    tolerance_ns: u64,
) -> Result<(Vec<JointSample>, Vec<usize>), McapError> {
    let n = joint_names.len();
    let mut samples = Vec::new();
    let mut indices = Vec::new();
    let mut pending: Vec<Option<Seen>> = vec![None; n];
    // (message index, index of a requested joint it lacks, the names it carries)
    let mut first_incomplete: Option<(usize, usize, Vec<String>)> = None;
    for (index, m) in messages.iter().enumerate() {
        let p = decode_message(m, joint_names, topic, index)?;
        if p.joints.len() == n {
            // The whole arm in one message (our own files, most drivers).
            let seen: Vec<Seen> = p.joints.iter().map(|(_, x)| *x).collect();
            samples.push(sample_of(p.stamp_ns, &seen));
            indices.push(index);
            pending.iter_mut().for_each(|x| *x = None);
            continue;
        }
        if first_incomplete.is_none() {
            let missing = (0..n)
                .find(|j| !p.joints.iter().any(|x| x.0 == *j))
                .unwrap_or(0);
            first_incomplete = Some((index, missing, p.names.clone()));
        }
        for &(j, x) in &p.joints {
            if let Some(slot) = pending.get_mut(j) {
                *slot = Some(x);
            }
        }
        let Some(seen) = pending.iter().copied().collect::<Option<Vec<Seen>>>() else {
            continue;
        };
        let oldest = seen.iter().map(|x| x.stamp_ns).min().unwrap_or(p.stamp_ns);
        let newest = seen.iter().map(|x| x.stamp_ns).max().unwrap_or(p.stamp_ns);
        if newest - oldest > tolerance_ns {
            continue;
        }
        samples.push(sample_of(p.stamp_ns, &seen));
        indices.push(index);
        pending.iter_mut().for_each(|x| *x = None);
    }
    if samples.is_empty()
        && let Some((index, missing, available)) = first_incomplete
    {
        return Err(McapError::MissingJoint {
            joint: joint_names
                .get(missing)
                .copied()
                .unwrap_or_default()
                .to_owned(),
            topic: topic.to_owned(),
            index,
            available,
        });
    }
    Ok((samples, indices))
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

/// Decode a joint recording from MCAP bytes with the default [`ReadOptions`]; see
/// [`decode_with`].
pub fn decode(bytes: &[u8], joint_names: &[&str]) -> Result<JointRecording, McapError> {
    decode_with(bytes, joint_names, &ReadOptions::default())
}

/// Decode a joint recording from MCAP bytes, ours or a user's ROS 2 recording.
///
/// - Joint states: channels whose schema is `sensor_msgs/msg/JointState` with message
///   encoding `cdr`. The topic is `options.topic` when given (an error listing the JointState
///   topics when absent); otherwise `/joint_states` when present, else the only JointState
///   topic, else the only one whose messages together name every requested joint, else an
///   error listing the JointState topics and their joints. Messages are sorted by log time.
/// - CDR: plain CDR in either byte order (encapsulation `00 00` or `00 01`); anything else is
///   an error.
/// - Joints are matched by name: a message may list more joints, in any order; the sample's
///   vectors follow `joint_names`. A message naming only some of the requested joints (a
///   driver publishing arm and gripper, or groups of joints, separately) is merged with its
///   neighbours: a sample is complete when every requested joint was seen within
///   `options.merge_tolerance_ns` ([`MERGE_TOLERANCE_NS`], 5 ms, by default), stamped with the
///   message that completed it. When no sample completes, the error names the first message's
///   missing joint. A NaN or infinite requested position, or one beyond
///   +-[`MAX_ABS_POSITION`], is an error naming the joint and the message index.
/// - Chunks are checked before they are read (`chunks`): declared sizes against limits, the
///   data decompressed into a bounded buffer against its size and CRC.
/// - `velocity` and `effort` are left empty when a message's sequences are empty (ROS allows
///   that); otherwise they are reordered like `position`, and may hold NaN.
/// - `stamp_ns` is the header stamp, or the log time when the header stamp is unset (0).
/// - Episodes come from the `ilirl.episode.<id>` metadata records, sorted by id. **Without any
///   such record** (a user's recording) there is one episode: id 0, kind Demonstration,
///   `ball_in_cup = false`, spanning the first to the last sample stamp.
/// - Ball poses come from `/ball_pose` (`geometry_msgs/msg/PoseStamped`, `cdr`) if present.
pub fn decode_with(
    bytes: &[u8],
    joint_names: &[&str],
    options: &ReadOptions,
) -> Result<JointRecording, McapError> {
    check_joint_names(joint_names)?;
    let contents = scan(bytes)?;

    let mut topics: Vec<&str> = contents
        .channels
        .values()
        .filter(|c| c.is_joint_state())
        .map(|c| c.topic.as_str())
        .collect();
    topics.sort_unstable();
    topics.dedup();
    if topics.is_empty() {
        return Err(McapError::NoJointStateChannel {
            channels: contents
                .channels
                .values()
                .map(|c| format!("{} ({}, {})", c.topic, c.schema_name, c.message_encoding))
                .collect(),
        });
    }
    let ids_of = |topic: &str| -> Vec<u16> {
        contents
            .channels
            .iter()
            .filter(|(_, c)| c.is_joint_state() && c.topic == topic)
            .map(|(id, _)| *id)
            .collect()
    };
    let topic = match &options.topic {
        Some(t) => {
            if !topics.contains(&t.as_str()) {
                return Err(McapError::TopicNotFound {
                    topic: t.clone(),
                    joint_topics: topics.iter().map(|t| (*t).to_owned()).collect(),
                });
            }
            t.clone()
        }
        None => {
            if topics.contains(&JOINT_STATE_TOPIC) {
                JOINT_STATE_TOPIC.to_owned()
            } else if let [only] = topics.as_slice() {
                (*only).to_owned()
            } else {
                // The topics whose messages together name every requested joint.
                let mut described = Vec::new();
                let mut covering = Vec::new();
                for t in &topics {
                    let mut names = std::collections::BTreeSet::new();
                    for m in messages_of(&contents, &ids_of(t)) {
                        if let Ok(js) = msgs::from_cdr::<JointState>(&m.data, t, 0) {
                            names.extend(js.name);
                        }
                    }
                    if joint_names.iter().all(|j| names.contains(*j)) {
                        covering.push((*t).to_owned());
                    }
                    described.push(format!(
                        "{t} (joints: {})",
                        names.into_iter().collect::<Vec<_>>().join(", ")
                    ));
                }
                match covering.as_slice() {
                    [one] => one.clone(),
                    _ => {
                        return Err(McapError::AmbiguousTopic {
                            covering: covering.len(),
                            joint_topics: described,
                        });
                    }
                }
            }
        }
    };
    let messages = messages_of(&contents, &ids_of(&topic));
    if messages.is_empty() {
        return Err(McapError::NoSamples { topic });
    }
    let (samples, message_index) =
        merge_samples(&messages, joint_names, &topic, options.merge_tolerance_ns)?;

    let ball_ids: Vec<u16> = contents
        .channels
        .iter()
        .filter(|(_, c)| c.is_ball_pose())
        .map(|(id, _)| *id)
        .collect();
    let ball = messages_of(&contents, &ball_ids)
        .iter()
        .enumerate()
        .map(|(index, m)| {
            let msg: PoseStamped = msgs::from_cdr(&m.data, BALL_POSE_TOPIC, index)?;
            let (p, q) = (&msg.pose.position, &msg.pose.orientation);
            let (position, orientation_xyzw) = ([p.x, p.y, p.z], [q.x, q.y, q.z, q.w]);
            if !position
                .iter()
                .chain(&orientation_xyzw)
                .all(|x| x.is_finite())
            {
                return Err(McapError::NonFiniteBall {
                    topic: BALL_POSE_TOPIC.to_owned(),
                    index,
                });
            }
            Ok(PoseSample {
                stamp_ns: stamp_ns(&msg.header.stamp, m.log_time, BALL_POSE_TOPIC, index)?,
                position,
                orientation_xyzw,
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
    let episodes_from_metadata = !episodes.is_empty();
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
        topic,
        samples,
        message_index,
        episodes_from_metadata,
        episodes,
        ball,
    })
}

/// Read and [`decode`] an MCAP file; errors name the file.
pub fn read_file(path: &Path, joint_names: &[&str]) -> Result<JointRecording, McapReadError> {
    read_file_with(path, joint_names, &ReadOptions::default())
}

/// Read and [`decode_with`] an MCAP file; errors name the file.
pub fn read_file_with(
    path: &Path,
    joint_names: &[&str],
    options: &ReadOptions,
) -> Result<JointRecording, McapReadError> {
    let bytes = std::fs::read(path).map_err(|cause| McapReadError::Io {
        path: path.to_owned(),
        cause,
    })?;
    decode_with(&bytes, joint_names, options).map_err(|error| McapReadError::Decode {
        path: path.to_owned(),
        error,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_messages_of_channels_read_are_kept() {
        let mut w = mcap::WriteOptions::new()
            .profile("ros2")
            .create(std::io::Cursor::new(Vec::new()))
            .unwrap();
        let joint = w.add_schema(JOINT_STATE_SCHEMA, "ros2msg", b"").unwrap();
        let pose = w.add_schema(POSE_STAMPED_SCHEMA, "ros2msg", b"").unwrap();
        let image = w
            .add_schema("sensor_msgs/msg/Image", "ros2msg", b"")
            .unwrap();
        let none = BTreeMap::new();
        let channels = [
            (joint, "/joint_states", MESSAGE_ENCODING, true),
            (joint, "/gripper/joint_states", MESSAGE_ENCODING, true),
            (joint, "/joint_states_json", "json", false),
            (pose, BALL_POSE_TOPIC, MESSAGE_ENCODING, true),
            (pose, "/cup_pose", MESSAGE_ENCODING, false),
            (image, "/camera/image_raw", MESSAGE_ENCODING, false),
        ];
        let mut kept = Vec::new();
        for (k, &(schema, topic, encoding, read)) in channels.iter().enumerate() {
            let id = w.add_channel(schema, topic, encoding, &none).unwrap();
            let header = mcap::records::MessageHeader {
                channel_id: id,
                sequence: k as u32,
                log_time: k as u64,
                publish_time: k as u64,
            };
            w.write_to_known_channel(&header, &[k as u8; 64]).unwrap();
            if read {
                kept.push((id, vec![k as u8; 64]));
            }
        }
        w.finish().unwrap();
        let bytes = w.into_inner().into_inner();
        let contents = scan(&bytes).unwrap();
        assert_eq!(contents.channels.len(), channels.len());
        let got: Vec<(u16, Vec<u8>)> = contents
            .messages
            .iter()
            .map(|m| (m.channel_id, m.data.clone()))
            .collect();
        assert_eq!(got, kept);
    }
}
