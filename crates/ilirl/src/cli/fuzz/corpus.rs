//! The seed inputs of `ilirl fuzz`, generated in-process from our own writers, each weighted
//! (small seeds are drawn more often: they run faster and an edit means more in them):
//! - MDP JSON: `ilirl mdp export` of hanoi and grid1 (`mdp_json::to_json` of the core's
//!   tasks), and small random MDPs with and without horizon, weights and demonstrations;
//! - `.rrd`: a one-seed grid1 experiment as `ilirl experiment --out` writes it, the robot
//!   scene as `ilirl simulate --rrd` starts it, and a recording of properties only; each also
//!   without ilirl's checksum message (as rerun itself writes files);
//! - MCAP: `mcap_ros2::encode` of two episodes (zstd chunks), the same with its CRCs zeroed, and
//!   two written by hand without compression (a user's bag of messages, no metadata; and one
//!   stored chunk with ilirl's episode metadata), so that edits reach the records and the CDR;
//! - URDF: the embedded `panda_spoon.urdf`, and the same without its comments.

use std::path::Path;

use anyhow::Context as _;
use ndarray::Array3;
use rand::Rng as _;

use super::Reader;
use super::mutate::{self, Format};
use crate::experiment::{ExperimentParams, rerun_log, run, summary};
use ilirl_core::env::{EnvName, Variant, build_task};
use ilirl_core::irl::{Horizon, SoftViParams};
use ilirl_core::mdp::{MdpBuilder, Trajectory};
use ilirl_io::mcap_ros2::{
    self, Episode, EpisodeKind, EpisodeMeta, JointSample, PoseSample, RecordingInfo,
};
use ilirl_io::mdp_json;
use ilirl_record::Recorder;

/// One seed input.
pub struct Seed {
    pub name: &'static str,
    pub bytes: Vec<u8>,
    /// Relative probability of being drawn.
    pub weight: u32,
}

/// The format-aware edits a reader's inputs get.
pub fn format(reader: Reader) -> Format {
    match reader {
        Reader::MdpJson => Format::Json,
        Reader::Rrd => Format::Rrd,
        Reader::Mcap => Format::Mcap,
        Reader::Urdf => Format::Xml,
    }
}

/// The seeds of `reader`; `dir` is a scratch directory (the `.rrd` writer needs files).
pub fn seeds(reader: Reader, dir: &Path) -> anyhow::Result<Vec<Seed>> {
    match reader {
        Reader::MdpJson => mdp_seeds(),
        Reader::Rrd => rrd_seeds(dir),
        Reader::Mcap => mcap_seeds(),
        Reader::Urdf => Ok(urdf_seeds()),
    }
}

// ------------------------------------------------------------------------------------------
// MDP JSON
// ------------------------------------------------------------------------------------------

fn export(env: EnvName) -> anyhow::Result<Vec<u8>> {
    let task = build_task(env, Variant::default(), SoftViParams::default().check()?, 0)?;
    let doc = mdp_json::to_json(
        &task.mdp,
        Horizon::Finite(task.horizon),
        Some(&task.true_weights),
        &task.demos,
    );
    Ok(serde_json::to_vec(&doc)?)
}

/// A random MDP of `n` states, `a` actions and `d` features (as the tests' `random_mdp`), its
/// document with or without the optional parts.
fn small_mdp(seed: u64, n: usize, a: usize, d: usize, extras: bool) -> anyhow::Result<Vec<u8>> {
    let mut rng = ilirl_core::seed::stream(seed, "fuzz-seed-mdp", 0);
    let features = Array3::from_shape_fn((n, a, d), |_| rng.gen_range(-1.0..1.0));
    let mut transitions = Vec::new();
    for s in 0..n {
        for b in 0..a {
            if b > 0 && rng.gen_bool(0.3) {
                continue;
            }
            let k = rng.gen_range(1..=3.min(n));
            for _ in 0..k {
                transitions.push((s, b, rng.gen_range(0..n), 1.0 / k as f64));
            }
        }
    }
    let mut start = vec![0.0; n];
    start[0] = 0.5;
    start[n - 1] += 0.5;
    let mdp = MdpBuilder {
        n_states: n,
        n_actions: a,
        gamma: 0.9,
        features,
        transitions,
        start,
    }
    .build()?;
    let demos: Vec<Trajectory> = if extras {
        (0..2)
            .map(|k| Trajectory {
                steps: (0..3).map(|t| ((k + t) % n, 0)).collect(),
            })
            .collect()
    } else {
        Vec::new()
    };
    let weights: Vec<f64> = (0..d).map(|i| i as f64 / d as f64 - 0.5).collect();
    let doc = mdp_json::to_json(
        &mdp,
        if extras {
            Horizon::Finite(3)
        } else {
            Horizon::Infinite
        },
        extras.then_some(weights.as_slice()),
        &demos,
    );
    Ok(serde_json::to_vec(&doc)?)
}

fn mdp_seeds() -> anyhow::Result<Vec<Seed>> {
    Ok(vec![
        Seed {
            name: "mdp export hanoi",
            bytes: export(EnvName::Hanoi)?,
            weight: 2,
        },
        Seed {
            name: "mdp export grid1",
            bytes: export(EnvName::Grid1)?,
            weight: 1,
        },
        Seed {
            name: "random 1 state 1 action",
            bytes: small_mdp(1, 1, 1, 1, false)?,
            weight: 6,
        },
        Seed {
            name: "random 3 states 2 actions, demonstrations",
            bytes: small_mdp(2, 3, 2, 2, true)?,
            weight: 12,
        },
        Seed {
            name: "random 6 states 3 actions",
            bytes: small_mdp(3, 6, 3, 4, false)?,
            weight: 8,
        },
        Seed {
            name: "random 12 states 4 actions, demonstrations",
            bytes: small_mdp(4, 12, 4, 3, true)?,
            weight: 8,
        },
    ])
}

// ------------------------------------------------------------------------------------------
// .rrd
// ------------------------------------------------------------------------------------------

/// `ilirl experiment --env grid1 --strategies batch --seeds 1 --out`, in-process.
fn experiment_rrd(path: &Path) -> anyhow::Result<()> {
    let experiment = ExperimentParams {
        strategies: vec!["batch".into()],
        seeds: 1,
        keep_weights: true,
        ..ExperimentParams::new("grid1")
    }
    .check()?;
    let result = run(&experiment, &|| {})?;
    let summary = summary::summarise(&result);
    let (_, label) = rerun_log::prefix_and_label(&experiment);
    let layout = [rerun_log::layout_entry(
        &experiment,
        String::new(),
        label.clone(),
    )];
    let recorder = Recorder::create(
        path,
        "ilirl-fuzz-seed-experiment",
        "ilirl fuzz seed",
        ilirl_record::log::blueprint(&layout),
    )?;
    recorder.log_properties("experiment", 0, "{}")?;
    rerun_log::record_experiment(&recorder, "", &label, &result, &summary)?;
    recorder.log_tables("| a | b |\n|---|---|\n| 1 | 2 |\n")?;
    recorder.finish()
}

/// The robot scene as `ilirl simulate --rrd` logs it before the episodes.
fn scene_rrd(path: &Path) -> anyhow::Result<()> {
    let recorder = Recorder::create(
        path,
        "ilirl-fuzz-seed-scene",
        "ilirl fuzz seed",
        ilirl_record::robot::blueprint(),
    )?;
    recorder.log_properties("simulate", 0, "{}")?;
    ilirl_record::robot::log_scene(&recorder, &ilirl_sim::SceneParams::default().workspace())?;
    recorder.finish()
}

fn properties_rrd(path: &Path) -> anyhow::Result<()> {
    let recorder = Recorder::create(
        path,
        "ilirl-fuzz-seed-properties",
        "ilirl fuzz seed",
        ilirl_record::log::blueprint(&[]),
    )?;
    recorder.log_properties("fuzz", 7, "{\"x\": 1}")?;
    recorder.finish()
}

fn rrd_seeds(dir: &Path) -> anyhow::Result<Vec<Seed>> {
    let mut out = Vec::new();
    type Writer = fn(&Path) -> anyhow::Result<()>;
    let writers: [(&'static str, &'static str, Writer, u32); 3] = [
        ("experiment", "experiment, no checksum", experiment_rrd, 3),
        ("robot scene", "robot scene, no checksum", scene_rrd, 2),
        ("properties", "properties, no checksum", properties_rrd, 3),
    ];
    for (name, stripped, write, weight) in writers {
        let path = dir.join("seed.rrd");
        write(&path).with_context(|| format!("writing the {name} seed"))?;
        let bytes = std::fs::read(&path)?;
        let mut without = bytes.clone();
        mutate::rrd::strip_checksum(&mut without);
        out.push(Seed {
            name,
            bytes,
            weight,
        });
        out.push(Seed {
            name: stripped,
            bytes: without,
            weight,
        });
    }
    Ok(out)
}

// ------------------------------------------------------------------------------------------
// MCAP
// ------------------------------------------------------------------------------------------

fn joint_sample(t: u64, k: f64) -> JointSample {
    JointSample {
        stamp_ns: t,
        position: (0..7).map(|j| 0.1 * k - 0.05 * j as f64).collect(),
        velocity: if (k as u64).is_multiple_of(2) {
            vec![0.5; 7]
        } else {
            Vec::new()
        },
        effort: Vec::new(),
    }
}

fn encoded() -> anyhow::Result<Vec<u8>> {
    let info = RecordingInfo {
        joint_names: &ilirl_robot::PANDA_JOINTS,
        frame_id: ilirl_robot::BASE_LINK,
        seed: 3,
        generator: "ilirl fuzz",
    };
    let episode = |id: u32, start: u64, kind| Episode {
        meta: EpisodeMeta {
            id,
            kind,
            ball_in_cup: id == 0,
            start_ns: start,
            end_ns: start + 50_000_000,
        },
        joints: (0..6)
            .map(|i| joint_sample(start + i * 10_000_000, i as f64))
            .collect(),
        ball: (0..2)
            .map(|i| PoseSample {
                stamp_ns: start + i * 20_000_000,
                position: [0.4, 0.1 * i as f64, 0.3],
                orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
            })
            .collect(),
    };
    let episodes = [
        episode(0, 1_000_000_000, EpisodeKind::Demonstration),
        episode(1, 2_000_000_000, EpisodeKind::Exploration),
    ];
    Ok(mcap_ros2::encode(&info, &episodes)?)
}

/// MCAP records written by hand (the spec's layout), without compression.
mod hand {
    pub fn string(b: &mut Vec<u8>, s: &str) {
        b.extend_from_slice(&(s.len() as u32).to_le_bytes());
        b.extend_from_slice(s.as_bytes());
    }

    pub fn map(b: &mut Vec<u8>, entries: &[(&str, &str)]) {
        let mut m = Vec::new();
        for (k, v) in entries {
            string(&mut m, k);
            string(&mut m, v);
        }
        b.extend_from_slice(&(m.len() as u32).to_le_bytes());
        b.extend_from_slice(&m);
    }

    pub fn record(out: &mut Vec<u8>, op: u8, body: &[u8]) {
        out.push(op);
        out.extend_from_slice(&(body.len() as u64).to_le_bytes());
        out.extend_from_slice(body);
    }

    pub fn schema(id: u16, name: &str, text: &str) -> Vec<u8> {
        let mut b = id.to_le_bytes().to_vec();
        string(&mut b, name);
        string(&mut b, "ros2msg");
        string(&mut b, text);
        b
    }

    pub fn channel(id: u16, schema: u16, topic: &str, qos: &str) -> Vec<u8> {
        let mut b = id.to_le_bytes().to_vec();
        b.extend_from_slice(&schema.to_le_bytes());
        string(&mut b, topic);
        string(&mut b, "cdr");
        map(&mut b, &[("offered_qos_profiles", qos)]);
        b
    }

    pub fn message(channel: u16, sequence: u32, time: u64, data: &[u8]) -> Vec<u8> {
        let mut b = channel.to_le_bytes().to_vec();
        b.extend_from_slice(&sequence.to_le_bytes());
        b.extend_from_slice(&time.to_le_bytes());
        b.extend_from_slice(&time.to_le_bytes());
        b.extend_from_slice(data);
        b
    }

    /// Little-endian plain CDR, aligned from the payload's start (after the 4-byte header).
    pub struct Cdr(pub Vec<u8>);

    impl Cdr {
        pub fn new() -> Cdr {
            Cdr(vec![0, 1, 0, 0])
        }
        fn align(&mut self, n: usize) {
            while !(self.0.len() - 4).is_multiple_of(n) {
                self.0.push(0);
            }
        }
        pub fn u32(&mut self, v: u32) {
            self.align(4);
            self.0.extend_from_slice(&v.to_le_bytes());
        }
        pub fn f64(&mut self, v: f64) {
            self.align(8);
            self.0.extend_from_slice(&v.to_le_bytes());
        }
        pub fn string(&mut self, s: &str) {
            self.u32(s.len() as u32 + 1);
            self.0.extend_from_slice(s.as_bytes());
            self.0.push(0);
        }
        pub fn header(&mut self, stamp_ns: u64, frame: &str) {
            self.u32((stamp_ns / 1_000_000_000) as u32);
            self.u32((stamp_ns % 1_000_000_000) as u32);
            self.string(frame);
        }
        pub fn f64s(&mut self, v: &[f64]) {
            self.u32(v.len() as u32);
            for &x in v {
                self.f64(x);
            }
        }
    }
}

fn joint_state_cdr(stamp_ns: u64, names: &[&str], position: &[f64], velocity: &[f64]) -> Vec<u8> {
    let mut c = hand::Cdr::new();
    c.header(stamp_ns, "panda_link0");
    c.u32(names.len() as u32);
    for n in names {
        c.string(n);
    }
    c.f64s(position);
    c.f64s(velocity);
    c.f64s(&[]);
    c.0
}

fn pose_cdr(stamp_ns: u64, p: [f64; 7]) -> Vec<u8> {
    let mut c = hand::Cdr::new();
    c.header(stamp_ns, "panda_link0");
    for x in p {
        c.f64(x);
    }
    c.0
}

/// A recording as a user's ROS 2 bag might hold it: no chunks, no metadata, no summary, the
/// joints in another order with one more, and an unrelated topic.
fn hand_plain() -> Vec<u8> {
    let names = [
        "panda_finger_joint1",
        "panda_joint7",
        "panda_joint6",
        "panda_joint5",
        "panda_joint4",
        "panda_joint3",
        "panda_joint2",
        "panda_joint1",
    ];
    let qos = mcap_ros2::offered_qos_profiles();
    let mut out = mcap_magic();
    let mut header = Vec::new();
    hand::string(&mut header, "ros2");
    hand::string(&mut header, "a user");
    hand::record(&mut out, 0x01, &header);
    let schema = mcap_ros2::joint_state_schema();
    hand::record(
        &mut out,
        0x03,
        &hand::schema(1, mcap_ros2::JOINT_STATE_SCHEMA, &schema),
    );
    hand::record(
        &mut out,
        0x04,
        &hand::channel(3, 1, "/arm/joint_states", &qos),
    );
    hand::record(&mut out, 0x04, &hand::channel(4, 0, "/rosout", ""));
    for i in 0..4u32 {
        let t = 5_000_000_000 + u64::from(i) * 1_000_000;
        let position: Vec<f64> = (0..8)
            .map(|j| 0.01 * f64::from(i) - 0.2 * j as f64)
            .collect();
        let velocity = if i % 2 == 0 { vec![0.1; 8] } else { Vec::new() };
        let data = joint_state_cdr(t, &names, &position, &velocity);
        hand::record(&mut out, 0x05, &hand::message(3, i, t, &data));
        hand::record(&mut out, 0x05, &hand::message(4, i, t, b"log line"));
    }
    finish_mcap(out)
}

/// Schemas, channels and messages in one stored (uncompressed) chunk, with ilirl's metadata
/// and a ball pose topic.
fn hand_chunked() -> Vec<u8> {
    let names = ilirl_robot::PANDA_JOINTS;
    let qos = mcap_ros2::offered_qos_profiles();
    let mut records = Vec::new();
    let joint = mcap_ros2::joint_state_schema();
    let pose = mcap_ros2::pose_stamped_schema();
    hand::record(
        &mut records,
        0x03,
        &hand::schema(1, mcap_ros2::JOINT_STATE_SCHEMA, &joint),
    );
    hand::record(
        &mut records,
        0x03,
        &hand::schema(2, mcap_ros2::POSE_STAMPED_SCHEMA, &pose),
    );
    hand::record(
        &mut records,
        0x04,
        &hand::channel(1, 1, mcap_ros2::JOINT_STATE_TOPIC, &qos),
    );
    hand::record(
        &mut records,
        0x04,
        &hand::channel(2, 2, mcap_ros2::BALL_POSE_TOPIC, &qos),
    );
    let (first, last) = (1_000_000_000u64, 1_030_000_000u64);
    for i in 0..4u32 {
        let t = first + u64::from(i) * 10_000_000;
        let position: Vec<f64> = (0..7)
            .map(|j| 0.3 - 0.1 * j as f64 + 0.01 * f64::from(i))
            .collect();
        let data = joint_state_cdr(t, &names, &position, &[0.0; 7]);
        hand::record(&mut records, 0x05, &hand::message(1, i, t, &data));
        let ball = pose_cdr(t, [0.4, 0.0, 0.3, 0.0, 0.0, 0.0, 1.0]);
        hand::record(&mut records, 0x05, &hand::message(2, i, t, &ball));
    }
    let mut chunk = Vec::new();
    chunk.extend_from_slice(&first.to_le_bytes());
    chunk.extend_from_slice(&last.to_le_bytes());
    chunk.extend_from_slice(&(records.len() as u64).to_le_bytes());
    chunk.extend_from_slice(&crc32fast::hash(&records).to_le_bytes());
    hand::string(&mut chunk, "");
    chunk.extend_from_slice(&(records.len() as u64).to_le_bytes());
    chunk.extend_from_slice(&records);

    let mut out = mcap_magic();
    let mut header = Vec::new();
    hand::string(&mut header, "ros2");
    hand::string(&mut header, "ilirl fuzz");
    hand::record(&mut out, 0x01, &header);
    hand::record(&mut out, 0x06, &chunk);
    let mut meta = Vec::new();
    hand::string(&mut meta, "ilirl.episode.0");
    let (start, end) = (first.to_string(), last.to_string());
    hand::map(
        &mut meta,
        &[
            ("ball_in_cup", "true"),
            ("end_ns", &end),
            ("id", "0"),
            ("kind", "demonstration"),
            ("start_ns", &start),
        ],
    );
    hand::record(&mut out, 0x0c, &meta);
    finish_mcap(out)
}

fn mcap_magic() -> Vec<u8> {
    b"\x89MCAP0\r\n".to_vec()
}

/// Data end (its CRC over everything before it), an empty summary, the footer and the magic.
fn finish_mcap(mut out: Vec<u8>) -> Vec<u8> {
    let crc = crc32fast::hash(&out);
    hand::record(&mut out, 0x0f, &crc.to_le_bytes());
    hand::record(&mut out, 0x02, &[0u8; 20]);
    out.extend_from_slice(&mcap_magic());
    out
}

fn mcap_seeds() -> anyhow::Result<Vec<Seed>> {
    let bytes = encoded()?;
    let mut no_crc = bytes.clone();
    mutate::mcap::zero_crcs(&mut no_crc);
    Ok(vec![
        Seed {
            name: "mcap_ros2::encode, zstd",
            bytes,
            weight: 3,
        },
        Seed {
            name: "mcap_ros2::encode, CRCs zeroed",
            bytes: no_crc,
            weight: 3,
        },
        Seed {
            name: "by hand: a user's bag, no chunks",
            bytes: hand_plain(),
            weight: 4,
        },
        Seed {
            name: "by hand: one stored chunk, episode metadata",
            bytes: hand_chunked(),
            weight: 4,
        },
    ])
}

// ------------------------------------------------------------------------------------------
// URDF
// ------------------------------------------------------------------------------------------

/// `text` without its `<!-- -->` comments.
fn without_comments(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(start) = rest.find("<!--") {
        out.push_str(rest.get(..start).unwrap_or_default());
        match rest.get(start..).and_then(|r| r.find("-->")) {
            Some(end) => rest = rest.get(start + end + 3..).unwrap_or_default(),
            None => rest = "",
        }
    }
    out.push_str(rest);
    out
}

fn urdf_seeds() -> Vec<Seed> {
    vec![
        Seed {
            name: "panda_spoon.urdf",
            bytes: ilirl_robot::PANDA_SPOON_URDF.as_bytes().to_vec(),
            weight: 1,
        },
        Seed {
            name: "panda_spoon.urdf without comments",
            bytes: without_comments(ilirl_robot::PANDA_SPOON_URDF).into_bytes(),
            weight: 3,
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use ilirl_record::read::{Checksum, RrdScalars};

    /// Every data message of every `.rrd` seed rewritten (LZ4 literals, new protobuf and
    /// lengths) without an edit, then repaired: the file still opens, its checksum verified.
    #[test]
    fn rrd_messages_rewritten_and_repaired_still_verify() {
        let dir = std::env::temp_dir().join(format!("ilirl-fuzz-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for seed in rrd_seeds(&dir).unwrap() {
            let frames = mutate::rrd::frames(&seed.bytes);
            for (i, frame) in frames
                .iter()
                .enumerate()
                .filter(|(_, f)| f.kind == 2)
                .step_by(3)
            {
                let mut bytes = seed.bytes.clone();
                assert!(
                    mutate::rrd::rewrite_arrow(&mut bytes, *frame, |_| {}),
                    "{} {i}",
                    seed.name
                );
                mutate::rrd::repair(&mut bytes);
                let path = dir.join("rewritten.rrd");
                std::fs::write(&path, &bytes).unwrap();
                let rrd = RrdScalars::open(&path)
                    .unwrap_or_else(|e| panic!("{} message {i}: {e}", seed.name));
                let stripped = seed.name.contains("no checksum");
                assert_eq!(
                    matches!(rrd.integrity().checksum, Checksum::Verified { .. }),
                    !stripped,
                    "{}",
                    seed.name
                );
            }
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
