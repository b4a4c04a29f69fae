#!/usr/bin/env python3
"""Write a lab's own Panda recordings with the official ROS 2 MCAP writer (mcap_ros2.writer),
laid out the way drivers and `ros2 bag record` write them, for `ilirl robot --demos/--explore`.

OUT/demos/      one demonstration per file, each in another layout:
  demo_0.mcap   /joint_states, names shuffled, the two finger joints added, velocities
  demo_1.mcap   /joint_states, no velocities (empty sequences, as ROS allows)
  demo_2.mcap   the arm on /panda/joint_states, the gripper on /franka_gripper/joint_states
  demo_3.mcap   the arm in two messages per sample (joints 1-4, then 5-7 and fingers, 1 ms later)
  bag_4/        a rosbag2 directory: metadata.yaml beside bag_4_0.mcap and bag_4_1.mcap
OUT/explore/    explore_0.mcap, explore_1.mcap: free movement
OUT/bad/        out_of_limits.mcap (panda_joint4 above its limit in one sample), and
                return_0.mcap, return_1.mcap (demonstrations that return to their start)
All at 100 Hz with up to +-1 ms of jitter on the stamps, positions in rad.

Usage: user_recordings.py OUT
Requires: pip install mcap==1.6.0 mcap-ros2-support==0.6.0
"""
import math
import os
import random
import sys

from mcap_ros2.writer import Writer

JOINT_STATE = """std_msgs/Header header
string[] name
float64[] position
float64[] velocity
float64[] effort
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
"""
ARM = [f"panda_joint{i}" for i in range(1, 8)]
FINGERS = ["panda_finger_joint1", "panda_finger_joint2"]
Q_TYPICAL = [0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]
# The direction demonstrations move in (rad per unit of progress), within every joint's limits.
DIRECTION = [0.5, -0.3, 0.4, -0.35, 0.45, -0.3, 0.5]
HZ = 100
START_NS = 1_700_000_000_000_000_000


def offset(rng, scale):
    """A random offset of the arm from Q_TYPICAL (rad), within every joint's limits."""
    return [scale * rng.uniform(-1.0, 1.0) for _ in range(7)]


def path(rng, n, start, end, round_trip=False, wobble=0.0):
    """n samples (stamp ns, 7 positions) from Q_TYPICAL + start to Q_TYPICAL + end (offsets,
    rad), and back when round_trip."""
    out = []
    t0 = START_NS + rng.randrange(10**9)
    for i in range(n):
        f = i / (n - 1)
        if round_trip:
            f = 1.0 - abs(2.0 * f - 1.0)
        # Minimum-jerk progress, so the arm starts and stops smoothly.
        s = 10 * f**3 - 15 * f**4 + 6 * f**5
        q = [
            q0 + a + (b - a) * s + wobble * math.sin(3.0 * f * math.pi + j)
            for j, (q0, a, b) in enumerate(zip(Q_TYPICAL, start, end))
        ]
        stamp = t0 + i * (10**9 // HZ) + rng.randint(-1_000_000, 1_000_000)
        out.append((stamp, q))
    return out


def message(stamp, names, position, velocity):
    return {
        "header": {
            "stamp": {"sec": stamp // 10**9, "nanosec": stamp % 10**9},
            "frame_id": "panda_link0",
        },
        "name": names,
        "position": position,
        "velocity": velocity,
        "effort": [],
    }


def write(file, messages):
    """messages: (topic, stamp ns, message dict), written in stamp order."""
    with open(file, "wb") as f:
        writer = Writer(f)
        schema = writer.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE)
        for topic, stamp, msg in sorted(messages, key=lambda m: m[1]):
            writer.write_message(
                topic=topic, schema=schema, message=msg, log_time=stamp, publish_time=stamp
            )
        writer.finish()


def shuffled(rng, samples, velocities=True, topic="/joint_states"):
    out = []
    prev = None
    for stamp, q in samples:
        qd = [0.0] * 7 if prev is None else [(a - b) * HZ for a, b in zip(q, prev)]
        prev = q
        names = ARM + FINGERS
        pos = q + [0.04, 0.04]
        vel = qd + [0.0, 0.0]
        order = list(range(len(names)))
        rng.shuffle(order)
        out.append(
            (
                topic,
                stamp,
                message(
                    stamp,
                    [names[k] for k in order],
                    [pos[k] for k in order],
                    [vel[k] for k in order] if velocities else [],
                ),
            )
        )
    return out


def arm_only(samples, topic="/joint_states"):
    return [(topic, t, message(t, ARM, q, [])) for t, q in samples]


def main():
    out = sys.argv[1]
    rng = random.Random(0)
    demos, explore, bad = (os.path.join(out, d) for d in ("demos", "explore", "bad"))
    for d in (demos, explore, bad):
        os.makedirs(d, exist_ok=True)
    starts = [offset(rng, 0.5) for _ in range(5)]
    goal = [0.9 * d for d in DIRECTION]

    write(os.path.join(demos, "demo_0.mcap"), shuffled(rng, path(rng, 150, starts[0], goal)))
    write(
        os.path.join(demos, "demo_1.mcap"),
        shuffled(rng, path(rng, 150, starts[1], goal), velocities=False),
    )
    samples = path(rng, 150, starts[2], goal)
    gripper = [
        ("/franka_gripper/joint_states", t + 2_000_000, message(t + 2_000_000, FINGERS, [0.04, 0.04], []))
        for t, _ in samples
    ]
    write(os.path.join(demos, "demo_2.mcap"), arm_only(samples, "/panda/joint_states") + gripper)
    split = []
    for t, q in path(rng, 150, starts[3], goal):
        split.append(("/joint_states", t, message(t, ARM[:4], q[:4], [])))
        split.append(
            ("/joint_states", t + 1_000_000, message(t + 1_000_000, ARM[4:] + FINGERS, q[4:] + [0.04, 0.04], []))
        )
    write(os.path.join(demos, "demo_3.mcap"), split)
    bag = os.path.join(demos, "bag_4")
    os.makedirs(bag, exist_ok=True)
    samples = path(rng, 150, starts[4], goal)
    write(os.path.join(bag, "bag_4_0.mcap"), shuffled(rng, samples[:75]))
    write(os.path.join(bag, "bag_4_1.mcap"), shuffled(rng, samples[75:]))
    with open(os.path.join(bag, "metadata.yaml"), "w") as f:
        f.write(
            "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: mcap\n"
            "  relative_file_paths:\n    - bag_4_0.mcap\n    - bag_4_1.mcap\n"
            f"  message_count: {len(samples)}\n"
        )

    write(
        os.path.join(explore, "explore_0.mcap"),
        shuffled(rng, path(rng, 200, offset(rng, 0.5), goal, round_trip=True, wobble=0.15)),
    )
    write(
        os.path.join(explore, "explore_1.mcap"),
        arm_only(path(rng, 200, offset(rng, 0.5), offset(rng, 0.5), wobble=0.2)),
    )

    samples = path(rng, 150, offset(rng, 0.5), goal)
    t, q = samples[40]
    q = list(q)
    q[3] = 0.3  # panda_joint4's upper limit is -0.0698 rad
    samples[40] = (t, q)
    write(os.path.join(bad, "out_of_limits.mcap"), arm_only(samples))
    for k in range(2):
        write(
            os.path.join(bad, f"return_{k}.mcap"),
            arm_only(path(rng, 150, [0.0] * 7, [g * (1.0 - 0.1 * k) for g in goal], round_trip=True)),
        )


if __name__ == "__main__":
    main()
