//! Writing a recording: input checks, the MCAP layout, and a canonical summary section.

use std::collections::{BTreeMap, BTreeSet};
use std::io::Cursor;
use std::path::Path;

use anyhow::Context;
use mcap::records::{self, MessageHeader};

use super::chunks::le_u64;
use super::msgs::{self, Header, JointState, Point, Pose, PoseStamped, Quaternion};
use super::{
    BALL_POSE_TOPIC, EPISODE_METADATA_PREFIX, Episode, EpisodeMeta, JOINT_STATE_SCHEMA,
    JOINT_STATE_TOPIC, JointSample, MESSAGE_ENCODING, McapError, POSE_STAMPED_SCHEMA, PROFILE,
    PoseSample, RECORDING_METADATA, RecordingInfo, SCHEMA_ENCODING,
};

/// MCAP header library string: fixed per crate version, so files stay reproducible.
const LIBRARY: &str = concat!("ilirl/", env!("CARGO_PKG_VERSION"));
/// Zstd level for the chunks (3 is zstd's default).
const ZSTD_LEVEL: u32 = 3;

fn encode_joint_state(
    sample: &JointSample,
    names: &[&str],
    frame_id: &str,
) -> Result<Vec<u8>, McapError> {
    let message = JointState {
        header: Header::new(sample.stamp_ns, frame_id)?,
        name: names.iter().map(|&n| n.to_owned()).collect(),
        position: sample.position.clone(),
        velocity: sample.velocity.clone(),
        effort: sample.effort.clone(),
    };
    msgs::to_cdr(&message, JOINT_STATE_SCHEMA)
}

fn encode_pose_stamped(pose: &PoseSample, frame_id: &str) -> Result<Vec<u8>, McapError> {
    let [x, y, z] = pose.position;
    let [qx, qy, qz, qw] = pose.orientation_xyzw;
    let message = PoseStamped {
        header: Header::new(pose.stamp_ns, frame_id)?,
        pose: Pose {
            position: Point { x, y, z },
            orientation: Quaternion {
                x: qx,
                y: qy,
                z: qz,
                w: qw,
            },
        },
    };
    msgs::to_cdr(&message, POSE_STAMPED_SCHEMA)
}

fn check_name(name: &str, is_joint: bool) -> Result<(), McapError> {
    let reason = if is_joint && name.is_empty() {
        Some("is empty")
    } else if name.contains('\0') {
        Some("contains a NUL character")
    } else if is_joint && name.contains(',') {
        Some("contains a comma (joint names are stored comma-separated)")
    } else if u32::try_from(name.len() + 1).is_err() {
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

pub(super) fn check_joint_names<S: AsRef<str>>(names: &[S]) -> Result<(), McapError> {
    if names.is_empty() {
        return Err(McapError::NoJoints);
    }
    let mut seen = BTreeSet::new();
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
    let mut ids = BTreeSet::new();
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

    let qos = BTreeMap::from([(
        "offered_qos_profiles".to_owned(),
        msgs::offered_qos_profiles(),
    )]);
    let joint_schema = writer
        .add_schema(
            JOINT_STATE_SCHEMA,
            SCHEMA_ENCODING,
            msgs::joint_state_schema().as_bytes(),
        )
        .map_err(write_err)?;
    let pose_schema = writer
        .add_schema(
            POSE_STAMPED_SCHEMA,
            SCHEMA_ENCODING,
            msgs::pose_stamped_schema().as_bytes(),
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
    crate::atomic::write_bytes(path, &bytes)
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
    if footer[0] != 0x02 || le_u64(footer, 1) != Some(20) {
        return Err(bad("no footer record"));
    }
    let summary_start = le_u64(footer, 9).ok_or(bad("footer"))?;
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
        let len = le_u64(bytes, pos + 1)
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
        let crc = crc32fast::hash(&bytes[summary_start..crc_at]);
        bytes[crc_at..crc_at + 4].copy_from_slice(&crc.to_le_bytes());
    }
    Ok(())
}
