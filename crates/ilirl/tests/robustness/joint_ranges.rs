//! Joint positions no joint can have (1e300 rad): the MCAP reader names the file, the joint,
//! the message and the value, and the discretiser refuses them before linfa sees them (linfa's
//! k-means++ sampler panics on the infinite distances they produce).

use ilirl_io::mcap_ros2::{
    self, Episode, EpisodeKind, EpisodeMeta, JointSample, McapError, RecordingInfo,
};
use ilirl_robot::discretise::{self, DiscretiseError, DiscretiseParams};

use crate::common::tempdir;

const NAMES: [&str; 2] = ["panda_joint1", "panda_joint4"];

#[test]
fn the_reader_refuses_a_position_no_joint_has() {
    let info = RecordingInfo {
        joint_names: &NAMES,
        frame_id: "panda_link0",
        seed: 1,
        generator: "ilirl robustness test",
    };
    let joints = (0..5u64)
        .map(|i| JointSample {
            stamp_ns: 1_000 + i,
            position: vec![0.1 * i as f64, if i == 2 { 1e300 } else { -1.0 }],
            velocity: vec![],
            effort: vec![],
        })
        .collect();
    let episode = Episode {
        meta: EpisodeMeta {
            id: 0,
            kind: EpisodeKind::Demonstration,
            ball_in_cup: true,
            start_ns: 1_000,
            end_ns: 1_004,
        },
        joints,
        ball: vec![],
    };
    let dir = tempdir().unwrap();
    let path = dir.path().join("far.mcap");
    mcap_ros2::write_file(&path, &info, &[episode]).unwrap();
    let err = mcap_ros2::read_file(&path, &NAMES).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("far.mcap")
            && msg.contains("panda_joint4")
            && msg.contains("message 2")
            && msg.contains("1e300"),
        "{msg}"
    );
    let bytes = std::fs::read(&path).unwrap();
    assert!(matches!(
        mcap_ros2::decode(&bytes, &NAMES),
        Err(McapError::PositionOutOfRange { index: 2, .. })
    ));
}

#[test]
fn the_discretiser_checks_the_range_before_linfa() {
    let states: Vec<[f64; 7]> = (0..50)
        .map(|i| std::array::from_fn(|j| 0.01 * (i * (j + 1)) as f64))
        .collect();
    for (value, out_of_range) in [(1e300, true), (-150.0, true), (f64::NAN, false)] {
        let mut bad = states.clone();
        bad[17][3] = value;
        let episodes = [discretise::Episode {
            id: 4,
            demonstration: true,
            reached_goal: true,
            states: bad,
        }];
        let params = DiscretiseParams {
            components: 3,
            restarts: 1,
            ..DiscretiseParams::default()
        };
        let err = discretise::discretise(&episodes, &params, 0).unwrap_err();
        if out_of_range {
            assert!(
                matches!(
                    err,
                    DiscretiseError::SampleOutOfRange {
                        episode_id: 4,
                        sample_index: 17,
                        joint: 3,
                        ..
                    }
                ),
                "{err}"
            );
        } else {
            assert!(
                matches!(err, DiscretiseError::NonFiniteSample { .. }),
                "{err}"
            );
        }
    }
}
