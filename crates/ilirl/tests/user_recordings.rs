//! A user's own robot recordings, written here with the `mcap` crate as a lab's driver would
//! write them (other topic names, subsets of the joints, shuffled names, finger joints, no
//! velocities, 100 Hz with jitter, out-of-limits samples, demonstrations returning to their
//! start, rosbag2 directories): each ends in a result or in a clear error before any work.

use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::{Path, PathBuf};

use ilirl_io::mcap_ros2::{self, McapError, ReadOptions};
use ilirl_robot::{PANDA_JOINTS, Q_TYPICAL};

use crate::common::{TempDir, tempdir};

const JS: &str = "sensor_msgs/msg/JointState";
const FINGERS: [&str; 2] = ["panda_finger_joint1", "panda_finger_joint2"];

/// A little-endian CDR `sensor_msgs/msg/JointState`.
fn joint_state(stamp_ns: u64, names: &[&str], position: &[f64], velocity: &[f64]) -> Vec<u8> {
    let mut b: Vec<u8> = vec![0, 1, 0, 0];
    let pad = |b: &mut Vec<u8>, n: usize| {
        while !(b.len() - 4).is_multiple_of(n) {
            b.push(0);
        }
    };
    let u32 = |b: &mut Vec<u8>, v: u32| {
        pad(b, 4);
        b.extend_from_slice(&v.to_le_bytes());
    };
    let string = |b: &mut Vec<u8>, s: &str| {
        u32(b, s.len() as u32 + 1);
        b.extend_from_slice(s.as_bytes());
        b.push(0);
    };
    let f64s = |b: &mut Vec<u8>, v: &[f64]| {
        u32(b, v.len() as u32);
        for x in v {
            pad(b, 8);
            b.extend_from_slice(&x.to_le_bytes());
        }
    };
    u32(&mut b, (stamp_ns / 1_000_000_000) as u32);
    u32(&mut b, (stamp_ns % 1_000_000_000) as u32);
    string(&mut b, "panda_link0");
    u32(&mut b, names.len() as u32);
    for n in names {
        string(&mut b, n);
    }
    f64s(&mut b, position);
    f64s(&mut b, velocity);
    f64s(&mut b, &[]);
    b
}

/// One message to write: topic, log time, CDR data.
type Message = (String, u64, Vec<u8>);

/// An MCAP with JointState channels on the messages' topics and no ilirl metadata.
fn mcap_bytes(messages: &[Message]) -> Vec<u8> {
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .create(Cursor::new(Vec::new()))
        .unwrap();
    let qos = BTreeMap::from([(
        "offered_qos_profiles".to_owned(),
        "- history: 3\n  depth: 0\n  reliability: 1\n  durability: 2".to_owned(),
    )]);
    let schema = w.add_schema(JS, "ros2msg", b"# user schema\n").unwrap();
    let mut channels: BTreeMap<String, u16> = BTreeMap::new();
    for (seq, (topic, log_time, data)) in messages.iter().enumerate() {
        let id = match channels.get(topic) {
            Some(id) => *id,
            None => {
                let id = w.add_channel(schema, topic, "cdr", &qos).unwrap();
                channels.insert(topic.clone(), id);
                id
            }
        };
        let header = mcap::records::MessageHeader {
            channel_id: id,
            sequence: seq as u32,
            log_time: *log_time,
            publish_time: *log_time,
        };
        w.write_to_known_channel(&header, data).unwrap();
    }
    w.finish().unwrap();
    w.into_inner().into_inner()
}

/// Direction of the start offsets (rad per unit).
const ACROSS: [f64; 7] = [1.0, 0.6, -1.0, 0.6, 1.0, -0.6, -1.0];
/// Direction of the end offsets (rad per unit).
const ALONG: [f64; 7] = [1.0, -0.6, 1.0, -0.6, 1.0, -0.6, 1.0];

/// `n` arm configurations from `Q_TYPICAL + start * ACROSS` to `Q_TYPICAL + end * ALONG` (and
/// back to the start when `round_trip`), stamped at 100 Hz with up to +-1 ms of deterministic
/// jitter.
fn path(n: usize, start: f64, end: f64, round_trip: bool) -> Vec<(u64, [f64; 7])> {
    let mut jitter = 12345u64;
    (0..n)
        .map(|i| {
            jitter = jitter
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let dt = (jitter >> 33) % 2_000_000;
            let stamp = 1_000_000_000 + i as u64 * 10_000_000 + dt;
            let mut f = i as f64 / (n - 1) as f64;
            if round_trip {
                f = 1.0 - (2.0 * f - 1.0).abs();
            }
            let mut q = Q_TYPICAL;
            for (j, v) in q.iter_mut().enumerate() {
                *v += (1.0 - f) * start * ACROSS[j] + f * end * ALONG[j];
            }
            (stamp, q)
        })
        .collect()
}

/// Every sample as one message on `/joint_states` naming the arm.
fn plain(samples: &[(u64, [f64; 7])]) -> Vec<Message> {
    samples
        .iter()
        .map(|(t, q)| {
            (
                "/joint_states".to_owned(),
                *t,
                joint_state(*t, &PANDA_JOINTS, q, &[0.0; 7]),
            )
        })
        .collect()
}

/// Shuffled names with the two finger joints, no velocities, on `topic`.
fn shuffled_with_fingers(topic: &str, samples: &[(u64, [f64; 7])]) -> Vec<Message> {
    let order = [6, 2, 0, 5, 3, 1, 4];
    samples
        .iter()
        .map(|(t, q)| {
            let mut names: Vec<&str> = order.iter().map(|&j| PANDA_JOINTS[j]).collect();
            let mut pos: Vec<f64> = order.iter().map(|&j| q[j]).collect();
            names.insert(3, FINGERS[0]);
            pos.insert(3, 0.04);
            names.push(FINGERS[1]);
            pos.push(0.04);
            (topic.to_owned(), *t, joint_state(*t, &names, &pos, &[]))
        })
        .collect()
}

/// The arm on `/panda/joint_states`, the fingers on `/franka_gripper/joint_states`.
fn separate_gripper(samples: &[(u64, [f64; 7])]) -> Vec<Message> {
    let mut out = shuffled_with_fingers("/panda/joint_states", samples);
    for (t, _) in samples {
        out.push((
            "/franka_gripper/joint_states".to_owned(),
            t + 3_000_000,
            joint_state(t + 3_000_000, &FINGERS, &[0.04, 0.04], &[]),
        ));
    }
    out
}

/// Joints 1-4 and 5-7 (plus fingers) in separate messages on one topic, `offset_ns` apart.
fn split_joints(samples: &[(u64, [f64; 7])], offset_ns: u64) -> Vec<Message> {
    let mut out = Vec::new();
    for (t, q) in samples {
        out.push((
            "/joint_states".to_owned(),
            *t,
            joint_state(*t, &PANDA_JOINTS[..4], &q[..4], &[0.0; 4]),
        ));
        let names = [
            PANDA_JOINTS[4],
            PANDA_JOINTS[5],
            PANDA_JOINTS[6],
            FINGERS[0],
        ];
        out.push((
            "/joint_states".to_owned(),
            t + offset_ns,
            joint_state(t + offset_ns, &names, &[q[4], q[5], q[6], 0.04], &[]),
        ));
    }
    out
}

fn write(dir: &TempDir, name: &str, messages: &[Message]) -> PathBuf {
    let p = dir.path().join(name);
    std::fs::write(&p, mcap_bytes(messages)).unwrap();
    p
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `ilirl robot` on a small run; returns the exit code, stdout and stderr.
fn robot(dir: &TempDir, args: &[&str]) -> (i32, String, String) {
    let rrd = dir.path().join("r.rrd");
    let mut all = vec!["robot", "--seeds", "2", "--out", s(&rrd)];
    if !args.contains(&"--components") {
        all.extend(["--components", "3"]);
    }
    all.extend_from_slice(args);
    let out = crate::common::ilirl(&all);
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Refused with exit 2 before any work (no tables printed), the error holding every `needle`.
fn refused(dir: &TempDir, args: &[&str], needles: &[&str]) {
    let (code, out, err) = robot(dir, args);
    assert_eq!(code, 2, "{args:?}: {err}");
    assert!(
        !out.contains("GMM:"),
        "{args:?} did work before failing: {out}"
    );
    for n in needles {
        assert!(err.contains(n), "{args:?}: no `{n}` in: {err}");
    }
}

#[test]
fn one_recording_without_episode_metadata_is_one_demonstration_and_refused() {
    let dir = tempdir().unwrap();
    let f = write(&dir, "one.mcap", &plain(&path(40, 0.0, 0.4, false)));
    refused(
        &dir,
        &["--recordings", s(&f)],
        &["one.mcap", "1 demonstration", "--demos FILE", "--segments"],
    );
    // Two copies of one demonstration: every strategy would tie, too.
    let g = dir.path().join("copy.mcap");
    std::fs::copy(&f, &g).unwrap();
    refused(
        &dir,
        &["--demos", s(&f), s(&g)],
        &[
            "all 2 demonstrations pass through the same states",
            "--components",
        ],
    );
}

#[test]
fn several_files_each_a_demonstration_in_a_driver_s_own_layout_run() {
    let dir = tempdir().unwrap();
    // Four demonstrations from different starts to one goal, each in another layout, plus a
    // rosbag2 directory and an exploration.
    let a = write(&dir, "a.mcap", &plain(&path(30, -0.4, 0.4, false)));
    let b = write(
        &dir,
        "b.mcap",
        &shuffled_with_fingers("/joint_states", &path(30, 0.4, 0.4, false)),
    );
    let c = write(
        &dir,
        "c.mcap",
        &separate_gripper(&path(30, 0.2, 0.4, false)),
    );
    let d = write(
        &dir,
        "d.mcap",
        &split_joints(&path(30, -0.2, 0.4, false), 1_000_000),
    );
    let bag = dir.path().join("bag");
    std::fs::create_dir(&bag).unwrap();
    std::fs::write(bag.join("metadata.yaml"), "rosbag2_bagfile_information:\n").unwrap();
    let whole = path(40, 0.0, 0.4, false);
    std::fs::write(bag.join("bag_0.mcap"), mcap_bytes(&plain(&whole[..20]))).unwrap();
    std::fs::write(bag.join("bag_1.mcap"), mcap_bytes(&plain(&whole[20..]))).unwrap();
    let e = write(&dir, "e.mcap", &plain(&path(30, -0.2, 0.2, true)));
    let summary = dir.path().join("s.json");
    let (code, out, err) = robot(
        &dir,
        &[
            "--demos",
            s(&a),
            s(&b),
            s(&c),
            s(&d),
            s(&bag),
            "--explore",
            s(&e),
            "--summary",
            s(&summary),
        ],
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("5 demonstrations"), "{out}");
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&summary).unwrap()).unwrap();
    assert_eq!(json["gmm"]["components"], 3, "{json}");
}

#[test]
fn return_to_start_demonstrations_are_refused_unless_a_goal_is_given() {
    let dir = tempdir().unwrap();
    let a = write(&dir, "a.mcap", &plain(&path(40, 0.0, 0.4, true)));
    let b = write(&dir, "b.mcap", &plain(&path(40, 0.0, -0.4, true)));
    refused(
        &dir,
        &["--demos", s(&a), s(&b)],
        &["start state of every demonstration", "--goal"],
    );
    let mut q = Q_TYPICAL;
    for (j, v) in q.iter_mut().enumerate() {
        *v += 0.4 * ALONG[j];
    }
    let goal = format!(
        "q:{}",
        q.iter()
            .map(|v| v.to_string())
            .collect::<Vec<_>>()
            .join(",")
    );
    let (code, _, err) = robot(&dir, &["--demos", s(&a), s(&b), "--goal", &goal]);
    assert_eq!(code, 0, "{err}");
    refused(
        &dir,
        &["--demos", s(&a), s(&b), "--goal", "state:3"],
        &["--goal"],
    );
    refused(
        &dir,
        &["--demos", s(&a), s(&b), "--goal", "q:1,2"],
        &["--goal", "7"],
    );
}

#[test]
fn out_of_limits_samples_are_refused_naming_file_sample_and_joint_or_clamped() {
    let dir = tempdir().unwrap();
    let a = write(&dir, "a.mcap", &plain(&path(30, -0.4, 0.4, false)));
    let mut samples = path(30, 0.4, 0.4, false);
    samples[0].1[3] = 0.5; // panda_joint4's upper limit is -0.0698 rad
    samples[7].1[3] = 0.2;
    let stamp0 = samples[0].0;
    let bad = write(&dir, "bad.mcap", &plain(&samples));
    refused(
        &dir,
        &["--demos", s(&a), s(&bad)],
        &[
            "bad.mcap",
            "2 of 30 samples",
            "message 0",
            &format!("stamp {stamp0} ns"),
            "panda_joint4 = 0.5000",
            "-0.0698",
            "--clamp-to-limits",
        ],
    );
    let (code, _, err) = robot(&dir, &["--demos", s(&a), s(&bad), "--clamp-to-limits"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("clamped 2 samples"), "{err}");
}

#[test]
fn bad_stamps_and_too_few_samples_are_refused_naming_the_file() {
    let dir = tempdir().unwrap();
    let a = write(&dir, "a.mcap", &plain(&path(30, 0.0, 0.4, false)));
    let mut samples = path(30, 0.1, 0.4, false);
    // Log times in order, header stamps not.
    let mut messages = plain(&samples);
    messages[5].2 = joint_state(samples[2].0, &PANDA_JOINTS, &samples[5].1, &[]);
    let back = write(&dir, "back.mcap", &messages);
    refused(
        &dir,
        &["--demos", s(&a), s(&back)],
        &["back.mcap", "go backwards", "message 5"],
    );
    samples.truncate(1);
    let short = write(&dir, "short.mcap", &plain(&samples));
    refused(
        &dir,
        &["--demos", s(&a), s(&short)],
        &["short.mcap", "at least 2"],
    );
}

#[test]
fn the_arm_topic_is_chosen_by_its_joints_or_named() {
    let dir = tempdir().unwrap();
    let a = write(&dir, "a.mcap", &plain(&path(30, 0.0, 0.4, false)));
    // The gripper's topic sorts first; the arm's is chosen because it names the arm's joints.
    let g = write(
        &dir,
        "g.mcap",
        &separate_gripper(&path(30, 0.1, 0.4, false)),
    );
    let rec = mcap_ros2::read_file(&g, &PANDA_JOINTS).unwrap();
    assert_eq!(rec.topic, "/panda/joint_states");
    assert_eq!(rec.samples.len(), 30);
    // Two arm topics: ambiguous, listed, until --topic chooses.
    let mut two = shuffled_with_fingers("/left/joint_states", &path(30, 0.1, 0.4, false));
    two.extend(shuffled_with_fingers(
        "/right/joint_states",
        &path(30, 0.2, 0.4, false),
    ));
    let two = write(&dir, "two.mcap", &two);
    refused(
        &dir,
        &["--demos", s(&a), s(&two)],
        &[
            "two.mcap",
            "/left/joint_states",
            "/right/joint_states",
            "--topic",
        ],
    );
    refused(
        &dir,
        &["--demos", s(&two), s(&a), "--topic", "/nope"],
        &["/nope", "/left/joint_states, /right/joint_states"],
    );
    let options = ReadOptions {
        topic: Some("/right/joint_states".to_owned()),
        ..ReadOptions::default()
    };
    let rec = mcap_ros2::read_file_with(&two, &PANDA_JOINTS, &options).unwrap();
    assert_eq!(rec.topic, "/right/joint_states");
}

#[test]
fn subsets_of_the_joints_are_merged_within_the_tolerance() {
    let samples = path(10, 0.0, 0.4, false);
    let bytes = mcap_bytes(&split_joints(&samples, 2_000_000));
    let rec = mcap_ros2::decode(&bytes, &PANDA_JOINTS).unwrap();
    assert_eq!(rec.samples.len(), 10);
    for (r, (t, q)) in rec.samples.iter().zip(&samples) {
        assert_eq!(r.stamp_ns, t + 2_000_000);
        assert_eq!(r.position, q);
        assert!(r.velocity.is_empty(), "only joints 1-4 carry velocities");
    }
    assert_eq!(rec.message_index[0], 1);
    // At 20 Hz, the halves 20 ms apart: never complete within 5 ms; the error names a missing
    // joint.
    let sparse: Vec<(u64, [f64; 7])> = samples
        .iter()
        .enumerate()
        .map(|(i, (_, q))| (1_000_000_000 + i as u64 * 50_000_000, *q))
        .collect();
    let bytes = mcap_bytes(&split_joints(&sparse, 20_000_000));
    let err = mcap_ros2::decode(&bytes, &PANDA_JOINTS).unwrap_err();
    assert!(
        matches!(&err, McapError::MissingJoint { joint, index: 0, .. } if joint == "panda_joint5"),
        "{err}"
    );
    // A wider tolerance merges them.
    let options = ReadOptions {
        merge_tolerance_ns: 25_000_000,
        ..ReadOptions::default()
    };
    let rec = mcap_ros2::decode_with(&bytes, &PANDA_JOINTS, &options).unwrap();
    assert_eq!(rec.samples.len(), 10);
    for (r, (_, q)) in rec.samples.iter().zip(&sparse) {
        assert_eq!(r.position, q);
    }
}

#[test]
fn another_driver_s_joint_names_are_mapped_with_joints_or_a_prefix() {
    let dir = tempdir().unwrap();
    let fr3: Vec<String> = (1..=7).map(|i| format!("fr3_joint{i}")).collect();
    let names: Vec<&str> = fr3.iter().map(String::as_str).collect();
    let file = |name: &str, start: f64| {
        let messages: Vec<Message> = path(30, start, 0.4, false)
            .iter()
            .map(|(t, q)| {
                (
                    "/joint_states".to_owned(),
                    *t,
                    joint_state(*t, &names, q, &[]),
                )
            })
            .collect();
        write(&dir, name, &messages)
    };
    let (a, b) = (file("a.mcap", -0.4), file("b.mcap", 0.4));
    refused(
        &dir,
        &["--demos", s(&a), s(&b)],
        &["a.mcap", "panda_joint1", "fr3_joint1"],
    );
    let (code, _, err) = robot(
        &dir,
        &["--demos", s(&a), s(&b), "--joints-prefix", "fr3_joint"],
    );
    assert_eq!(code, 0, "{err}");
    let joined = fr3.join(",");
    let (code, _, err) = robot(&dir, &["--demos", s(&a), s(&b), "--joints", &joined]);
    assert_eq!(code, 0, "{err}");
    refused(
        &dir,
        &["--demos", s(&a), s(&b), "--joints", "x,y"],
        &["--joints", "7"],
    );
}

#[test]
fn too_few_distinct_states_name_components_and_subsample() {
    let dir = tempdir().unwrap();
    let a = write(&dir, "a.mcap", &plain(&path(6, 0.0, 0.4, false)));
    let b = write(&dir, "b.mcap", &plain(&path(6, 0.1, 0.4, false)));
    let (code, _, err) = robot(
        &dir,
        &[
            "--demos",
            s(&a),
            s(&b),
            "--components",
            "40",
            "--subsample",
            "3",
        ],
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("distinct") && err.contains("--components") && err.contains("--subsample"),
        "{err}"
    );
}

#[test]
fn one_long_bag_is_cut_into_episodes_by_a_segments_file() {
    let dir = tempdir().unwrap();
    // Three demonstrations and an exploration, one after another, 10 s apart.
    let mut samples = Vec::new();
    let mut bounds = Vec::new();
    for (k, (start, end, round_trip)) in [
        (-0.4, 0.4, false),
        (0.4, 0.4, false),
        (0.0, 0.4, false),
        (-0.2, 0.2, true),
    ]
    .into_iter()
    .enumerate()
    {
        let shift = k as u64 * 10_000_000_000;
        let part: Vec<(u64, [f64; 7])> = path(30, start, end, round_trip)
            .into_iter()
            .map(|(t, q)| (t + shift, q))
            .collect();
        bounds.push((part[0].0, part[part.len() - 1].0));
        samples.extend(part);
    }
    let long = write(&dir, "long.mcap", &plain(&samples));
    let kinds = ["demo", "demo", "demo", "explore"];
    let mut csv = String::from("kind,start_s,end_s\n");
    for (k, (a, b)) in kinds.iter().zip(&bounds) {
        csv.push_str(&format!(
            "{k},{:.3},{:.3}\n",
            (*a - 500_000) as f64 / 1e9,
            (*b + 500_000) as f64 / 1e9
        ));
    }
    let csv_path = dir.path().join("segments.csv");
    std::fs::write(&csv_path, csv).unwrap();
    let (code, out, err) = robot(
        &dir,
        &["--recordings", s(&long), "--segments", s(&csv_path)],
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("3 demonstrations"), "{out}");

    let json: Vec<String> = kinds
        .iter()
        .zip(&bounds)
        .map(|(k, (a, b))| format!(r#"{{"kind": "{k}", "start_ns": {a}, "end_ns": {b}}}"#))
        .collect();
    let json_path = dir.path().join("segments.json");
    std::fs::write(&json_path, format!("[{}]", json.join(","))).unwrap();
    let (code, out, err) = robot(
        &dir,
        &["--recordings", s(&long), "--segments", s(&json_path)],
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("3 demonstrations"), "{out}");

    // A segment between the episodes holds no samples; a bad kind; no --recordings.
    let empty = dir.path().join("empty.csv");
    std::fs::write(&empty, "kind,start_ns,end_ns\ndemo,5,6\n").unwrap();
    refused(
        &dir,
        &["--recordings", s(&long), "--segments", s(&empty)],
        &["long.mcap", "segment 0", "0 samples"],
    );
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "kind,start_ns,end_ns\nteach,5,6\n").unwrap();
    refused(
        &dir,
        &["--recordings", s(&long), "--segments", s(&bad)],
        &["bad.csv", "`teach`"],
    );
    refused(
        &dir,
        &["--demos", s(&long), s(&long), "--segments", s(&bad)],
        &["--segments"],
    );
}
