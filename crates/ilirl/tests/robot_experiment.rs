//! The robot experiment end to end: a small run is reproducible and consistent, its rollouts
//! reach the goal; bad recordings are clear errors from the binary.

use ilirl::robot_experiment::pipeline::{self, RobotParams};
use ilirl_io::mcap_ros2::{self, EpisodeKind, EpisodeMeta, JointSample, RecordingInfo};
use ilirl_robot::PANDA_JOINTS;
use ilirl_robot::control::plan::DemoParams;

fn small(seed: u64, dir: &std::path::Path) -> RobotParams {
    RobotParams {
        simulated_out: dir.join("demos.mcap"),
        seed,
        seeds: 3,
        demo: DemoParams {
            demos: 4,
            explorations: 2,
            exploration_waypoints: 3,
            ..DemoParams::default()
        },
        components: 8,
        restarts: 2,
        ..RobotParams::default()
    }
}

#[test]
fn small_robot_run_is_reproducible_and_consistent() {
    let dir = crate::common::tempdir().unwrap();
    let a = pipeline::run(&small(3, dir.path()), &|| {}).unwrap();
    let b = pipeline::run(&small(3, &dir.path().join("b")), &|| {}).unwrap();
    let d = &a.discretisation;
    assert_eq!(d.n_states(), 8);
    assert_eq!(a.robot.task.n_demos(), 4);
    // Every demonstration step is an available (adjacent) move; the goal is absorbing-able.
    let mdp = &a.robot.task.mdp;
    for t in &a.robot.task.demos {
        assert_eq!(t.len(), a.robot.task.horizon);
        for &(s, a) in &t.steps {
            assert!(mdp.is_available(s, a));
        }
    }
    assert!(mdp.is_available(d.goal, d.goal));
    let total: f64 = d.reward.iter().map(|w| w.abs()).sum();
    assert!(total <= 1.0 + 1e-12, "||w*||_1 = {total}");
    // Same seed, same numbers, bit for bit.
    assert_eq!(
        serde_json::to_string(&a.summary).unwrap(),
        serde_json::to_string(&b.summary).unwrap()
    );
    assert_eq!(
        d.log_likelihood.to_bits(),
        b.discretisation.log_likelihood.to_bits()
    );

    // Rollouts: the policies of the video and the final ones exist; planning with w*
    // moves along available actions; the same inputs give the same rollouts.
    let specs = ilirl::robot_experiment::rollouts::policies(&a).unwrap();
    let names: Vec<&str> = specs.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "r-cirl@1",
            "anti-r@1",
            "r-cirl@final",
            "anti-r@final",
            "random@final",
            "batch@final",
            "teacher-w*"
        ]
    );
    let moves = ilirl::robot_experiment::rollouts::planned_moves(
        mdp,
        &a.robot.task.true_weights,
        a.result.experiment.soft_vi(),
    )
    .unwrap();
    for (s, &next) in moves.iter().enumerate() {
        assert!(mdp.is_available(s, next));
    }
    assert_eq!(
        moves[d.goal], d.goal,
        "the goal is the best place to stay under w*"
    );
    let scene = ilirl_sim::SceneParams::default();
    let params = ilirl_sim::rollout::RolloutParams::default();
    let two = &specs[specs.len() - 1..];
    let r1 = ilirl::robot_experiment::rollouts::roll_out(&a, two, &scene, &params).unwrap();
    let r2 = ilirl::robot_experiment::rollouts::roll_out(&a, two, &scene, &params).unwrap();
    assert_eq!(r1.len(), 4);
    for (x, y) in r1.iter().zip(&r2) {
        assert_eq!(x.rollout.states, y.rollout.states);
        assert_eq!(x.rollout.samples, y.rollout.samples);
        assert_eq!(x.rollout.states.len(), x.rollout.moves + 1);
    }
    for x in &r1 {
        let r = &x.rollout;
        assert!(r.moves <= params.max_moves);
        assert!(r.states.iter().all(|&s| s < d.n_states()));
        // Planning with w* from a demonstration's start reaches the goal state and stays.
        assert!(
            r.reached_goal,
            "w* rollout from {} did not reach the goal: {:?}",
            x.start_episode, r.states
        );
        assert_eq!(r.states.last(), Some(&d.goal));
    }
    let c = ilirl::robot_experiment::rollouts::counts(two, &r1);
    assert_eq!(c[0].rollouts, 4);
    assert_eq!(c[0].reached_goal, 4);
}

/// Two demonstrations, the samples' halves.
fn write(path: &std::path::Path, names: &[&str], mut samples: Vec<JointSample>) {
    let second = samples.split_off(samples.len() / 2);
    let episode = |id, joints: Vec<JointSample>| mcap_ros2::Episode {
        meta: EpisodeMeta {
            id,
            kind: EpisodeKind::Demonstration,
            ball_in_cup: true,
            start_ns: joints.first().map_or(0, |s| s.stamp_ns),
            end_ns: joints.last().map_or(0, |s| s.stamp_ns),
        },
        joints,
        ball: Vec::new(),
    };
    let episodes = vec![episode(0, samples), episode(1, second)];
    let info = RecordingInfo {
        joint_names: names,
        frame_id: "panda_link0",
        seed: 0,
        generator: "test",
    };
    mcap_ros2::write_file(path, &info, &episodes).unwrap();
}

fn robot_cli(file: &std::path::Path) -> (i32, String) {
    let dir = crate::common::tempdir().unwrap();
    let out = crate::common::ilirl(&[
        "robot",
        "--recordings",
        file.to_str().unwrap(),
        "--seeds",
        "2",
        "--out",
        dir.path().join("r.rrd").to_str().unwrap(),
    ]);
    let rrd_left = dir.path().join("r.rrd").exists();
    assert!(!rrd_left, "a failed run left a recording");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn bad_recordings_are_clear_errors() {
    let dir = crate::common::tempdir().unwrap();
    let garbage = dir.path().join("garbage.mcap");
    std::fs::write(&garbage, b"not an mcap file at all").unwrap();
    let (code, err) = robot_cli(&garbage);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("garbage.mcap"), "{err}");

    // Joints misnamed: the file's joint 3 is called "elbow".
    let mut names = PANDA_JOINTS.to_vec();
    names[2] = "elbow";
    let samples: Vec<JointSample> = (0..50)
        .map(|i| JointSample {
            stamp_ns: i * 1_000_000,
            position: vec![0.1 * i as f64; 7],
            velocity: Vec::new(),
            effort: Vec::new(),
        })
        .collect();
    let misnamed = dir.path().join("misnamed.mcap");
    write(&misnamed, &names, samples.clone());
    let (code, err) = robot_cli(&misnamed);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("misnamed.mcap") && err.contains("panda_joint3"),
        "{err}"
    );

    // Too few distinct states for 40 components.
    let few: Vec<JointSample> = (0..60)
        .map(|i| JointSample {
            stamp_ns: i * 1_000_000,
            position: PANDA_JOINTS
                .iter()
                .enumerate()
                .map(|(j, _)| ilirl_robot::Q_TYPICAL[j] + 0.01 * (i % 5) as f64)
                .collect(),
            velocity: Vec::new(),
            effort: Vec::new(),
        })
        .collect();
    let path = dir.path().join("few.mcap");
    write(&path, &PANDA_JOINTS, few);
    let (code, err) = robot_cli(&path);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("few.mcap") && err.contains("distinct"),
        "{err}"
    );
}
