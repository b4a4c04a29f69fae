//! The scripted demonstrator in the simulator: delivered balls within the constraints, the same
//! MCAP bytes for the same seed, errors for a malformed URDF and impossible settings.

use ilirl::robot_experiment::demos;
use ilirl_io::mcap_ros2;
use ilirl_robot::PANDA_JOINTS;
use ilirl_robot::control::plan::{DemoParams, Planner, plan_demonstration, plan_exploration};
use ilirl_robot::episode::{EpisodeKind, Phase};
use ilirl_robot::{Ik, tilt_rad};
use ilirl_sim::SceneParams;
use ilirl_sim::demo::record_session;

fn small() -> DemoParams {
    DemoParams {
        demos: 4,
        explorations: 1,
        exploration_waypoints: 3,
        ..DemoParams::default()
    }
}

#[test]
fn demonstrations_deliver_the_ball_and_respect_the_constraints() {
    let scene = SceneParams::default();
    let session = record_session(&scene, &small(), 5).unwrap();
    let c = session.counts();
    assert_eq!((c.demonstrations, c.explorations), (4, 1));
    assert_eq!(c.in_cup, 4, "{c:?}");
    assert_eq!(c.dropped_in_transit, 0, "{c:?}");
    assert_eq!(c.out_of_limits, 0, "{c:?}");
    assert!(c.max_transit_tilt_deg < 10.0, "{c:?}");
    assert!(c.min_clearance_m >= 0.02, "{c:?}");
    let chain = ilirl_robot::panda_chain().unwrap();
    for e in &session.episodes {
        // Samples are 60 Hz, in time order, within the joint limits, and a demonstration
        // goes settle -> transit -> tip -> hold.
        assert!(e.samples.windows(2).all(|w| w[1].t_secs > w[0].t_secs));
        for s in &e.samples {
            chain.check_limits(&s.q_rad).unwrap();
        }
        let phases: Vec<Phase> = e
            .samples
            .iter()
            .map(|s| s.phase)
            .fold(Vec::new(), |mut v, p| {
                if v.last() != Some(&p) {
                    v.push(p);
                }
                v
            });
        match e.kind {
            EpisodeKind::Demonstration => assert_eq!(
                phases,
                [Phase::Settle, Phase::Transit, Phase::Tip, Phase::Hold]
            ),
            EpisodeKind::Exploration => {
                assert_eq!(phases, [Phase::Settle, Phase::Transit]);
                // Exploration keeps the spoon level the whole time.
                assert!(e.samples.iter().all(|s| s.tilt_deg < 10.0));
            }
        }
    }
}

#[test]
fn same_seed_same_mcap_bytes_and_the_file_reads_back() {
    let scene = SceneParams::default();
    let a = record_session(&scene, &small(), 11).unwrap();
    let b = record_session(&scene, &small(), 11).unwrap();
    let c = record_session(&scene, &small(), 12).unwrap();
    let dir = crate::common::tempdir().unwrap();
    let (pa, pb, pc) = (
        dir.path().join("a.mcap"),
        dir.path().join("b.mcap"),
        dir.path().join("c.mcap"),
    );
    demos::write_mcap(&pa, &a, 11).unwrap();
    demos::write_mcap(&pb, &b, 11).unwrap();
    demos::write_mcap(&pc, &c, 12).unwrap();
    let (ba, bb, bc) = (
        std::fs::read(&pa).unwrap(),
        std::fs::read(&pb).unwrap(),
        std::fs::read(&pc).unwrap(),
    );
    assert!(ba == bb, "same seed, different bytes");
    assert!(ba != bc, "another seed gave the same recording");
    let back = mcap_ros2::read_file(&pa, &PANDA_JOINTS).unwrap();
    assert_eq!(back.episodes.len(), 5);
    let total: usize = a.episodes.iter().map(|e| e.samples.len()).sum();
    assert_eq!(back.samples.len(), total);
    // Positions come back bit for bit, in order.
    let first = &a.episodes[0].samples[0];
    assert_eq!(back.samples[0].position, first.q_rad.to_vec());
    for (meta, e) in back.episodes.iter().zip(&a.episodes) {
        assert_eq!(meta.id, e.id);
        assert_eq!(meta.ball_in_cup, e.ball_in_cup);
        assert_eq!(
            meta.kind == mcap_ros2::EpisodeKind::Demonstration,
            e.kind == EpisodeKind::Demonstration
        );
    }
}

#[test]
fn simulate_names_a_malformed_urdf_file_and_element() {
    let dir = crate::common::tempdir().unwrap();
    let bad = dir.path().join("broken.urdf");
    let text = ilirl_robot::PANDA_SPOON_URDF.replacen(
        r#"<joint name="panda_joint4" type="revolute">"#,
        r#"<joint name="panda_joint4b" type="revolute">"#,
        1,
    );
    std::fs::write(&bad, text).unwrap();
    let mcap = dir.path().join("out.mcap");
    let out = crate::common::ilirl(&[
        "simulate",
        "--demos",
        "1",
        "--explorations",
        "0",
        "--urdf",
        bad.to_str().unwrap(),
        "--out",
        mcap.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("broken.urdf") && err.contains("panda_joint4"),
        "{err}"
    );
    assert!(!mcap.exists(), "a failed run wrote its output");
    let out = crate::common::ilirl(&[
        "simulate",
        "--urdf",
        dir.path().join("missing.urdf").to_str().unwrap(),
        "--out",
        mcap.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("missing.urdf"), "{err}");
}

#[test]
fn impossible_session_parameters_are_errors() {
    let scene = SceneParams::default();
    let bad = DemoParams {
        tip_angle_deg: 30.0,
        ..small()
    };
    let e = record_session(&scene, &bad, 0).unwrap_err();
    assert!(e.to_string().contains("tip_angle_deg"), "{e}");
    let bad = DemoParams {
        max_joint_speed_rad_s: 5.0,
        ..small()
    };
    let e = record_session(&scene, &bad, 0).unwrap_err();
    assert!(e.to_string().contains("max_joint_speed_rad_s"), "{e}");
    let bad_scene = SceneParams {
        obstacle_center_m: [f64::NAN, 0.0, 0.1],
        ..SceneParams::default()
    };
    let e = record_session(&bad_scene, &small(), 0).unwrap_err();
    assert!(e.to_string().contains("obstacle_center_m"), "{e}");
}

/// The planning alone, without the simulator: level transits clear of the obstacle, the tray
/// tipped to the tip angle above the cup, the same plan from the same stream.
#[test]
fn plans_clear_the_obstacle_keep_the_spoon_level_and_repeat() {
    let chain = ilirl_robot::panda_chain().unwrap();
    let planner = Planner::new(&chain, Ik::default(), SceneParams::default().workspace());
    let params = DemoParams::default();
    let plan = |seed| {
        let mut rng = ilirl_core::seed::stream(seed, "test-plan", 0);
        plan_demonstration(&planner, &params, &mut rng).unwrap()
    };
    let script = plan(7);
    let phases: Vec<Phase> = script.segments.iter().map(|(p, _)| *p).collect();
    assert_eq!(
        phases,
        [Phase::Settle, Phase::Transit, Phase::Tip, Phase::Hold]
    );
    assert!(script.route.is_some() && script.clearance_m >= 0.02);
    for q in script.segments[1].1.waypoints() {
        let tilt_deg = tilt_rad(&chain.tip_pose(q).unwrap()).to_degrees();
        assert!(tilt_deg < 1.0, "transit tilt {tilt_deg} deg");
        assert!(planner.clearance(q) >= script.clearance_m);
    }
    let tipped = script.segments[3].1.waypoints()[0].clone();
    let tilt_deg = tilt_rad(&chain.tip_pose(&tipped).unwrap()).to_degrees();
    assert!(
        (tilt_deg - params.tip_angle_deg).abs() < 2.0,
        "tipped {tilt_deg} deg"
    );
    let again = plan(7);
    for ((_, a), (_, b)) in script.segments.iter().zip(&again.segments) {
        assert!(a.waypoints() == b.waypoints() && a.duration_secs() == b.duration_secs());
    }

    let mut rng = ilirl_core::seed::stream(7, "test-plan", 1);
    let explore = plan_exploration(&planner, &params, &mut rng).unwrap();
    let phases: Vec<Phase> = explore.segments.iter().map(|(p, _)| *p).collect();
    assert_eq!(phases, [Phase::Settle, Phase::Transit]);
    assert!(explore.route.is_none() && explore.clearance_m >= 0.02);
}
