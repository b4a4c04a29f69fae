//! The Panda model: FK against Franka's DH table, IK, URDF loader errors; the rapier scene.

use std::f64::consts::FRAC_PI_2;

use ilirl_robot::{
    self as robot, DOF, FLANGE_LINK, Ik, IkParams, JointLimitError, KinematicsError, PANDA_JOINTS,
    SerialChain,
};
use nalgebra::{Matrix4, Vector3};
use rand::Rng;

/// Craig's modified DH: T = RotX(alpha) TransX(a) RotZ(theta) TransZ(d).
fn mdh(a: f64, d: f64, alpha: f64, theta: f64) -> Matrix4<f64> {
    let (sa, ca) = alpha.sin_cos();
    let (st, ct) = theta.sin_cos();
    Matrix4::new(
        ct,
        -st,
        0.0,
        a, //
        st * ca,
        ct * ca,
        -sa,
        -d * sa, //
        st * sa,
        ct * sa,
        ca,
        d * ca, //
        0.0,
        0.0,
        0.0,
        1.0,
    )
}

/// Flange pose from Franka's published table (a, d, alpha per joint; flange d = 0.107).
fn franka_dh_flange(q: &[f64]) -> Matrix4<f64> {
    const TABLE: [(f64, f64, f64); 7] = [
        (0.0, 0.333, 0.0),
        (0.0, 0.0, -FRAC_PI_2),
        (0.0, 0.316, FRAC_PI_2),
        (0.0825, 0.0, FRAC_PI_2),
        (-0.0825, 0.384, -FRAC_PI_2),
        (0.0, 0.0, FRAC_PI_2),
        (0.088, 0.0, FRAC_PI_2),
    ];
    let mut t = Matrix4::<f64>::identity();
    for (&(a, d, alpha), &qi) in TABLE.iter().zip(q) {
        t *= mdh(a, d, alpha, qi);
    }
    t * mdh(0.0, 0.107, 0.0, 0.0)
}

fn random_q(rng: &mut impl Rng, chain: &SerialChain) -> Vec<f64> {
    chain
        .limits()
        .iter()
        .map(|l| rng.gen_range(l.lower_rad..=l.upper_rad))
        .collect()
}

#[test]
fn urdf_limits_are_frankas() {
    let chain = SerialChain::from_file(
        std::path::Path::new(robot::PANDA_SPOON_URDF_PATH),
        robot::BASE_LINK,
        robot::BOWL_FRAME,
        &PANDA_JOINTS,
    )
    .unwrap();
    assert_eq!(chain.dof(), DOF);
    assert_eq!(chain.joint_names(), PANDA_JOINTS);
    let l = chain.limits();
    assert_eq!((l[3].lower_rad, l[3].upper_rad), (-3.0718, -0.0698));
    assert_eq!((l[5].lower_rad, l[5].upper_rad), (-0.0175, 3.7525));
    assert_eq!(l[0].effort_nm, 87.0);
    assert_eq!(l[6].effort_nm, 12.0);
    assert_eq!(l[6].velocity_rad_per_s, 2.61);
}

#[test]
fn flange_fk_matches_franka_dh_table() {
    let chain = robot::panda_chain().unwrap();
    let mut rng = ilirl_core::seed::stream(1, "test-fk", 0);
    let mut worst: f64 = 0.0;
    for _ in 0..200 {
        let q = random_q(&mut rng, &chain);
        chain.check_limits(&q).unwrap();
        let ours = chain.link_pose(FLANGE_LINK, &q).unwrap().to_homogeneous();
        let dh = franka_dh_flange(&q);
        worst = worst.max((ours - dh).abs().max());
    }
    // Both are exact transforms of the same table: agreement to rounding, far below 1 mm.
    assert!(worst < 1e-9, "largest FK element difference {worst}");
}

#[test]
fn joint_limit_error_names_the_joint() {
    let chain = robot::panda_chain().unwrap();
    let mut q = robot::Q_TYPICAL;
    q[3] = 0.1;
    match chain.check_limits(&q) {
        Err(KinematicsError::JointLimit(JointLimitError {
            joint,
            position,
            min,
            max,
        })) => {
            assert_eq!(joint, "panda_joint4");
            assert_eq!((position, min, max), (0.1, -3.0718, -0.0698));
        }
        other => panic!("expected a joint limit error, got {other:?}"),
    }
    assert!(matches!(
        chain.link_pose(FLANGE_LINK, &q[..6]),
        Err(KinematicsError::WrongDof {
            expected: 7,
            got: 6
        })
    ));
}

fn malformed(from: &str, to: &str) -> String {
    let text = robot::PANDA_SPOON_URDF;
    assert!(text.contains(from), "test setup: {from:?} not in the URDF");
    text.replacen(from, to, 1)
}

#[test]
fn malformed_urdfs_get_errors_naming_the_element() {
    // Missing link: the tip frame is gone.
    let text = malformed(
        r#"<link name="spoon_bowl_center">"#,
        r#"<link name="spoon_bowl_centre">"#,
    );
    let e = robot::panda_chain_from_str(&text).unwrap_err();
    assert!(
        matches!(&e, KinematicsError::MissingLink { link, .. } if link == "spoon_bowl_center"),
        "{e}"
    );
    // Missing joint: joint 3 renamed.
    let text = malformed(
        r#"<joint name="panda_joint3" type="revolute">"#,
        r#"<joint name="panda_joint3b" type="revolute">"#,
    );
    let e = robot::panda_chain_from_str(&text).unwrap_err();
    assert!(
        matches!(&e, KinematicsError::MissingJoint { joint, .. } if joint == "panda_joint3"),
        "{e}"
    );
    assert!(e.to_string().contains("panda_joint3b"), "{e}");
    // Non-revolute where revolute is expected.
    let text = malformed(
        r#"<joint name="panda_joint5" type="revolute">"#,
        r#"<joint name="panda_joint5" type="prismatic">"#,
    );
    let e = robot::panda_chain_from_str(&text).unwrap_err();
    assert!(
        matches!(&e, KinematicsError::NotRevolute { joint, found } if joint == "panda_joint5" && found == "prismatic"),
        "{e}"
    );
    // NaN in a joint origin.
    let text = malformed(
        r#"<origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>"#,
        r#"<origin xyz="0 NaN 0" rpy="1.5707963267948966 0 0"/>"#,
    );
    let e = robot::panda_chain_from_str(&text).unwrap_err();
    assert!(
        matches!(&e, KinematicsError::NonFiniteOrigin { joint, attribute: "xyz", .. } if joint == "panda_joint3"),
        "{e}"
    );
    // A link referenced by a joint but never declared.
    let text = malformed(
        r#"<parent link="panda_link4"/>"#,
        r#"<parent link="panda_link4x"/>"#,
    );
    let e = robot::panda_chain_from_str(&text).unwrap_err();
    assert!(
        matches!(&e, KinematicsError::MissingLink { link, needed_by } if link == "panda_link4x" && needed_by.contains("panda_joint5")),
        "{e}"
    );
    // Not XML at all.
    let e = robot::panda_chain_from_str("<robot name=").unwrap_err();
    assert!(matches!(e, KinematicsError::Parse { .. }), "{e}");
}

#[test]
fn file_errors_name_the_file() {
    let dir = crate::common::tempdir().unwrap();
    let missing = dir.path().join("nope.urdf");
    let e = SerialChain::from_file(&missing, "a", "b", &[]).unwrap_err();
    assert!(matches!(e, KinematicsError::Read { .. }), "{e}");
    assert!(e.to_string().contains("nope.urdf"), "{e}");

    let bad = dir.path().join("bad.urdf");
    std::fs::write(
        &bad,
        malformed(
            r#"<joint name="panda_joint2" type="revolute">"#,
            r#"<joint name="panda_joint2" type="continuous">"#,
        ),
    )
    .unwrap();
    let e = SerialChain::from_file(&bad, robot::BASE_LINK, robot::BOWL_FRAME, &PANDA_JOINTS)
        .unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("bad.urdf") && text.contains("panda_joint2"),
        "{text}"
    );
}

/// Random horizontal-spoon configurations: IK from a random start around the typical pose
/// to the bowl position of that start.
fn horizontal_configurations(chain: &SerialChain, n: usize, seed: u64) -> Vec<Vec<f64>> {
    let ik = Ik::default();
    let mut rng = ilirl_core::seed::stream(seed, "test-ik-targets", 0);
    let limits = chain.limits();
    let mut found = Vec::new();
    let mut attempts = 0;
    while found.len() < n {
        attempts += 1;
        assert!(attempts < 3 * n, "too few horizontal configurations found");
        let q: Vec<f64> = robot::Q_TYPICAL
            .iter()
            .zip(&limits)
            .map(|(&q0, l)| (q0 + rng.gen_range(-0.6..0.6)).clamp(l.lower_rad, l.upper_rad))
            .collect();
        let target = chain.tip_pose(&q).unwrap().translation.vector;
        if let Ok(qh) = chain.ik_horizontal(target, &q, &ik) {
            found.push(qh);
        }
    }
    found
}

#[test]
fn ik_reaches_random_horizontal_targets_within_limits() {
    let chain = robot::panda_chain().unwrap();
    let ik = Ik::default();
    let targets = horizontal_configurations(&chain, 40, 3);
    for qh in &targets {
        let target = chain.tip_pose(qh).unwrap().translation.vector;
        // Solve from the typical pose, not from the configuration that generated the target.
        let q = chain
            .ik_horizontal(target, &robot::Q_TYPICAL, &ik)
            .unwrap_or_else(|e| panic!("target {target:?}: {e}"));
        chain.check_limits(&q).unwrap();
        let pose = chain.tip_pose(&q).unwrap();
        let err_m = (pose.translation.vector - target).norm();
        let tilt_deg = robot::tilt_rad(&pose).to_degrees();
        assert!(err_m < 1e-3, "position error {err_m} m");
        assert!(tilt_deg < 1.0, "tilt {tilt_deg} deg");
    }
}

#[test]
fn ik_reports_unreachable_targets() {
    let chain = robot::panda_chain().unwrap();
    let ik = IkParams {
        max_iterations: 200,
        ..IkParams::default()
    }
    .check()
    .unwrap();
    let far = Vector3::new(2.0, 0.0, 0.5);
    let e = chain
        .ik_horizontal(far, &robot::Q_TYPICAL, &ik)
        .unwrap_err();
    assert!(
        matches!(e, KinematicsError::IkNotConverged { iterations: 200, position_error_m, .. } if position_error_m > 0.5),
        "{e}"
    );
}

// ---------------------------------------------------------------- the rapier scene

mod scene {
    use ilirl_robot::{self as robot, DOF, Q_TYPICAL};
    use ilirl_sim::{Scene, SceneParams, SimError};
    use nalgebra::{Point3, Vector3};

    fn scene_at(q: &[f64; DOF]) -> Scene {
        let mut scene = Scene::new(&SceneParams::default()).unwrap();
        scene.set_initial_configuration(q).unwrap();
        scene
    }

    /// Ball centre minus its resting point in the tray (bowl frame origin + r along the normal).
    fn offset_from_rest(scene: &Scene) -> f64 {
        let rest = scene.spoon_frame() * Point3::new(0.0, 0.0, 0.02);
        (scene.ball_position() - rest.coords).norm()
    }

    fn run_secs(scene: &mut Scene, secs: f64, mut each: impl FnMut(&mut Scene, f64)) {
        let steps = (secs / scene.dt_secs()).round() as usize;
        for i in 0..steps {
            each(scene, i as f64 * scene.dt_secs());
            scene.step();
        }
    }

    #[test]
    fn spoon_frame_agrees_with_our_kinematics() {
        let scene = scene_at(&Q_TYPICAL);
        let ours = scene.chain().tip_pose(&Q_TYPICAL).unwrap();
        let rapier = scene.spoon_frame();
        assert!((ours.translation.vector - rapier.translation.vector).norm() < 1e-4);
        assert!(ours.rotation.angle_to(&rapier.rotation) < 1e-4);
        let q = scene.joint_positions();
        for k in 0..DOF {
            assert!((q[k] - Q_TYPICAL[k]).abs() < 1e-5, "joint {k}: {}", q[k]);
        }
        assert!(
            robot::tilt_rad(&rapier).to_degrees() < 1.0,
            "typical pose is horizontal"
        );
        assert!(scene.ball_in_spoon());
        assert!(!scene.ball_in_cup());
    }

    #[test]
    fn horizontal_spoon_keeps_the_ball() {
        let mut scene = scene_at(&Q_TYPICAL);
        let mut worst: f64 = 0.0;
        run_secs(&mut scene, 2.0, |s, _| {
            worst = worst.max(offset_from_rest(s))
        });
        assert!(worst < 0.03, "ball moved {worst} m from the tray centre");
        assert!(scene.ball_in_spoon());
    }

    /// Tilts the spoon by raising joint 6 by `tilt_rad` over 0.5 s, then holds 1 s.
    fn tilt_run(tilt_rad: f64) -> (Scene, Vec<[u64; 3]>) {
        let mut scene = scene_at(&Q_TYPICAL);
        let mut trajectory = Vec::new();
        run_secs(&mut scene, 1.5, |s, t| {
            let mut q = Q_TYPICAL;
            q[5] += tilt_rad * (t / 0.5).min(1.0);
            s.set_joint_targets(&q).unwrap();
            let p = s.ball_position();
            trajectory.push([p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]);
        });
        (scene, trajectory)
    }

    #[test]
    fn tilting_the_spoon_60_degrees_drops_the_ball() {
        let (scene, _) = tilt_run(60f64.to_radians());
        let tilt = robot::tilt_rad(&scene.spoon_frame()).to_degrees();
        assert!((55.0..65.0).contains(&tilt), "spoon tilt {tilt} deg");
        assert!(
            !scene.ball_in_spoon(),
            "ball still in the tray at {tilt} deg"
        );
        // It fell onto the table (top at z = 0).
        let z = scene.ball_position().z;
        assert!(
            (z - 0.02).abs() < 0.005,
            "ball centre at z = {z} m, not on the table"
        );
    }

    #[test]
    fn tilting_the_spoon_30_degrees_keeps_the_ball() {
        let (scene, _) = tilt_run(30f64.to_radians());
        let tilt = robot::tilt_rad(&scene.spoon_frame()).to_degrees();
        assert!((25.0..35.0).contains(&tilt), "spoon tilt {tilt} deg");
        assert!(scene.ball_in_spoon(), "ball left the tray at {tilt} deg");
    }

    #[test]
    fn same_run_gives_identical_ball_trajectory() {
        let (_, a) = tilt_run(60f64.to_radians());
        let (_, b) = tilt_run(60f64.to_radians());
        assert_eq!(a.len(), b.len());
        assert!(a == b, "trajectories differ");
        // And the ball actually moved, so the comparison is not vacuous.
        assert_ne!(a.first(), a.last());
    }

    #[test]
    fn motors_track_targets() {
        let mut scene = scene_at(&Q_TYPICAL);
        let delta = [0.3, 0.2, -0.2, 0.3, 0.2, -0.3, 0.4];
        let mut goal = Q_TYPICAL;
        for k in 0..DOF {
            goal[k] += delta[k];
        }
        run_secs(&mut scene, 1.0, |s, t| {
            let mut q = Q_TYPICAL;
            for k in 0..DOF {
                q[k] += delta[k] * t;
            }
            s.set_joint_targets(&q).unwrap();
        });
        scene.set_joint_targets(&goal).unwrap();
        run_secs(&mut scene, 1.0, |_, _| {});
        let q = scene.joint_positions();
        for k in 0..DOF {
            let err = (q[k] - goal[k]).abs();
            println!("joint {} tracking error {err:.5} rad", k + 1);
            assert!(err < 0.01, "joint {} off by {err} rad", k + 1);
        }
    }

    #[test]
    fn bad_scene_inputs_get_clear_errors() {
        let bad = SceneParams {
            ball_radius_m: 0.05,
            ..SceneParams::default()
        };
        let e = Scene::new(&bad).err().unwrap();
        assert!(e.to_string().contains("ball_radius_m"), "{e}");
        let bad = SceneParams {
            obstacle_center_m: [0.0, 0.0, 0.2],
            ..SceneParams::default()
        };
        assert!(matches!(
            Scene::new(&bad),
            Err(SimError::Position {
                name: "obstacle_center_m",
                ..
            })
        ));
        let text = robot::PANDA_SPOON_URDF.replacen(
            r#"<joint name="panda_joint6" type="revolute">"#,
            r#"<joint name="panda_joint6" type="fixed">"#,
            1,
        );
        let e = Scene::from_urdf_str(&text, &SceneParams::default())
            .err()
            .unwrap();
        assert!(e.to_string().contains("panda_joint6"), "{e}");
        // A joint naming an undeclared link: an error, not a panic inside rapier3d-urdf.
        let text = robot::PANDA_SPOON_URDF.replacen(
            r#"<parent link="panda_link7"/>"#,
            r#"<parent link="panda_link7x"/>"#,
            1,
        );
        let dir = crate::common::tempdir().unwrap();
        let path = dir.path().join("broken.urdf");
        std::fs::write(&path, text).unwrap();
        let e = Scene::from_urdf_file(&path, &SceneParams::default())
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("broken.urdf") && e.contains("panda_link7x"),
            "{e}"
        );
        let scene = Scene::from_urdf_file(
            std::path::Path::new(robot::PANDA_SPOON_URDF_PATH),
            &SceneParams::default(),
        );
        assert!(scene.is_ok());
        let mut scene = Scene::new(&SceneParams::default()).unwrap();
        let mut q = Q_TYPICAL;
        q[1] = 2.0;
        let e = scene.set_initial_configuration(&q).unwrap_err();
        assert!(e.to_string().contains("panda_joint2"), "{e}");
    }

    #[test]
    fn cup_catches_a_dropped_ball_and_only_then_contains_it() {
        let mut scene = scene_at(&Q_TYPICAL);
        let c = scene.cup_floor_center();
        // Dropped 15 cm above the cup floor, 2 cm off-centre: it lands inside and stays.
        scene
            .set_ball_position(c + Vector3::new(0.02, 0.0, 0.15))
            .unwrap();
        assert!(!scene.ball_in_cup(), "above the rim is not in the cup");
        run_secs(&mut scene, 1.0, |_, _| {});
        assert!(scene.ball_in_cup(), "ball at {:?}", scene.ball_position());
        assert!((scene.ball_position().z - c.z - 0.02).abs() < 0.005);
        // Dropped beside the cup: it ends on the table, outside.
        scene
            .set_ball_position(c + Vector3::new(0.0, 0.15, 0.15))
            .unwrap();
        run_secs(&mut scene, 1.0, |_, _| {});
        assert!(!scene.ball_in_cup(), "ball at {:?}", scene.ball_position());
        assert!((scene.ball_position().z - 0.02).abs() < 0.005);
    }

    /// Physics speed in simulated seconds per wall second (run with --release --ignored).
    #[test]
    #[ignore]
    fn physics_speed() {
        let speed = ilirl_sim::measure_speed(20.0).unwrap();
        println!("physics speed: {speed:.1} x real time (simulated s per wall s, one thread)");
        assert!(speed > 1.0);
    }
}

mod demonstrator {
    use ilirl::robotics::recordings;
    use ilirl_io::mcap_ros2;
    use ilirl_robot::PANDA_JOINTS;
    use ilirl_sim::SceneParams;
    use ilirl_sim::demo::{DemoParams, EpisodeKind, Phase, record_session};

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
            let phases: Vec<Phase> =
                e.samples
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
        recordings::write_mcap(&pa, &a, 11).unwrap();
        recordings::write_mcap(&pb, &b, 11).unwrap();
        recordings::write_mcap(&pc, &c, 12).unwrap();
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
}

mod pipeline {
    use ilirl::robotics::pipeline::{self, RobotParams};
    use ilirl_io::mcap_ros2::{self, EpisodeKind, EpisodeMeta, JointSample, RecordingInfo};
    use ilirl_robot::PANDA_JOINTS;
    use ilirl_sim::demo::DemoParams;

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
        let specs = ilirl::robotics::rollouts::policies(&a).unwrap();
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
        let moves = ilirl::robotics::rollouts::planned_moves(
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
        let r1 = ilirl::robotics::rollouts::roll_out(&a, two, &scene, &params).unwrap();
        let r2 = ilirl::robotics::rollouts::roll_out(&a, two, &scene, &params).unwrap();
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
        let c = ilirl::robotics::rollouts::counts(two, &r1);
        assert_eq!(c[0].rollouts, 4);
        assert_eq!(c[0].reached_goal, 4);
    }

    fn write(path: &std::path::Path, names: &[&str], samples: Vec<JointSample>) {
        let end = samples.last().map_or(0, |s| s.stamp_ns);
        let episodes = vec![mcap_ros2::Episode {
            meta: EpisodeMeta {
                id: 0,
                kind: EpisodeKind::Demonstration,
                ball_in_cup: true,
                start_ns: 0,
                end_ns: end,
            },
            joints: samples,
            ball: Vec::new(),
        }];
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
                position: vec![0.01 * (i % 5) as f64 - 1.0; 7],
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
}

mod rollout {
    use ilirl_core::seed;
    use ilirl_robot::control::lqr::{
        Component, JointLqr, LqrParams, StateMatrix, double_integrator,
    };
    use ilirl_robot::{self as robot, DOF, Q_TYPICAL};
    use ilirl_sim::demo::{DemoParams, Phase, record_session};
    use ilirl_sim::rollout::{Rollout, RolloutParams, rollout};
    use ilirl_sim::{SceneParams, SimError};
    use rand::Rng;

    const PERIOD_SECS: f64 = 4.0 / 240.0;

    fn diag(variance: f64) -> [[f64; DOF]; DOF] {
        let mut c = [[0.0; DOF]; DOF];
        for (j, row) in c.iter_mut().enumerate() {
            row[j] = variance;
        }
        c
    }

    /// A random SPD covariance with eigenvalues spread over about four decades (rad^2).
    fn random_covariance(rng: &mut seed::Rng) -> [[f64; DOF]; DOF] {
        let mut l = [[0.0; DOF]; DOF];
        for row in l.iter_mut() {
            for v in row.iter_mut() {
                *v = rng.gen_range(-0.1..=0.1);
            }
        }
        let mut c = [[0.0; DOF]; DOF];
        for i in 0..DOF {
            for j in 0..DOF {
                c[i][j] = (0..DOF).map(|k| l[i][k] * l[j][k]).sum::<f64>();
            }
            c[i][i] += 1e-5;
        }
        c
    }

    fn spectral_radius(m: &StateMatrix) -> f64 {
        m.complex_eigenvalues()
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max)
    }

    /// Runs the ideal double integrator under the gain (optionally with the acceleration
    /// scaled to a cap) for `secs`; returns the final position error and speed (max-abs).
    fn ideal_run(
        lqr: &JointLqr,
        mean: &[f64; DOF],
        q0: [f64; DOF],
        cap: f64,
        secs: f64,
    ) -> (f64, f64) {
        let t = lqr.period_secs();
        let (mut q, mut v) = (q0, [0.0; DOF]);
        for _ in 0..(secs / t).round() as usize {
            let mut u = lqr.acceleration(&q, &v);
            let peak = u.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
            if peak > cap {
                u.iter_mut().for_each(|x| *x *= cap / peak);
            }
            for j in 0..DOF {
                q[j] += v[j] * t + 0.5 * u[j] * t * t;
                v[j] += u[j] * t;
            }
        }
        let err = (0..DOF).map(|j| (q[j] - mean[j]).abs()).fold(0.0, f64::max);
        let speed = v.iter().map(|x| x.abs()).fold(0.0, f64::max);
        (err, speed)
    }

    #[test]
    fn lqr_closed_loop_is_stable_and_converges_in_the_ideal_model() {
        let mut rng = seed::stream(3, "test-lqr", 0);
        for _ in 0..5 {
            let c = Component {
                mean: Q_TYPICAL,
                covariance: random_covariance(&mut rng),
            };
            let lqr = JointLqr::new(&c, &LqrParams::default(), PERIOD_SECS).unwrap();
            let rho = spectral_radius(&lqr.closed_loop());
            assert!(rho < 1.0, "spectral radius {rho}");
            // Every direction's weight lies between the floor and the stiffest.
            let w = lqr.position_weights();
            assert!(w[0] >= 1.5_f64.powi(4) * (1.0 - 1e-9), "{w:?}");
            assert!(
                (w[DOF - 1] - 4.0_f64.powi(4)).abs() < 1e-9 * w[DOF - 1],
                "{w:?}"
            );
            let mut q0 = Q_TYPICAL;
            for q in q0.iter_mut() {
                *q += rng.gen_range(-0.5..=0.5);
            }
            // Unsaturated: 10 s is about 10 time constants of the softest direction.
            let (err, speed) = ideal_run(&lqr, &c.mean, q0, f64::INFINITY, 10.0);
            assert!(
                err < 1e-3 && speed < 1e-3,
                "error {err} rad, speed {speed} rad/s"
            );
            // With the acceleration capped at 2 rad/s^2 it still gets there.
            let (err, speed) = ideal_run(&lqr, &c.mean, q0, 2.0, 15.0);
            assert!(
                err < 1e-3 && speed < 1e-3,
                "capped: error {err} rad, speed {speed} rad/s"
            );
        }
    }

    /// Known answer: with an isotropic covariance the problem splits into 7 identical scalar
    /// double integrators; their 2x2 Riccati equation, iterated independently here, gives the
    /// same gains.
    #[test]
    fn isotropic_target_gives_the_scalar_double_integrator_gain() {
        let params = LqrParams::default();
        let c = Component {
            mean: [0.0; DOF],
            covariance: diag(0.02 * 0.02),
        };
        let lqr = JointLqr::new(&c, &params, PERIOD_SECS).unwrap();
        let t = PERIOD_SECS;
        let (qp, qv) = (
            params.max_natural_freq_rad_s.powi(4),
            params.velocity_weight,
        );
        // p = [[p11, p12], [p12, p22]]; a = [[1, t], [0, 1]]; b = [t^2/2, t].
        let (b1, b2) = (0.5 * t * t, t);
        let (mut p11, mut p12, mut p22) = (qp, 0.0, qv);
        let mut k = (0.0, 0.0);
        for _ in 0..200_000 {
            // b'p, then s = 1 + b'pb, k = b'pa / s.
            let (bp1, bp2) = (b1 * p11 + b2 * p12, b1 * p12 + b2 * p22);
            let s = 1.0 + bp1 * b1 + bp2 * b2;
            k = (bp1 / s, (bp1 * t + bp2) / s);
            // p' = q + a' p (a - b k).
            let (m11, m12, m21, m22) = (1.0 - b1 * k.0, t - b1 * k.1, -b2 * k.0, 1.0 - b2 * k.1);
            let (ap11, ap12, ap21, ap22) = (p11, p12, t * p11 + p12, t * p12 + p22);
            let n11 = qp + ap11 * m11 + ap12 * m21;
            let n12 = ap11 * m12 + ap12 * m22;
            let n22 = qv + ap21 * m12 + ap22 * m22;
            (p11, p12, p22) = (n11, n12, n22);
        }
        let g = lqr.gain();
        for j in 0..DOF {
            for i in 0..2 * DOF {
                let expected = if i == j {
                    k.0
                } else if i == DOF + j {
                    k.1
                } else {
                    0.0
                };
                assert!(
                    (g[(j, i)] - expected).abs() < 1e-6 * k.0,
                    "K[{j},{i}] = {}, expected {expected}",
                    g[(j, i)]
                );
            }
        }
        // The continuous-time values are close at 60 Hz: k_p = w^2 = 16, k_d = sqrt(qv + 2 w^2).
        assert!(
            (k.0 - 16.0).abs() < 1.5 && (k.1 - 33.0_f64.sqrt()).abs() < 0.5,
            "{k:?}"
        );
        let (a, b) = double_integrator(t);
        assert_eq!((a[(0, DOF)], b[(0, 0)], b[(DOF, 0)]), (t, 0.5 * t * t, t));
    }

    #[test]
    fn degenerate_covariance_is_regularised() {
        // Rank 1 (all the spread along one direction) and rank 0.
        let u = [0.3, -0.2, 0.1, 0.4, 0.0, -0.1, 0.2];
        let mut rank1 = [[0.0; DOF]; DOF];
        for i in 0..DOF {
            for j in 0..DOF {
                rank1[i][j] = u[i] * u[j];
            }
        }
        for covariance in [rank1, [[0.0; DOF]; DOF]] {
            let c = Component {
                mean: Q_TYPICAL,
                covariance,
            };
            let lqr = JointLqr::new(&c, &LqrParams::default(), PERIOD_SECS).unwrap();
            assert!(lqr.gain().iter().all(|v| v.is_finite()));
            assert!(spectral_radius(&lqr.closed_loop()) < 1.0);
            let mut q = Q_TYPICAL;
            q[1] += 0.1;
            let d = lqr.mahalanobis(&q);
            assert!(d.is_finite() && d > 0.0, "{d}");
            let (err, _) = ideal_run(&lqr, &c.mean, q, 2.0, 15.0);
            assert!(err < 1e-3, "{err}");
        }
        // And in the simulator: one short move to a degenerate target, no NaN anywhere.
        let mut mean = Q_TYPICAL;
        mean[0] += 0.1;
        let components = [
            Component {
                mean: Q_TYPICAL,
                covariance: diag(1e-4),
            },
            Component {
                mean,
                covariance: rank1,
            },
        ];
        let params = RolloutParams {
            max_moves: 1,
            max_secs_per_move: 1.0,
            settle_secs: 0.0,
            ..RolloutParams::default()
        };
        let r = rollout(
            &SceneParams::default(),
            &components,
            &nearest(&components),
            &mut |_| 1,
            1,
            Q_TYPICAL,
            &params,
        )
        .unwrap();
        assert_eq!(r.moves, 1);
        assert!(
            r.samples
                .iter()
                .all(|s| s.q_rad.iter().all(|v| v.is_finite()))
        );
    }

    /// `assign` by the nearest mean (Euclidean in joint space).
    fn nearest(components: &[Component]) -> impl Fn(&[f64; DOF]) -> usize + Sync + use<> {
        let means: Vec<[f64; DOF]> = components.iter().map(|c| c.mean).collect();
        move |q| {
            let d = |m: &[f64; DOF]| (0..DOF).map(|j| (q[j] - m[j]).powi(2)).sum::<f64>();
            (0..means.len())
                .min_by(|&a, &b| d(&means[a]).total_cmp(&d(&means[b])))
                .unwrap_or(0)
        }
    }

    #[test]
    fn moves_the_simulated_arm_to_a_nearby_state() {
        let offset = [0.15, -0.1, 0.1, 0.15, -0.1, 0.1, 0.2];
        let mut mean = Q_TYPICAL;
        for (m, o) in mean.iter_mut().zip(offset) {
            *m += o;
        }
        let components = [
            Component {
                mean: Q_TYPICAL,
                covariance: diag(0.01 * 0.01),
            },
            Component {
                mean,
                covariance: diag(0.01 * 0.01),
            },
        ];
        let scene = SceneParams::default();
        let params = RolloutParams::default();
        let start = std::time::Instant::now();
        let r = rollout(
            &scene,
            &components,
            &nearest(&components),
            &mut |_| 1,
            1,
            Q_TYPICAL,
            &params,
        )
        .unwrap();
        println!(
            "{:?} moves {} timed out {} tilt {:.2} in cup {} dropped {} secs {:.2} wall {:?}",
            r.states,
            r.moves,
            r.timed_out_moves,
            r.max_transit_tilt_deg,
            r.ball_in_cup,
            r.ball_dropped,
            r.duration_secs,
            start.elapsed()
        );
        assert!(r.reached_goal, "{r:?}");
        assert_eq!(r.states, [0, 1]);
        assert_eq!((r.moves, r.timed_out_moves), (1, 0));
        assert!(r.within_limits);
        let chain = robot::panda_chain().unwrap();
        for s in &r.samples {
            chain.check_limits(&s.q_rad).unwrap();
        }
        let last = r.samples.last().unwrap();
        let err = (0..DOF)
            .map(|j| (last.q_rad[j] - mean[j]).abs())
            .fold(0.0, f64::max);
        assert!(err < 0.02, "final error {err} rad");
        assert_eq!(r.samples.first().map(|s| s.phase), Some(Phase::Settle));
        assert_eq!(last.phase, Phase::Hold);
        // Same inputs, same bits.
        let again = rollout(
            &scene,
            &components,
            &nearest(&components),
            &mut |_| 1,
            1,
            Q_TYPICAL,
            &params,
        )
        .unwrap();
        assert!(again == r);
    }

    #[test]
    fn bad_inputs_get_clear_errors() {
        let scene = SceneParams::default();
        let params = RolloutParams {
            settle_secs: 0.0,
            ..RolloutParams::default()
        };
        let one = [Component {
            mean: Q_TYPICAL,
            covariance: diag(1e-4),
        }];
        let mut other = Q_TYPICAL;
        other[0] += 0.2;
        let two = [
            one[0].clone(),
            Component {
                mean: other,
                covariance: diag(1e-4),
            },
        ];
        let run = |components: &[Component],
                   assign: &(dyn Fn(&[f64; DOF]) -> usize + Sync),
                   policy: &mut dyn FnMut(usize) -> usize,
                   goal: usize,
                   params: &RolloutParams|
         -> Result<Rollout, SimError> {
            rollout(&scene, components, assign, policy, goal, Q_TYPICAL, params)
        };
        let e = run(&[], &|_| 0, &mut |_| 0, 0, &params).unwrap_err();
        assert!(matches!(e, SimError::NoComponents), "{e}");
        assert!(e.to_string().contains("at least one"), "{e}");

        let e = run(&two, &|_| 0, &mut |_| 1, 2, &params).unwrap_err();
        assert!(
            matches!(
                e,
                SimError::StateOutOfRange {
                    what: "goal",
                    index: 2,
                    count: 2
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("goal 2 is not a state"), "{e}");

        let e = run(&two, &nearest(&two), &mut |_| 7, 1, &params).unwrap_err();
        assert!(
            matches!(
                e,
                SimError::StateOutOfRange {
                    index: 7,
                    count: 2,
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("policy's next state 7"), "{e}");

        let e = run(&two, &|_| 5, &mut |_| 1, 1, &params).unwrap_err();
        assert!(e.to_string().contains("assign's state 5"), "{e}");

        let mut nan = two.clone();
        nan[1].covariance[2][3] = f64::NAN;
        let e = run(&nan, &nearest(&two), &mut |_| 1, 1, &params).unwrap_err();
        assert!(
            matches!(
                e,
                SimError::ComponentNotFinite {
                    index: 1,
                    field: "covariance"
                }
            ),
            "{e}"
        );

        for (bad, name) in [
            (
                RolloutParams {
                    max_moves: 0,
                    ..params.clone()
                },
                "max_moves",
            ),
            (
                RolloutParams {
                    arrive_mahalanobis: f64::NAN,
                    ..params.clone()
                },
                "arrive_mahalanobis",
            ),
            (
                RolloutParams {
                    lqr: LqrParams {
                        min_natural_freq_rad_s: 9.0,
                        ..LqrParams::default()
                    },
                    ..params.clone()
                },
                "min_natural_freq_rad_s",
            ),
        ] {
            let e = run(&two, &nearest(&two), &mut |_| 1, 1, &bad).unwrap_err();
            assert!(e.to_string().contains(name), "{e}");
        }
        let mut outside = Q_TYPICAL;
        outside[3] = 0.5;
        let e = rollout(
            &scene,
            &two,
            &nearest(&two),
            &mut |_| 1,
            1,
            outside,
            &params,
        )
        .unwrap_err();
        assert!(e.to_string().contains("panda_joint4"), "{e}");
    }

    #[test]
    fn self_loops_hold_and_the_move_budget_ends_the_rollout() {
        let mut other = Q_TYPICAL;
        other[0] += 0.2;
        let components = [
            Component {
                mean: Q_TYPICAL,
                covariance: diag(1e-4),
            },
            Component {
                mean: other,
                covariance: diag(1e-4),
            },
        ];
        let params = RolloutParams {
            max_moves: 3,
            settle_secs: 0.0,
            ..RolloutParams::default()
        };
        let r = rollout(
            &SceneParams::default(),
            &components,
            &nearest(&components),
            &mut |s| s,
            1,
            Q_TYPICAL,
            &params,
        )
        .unwrap();
        assert_eq!(r.states, [0, 0, 0, 0]);
        assert_eq!(r.moves, 3);
        assert!(
            !r.reached_goal && !r.ball_dropped && !r.ball_in_cup,
            "{r:?}"
        );
        // Three half-second holds.
        assert!((r.duration_secs - 1.5).abs() < 0.01, "{}", r.duration_secs);
    }

    /// End to end: two scripted demonstrations give real joint paths; five states along each
    /// (the start, a third and two thirds of the way through the level transit, its end above
    /// the cup, and the tipped pose at the end as the goal) with a "next state" policy.
    #[test]
    fn rolling_out_along_a_demonstration_delivers_the_ball() {
        let scene = SceneParams::default();
        let demos = DemoParams {
            demos: 2,
            explorations: 0,
            ..DemoParams::default()
        };
        let session = record_session(&scene, &demos, 1).unwrap();
        let params = RolloutParams::default();
        for e in session.demonstrations() {
            let s = &e.samples;
            let first = |p: Phase| s.iter().position(|x| x.phase == p).unwrap();
            let (transit, tip) = (first(Phase::Transit), first(Phase::Tip));
            let along = [
                0,
                transit + (tip - transit) / 3,
                transit + 2 * (tip - transit) / 3,
                tip - 1,
                s.len() - 1,
            ];
            let components: Vec<Component> = along
                .iter()
                .map(|&i| Component {
                    mean: s[i].q_rad,
                    covariance: diag(0.02 * 0.02),
                })
                .collect();
            let goal = components.len() - 1;
            let r = rollout(
                &scene,
                &components,
                &nearest(&components),
                &mut |c| (c + 1).min(goal),
                goal,
                s[0].q_rad,
                &params,
            )
            .unwrap();
            assert_eq!(r.states, [0, 1, 2, 3, 4], "demo {}: {r:?}", e.id);
            assert!(r.reached_goal && r.within_limits, "demo {}", e.id);
            assert_eq!(r.timed_out_moves, 0, "demo {}", e.id);
            assert!(
                r.max_transit_tilt_deg < 10.0,
                "demo {}: {}",
                e.id,
                r.max_transit_tilt_deg
            );
            assert!(
                r.ball_in_cup && !r.ball_dropped,
                "demo {}: ball at {:?}",
                e.id,
                r.samples.last().map(|x| x.ball.translation.vector)
            );
        }
    }
}
