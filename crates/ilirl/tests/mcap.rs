//! MCAP joint recordings: round trip, CDR bytes, determinism, joints by name, errors, and
//! files written directly with the `mcap` crate as a user's ROS 2 recording would be.

use std::collections::BTreeMap;
use std::io::Cursor;

use ilirl_io::mcap_ros2::{
    self, Episode, EpisodeKind, EpisodeMeta, JointSample, McapError, PoseSample, RecordingInfo,
};

use crate::common::tempdir;

const NAMES: [&str; 3] = ["shoulder", "elbow", "wrist"];

fn info<'a>(names: &'a [&'a str]) -> RecordingInfo<'a> {
    RecordingInfo {
        joint_names: names,
        frame_id: "panda_link0",
        seed: 42,
        generator: "ilirl test",
    }
}

/// Two episodes with awkward values (negative zero, subnormals, large stamps, empty effort).
fn episodes() -> Vec<Episode> {
    let joint = |t: u64, k: f64| JointSample {
        stamp_ns: t,
        position: vec![k * 0.1, -0.0, 1e-310 * k],
        velocity: vec![k, 2.0 * k, f64::MIN_POSITIVE],
        effort: if t.is_multiple_of(2) {
            vec![0.5, -0.5, k]
        } else {
            vec![]
        },
    };
    let pose = |t: u64, k: f64| PoseSample {
        stamp_ns: t,
        position: [k, -k, 0.3],
        orientation_xyzw: [0.0, 0.0, (k / 10.0).sin(), (k / 10.0).cos()],
    };
    vec![
        Episode {
            meta: EpisodeMeta {
                id: 0,
                kind: EpisodeKind::Demonstration,
                ball_in_cup: true,
                start_ns: 1_000_000_000,
                end_ns: 1_040_000_000,
            },
            joints: (0..5)
                .map(|i| joint(1_000_000_000 + i * 10_000_000, i as f64))
                .collect(),
            ball: (0..3)
                .map(|i| pose(1_000_000_000 + i * 20_000_000, i as f64))
                .collect(),
        },
        Episode {
            meta: EpisodeMeta {
                id: 7,
                kind: EpisodeKind::Exploration,
                ball_in_cup: false,
                start_ns: 2_000_000_001,
                end_ns: 2_147_483_647_999_999_999,
            },
            joints: (0..4)
                .map(|i| joint(2_000_000_001 + i * 7, -(i as f64)))
                .collect(),
            ball: vec![pose(2_147_483_647_999_999_999, 3.0)],
        },
    ]
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn assert_same_joints(a: &[JointSample], b: &[JointSample]) {
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert_eq!(x.stamp_ns, y.stamp_ns);
        assert_eq!(bits(&x.position), bits(&y.position));
        assert_eq!(bits(&x.velocity), bits(&y.velocity));
        assert_eq!(bits(&x.effort), bits(&y.effort));
    }
}

// ------------------------------------------------------------------------------------------
// An independent CDR encoder and raw MCAP writer, for files "from a user's robot".
// ------------------------------------------------------------------------------------------

struct Cdr {
    buf: Vec<u8>,
    big: bool,
}

impl Cdr {
    fn new(big: bool) -> Self {
        Cdr {
            buf: vec![0, if big { 0 } else { 1 }, 0, 0],
            big,
        }
    }
    fn pad(&mut self, n: usize) {
        while !(self.buf.len() - 4).is_multiple_of(n) {
            self.buf.push(0);
        }
    }
    fn u32(&mut self, v: u32) -> &mut Self {
        self.pad(4);
        let b = if self.big {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        };
        self.buf.extend_from_slice(&b);
        self
    }
    fn f64(&mut self, v: f64) -> &mut Self {
        self.pad(8);
        let b = if self.big {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        };
        self.buf.extend_from_slice(&b);
        self
    }
    fn string(&mut self, s: &str) -> &mut Self {
        self.u32(s.len() as u32 + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
        self
    }
    fn f64s(&mut self, v: &[f64]) -> &mut Self {
        self.u32(v.len() as u32);
        v.iter().for_each(|x| {
            self.f64(*x);
        });
        self
    }
}

fn joint_state_cdr(
    big: bool,
    sec: u32,
    nanosec: u32,
    names: &[&str],
    position: &[f64],
    velocity: &[f64],
) -> Vec<u8> {
    let mut c = Cdr::new(big);
    c.u32(sec).u32(nanosec).string("base");
    c.u32(names.len() as u32);
    names.iter().for_each(|n| {
        c.string(n);
    });
    c.f64s(position).f64s(velocity).f64s(&[]);
    c.buf
}

/// An MCAP written directly with the `mcap` crate: `channels` are (topic, schema name, message
/// encoding), `messages` are (channel index, log time, data); no ilirl metadata unless given.
fn raw_mcap(
    channels: &[(&str, &str, &str)],
    messages: &[(usize, u64, Vec<u8>)],
    metadata: &[(&str, &[(&str, &str)])],
) -> Vec<u8> {
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .create(Cursor::new(Vec::new()))
        .unwrap();
    let qos = BTreeMap::from([(
        "offered_qos_profiles".to_owned(),
        "- history: 3\n  depth: 0\n  reliability: 1\n  durability: 2".to_owned(),
    )]);
    let ids: Vec<u16> = channels
        .iter()
        .map(|(topic, schema, encoding)| {
            let s = w
                .add_schema(schema, "ros2msg", b"# user schema text\n")
                .unwrap();
            w.add_channel(s, topic, encoding, &qos).unwrap()
        })
        .collect();
    for (seq, (ch, log_time, data)) in messages.iter().enumerate() {
        let header = mcap::records::MessageHeader {
            channel_id: ids[*ch],
            sequence: seq as u32,
            log_time: *log_time,
            publish_time: *log_time,
        };
        w.write_to_known_channel(&header, data).unwrap();
    }
    for (name, pairs) in metadata {
        let metadata = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        w.write_metadata(&mcap::records::Metadata {
            name: name.to_string(),
            metadata,
        })
        .unwrap();
    }
    w.finish().unwrap();
    w.into_inner().into_inner()
}

const JS: &str = "sensor_msgs/msg/JointState";

// ------------------------------------------------------------------------------------------

#[test]
fn round_trip_is_bit_exact() {
    let eps = episodes();
    let bytes = mcap_ros2::encode(&info(&NAMES), &eps).unwrap();
    let rec = mcap_ros2::decode(&bytes, &NAMES).unwrap();

    assert_eq!(rec.joint_names, NAMES);
    let joints: Vec<JointSample> = eps.iter().flat_map(|e| e.joints.clone()).collect();
    assert_same_joints(&rec.samples, &joints);
    assert!(
        rec.samples[0].position[1].is_sign_negative(),
        "-0.0 survives"
    );
    assert!(rec.samples[5].effort.is_empty(), "empty effort stays empty");

    let metas: Vec<EpisodeMeta> = eps.iter().map(|e| e.meta.clone()).collect();
    assert_eq!(rec.episodes, metas);

    let ball: Vec<PoseSample> = eps.iter().flat_map(|e| e.ball.clone()).collect();
    assert_eq!(rec.ball.len(), ball.len());
    for (a, b) in rec.ball.iter().zip(&ball) {
        assert_eq!(a.stamp_ns, b.stamp_ns);
        assert_eq!(bits(&a.position), bits(&b.position));
        assert_eq!(bits(&a.orientation_xyzw), bits(&b.orientation_xyzw));
    }
}

#[test]
fn file_layout_follows_the_ros2_profile() {
    let bytes = mcap_ros2::encode(&info(&NAMES), &episodes()).unwrap();
    // The crate's own summary reader checks the (recomputed) summary CRC.
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let mut channels: Vec<_> = summary.channels.values().collect();
    channels.sort_by_key(|c| c.id);
    let described: Vec<_> = channels
        .iter()
        .map(|c| {
            let schema = c.schema.as_ref().unwrap();
            (
                c.topic.as_str(),
                schema.name.as_str(),
                schema.encoding.as_str(),
                c.message_encoding.as_str(),
            )
        })
        .collect();
    assert_eq!(
        described,
        [
            ("/joint_states", JS, "ros2msg", "cdr"),
            (
                "/ball_pose",
                "geometry_msgs/msg/PoseStamped",
                "ros2msg",
                "cdr"
            ),
        ]
    );
    for c in &channels {
        let qos = &c.metadata["offered_qos_profiles"];
        assert!(qos.starts_with("- history: keep_last\n  depth: 10\n  reliability: reliable\n"));
        assert!(
            qos.contains("liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807")
        );
    }
    let schema = String::from_utf8(channels[0].schema.as_ref().unwrap().data.to_vec()).unwrap();
    let sep = "=".repeat(80);
    assert_eq!(
        schema,
        format!(
            "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\n\
             float64[] effort\n\n{sep}\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\n\
             string frame_id\n\n{sep}\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
        )
    );
    let stats = summary.stats.unwrap();
    assert_eq!(stats.message_count, 9 + 4);
    assert_eq!(stats.metadata_count, 3);

    // Header profile, sequence numbers per channel from 0, log = publish time, metadata.
    let mut profile = None;
    let mut seqs: BTreeMap<u16, Vec<u32>> = BTreeMap::new();
    let mut metadata = BTreeMap::new();
    for record in mcap::read::ChunkFlattener::new(&bytes).unwrap() {
        match record.unwrap() {
            mcap::records::Record::Header(h) => profile = Some(h.profile),
            mcap::records::Record::Message { header, .. } => {
                assert_eq!(header.log_time, header.publish_time);
                seqs.entry(header.channel_id)
                    .or_default()
                    .push(header.sequence);
            }
            mcap::records::Record::Metadata(m) => {
                metadata.insert(m.name, m.metadata);
            }
            _ => {}
        }
    }
    assert_eq!(profile.as_deref(), Some("ros2"));
    for s in seqs.values() {
        assert_eq!(*s, (0..s.len() as u32).collect::<Vec<_>>());
    }
    let rec = &metadata["ilirl.recording"];
    assert_eq!(rec["joint_names"], "shoulder,elbow,wrist");
    assert_eq!(rec["seed"], "42");
    assert_eq!(rec["generator"], "ilirl test");
    assert_eq!(rec["episodes"], "2");
    let ep = &metadata["ilirl.episode.7"];
    assert_eq!(ep["id"], "7");
    assert_eq!(ep["kind"], "exploration");
    assert_eq!(ep["ball_in_cup"], "false");
    assert_eq!(ep["start_ns"], "2000000001");
    assert_eq!(ep["end_ns"], "2147483647999999999");
}

#[test]
fn joint_state_cdr_bytes_match_hand_computed() {
    let names = ["j1", "j2"];
    let ep = Episode {
        meta: EpisodeMeta {
            id: 1,
            kind: EpisodeKind::Demonstration,
            ball_in_cup: false,
            start_ns: 0,
            end_ns: 2_000_000_000,
        },
        joints: vec![JointSample {
            stamp_ns: 1_500_000_000,
            position: vec![1.0, 2.0],
            velocity: vec![0.5, -0.5],
            effort: vec![],
        }],
        ball: vec![PoseSample {
            stamp_ns: 1_500_000_000,
            position: [1.0, 2.0, 3.0],
            orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
        }],
    };
    let rec_info = RecordingInfo {
        joint_names: &names,
        frame_id: "a",
        seed: 0,
        generator: "g",
    };
    let bytes = mcap_ros2::encode(&rec_info, &[ep]).unwrap();
    let mut by_topic = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        by_topic.insert(m.channel.topic.clone(), m.data.to_vec());
    }

    #[rustfmt::skip]
    let expected_joint: Vec<u8> = vec![
        0x00, 0x01, 0x00, 0x00,             // encapsulation: CDR little-endian
        0x01, 0x00, 0x00, 0x00,             // @0  stamp.sec = 1
        0x00, 0x65, 0xcd, 0x1d,             // @4  stamp.nanosec = 500_000_000
        0x02, 0x00, 0x00, 0x00,             // @8  frame_id length 2 ("a" + NUL)
        b'a', 0x00, 0x00, 0x00,             // @12 "a\0" + 2 bytes padding to 4
        0x02, 0x00, 0x00, 0x00,             // @16 name count 2
        0x03, 0x00, 0x00, 0x00,             // @20 length 3
        b'j', b'1', 0x00, 0x00,             // @24 "j1\0" + 1 byte padding
        0x03, 0x00, 0x00, 0x00,             // @28 length 3
        b'j', b'2', 0x00, 0x00,             // @32 "j2\0" + 1 byte padding
        0x02, 0x00, 0x00, 0x00,             // @36 position count 2 (next @40 is 8-aligned)
        0, 0, 0, 0, 0, 0, 0xf0, 0x3f,       // @40 1.0
        0, 0, 0, 0, 0, 0, 0x00, 0x40,       // @48 2.0
        0x02, 0x00, 0x00, 0x00,             // @56 velocity count 2
        0x00, 0x00, 0x00, 0x00,             // @60 padding to 8
        0, 0, 0, 0, 0, 0, 0xe0, 0x3f,       // @64 0.5
        0, 0, 0, 0, 0, 0, 0xe0, 0xbf,       // @72 -0.5
        0x00, 0x00, 0x00, 0x00,             // @80 effort count 0, no elements, no padding
    ];
    assert_eq!(by_topic["/joint_states"], expected_joint);

    #[rustfmt::skip]
    let expected_pose: Vec<u8> = vec![
        0x00, 0x01, 0x00, 0x00,
        0x01, 0x00, 0x00, 0x00,             // @0  sec
        0x00, 0x65, 0xcd, 0x1d,             // @4  nanosec
        0x02, 0x00, 0x00, 0x00,             // @8  frame_id length
        b'a', 0x00, 0x00, 0x00,             // @12 "a\0" + padding to 16 (8-aligned)
        0, 0, 0, 0, 0, 0, 0xf0, 0x3f,       // @16 position.x = 1
        0, 0, 0, 0, 0, 0, 0x00, 0x40,       // @24 position.y = 2
        0, 0, 0, 0, 0, 0, 0x08, 0x40,       // @32 position.z = 3
        0, 0, 0, 0, 0, 0, 0, 0,             // @40 orientation.x = 0
        0, 0, 0, 0, 0, 0, 0, 0,             // @48 y
        0, 0, 0, 0, 0, 0, 0, 0,             // @56 z
        0, 0, 0, 0, 0, 0, 0xf0, 0x3f,       // @64 w = 1
    ];
    assert_eq!(by_topic["/ball_pose"], expected_pose);
}

#[test]
fn encoding_is_deterministic() {
    let eps = episodes();
    let first = mcap_ros2::encode(&info(&NAMES), &eps).unwrap();
    // The mcap crate's summary order comes from a HashMap with a fresh seed per map, so a
    // few repetitions would catch an unsorted summary.
    for _ in 0..8 {
        assert!(mcap_ros2::encode(&info(&NAMES), &eps).unwrap() == first);
    }
}

#[test]
fn joints_are_matched_by_name() {
    // Written with a different order and an extra joint.
    let file_names = ["wrist", "gripper", "shoulder", "elbow"];
    let ep = Episode {
        meta: EpisodeMeta {
            id: 3,
            kind: EpisodeKind::Exploration,
            ball_in_cup: false,
            start_ns: 10,
            end_ns: 20,
        },
        joints: vec![
            JointSample {
                stamp_ns: 10,
                position: vec![3.0, 9.0, 1.0, 2.0],
                velocity: vec![30.0, 90.0, 10.0, 20.0],
                effort: vec![],
            },
            JointSample {
                stamp_ns: 20,
                position: vec![3.5, 9.5, 1.5, 2.5],
                velocity: vec![],
                effort: vec![-3.0, -9.0, -1.0, -2.0],
            },
        ],
        ball: vec![],
    };
    let bytes = mcap_ros2::encode(&info(&file_names), &[ep]).unwrap();
    let rec = mcap_ros2::decode(&bytes, &NAMES).unwrap();
    assert_eq!(rec.samples[0].position, [1.0, 2.0, 3.0]);
    assert_eq!(rec.samples[0].velocity, [10.0, 20.0, 30.0]);
    assert!(rec.samples[0].effort.is_empty());
    assert_eq!(rec.samples[1].position, [1.5, 2.5, 3.5]);
    assert!(rec.samples[1].velocity.is_empty());
    assert_eq!(rec.samples[1].effort, [-1.0, -2.0, -3.0]);
    assert!(rec.ball.is_empty());

    let err = mcap_ros2::decode(&bytes, &["shoulder", "ankle"]).unwrap_err();
    assert!(
        matches!(&err, McapError::MissingJoint { joint, index: 0, .. } if joint == "ankle"),
        "{err}"
    );
    let text = err.to_string();
    assert!(
        text.contains("`ankle`") && text.contains("message 0") && text.contains("gripper"),
        "{text}"
    );
}

#[test]
fn garbage_is_not_an_mcap() {
    let err = mcap_ros2::decode(b"this is not an MCAP file at all, just text", &NAMES).unwrap_err();
    assert!(matches!(err, McapError::Corrupt { .. }), "{err}");
    assert!(err.to_string().contains("not a valid MCAP file"), "{err}");

    // A real file cut short.
    let bytes = mcap_ros2::encode(&info(&NAMES), &episodes()).unwrap();
    let err = mcap_ros2::decode(&bytes[..bytes.len() / 2], &NAMES).unwrap_err();
    assert!(matches!(err, McapError::Corrupt { .. }), "{err}");
    // A flipped byte inside the compressed chunk data fails a CRC or decompression.
    let mut bad = bytes.clone();
    bad[200] ^= 0xff;
    assert!(mcap_ros2::decode(&bad, &NAMES).is_err());
}

#[test]
fn a_file_without_joint_states_lists_its_channels() {
    let bytes = raw_mcap(
        &[
            ("/chatter", "std_msgs/msg/String", "cdr"),
            ("/joint_states", JS, "json"),
        ],
        &[(0, 5, vec![0, 1, 0, 0, 1, 0, 0, 0, 0])],
        &[],
    );
    let err = mcap_ros2::decode(&bytes, &NAMES).unwrap_err();
    let text = err.to_string();
    assert!(
        matches!(err, McapError::NoJointStateChannel { .. }),
        "{text}"
    );
    assert!(
        text.contains("/chatter (std_msgs/msg/String, cdr)"),
        "{text}"
    );
    assert!(
        text.contains("/joint_states (sensor_msgs/msg/JointState, json)"),
        "{text}"
    );

    let empty = raw_mcap(&[("/joint_states", JS, "cdr")], &[], &[]);
    let err = mcap_ros2::decode(&empty, &NAMES).unwrap_err();
    assert!(matches!(err, McapError::NoSamples { .. }), "{err}");
}

#[test]
fn non_finite_position_is_an_error_naming_message_and_joint() {
    let ok = joint_state_cdr(false, 1, 0, &NAMES, &[0.0, 1.0, 2.0], &[]);
    let nan = joint_state_cdr(false, 2, 0, &NAMES, &[0.0, f64::NAN, 2.0], &[]);
    let bytes = raw_mcap(
        &[("/joint_states", JS, "cdr")],
        &[(0, 1, ok), (0, 2, nan)],
        &[],
    );
    let err = mcap_ros2::decode(&bytes, &NAMES).unwrap_err();
    assert!(
        matches!(&err, McapError::NonFinite { joint, index: 1, .. } if joint == "elbow"),
        "{err}"
    );
    assert!(
        err.to_string().contains("`elbow`") && err.to_string().contains("message 1"),
        "{err}"
    );
    // An unrequested joint may be NaN.
    assert_eq!(
        mcap_ros2::decode(&bytes, &["shoulder", "wrist"])
            .unwrap()
            .samples
            .len(),
        2
    );

    // Writing refuses non-finite positions too.
    let mut eps = episodes();
    eps[1].joints[2].position[0] = f64::INFINITY;
    let err = mcap_ros2::encode(&info(&NAMES), &eps).unwrap_err();
    assert!(
        matches!(&err, McapError::NonFiniteSample { episode: 7, index: 2, joint, .. } if joint == "shoulder"),
        "{err}"
    );
}

#[test]
fn truncated_and_foreign_cdr_are_errors() {
    let full = joint_state_cdr(false, 1, 0, &NAMES, &[0.0, 1.0, 2.0], &[]);
    for cut in [3, 10, 30, full.len() - 1] {
        let bytes = raw_mcap(
            &[("/joint_states", JS, "cdr")],
            &[(0, 1, full.clone()), (0, 2, full[..cut].to_vec())],
            &[],
        );
        let err = mcap_ros2::decode(&bytes, &NAMES).unwrap_err();
        assert!(
            matches!(&err, McapError::Truncated { topic, index: 1 } if topic == "/joint_states"),
            "cut {cut}: {err}"
        );
        assert!(
            err.to_string()
                .contains("message 1 on /joint_states is truncated"),
            "{err}"
        );
    }
    // A sequence count far beyond the data is truncation, not a huge allocation.
    let mut huge = full.clone();
    // Payload offsets: sec @0, nanosec @4, frame_id length @8, "base\0" @12, padding, names @20.
    let names_count_at = 4 + 20;
    huge[names_count_at..names_count_at + 4].copy_from_slice(&u32::MAX.to_le_bytes());
    let bytes = raw_mcap(&[("/joint_states", JS, "cdr")], &[(0, 1, huge)], &[]);
    assert!(matches!(
        mcap_ros2::decode(&bytes, &NAMES),
        Err(McapError::Truncated { index: 0, .. })
    ));

    // XCDR2 (00 07) is not plain CDR.
    let mut xcdr2 = full.clone();
    xcdr2[1] = 0x07;
    let bytes = raw_mcap(&[("/joint_states", JS, "cdr")], &[(0, 1, xcdr2)], &[]);
    let err = mcap_ros2::decode(&bytes, &NAMES).unwrap_err();
    assert!(
        matches!(
            err,
            McapError::Encapsulation {
                header: [0x00, 0x07],
                ..
            }
        ),
        "{err}"
    );

    // Position length disagreeing with the names.
    let short = joint_state_cdr(false, 1, 0, &NAMES, &[0.0, 1.0], &[]);
    let bytes = raw_mcap(&[("/joint_states", JS, "cdr")], &[(0, 1, short)], &[]);
    let err = mcap_ros2::decode(&bytes, &NAMES).unwrap_err();
    assert!(
        matches!(
            err,
            McapError::LengthMismatch {
                field: "position",
                len: 2,
                expected: 3,
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn a_user_recording_without_ilirl_metadata_is_one_episode() {
    // Big- and little-endian messages, log times out of file order, a second JointState topic,
    // header stamps differing from log times, and one unset stamp (falls back to log time).
    let m = |big, sec, ns, p: f64| {
        joint_state_cdr(
            big,
            sec,
            ns,
            &["elbow", "shoulder", "wrist"],
            &[p, p + 1.0, p + 2.0],
            &[p, p, p],
        )
    };
    let bytes = raw_mcap(
        &[
            ("/arm/joint_states", JS, "cdr"),
            ("/joint_states", JS, "cdr"),
        ],
        &[
            (1, 3_000, m(true, 3, 5, 30.0)),
            (1, 1_000, m(false, 1, 5, 10.0)),
            (0, 1_500, m(false, 9, 9, 99.0)),
            (1, 2_000, m(true, 0, 0, 20.0)),
        ],
        &[],
    );
    let rec = mcap_ros2::decode(&bytes, &NAMES).unwrap();
    let stamps: Vec<u64> = rec.samples.iter().map(|s| s.stamp_ns).collect();
    assert_eq!(stamps, [1_000_000_005, 2_000, 3_000_000_005]);
    assert_eq!(rec.samples[0].position, [11.0, 10.0, 12.0]);
    assert_eq!(rec.samples[1].position, [21.0, 20.0, 22.0]);
    assert_eq!(rec.samples[2].position, [31.0, 30.0, 32.0]);
    assert_eq!(rec.samples[2].velocity, [30.0, 30.0, 30.0]);
    assert_eq!(
        rec.episodes,
        [EpisodeMeta {
            id: 0,
            kind: EpisodeKind::Demonstration,
            ball_in_cup: false,
            start_ns: 2_000,
            end_ns: 3_000_000_005,
        }]
    );
    assert!(rec.ball.is_empty());

    // Only a non-standard topic: it is used.
    let bytes = raw_mcap(
        &[("/arm/joint_states", JS, "cdr")],
        &[(0, 7, m(false, 0, 7, 1.0))],
        &[],
    );
    let rec = mcap_ros2::decode(&bytes, &NAMES).unwrap();
    assert_eq!(rec.samples.len(), 1);
    assert_eq!(rec.episodes[0].start_ns, 7);
}

#[test]
fn bad_episode_metadata_names_the_key() {
    let msg = joint_state_cdr(false, 1, 0, &NAMES, &[0.0, 1.0, 2.0], &[]);
    let good = [
        ("id", "3"),
        ("kind", "exploration"),
        ("ball_in_cup", "true"),
        ("start_ns", "0"),
        ("end_ns", "5"),
    ];
    let cases = [
        ("ilirl.episode.3", vec![("kind", "bogus")], "kind"),
        (
            "ilirl.episode.3",
            vec![("ball_in_cup", "yes")],
            "ball_in_cup",
        ),
        ("ilirl.episode.4", vec![], "id"),
        ("ilirl.episode.3", vec![("end_ns", "-1")], "end_ns"),
    ];
    for (name, overrides, key) in cases {
        let mut pairs: BTreeMap<&str, &str> = good.into_iter().collect();
        pairs.extend(overrides);
        let pairs: Vec<(&str, &str)> = pairs.into_iter().collect();
        let bytes = raw_mcap(
            &[("/joint_states", JS, "cdr")],
            &[(0, 1, msg.clone())],
            &[(name, &pairs)],
        );
        let err = mcap_ros2::decode(&bytes, &NAMES).unwrap_err();
        assert!(
            matches!(&err, McapError::BadEpisodeMetadata { key: k, .. } if *k == key),
            "{err}"
        );
        assert!(err.to_string().contains(&format!("key `{key}`")), "{err}");
    }
    let missing: Vec<(&str, &str)> = good.into_iter().filter(|(k, _)| *k != "start_ns").collect();
    let bytes = raw_mcap(
        &[("/joint_states", JS, "cdr")],
        &[(0, 1, msg)],
        &[("ilirl.episode.3", &missing)],
    );
    let err = mcap_ros2::decode(&bytes, &NAMES).unwrap_err();
    assert!(
        err.to_string().contains("key `start_ns` is missing"),
        "{err}"
    );
}

#[test]
fn encode_rejects_inconsistent_input() {
    let mut eps = episodes();
    eps[0].joints[1].velocity.pop();
    let err = mcap_ros2::encode(&info(&NAMES), &eps).unwrap_err();
    assert!(
        matches!(
            err,
            McapError::SampleLength {
                episode: 0,
                index: 1,
                field: "velocity",
                len: 2,
                expected: 3
            }
        ),
        "{err}"
    );

    let mut eps = episodes();
    eps[0].ball[2].stamp_ns = 5;
    let err = mcap_ros2::encode(&info(&NAMES), &eps).unwrap_err();
    assert!(
        matches!(
            err,
            McapError::OutsideEpisode {
                episode: 0,
                what: "ball pose",
                index: 2,
                ..
            }
        ),
        "{err}"
    );

    let mut eps = episodes();
    eps[1].meta.id = 0;
    assert!(matches!(
        mcap_ros2::encode(&info(&NAMES), &eps),
        Err(McapError::DuplicateEpisode { id: 0 })
    ));

    let err = mcap_ros2::encode(&info(&["a,b"]), &[]).unwrap_err();
    assert!(matches!(err, McapError::InvalidName { .. }), "{err}");
    let mut eps = episodes();
    eps[1].joints[0].stamp_ns = 2_147_483_648_000_000_000;
    eps[1].meta.end_ns = u64::MAX;
    assert!(matches!(
        mcap_ros2::encode(&info(&NAMES), &eps),
        Err(McapError::StampOutOfRange { .. })
    ));
    assert!(matches!(
        mcap_ros2::decode(&[], &[]),
        Err(McapError::NoJoints)
    ));
}

#[test]
fn write_file_then_read_file() {
    let dir = tempdir().unwrap();
    let path = dir.path().join("sub").join("rec.mcap");
    let eps = episodes();
    mcap_ros2::write_file(&path, &info(&NAMES), &eps).unwrap();
    let rec = mcap_ros2::read_file(&path, &NAMES).unwrap();
    let joints: Vec<JointSample> = eps.iter().flat_map(|e| e.joints.clone()).collect();
    assert_same_joints(&rec.samples, &joints);
    assert_eq!(rec.episodes.len(), 2);
    assert_eq!(
        std::fs::read(&path).unwrap(),
        mcap_ros2::encode(&info(&NAMES), &eps).unwrap()
    );

    let garbage = dir.path().join("garbage.mcap");
    std::fs::write(&garbage, b"\x89MCAP0\r\nnot really").unwrap();
    let err = mcap_ros2::read_file(&garbage, &NAMES)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("garbage.mcap") && err.contains("not a valid MCAP file"),
        "{err}"
    );

    let missing = dir.path().join("missing.mcap");
    let err = mcap_ros2::read_file(&missing, &NAMES)
        .unwrap_err()
        .to_string();
    assert!(err.contains("missing.mcap"), "{err}");

    // A failed encode leaves no file behind.
    let mut bad = episodes();
    bad[0].joints[0].position.clear();
    let out = dir.path().join("bad.mcap");
    let err = mcap_ros2::write_file(&out, &info(&NAMES), &bad).unwrap_err();
    assert!(format!("{err:#}").contains("bad.mcap"), "{err:#}");
    assert!(!out.exists());
}

#[test]
fn episode_kind_names_round_trip() {
    for kind in [EpisodeKind::Exploration, EpisodeKind::Demonstration] {
        assert_eq!(EpisodeKind::parse(kind.as_str()), Some(kind));
    }
    assert_eq!(EpisodeKind::parse("Exploration"), None);
}
