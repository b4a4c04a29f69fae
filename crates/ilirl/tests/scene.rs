//! The rapier scene: the spoon frame against our kinematics, the ball in the tray and in the
//! cup, tilting, motor tracking, bit-identical reruns, errors for bad inputs.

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
