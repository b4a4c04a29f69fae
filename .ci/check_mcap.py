#!/usr/bin/env python3
"""Check an ilirl joint recording (MCAP, ROS 2 profile) with the official MCAP Python readers.

Decodes every /joint_states (sensor_msgs/msg/JointState) and /ball_pose
(geometry_msgs/msg/PoseStamped) message from the embedded ros2msg schemas and CDR data, and
checks the ilirl conventions: header profile "ros2", the expected number of joint names per
message, finite positions, header stamps equal to log times, per-channel sequence numbers from
0, the ilirl.recording and ilirl.episode.* metadata records with the right keys, and every
message stamp inside one episode's [start_ns, end_ns].

Usage: check_mcap.py FILE.mcap [EXPECTED_JOINT_COUNT]   (default 7)
Requires: pip install mcap==1.6.0 mcap-ros2-support==0.6.0
"""
import math
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

JOINT_TOPIC = "/joint_states"
BALL_TOPIC = "/ball_pose"
SCHEMAS = {
    JOINT_TOPIC: "sensor_msgs/msg/JointState",
    BALL_TOPIC: "geometry_msgs/msg/PoseStamped",
}
RECORDING_KEYS = {"joint_names", "seed", "generator", "episodes"}
EPISODE_KEYS = {"id", "kind", "ball_in_cup", "start_ns", "end_ns"}


class CheckError(Exception):
    pass


def require(condition, message):
    if not condition:
        raise CheckError(message)


def stamp_ns(header):
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def check(path, expected_joints):
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        require(header.profile == "ros2", f"header profile is {header.profile!r}, expected 'ros2'")

        summary = reader.get_summary()
        require(summary is not None, "no summary section")
        topics = {}
        for channel in summary.channels.values():
            schema = summary.schemas.get(channel.schema_id)
            topics[channel.topic] = (channel, schema)
        for topic, schema_name in SCHEMAS.items():
            require(topic in topics, f"no channel {topic}; channels: {sorted(topics)}")
            channel, schema = topics[topic]
            require(schema is not None and schema.name == schema_name,
                    f"{topic}: schema {schema and schema.name!r}, expected {schema_name!r}")
            require(schema.encoding == "ros2msg", f"{topic}: schema encoding {schema.encoding!r}")
            require(channel.message_encoding == "cdr",
                    f"{topic}: message encoding {channel.message_encoding!r}")
            qos = channel.metadata.get("offered_qos_profiles", "")
            require(qos.startswith("- history:"),
                    f"{topic}: offered_qos_profiles missing or not a YAML sequence: {qos!r}")

        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        require("ilirl.recording" in metadata, f"no ilirl.recording metadata; found {sorted(metadata)}")
        recording = metadata["ilirl.recording"]
        require(set(recording) == RECORDING_KEYS,
                f"ilirl.recording keys {sorted(recording)}, expected {sorted(RECORDING_KEYS)}")
        joint_names = recording["joint_names"].split(",")
        require(len(joint_names) == expected_joints,
                f"ilirl.recording names {len(joint_names)} joints, expected {expected_joints}")
        episodes = []
        for name, keys in metadata.items():
            if not name.startswith("ilirl.episode."):
                continue
            require(set(keys) == EPISODE_KEYS, f"{name}: keys {sorted(keys)}, expected {sorted(EPISODE_KEYS)}")
            require(name == f"ilirl.episode.{int(keys['id'])}", f"{name}: id {keys['id']!r} does not match")
            require(keys["kind"] in ("exploration", "demonstration"), f"{name}: kind {keys['kind']!r}")
            require(keys["ball_in_cup"] in ("true", "false"), f"{name}: ball_in_cup {keys['ball_in_cup']!r}")
            start, end = int(keys["start_ns"]), int(keys["end_ns"])
            require(0 <= start <= end, f"{name}: start_ns {start} > end_ns {end}")
            episodes.append((start, end, name))
        require(episodes, "no ilirl.episode.* metadata records")
        require(len(episodes) == int(recording["episodes"]),
                f"{len(episodes)} episode records, ilirl.recording says {recording['episodes']}")

        def episode_of(stamp):
            return next((name for start, end, name in episodes if start <= stamp <= end), None)

        counts = {JOINT_TOPIC: 0, BALL_TOPIC: 0}
        per_episode = {name: 0 for _, _, name in episodes}
        sequences = {JOINT_TOPIC: [], BALL_TOPIC: []}
        for _, channel, message, decoded in reader.iter_decoded_messages(topics=list(SCHEMAS)):
            topic = channel.topic
            index = counts[topic]
            where = f"{topic} message {index}"
            stamp = stamp_ns(decoded.header)
            require(stamp == message.log_time, f"{where}: header stamp {stamp} != log time {message.log_time}")
            require(message.publish_time == message.log_time, f"{where}: publish time != log time")
            episode = episode_of(stamp)
            require(episode is not None, f"{where}: stamp {stamp} is in no episode's [start_ns, end_ns]")
            if topic == JOINT_TOPIC:
                n = len(decoded.name)
                require(n == expected_joints, f"{where}: {n} joint names, expected {expected_joints}")
                require(list(decoded.name) == joint_names, f"{where}: names {list(decoded.name)} differ from metadata")
                require(len(decoded.position) == n, f"{where}: {len(decoded.position)} positions for {n} names")
                for name, value in zip(decoded.name, decoded.position):
                    require(math.isfinite(value), f"{where}: position of {name} is {value}")
                for field in ("velocity", "effort"):
                    length = len(getattr(decoded, field))
                    require(length in (0, n), f"{where}: {length} {field} values for {n} names")
                per_episode[episode] += 1
            else:
                p, q = decoded.pose.position, decoded.pose.orientation
                values = [p.x, p.y, p.z, q.x, q.y, q.z, q.w]
                require(all(math.isfinite(v) for v in values), f"{where}: non-finite pose {values}")
            sequences[topic].append(message.sequence)
            counts[topic] += 1

        require(counts[JOINT_TOPIC] > 0, "no /joint_states messages")
        for topic, seqs in sequences.items():
            require(seqs == list(range(len(seqs))), f"{topic}: sequence numbers are not 0, 1, 2, ...")
        stats = summary.statistics
        if stats is not None:
            total = sum(counts.values())
            require(stats.message_count == total,
                    f"statistics count {stats.message_count} messages, decoded {total}")

    print(f"{path}: profile ros2, library {header.library!r}")
    print(f"  {JOINT_TOPIC}: {counts[JOINT_TOPIC]} JointState messages, {expected_joints} joints each, positions finite")
    print(f"  {BALL_TOPIC}: {counts[BALL_TOPIC]} PoseStamped messages")
    counts = sorted(per_episode.values())
    print(f"  episodes: {len(episodes)} ({counts[0]}..{counts[-1]} joint msgs each)" if counts else "  episodes: 0")
    print(f"  ilirl.recording: seed {recording['seed']}, generator {recording['generator']!r}")
    print("OK")


def main():
    if len(sys.argv) not in (2, 3):
        print(__doc__, file=sys.stderr)
        return 2
    expected = int(sys.argv[2]) if len(sys.argv) == 3 else 7
    try:
        check(sys.argv[1], expected)
    except CheckError as e:
        print(f"{sys.argv[1]}: FAIL: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
